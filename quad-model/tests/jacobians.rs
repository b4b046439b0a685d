//! Analytic Jacobians against central finite differences on random states and inputs.
//!
//! Tolerances: with step h = 1e-6 the central difference has truncation error
//! O(h^2 f''') ~ 1e-10 and rounding error ~ eps |f| / h ~ 1e-8 for the
//! continuous model's entries of size up to ~100 (1/J ~ 33, f_c / m ~ 20);
//! 1e-6 absolute leaves a margin of 100 over both. The discrete map's entries
//! are O(1), so 1e-7 there.

mod common;

use approx::assert_abs_diff_eq;
use common::{central_difference, input, state};
use proptest::prelude::*;
use quad_model::{QuadParams, Quadrotor, Tangent, boxminus, boxplus, boxplus_pair};

const H: f64 = 1e-6;
const DT: f64 = 0.01;

fn quads() -> [Quadrotor; 2] {
    [
        Quadrotor::new(QuadParams::paper()).unwrap(),
        Quadrotor::new(QuadParams::x500()).unwrap(),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn continuous_jacobians_match_finite_differences(s in state(), u in input()) {
        for quad in quads() {
            let (a, b) = quad.continuous_jacobians(&s, &u);
            let a_fd = central_difference(&s, H, |x| quad.derivative(x, &u));
            let b_fd = central_difference(&u, H, |v| quad.derivative(&s, v));
            assert_abs_diff_eq!(a, a_fd, epsilon = 1e-6);
            assert_abs_diff_eq!(b, b_fd, epsilon = 1e-6);
        }
    }

    #[test]
    fn discrete_jacobians_match_finite_differences(s in state(), u in input()) {
        for quad in quads() {
            let j = quad.step_jacobians(&s, &u, DT).unwrap();
            assert_abs_diff_eq!(j.next, quad.step(&s, &u, DT).unwrap(), epsilon = 1e-15);
            let a_fd = central_difference(&s, H, |x| quad.step(x, &u, DT).unwrap());
            let b_fd = central_difference(&u, H, |v| quad.step(&s, v, DT).unwrap());
            assert_abs_diff_eq!(j.a, a_fd, epsilon = 1e-7);
            assert_abs_diff_eq!(j.b, b_fd, epsilon = 1e-7);
        }
    }

    #[test]
    fn tangent_jacobians_match_finite_differences(s in state(), u in input()) {
        for quad in quads() {
            let j = quad.step_tangent_jacobians(&s, &u, DT).unwrap();
            let nominal = j.next;
            let a_fd = central_difference(&Tangent::zeros(), H, |dx| {
                boxminus(&quad.step(&boxplus(&s, dx), &u, DT).unwrap(), &nominal)
            });
            let b_fd = central_difference(&u, H, |v| {
                boxminus(&quad.step(&s, v, DT).unwrap(), &nominal)
            });
            assert_abs_diff_eq!(j.a, a_fd, epsilon = 1e-7);
            assert_abs_diff_eq!(j.b, b_fd, epsilon = 1e-7);
        }
    }

    #[test]
    fn boxminus_inverts_boxplus(s in state(), dx in prop::array::uniform12(-1.0f64..1.0)) {
        let dx = Tangent::from(dx);
        // Rotation vectors of norm below pi are recovered exactly (up to rounding).
        assert_abs_diff_eq!(boxminus(&boxplus(&s, &dx), &s), dx, epsilon = 1e-12);
        let (plus, minus) = boxplus_pair(&s, &dx);
        assert_abs_diff_eq!(plus, boxplus(&s, &dx), epsilon = 1e-15);
        assert_abs_diff_eq!(minus, boxplus(&s, &-dx), epsilon = 1e-15);
    }
}
