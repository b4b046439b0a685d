//! Closed-loop landings in the simulator: the default lander lands on every
//! platform motion of the library, recovers from a platform blackout
//! and from a noise burst during the descent by going around, and flies
//! the same flight for the same seed.

use landing::config::DescentConfig;
use landing::{AbortReason, LanderConfig, Phase};
use landing_sim::{
    Actuation, PlatformMotion, RateLoopConfig, Scenario, SimResult, Simulation, Wind,
};
use nalgebra::Vector3;

/// Touchdown bounds every landing here must meet. The pad is 0.5 m square:
/// 0.2 m from its centre leaves the skids on it; 1 m/s and 10 deg are a
/// firm but undamaged landing for a 2.3 kg vehicle on skids.
const MAX_DISTANCE_M: f64 = 0.2;
const MAX_RELATIVE_SPEED_MPS: f64 = 1.0;
const MAX_TILT_DEG: f64 = 10.0;

/// The default configuration, except that the QP's wall-clock limit is
/// lifted: test builds are unoptimised and share the machine, and a timing
/// fallback would test the machine, not the lander.
fn config() -> LanderConfig {
    {
        let mut c = LanderConfig::default();
        c.solver_time_limit_s = 1.0;
        c.tick_time_limit_s = 1.0;
        c
    }
}

fn fly(scenario: Scenario) -> SimResult {
    fly_with(config(), scenario)
}

/// [`LanderConfig::robust`] for platforms that keep turning and for wind:
/// with the default constant-velocity model the vehicle trails a 0.8 m/s,
/// 2 m circle by about 0.25 m (the prediction runs straight while the
/// platform turns) and never settles enough to descend.
fn robust() -> LanderConfig {
    {
        let mut c = LanderConfig::robust();
        c.solver_time_limit_s = 1.0;
        c.tick_time_limit_s = 1.0;
        c
    }
}

fn fly_with(config: LanderConfig, scenario: Scenario) -> SimResult {
    Simulation::new(config, scenario)
        .expect("valid set-up")
        .run()
        .expect("the flight runs")
}

/// How far above its flare's start the vehicle truly was when the flare of
/// the descent with touchdown time `t_c` began, m.
fn flare_lag_m(r: &SimResult, t_c: f64) -> f64 {
    let d = DescentConfig::default();
    let t_f = t_c - d.flare_time_s();
    let row = r
        .log
        .iter()
        .find(|row| row.time_s >= t_f)
        .expect("the flight reached the flare");
    row.vehicle[2] - row.platform.position_m[2] - d.gear_height_m - d.flare_height_m
}

fn assert_landed(name: &str, r: &SimResult) {
    let c = r
        .contact
        .unwrap_or_else(|| panic!("{name}: no contact; phases {:?}", r.phases));
    assert!(
        r.landed_on_pad(),
        "{name}: not landed on the pad: {c:?}, phases {:?}",
        r.phases
    );
    assert!(c.distance_m < MAX_DISTANCE_M, "{name}: {c:?}");
    assert!(
        c.relative_velocity_mps.norm() < MAX_RELATIVE_SPEED_MPS,
        "{name}: {c:?}"
    );
    assert!(c.tilt_rad.to_degrees() < MAX_TILT_DEG, "{name}: {c:?}");
    // Fixed time: the contact instant is as certain as the height above the
    // pad divided by the final sink rate. With 0.1 m measurement noise the
    // estimated relative height is uncertain by 2-3 cm (1 sigma), at the
    // 0.2 m/s sink rate about 0.15 s: 0.35 s is beyond two sigma. A vehicle
    // that starts its flare above it (a gust) sinks from there at the sink
    // rate: it may be later by exactly that lag over the sink rate.
    let t_c = r.prescribed_touchdown_s.expect("a descent was flown");
    let late_s = flare_lag_m(r, t_c).max(0.0) / DescentConfig::default().sink_rate_mps;
    assert!(
        (-0.35..0.35 + late_s).contains(&(c.time_s - t_c)),
        "{name}: contact {} s, prescribed {t_c} s, flare started {late_s} s late",
        c.time_s
    );
    // Never NaN, and the NMPC solved every tick it ran.
    for row in &r.log {
        assert!(row.output.command.thrust_n.is_finite());
        assert!(
            !matches!(
                row.output.telemetry.solver.status,
                Some(nmpc::TickStatus::Fallback(_))
            ),
            "{name}: NMPC fell back at {}",
            row.time_s
        );
    }
}

