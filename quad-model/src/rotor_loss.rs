//! An unmodelled angular acceleration read as one rotor's lost thrust: the
//! wrench a damaged or weak rotor leaves the rigid body with.
//!
//! A rotor `i` that produces `delta` less than commanded takes `delta` off
//! the collective and adds `-delta g_i` to the torque, `g_i` its column of
//! the allocation matrix. A disturbance torque `J alpha` is read as the
//! loss of the rotor it fits best: `delta = max_i (-tau . g_i / |g_i|^2)`,
//! at least 0, faded in above a dead band. A torque of another cause (an
//! off-centre payload) is read as a loss too; an estimator's linear
//! disturbance then carries the difference.

use nalgebra::{Matrix4, Vector3};

use crate::{Input, Quadrotor};

/// Angular disturbance under which no rotor loss is read, rad/s^2: about
/// four times an estimate's jitter in fault-free flight; a fifth of one
/// rotor's thrust is 7-10 rad/s^2 on the paper's vehicle.
pub const ROTOR_LOSS_DEAD_BAND_RADPS2: f64 = 2.0;

/// The rotor loss an angular disturbance is read as.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorLoss {
    /// The rotor it is read on (0 when there is no loss).
    pub rotor: usize,
    /// Thrust that rotor does not make, N (at least 0).
    pub loss_n: f64,
    /// Gradient of `loss_n` in the angular disturbance, N / (rad/s^2).
    pub gradient: Vector3<f64>,
}

impl RotorLoss {
    const NONE: Self = Self {
        rotor: 0,
        loss_n: 0.0,
        gradient: Vector3::new(0.0, 0.0, 0.0),
    };
}

impl Quadrotor {
    /// The rotor loss that the angular disturbance `alpha_radps2` (body
    /// FLU) is read as, faded in continuously above
    /// [`ROTOR_LOSS_DEAD_BAND_RADPS2`] (scale `1 - a0 / |alpha|`).
    pub fn rotor_loss(&self, alpha_radps2: &Vector3<f64>) -> RotorLoss {
        let j = self.params().inertia_kgm2;
        let tau = j * alpha_radps2;
        let g = self.allocation().matrix();
        let m = alpha_radps2.norm();
        if m.is_nan() || m <= ROTOR_LOSS_DEAD_BAND_RADPS2 {
            return RotorLoss::NONE;
        }
        let mut best = RotorLoss::NONE;
        for i in 0..4 {
            let gi = Vector3::new(g[(1, i)], g[(2, i)], g[(3, i)]);
            let n2 = gi.norm_squared();
            if n2 > 0.0 {
                let delta = -tau.dot(&gi) / n2;
                if delta > best.loss_n {
                    best = RotorLoss {
                        rotor: i,
                        loss_n: delta,
                        gradient: -(j.transpose() * gi) / n2,
                    };
                }
            }
        }
        let a0 = ROTOR_LOSS_DEAD_BAND_RADPS2;
        let scale = 1.0 - a0 / m;
        let gradient = best.gradient * scale + alpha_radps2 * (best.loss_n * a0 / (m * m * m));
        RotorLoss {
            rotor: best.rotor,
            loss_n: best.loss_n * scale,
            gradient,
        }
    }

    /// `u` as the rigid body feels it under the angular disturbance
    /// `alpha_radps2`: plus the torque `J alpha`, and with `rotor_loss` less
    /// the thrust that torque says a rotor lost.
    pub fn with_angular_disturbance(
        &self,
        u: &Input,
        alpha_radps2: &Vector3<f64>,
        rotor_loss: bool,
    ) -> Input {
        let tau = self.params().inertia_kgm2 * alpha_radps2;
        let lost = if rotor_loss {
            self.rotor_loss(alpha_radps2).loss_n
        } else {
            0.0
        };
        Input::new(u[0] - lost, u[1] + tau[0], u[2] + tau[1], u[3] + tau[2])
    }
}

