//! A seeded closed-loop simulator: the `quad-model` plant (motor lag,
//! saturation, drag) in wind, a moving platform from a library of motions,
//! sensors with noise, latency, dropouts and outliers, and pad contact.
//! Tests, examples and benches all fly it.
//!
//! Plant and contact are stepped at 1 ms, the lander at its control period.
//! The pad is a square aligned with the platform's heading.
//!
//! # Example: land on a platform driving at 0.3 m/s
//!
//! ```
//! use landing::{LanderConfig, Phase};
//! use landing_sim::{Scenario, Simulation};
//!
//! let mut config = LanderConfig::default();
//! // Doc tests run unoptimised: a shorter horizon keeps this one quick.
//! config.horizon = 30;
//! config.solver_time_limit_s = 1.0;
//! config.tick_time_limit_s = 1.0;
//! let result = Simulation::new(config, Scenario::paper_like(7))?.run()?;
//! assert_eq!(result.final_phase, Phase::Landed);
//! let contact = result.contact.expect("touched the pad");
//! assert!(contact.on_pad);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

mod deck;
mod faults;
mod imu;
mod mismatch;
mod platform;
mod random;
mod relative;
mod rng;
mod sensors;
mod suites;
pub mod tracking;
pub mod trial;

pub use deck::{DECK_WAVES, DeckMotion, SeaState, Wave, WaveSum};
pub use faults::{GustEvent, PlatformEvent, RotorFault};
pub use imu::{Imu, ImuSpec};
pub use mismatch::VehicleMismatch;
pub use platform::{PlatformMotion, PlatformState, PlatformTrack, RAMP_S};
pub use quad_model::autopilot::RateLoopConfig;
pub use random::{MotionKind, ScenarioRanges, SeaRanges, with_random_faults};
pub use relative::{CameraSpec, RangefinderSpec};
pub use rng::Rng;
pub use sensors::{NoiseSigma, SensorSpec};
pub use suites::SensorSuite;

use nalgebra::{Vector2, Vector3, Vector4};
use quad_model::autopilot::{Autopilot, RateSetpoint, thrust_curve, thrust_curve_inverse};
use quad_model::{
    Disturbance, POS, Plant, PlantConfig, QUAT, QuadParams, Quadrotor, RATE, State, VEL, quat,
};

use faults::WarpedTrack;
use landing::{Lander, LanderConfig, LanderError, LanderInput, LanderOutput, Phase, SampleTimes};
use sensors::Sensor;

/// Wind: a steady part plus first-order Gauss-Markov gusts per axis. It
/// acts through the plant vehicle's drag ([`QuadParams::drag_coefficient_nspm`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Wind {
    /// Mean wind, ENU, m/s.
    pub steady_mps: Vector3<f64>,
    /// Gust standard deviation per axis, m/s.
    pub gust_sigma_mps: f64,
    /// Gust correlation time, s (a value <= 0 means no gusts).
    pub gust_time_constant_s: f64,
}

/// How the lander's command reaches the motors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Actuation {
    /// Its rotor thrusts, straight to the motors (the paper's simulation).
    RotorThrusts,
    /// Its body-rate setpoint and collective throttle, through an
    /// autopilot's rate loop, mixer and thrust model
    /// ([`quad_model::autopilot`]) on the simulated vehicle: what a vehicle
    /// flown through PX4's offboard mode does.
    RateLoop(RateLoopConfig),
}

