//! Continuous dynamics, the RK4 step, and their analytic Jacobians.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)] // Float methods without std: nalgebra's traits, on libm.
use nalgebra::{ComplexField, RealField};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3, Vector4};

use crate::{Allocation, ModelError, QuadParams, quat};

/// Number of state components: `[p (3), q (4), v (3), w (3)]`.
pub const STATE_DIM: usize = 13;
/// Number of tangent (error-state) components: `[dp (3), dtheta (3), dv (3), dw (3)]`.
pub const TANGENT_DIM: usize = 12;
/// Number of inputs: `[f_c, tau_x, tau_y, tau_z]`.
pub const INPUT_DIM: usize = 4;

/// Offset of the position (ENU, m) in [`State`].
pub const POS: usize = 0;
/// Offset of the attitude quaternion `[w, x, y, z]` (body to ENU) in [`State`].
pub const QUAT: usize = 3;
/// Offset of the velocity (ENU, m/s) in [`State`].
pub const VEL: usize = 7;
/// Offset of the body rate (FLU, rad/s) in [`State`].
pub const RATE: usize = 10;

/// Vehicle state `[p, q, v, w]`: position (ENU, m), attitude quaternion
/// (Hamilton, body FLU to ENU), velocity (ENU, m/s), body rate (FLU, rad/s).
pub type State = SVector<f64, STATE_DIM>;
/// Error state `[dp, dtheta, dv, dw]`, with `dtheta` a body-frame rotation vector.
pub type Tangent = SVector<f64, TANGENT_DIM>;
/// Input `[f_c (N), tau_x, tau_y, tau_z (N m)]`, body frame FLU.
pub type Input = SVector<f64, INPUT_DIM>;
/// Jacobian with respect to the state.
pub type StateJacobian = SMatrix<f64, STATE_DIM, STATE_DIM>;
/// Jacobian with respect to the input.
pub type InputJacobian = SMatrix<f64, STATE_DIM, INPUT_DIM>;
/// Jacobian of the tangent form with respect to the error state.
pub type TangentJacobian = SMatrix<f64, TANGENT_DIM, TANGENT_DIM>;
/// Jacobian of the tangent form with respect to the input.
pub type TangentInputJacobian = SMatrix<f64, TANGENT_DIM, INPUT_DIM>;

/// Forces acting on the airframe besides rotors, gravity and still-air drag.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Disturbance {
    /// External force in ENU, N (a gust, a tether, a push).
    pub force_n: Vector3<f64>,
    /// Wind velocity in ENU, m/s; drag acts on the air-relative velocity.
    pub wind_mps: Vector3<f64>,
}

/// A validated vehicle model: parameters, allocation and derived constants.
///
/// The dynamics are the paper's (section "Quadrotor Model") plus optional
/// linear drag `-D (v - v_wind) / m`, which is zero in [`QuadParams::paper`].
#[derive(Debug, Clone, PartialEq)]
pub struct Quadrotor {
    params: QuadParams,
    allocation: Allocation,
    inertia: Matrix3<f64>,
    inertia_inv: Matrix3<f64>,
    drag_per_mass: Vector3<f64>,
}

/// Discrete-time Jacobians of one [`Quadrotor::step`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepJacobians {
    /// The next state.
    pub next: State,
    /// d next / d state.
    pub a: StateJacobian,
    /// d next / d input.
    pub b: InputJacobian,
}

/// Discrete-time Jacobians of one step in error-state (tangent) form.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TangentStepJacobians {
    /// The next state.
    pub next: State,
    /// d (next ⊟ next_nominal) / d (state error).
    pub a: TangentJacobian,
    /// d (next ⊟ next_nominal) / d input.
    pub b: TangentInputJacobian,
}

