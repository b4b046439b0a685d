//! The quadrotor of `quad-model` as `nmpc` sees it: the model, the paper's
//! weights and constraints, references.

use nalgebra::{SMatrix, SVector, Vector3, Vector4};
use nmpc::{
    Condensing, DiscreteModel, InputConstraint, LoadShedding, NmpcConfig, SoftConstraint,
    SolverSettings, SqpSettings,
};
use quad_model::{Disturbance, Input, Quadrotor, State, Tangent, WeakRotor};

/// The vehicle as an NMPC model: one RK4 step of `dt_s`, exact error-state
/// Jacobians, the attitude error a body-frame rotation vector (with the
/// exact derivative of that error, so that a converged SQP is optimal), and
/// optional known disturbance accelerations, linear and angular (the
/// estimator's; offset-free tracking in steady wind or with a weak rotor).
#[derive(Debug, Clone)]
pub struct QuadNmpcModel {
    /// The vehicle.
    pub quad: Quadrotor,
    /// Controller sample time, s.
    pub dt_s: f64,
    /// Acceleration acting on the vehicle besides rotors and gravity, ENU, m/s^2.
    pub disturbance_mps2: Vector3<f64>,
    /// Angular acceleration acting on the vehicle besides the commanded
    /// torque, body FLU, rad/s^2: at the hover thrust with
    /// [`Self::torque_follows_thrust`].
    pub angular_disturbance_radps2: Vector3<f64>,
    /// The angular disturbance grows in proportion to the collective
    /// thrust, as the estimator reads it
    /// ([`crate::estimator::EstimatorConfig::torque_follows_thrust`]): a
    /// plan that brakes on more thrust meets the larger torque of a centre
    /// of mass off the rotors' centre. Default false (held constant).
    pub torque_follows_thrust: bool,
    /// Read the angular disturbance as one rotor's lost thrust and take it
    /// off the collective, as the estimator does
    /// ([`crate::estimator::EstimatorConfig::rotor_loss_thrust`]). Default false.
    pub rotor_loss: bool,
    /// The rotor that loss is read on, as a fraction of its thrust: over
    /// the horizon the loss then follows that rotor's thrust instead of
    /// staying what it was at the current input. Only with
    /// [`Self::rotor_loss`]. Default `None` (the loss held constant).
    pub weak_rotor: Option<WeakRotor>,
    /// Acceleration along the thrust axis besides the commanded thrust,
    /// m/s^2 (negative: the thrust falls short): a vehicle heavier than its
    /// model, or rotors weaker than its thrust map, fall short along the
    /// thrust whichever way it points, not straight down. Default 0.
    pub along_thrust_mps2: f64,
}

impl QuadNmpcModel {
    /// The model of `quad` stepped by `dt_s`, undisturbed.
    pub fn new(quad: Quadrotor, dt_s: f64) -> Self {
        Self {
            quad,
            dt_s,
            disturbance_mps2: Vector3::zeros(),
            angular_disturbance_radps2: Vector3::zeros(),
            torque_follows_thrust: false,
            rotor_loss: false,
            weak_rotor: None,
            along_thrust_mps2: 0.0,
        }
    }

    /// `u` as the rigid body feels it: plus the disturbance torque (less
    /// the thrust it says a rotor lost, in proportion to that rotor's
    /// thrust with a [`WeakRotor`]).
    pub(crate) fn felt(&self, u: &Input) -> Input {
        let alpha = self.angular_disturbance_at(u);
        let felt = self
            .quad
            .with_angular_disturbance(u, &alpha, self.rotor_loss);
        let mut felt = match self.weak_rotor {
            Some(w) if self.rotor_loss => felt + w.correction(&self.quad, u),
            _ => felt,
        };
        felt[0] += self.along_thrust_mps2 * self.quad.params().mass_kg;
        felt
    }

    /// The angular disturbance acting at input `u`.
    fn angular_disturbance_at(&self, u: &Input) -> Vector3<f64> {
        self.angular_disturbance_radps2 * torque_share(&self.quad, self.torque_follows_thrust, u[0])
    }

