//! Seeded random scenarios for Monte Carlo evaluation.

use nalgebra::Vector3;
use quad_model::QuadParams;

use super::{
    Actuation, DeckMotion, PlatformMotion, Rng, Scenario, SeaState, SensorSpec, SensorSuite,
    VehicleMismatch, Wind,
};

/// The ranges a random scenario is drawn from (uniformly unless said
/// otherwise). Plain data; [`ScenarioRanges::full`] and
/// [`ScenarioRanges::paper`] are the two documented sets.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioRanges {
    /// Which motions to draw from (uniformly).
    pub motions: Vec<MotionKind>,
    /// Platform cruise speed, m/s (for the figure eight: its peak speed).
    pub speed_mps: (f64, f64),
    /// Horizontal distance of the vehicle's start from the platform's, m.
    pub start_distance_m: (f64, f64),
    /// Height of the vehicle's start, m.
    pub start_height_m: (f64, f64),
    /// Position noise sigma of both position sensors, m.
    pub position_sigma_m: (f64, f64),
    /// Steady wind speed (horizontal, random direction), m/s.
    pub wind_mps: (f64, f64),
    /// Gust sigma per axis, m/s (time constant 2 s).
    pub gust_sigma_mps: (f64, f64),
    /// Latency of both position sensors, s.
    pub latency_s: (f64, f64),
    /// Linear drag of the simulated airframe (what the wind acts through), N s/m.
    pub drag_nspm: Vector3<f64>,
    /// The vehicle's nominal parameters (what the lander is configured
    /// with), drag aside.
    pub vehicle: QuadParams,
    /// The simulated vehicle drawn apart from [`Self::vehicle`].
    pub mismatch: VehicleMismatch,
    /// How the command reaches the motors (a rate loop's gains drawn apart
    /// by [`VehicleMismatch::rate_gain_scale`]).
    pub actuation: Actuation,
    /// The sensors: motion capture with [`Self::position_sigma_m`] and
    /// [`Self::latency_s`], or a suite with its own ranges.
    pub sensors: SensorSuite,
    /// The seaway of [`MotionKind::Deck`] (the ship's forward speed is
    /// [`Self::speed_mps`]).
    pub sea: SeaRanges,
}

/// The seaway and ship of [`MotionKind::Deck`], each drawn uniformly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeaRanges {
    /// Significant heave (twice its standard deviation), m.
    pub significant_heave_m: (f64, f64),
    /// Peak period of heave and pitch, s.
    pub period_s: (f64, f64),
    /// Significant pitch and roll amplitudes, deg: the largest swings of a
    /// few minutes are about 1.6 times as large.
    pub significant_tilt_deg: (f64, f64),
    /// Peak period of the roll, s.
    pub roll_period_s: (f64, f64),
    /// Height of the deck's mean level above the sea, m.
    pub deck_height_m: (f64, f64),
    /// The pad aft of the ship's centre of motion, m.
    pub pad_aft_m: (f64, f64),
}

impl SeaRanges {
    /// Calm to rough for a small vessel: significant heave 0.1 to 0.6 m,
    /// periods 3 to 12 s, pitch and roll 0 to 5 degrees significant (up to
    /// about 8 at their largest), the deck 0.8 to 1.5 m above the sea, the
    /// pad up to 4 m aft of the centre of motion.
    pub fn small_vessel() -> Self {
        Self {
            significant_heave_m: (0.1, 0.6),
            period_s: (3.0, 12.0),
            significant_tilt_deg: (0.0, 5.0),
            roll_period_s: (4.0, 12.0),
            deck_height_m: (0.8, 1.5),
            pad_aft_m: (0.0, 4.0),
        }
    }

