//! A weak rotor: its loss as a fraction of its thrust, for the
//! controller's model and the reference inputs.

use nalgebra::{Matrix4, Vector3};
use quad_model::{Input, Quadrotor};

/// A rotor that makes a fraction of its commanded thrust less, read from
/// the estimated angular disturbance at the input the rotors produce now
/// (the estimator reads a torque; the loss of a damaged or weak rotor is
/// a fraction of what it is asked for, and a descent changes that by a
/// quarter to a third).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WeakRotor {
    /// Which rotor (its column of the allocation matrix).
    pub rotor: usize,
    /// Fraction of its commanded thrust it does not make, in
    /// `[0, MAX_LOSS_RATIO]`.
    pub loss_ratio: f64,
    /// What it does not make at the input it was read at, N.
    pub loss_n: f64,
}

impl WeakRotor {
    /// Largest fraction read: a rotor that seems to make less than half of
    /// what it is asked for is not a weak rotor but a model that has lost
    /// the vehicle.
    pub const MAX_LOSS_RATIO: f64 = 0.5;

    /// The reading of the angular disturbance `alpha_radps2` at the input
    /// `produced`; `None` under the reading's dead band, or when the loss
    /// or that rotor's thrust is not a positive number.
    pub(crate) fn read(
        quad: &Quadrotor,
        alpha_radps2: &Vector3<f64>,
        produced: &Input,
    ) -> Option<Self> {
        let (rotor, loss_n, _) = crate::estimator::weak_rotor_loss(quad, alpha_radps2);
        let thrust = quad.allocation().thrusts(produced)[rotor];
        (loss_n > 0.0 && loss_n.is_finite() && thrust > 0.0 && thrust.is_finite()).then(|| Self {
            rotor,
            loss_ratio: (loss_n / thrust).min(Self::MAX_LOSS_RATIO),
            loss_n,
        })
    }

    /// What to add to the input as felt with the loss held constant so
    /// that the loss follows the rotor's thrust at `u`: zero at the input
    /// it was read at.
    pub(crate) fn correction(&self, quad: &Quadrotor, u: &Input) -> Input {
        let thrust = quad.allocation().thrusts(u)[self.rotor];
        quad.allocation().matrix().column(self.rotor) * (self.loss_n - self.loss_ratio * thrust)
    }

    /// The correction's Jacobian in `u`: `-r g_i h_i'`, with `g_i` the
    /// rotor's allocation column and `h_i'` its row of the inverse.
    pub(crate) fn correction_jacobian(&self, quad: &Quadrotor) -> Matrix4<f64> {
        let a = quad.allocation();
        -self.loss_ratio * a.matrix().column(self.rotor) * a.inverse().row(self.rotor)
    }

    /// The input that the rigid body feels as `constant` does under the
    /// loss held constant: `constant + beta g_i`, with
    /// `beta = (r h_i' constant - loss) / (1 - r)` (from
    /// `h_i' g_i = 1`).
    pub(crate) fn reference_input(&self, quad: &Quadrotor, constant: &Input) -> Input {
        let a = quad.allocation();
        let r = self.loss_ratio;
        let beta = (r * a.thrusts(constant)[self.rotor] - self.loss_n) / (1.0 - r);
        constant + a.matrix().column(self.rotor) * beta
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::QuadNmpcModel;
    use approx::assert_relative_eq;
    use nalgebra::Vector4;
    use nmpc::DiscreteModel;
    use quad_model::QuadParams;

    /// The paper's vehicle at hover whose rotor 2 makes a fifth less than
    /// it is asked: the angular disturbance the estimator would find, and
    /// the model that reads it as a weak rotor.
    fn weak_model() -> (QuadNmpcModel, Input) {
        let quad = Quadrotor::new(QuadParams::paper()).unwrap();
        let u0 = quad.hover_input();
        let g = *quad.allocation().matrix();
        let lost = 0.2 * quad.allocation().thrusts(&u0)[2];
        let tau = -(g.column(2) * lost).fixed_rows::<3>(1).into_owned();
        let alpha = quad.params().inertia_kgm2.try_inverse().unwrap() * tau;
        let mut m = QuadNmpcModel::new(quad.clone(), 0.01);
        m.angular_disturbance_radps2 = alpha;
        m.rotor_loss = true;
        m.weak_rotor = WeakRotor::read(&quad, &alpha, &u0);
        (m, u0)
    }

    #[test]
    fn a_weak_rotor_loses_in_proportion_to_its_thrust() {
        let (m, u0) = weak_model();
        let w = m.weak_rotor.expect("a rotor's loss is read");
        assert_eq!(w.rotor, 2);
        // At the input it was read at, the correction is nothing.
        assert!(w.correction(&m.quad, &u0).norm() < 1e-12);
        // Elsewhere the felt wrench moves as a vehicle's whose rotor 2
        // makes (1 - r) of its thrust (the reading's dead band fades r; the
        // constant part, the faded torque, cancels in the difference).
        let truth = |u: &Input| {
            let mut t = m.quad.allocation().thrusts(u);
            t[2] *= 1.0 - w.loss_ratio;
            m.quad.allocation().matrix() * t
        };
        let u1 = Input::new(1.3 * u0[0], 0.02, -0.01, 0.003);
        let felt = m.felt(&u1) - m.felt(&u0);
        assert_relative_eq!(felt, truth(&u1) - truth(&u0), epsilon = 1e-9);
    }

    #[test]
    fn the_input_jacobian_holds_the_weak_rotor() {
        let (m, u0) = weak_model();
        let mut x = Quadrotor::hover_state(&Vector3::new(0.0, 0.0, 1.0));
        x.fixed_rows_mut::<3>(quad_model::RATE)
            .copy_from(&Vector3::new(0.1, -0.2, 0.05));
        let u = u0 + Vector4::new(2.0, 0.01, -0.02, 0.0);
        let (_, _, b) = m.linearize(&x, &u);
        let h = 1e-6;
        let fx = m.step(&x, &u);
        for j in 0..4 {
            let mut e = Vector4::zeros();
            e[j] = h;
            let plus = m.boxminus(&m.step(&x, &(u + e)), &fx);
            let minus = m.boxminus(&m.step(&x, &(u - e)), &fx);
            let numeric = (plus - minus) / (2.0 * h);
            // Central differences at h = 1e-6 of a smooth map: ~1e-10.
            assert!((b.column(j) - numeric).amax() < 1e-7, "column {j}");
        }
        // The pattern admits what the weak rotor adds.
        let (_, pb) = m.jacobian_pattern().unwrap();
        assert!(b.iter().zip(pb.iter()).all(|(v, p)| *v == 0.0 || *p != 0.0));
    }

    #[test]
    fn the_reference_input_is_felt_as_with_the_loss_held() {
        let (m, u0) = weak_model();
        let w = m.weak_rotor.unwrap();
        let held = QuadNmpcModel {
            weak_rotor: None,
            ..m.clone()
        };
        for scale in [0.7, 1.0, 1.3] {
            let c = Input::new(scale * u0[0], 0.01, 0.02, -0.005);
            let r = w.reference_input(&m.quad, &c);
            assert_relative_eq!(m.felt(&r), held.felt(&c), epsilon = 1e-9);
        }
    }
}