    /// `d felt / d u`, but for the torque the disturbance adds as a
    /// function of the thrust (with [`Self::torque_follows_thrust`]) and
    /// the weak rotor's loss that follows its thrust.
    fn felt_jacobian(&self, u: &Input) -> SMatrix<f64, 4, 4> {
        let mut d = SMatrix::<f64, 4, 4>::identity();
        if let Some(w) = self.weak_rotor.filter(|_| self.rotor_loss) {
            d += w.correction_jacobian(&self.quad);
        }
        if self.torque_follows_thrust && u[0] > 0.0 {
            let per_n = self.angular_disturbance_radps2 / self.quad.hover_input()[0];
            let tau = self.quad.params().inertia_kgm2 * per_n;
            for i in 0..3 {
                d[(1 + i, 0)] += tau[i];
            }
            if self.rotor_loss {
                let grad = self
                    .quad
                    .rotor_loss(&self.angular_disturbance_at(u))
                    .gradient;
                d[(0, 0)] -= grad.dot(&per_n);
            }
        }
        d
    }

    fn push(&self) -> Disturbance {
        Disturbance {
            force_n: self.disturbance_mps2 * self.quad.params().mass_kg,
            wind_mps: Vector3::zeros(),
        }
    }
}

/// The share of an angular disturbance read at the hover thrust that acts
/// at the collective `thrust_n`: `thrust_n` over the hover thrust where the
/// torque follows the thrust (none on rotors that push nothing), all of it
/// where it does not.
pub(crate) fn torque_share(quad: &Quadrotor, follows_thrust: bool, thrust_n: f64) -> f64 {
    if follows_thrust {
        (thrust_n / quad.hover_input()[0]).max(0.0)
    } else {
        1.0
    }
}

impl DiscreteModel<13, 12, 4> for QuadNmpcModel {
    fn step(&self, x: &State, u: &Input) -> State {
        // A step that cannot be taken (non-finite data) yields NaN, which the
        // controller detects and answers with its fallback.
        self.quad
            .step_disturbed(x, &self.felt(u), &self.push(), self.dt_s)
            .unwrap_or(State::repeat(f64::NAN))
    }

    fn linearize(
        &self,
        x: &State,
        u: &Input,
    ) -> (State, SMatrix<f64, 12, 12>, SMatrix<f64, 12, 4>) {
        // A constant force enters the rigid body additively: the Jacobians
        // are the undisturbed ones, the next state is the disturbed step.
        // A torque is part of the input; with respect to the commanded
        // input, B is unchanged, but for a torque or a weak rotor's loss
        // that follows the thrust.
        let b = |b: SMatrix<f64, 12, 4>| b * self.felt_jacobian(u);
        match self
            .quad
            .step_tangent_jacobians(x, &self.felt(u), self.dt_s)
        {
            Ok(j) if self.disturbance_mps2 == Vector3::zeros() => (j.next, j.a, b(j.b)),
            Ok(j) => (self.step(x, u), j.a, b(j.b)),
            Err(_) => (
                State::repeat(f64::NAN),
                SMatrix::repeat(f64::NAN),
                SMatrix::repeat(f64::NAN),
            ),
        }
    }

