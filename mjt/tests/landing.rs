//! The planner on landing descents: a worked example with a known solution,
//! fixed-time replanning onto a moving platform, and the shortest duration.

use approx::assert_relative_eq;
use mjt::{
    BoundaryState, DeckProfile, FixedTimePlanner, MjtError, PlannerConfig, Trajectory,
    VehicleLimits, check, check_exact, extrema, shortest_feasible_duration,
};
use nalgebra::Vector3;

const G: f64 = 9.8;

fn paper_limits() -> VehicleLimits {
    VehicleLimits {
        mass_kg: 2.3,
        gravity_mps2: G,
        thrust_min_n: 2.0,
        thrust_max_n: 46.0,
        tilt_max_rad: 35f64.to_radians(),
        body_rate_max_radps: 3.0,
        torque_max_nm: Vector3::new(1.0, 1.0, 0.1),
        torque_model: None,
    }
}

#[test]
fn worked_example_descent_of_1_5_s_onto_a_platform_at_0_3_mps() {
    // 1 m above a 0.1 m deck moving at 0.3 m/s; the vehicle moves with it.
    let v = Vector3::new(0.3, 0.0, 0.0);
    let t_f = 1.5;
    let start = BoundaryState::new(Vector3::new(4.0, 6.0, 1.1), v);
    let end = BoundaryState::new(Vector3::new(4.0 + 0.3 * t_f, 6.0, 0.1), v);
    let traj = Trajectory::new(&start, &end, t_f).unwrap();
    // Rest-to-rest in z (relative to the deck): peak |a| = 10 |dz| / (sqrt(3) T^2)
    // at t = T (3 -+ sqrt 3) / 6, first downwards, then upwards to brake.
    let a_peak = 10.0 / (3f64.sqrt() * t_f * t_f);
    let ex = extrema(&traj, G);
    assert_relative_eq!(ex.thrust_accel_min.0, G - a_peak, max_relative = 1e-12);
    assert_relative_eq!(
        ex.thrust_accel_min.1,
        t_f * (3.0 - 3f64.sqrt()) / 6.0,
        max_relative = 1e-9
    );
    assert_relative_eq!(ex.thrust_accel_max.0, G + a_peak, max_relative = 1e-12);
    assert_relative_eq!(
        ex.thrust_accel_max.1,
        t_f * (3.0 + 3f64.sqrt()) / 6.0,
        max_relative = 1e-9
    );
    assert!(ex.tilt_max_rad.0.abs() < 1e-12);
    // Touchdown on the deck at the deck's speed, never below it before.
    let deck = DeckProfile::new(0.1, 0.0, 0.0, 0.0, 0.0).unwrap();
    let f = check_exact(&traj, &paper_limits(), Some(&deck)).unwrap();
    assert!(f.verdict.is_feasible(), "{f:?}");
    assert_relative_eq!(
        f.margins.thrust_high_n,
        46.0 - 2.3 * (G + a_peak),
        max_relative = 1e-12
    );
    assert_relative_eq!(
        f.margins.gamma,
        f.margins.thrust_high_n.min(f.margins.thrust_low_n)
    );
    let td = traj.sample(t_f);
    assert_relative_eq!(td.velocity_mps, v, epsilon = 1e-12);
    assert_relative_eq!(td.position_m, end.position_m, epsilon = 1e-12);
    // Jerk cost of the vertical rest-to-rest quintic: 720 dz^2 / T^5 / 2.
    assert_relative_eq!(
        traj.jerk_cost(),
        0.5 * 720.0 / t_f.powi(5),
        max_relative = 1e-12
    );
}

#[test]
fn a_deck_rising_into_the_descent_is_caught() {
    let start = BoundaryState::new(Vector3::new(0.0, 0.0, 1.0), Vector3::zeros());
    let end = BoundaryState::new(Vector3::new(0.0, 0.0, 0.1), Vector3::zeros());
    let traj = Trajectory::new(&start, &end, 1.5).unwrap();
    // A deck heaving up at 1.6 m/s and back to 0.1 m at T meets the vehicle
    // mid-descent (0.7 m against the vehicle's 0.55 m at T / 2).
    let deck = DeckProfile::new(0.1, 1.6, -2.0 * 1.6 / 1.5, 0.0, 0.0).unwrap();
    let f = check(&traj, &paper_limits(), Some(&deck)).unwrap();
    let mjt::Verdict::Infeasible(v) = f.verdict else {
        panic!("{f:?}")
    };
    assert_eq!(v.limit, mjt::Limit::DeckClearance);
    assert!(v.excess > 0.0 && v.time_s > 0.0 && v.time_s < 1.5);
    let below = traj.sample(v.time_s).position_m[2] - deck.height_m(v.time_s);
    assert_relative_eq!(below, -v.excess, epsilon = 1e-9);
}

