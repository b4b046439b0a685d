//! Physical properties of the model: equilibria, conservation laws, geometry.

mod common;

use approx::{assert_abs_diff_eq, assert_relative_eq};
use common::{state, unit_quaternion};
use nalgebra::{Matrix3, Vector3, Vector4};
use proptest::prelude::*;
use quad_model::{
    Input, ModelError, Plant, PlantConfig, QUAT, QuadParams, Quadrotor, RATE, Spin, State, quat,
};

fn paper() -> Quadrotor {
    Quadrotor::new(QuadParams::paper()).unwrap()
}

#[test]
fn hover_is_an_equilibrium() {
    for params in [QuadParams::paper(), QuadParams::x500()] {
        let quad = Quadrotor::new(params).unwrap();
        let s = Quadrotor::hover_state(&Vector3::new(3.0, -1.0, 2.0));
        // The only non-zero terms are m g / m - g: exact up to one rounding.
        assert_abs_diff_eq!(
            quad.derivative(&s, &quad.hover_input()),
            State::zeros(),
            epsilon = 1e-14
        );
        let mut x = s;
        for _ in 0..1000 {
            x = quad.step(&x, &quad.hover_input(), 0.01).unwrap();
        }
        assert_abs_diff_eq!(x, s, epsilon = 1e-11);
    }
}