    /// The structure of the RK4 step in error coordinates `[dp, dtheta, dv, dw]`:
    /// position feels everything; attitude only attitude and rate; velocity
    /// attitude, velocity and rate; rate only rate. Nothing depends on the
    /// position, and velocity only through the (diagonal) drag: the
    /// position-position, position-velocity and velocity-velocity blocks are
    /// diagonal. Thrust moves velocity and position, torque everything but
    /// nothing reaches the rate from the thrust, unless a weak rotor's loss
    /// or the disturbance's torque follows the thrust ([`Self::rotor_loss`],
    /// [`Self::torque_follows_thrust`]: they may, from any tick on).
    fn jacobian_pattern(&self) -> Option<(SMatrix<f64, 12, 12>, SMatrix<f64, 12, 4>)> {
        // 0: none, 1: dense, 2: diagonal.
        let blocks_a = [[2, 1, 2, 1], [0, 1, 0, 1], [0, 1, 2, 1], [0, 0, 0, 1]];
        let a = SMatrix::from_fn(|i, j| match blocks_a[i / 3][j / 3] {
            2 if i % 3 != j % 3 => 0.0,
            b => f64::from(b.min(1)),
        });
        let b = SMatrix::from_fn(|i, j| match (i / 3, j) {
            (0, _) | (2, _) => 1.0,
            (1, 0) | (3, 0) if !(self.rotor_loss || self.torque_follows_thrust) => 0.0,
            _ => 1.0,
        });
        Some((a, b))
    }

    fn boxplus(&self, x: &State, dx: &Tangent) -> State {
        quad_model::boxplus(x, dx)
    }

    /// The attitude error `log(r^-1 ⊗ q)` is the only coordinate that is not
    /// a difference.
    const ERROR_JACOBIAN_BLOCK: Option<(usize, usize)> = Some((3, 3));

    /// Identity, but on the attitude: the inverse right Jacobian of SO(3)
    /// at the attitude error (`quad_model::quat::right_jacobian_inverse`).
    fn error_jacobian(&self, _x: &State, _r: &State, error: &Tangent) -> SMatrix<f64, 12, 12> {
        let mut j = SMatrix::<f64, 12, 12>::identity();
        let phi: Vector3<f64> = error.fixed_rows::<3>(3).into_owned();
        j.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&quad_model::quat::right_jacobian_inverse(&phi));
        j
    }

    fn boxminus(&self, a: &State, b: &State) -> Tangent {
        quad_model::boxminus(a, b)
    }
}

/// The paper's NMPC weights in the 12-dimensional error space.
///
/// The paper gives `Q_e = 1e3 diag(8, 8, 8, 6, 4, 4.5, 1, 1, 1, 1, 4, 4, 4)`
/// over `[p, q (w, x, y, z), v, w]`. With a rotation-vector attitude error
/// `dtheta`, the quaternion's vector part is `dtheta / 2`, so its weights
/// (4, 4.5, 1) become (4, 4.5, 1) / 4 on `dtheta`; the scalar part's weight
/// (6) multiplies a second-order term and has no first-order counterpart.
pub fn paper_state_weight() -> SMatrix<f64, 12, 12> {
    let d = [
        8.0, 8.0, 8.0, 1.0, 1.125, 0.25, 1.0, 1.0, 1.0, 4.0, 4.0, 4.0,
    ];
    SMatrix::from_diagonal(&SVector::from(d.map(|v| v * 1e3)))
}

/// Rotor thrust limits `T_min <= G^-1 u <= T_max` as the NMPC's linear input constraint.
pub fn rotor_constraint(quad: &Quadrotor) -> InputConstraint<4, 4> {
    let (lo, hi) = quad.allocation().rotor_thrust_limits_n();
    InputConstraint {
        matrix: *quad.allocation().inverse(),
        lower: Vector4::repeat(lo),
        upper: Vector4::repeat(hi),
    }
}

/// The paper's controller: `N` stages, the paper's weights, `Q_u = 100 I`
/// on the deviation from hover (paper-notes, erratum 6: all four inputs are
/// weighted), terminal weight `Q_e`, rotor-thrust limits, and the collective
/// thrust and torque box of the rotor limits as the input box.
pub fn paper_nmpc_config(
    quad: &Quadrotor,
    horizon: usize,
    condensing: Condensing,
) -> NmpcConfig<12, 4, 4, 0> {
    let (f_lo, f_hi) = quad.allocation().collective_thrust_range_n();
    let torque = Vector3::from_fn(|j, _| {
        quad.allocation()
            .torque_authority_nm(0.5 * (f_lo + f_hi), j)
    });
    NmpcConfig {
        horizon,
        state_weight: paper_state_weight(),
        input_weight: SMatrix::identity() * 100.0,
        terminal_weight: paper_state_weight(),
        input_min: Vector4::new(f_lo, -torque[0], -torque[1], -torque[2]),
        input_max: Vector4::new(f_hi, torque[0], torque[1], torque[2]),
        input_constraint: rotor_constraint(quad),
        soft_constraint: SoftConstraint::none(),
        backend: nmpc::Backend::default(),
        condensing,
        sqp: SqpSettings::default(),
        shedding: LoadShedding::default(),
        solver: SolverSettings::default(),
    }
}