impl Quadrotor {
    /// Validates the parameters and derives the allocation and constants.
    pub fn new(params: QuadParams) -> Result<Self, ModelError> {
        let allocation = Allocation::new(&params)?;
        let inertia = params.inertia_kgm2;
        let inertia_inv = inertia.try_inverse().ok_or(ModelError::InvalidInertia {
            reason: "it is singular",
        })?;
        let drag_per_mass = params.drag_coefficient_nspm / params.mass_kg;
        Ok(Self {
            params,
            allocation,
            inertia,
            inertia_inv,
            drag_per_mass,
        })
    }

    /// The parameters this model was built from.
    pub fn params(&self) -> &QuadParams {
        &self.params
    }

    /// The rotor allocation.
    pub fn allocation(&self) -> &Allocation {
        &self.allocation
    }

    /// Inverse inertia, 1 / (kg m^2).
    pub fn inertia_inv(&self) -> &Matrix3<f64> {
        &self.inertia_inv
    }

    /// The body-rate setpoint for torque `torque_nm` at body rate
    /// `rate_radps` (FLU): `w + J^-1 (tau - w x J w) Ts`, the rate the
    /// vehicle reaches `ts_s` later under that torque (the paper's
    /// `w_d`), for an autopilot whose rate loop takes rates, not torques.
    pub fn body_rate_setpoint(
        &self,
        rate_radps: &Vector3<f64>,
        torque_nm: &Vector3<f64>,
        ts_s: f64,
    ) -> Vector3<f64> {
        let j = &self.params.inertia_kgm2;
        rate_radps + self.inertia_inv * (torque_nm - rate_radps.cross(&(j * rate_radps))) * ts_s
    }

    /// Collective thrust that balances gravity, N.
    pub fn hover_thrust_n(&self) -> f64 {
        self.params.mass_kg * self.params.gravity_mps2
    }

    /// The hover input `[m g, 0, 0, 0]`.
    pub fn hover_input(&self) -> Input {
        Input::new(self.hover_thrust_n(), 0.0, 0.0, 0.0)
    }

    /// A level, motionless state at `position_m`.
    pub fn hover_state(position_m: &Vector3<f64>) -> State {
        let mut s = State::zeros();
        s.fixed_rows_mut::<3>(POS).copy_from(position_m);
        s.fixed_rows_mut::<4>(QUAT).copy_from(&quat::identity());
        s
    }

    /// Continuous dynamics `ds/dt = f(s, u)` in still air.
    pub fn derivative(&self, s: &State, u: &Input) -> State {
        self.derivative_disturbed(s, u, &Disturbance::default())
    }

    /// Continuous dynamics with an external force and wind.
    ///
    /// The quaternion rate is `1/2 q ⊗ [0, w]`, exact for any `q`; the
    /// thrust direction uses the rotation-matrix polynomial, which equals
    /// the rotation only for unit `q` (the step renormalises).
    pub fn derivative_disturbed(&self, s: &State, u: &Input, d: &Disturbance) -> State {
        let q: Vector4<f64> = s.fixed_rows::<4>(QUAT).into_owned();
        let v: Vector3<f64> = s.fixed_rows::<3>(VEL).into_owned();
        let w: Vector3<f64> = s.fixed_rows::<3>(RATE).into_owned();
        let tau = Vector3::new(u[1], u[2], u[3]);
        let m = self.params.mass_kg;
        let accel = quat::body_z(&q) * (u[0] / m)
            - Vector3::z() * self.params.gravity_mps2
            - self.drag_per_mass.component_mul(&(v - d.wind_mps))
            + d.force_n / m;
        let q_dot = quat::xi(&q) * w * 0.5;
        let w_dot = self.inertia_inv * (tau - w.cross(&(self.inertia * w)));
        let mut out = State::zeros();
        out.fixed_rows_mut::<3>(POS).copy_from(&v);
        out.fixed_rows_mut::<4>(QUAT).copy_from(&q_dot);
        out.fixed_rows_mut::<3>(VEL).copy_from(&accel);
        out.fixed_rows_mut::<3>(RATE).copy_from(&w_dot);
        out
    }