/// One simulated flight's set-up. Plain data; [`Scenario::paper_like`]
/// gives the paper's.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Seed of every random draw.
    pub seed: u64,
    /// The simulated vehicle (may differ from the lander's model: drag, mass).
    pub vehicle: QuadParams,
    /// How the command reaches its motors.
    pub actuation: Actuation,
    /// Vehicle start, ENU, m (at rest, level).
    pub vehicle_start_m: Vector3<f64>,
    /// Platform motion.
    pub platform: PlatformMotion,
    /// Platform start (pad surface centre), ENU, m.
    pub platform_start_m: Vector3<f64>,
    /// Wind.
    pub wind: Wind,
    /// Vehicle position sensor (m).
    pub vehicle_position: SensorSpec,
    /// Vehicle attitude sensor (rad).
    pub vehicle_attitude: SensorSpec,
    /// Platform position sensor (m).
    pub platform_position: SensorSpec,
    /// Platform velocity sensor (m/s), if the platform sends its own
    /// velocity ([`landing::LanderInput::platform_velocity_mps`]). None
    /// draws nothing from the random stream, so that a scenario without
    /// it flies as it always did.
    pub platform_velocity: Option<SensorSpec>,
    /// Platform attitude sensor (rad), if the platform sends its own
    /// attitude ([`landing::LanderInput::platform_attitude`]): a ship's
    /// INS. None, like the velocity, draws nothing.
    pub platform_attitude: Option<SensorSpec>,
    /// Platform angular velocity sensor (rad/s, its frame), with the attitude.
    pub platform_rates: Option<SensorSpec>,
    /// The vehicle's IMU ([`landing::LanderInput::imu`]), if it has one.
    /// Its noise comes from a stream of its own: a scenario flies the same
    /// with it or without.
    pub imu: Option<ImuSpec>,
    /// A downward camera that finds a fiducial on the pad
    /// ([`landing::LanderInput::pad_in_camera_m`]), if the vehicle has one.
    pub camera: Option<CameraSpec>,
    /// A rangefinder along the body's down axis
    /// ([`landing::LanderInput::range_m`]), if the vehicle has one.
    pub rangefinder: Option<RangefinderSpec>,
    /// Height of the vehicle's centre of mass above its skids, m.
    pub gear_height_m: f64,
    /// Half the pad's side, m (the paper's pad: 0.25).
    pub pad_half_size_m: f64,
    /// Flight time limit, s.
    pub max_time_s: f64,
    /// Time simulated after the lander reports landed, s.
    pub after_landed_s: f64,
    /// A discrete gust on top of the wind.
    pub gust_event: Option<GustEvent>,
    /// A rotor losing thrust.
    pub rotor_fault: Option<RotorFault>,
    /// The platform braking or accelerating during the descent.
    pub platform_event: Option<PlatformEvent>,
    /// Landing cycles: with `Some(d)` the lander is told to take off `d` s
    /// after each landing ([`landing::Lander::take_off`]) and the flight runs
    /// to [`Self::max_time_s`]; with `None` it ends
    /// [`Self::after_landed_s`] after the first landing.
    pub take_off_after_landed_s: Option<f64>,
}

impl Scenario {
    /// A velocity sensor on the platform with noise `sigma_mps`, sent over
    /// the platform position's link (its rate, latency, dropouts and
    /// outages), with none of that sensor's outliers or noise bursts.
    pub fn platform_velocity_sensor(&self, sigma_mps: f64) -> SensorSpec {
        SensorSpec {
            sigma: NoiseSigma::Constant(sigma_mps),
            outlier_probability: 0.0,
            outlier_magnitude: 0.0,
            ..self.platform_position
        }
    }

    /// An attitude and angular-velocity sensor on the platform (noise
    /// `sigma_rad` and `sigma_rad` per second), over the platform
    /// velocity's link.
    pub fn platform_attitude_sensors(&self, sigma_rad: f64) -> (SensorSpec, SensorSpec) {
        let spec = self.platform_velocity_sensor(sigma_rad);
        (spec, spec)
    }