/// A level, motionless reference at `position_m` moving at `velocity_mps`.
pub fn reference_state(position_m: &Vector3<f64>, velocity_mps: &Vector3<f64>) -> State {
    let mut s = Quadrotor::hover_state(position_m);
    s.fixed_rows_mut::<3>(quad_model::VEL)
        .copy_from(velocity_mps);
    s
}

#[cfg(test)]
mod tests {
    use super::*;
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

    /// The Riccati backend skips what the pattern says is zero: it must be
    /// exactly zero, with drag, wind, a push and a torque, at any attitude.
    #[test]
    fn the_jacobians_vanish_outside_the_declared_pattern() {
        let (mut weak, u0) = weak_model();
        let x500 = Quadrotor::new(QuadParams::x500()).unwrap();
        let mut dragged = QuadNmpcModel::new(x500.clone(), 0.01);
        dragged.disturbance_mps2 = Vector3::new(0.4, -0.3, 0.2);
        weak.disturbance_mps2 = Vector3::new(-0.2, 0.1, 0.0);
        for (m, u) in [(&weak, u0), (&dragged, x500.hover_input())] {
            let (pa, pb) = m.jacobian_pattern().unwrap();
            for k in 0..20 {
                let t = k as f64;
                let mut x = Quadrotor::hover_state(&Vector3::new(t, -t, 2.0));
                x.fixed_rows_mut::<4>(quad_model::QUAT)
                    .copy_from(&quad_model::quat::from_euler(
                        0.3 * t.sin(),
                        0.5 * t.cos(),
                        t,
                    ));
                x.fixed_rows_mut::<3>(quad_model::VEL)
                    .copy_from(&Vector3::new(t.cos(), 2.0 * t.sin(), -0.5));
                x.fixed_rows_mut::<3>(quad_model::RATE)
                    .copy_from(&Vector3::new(0.5 * t.sin(), -0.7, 0.3 * t.cos()));
                let u = u + Vector4::new(t - 10.0, 0.05 * t.sin(), -0.03, 0.01 * t.cos());
                let (_, a, b) = m.linearize(&x, &u);
                assert!(
                    a.iter().zip(pa.iter()).all(|(v, p)| *v == 0.0 || *p != 0.0),
                    "A at {k}"
                );
                assert!(
                    b.iter().zip(pb.iter()).all(|(v, p)| *v == 0.0 || *p != 0.0),
                    "B at {k}"
                );
            }
        }
    }

    /// The input Jacobian against central differences, with a weak rotor
    /// and with a shortfall along the thrust as well.
    #[test]
    fn the_input_jacobian_holds_the_weak_rotor_and_the_thrust_shortfall() {
        let (mut m, u0) = weak_model();
        let mut x = Quadrotor::hover_state(&Vector3::new(0.0, 0.0, 1.0));
        x.fixed_rows_mut::<3>(quad_model::RATE)
            .copy_from(&Vector3::new(0.1, -0.2, 0.05));
        x.fixed_rows_mut::<4>(quad_model::QUAT)
            .copy_from(&quad_model::quat::from_euler(0.2, -0.1, 0.3));
        let u = u0 + Vector4::new(2.0, 0.01, -0.02, 0.0);
        for along in [0.0, -1.5] {
            m.along_thrust_mps2 = along;
            // The pattern admits what the weak rotor adds.
            assert_input_jacobian(&m, &x, &u, &format!("along {along}"));
        }
        // The shortfall acts along the thrust axis: a tilted vehicle falls
        // short sideways too, in proportion.
        let tilted = {
            let mut x = Quadrotor::hover_state(&Vector3::zeros());
            x.fixed_rows_mut::<4>(quad_model::QUAT)
                .copy_from(&quad_model::quat::from_euler(0.3, 0.0, 0.0));
            x
        };
        let mut accelerate = |along: f64| {
            m.along_thrust_mps2 = along;
            (m.step(&tilted, &u0) - tilted).fixed_rows::<3>(quad_model::VEL) / m.dt_s
        };
        let short = accelerate(-1.5) - accelerate(0.0);
        let axis = quad_model::quat::body_z(&tilted.fixed_rows::<4>(quad_model::QUAT).into_owned());
        // One RK4 step of 10 ms: the axis turns by the step's rates, ~1e-4.
        assert!(
            (short - axis * -1.5).amax() < 1e-3,
            "{short:?} against {axis:?}"
        );
    }