    /// Jacobians `(df/ds, df/du)` of [`Self::derivative`] (disturbances do not change them).
    pub fn continuous_jacobians(&self, s: &State, u: &Input) -> (StateJacobian, InputJacobian) {
        let j = self.blocks(s, u);
        (j.apply(&StateJacobian::identity()), j.b())
    }

    /// One RK4 step of length `dt_s` with the input held, then the quaternion
    /// renormalised (so it stays unit over any number of steps).
    pub fn step(&self, s: &State, u: &Input, dt_s: f64) -> Result<State, ModelError> {
        self.step_disturbed(s, u, &Disturbance::default(), dt_s)
    }

    /// [`Self::step`] with a disturbance held over the step.
    pub fn step_disturbed(
        &self,
        s: &State,
        u: &Input,
        d: &Disturbance,
        dt_s: f64,
    ) -> Result<State, ModelError> {
        check_step(s, u, dt_s)?;
        if d.force_n
            .iter()
            .chain(d.wind_mps.iter())
            .any(|x| !x.is_finite())
        {
            return Err(ModelError::NonFiniteInput("disturbance"));
        }
        let h = dt_s;
        let k1 = self.derivative_disturbed(s, u, d);
        let k2 = self.derivative_disturbed(&(s + k1 * (0.5 * h)), u, d);
        let k3 = self.derivative_disturbed(&(s + k2 * (0.5 * h)), u, d);
        let k4 = self.derivative_disturbed(&(s + k3 * h), u, d);
        let raw = s + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0);
        normalized(raw)
    }

    /// The step and its exact Jacobians, renormalisation included.
    ///
    /// Differentiates the RK4 stages by the chain rule; costs about four
    /// 13 x 13 products more than the step.
    pub fn step_jacobians(
        &self,
        s: &State,
        u: &Input,
        dt_s: f64,
    ) -> Result<StepJacobians, ModelError> {
        let (next, a, b) = self.propagate(s, u, dt_s, &StateJacobian::identity())?;
        Ok(StepJacobians { next, a, b })
    }

    /// The step and `(d next / d s) seed`, `d next / d u`, renormalisation
    /// included: the chain rule through the four stages,
    /// `dk_i = A_i (seed + c h dk_(i-1))`, with `A_i` applied by blocks (it
    /// is ~70 % zeros).
    fn propagate<const C: usize>(
        &self,
        s: &State,
        u: &Input,
        dt_s: f64,
        seed: &SMatrix<f64, STATE_DIM, C>,
    ) -> Result<(State, SMatrix<f64, STATE_DIM, C>, InputJacobian), ModelError> {
        check_step(s, u, dt_s)?;
        let h = dt_s;
        let k1 = self.derivative(s, u);
        let j1 = self.blocks(s, u);
        let dk1_ds = j1.apply(seed);
        let dk1_du = j1.b();
        let s2 = s + k1 * (0.5 * h);
        let k2 = self.derivative(&s2, u);
        let j2 = self.blocks(&s2, u);
        let dk2_ds = j2.apply(&(seed + dk1_ds * (0.5 * h)));
        let dk2_du = j2.apply(&(dk1_du * (0.5 * h))) + j2.b();
        let s3 = s + k2 * (0.5 * h);
        let k3 = self.derivative(&s3, u);
        let j3 = self.blocks(&s3, u);
        let dk3_ds = j3.apply(&(seed + dk2_ds * (0.5 * h)));
        let dk3_du = j3.apply(&(dk2_du * (0.5 * h))) + j3.b();
        let s4 = s + k3 * h;
        let k4 = self.derivative(&s4, u);
        let j4 = self.blocks(&s4, u);
        let dk4_ds = j4.apply(&(seed + dk3_ds * h));
        let dk4_du = j4.apply(&(dk3_du * h)) + j4.b();
        let raw = s + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0);
        let mut a = seed + (dk1_ds + (dk2_ds + dk3_ds) * 2.0 + dk4_ds) * (h / 6.0);
        let mut b = (dk1_du + (dk2_du + dk3_du) * 2.0 + dk4_du) * (h / 6.0);
        // d(q / |q|)/dq = (I - q_n q_n^T) / |q|, applied to the quaternion rows.
        let norm = raw.fixed_rows::<4>(QUAT).norm();
        let next = normalized(raw)?;
        let q_n: Vector4<f64> = next.fixed_rows::<4>(QUAT).into_owned();
        let dn = (nalgebra::Matrix4::identity() - q_n * q_n.transpose()) / norm;
        let aq = dn * a.fixed_rows::<4>(QUAT);
        a.fixed_rows_mut::<4>(QUAT).copy_from(&aq);
        let bq = dn * b.fixed_rows::<4>(QUAT);
        b.fixed_rows_mut::<4>(QUAT).copy_from(&bq);
        Ok((next, a, b))
    }

    /// The step's Jacobians in error-state form about `s`:
    /// `step(s ⊞ dx, u + du) ⊟ step(s, u) ≈ A dx + B du`.
    ///
    /// This is the form an error-state filter or a quaternion NMPC uses: the
    /// covariance and the cost live in 12 dimensions, not 13.
    pub fn step_tangent_jacobians(
        &self,
        s: &State,
        u: &Input,
        dt_s: f64,
    ) -> Result<TangentStepJacobians, ModelError> {
        // Nothing depends on the position: its columns are the identity's,
        // and only the attitude, velocity and rate columns of the lift
        // (Xi / 2 on the attitude, the identity elsewhere) are propagated.
        let q: Vector4<f64> = s.fixed_rows::<4>(QUAT).into_owned();
        let mut seed = SMatrix::<f64, STATE_DIM, 9>::zeros();
        seed.fixed_view_mut::<4, 3>(QUAT, 0)
            .copy_from(&(quat::xi(&q) * 0.5));
        seed.fixed_view_mut::<6, 6>(VEL, 3).fill_with_identity();
        let (next, full_a, full_b) = self.propagate(s, u, dt_s, &seed)?;
        let q_next: Vector4<f64> = next.fixed_rows::<4>(QUAT).into_owned();
        let two_xi_t = quat::xi(&q_next).transpose() * 2.0;
        let mut a = TangentJacobian::zeros();
        a.fixed_view_mut::<3, 3>(0, 0).fill_with_identity();
        a.fixed_view_mut::<3, 9>(0, 3)
            .copy_from(&full_a.fixed_rows::<3>(POS));
        a.fixed_view_mut::<3, 9>(3, 3)
            .copy_from(&(two_xi_t * full_a.fixed_rows::<4>(QUAT)));
        a.fixed_view_mut::<6, 9>(6, 3)
            .copy_from(&full_a.fixed_rows::<6>(VEL));
        let mut b = TangentInputJacobian::zeros();
        b.fixed_rows_mut::<3>(0)
            .copy_from(&full_b.fixed_rows::<3>(POS));
        b.fixed_rows_mut::<3>(3)
            .copy_from(&(two_xi_t * full_b.fixed_rows::<4>(QUAT)));
        b.fixed_rows_mut::<6>(6)
            .copy_from(&full_b.fixed_rows::<6>(VEL));
        Ok(TangentStepJacobians { next, a, b })
    }
}

