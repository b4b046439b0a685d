//! One Monte Carlo trial: a scenario drawn from a seed, flown with
//! [`LanderConfig::robust`] and judged. The `monte_carlo` example fans
//! trials out on its cores and the Python package on whatever engine a
//! user runs (Ray, Dask); both judge by this one definition.

use landing::{LanderConfig, Phase};

use crate::{
    Actuation, Contact, NoiseSigma, RateLoopConfig, Scenario, ScenarioRanges, SensorSuite,
    SimResult, Simulation, VehicleMismatch,
};

/// Largest relative speed at contact of a success, m/s: a firm landing on skids.
pub const MAX_SPEED_MPS: f64 = 1.0;
/// Largest tilt at contact of a success, deg.
pub const MAX_TILT_DEG: f64 = 10.0;
/// With faults: speed relative to the pad along its normal (vertical on a
/// level pad) above which a contact is unsafe, m/s.
pub const UNSAFE_VERTICAL_MPS: f64 = 0.5;
/// With faults: tilt above which a contact is unsafe, deg.
pub const UNSAFE_TILT_DEG: f64 = 30.0;
/// Without a deadline: the NMPC's time limit, s (no tick comes near it).
pub const NO_DEADLINE_S: f64 = 1e3;

/// How a trial's command reaches the motors.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum Drive {
    /// Through PX4's default rate loop (`RateLoopConfig::default`).
    RateLoop,
    /// Rotor thrusts straight to the motors.
    RotorThrusts,
}

impl Drive {
    /// Its name on a command line (`--actuation rate-loop`).
    pub fn name(&self) -> &'static str {
        match self {
            Drive::RateLoop => "rate-loop",
            Drive::RotorThrusts => "rotor-thrusts",
        }
    }
}

/// What a trial flies, beside its seed. Plain data; the default is a
/// trial of the full range ([`ScenarioRanges::full`]) with the NMPC's
/// deadline on.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct TrialSpec {
    /// The paper's conditions ([`ScenarioRanges::paper`]) instead of the full range.
    pub paper: bool,
    /// A ship's deck ([`ScenarioRanges::deck`]) instead of the full range
    /// (before [`Self::paper`]).
    pub deck: bool,
    /// A random mix of faults ([`crate::with_random_faults`]).
    pub faults: bool,
    /// A platform velocity sensor of this sigma, m/s, and the lander told so.
    pub platform_velocity_sigma_mps: Option<f64>,
    /// A platform attitude and angular-velocity sensor of this sigma, rad
    /// (and rad/s), and the lander told so (a deck's: with
    /// [`landing::estimator::EstimatorConfig::deck`]).
    pub platform_attitude_sigma_rad: Option<f64>,
    /// Lift the NMPC's wall-clock limit (to [`NO_DEADLINE_S`]), so that the
    /// outcome does not depend on the machine's load.
    pub no_deadline: bool,
    /// The NMPC's QP time limit, s, instead of the default: a tighter one
    /// stands for a slower computer.
    pub qp_time_limit_s: Option<f64>,
    /// How the command reaches the motors, instead of the ranges' own.
    pub actuation: Option<Drive>,
    /// The simulated vehicle exactly as the lander's model of it.
    pub nominal_vehicle: bool,
    /// The sensors ([`ScenarioRanges::sensors`]); default motion capture.
    pub sensors: SensorSuite,
}

/// Tells the estimator the scenario's camera (its noise's growth with the
/// range) and rangefinder (noise, range, the pad's size).
fn tell_relative_sensors(e: &mut landing::estimator::EstimatorConfig, scenario: &Scenario) {
    if let Some(c) = scenario.camera
        && let NoiseSigma::DistanceRamp {
            near, far, far_m, ..
        } = c.sensor.sigma
    {
        e.camera.sigma_m = near;
        e.camera.sigma_per_m = (far - near) / far_m;
    }
    if let Some(r) = scenario.rangefinder {
        if let NoiseSigma::Constant(sigma) = r.sensor.sigma {
            e.rangefinder.sigma_m = sigma;
        }
        e.rangefinder.max_range_m = r.max_range_m;
        e.rangefinder.pad_half_size_m = scenario.pad_half_size_m;
    }
}