    /// The paper's simulation: vehicle from (2, 2, 2), platform from
    /// (4, 6, 0.1) driving the TurtleBot-like motion at 0.26 m/s, N(0, 0.01 m^2)
    /// on both positions, 0.01 rad on attitude, no wind, the paper's vehicle.
    pub fn paper_like(seed: u64) -> Self {
        Self {
            seed,
            vehicle: QuadParams::paper(),
            actuation: Actuation::RotorThrusts,
            vehicle_start_m: Vector3::new(2.0, 2.0, 2.0),
            platform: PlatformMotion::turtle(0.26),
            platform_start_m: Vector3::new(4.0, 6.0, 0.1),
            wind: Wind::default(),
            vehicle_position: SensorSpec::gaussian(0.1),
            vehicle_attitude: SensorSpec::gaussian(0.01),
            platform_position: SensorSpec::gaussian(0.1),
            platform_velocity: None,
            platform_attitude: None,
            platform_rates: None,
            imu: None,
            camera: None,
            rangefinder: None,
            gear_height_m: 0.1,
            pad_half_size_m: 0.25,
            max_time_s: 40.0,
            after_landed_s: 0.5,
            gust_event: None,
            rotor_fault: None,
            platform_event: None,
            take_off_after_landed_s: None,
        }
    }

    /// The paper's set-up with another platform motion.
    pub fn with_motion(seed: u64, platform: PlatformMotion) -> Self {
        Self {
            platform,
            ..Self::paper_like(seed)
        }
    }
}

/// Where and how the skids met a surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Time of contact, s.
    pub time_s: f64,
    /// Centre of mass relative to the pad centre in the pad's frame (its
    /// plane), m.
    pub offset_on_pad_m: Vector2<f64>,
    /// Distance from the pad centre in the pad's plane, m.
    pub distance_m: f64,
    /// Vehicle velocity relative to the pad's surface under the skids
    /// (a deck's rotation included), ENU, m/s.
    pub relative_velocity_mps: Vector3<f64>,
    /// That relative velocity along the pad's normal (negative: closing),
    /// m/s: on a level pad, its vertical part.
    pub normal_speed_mps: f64,
    /// Tilt of the vehicle against the pad's normal, rad.
    pub tilt_rad: f64,
    /// Whether the vehicle came down on the pad (not beside it on the ground).
    pub on_pad: bool,
    /// Whether the motors were already off.
    pub motors_off: bool,
}

/// One control tick of a flight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogRow {
    /// Time, s.
    pub time_s: f64,
    /// True vehicle state.
    pub vehicle: State,
    /// True platform state.
    pub platform: PlatformState,
    /// What the lander was given (the sensors' output): replayable.
    pub input: LanderInput,
    /// What the lander returned.
    pub output: LanderOutput,
}

/// A finished flight.
#[derive(Debug, Clone)]
pub struct SimResult {
    /// Every control tick.
    pub log: Vec<LogRow>,
    /// Phase changes `(time, new phase)`, the first at t = 0.
    pub phases: Vec<(f64, Phase)>,
    /// The last contact with the pad or the ground (a vehicle that lifts
    /// off again, going around, and lands later reports the later one).
    pub contact: Option<Contact>,
    /// Every contact, in order (one per landing in a landing cycle).
    pub contacts: Vec<Contact>,
    /// The phase when the flight ended.
    pub final_phase: Phase,
    /// The prescribed touchdown time of the descent that ended the flight, s.
    pub prescribed_touchdown_s: Option<f64>,
}

impl SimResult {
    /// NMPC tick times, s, of the ticks that ran the controller.
    pub fn solve_times_s(&self) -> Vec<f64> {
        self.log
            .iter()
            .filter(|r| r.output.telemetry.solver.status.is_some())
            .map(|r| r.output.telemetry.solver.solve_time_s)
            .collect()
    }

    /// Whether the flight landed on the pad.
    pub fn landed_on_pad(&self) -> bool {
        self.final_phase == Phase::Landed && self.contact.is_some_and(|c| c.on_pad)
    }
}

/// The motors' drive over one control tick.
#[derive(Debug, Clone, Copy)]
enum Drive {
    /// Rotor thrust commands, N.
    Thrusts(Vector4<f64>),
    /// A setpoint for the autopilot's rate loop.
    Rates(RateSetpoint),
    /// Motors stopped.
    Off,
}

/// Plant and contact step, s.
const PHYSICS_STEP_S: f64 = 1e-3;

