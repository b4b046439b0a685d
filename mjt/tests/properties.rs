//! Properties of the quintic and of the exact feasibility checks, against
//! independent references: exact polynomial integration, and dense sampling
//! of the quantities from their own formulas.

use approx::assert_relative_eq;
use mjt::poly::Poly;
use mjt::{
    BoundaryState, DeckProfile, Limit, TorqueModel, Trajectory, VehicleLimits, Verdict, check,
    check_exact, extrema,
};
use nalgebra::Vector3;
use proptest::prelude::*;

const G: f64 = 9.8;
const SAMPLES: usize = 4000;
/// Roll/pitch rates (rad/s) above which a trajectory passes so close to free
/// fall that its thrust direction is set by rounding (see the extrema test).
const WELL_POSED_RATE: f64 = 1e3;

fn vec3(r: f64) -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(-r..r).prop_map(Vector3::from)
}

fn boundary() -> impl Strategy<Value = BoundaryState> {
    (vec3(5.0), vec3(3.0), vec3(4.0)).prop_map(|(p, v, a)| BoundaryState {
        position_m: p,
        velocity_mps: v,
        acceleration_mps2: a,
    })
}

fn trajectory() -> impl Strategy<Value = Trajectory> {
    (boundary(), boundary(), 0.3f64..4.0).prop_map(|(s, e, t)| Trajectory::new(&s, &e, t).unwrap())
}

/// Landing-like descents: a few metres, gentle boundary velocities, 1-4 s.
fn gentle() -> impl Strategy<Value = Trajectory> {
    (vec3(1.5), vec3(0.8), vec3(0.8), 0.5f64..2.5, 1.0f64..4.0).prop_map(|(dp, v0, v1, h, t)| {
        let s = BoundaryState::new(Vector3::new(0.0, 0.0, h), v0);
        let e = BoundaryState::new(dp, v1);
        Trajectory::new(&s, &e, t).unwrap()
    })
}

fn limits() -> impl Strategy<Value = VehicleLimits> {
    (5.0f64..30.0, 25.0f64..60.0, 15.0f64..60.0, 0.5f64..8.0).prop_map(
        |(f_lo, f_hi, tilt, rate)| VehicleLimits {
            mass_kg: 2.3,
            gravity_mps2: G,
            thrust_min_n: f_lo.min(f_hi - 1.0),
            thrust_max_n: f_hi,
            tilt_max_rad: tilt.to_radians(),
            body_rate_max_radps: rate,
            torque_max_nm: Vector3::new(1.0, 1.0, 0.2),
            torque_model: Some(TorqueModel {
                inertia_norm_kgm2: 0.06,
                kappa0: 0.5,
                kappa1: 0.2,
                kappa2: 0.1,
            }),
        },
    )
}

/// The quantities a check constrains, from their defining formulas at one time.
struct Demand {
    thrust_accel: f64,
    tilt: f64,
    rate: f64,
    rate_bound: f64,
}

fn demand(traj: &Trajectory, t: f64) -> Demand {
    let s = traj.sample(t);
    let ag = s.acceleration_mps2 + Vector3::new(0.0, 0.0, G);
    let n = ag.norm();
    let b3 = ag / n;
    let b3_dot = (s.jerk_mps3 - b3 * s.jerk_mps3.dot(&b3)) / n;
    Demand {
        thrust_accel: n,
        tilt: b3[2].clamp(-1.0, 1.0).acos(),
        rate: b3_dot.norm(),
        rate_bound: s.jerk_mps3.norm() / n,
    }
}