#[test]
fn lands_on_a_parked_platform() {
    assert_landed(
        "stationary",
        &fly(Scenario::with_motion(11, PlatformMotion::Stationary)),
    );
}

#[test]
fn lands_on_a_platform_driving_straight() {
    let motion = PlatformMotion::Line {
        speed_mps: 0.5,
        heading_rad: 0.4,
    };
    assert_landed("line 0.5 m/s", &fly(Scenario::with_motion(12, motion)));
}

#[test]
fn lands_on_a_fast_platform() {
    let motion = PlatformMotion::Line {
        speed_mps: 1.5,
        heading_rad: -0.3,
    };
    assert_landed("line 1.5 m/s", &fly(Scenario::with_motion(13, motion)));
}

#[test]
fn lands_on_a_circling_platform() {
    let motion = PlatformMotion::Circle {
        radius_m: 2.0,
        speed_mps: 0.8,
    };
    assert_landed(
        "circle",
        &fly_with(robust(), Scenario::with_motion(14, motion)),
    );
}

#[test]
fn lands_on_a_figure_eight() {
    let motion = PlatformMotion::FigureEight {
        size_m: 4.0,
        period_s: 20.0,
    };
    assert_landed(
        "figure eight",
        &fly_with(robust(), Scenario::with_motion(15, motion)),
    );
}

#[test]
fn lands_on_the_papers_turtlebot_motion() {
    assert_landed("turtle", &fly(Scenario::paper_like(16)));
}

#[test]
fn the_robust_configuration_lands_on_the_papers_motion_too() {
    assert_landed(
        "robust turtle",
        &fly_with(robust(), Scenario::paper_like(20)),
    );
}

/// Through an autopilot's rate loop, mixer and motors instead of rotor
/// thrusts straight to the motors: PX4's default loop (time constant
/// 0.04 s, the lander's default model of it) on a circling platform, and
/// a loop ten times slower than the control period, 0.1 s, told to the
/// lander, on a driving one.
#[test]
fn lands_through_an_autopilots_rate_loop() {
    let circle = PlatformMotion::Circle {
        radius_m: 2.0,
        speed_mps: 0.8,
    };
    let mut s = Scenario::with_motion(14, circle);
    s.actuation = Actuation::RateLoop(RateLoopConfig::default());
    assert_landed("PX4 default rate loop, circle", &fly_with(robust(), s));
    let line = PlatformMotion::Line {
        speed_mps: 0.5,
        heading_rad: 0.4,
    };
    let mut s = Scenario::with_motion(12, line);
    s.actuation = Actuation::RateLoop(RateLoopConfig::with_time_constant(0.1));
    let mut c = robust();
    c.rate_loop.time_constant_s = 0.1;
    assert_landed("rate loop 0.1 s, line", &fly_with(c, s));
}

/// A 0.5 kg vehicle built from its mass, arm length and rotor thrust, at
/// thrust-to-weight 1.5 (barely more than it needs to descend) and 12
/// (hovering at an eighth of its range), lands through PX4's default rate
/// loop with the robust configuration for that vehicle and nothing else
/// changed.
#[test]
fn lands_vehicles_of_any_thrust_to_weight() {
    let line = PlatformMotion::Line {
        speed_mps: 0.5,
        heading_rad: 0.3,
    };
    for tw in [1.5, 12.0] {
        let v = quad_model::QuadParams::builder(0.5, 0.17, tw * 0.5 * 9.81 / 4.0)
            .build()
            .expect("a vehicle");
        let mut s = Scenario::with_motion(31, line);
        s.vehicle = v.clone();
        s.actuation = Actuation::RateLoop(RateLoopConfig::default());
        let c = robust().with_vehicle(v);
        assert_landed(&format!("thrust-to-weight {tw}"), &fly_with(c, s));
    }
}