/// Shortest range a simulated rangefinder reports, m.
const MIN_RANGE_M: f64 = 0.05;

/// Longest flight a scenario may ask for, s: a day (the log is kept in memory).
pub const MAX_FLIGHT_S: f64 = 86_400.0;

/// Produced rotor thrust over weight above which a vehicle on the pad lifts off.
const LIFTOFF_THRUST_RATIO: f64 = 1.1;

/// A lander flying a scenario.
pub struct Simulation {
    lander: Lander,
    scenario: Scenario,
    plant: Plant,
    /// The rate loop between command and motors, in rate-loop actuation.
    autopilot: Option<Autopilot>,
    track: WarpedTrack,
    rng: Rng,
    gust: Vector3<f64>,
    /// After contact: where on the pad (its frame) the vehicle sits.
    riding: Option<Vector2<f64>>,
    contacts: Vec<Contact>,
    vehicle_position: Sensor<3>,
    vehicle_attitude: Sensor<4>,
    platform_position: Sensor<3>,
    platform_velocity: Option<Sensor<3>>,
    platform_attitude: Option<Sensor<4>>,
    platform_rates: Option<Sensor<3>>,
    imu: Option<Imu>,
    camera: Option<(CameraSpec, Sensor<3>)>,
    rangefinder: Option<(RangefinderSpec, Sensor<1>)>,
}

impl Simulation {
    /// Builds the lander from `config` and the world from `scenario`.
    pub fn new(config: LanderConfig, scenario: Scenario) -> Result<Self, LanderError> {
        let lander = Lander::new(config)?;
        let quad = Quadrotor::new(scenario.vehicle.clone())?;
        let autopilot = match scenario.actuation {
            Actuation::RotorThrusts => None,
            Actuation::RateLoop(c) => Some(Autopilot::new(quad.clone(), c)?),
        };
        let plant = Plant::new(
            quad,
            Quadrotor::hover_state(&scenario.vehicle_start_m),
            PlantConfig::default(),
        )?;
        if !(scenario.max_time_s > 0.0 && scenario.max_time_s <= MAX_FLIGHT_S) {
            return Err(LanderError::InvalidConfig {
                name: "scenario.max_time_s",
                reason: "must be positive and at most a day (MAX_FLIGHT_S)",
            });
        }
        let track = PlatformTrack::new(
            scenario.platform,
            scenario.platform_start_m,
            scenario.max_time_s + 1.0,
        );
        if let Some(f) = scenario.rotor_fault
            && !(f.rotor < 4 && (0.0..=1.0).contains(&f.efficiency) && f.at_s.is_finite())
        {
            return Err(LanderError::InvalidConfig {
                name: "scenario.rotor_fault",
                reason: "needs a rotor 0 to 3, an efficiency in [0, 1] and a finite time",
            });
        }
        Ok(Self {
            lander,
            plant,
            autopilot,
            track: WarpedTrack::new(track),
            rng: Rng::new(scenario.seed),
            gust: Vector3::zeros(),
            riding: None,
            contacts: Vec::new(),
            vehicle_position: Sensor::new(scenario.vehicle_position, false),
            vehicle_attitude: Sensor::new(scenario.vehicle_attitude, true),
            platform_position: Sensor::new(scenario.platform_position, false),
            platform_velocity: scenario.platform_velocity.map(|s| Sensor::new(s, false)),
            platform_attitude: scenario.platform_attitude.map(|s| Sensor::new(s, true)),
            platform_rates: scenario.platform_rates.map(|s| Sensor::new(s, false)),
            imu: scenario.imu.map(|s| Imu::new(s, scenario.seed)),
            camera: scenario.camera.map(|c| (c, Sensor::new(c.sensor, false))),
            rangefinder: scenario
                .rangefinder
                .map(|r| (r, Sensor::new(r.sensor, false))),
            scenario,
        })
    }

    /// The lander.
    pub fn lander(&self) -> &Lander {
        &self.lander
    }