/// A platform on a curve: 0.3 m/s along x, weaving in y.
fn platform(t: f64) -> BoundaryState {
    let w = 0.8;
    BoundaryState {
        position_m: Vector3::new(4.0 + 0.3 * t, 6.0 + 0.2 * (w * t).sin(), 0.1),
        velocity_mps: Vector3::new(0.3, 0.2 * w * (w * t).cos(), 0.0),
        acceleration_mps2: Vector3::new(0.0, -0.2 * w * w * (w * t).sin(), 0.0),
    }
}

#[test]
fn replanning_keeps_the_touchdown_time_fixed_on_a_moving_platform() {
    let t_td = 10.0;
    let offset = Vector3::new(0.0, 0.0, 0.05);
    let config = PlannerConfig {
        touchdown_offset_m: offset,
        ..PlannerConfig::default()
    };
    let mut planner = FixedTimePlanner::new(config, t_td).unwrap();
    // Start 1 m above and 0.3 m behind, at rest: far from synchronised.
    let mut vehicle = BoundaryState::new(Vector3::new(3.5, 6.0, 1.1), Vector3::zeros());
    let dt = 0.01;
    let mut last_start = f64::NAN;
    for k in 0..150 {
        let now = 8.5 + k as f64 * dt;
        let plan = *planner.replan(now, &vehicle, &platform).unwrap();
        // The plan always ends at the prescribed time, wherever it starts.
        assert_relative_eq!(
            plan.start_time_s + plan.trajectory.duration_s(),
            t_td,
            epsilon = 1e-12
        );
        if t_td - now < config.freeze_time_s - 1e-9 {
            assert_eq!(
                plan.start_time_s, last_start,
                "must hold the plan inside the freeze time"
            );
        }
        last_start = plan.start_time_s;
        // Perfect tracking: the vehicle is where the plan says one tick later.
        let s = planner.reference(now + dt, &platform).unwrap();
        vehicle = BoundaryState {
            position_m: s.position_m,
            velocity_mps: s.velocity_mps,
            acceleration_mps2: s.acceleration_mps2,
        };
    }
    let td = planner.reference(t_td, &platform).unwrap();
    let pad = platform(t_td);
    assert_relative_eq!(td.position_m, pad.position_m + offset, epsilon = 1e-9);
    assert_relative_eq!(td.velocity_mps, pad.velocity_mps, epsilon = 1e-9);
    // Past touchdown the reference follows the platform.
    let later = planner.reference(t_td + 0.5, &platform).unwrap();
    assert_relative_eq!(
        later.position_m,
        platform(t_td + 0.5).position_m + offset,
        epsilon = 1e-12
    );
    // Too late with no plan is an error, not a division by a vanishing T.
    let mut fresh = FixedTimePlanner::new(config, t_td).unwrap();
    assert!(matches!(
        fresh.replan(t_td - 0.01, &vehicle, &platform),
        Err(MjtError::TooLate { .. })
    ));
    assert!(fresh.replan(f64::NAN, &vehicle, &platform).is_err());
    assert!(fresh.plan().is_none());
}

#[test]
fn shortest_feasible_duration_is_feasible_and_tight() {
    let start = BoundaryState::new(Vector3::new(0.0, 0.0, 2.0), Vector3::zeros());
    let target = |_t: f64| BoundaryState::new(Vector3::new(2.0, 1.0, 1.0), Vector3::zeros());
    let mut lim = paper_limits();
    lim.tilt_max_rad = 20f64.to_radians();
    let tol = 1e-3;
    let (t, traj) = shortest_feasible_duration(&start, target, &lim, None, 0.2, 6.0, tol).unwrap();
    assert_eq!(traj.duration_s(), t);
    assert!(
        check_exact(&traj, &lim, None)
            .unwrap()
            .verdict
            .is_feasible()
    );
    let shorter = Trajectory::new(&start, &target(t - tol), t - tol).unwrap();
    assert!(
        !check_exact(&shorter, &lim, None)
            .unwrap()
            .verdict
            .is_feasible()
    );
    // Moving target: the platform's predicted state at now + T.
    let (t2, traj2) =
        shortest_feasible_duration(&start, platform, &lim, None, 0.2, 6.0, tol).unwrap();
    assert_relative_eq!(
        traj2.sample(t2).position_m,
        platform(t2).position_m,
        epsilon = 1e-9
    );
    assert!(matches!(
        shortest_feasible_duration(&start, target, &lim, None, 0.2, 0.3, tol),
        Err(MjtError::NoFeasibleDuration { .. })
    ));
    assert!(matches!(
        shortest_feasible_duration(&start, target, &lim, None, 2.0, 1.0, tol),
        Err(MjtError::InvalidSearchRange { .. })
    ));
}