/// Until the lander's first command (here the platform's first fix, 0.8 s
/// late) the autopilot hovers on its own: at the throttle its thrust
/// model and the motors' curve turn into the vehicle's weight, whatever
/// the two curves are. A throttle linear in thrust sinks this vehicle
/// (motors' factor 0.6 under the autopilot's 0.3) at 1.5 m/s^2.
#[test]
fn the_autopilot_hovers_until_the_first_command() {
    let mut s = Scenario::paper_like(5);
    s.vehicle.thrust_model_factor = 0.6;
    s.actuation = Actuation::RateLoop(RateLoopConfig::default());
    s.platform_position.latency_s = 0.8;
    s.max_time_s = 1.0;
    let r = fly_with(robust(), s.clone());
    let first = r.log.first().expect("the lander commanded");
    assert!(first.time_s > 0.75, "first command at {} s", first.time_s);
    let climb_mps = first.vehicle[quad_model::VEL + 2];
    assert!(
        climb_mps.abs() < 0.05,
        "{climb_mps} m/s at {} s",
        first.time_s
    );
    let height_m = first.vehicle[2] - s.vehicle_start_m[2];
    assert!(height_m.abs() < 0.02, "{height_m} m");
}

/// A descent the vehicle may not fly (here: a tilt limit no turning
/// platform can be followed under) is never started, and the telemetry
/// says which limit refused it.
#[test]
fn a_refused_descent_says_why() {
    let circle = PlatformMotion::Circle {
        radius_m: 2.0,
        speed_mps: 0.8,
    };
    let mut s = Scenario::with_motion(14, circle);
    s.max_time_s = 15.0;
    let mut c = robust();
    c.descent.tilt_max_rad = 0.01;
    let r = fly_with(c, s);
    assert!(
        r.phases.iter().all(|(_, p)| *p != Phase::Descend),
        "{:?}",
        r.phases
    );
    let t = r.log.last().expect("a flight").output.telemetry;
    // Each completed dwell tries once more, and is refused once more.
    assert!(t.descent_refusals >= 2, "{}", t.descent_refusals);
    match t.descent_refusal {
        Some(mjt::Verdict::Infeasible(v)) => assert_eq!(v.limit, mjt::Limit::Tilt),
        other => panic!("refusal {other:?}"),
    }
}

#[test]
fn lands_in_gusty_wind_with_an_unmodelled_drag() {
    let mut s = Scenario::paper_like(17);
    s.vehicle.drag_coefficient_nspm = Vector3::new(0.25, 0.25, 0.35);
    s.wind = Wind {
        steady_mps: Vector3::new(2.0, -1.0, 0.0),
        gust_sigma_mps: 1.0,
        gust_time_constant_s: 2.0,
    };
    assert_landed("wind", &fly_with(robust(), s));
}

#[test]
fn lands_through_latency_dropouts_outliers_and_growing_noise() {
    use landing_sim::NoiseSigma;
    let mut s = Scenario::paper_like(21);
    for sensor in [&mut s.vehicle_position, &mut s.platform_position] {
        sensor.latency_s = 0.02;
        sensor.dropout_probability = 0.1;
        sensor.outlier_probability = 0.01;
        sensor.outlier_magnitude = 1.0;
    }
    // The platform seen by a camera: noisier far away.
    s.platform_position.sigma = NoiseSigma::DistanceRamp {
        near: 0.02,
        far: 0.2,
        near_m: 1.0,
        far_m: 5.0,
    };
    // The samples are stamped: the filter must run as far behind as they come.
    let mut config = robust();
    config.estimator.fusion_horizon_s = 0.02;
    let r = fly_with(config, s);
    assert_landed("sensor faults", &r);
    // The gate saw the outliers.
    let rejected = r
        .log
        .iter()
        .filter(|x| x.output.telemetry.rejected.any())
        .count();
    assert!(rejected > 0, "no measurement was gated");
}

/// When a flight first descends, s.
fn first_descent_s(r: &SimResult) -> f64 {
    r.phases
        .iter()
        .find(|(_, p)| *p == Phase::Descend)
        .map(|(t, _)| *t)
        .expect("the clean flight descends")
}