/// Rounding slack of `||a + g e3||` at `t` when it is computed, as the
/// exact extrema are, from the squared-norm polynomial: its terms are of
/// size `A^2`, with `A` the sum of the magnitudes of the acceleration
/// terms, so the square carries an absolute error of a few `eps A^2` and
/// the norm `v` half that over `v`. Steep short trajectories (coefficients
/// of 10^4 over 0.3 s) cancel terms of 10^9 down to tens.
fn thrust_slack(traj: &Trajectory, t: f64, v: f64) -> f64 {
    let a: f64 = traj
        .axes()
        .iter()
        .map(|q| {
            let acc = q.poly().derivative().derivative();
            acc.coeffs()
                .iter()
                .enumerate()
                .map(|(i, c)| (c * t.powi(i as i32)).abs())
                .sum::<f64>()
        })
        .sum::<f64>()
        + G;
    1e-9 * (1.0 + v.abs()) + 16.0 * f64::EPSILON * a * a / (2.0 * v.abs().max(1e-3))
}

fn times(traj: &Trajectory) -> impl Iterator<Item = f64> + '_ {
    (0..=SAMPLES).map(move |k| traj.duration_s() * k as f64 / SAMPLES as f64)
}

fn integral(p: &Poly, t: f64) -> f64 {
    p.coeffs()
        .iter()
        .enumerate()
        .map(|(i, c)| c * t.powi(i as i32 + 1) / (i + 1) as f64)
        .sum()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn boundary_conditions_hold(s in boundary(), e in boundary(), t in 0.2f64..5.0) {
        let traj = Trajectory::new(&s, &e, t).unwrap();
        let (a, b) = (traj.sample(0.0), traj.sample(t));
        assert_relative_eq!(a.position_m, s.position_m, epsilon = 1e-9);
        assert_relative_eq!(a.velocity_mps, s.velocity_mps, epsilon = 1e-9);
        assert_relative_eq!(a.acceleration_mps2, s.acceleration_mps2, epsilon = 1e-9);
        assert_relative_eq!(b.position_m, e.position_m, epsilon = 1e-9);
        assert_relative_eq!(b.velocity_mps, e.velocity_mps, epsilon = 1e-9);
        assert_relative_eq!(b.acceleration_mps2, e.acceleration_mps2, epsilon = 1e-9);
        // Clamped outside [0, T].
        prop_assert_eq!(traj.sample(-1.0), a);
        prop_assert_eq!(traj.sample(t + 1.0), b);
    }

    #[test]
    fn quintic_minimises_jerk(traj in trajectory(), eps in -5.0f64..5.0, k in 0usize..3) {
        let t = traj.duration_s();
        // phi = t^3 (T - t)^3 t^k vanishes with its first two derivatives at 0 and T,
        // so p + eps phi meets the same boundary conditions.
        let bump = Poly::new(&[0.0, 0.0, 0.0, 1.0]).mul(&Poly::new(&[t, -1.0]).mul(&Poly::new(&[t, -1.0])).mul(&Poly::new(&[t, -1.0])));
        let bump = (0..k).fold(bump, |b, _| b.mul(&Poly::new(&[0.0, 1.0])));
        let mut perturbed = 0.0;
        let mut exact = 0.0;
        for q in traj.axes() {
            let jerk = q.poly().derivative().derivative().derivative();
            exact += integral(&jerk.mul(&jerk), t);
            let pj = q.poly().add(&bump.scale(eps)).derivative().derivative().derivative();
            perturbed += integral(&pj.mul(&pj), t);
        }
        // The closed form equals exact integration, and no perturbation is cheaper.
        assert_relative_eq!(traj.jerk_cost(), 0.5 * exact, max_relative = 1e-9);
        prop_assert!(0.5 * perturbed >= traj.jerk_cost() * (1.0 - 1e-12));
    }

    #[test]
    fn exact_extrema_enclose_dense_sampling(traj in trajectory()) {
        let ex = extrema(&traj, G);
        let slack = |v: f64| 1e-9 * (1.0 + v.abs());
        for t in times(&traj) {
            let s = traj.sample(t);
            for i in 0..3 {
                let (lo, hi) = ex.acceleration_mps2[i];
                prop_assert!(s.acceleration_mps2[i] >= lo - slack(lo) && s.acceleration_mps2[i] <= hi + slack(hi));
                let (lo, hi) = ex.jerk_mps3[i];
                prop_assert!(s.jerk_mps3[i] >= lo - slack(lo) && s.jerk_mps3[i] <= hi + slack(hi));
            }
            let d = demand(&traj, t);
            let (lo, t_lo) = ex.thrust_accel_min;
            let (hi, t_hi) = ex.thrust_accel_max;
            prop_assert!(d.thrust_accel >= lo - thrust_slack(&traj, t_lo, lo));
            prop_assert!(d.thrust_accel <= hi + thrust_slack(&traj, t_hi, hi));
            prop_assert!(d.tilt <= ex.tilt_max_rad.0 + 1e-9);
            if d.thrust_accel > 1e-3 && ex.body_rate_max_radps.0 < WELL_POSED_RATE {
                prop_assert!(d.rate_bound <= ex.body_rate_bound_radps.0 * (1.0 + 1e-9));
                prop_assert!(d.rate <= ex.body_rate_max_radps.0 * (1.0 + 1e-6) + 1e-9);
                // The bound is a bound on the exact rate.
                prop_assert!(d.rate <= d.rate_bound * (1.0 + 1e-12) + 1e-12);
            }
        }
        // And the extrema are attained where reported.
        let at = demand(&traj, ex.thrust_accel_max.1);
        assert_relative_eq!(at.thrust_accel, ex.thrust_accel_max.0, max_relative = 1e-9);
        let at = demand(&traj, ex.tilt_max_rad.1);
        assert_relative_eq!(at.tilt, ex.tilt_max_rad.0, epsilon = 1e-9);
        // The exact rate's numerator ||j||^2 ||a_g||^2 - (a_g . j)^2 cancels
        // when jerk is nearly parallel to a_g: agreement to 1e-6 relative.
        // Beyond 1e3 rad/s the trajectory passes within a hair of free fall,
        // where the thrust direction (and so the rate) is defined by rounding:
        // measured 4e-6 relative at 9e3 rad/s. No vehicle flies that; skip.
        if ex.body_rate_max_radps.0 < WELL_POSED_RATE {
            let at = demand(&traj, ex.body_rate_max_radps.1);
            assert_relative_eq!(at.rate, ex.body_rate_max_radps.0, epsilon = 1e-9, max_relative = 1e-6);
        }
    }

    #[test]
    fn never_feasible_when_sampling_shows_a_violation(traj in prop_oneof![trajectory(), gentle()], lim in limits(), deck_v in -0.5f64..0.5) {
        let end = traj.sample(traj.duration_s());
        let deck = DeckProfile::new(end.position_m[2] - deck_v * traj.duration_s() - 0.3, deck_v, 0.0, 0.0, 0.0).unwrap();
        let fast = check(&traj, &lim, Some(&deck)).unwrap();
        let exact = check_exact(&traj, &lim, Some(&deck)).unwrap();
        let m = lim.mass_kg;
        let mut violated = None;
        for t in times(&traj) {
            let d = demand(&traj, t);
            let clear = traj.sample(t).position_m[2] - deck.height_m(t);
            if m * d.thrust_accel < lim.thrust_min_n { violated = Some(Limit::ThrustMin) }
            if m * d.thrust_accel > lim.thrust_max_n { violated = Some(Limit::ThrustMax) }
            if d.tilt > lim.tilt_max_rad { violated = Some(Limit::Tilt) }
            if d.rate > lim.body_rate_max_radps { violated = Some(Limit::BodyRate) }
            if t < traj.duration_s() && clear <= 0.0 { violated = Some(Limit::DeckClearance) }
        }
        if let Some(limit) = violated {
            prop_assert!(!fast.verdict.is_feasible(), "fast check said feasible, sampling found {:?}", limit);
            prop_assert!(!exact.verdict.is_feasible());
        }
        // Fast and exact checks agree on certain verdicts, and fast margins are guaranteed.
        prop_assert_eq!(fast.verdict.is_feasible(), exact.verdict.is_feasible());
        let tol = 1e-9;
        prop_assert!(fast.margins.thrust_low_n <= exact.margins.thrust_low_n + tol);
        prop_assert!(fast.margins.thrust_high_n <= exact.margins.thrust_high_n + tol);
        prop_assert!(fast.margins.tilt_rad <= exact.margins.tilt_rad + tol);
        prop_assert!(fast.margins.body_rate_radps <= exact.margins.body_rate_radps + tol);
        prop_assert!(fast.margins.gamma <= exact.margins.gamma + tol);
    }
}