/// One trial's outcome and figures.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Trial {
    /// Its seed.
    pub seed: u64,
    /// What was flown, in words ([`describe`]).
    pub scenario: String,
    /// `success`, `hard`, `tilted`, `off-pad`, `not-landed`, `aborted`,
    /// `timeout`, `error`; with faults `landed`, `aborted safely`, `unsafe`.
    pub outcome: String,
    /// Distance from the pad's centre at contact, m.
    pub touchdown_error_m: Option<f64>,
    /// Relative speed at contact, m/s.
    pub rel_speed_mps: Option<f64>,
    /// Tilt at contact, deg.
    pub tilt_deg: Option<f64>,
    /// Contact time less the prescribed touchdown time, s.
    pub time_error_s: Option<f64>,
    /// Speed relative to the pad at contact along its normal (its
    /// vertical on a level pad; negative closing), m/s.
    pub vertical_speed_mps: Option<f64>,
    /// Go-arounds flown.
    pub go_arounds: u32,
    /// The faults injected.
    pub faults: Vec<String>,
    /// Contact point on the pad (forward, left), m.
    #[cfg_attr(feature = "serde", serde(default))]
    pub offset_m: Option<(f64, f64)>,
    /// Every NMPC tick's time, ms.
    #[cfg_attr(feature = "serde", serde(skip))]
    pub solve_ms: Vec<f64>,
}

impl Trial {
    /// Whether the vehicle landed.
    pub fn landed(&self) -> bool {
        self.outcome == "success" || self.outcome == "landed"
    }
}

impl TrialSpec {
    /// The `monte_carlo` flags that fly this trial (beside `--trials` and `--seed`).
    pub fn flags(&self) -> String {
        let mut f = String::new();
        if self.deck {
            f += " --scenario deck";
        } else if self.paper {
            f += " --scenario paper";
        }
        if self.faults {
            f += " --faults";
        }
        if let Some(sigma) = self.platform_velocity_sigma_mps {
            f += &format!(" --platform-velocity {sigma}");
        }
        if let Some(sigma) = self.platform_attitude_sigma_rad {
            f += &format!(" --platform-attitude {sigma}");
        }
        if self.no_deadline {
            f += " --no-deadline";
        }
        if let Some(limit) = self.qp_time_limit_s {
            f += &format!(" --qp-time-limit-ms {}", limit * 1e3);
        }
        if let Some(d) = self.actuation {
            f += &format!(" --actuation {}", d.name());
        }
        if self.nominal_vehicle {
            f += " --nominal-vehicle";
        }
        if self.sensors != SensorSuite::Mocap {
            f += &format!(" --sensors {}", self.sensors.name());
        }
        f
    }

    /// The scenario of `seed` and the names of the faults it carries.
    pub fn scenario(&self, seed: u64) -> (Scenario, Vec<String>) {
        let mut ranges = if self.deck {
            ScenarioRanges::deck()
        } else if self.paper {
            ScenarioRanges::paper()
        } else {
            ScenarioRanges::full()
        };
        match self.actuation {
            Some(Drive::RateLoop) => {
                ranges.actuation = Actuation::RateLoop(RateLoopConfig::default())
            }
            Some(Drive::RotorThrusts) => ranges.actuation = Actuation::RotorThrusts,
            None => {}
        }
        if self.nominal_vehicle {
            ranges.mismatch = VehicleMismatch::none();
        }
        ranges.sensors = self.sensors;
        let mut scenario = ranges.sample(seed);
        let mut faults = Vec::new();
        if self.faults {
            let (s, f) = crate::with_random_faults(scenario, seed);
            scenario = s;
            faults = f.into_iter().map(String::from).collect();
        }
        // After the faults: the velocity shares the platform link they may degrade.
        if let Some(sigma) = self.platform_velocity_sigma_mps {
            scenario.platform_velocity = Some(scenario.platform_velocity_sensor(sigma));
        }
        if let Some(sigma) = self.platform_attitude_sigma_rad {
            let (attitude, rates) = scenario.platform_attitude_sensors(sigma);
            scenario.platform_attitude = Some(attitude);
            scenario.platform_rates = Some(rates);
        }
        (scenario, faults)
    }