#[test]
fn a_platform_blackout_during_the_descent_is_a_go_around() {
    // Find when the undisturbed flight descends, then blind the platform
    // sensor for a second from just after that.
    let descent = first_descent_s(&fly(Scenario::paper_like(18)));
    let mut s = Scenario::paper_like(18);
    s.platform_position.blackout_s = Some((descent + 0.2, descent + 1.2));
    let r = fly(s);
    let reasons: Vec<_> = r
        .log
        .iter()
        .filter_map(|x| x.output.telemetry.last_abort)
        .collect();
    assert!(
        reasons.contains(&AbortReason::PlatformLost),
        "phases {:?}",
        r.phases
    );
    let phases: Vec<Phase> = r.phases.iter().map(|(_, p)| *p).collect();
    assert!(phases.contains(&Phase::GoAround), "phases {phases:?}");
    assert!(r.log.last().unwrap().output.telemetry.go_arounds >= 1);
    assert_landed("after the blackout", &r);
}

#[test]
fn a_noise_burst_during_the_descent_is_a_go_around() {
    // As above, but both position sensors get five times noisier for 2 s
    // from just after the descent starts: the adapted noise outgrows
    // `TouchdownConfig::max_noise_ratio` and the descent goes around, and
    // no descent starts again until the noise estimate is back down.
    use landing_sim::NoiseSigma;
    let descent = first_descent_s(&fly_with(robust(), Scenario::paper_like(18)));
    let mut s = Scenario::paper_like(18);
    let burst = (descent + 0.2, descent + 2.2);
    for sensor in [&mut s.vehicle_position, &mut s.platform_position] {
        sensor.sigma = NoiseSigma::Burst {
            base: sensor.sigma.at(0.0, 0.0),
            factor: 5.0,
            from_s: burst.0,
            to_s: burst.1,
        };
    }
    let config = robust();
    let r = fly_with(config.clone(), s);
    let abort = r
        .log
        .iter()
        .find(|x| x.output.telemetry.last_abort.is_some())
        .expect("the descent was abandoned");
    assert_eq!(
        abort.output.telemetry.last_abort,
        Some(AbortReason::NoisyMeasurements),
        "phases {:?}",
        r.phases
    );
    assert!(abort.time_s < burst.1, "aborted at {} s", abort.time_s);
    // Every later descent starts on a noise estimate under the ratio.
    let ratio = config.touchdown.max_noise_ratio;
    let e = config.estimator;
    for (t, _) in r
        .phases
        .iter()
        .filter(|(t, p)| *p == Phase::Descend && *t > descent)
    {
        let row = r.log.iter().find(|x| x.time_s >= *t).unwrap();
        let n = row.output.telemetry.noise;
        assert!(n.vehicle_position_sigma_m.max() <= ratio * e.vehicle_position_sigma_m);
        assert!(n.platform_position_sigma_m.max() <= ratio * e.platform_position_sigma_m);
    }
    assert_landed("after the burst", &r);
}

/// Receivers that report each fix at 0.6 of its real noise (1 cm, told
/// 6 mm): the adapted noise is then over `max_noise_ratio` times the
/// reports, but at a centimetre it is under `min_noisy_sigma_m`, and the
/// descent starts; judged on the ratio alone it never would.
#[test]
fn optimistic_reports_of_small_noise_do_not_hold_the_descent() {
    use landing_sim::NoiseSigma;
    let mut s = Scenario::paper_like(21);
    for sensor in [&mut s.vehicle_position, &mut s.platform_position] {
        sensor.sigma = NoiseSigma::Constant(0.01);
        sensor.accuracy_report = Some(0.6);
    }
    let r = fly_with(robust(), s.clone());
    assert_landed("on optimistic reports", &r);
    // Twice as long as that flight took to start its descent.
    s.max_time_s = 2.0 * first_descent_s(&r);
    let mut ratio_alone = robust();
    ratio_alone.touchdown.min_noisy_sigma_m = 0.0;
    let held = fly_with(ratio_alone, s);
    assert!(
        !held.phases.iter().any(|(_, p)| *p == Phase::Descend),
        "{:?}",
        held.phases
    );
}

#[test]
fn same_seed_same_flight() {
    let a = fly(Scenario::with_motion(19, PlatformMotion::Stationary));
    let b = fly(Scenario::with_motion(19, PlatformMotion::Stationary));
    assert_eq!(a.log.len(), b.log.len());
    for (x, y) in a.log.iter().zip(b.log.iter()) {
        assert_eq!(x.vehicle, y.vehicle);
        assert_eq!(x.output.command, y.output.command);
    }
    assert_eq!(a.contact, b.contact);
}