    /// Flies until landed (plus [`Scenario::after_landed_s`]), a crash, or the time limit.
    pub fn run(self) -> Result<SimResult, LanderError> {
        self.run_with(|_| {})
    }

    /// [`Self::run`], handing each control tick to `on_tick` as it happens
    /// (before the plant flies its command): where a bridge streams the
    /// command out, or paces the flight to the wall clock.
    pub fn run_with(mut self, mut on_tick: impl FnMut(&LogRow)) -> Result<SimResult, LanderError> {
        let period = self.lander.config().control_period_s;
        let steps_per_tick = (period / PHYSICS_STEP_S).round().max(1.0) as usize;
        let h = period / steps_per_tick as f64;
        let ticks = (self.scenario.max_time_s / period).ceil() as usize;
        let mut log = Vec::with_capacity(ticks + 1);
        let mut phases = Vec::new();
        let mut contact: Option<Contact> = None;
        let mut landed_at = None;
        let mut prescribed = None;
        for k in 0..=ticks {
            let t = k as f64 * period;
            let truth = *self.plant.state();
            let pad = self.track.state(t);
            self.sense(t, &truth, &pad);
            let input = self.deliver(t);
            let output = match self.lander.tick(&input) {
                Ok(o) => o,
                // Until the first complete set of measurements arrives (latency), hover.
                Err(LanderError::NotInitialised) => {
                    self.step_plant(t, h, steps_per_tick, &self.hover_drive(), &mut contact);
                    continue;
                }
                Err(e) => return Err(e),
            };
            if phases.last().is_none_or(|(_, p)| *p != output.phase) {
                phases.push((t, output.phase));
                if let (Phase::Descend, Some(e)) = (output.phase, self.scenario.platform_event) {
                    self.track
                        .start(t + e.after_descent_s.max(0.0), e.accel_mps2);
                }
            }
            if output.telemetry.touchdown_time_s.is_some() {
                prescribed = output.telemetry.touchdown_time_s;
            }
            let row = LogRow {
                time_s: t,
                vehicle: truth,
                platform: pad,
                input,
                output,
            };
            on_tick(&row);
            log.push(row);
            if output.phase == Phase::Landed {
                let since = *landed_at.get_or_insert(t);
                match self.scenario.take_off_after_landed_s {
                    Some(wait) if t - since >= wait => {
                        self.lander.take_off()?;
                        landed_at = None;
                    }
                    Some(_) => {}
                    None if t - since >= self.scenario.after_landed_s => break,
                    None => {}
                }
            }
            if contact.is_some_and(|c| !c.on_pad) {
                break;
            }
            let drive = self.drive(&output.command);
            self.step_plant(t, h, steps_per_tick, &drive, &mut contact);
        }
        Ok(SimResult {
            final_phase: self.lander.phase(),
            log,
            phases,
            contact,
            contacts: self.contacts,
            prescribed_touchdown_s: prescribed,
        })
    }

    /// Hover, level: before the lander's first command. Through a rate
    /// loop, at the autopilot's own hover throttle (what PX4's hover-thrust
    /// estimator has learned): the throttle that its thrust model and the
    /// motors' curve turn into the vehicle's weight. A throttle linear in
    /// thrust would sink a vehicle whose curve differs from it by metres
    /// per second while the first measurements arrive.
    fn hover_drive(&self) -> Drive {
        let q = self.plant.model();
        match &self.autopilot {
            None => Drive::Thrusts(q.allocation().thrusts(&q.hover_input())),
            Some(autopilot) => {
                let p = q.params();
                let fraction = q.hover_thrust_n() / (4.0 * p.rotor_thrust_max_n);
                let command = thrust_curve_inverse(fraction, p.thrust_model_factor);
                Drive::Rates(RateSetpoint {
                    body_rate_flu_radps: Vector3::zeros(),
                    thrust: thrust_curve(command, autopilot.config().thrust_model_factor),
                })
            }
        }
    }