    /// `base` as this trial flies it over `scenario`: the deadline, and
    /// what the lander is told of the sensors (their latency, as PX4's
    /// `EKF2_EV_DELAY`, the vehicle's largest as the fusion horizon, the
    /// platform's beyond it as the shift, the platform velocity sensor's
    /// noise, and the ground's height as the floor).
    pub fn config(&self, base: LanderConfig, scenario: &Scenario) -> LanderConfig {
        let mut config = base;
        if self.no_deadline {
            config.solver_time_limit_s = NO_DEADLINE_S;
            config.tick_time_limit_s = NO_DEADLINE_S;
        }
        if let Some(limit) = self.qp_time_limit_s {
            config.solver_time_limit_s = limit;
        }
        if let Some(NoiseSigma::Constant(sigma)) = scenario.platform_velocity.map(|s| s.sigma) {
            config.estimator.platform_velocity_sigma_mps = sigma;
        }
        if let (Some(deck), Some(NoiseSigma::Constant(sigma))) = (
            config.estimator.deck.as_mut(),
            scenario.platform_attitude.map(|s| s.sigma),
        ) {
            deck.attitude_sigma_rad = sigma;
            deck.angular_rate_sigma_radps = sigma;
        }
        // A slow platform link is lost only after about two of its intervals
        // without a sample.
        let link = scenario.platform_position;
        config.abort.platform_timeout_s = config
            .abort
            .platform_timeout_s
            .max(2.0 / link.rate_hz + link.latency_jitter_s);
        // The simulator's ground and sea lie at zero height.
        config.floor = Some(landing::config::FloorConfig::default());
        config.estimator.measurement_delay_s = scenario.vehicle_position.latency_s;
        // The filter as far behind as the vehicle's sensors; the platform's
        // later samples shifted to it, however late they come.
        config.estimator.fusion_horizon_s = scenario.vehicle_latency_s();
        let shift = scenario.platform_latency_s() - config.estimator.fusion_horizon_s;
        config.estimator.max_platform_shift_s = config
            .estimator
            .max_platform_shift_s
            .max(shift + config.control_period_s)
            .min(landing::estimator::MAX_MEASUREMENT_DELAY_S);
        if let Some(imu) = scenario.imu {
            config = config.with_imu(imu.lander_config());
        }
        tell_relative_sensors(&mut config.estimator, scenario);
        // Position sensors noisier than the configured sigma: the lander is
        // told their figure (a user knows a GNSS receiver's).
        let e = &mut config.estimator;
        for (configured, sensor) in [
            (&mut e.vehicle_position_sigma_m, scenario.vehicle_position),
            (&mut e.platform_position_sigma_m, scenario.platform_position),
        ] {
            if let NoiseSigma::Constant(sigma) = sensor.sigma {
                *configured = configured.max(sigma);
            }
        }
        config
    }

    /// The trial of `seed`, flown with [`LanderConfig::robust`] and judged.
    pub fn fly(&self, seed: u64) -> Trial {
        self.fly_with(LanderConfig::robust(), seed)
    }

    /// The trial of `seed`, flown with `base` (as [`Self::config`] adapts it)
    /// and judged. A configuration the lander refuses is an `error` outcome.
    pub fn fly_with(&self, base: LanderConfig, seed: u64) -> Trial {
        let (scenario, faults) = self.scenario(seed);
        let config = self.config(base, &scenario);
        let name = describe(&scenario);
        match Simulation::new(config, scenario).and_then(|sim| sim.run()) {
            Ok(r) => judge(seed, name, &r, faults),
            Err(e) => Trial {
                seed,
                scenario: format!("{name} (error: {e})"),
                outcome: "error".into(),
                touchdown_error_m: None,
                rel_speed_mps: None,
                tilt_deg: None,
                time_error_s: None,
                vertical_speed_mps: None,
                go_arounds: 0,
                faults,
                offset_m: None,
                solve_ms: Vec::new(),
            },
        }
    }
}