    /// A deck under way at `speed_mps` along `heading_rad`, and its mean
    /// height, drawn from its own stream of `seed`.
    fn draw(&self, seed: u64, speed_mps: f64, heading_rad: f64) -> (DeckMotion, f64) {
        let mut r = Rng::new(seed ^ 0xDEC4_5EA5_0000_0003);
        let draw = |r: &mut Rng, (lo, hi): (f64, f64)| r.range(lo, hi.max(lo));
        let sea = SeaState {
            significant_heave_m: draw(&mut r, self.significant_heave_m),
            heave_period_s: draw(&mut r, self.period_s),
            significant_pitch_rad: draw(&mut r, self.significant_tilt_deg).to_radians(),
            pitch_period_s: draw(&mut r, self.period_s),
            significant_roll_rad: draw(&mut r, self.significant_tilt_deg).to_radians(),
            roll_period_s: draw(&mut r, self.roll_period_s),
        };
        let height = draw(&mut r, self.deck_height_m);
        let lever = Vector3::new(-draw(&mut r, self.pad_aft_m), 0.0, 0.0);
        (
            DeckMotion::draw(&sea, speed_mps, heading_rad, lever, &mut r),
            height,
        )
    }
}

/// A kind of platform motion, before its parameters are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MotionKind {
    /// [`PlatformMotion::Stationary`].
    Stationary,
    /// [`PlatformMotion::Line`], random heading.
    Line,
    /// [`PlatformMotion::Circle`], radius 2 to 5 m.
    Circle,
    /// [`PlatformMotion::FigureEight`], 4 to 6 m across.
    FigureEight,
    /// [`PlatformMotion::Turtle`], the paper's TurtleBot-like motion.
    Turtle,
    /// [`PlatformMotion::Deck`]: a ship under way, its seaway drawn from
    /// [`ScenarioRanges::sea`].
    Deck,
}

impl ScenarioRanges {
    /// Everything the simulator's library offers: all five motions at 0.1
    /// to 1.5 m/s, starts 2 to 6 m away at 1.5 to 3 m, sigma 0.01 to 0.1 m,
    /// wind up to 3 m/s with gusts up to 1 m/s on an airframe with drag,
    /// latency up to 30 ms; the paper's vehicle drawn apart from its
    /// parameters ([`VehicleMismatch::typical`]), flown through PX4's default
    /// rate loop ([`quad_model::autopilot::RateLoopConfig::default`]).
    pub fn full() -> Self {
        Self {
            motions: vec![
                MotionKind::Stationary,
                MotionKind::Line,
                MotionKind::Circle,
                MotionKind::FigureEight,
                MotionKind::Turtle,
            ],
            speed_mps: (0.1, 1.5),
            start_distance_m: (2.0, 6.0),
            start_height_m: (1.5, 3.0),
            position_sigma_m: (0.01, 0.1),
            wind_mps: (0.0, 3.0),
            gust_sigma_mps: (0.0, 1.0),
            latency_s: (0.0, 0.03),
            drag_nspm: Vector3::new(0.25, 0.25, 0.35),
            vehicle: QuadParams::paper(),
            mismatch: VehicleMismatch::typical(),
            actuation: Actuation::RateLoop(Default::default()),
            sensors: SensorSuite::Mocap,
            sea: SeaRanges::small_vessel(),
        }
    }

    /// [`Self::full`] on a ship's deck ([`MotionKind::Deck`]): under way at
    /// up to 5 m/s in a seaway from calm to rough for a small vessel
    /// ([`SeaRanges::small_vessel`]); the vehicle starts 1.5 to 3 m above the
    /// deck.
    pub fn deck() -> Self {
        Self {
            motions: vec![MotionKind::Deck],
            speed_mps: (0.0, 5.0),
            ..Self::full()
        }
    }