    /// What the command asks of the motors, in this scenario's actuation.
    fn drive(&self, command: &landing::Command) -> Drive {
        match (command.motors_off, &self.autopilot) {
            (true, _) => Drive::Off,
            (false, None) => Drive::Thrusts(command.rotor_thrusts_n),
            (false, Some(_)) => Drive::Rates(RateSetpoint {
                body_rate_flu_radps: command.body_rate_flu_radps,
                thrust: command.throttle,
            }),
        }
    }

    /// The rotor thrust commands for one physics step of `h` s.
    fn motor_commands(&mut self, drive: &Drive, h: f64) -> Vector4<f64> {
        match (drive, &mut self.autopilot) {
            (Drive::Thrusts(t), _) => *t,
            (Drive::Rates(sp), Some(ap)) => {
                let rate = self.plant.state().fixed_rows::<3>(RATE).into_owned();
                ap.set_landed(self.riding.is_some());
                ap.rotor_thrusts_n(sp, &rate, h)
            }
            (Drive::Rates(_), None) | (Drive::Off, _) => {
                if let Some(ap) = &mut self.autopilot {
                    ap.reset();
                }
                Vector4::zeros()
            }
        }
    }

    /// What the sensors deliver at `t`, each sample stamped with the time
    /// it was taken.
    fn deliver(&mut self, t: f64) -> LanderInput {
        let (p, q) = (
            self.vehicle_position.deliver_reported(t),
            self.vehicle_attitude.deliver(t),
        );
        let pp = self.platform_position.deliver_reported(t);
        let pv = self.platform_velocity.as_mut().and_then(|s| s.deliver(t));
        let pq = self.platform_attitude.as_mut().and_then(|s| s.deliver(t));
        let pw = self.platform_rates.as_mut().and_then(|s| s.deliver(t));
        let cam = self.camera.as_mut().and_then(|(_, s)| s.deliver(t));
        let range = self.rangefinder.as_mut().and_then(|(_, s)| s.deliver(t));
        LanderInput {
            time_s: t,
            vehicle_position_m: p.map(|(_, z, _)| z),
            vehicle_position_accuracy_m: p.and_then(|(_, _, a)| a).map(|a| Vector2::new(a, a)),
            vehicle_attitude: q.map(|(_, z)| z),
            platform_position_m: pp.map(|(_, z, _)| z),
            platform_position_accuracy_m: pp.and_then(|(_, _, a)| a).map(|a| Vector2::new(a, a)),
            platform_velocity_mps: pv.map(|(_, z)| z),
            platform_attitude: pq.map(|(_, z)| z),
            platform_rates_radps: pw.map(|(_, z)| z),
            pad_in_camera_m: cam.map(|(_, z)| z),
            // A rangefinder reports no less than its smallest range.
            range_m: range.map(|(_, z)| z[0].max(MIN_RANGE_M)),
            sample_times: SampleTimes {
                vehicle_position_s: p.map(|(t, _, _)| t),
                vehicle_attitude_s: q.map(|(t, _)| t),
                platform_position_s: pp.map(|(t, _, _)| t),
                platform_velocity_s: pv.map(|(t, _)| t),
                pad_in_camera_s: cam.map(|(t, _)| t),
                range_s: range.map(|(t, _)| t),
                platform_attitude_s: pq.map(|(t, _)| t),
                platform_rates_s: pw.map(|(t, _)| t),
            },
            imu: self.imu.as_mut().and_then(Imu::deliver),
        }
    }