/// The nonzero blocks of the continuous Jacobians at one point (see
/// [`Quadrotor::continuous_jacobians`] for the dense form).
struct Blocks {
    /// d q_dot / d q = R(w) / 2.
    qq: nalgebra::Matrix4<f64>,
    /// d q_dot / d w = Xi(q) / 2.
    qw: nalgebra::Matrix4x3<f64>,
    /// d v_dot / d q = (f_c / m) d b_z / d q.
    vq: nalgebra::Matrix3x4<f64>,
    /// d v_dot / d v = -diag(drag / m).
    vv: Vector3<f64>,
    /// d w_dot / d w.
    ww: Matrix3<f64>,
    /// d v_dot / d f_c = b_z / m.
    bv: Vector3<f64>,
    /// d w_dot / d tau = J^-1.
    bw: Matrix3<f64>,
}

impl Blocks {
    /// `A m` for a 13-row `m`, by blocks.
    fn apply<const C: usize>(&self, m: &SMatrix<f64, STATE_DIM, C>) -> SMatrix<f64, STATE_DIM, C> {
        let mut out = SMatrix::<f64, STATE_DIM, C>::zeros();
        let mq = m.fixed_rows::<4>(QUAT);
        let mv = m.fixed_rows::<3>(VEL);
        let mw = m.fixed_rows::<3>(RATE);
        out.fixed_rows_mut::<3>(POS).copy_from(&mv);
        out.fixed_rows_mut::<4>(QUAT)
            .copy_from(&(self.qq * mq + self.qw * mw));
        let mut v = self.vq * mq;
        for r in 0..3 {
            for c in 0..C {
                v[(r, c)] += self.vv[r] * mv[(r, c)];
            }
        }
        out.fixed_rows_mut::<3>(VEL).copy_from(&v);
        out.fixed_rows_mut::<3>(RATE).copy_from(&(self.ww * mw));
        out
    }