    /// The paper's conditions: the TurtleBot-like motion at up to 0.26 m/s,
    /// sigma = 0.1 m, no wind, no latency, the start 4 to 5 m away at 1.5 to
    /// 2.5 m (the paper's (2, 2, 2) from (4, 6, 0.1) is 4.5 m at 2 m), the
    /// paper's vehicle without drag, exactly as modelled, its rotor thrusts
    /// commanded directly.
    pub fn paper() -> Self {
        Self {
            motions: vec![MotionKind::Turtle],
            speed_mps: (0.1, 0.26),
            start_distance_m: (4.0, 5.0),
            start_height_m: (1.5, 2.5),
            position_sigma_m: (0.1, 0.1),
            wind_mps: (0.0, 0.0),
            gust_sigma_mps: (0.0, 0.0),
            latency_s: (0.0, 0.0),
            drag_nspm: Vector3::zeros(),
            vehicle: QuadParams::paper(),
            mismatch: VehicleMismatch::none(),
            actuation: Actuation::RotorThrusts,
            sensors: SensorSuite::Mocap,
            sea: SeaRanges::small_vessel(),
        }
    }

    /// A scenario drawn with `seed` (the scenario's own seed is `seed` too).
    pub fn sample(&self, seed: u64) -> Scenario {
        // A stream of its own, so that drawing the set-up does not shift the
        // flight's noise.
        let mut r = Rng::new(seed ^ 0x5EED_5CE7_A810_0001);
        let draw = |r: &mut Rng, (lo, hi): (f64, f64)| r.range(lo, hi.max(lo));
        let kind = self.motions[(r.next_u64() % self.motions.len().max(1) as u64) as usize];
        let speed = draw(&mut r, self.speed_mps);
        let heading = r.range(-std::f64::consts::PI, std::f64::consts::PI);
        let mut deck_height = 0.0;
        let platform = match kind {
            MotionKind::Stationary => PlatformMotion::Stationary,
            MotionKind::Line => PlatformMotion::Line {
                speed_mps: speed,
                heading_rad: heading,
            },
            MotionKind::Circle => PlatformMotion::Circle {
                radius_m: r.range(2.0, 5.0),
                speed_mps: speed,
            },
            MotionKind::FigureEight => {
                // Peak speed of the lemniscate x = a sin(wt), y = a/2 sin(2wt)
                // is a w sqrt(2) at its centre crossing.
                let size = r.range(4.0, 6.0);
                let w = speed / (0.5 * size * 2f64.sqrt());
                PlatformMotion::FigureEight {
                    size_m: size,
                    period_s: std::f64::consts::TAU / w,
                }
            }
            MotionKind::Turtle => PlatformMotion::turtle(speed),
            MotionKind::Deck => {
                let (deck, height) = self.sea.draw(seed, speed, heading);
                deck_height = height;
                PlatformMotion::Deck(deck)
            }
        };
        // A ground platform's pad 0.1 m up; a deck's centre of motion at its mean height.
        let platform_z = if kind == MotionKind::Deck {
            deck_height
        } else {
            0.1
        };
        let platform_start = Vector3::new(4.0, 6.0, platform_z);
        let d = draw(&mut r, self.start_distance_m);
        let bearing = r.range(-std::f64::consts::PI, std::f64::consts::PI);
        let vehicle_start = Vector3::new(
            platform_start.x + d * bearing.cos(),
            platform_start.y + d * bearing.sin(),
            deck_height + draw(&mut r, self.start_height_m),
        );
        let sigma = draw(&mut r, self.position_sigma_m);
        let latency = draw(&mut r, self.latency_s);
        let sensor = SensorSpec {
            latency_s: latency,
            ..SensorSpec::gaussian(sigma)
        };
        let wind_speed = draw(&mut r, self.wind_mps);
        let wind_dir = r.range(-std::f64::consts::PI, std::f64::consts::PI);
        let wind = Wind {
            steady_mps: Vector3::new(
                wind_speed * wind_dir.cos(),
                wind_speed * wind_dir.sin(),
                0.0,
            ),
            gust_sigma_mps: draw(&mut r, self.gust_sigma_mps),
            gust_time_constant_s: 2.0,
        };
        let mut nominal = self.vehicle.clone();
        nominal.drag_coefficient_nspm = self.drag_nspm;
        let vehicle = self.mismatch.draw(&nominal, &mut r);
        let actuation = match self.actuation {
            Actuation::RotorThrusts => Actuation::RotorThrusts,
            Actuation::RateLoop(c) => Actuation::RateLoop(self.mismatch.draw_rate_loop(&c, &mut r)),
        };
        let mut scenario = Scenario {
            seed,
            vehicle,
            actuation,
            vehicle_start_m: vehicle_start,
            platform,
            platform_start_m: platform_start,
            wind,
            vehicle_position: sensor,
            vehicle_attitude: SensorSpec {
                latency_s: latency,
                ..SensorSpec::gaussian(0.01)
            },
            platform_position: sensor,
            ..Scenario::paper_like(seed)
        };
        self.sensors.fit(&mut scenario, &mut r);
        scenario
    }
}