    /// A torque that follows the thrust (a centre of mass 2 cm off the
    /// rotors' centre): felt in proportion to the collective, its input
    /// Jacobian against central differences, with and without the rotor
    /// loss read from it, inside the declared pattern.
    #[test]
    fn a_torque_that_follows_the_thrust_grows_with_it() {
        let quad = Quadrotor::new(QuadParams::paper()).unwrap();
        let u0 = quad.hover_input();
        let j_inv = quad.params().inertia_kgm2.try_inverse().unwrap();
        let offset_torque = Vector3::new(0.02, -0.01, 0.0).cross(&Vector3::new(0.0, 0.0, u0[0]));
        let mut m = QuadNmpcModel::new(quad.clone(), 0.01);
        m.angular_disturbance_radps2 = j_inv * offset_torque;
        m.torque_follows_thrust = true;
        let torque =
            |m: &QuadNmpcModel, u: &Input| m.felt(u).fixed_rows::<3>(1) - u.fixed_rows::<3>(1);
        assert!((torque(&m, &u0) - offset_torque).amax() < 1e-12);
        let braking = u0 * 1.6;
        assert!((torque(&m, &braking) - offset_torque * 1.6).amax() < 1e-12);
        let mut x = Quadrotor::hover_state(&Vector3::new(0.0, 0.0, 1.0));
        x.fixed_rows_mut::<3>(quad_model::RATE)
            .copy_from(&Vector3::new(0.1, -0.2, 0.05));
        let u = u0 + Vector4::new(3.0, 0.01, -0.02, 0.0);
        for rotor_loss in [false, true] {
            m.rotor_loss = rotor_loss;
            let b = assert_input_jacobian(&m, &x, &u, &format!("rotor loss {rotor_loss}"));
            // The thrust now reaches the rates.
            assert!(b.fixed_view::<3, 1>(9, 0).amax() > 1e-4);
        }
    }

    /// Asserts `m`'s input Jacobian at `(x, u)` against central
    /// differences, and inside the declared pattern; returns it.
    fn assert_input_jacobian(
        m: &QuadNmpcModel,
        x: &State,
        u: &Input,
        what: &str,
    ) -> SMatrix<f64, 12, 4> {
        let (_, _, b) = m.linearize(x, u);
        let (h, fx) = (1e-6, m.step(x, u));
        for j in 0..4 {
            let mut e = Vector4::zeros();
            e[j] = h;
            let plus = m.boxminus(&m.step(x, &(u + e)), &fx);
            let minus = m.boxminus(&m.step(x, &(u - e)), &fx);
            let numeric = (plus - minus) / (2.0 * h);
            // Central differences at h = 1e-6 of a smooth map: ~1e-10.
            assert!((b.column(j) - numeric).amax() < 1e-7, "column {j}, {what}");
        }
        let (_, pb) = m.jacobian_pattern().unwrap();
        assert!(b.iter().zip(pb.iter()).all(|(v, p)| *v == 0.0 || *p != 0.0));
        b
    }
}