#[test]
fn infeasible_verdicts_name_the_limit_and_time() {
    // A 0.4 s, 3 m sideways dash: far too aggressive for 35 degrees of tilt.
    let s = BoundaryState::new(Vector3::zeros(), Vector3::zeros());
    let e = BoundaryState::new(Vector3::new(3.0, 0.0, 0.0), Vector3::zeros());
    let traj = Trajectory::new(&s, &e, 0.4).unwrap();
    let lim = VehicleLimits {
        mass_kg: 2.3,
        gravity_mps2: G,
        thrust_min_n: 2.0,
        thrust_max_n: 460.0,
        tilt_max_rad: 35f64.to_radians(),
        body_rate_max_radps: 100.0,
        torque_max_nm: Vector3::new(1.0, 1.0, 0.1),
        torque_model: None,
    };
    let f = check(&traj, &lim, None).unwrap();
    let Verdict::Infeasible(v) = f.verdict else {
        panic!("expected infeasible, got {:?}", f.verdict)
    };
    assert_eq!(v.limit, Limit::Tilt);
    // Peak acceleration of a rest-to-rest quintic is at t = T (3 - sqrt 3) / 6.
    let t_peak = 0.4 * (3.0 - 3f64.sqrt()) / 6.0;
    assert!((v.time_s - t_peak).abs() < 1e-6, "{v:?}");
    let tilt = demand(&traj, v.time_s).tilt;
    assert_relative_eq!(v.excess, tilt - lim.tilt_max_rad, epsilon = 1e-9);
    assert!(f.margins.tilt_rad < 0.0);
}