#[test]
fn torque_free_spin_conserves_energy_and_angular_momentum() {
    let mut params = QuadParams::paper();
    // A full, asymmetric inertia so that the spin actually tumbles.
    params.inertia_kgm2 =
        Matrix3::new(0.03, 0.002, -0.001, 0.002, 0.04, 0.003, -0.001, 0.003, 0.06);
    let quad = Quadrotor::new(params.clone()).unwrap();
    let j = params.inertia_kgm2;
    let mut s = Quadrotor::hover_state(&Vector3::zeros());
    s.fixed_rows_mut::<3>(RATE)
        .copy_from(&Vector3::new(1.0, 2.5, -3.0));
    let energy = |s: &State| {
        let w: Vector3<f64> = s.fixed_rows::<3>(RATE).into_owned();
        0.5 * w.dot(&(j * w))
    };
    let momentum = |s: &State| {
        let q: Vector4<f64> = s.fixed_rows::<4>(QUAT).into_owned();
        let w: Vector3<f64> = s.fixed_rows::<3>(RATE).into_owned();
        quat::rotation_matrix(&q) * (j * w)
    };
    let (e0, l0) = (energy(&s), momentum(&s));
    let free = Input::zeros();
    for _ in 0..10_000 {
        s = quad.step(&s, &free, 1e-3).unwrap();
    }
    // RK4 at h |w| = 4e-3 has local error ~ (h |w|)^5 ~ 1e-12: 1e4 steps stay under 1e-8.
    assert_relative_eq!(energy(&s), e0, max_relative = 1e-8);
    assert_relative_eq!(momentum(&s), l0, max_relative = 1e-8);
    // And the body really tumbled: the body rate changed direction.
    let w: Vector3<f64> = s.fixed_rows::<3>(RATE).into_owned();
    assert!((w - Vector3::new(1.0, 2.5, -3.0)).norm() > 0.1);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]

    #[test]
    fn quaternion_stays_unit_over_a_minute(s in state(), u in common::input()) {
        let quad = paper();
        let mut x = s;
        for _ in 0..6000 {
            // Keep the rates bounded so that the test is about the quaternion.
            x = quad.step(&x, &Input::new(u[0], 0.0, 0.0, 0.0), 0.01).unwrap();
            prop_assert!((x.fixed_rows::<4>(QUAT).norm() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn allocation_round_trips(t in prop::array::uniform4(0.5f64..11.5)) {
        let quad = paper();
        let alloc = quad.allocation();
        let t = Vector4::from(t);
        assert_relative_eq!(alloc.thrusts(&alloc.wrench(&t)), t, max_relative = 1e-12);
        let speeds = alloc.rotor_speeds(&t).unwrap();
        assert_relative_eq!(alloc.thrusts_from_speeds(&speeds), t, max_relative = 1e-12);
        prop_assert!(alloc.is_feasible(&alloc.wrench(&t), 1e-9));
    }

    #[test]
    fn saturation_is_feasible_and_keeps_priorities(w in prop::array::uniform4(-60.0f64..60.0)) {
        let quad = paper();
        let alloc = quad.allocation();
        let w = Vector4::from(w);
        let sat = alloc.saturate(&w);
        let (lo, hi) = alloc.rotor_thrust_limits_n();
        prop_assert!(sat.thrusts_n.iter().all(|&t| (lo..=hi).contains(&t)));
        assert_relative_eq!(sat.wrench, alloc.wrench(&sat.thrusts_n), epsilon = 1e-12);
        if alloc.is_feasible(&w, 0.0) {
            prop_assert!(!sat.clipped);
            assert_relative_eq!(sat.wrench, w, epsilon = 1e-9);
        }
        // Collective thrust is kept whenever it is reachable at all.
        let (f_lo, f_hi) = alloc.collective_thrust_range_n();
        assert_abs_diff_eq!(sat.wrench[0], w[0].clamp(f_lo, f_hi), epsilon = 1e-9);
        // Roll/pitch keep their direction (scaled, never rotated or flipped).
        let rp_in = Vector3::new(w[1], w[2], 0.0);
        let rp_out = Vector3::new(sat.wrench[1], sat.wrench[2], 0.0);
        prop_assert!(rp_in.cross(&rp_out).norm() < 1e-9 * (1.0 + rp_in.norm()));
        prop_assert!(rp_in.dot(&rp_out) >= -1e-12);
    }

    #[test]
    fn wrench_box_lies_inside_the_feasible_set(
        signs in prop::array::uniform3(prop::bool::ANY),
        f_frac in 0.0f64..1.0,
    ) {
        let quad = paper();
        let alloc = quad.allocation();
        let bx = alloc.wrench_box(15.0, 35.0).unwrap();
        // Roll/pitch authority is arm-sized (~L T), yaw is drag-sized (~k_q/k_t T).
        prop_assert!(bx.torque_max_nm[0] > 0.5 && bx.torque_max_nm[1] > 0.5);
        prop_assert!(bx.torque_max_nm[2] > 0.05);
        // Every corner of the box, at any thrust in the interval, is producible.
        let f = 15.0 + 20.0 * f_frac;
        let sign = |b: bool| if b { 1.0 } else { -1.0 };
        let corner = Vector4::new(
            f,
            sign(signs[0]) * bx.torque_max_nm[0],
            sign(signs[1]) * bx.torque_max_nm[1],
            sign(signs[2]) * bx.torque_max_nm[2],
        );
        prop_assert!(alloc.is_feasible(&corner, 1e-9));
    }

    /// The series `exp` and `log` use at small angles against the closed
    /// forms: within 4 ulp of the unit-size components.
    #[test]
    fn small_angle_series_match_the_closed_forms(
        axis in (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64),
        angle in prop_oneof![0.0..1e-6f64, 0.0..0.2f64, 0.15..0.6f64],
    ) {
        let axis = Vector3::new(axis.0, axis.1, axis.2);
        prop_assume!(axis.norm() > 1e-3);
        let delta = axis.normalize() * angle;
        let (sin, cos) = (0.5 * angle).sin_cos();
        let closed = if angle > 0.0 {
            Vector4::new(cos, 0.0, 0.0, 0.0)
                + Vector4::new(0.0, delta[0], delta[1], delta[2]) * (sin / angle)
        } else {
            quat::identity()
        };
        let q = quat::exp(&delta);
        assert_abs_diff_eq!(q, closed, epsilon = 1e-15);
        let v = Vector3::new(q[1], q[2], q[3]);
        let vn = v.norm();
        let closed_log = if vn > 0.0 { v * (2.0 * vn.atan2(q[0]) / vn) } else { v };
        assert_abs_diff_eq!(quat::log(&q), closed_log, epsilon = 1e-15);
        assert_abs_diff_eq!(quat::log(&q), delta, epsilon = 1e-14);
        // Renormalised to unit length to rounding, by Newton or by sqrt.
        let r = quat::boxplus(&(q * (1.0 + 1e-9)), &delta);
        prop_assert!((r.norm() - 1.0).abs() < 1e-15);
        let r = quat::boxplus(&(q * 2.0), &delta);
        prop_assert!((r.norm() - 1.0).abs() < 1e-15);
        // The pair is the two single steps.
        let (plus, minus) = quat::boxplus_pair(&q, &delta);
        assert_abs_diff_eq!(plus, quat::boxplus(&q, &delta), epsilon = 1e-15);
        assert_abs_diff_eq!(minus, quat::boxplus(&q, &-delta), epsilon = 1e-15);
    }

    /// Central differences of `log(exp(phi) ⊗ exp(d))` in `d` (step 1e-6:
    /// truncation ~1e-12 for angles to 3 rad, rounding ~1e-10): 1e-7 away
    /// from pi, where the Jacobian is singular. Both branches of the
    /// coefficient are sampled: angles from 0 to 3 rad.
    #[test]
    fn right_jacobian_inverse_is_the_derivative_of_the_error(
        axis in prop::array::uniform3(-1.0f64..1.0),
        angle in prop_oneof![0.0f64..0.1, 0.1f64..3.0],
    ) {
        let axis = Vector3::from(axis);
        prop_assume!(axis.norm() > 0.1);
        let phi = axis.normalize() * angle;
        let q = quat::exp(&phi);
        let h = 1e-6;
        let numeric = Matrix3::from_fn(|i, j| {
            let d = Vector3::from_fn(|r, _| if r == j { h } else { 0.0 });
            let plus = quat::log(&quat::boxplus(&q, &d));
            let minus = quat::log(&quat::boxplus(&q, &-d));
            (plus[i] - minus[i]) / (2.0 * h)
        });
        assert_abs_diff_eq!(quat::right_jacobian_inverse(&phi), numeric, epsilon = 1e-7);
    }

    #[test]
    fn exp_and_log_are_inverse(q in unit_quaternion()) {
        let r = quat::exp(&quat::log(&q));
        // Same rotation: q and -q are equal attitudes.
        prop_assert!((r - q).norm() < 1e-12 || (r + q).norm() < 1e-12);
        assert_relative_eq!(quat::rotation_matrix(&q) * quat::rotation_matrix(&q).transpose(), Matrix3::identity(), epsilon = 1e-12);
    }
}

#[test]
fn g_reproduces_the_sum_of_rotor_forces_and_drag_torques() {
    let params = QuadParams::paper();
    let quad = Quadrotor::new(params.clone()).unwrap();
    let t = Vector4::new(3.0, 5.5, 7.25, 9.0);
    let mut force = Vector3::zeros();
    let mut torque = Vector3::zeros();
    for (rotor, &ti) in params.rotors.iter().zip(t.iter()) {
        let f = Vector3::new(0.0, 0.0, ti);
        force += f;
        torque += rotor.position_m.cross(&f);
        let drag = params.torque_coefficient / params.thrust_coefficient * ti;
        torque += Vector3::z()
            * if rotor.spin == Spin::Clockwise {
                drag
            } else {
                -drag
            };
    }
    let w = quad.allocation().wrench(&t);
    assert_relative_eq!(
        w,
        Vector4::new(force[2], torque[0], torque[1], torque[2]),
        epsilon = 1e-12
    );
}

#[test]
fn g_matches_the_corrected_rows_of_the_paper_notes() {
    let quad = paper();
    let (l, a, c) = (0.25, 45f64.to_radians(), 0.016);
    let (s, co) = (l * a.sin(), l * a.cos());
    let expected = nalgebra::Matrix4::new(
        1.0, 1.0, 1.0, 1.0, //
        -s, s, s, -s, //
        -co, co, -co, co, //
        -c, -c, c, c,
    );
    assert_relative_eq!(*quad.allocation().matrix(), expected, epsilon = 1e-15);
    assert_relative_eq!(
        quad.allocation().matrix() * quad.allocation().inverse(),
        nalgebra::Matrix4::identity(),
        epsilon = 1e-12
    );
}

#[test]
fn invalid_parameters_give_typed_errors() {
    let bad = |f: fn(&mut QuadParams)| {
        let mut p = QuadParams::paper();
        f(&mut p);
        Quadrotor::new(p).unwrap_err()
    };
    assert!(matches!(
        bad(|p| p.mass_kg = 0.0),
        ModelError::NonPositive {
            name: "mass_kg",
            ..
        }
    ));
    assert!(matches!(
        bad(|p| p.mass_kg = f64::NAN),
        ModelError::NonFinite { .. }
    ));
    assert!(matches!(
        bad(|p| p.inertia_kgm2[(0, 1)] = 0.01),
        ModelError::InvalidInertia { .. }
    ));
    assert!(matches!(
        bad(|p| p.inertia_kgm2[(2, 2)] = -0.06),
        ModelError::InvalidInertia { .. }
    ));
    assert!(matches!(
        bad(|p| p.rotor_thrust_min_n = 20.0),
        ModelError::InvalidThrustLimits { .. }
    ));
    assert!(matches!(
        bad(|p| p.rotor_thrust_min_n = -1.0),
        ModelError::InvalidThrustLimits { .. }
    ));
    // All rotors spinning the same way: no yaw authority, G singular.
    assert!(matches!(
        bad(|p| p.rotors.iter_mut().for_each(|r| r.spin = Spin::Clockwise)),
        ModelError::SingularAllocation { .. }
    ));
    // The paper's printed G: roll row (-s, s, -s, s), pitch row (-c, c, -c, c),
    // i.e. rotors 1, 3 at (c, -s) and 2, 4 at (-c, s): all on one line, rank 3.
    assert!(matches!(
        bad(|p| {
            let (x, y) = (p.rotors[0].position_m[0], p.rotors[0].position_m[1]);
            for (i, r) in p.rotors.iter_mut().enumerate() {
                let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
                r.position_m = Vector3::new(sign * x, sign * y, 0.0);
            }
        }),
        ModelError::SingularAllocation { .. }
    ));
    let quad = paper();
    let s = Quadrotor::hover_state(&Vector3::zeros());
    assert_eq!(
        quad.step(&s, &quad.hover_input(), 0.0),
        Err(ModelError::InvalidTimeStep(0.0))
    );
    assert!(quad.step(&s, &Input::repeat(f64::NAN), 0.01).is_err());
    assert!(
        quad.step(&State::zeros(), &quad.hover_input(), 0.01)
            .is_err()
    );
    assert!(matches!(
        quad.allocation()
            .rotor_speeds(&Vector4::new(1.0, -1.0, 1.0, 1.0)),
        Err(ModelError::NegativeThrust { index: 1, .. })
    ));
}

#[test]
fn plant_motor_lag_and_saturation() {
    let quad = paper();
    let hover = Quadrotor::hover_state(&Vector3::new(0.0, 0.0, 5.0));
    let mut plant = Plant::new(quad.clone(), hover, PlantConfig::default()).unwrap();
    // A command above the limit is clamped, and reached with the motor lag.
    plant.step(&Vector4::repeat(50.0), 0.02).unwrap();
    let tau = QuadParams::paper().motor_time_constant_s;
    let t0 = 2.3 * 9.8 / 4.0;
    let expected = 11.5 + (t0 - 11.5) * (-0.02 / tau).exp();
    assert_relative_eq!(plant.rotor_thrusts_n()[0], expected, max_relative = 1e-12);
    // Bad commands leave the plant as it was.
    let before = *plant.state();
    assert!(plant.step(&Vector4::repeat(f64::NAN), 0.01).is_err());
    assert!(plant.step(&Vector4::repeat(5.0), -0.01).is_err());
    assert_eq!(*plant.state(), before);
    assert!(
        plant
            .set_rotor_efficiency(Vector4::new(1.0, 1.0, 1.2, 1.0))
            .is_err()
    );
}

#[test]
fn plant_drifts_with_the_wind_at_the_drag_terminal_speed() {
    let params = QuadParams::x500();
    let quad = Quadrotor::new(params.clone()).unwrap();
    let hover = Quadrotor::hover_state(&Vector3::zeros());
    let mut plant = Plant::new(quad.clone(), hover, PlantConfig::default()).unwrap();
    let wind = Vector3::new(3.0, 0.0, 0.0);
    plant
        .set_disturbance(quad_model::Disturbance {
            wind_mps: wind,
            ..Default::default()
        })
        .unwrap();
    let hover_thrusts = quad.allocation().thrusts(&quad.hover_input());
    for _ in 0..3000 {
        plant.step(&hover_thrusts, 0.01).unwrap();
    }
    // Level, at hover thrust: the air drags the vehicle up to the wind speed
    // (time constant m / D = 8 s, 30 s is nearly four of them).
    let vx = plant.state()[quad_model::VEL];
    assert_relative_eq!(
        vx,
        3.0 * (1.0 - (-30.0f64 * 0.25 / 2.0).exp()),
        max_relative = 1e-3
    );
}