    /// The input Jacobian.
    fn b(&self) -> InputJacobian {
        let mut b = InputJacobian::zeros();
        b.fixed_view_mut::<3, 1>(VEL, 0).copy_from(&self.bv);
        b.fixed_view_mut::<3, 3>(RATE, 1).copy_from(&self.bw);
        b
    }
}

impl Quadrotor {
    fn blocks(&self, s: &State, u: &Input) -> Blocks {
        let q: Vector4<f64> = s.fixed_rows::<4>(QUAT).into_owned();
        let w: Vector3<f64> = s.fixed_rows::<3>(RATE).into_owned();
        let m = self.params.mass_kg;
        let jw = self.inertia * w;
        Blocks {
            qq: quat::right_pure(&w) * 0.5,
            qw: quat::xi(&q) * 0.5,
            vq: quat::body_z_jacobian(&q) * (u[0] / m),
            vv: -self.drag_per_mass,
            ww: self.inertia_inv * (jw.cross_matrix() - w.cross_matrix() * self.inertia),
            bv: quat::body_z(&q) / m,
            bw: self.inertia_inv,
        }
    }
}

fn check_step(s: &State, u: &Input, dt_s: f64) -> Result<(), ModelError> {
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(ModelError::InvalidTimeStep(dt_s));
    }
    if s.iter().any(|x| !x.is_finite()) {
        return Err(ModelError::NonFiniteInput("state"));
    }
    if u.iter().any(|x| !x.is_finite()) {
        return Err(ModelError::NonFiniteInput("input"));
    }
    let q: Vector4<f64> = s.fixed_rows::<4>(QUAT).into_owned();
    match quat::normalized(&q) {
        Some(_) => Ok(()),
        None => Err(ModelError::DegenerateQuaternion(q.norm())),
    }
}

fn normalized(mut s: State) -> Result<State, ModelError> {
    if s.iter().any(|x| !x.is_finite()) {
        return Err(ModelError::NonFiniteInput(
            "propagated state (the step diverged)",
        ));
    }
    let q: Vector4<f64> = s.fixed_rows::<4>(QUAT).into_owned();
    let unit = quat::normalized(&q).ok_or(ModelError::DegenerateQuaternion(q.norm()))?;
    s.fixed_rows_mut::<4>(QUAT).copy_from(&unit);
    Ok(s)
}