/// The outcome of a flight. Every contact counts, not only the last: a
/// hard first contact that bounces and settles is still a hard contact.
/// The figures are the unsafe contact's, or the final landing's.
fn judge(seed: u64, scenario: String, r: &SimResult, faults: Vec<String>) -> Trial {
    let unsafe_contact = |c: &Contact| {
        !c.on_pad
            || c.normal_speed_mps.abs() > UNSAFE_VERTICAL_MPS
            || c.tilt_rad.to_degrees() > UNSAFE_TILT_DEG
    };
    let first_unsafe = r.contacts.iter().copied().find(|c| unsafe_contact(c));
    let c = first_unsafe.or(r.contact);
    let fault_outcome = match c {
        Some(_) if first_unsafe.is_some() => "unsafe",
        Some(_) if r.final_phase == Phase::Landed => "landed",
        _ => "aborted safely",
    };
    let outcome = match c {
        _ if !faults.is_empty() => fault_outcome,
        None if r.final_phase == Phase::Hold => "aborted",
        None => "timeout",
        Some(c) if !c.on_pad => "off-pad",
        Some(c) if c.relative_velocity_mps.norm() > MAX_SPEED_MPS => "hard",
        Some(c) if c.tilt_rad.to_degrees() > MAX_TILT_DEG => "tilted",
        Some(_) if r.final_phase != Phase::Landed => "not-landed",
        Some(_) => "success",
    };
    Trial {
        seed,
        scenario,
        outcome: outcome.into(),
        touchdown_error_m: c.map(|c| c.distance_m),
        rel_speed_mps: c.map(|c| c.relative_velocity_mps.norm()),
        tilt_deg: c.map(|c| c.tilt_rad.to_degrees()),
        time_error_s: c.zip(r.prescribed_touchdown_s).map(|(c, t)| c.time_s - t),
        vertical_speed_mps: c.map(|c| c.normal_speed_mps),
        go_arounds: r.log.last().map_or(0, |x| x.output.telemetry.go_arounds),
        faults,
        offset_m: c.map(|c| (c.offset_on_pad_m.x, c.offset_on_pad_m.y)),
        solve_ms: r.solve_times_s().iter().map(|s| s * 1e3).collect(),
    }
}

/// The scenario in words: platform motion and speed, noise, wind,
/// latency, actuation and mass.
pub fn describe(s: &Scenario) -> String {
    use crate::NoiseSigma as N;
    use crate::PlatformMotion as M;
    let speed = match s.platform {
        M::Stationary => 0.0,
        M::Line { speed_mps, .. } | M::Circle { speed_mps, .. } | M::Turtle { speed_mps, .. } => {
            speed_mps
        }
        M::FigureEight { size_m, period_s } => {
            0.5 * size_m * 2f64.sqrt() * std::f64::consts::TAU / period_s
        }
        M::Deck(d) => d.speed_mps,
    };
    let sea = match s.platform {
        M::Deck(d) => format!(
            " (heave {:.2} m, pitch {:.1} deg, roll {:.1} deg)",
            d.heave.significant(),
            d.pitch.significant().to_degrees(),
            d.roll.significant().to_degrees()
        ),
        _ => String::new(),
    };
    let sigma = match s.vehicle_position.sigma {
        N::Constant(v) => format!("{v:.3} m"),
        N::Step {
            before,
            at_s,
            after,
        } => format!("{before:.3} m, {after:.3} from {at_s:.1} s"),
        N::Burst {
            base,
            factor,
            from_s,
            to_s,
        } => format!("{base:.3} m, x{factor:.0} over {from_s:.1}-{to_s:.1} s"),
        N::DistanceRamp { near, far, .. } => format!("{near:.3}-{far:.3} m with distance"),
    };
    let actuation = match s.actuation {
        Actuation::RotorThrusts => String::from("rotor thrusts"),
        Actuation::RateLoop(c) => format!("rate loop {:.0} ms", c.time_constant_s() * 1e3),
    };
    let platform_link = match s.platform_position.latency_s {
        l if l == s.vehicle_position.latency_s => String::new(),
        l => format!(
            " (platform {:.0} Hz, {:.0}+{:.0} ms)",
            s.platform_position.rate_hz,
            l * 1e3,
            s.platform_position.latency_jitter_s * 1e3
        ),
    };
    format!(
        "{} {:.2} m/s{sea}, sigma {}, wind {:.1} m/s, latency {:.0} ms{platform_link}, {actuation}, mass {:.2} kg",
        s.platform.name(),
        speed,
        sigma,
        s.wind.steady_mps.norm(),
        s.vehicle_position.latency_s * 1e3,
        s.vehicle.mass_kg,
    )
}