    fn sense(&mut self, t: f64, truth: &State, pad: &PlatformState) {
        let p = truth.fixed_rows::<3>(POS).into_owned();
        let distance = (p - pad.position_m).norm();
        let q = truth.fixed_rows::<4>(QUAT).into_owned();
        self.vehicle_position.sample(t, &p, distance, &mut self.rng);
        self.vehicle_attitude.sample(t, &q, distance, &mut self.rng);
        self.platform_position
            .sample(t, &pad.position_m, distance, &mut self.rng);
        if let Some(s) = &mut self.platform_velocity {
            s.sample(t, &pad.velocity_mps, distance, &mut self.rng);
        }
        if let Some(s) = &mut self.platform_attitude {
            s.sample(t, &pad.attitude, distance, &mut self.rng);
        }
        if let Some(s) = &mut self.platform_rates {
            // The platform's frame: what its INS reports.
            let rates =
                quat::rotation_matrix(&pad.attitude).transpose() * pad.angular_velocity_radps;
            s.sample(t, &rates, distance, &mut self.rng);
        }
        if let Some((spec, s)) = &mut self.camera {
            let (seen, p) = spec.view(truth, pad);
            s.sample_seen(t, &seen, seen.norm(), p, &mut self.rng);
        }
        let half = self.scenario.pad_half_size_m;
        if let Some((spec, s)) = &mut self.rangefinder
            && let Some(r) = spec.range(truth, pad, half)
        {
            s.sample(
                t,
                &nalgebra::SVector::<f64, 1>::new(r),
                distance,
                &mut self.rng,
            );
        }
    }

    /// Steps the plant over one tick in physics steps, detecting contact.
    fn step_plant(
        &mut self,
        t0: f64,
        h: f64,
        steps: usize,
        drive: &Drive,
        contact: &mut Option<Contact>,
    ) {
        let w = self.scenario.wind;
        for i in 0..steps {
            let t = t0 + (i + 1) as f64 * h;
            let before = *self.plant.state();
            let thrusts = &self.motor_commands(drive, h);
            if w.gust_time_constant_s > 0.0 && w.gust_sigma_mps > 0.0 {
                let a = h / w.gust_time_constant_s;
                let drive = w.gust_sigma_mps * (2.0 * a).sqrt();
                for j in 0..3 {
                    self.gust[j] += -a * self.gust[j] + drive * self.rng.normal();
                }
            }
            if let Some(f) = self.scenario.rotor_fault
                && t >= f.at_s
                && self.plant.rotor_efficiency()[f.rotor] != f.efficiency
            {
                let mut e = *self.plant.rotor_efficiency();
                e[f.rotor] = f.efficiency;
                // Validated at construction.
                let _ = self.plant.set_rotor_efficiency(e);
            }
            let pad = self.track.state(t);
            if self.riding.is_some() {
                // The pad carries the vehicle while its rotors spin up or
                // down (the plant steps their lag, then the vehicle is put
                // back on the pad), until what they produce lifts more than
                // the weight: a take-off, or a go-around from the pad.
                let _ = self.plant.step(thrusts, h);
                let lift: f64 = self.plant.rotor_thrusts_n().sum();
                let weight = self.scenario.vehicle.mass_kg * self.scenario.vehicle.gravity_mps2;
                self.ride(&pad);
                self.sense_imu(&before, h);
                if lift > LIFTOFF_THRUST_RATIO * weight {
                    self.riding = None;
                }
                continue;
            }
            // Infallible: finite wind, finite thrusts.
            let _ = self.plant.set_disturbance(Disturbance {
                force_n: Vector3::zeros(),
                wind_mps: w.steady_mps
                    + self.gust
                    + self
                        .scenario
                        .gust_event
                        .map_or(Vector3::zeros(), |g| g.wind_mps(t)),
            });
            let _ = self.plant.step(thrusts, h);
            if let Some(c) = self.touch(t, &pad, thrusts.iter().all(|x| *x == 0.0)) {
                *contact = Some(c);
                self.contacts.push(c);
                if !c.on_pad {
                    // Down beside the pad: the flight ends with this tick.
                    self.sense_imu(&before, h);
                    return;
                }
                // On the pad the tick goes on, the vehicle riding on it, so
                // that the plant and its IMU stay on the lander's clock.
                self.riding = Some(c.offset_on_pad_m);
                self.ride(&pad);
                self.sense_imu(&before, h);
                continue;
            }
            self.sense_imu(&before, h);
        }
    }