/// `s ⊞ dx`: positions, velocities and rates add; attitude is `q ⊗ exp(dtheta)`.
pub fn boxplus(s: &State, dx: &Tangent) -> State {
    let q: Vector4<f64> = s.fixed_rows::<4>(QUAT).into_owned();
    let dtheta: Vector3<f64> = dx.fixed_rows::<3>(3).into_owned();
    with_attitude(s, dx, 1.0, &quat::boxplus(&q, &dtheta))
}

/// `(s ⊞ dx, s ⊞ -dx)`, sharing one quaternion `exp` (see
/// [`quat::boxplus_pair`]): what symmetric sigma points need.
pub fn boxplus_pair(s: &State, dx: &Tangent) -> (State, State) {
    let q: Vector4<f64> = s.fixed_rows::<4>(QUAT).into_owned();
    let dtheta: Vector3<f64> = dx.fixed_rows::<3>(3).into_owned();
    let (plus, minus) = quat::boxplus_pair(&q, &dtheta);
    (
        with_attitude(s, dx, 1.0, &plus),
        with_attitude(s, dx, -1.0, &minus),
    )
}

/// `s` with `sign dx` added to its vector parts and attitude `q`.
fn with_attitude(s: &State, dx: &Tangent, sign: f64, q: &Vector4<f64>) -> State {
    let mut out = *s;
    out.fixed_rows_mut::<3>(POS)
        .axpy(sign, &dx.fixed_rows::<3>(0), 1.0);
    out.fixed_rows_mut::<4>(QUAT).copy_from(q);
    out.fixed_rows_mut::<6>(VEL)
        .axpy(sign, &dx.fixed_rows::<6>(6), 1.0);
    out
}

/// `s ⊟ s0`: the error state taking `s0` to `s` (inverse of [`boxplus`]).
pub fn boxminus(s: &State, s0: &State) -> Tangent {
    let mut out = Tangent::zeros();
    out.fixed_rows_mut::<3>(0)
        .copy_from(&(s.fixed_rows::<3>(POS) - s0.fixed_rows::<3>(POS)));
    let q: Vector4<f64> = s.fixed_rows::<4>(QUAT).into_owned();
    let q0: Vector4<f64> = s0.fixed_rows::<4>(QUAT).into_owned();
    out.fixed_rows_mut::<3>(3)
        .copy_from(&quat::boxminus(&q, &q0));
    out.fixed_rows_mut::<6>(6)
        .copy_from(&(s.fixed_rows::<6>(VEL) - s0.fixed_rows::<6>(VEL)));
    out
}

/// `d (s ⊞ dx) / d dx` at `dx = 0` (13 x 12).
pub fn tangent_lift(s: &State) -> SMatrix<f64, STATE_DIM, TANGENT_DIM> {
    let q: Vector4<f64> = s.fixed_rows::<4>(QUAT).into_owned();
    let mut m = SMatrix::<f64, STATE_DIM, TANGENT_DIM>::zeros();
    m.fixed_view_mut::<3, 3>(POS, 0).fill_with_identity();
    m.fixed_view_mut::<4, 3>(QUAT, 3)
        .copy_from(&(quat::xi(&q) * 0.5));
    m.fixed_view_mut::<6, 6>(VEL, 6).fill_with_identity();
    m
}

/// `d (s ⊟ s0) / d s` at `s = s0` (12 x 13), for a unit quaternion in `s0`.
pub fn tangent_projection(s0: &State) -> SMatrix<f64, TANGENT_DIM, STATE_DIM> {
    let q: Vector4<f64> = s0.fixed_rows::<4>(QUAT).into_owned();
    let mut m = SMatrix::<f64, TANGENT_DIM, STATE_DIM>::zeros();
    m.fixed_view_mut::<3, 3>(0, POS).fill_with_identity();
    m.fixed_view_mut::<3, 4>(3, QUAT)
        .copy_from(&(quat::xi(&q).transpose() * 2.0));
    m.fixed_view_mut::<6, 6>(6, VEL).fill_with_identity();
    m
}