/// Adds a random mix of faults to `scenario` (each with probability 0.35,
/// at least one), drawn with `seed`, and names them:
/// platform measurements lost for 0.2 to 1 s; vehicle measurements lost
/// for 0.1 to 0.3 s; 10-sigma outliers in 1 % of position samples; a noise
/// burst (sigma x 5 for 2 s); a gust of up to 4 m/s; one rotor losing 20 %
/// of its thrust; the platform braking or accelerating at 2 m/s^2 during the
/// descent; latency of 30 to 50 ms.
pub fn with_random_faults(mut s: Scenario, seed: u64) -> (Scenario, Vec<&'static str>) {
    use super::{GustEvent, NoiseSigma, PlatformEvent, RotorFault};
    let mut r = Rng::new(seed ^ 0xFA17_FA17_0000_0002);
    let mut names = Vec::new();
    while names.is_empty() {
        let mut pick = |r: &mut Rng, name| {
            let on = r.chance(0.35);
            if on {
                names.push(name);
            }
            on
        };
        if pick(&mut r, "platform dropout") {
            let at = r.range(3.0, 20.0);
            s.platform_position.blackout_s = Some((at, at + r.range(0.2, 1.0)));
        }
        if pick(&mut r, "vehicle dropout") {
            let at = r.range(3.0, 20.0);
            s.vehicle_position.blackout_s = Some((at, at + r.range(0.1, 0.3)));
        }
        if pick(&mut r, "outliers") {
            for sensor in [&mut s.vehicle_position, &mut s.platform_position] {
                sensor.outlier_probability = 0.01;
                sensor.outlier_magnitude = 10.0 * sensor.sigma.at(0.0, 0.0);
            }
        }
        if pick(&mut r, "noise burst") {
            let at = r.range(3.0, 20.0);
            for sensor in [&mut s.vehicle_position, &mut s.platform_position] {
                sensor.sigma = NoiseSigma::Burst {
                    base: sensor.sigma.at(0.0, 0.0),
                    factor: 5.0,
                    from_s: at,
                    to_s: at + 2.0,
                };
            }
        }
        if pick(&mut r, "gust") {
            let dir = r.range(-std::f64::consts::PI, std::f64::consts::PI);
            let peak = r.range(1.0, 4.0);
            s.gust_event = Some(GustEvent {
                at_s: r.range(3.0, 20.0),
                duration_s: r.range(1.0, 3.0),
                peak_mps: Vector3::new(peak * dir.cos(), peak * dir.sin(), 0.0),
            });
        }
        if pick(&mut r, "rotor loss") {
            s.rotor_fault = Some(RotorFault {
                at_s: r.range(2.0, 20.0),
                rotor: (r.next_u64() % 4) as usize,
                efficiency: 0.8,
            });
        }
        if pick(&mut r, "platform speed change") {
            s.platform_event = Some(PlatformEvent {
                after_descent_s: r.range(0.0, 1.2),
                accel_mps2: if r.chance(0.5) { -2.0 } else { 2.0 },
            });
        }
        if pick(&mut r, "latency") {
            let l = r.range(0.03, 0.05);
            s.vehicle_position.latency_s = l;
            s.vehicle_attitude.latency_s = l;
            s.platform_position.latency_s = l;
        }
    }
    (s, names)
}