    /// The IMU's view of the physics step from `before`.
    fn sense_imu(&mut self, before: &State, h: f64) {
        if let Some(imu) = &mut self.imu {
            imu.step(
                before,
                self.plant.state(),
                h,
                self.scenario.vehicle.gravity_mps2,
            );
        }
    }

    /// Holds a vehicle that is down on the pad: it moves with the pad, its
    /// skids flat on it.
    fn ride(&mut self, pad: &PlatformState) {
        let Some(offset) = self.riding else { return };
        let mut s = *self.plant.state();
        let q = s.fixed_rows::<4>(QUAT).into_owned();
        // Yaw of body x against the pad's x, kept; roll and pitch settle
        // onto the pad.
        let fwd = quat::rotation_matrix(&q).column(0).into_owned();
        let yaw = fwd[1].atan2(fwd[0]) - pad.heading_rad;
        let attitude = quat::multiply(&pad.attitude, &quat::from_euler(0.0, 0.0, yaw));
        let on_pad = quat::rotation_matrix(&pad.attitude) * Vector3::new(offset.x, offset.y, 0.0);
        let p = pad.position_m + on_pad + pad.normal() * self.scenario.gear_height_m;
        s.fixed_rows_mut::<3>(POS).copy_from(&p);
        s.fixed_rows_mut::<4>(QUAT).copy_from(&attitude);
        s.fixed_rows_mut::<3>(VEL).copy_from(&pad.velocity_at(&p));
        let body_rate = quat::rotation_matrix(&attitude).transpose() * pad.angular_velocity_radps;
        s.fixed_rows_mut::<3>(quad_model::RATE)
            .copy_from(&body_rate);
        // Infallible: a finite state with a unit quaternion.
        let _ = self.plant.set_state(s);
    }

    fn touch(&self, t: f64, pad: &PlatformState, motors_off: bool) -> Option<Contact> {
        let sc = &self.scenario;
        let s = self.plant.state();
        contact(t, s, pad, sc.gear_height_m, sc.pad_half_size_m, motors_off)
    }
}

/// Whether a vehicle in state `vehicle` at time `t` touches the pad of
/// `pad` (a square of half size `pad_half_size_m`, judged in its frame) or
/// the ground (or the sea) at zero height with its skids, `gear_height_m`
/// below its centre of mass; the contact if so. A pad that rises into the
/// skids is a contact as much as skids that come down on it; skids lifting
/// off the surface are not.
pub fn contact(
    t: f64,
    vehicle: &State,
    pad: &PlatformState,
    gear_height_m: f64,
    pad_half_size_m: f64,
    motors_off: bool,
) -> Option<Contact> {
    let p = vehicle.fixed_rows::<3>(POS).into_owned();
    let q = vehicle.fixed_rows::<4>(QUAT).into_owned();
    let skid = p - Vector3::z() * gear_height_m;
    let axes = quat::rotation_matrix(&pad.attitude);
    let normal = axes.column(2).into_owned();
    let rel = axes.transpose() * (p - pad.position_m);
    let offset = Vector2::new(rel.x, rel.y);
    let over_pad = offset.x.abs() <= pad_half_size_m && offset.y.abs() <= pad_half_size_m;
    let relative_velocity = vehicle.fixed_rows::<3>(VEL) - pad.velocity_at(&skid);
    let normal_speed = relative_velocity.dot(&normal);
    let hit_pad = over_pad && (skid - pad.position_m).dot(&normal) <= 0.0 && normal_speed <= 0.0;
    let hit_ground = skid.z <= 0.0;
    (hit_pad || hit_ground).then(|| Contact {
        time_s: t,
        offset_on_pad_m: offset,
        distance_m: offset.norm(),
        relative_velocity_mps: relative_velocity,
        normal_speed_mps: normal_speed,
        tilt_rad: quat::body_z(&q).dot(&normal).clamp(-1.0, 1.0).acos(),
        on_pad: hit_pad,
        motors_off,
    })
}