/// A rotor that makes a fraction of its commanded thrust less, read from
/// an angular disturbance at the input the rotors produce (the loss of a
/// damaged or weak rotor is a fraction of what it is asked for, and a
/// descent changes that by a quarter to a third).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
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
    /// `produced`; `None` under the dead band, or when the loss or that
    /// rotor's thrust is not a positive number.
    pub fn read(quad: &Quadrotor, alpha_radps2: &Vector3<f64>, produced: &Input) -> Option<Self> {
        let RotorLoss { rotor, loss_n, .. } = quad.rotor_loss(alpha_radps2);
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
    pub fn correction(&self, quad: &Quadrotor, u: &Input) -> Input {
        let thrust = quad.allocation().thrusts(u)[self.rotor];
        quad.allocation().matrix().column(self.rotor) * (self.loss_n - self.loss_ratio * thrust)
    }

    /// The correction's Jacobian in `u`: `-r g_i h_i'`, with `g_i` the
    /// rotor's allocation column and `h_i'` its row of the inverse.
    pub fn correction_jacobian(&self, quad: &Quadrotor) -> Matrix4<f64> {
        let a = quad.allocation();
        -self.loss_ratio * a.matrix().column(self.rotor) * a.inverse().row(self.rotor)
    }

    /// The input that the rigid body feels as `constant` does under the
    /// loss held constant: `constant + beta g_i`, with
    /// `beta = (r h_i' constant - loss) / (1 - r)` (from `h_i' g_i = 1`).
    pub fn reference_input(&self, quad: &Quadrotor, constant: &Input) -> Input {
        let a = quad.allocation();
        let r = self.loss_ratio;
        let beta = (r * a.thrusts(constant)[self.rotor] - self.loss_n) / (1.0 - r);
        constant + a.matrix().column(self.rotor) * beta
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::QuadParams;
    use approx::assert_relative_eq;
    use nalgebra::Vector4;

    #[test]
    fn a_single_rotors_loss_is_read_back_from_its_torque() {
        let quad = Quadrotor::new(QuadParams::paper()).unwrap();
        let g = *quad.allocation().matrix();
        let j_inv = quad.params().inertia_kgm2.try_inverse().unwrap();
        for i in 0..4 {
            // Rotor i produces 1.1 N less than commanded: the body feels
            // -1.1 N times its allocation column.
            let mut lost = Vector4::zeros();
            lost[i] = -1.1;
            let w = g * lost;
            let alpha = j_inv * Vector3::new(w[1], w[2], w[3]);
            let loss = quad.rotor_loss(&alpha);
            let faded = 1.0 - ROTOR_LOSS_DEAD_BAND_RADPS2 / alpha.norm();
            assert_eq!(loss.rotor, i);
            assert_relative_eq!(loss.loss_n, 1.1 * faded, epsilon = 1e-12);
            assert_relative_eq!(w[0] * faded, -loss.loss_n, epsilon = 1e-12);
            // The gradient is the derivative.
            let h = 1e-6;
            for k in 0..3 {
                let mut a = alpha;
                a[k] += h;
                let numeric = (quad.rotor_loss(&a).loss_n - loss.loss_n) / h;
                assert_relative_eq!(loss.gradient[k], numeric, epsilon = 1e-6);
            }
        }
        // No loss read inside the dead band.
        assert_eq!(quad.rotor_loss(&Vector3::zeros()).loss_n, 0.0);
        assert_eq!(quad.rotor_loss(&Vector3::new(1.0, -1.0, 0.5)).loss_n, 0.0);
    }

    /// The paper's vehicle at hover whose rotor 2 makes a fifth less than
    /// it is asked, and the angular disturbance that loss is.
    fn weak_vehicle() -> (Quadrotor, Vector3<f64>, Input) {
        let quad = Quadrotor::new(QuadParams::paper()).unwrap();
        let u0 = quad.hover_input();
        let g = *quad.allocation().matrix();
        let lost = 0.2 * quad.allocation().thrusts(&u0)[2];
        let tau = -(g.column(2) * lost).fixed_rows::<3>(1).into_owned();
        let alpha = quad.params().inertia_kgm2.try_inverse().unwrap() * tau;
        (quad, alpha, u0)
    }

    #[test]
    fn a_weak_rotor_loses_in_proportion_to_its_thrust() {
        let (quad, alpha, u0) = weak_vehicle();
        let w = WeakRotor::read(&quad, &alpha, &u0).expect("a rotor's loss is read");
        assert_eq!(w.rotor, 2);
        let felt =
            |u: &Input| quad.with_angular_disturbance(u, &alpha, true) + w.correction(&quad, u);
        // At the input it was read at, the correction is nothing.
        assert!(w.correction(&quad, &u0).norm() < 1e-12);
        // Elsewhere the felt wrench moves as a vehicle's whose rotor 2
        // makes (1 - r) of its thrust (the dead band fades r; the constant
        // part, the faded torque, cancels in the difference).
        let truth = |u: &Input| {
            let mut t = quad.allocation().thrusts(u);
            t[2] *= 1.0 - w.loss_ratio;
            quad.allocation().matrix() * t
        };
        let u1 = Input::new(1.3 * u0[0], 0.02, -0.01, 0.003);
        assert_relative_eq!(
            felt(&u1) - felt(&u0),
            truth(&u1) - truth(&u0),
            epsilon = 1e-9
        );
        // The correction's Jacobian is exact (the correction is linear).
        let du = Input::new(0.5, 0.01, -0.02, 0.004);
        let step = w.correction(&quad, &(u1 + du)) - w.correction(&quad, &u1);
        assert_relative_eq!(step, w.correction_jacobian(&quad) * du, epsilon = 1e-12);
    }

    #[test]
    fn the_reference_input_is_felt_as_with_the_loss_held() {
        let (quad, alpha, u0) = weak_vehicle();
        let w = WeakRotor::read(&quad, &alpha, &u0).unwrap();
        let held = |u: &Input| quad.with_angular_disturbance(u, &alpha, true);
        for scale in [0.7, 1.0, 1.3] {
            let c = Input::new(scale * u0[0], 0.01, 0.02, -0.005);
            let r = w.reference_input(&quad, &c);
            assert_relative_eq!(held(&r) + w.correction(&quad, &r), held(&c), epsilon = 1e-9);
        }
    }
}