#[test]
fn bad_input_gives_typed_errors() {
    use mjt::MjtError;
    let s = BoundaryState::default();
    assert_eq!(
        Trajectory::new(&s, &s, 0.0),
        Err(MjtError::InvalidDuration(0.0))
    );
    assert!(matches!(
        Trajectory::new(&s, &s, f64::NAN),
        Err(MjtError::InvalidDuration(_))
    ));
    let mut bad = s;
    bad.velocity_mps[1] = f64::INFINITY;
    assert!(matches!(
        Trajectory::new(&s, &bad, 1.0),
        Err(MjtError::NonFinite(_))
    ));
    let traj = Trajectory::new(&s, &s, 1.0).unwrap();
    let mut lim = VehicleLimits {
        mass_kg: 2.3,
        gravity_mps2: G,
        thrust_min_n: 30.0,
        thrust_max_n: 20.0,
        tilt_max_rad: 0.5,
        body_rate_max_radps: 3.0,
        torque_max_nm: Vector3::repeat(1.0),
        torque_model: None,
    };
    assert!(matches!(
        check(&traj, &lim, None),
        Err(MjtError::InvalidLimit { .. })
    ));
    lim.thrust_min_n = 2.0;
    lim.tilt_max_rad = 2.0;
    assert!(matches!(
        check(&traj, &lim, None),
        Err(MjtError::InvalidLimit { .. })
    ));
    assert!(DeckProfile::new(f64::NAN, 0.0, 0.0, 0.0, 0.0).is_err());
}
