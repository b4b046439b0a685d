//! The joint vehicle-platform model as `aukf` sees it.
//!
//! Storage: the vehicle's 13 numbers `[p, q, v, w]` (quad-model's
//! [`State`]); then 6 numbers, either the unmodelled accelerations acting
//! on the vehicle, each a random walk: linear `d` (ENU, m/s^2: wind, drag,
//! a tether) and angular `alpha` (body FLU, rad/s^2: a rotor losing
//! thrust, an off-centre payload), or, when an IMU drives the prediction,
//! its biases: accelerometer `b_a` (body FLU, m/s^2) and gyro `b_g` (body
//! FLU, rad/s); then the platform's position and velocity
//! (constant-velocity model), position, velocity and acceleration
//! (constant-acceleration model), or position, velocity, turn rate,
//! tangential and vertical acceleration (coordinated turn). The tangent is
//! the vehicle's 12-dimensional error state followed by the rest, which is
//! a plain vector. Sizes: 19 / 18 (the paper's), 22 / 21 (constant
//! acceleration or coordinated turn), 25 / 24 (with the 6-block), 28 / 27
//! (both).
//!
//! The input of a step ([`JointInput`]) is the wrench the rotors produced
//! and, for the IMU's prediction, the IMU's mean body rate and specific
//! force over the step.

use aukf::{MeasurementModel, ProcessModel};
use nalgebra::{SMatrix, SVector, Vector3};
use quad_model::{Disturbance, Input, POS, Quadrotor, State, Tangent, VEL, quat};

use super::PlatformEstimate;

/// Where the blocks after the vehicle sit, in storage and in the tangent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct JointLayout {
    /// Whether the state carries the unmodelled accelerations `d` and `alpha`.
    pub disturbance: bool,
    /// Whether the platform's third block is a coordinated turn's (turn
    /// rate, tangential and vertical acceleration) rather than an
    /// acceleration vector.
    pub turn: bool,
    /// Whether an IMU drives the vehicle's prediction (strapdown), the
    /// state carrying its biases where the disturbances would be.
    pub imu: bool,
}

/// A step's input: the wrench the rotors produced `[f_c, tau]` (N, N m),
/// then the IMU's mean body rate (rad/s) and specific force (m/s^2), body
/// FLU, as measured (biases in), zero without an IMU.
pub type JointInput = SVector<f64, 10>;

/// The joint input of a wrench and, if given, an IMU's mean rate and
/// specific force.
pub(crate) fn joint_input(u: &Input, imu: Option<(&Vector3<f64>, &Vector3<f64>)>) -> JointInput {
    let mut j = JointInput::zeros();
    j.fixed_rows_mut::<4>(0).copy_from(u);
    if let Some((rate, force)) = imu {
        j.fixed_rows_mut::<3>(4).copy_from(rate);
        j.fixed_rows_mut::<3>(7).copy_from(force);
    }
    j
}

impl JointLayout {
    /// Storage offset of `d` (valid when present); `alpha` follows it.
    pub(crate) const DISTURBANCE: usize = 13;
    /// Tangent offset of `d`; `alpha` follows it.
    pub(crate) const DISTURBANCE_TANGENT: usize = 12;

    /// Whether the state holds the 6-block after the vehicle (the
    /// disturbances or the IMU's biases).
    pub(crate) fn six_block(&self) -> bool {
        self.disturbance || self.imu
    }

    /// Storage offset of the platform block.
    pub(crate) fn platform(&self) -> usize {
        13 + 6 * self.six_block() as usize
    }

    /// Tangent offset of the platform block.
    pub(crate) fn platform_tangent(&self) -> usize {
        12 + 6 * self.six_block() as usize
    }
}

/// The vehicle (quad-model dynamics driven by the wrench its rotors
/// produce, plus the estimated unmodelled acceleration) and the platform
/// (a kinematic model) in one filter.
#[derive(Debug, Clone)]
pub struct JointModel {
    /// The vehicle.
    pub quad: Quadrotor,
    /// Which blocks the state holds.
    pub layout: JointLayout,
    /// Read the angular disturbance as one rotor's lost thrust, and take
    /// that thrust off the collective
    /// ([`crate::estimator::EstimatorConfig::rotor_loss_thrust`]).
    pub rotor_loss: bool,
    /// The angular disturbance is what acts at the hover thrust and grows
    /// in proportion to the collective the rotors produce
    /// ([`crate::estimator::EstimatorConfig::torque_follows_thrust`]).
    pub torque_follows_thrust: bool,
    /// With the constant-acceleration layout, the probability that the
    /// platform holds its course ([`super::PlatformModel::SteadyOrManoeuvring`]):
    /// the platform's step is this share of one whose acceleration turns
    /// with its velocity, the rest constant acceleration's. Zero: constant
    /// acceleration.
    pub steady_probability: f64,
}

/// The pad as a surface that stops the vehicle: a predicted estimate whose
/// skids are at or below the pad, within a radius of its centre, sinks no
/// faster than the pad (an inelastic contact). Without it the prediction
/// sinks on through the pad under the thrust the vehicle lands with, and
/// after contact the estimated sink rate runs away from a vehicle that is
/// standing still. It acts on the estimate's mean
/// ([`aukf::Filter::project`]), after each prediction: on the sigma points
/// it would bias the mean upwards whenever the vehicle is within its
/// uncertainty of the pad, and the vehicle would trail its descent.
/// Positions are left to the measurements.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PadSupport {
    /// Horizontal distance from the platform's centre within which the
    /// pad holds the vehicle, m (0: never).
    pub radius_m: f64,
    /// Height of the vehicle's centre of mass above its skids, m.
    pub gear_height_m: f64,
}

impl PadSupport {
    /// No pad.
    pub const NONE: Self = Self {
        radius_m: 0.0,
        gear_height_m: 0.0,
    };

    /// Gives a vehicle at `(p, v)` that is at or below the pad at `(pad_p,
    /// pad_v)` the pad's vertical velocity if it was sinking faster.
    /// (`v` is the velocity of the state `p` belongs to.)
    /// [`Self::hold`] on the vehicle of a joint state.
    pub(crate) fn hold_joint<const X: usize>(&self, x: &mut SVector<f64, X>, layout: &JointLayout) {
        let pad = platform(x, layout);
        let p = x.fixed_rows::<3>(POS).into_owned();
        let mut v = x.fixed_rows::<3>(VEL).into_owned();
        self.hold(&p, &mut v, &pad.position_m, &pad.velocity_mps);
        x.fixed_rows_mut::<3>(VEL).copy_from(&v);
    }

    pub(crate) fn hold(
        &self,
        p: &Vector3<f64>,
        v: &mut Vector3<f64>,
        pad_p: &Vector3<f64>,
        pad_v: &Vector3<f64>,
    ) {
        let surface = pad_p[2] + self.gear_height_m;
        if p[2] <= surface && (p - pad_p).xy().norm() < self.radius_m {
            v[2] = v[2].max(pad_v[2]);
        }
    }
}

impl JointModel {
    /// The angular disturbance's share at input `u`: its collective over
    /// the hover thrust with [`Self::torque_follows_thrust`] (none on
    /// rotors that push nothing), 1 without.
    pub(crate) fn torque_scale(&self, u: &Input) -> f64 {
        crate::control::torque_share(&self.quad, self.torque_follows_thrust, u[0])
    }

    /// The rigid body's input under the angular disturbance `alpha` (at
    /// hover thrust) at the commanded `u`.
    pub(crate) fn felt(&self, u: &Input, alpha: &Vector3<f64>) -> Input {
        let alpha = alpha * self.torque_scale(u);
        self.quad
            .with_angular_disturbance(u, &alpha, self.rotor_loss)
    }

    /// The paper's layout: vehicle and platform, no disturbance.
    pub fn paper(quad: Quadrotor) -> Self {
        Self {
            quad,
            layout: JointLayout {
                disturbance: false,
                turn: false,
                imu: false,
            },
            rotor_loss: false,
            torque_follows_thrust: false,
            steady_probability: 0.0,
        }
    }
}

/// The vehicle part of a joint state.
pub(crate) fn vehicle<const X: usize>(x: &SVector<f64, X>) -> State {
    x.fixed_rows::<13>(0).into_owned()
}

/// The unmodelled acceleration, m/s^2 (zero when the layout has none).
pub(crate) fn disturbance<const X: usize>(
    x: &SVector<f64, X>,
    layout: &JointLayout,
) -> Vector3<f64> {
    if layout.disturbance {
        x.fixed_rows::<3>(JointLayout::DISTURBANCE).into_owned()
    } else {
        Vector3::zeros()
    }
}

/// The unmodelled angular acceleration, body FLU, rad/s^2 (zero when the
/// layout has none).
pub(crate) fn angular_disturbance<const X: usize>(
    x: &SVector<f64, X>,
    layout: &JointLayout,
) -> Vector3<f64> {
    if layout.disturbance {
        x.fixed_rows::<3>(JointLayout::DISTURBANCE + 3).into_owned()
    } else {
        Vector3::zeros()
    }
}

/// The IMU's biases `(accelerometer m/s^2, gyro rad/s)`, body FLU (zero
/// when the layout has none).
pub(crate) fn imu_biases<const X: usize>(
    x: &SVector<f64, X>,
    layout: &JointLayout,
) -> (Vector3<f64>, Vector3<f64>) {
    if layout.imu {
        (
            x.fixed_rows::<3>(JointLayout::DISTURBANCE).into_owned(),
            x.fixed_rows::<3>(JointLayout::DISTURBANCE + 3).into_owned(),
        )
    } else {
        (Vector3::zeros(), Vector3::zeros())
    }
}

/// The platform of a joint state: position, velocity, acceleration (zero
/// for the constant-velocity layout) and turn rate (zero but for the
/// coordinated turn).
pub(crate) fn platform<const X: usize>(
    x: &SVector<f64, X>,
    layout: &JointLayout,
) -> PlatformEstimate {
    let o = layout.platform();
    let p = x.fixed_rows::<3>(o).into_owned();
    let v = x.fixed_rows::<3>(o + 3).into_owned();
    let (a, turn_rate_radps) = match (X >= o + 9, layout.turn) {
        (false, _) => (Vector3::zeros(), 0.0),
        (true, false) => (x.fixed_rows::<3>(o + 6).into_owned(), 0.0),
        (true, true) => {
            let c = x.fixed_rows::<3>(o + 6).into_owned();
            (turn_acceleration(&v, &c), c[0])
        }
    };
    PlatformEstimate {
        position_m: p,
        velocity_mps: v,
        acceleration_mps2: a,
        turn_rate_radps,
        heave: None,
    }
}

/// Below this horizontal speed, m/s, a coordinated turn's tangential
/// acceleration fades with the speed: at rest the heading it acts along is
/// not defined.
pub(crate) const TURN_MIN_SPEED_MPS: f64 = 0.5;

/// The acceleration of a coordinated turn `c = (turn rate, tangential
/// acceleration, vertical acceleration)` at velocity `v`: `omega e3 x v`
/// plus the tangential part along the horizontal velocity.
pub(crate) fn turn_acceleration(v: &Vector3<f64>, c: &Vector3<f64>) -> Vector3<f64> {
    let (omega, tangential, vertical) = (c[0], c[1], c[2]);
    let along = Vector3::new(v[0], v[1], 0.0) / v.xy().norm().max(TURN_MIN_SPEED_MPS);
    Vector3::new(-omega * v[1], omega * v[0], 0.0) + along * tangential + Vector3::z() * vertical
}

/// The rate, rad/s, at which a platform moving at `v` with acceleration `a`
/// turns if it holds its course: the horizontal normal part of `a` over the
/// speed, fading with the square of the speed below [`TURN_MIN_SPEED_MPS`],
/// where the heading is not defined.
pub(crate) fn implied_turn_rate(v: &Vector3<f64>, a: &Vector3<f64>) -> f64 {
    let floor = TURN_MIN_SPEED_MPS * TURN_MIN_SPEED_MPS;
    (v[0] * a[1] - v[1] * a[0]) / v.xy().norm_squared().max(floor)
}

/// The platform's step over `dt_s` as a blend: the share `steady` of a
/// platform that holds its course (its velocity and acceleration turning at
/// [`implied_turn_rate`], the tangential acceleration held), the rest at
/// constant acceleration. A steady turn's acceleration turns with it, which
/// the constant-acceleration model sees only late, through noisy positions.
pub(crate) fn steered_step(e: &PlatformEstimate, dt_s: f64, steady: f64) -> PlatformEstimate {
    let constant = platform_step(e, dt_s);
    if steady == 0.0 {
        return constant;
    }
    let turning = PlatformEstimate {
        turn_rate_radps: implied_turn_rate(&e.velocity_mps, &e.acceleration_mps2),
        ..*e
    };
    let held = platform_step(&turning, dt_s);
    let blend = |a: Vector3<f64>, b: Vector3<f64>| a + (b - a) * steady;
    PlatformEstimate {
        position_m: blend(constant.position_m, held.position_m),
        velocity_mps: blend(constant.velocity_mps, held.velocity_mps),
        acceleration_mps2: blend(constant.acceleration_mps2, held.acceleration_mps2),
        ..*e
    }
}

/// The platform's kinematics over `dt_s`: its velocity turning at the turn
/// rate, the rest of its acceleration turning with it (constant velocity,
/// constant acceleration and the coordinated turn in one step; with no turn
/// it is the constant-acceleration step exactly).
pub(crate) fn platform_step(e: &PlatformEstimate, dt_s: f64) -> PlatformEstimate {
    let (v, w) = (e.velocity_mps, e.turn_rate_radps);
    if w == 0.0 {
        let a = e.acceleration_mps2;
        return PlatformEstimate {
            position_m: e.position_m + v * dt_s + a * (0.5 * dt_s * dt_s),
            velocity_mps: v + a * dt_s,
            ..*e
        };
    }
    let rest = e.acceleration_mps2 - Vector3::new(-w * v[1], w * v[0], 0.0);
    let (s, c) = (w * dt_s).sin_cos();
    let turn = |u: Vector3<f64>| Vector3::new(c * u[0] - s * u[1], s * u[0] + c * u[1], u[2]);
    let v_next = turn(v + rest * dt_s);
    let rest_next = turn(rest);
    PlatformEstimate {
        position_m: e.position_m + (v + v_next) * (0.5 * dt_s),
        velocity_mps: v_next,
        acceleration_mps2: rest_next + Vector3::new(-w * v_next[1], w * v_next[0], 0.0),
        ..*e
    }
}

fn propagate<const X: usize>(
    m: &JointModel,
    x: &SVector<f64, X>,
    u: &JointInput,
    dt: f64,
) -> SVector<f64, X> {
    let mut y = *x;
    let v = if m.layout.imu {
        strapdown(m, x, u, dt)
    } else {
        rotor_model(m, x, &u.fixed_rows::<4>(0).into_owned(), dt)
    };
    y.fixed_rows_mut::<13>(0).copy_from(&v);
    // The coordinated turn's third block (turn rate and accelerations) is
    // constant; an acceleration turns with a platform that holds its course.
    let o = m.layout.platform();
    let next = steered_step(&platform(x, &m.layout), dt, m.steady_probability);
    y.fixed_rows_mut::<3>(o).copy_from(&next.position_m);
    y.fixed_rows_mut::<3>(o + 3).copy_from(&next.velocity_mps);
    if X >= o + 9 && !m.layout.turn {
        y.fixed_rows_mut::<3>(o + 6)
            .copy_from(&next.acceleration_mps2);
    }
    y
}

/// The vehicle's step on its rotors' wrench and the estimated disturbances.
fn rotor_model<const X: usize>(m: &JointModel, x: &SVector<f64, X>, u: &Input, dt: f64) -> State {
    let push = Disturbance {
        force_n: disturbance(x, &m.layout) * m.quad.params().mass_kg,
        wind_mps: Vector3::zeros(),
    };
    let u = m.felt(u, &angular_disturbance(x, &m.layout));
    // A step that cannot be taken (non-finite data) propagates NaN, which
    // the filter reports as divergence and refuses.
    m.quad
        .step_disturbed(&vehicle(x), &u, &push, dt)
        .unwrap_or(State::repeat(f64::NAN))
}

/// The vehicle's step on the IMU's rate and specific force, less the
/// estimated biases; the biases themselves are random walks.
fn strapdown<const X: usize>(
    m: &JointModel,
    x: &SVector<f64, X>,
    u: &JointInput,
    dt: f64,
) -> State {
    let (b_a, b_g) = imu_biases(x, &m.layout);
    let rate = u.fixed_rows::<3>(4) - b_g;
    let force = u.fixed_rows::<3>(7) - b_a;
    quad_model::strapdown_step(&vehicle(x), &rate, &force, m.quad.params().gravity_mps2, dt)
}

fn boxplus<const X: usize, const D: usize>(
    x: &SVector<f64, X>,
    dx: &SVector<f64, D>,
) -> SVector<f64, X> {
    let dv: Tangent = dx.fixed_rows::<12>(0).into_owned();
    with_vehicle(x, dx, 1.0, &quad_model::boxplus(&vehicle(x), &dv))
}

fn boxplus_pair<const X: usize, const D: usize>(
    x: &SVector<f64, X>,
    dx: &SVector<f64, D>,
) -> (SVector<f64, X>, SVector<f64, X>) {
    let dv: Tangent = dx.fixed_rows::<12>(0).into_owned();
    let (plus, minus) = quad_model::boxplus_pair(&vehicle(x), &dv);
    (
        with_vehicle(x, dx, 1.0, &plus),
        with_vehicle(x, dx, -1.0, &minus),
    )
}

/// `x` with vehicle `v` and `sign dx` added to everything after the
/// vehicle: plain vectors, one storage slot per tangent slot.
fn with_vehicle<const X: usize, const D: usize>(
    x: &SVector<f64, X>,
    dx: &SVector<f64, D>,
    sign: f64,
    v: &State,
) -> SVector<f64, X> {
    let mut y = *x;
    y.fixed_rows_mut::<13>(0).copy_from(v);
    for i in 0..X - 13 {
        y[13 + i] += sign * dx[12 + i];
    }
    y
}

fn boxminus<const X: usize, const D: usize>(
    a: &SVector<f64, X>,
    b: &SVector<f64, X>,
) -> SVector<f64, D> {
    let mut d = SVector::<f64, D>::zeros();
    d.fixed_rows_mut::<12>(0)
        .copy_from(&quad_model::boxminus(&vehicle(a), &vehicle(b)));
    for i in 0..X - 13 {
        d[12 + i] = a[13 + i] - b[13 + i];
    }
    d
}

fn jacobian<const X: usize, const D: usize>(
    m: &JointModel,
    x: &SVector<f64, X>,
    u: &JointInput,
    dt: f64,
) -> Option<SMatrix<f64, D, D>> {
    if m.layout.imu {
        return Some(numeric_jacobian(m, x, u, dt));
    }
    let u = &u.fixed_rows::<4>(0).into_owned();
    // A constant force enters the rigid body additively, so the vehicle's
    // Jacobian does not depend on it; a constant torque is part of the input.
    let scale = m.torque_scale(u);
    let alpha_at_hover = angular_disturbance(x, &m.layout);
    let alpha = alpha_at_hover * scale;
    let u = m.felt(u, &alpha_at_hover);
    let j = m.quad.step_tangent_jacobians(&vehicle(x), &u, dt).ok()?;
    let mut f = SMatrix::<f64, D, D>::identity();
    f.fixed_view_mut::<12, 12>(0, 0).copy_from(&j.a);
    if m.layout.disturbance {
        // Position and velocity feel d as they feel a constant acceleration;
        // alpha is the torque J alpha added to the input (and, read as a
        // rotor's loss, the thrust it takes off).
        let c = JointLayout::DISTURBANCE_TANGENT;
        for i in 0..3 {
            f[(i, c + i)] = 0.5 * dt * dt;
            f[(6 + i, c + i)] = dt;
        }
        let mut by_alpha = j.b.fixed_columns::<3>(1) * m.quad.params().inertia_kgm2;
        if m.rotor_loss {
            let grad = m.quad.rotor_loss(&alpha).gradient;
            by_alpha -= j.b.column(0) * grad.transpose();
        }
        by_alpha *= scale;
        f.fixed_view_mut::<12, 3>(0, c + 3).copy_from(&by_alpha);
    }
    let o = m.layout.platform_tangent();
    if m.layout.turn {
        turn_jacobian(
            &mut f,
            o,
            x.fixed_rows::<6>(m.layout.platform() + 3).into_owned(),
            dt,
        );
        return Some(f);
    }
    let blocks = (D - o) / 3;
    if blocks >= 3 && m.steady_probability > 0.0 {
        steered_jacobian(&mut f, o, &platform(x, &m.layout), dt, m.steady_probability);
        return Some(f);
    }
    // Kinematic chain p <- v <- a.
    for i in 0..3 {
        let r = o + i;
        f[(r, r + 3)] = dt;
        if blocks >= 3 {
            f[(r, r + 6)] = 0.5 * dt * dt;
            f[(r + 3, r + 6)] = dt;
        }
    }
    Some(f)
}

/// The step's Jacobian by central differences on the tangent (the
/// strapdown step's, for the EKF): the step is cheap, and its closed-form
/// rotation integrals make the analytic one long.
fn numeric_jacobian<const X: usize, const D: usize>(
    m: &JointModel,
    x: &SVector<f64, X>,
    u: &JointInput,
    dt: f64,
) -> SMatrix<f64, D, D> {
    central_differences(x, |a, b| {
        boxminus(&propagate(m, a, u, dt), &propagate(m, b, u, dt))
    })
}

/// `d f / d dx` at `x` by central differences on the tangent, from
/// `difference(x ⊞ h e_i, x ⊞ -h e_i) = f(x ⊞ h e_i) ⊟ f(x ⊞ -h e_i)`.
fn central_differences<const X: usize, const D: usize, const R: usize>(
    x: &SVector<f64, X>,
    difference: impl Fn(&SVector<f64, X>, &SVector<f64, X>) -> SVector<f64, R>,
) -> SMatrix<f64, R, D> {
    const STEP: f64 = 1e-6;
    let mut j = SMatrix::<f64, R, D>::zeros();
    for i in 0..D {
        let mut dx = SVector::<f64, D>::zeros();
        dx[i] = STEP;
        let (plus, minus) = boxplus_pair(x, &dx);
        j.set_column(i, &(difference(&plus, &minus) / (2.0 * STEP)));
    }
    j
}

/// The platform block of [`steered_step`]'s Jacobian by central
/// differences (its turn is a ratio of the state's entries): rows and
/// columns `o..o + 9`, position, velocity and acceleration.
fn steered_jacobian<const D: usize>(
    f: &mut SMatrix<f64, D, D>,
    o: usize,
    e: &PlatformEstimate,
    dt: f64,
    steady: f64,
) {
    const STEP: f64 = 1e-6;
    let flat = |e: &PlatformEstimate| {
        let mut v = SVector::<f64, 9>::zeros();
        v.fixed_rows_mut::<3>(0).copy_from(&e.position_m);
        v.fixed_rows_mut::<3>(3).copy_from(&e.velocity_mps);
        v.fixed_rows_mut::<3>(6).copy_from(&e.acceleration_mps2);
        v
    };
    let nudged = |i: usize, h: f64| {
        let mut n = *e;
        let block = match i / 3 {
            0 => &mut n.position_m,
            1 => &mut n.velocity_mps,
            _ => &mut n.acceleration_mps2,
        };
        block[i % 3] += h;
        flat(&steered_step(&n, dt, steady))
    };
    for i in 0..9 {
        let column = (nudged(i, STEP) - nudged(i, -STEP)) / (2.0 * STEP);
        f.fixed_view_mut::<9, 1>(o, o + i).copy_from(&column);
    }
}

/// The coordinated turn's platform block of the step Jacobian, exact for
/// [`platform_step`]: `v' = R(omega dt) (v + r dt)` with `r = a_t v_h / max(|v_h|,
/// TURN_MIN_SPEED_MPS) + a_z e3`, `p' = p + (v + v') dt / 2`, the turn block
/// `c = (omega, a_t, a_z)` constant; `vc` holds `v` and `c`.
fn turn_jacobian<const D: usize>(
    f: &mut SMatrix<f64, D, D>,
    o: usize,
    vc: nalgebra::Vector6<f64>,
    dt: f64,
) {
    type M3 = SMatrix<f64, 3, 3>;
    let (v, c) = (
        vc.fixed_rows::<3>(0).into_owned(),
        vc.fixed_rows::<3>(3).into_owned(),
    );
    let (omega, tangential) = (c[0], c[1]);
    let h = Vector3::new(v[0], v[1], 0.0);
    let speed = h.norm();
    let scale = speed.max(TURN_MIN_SPEED_MPS);
    // d (v_h / scale) / d v: horizontal only.
    let mut along_dv = if speed > TURN_MIN_SPEED_MPS {
        let u = h / speed;
        (M3::identity() - u * u.transpose()) / speed
    } else {
        M3::identity() / TURN_MIN_SPEED_MPS
    };
    along_dv.row_mut(2).fill(0.0);
    along_dv.column_mut(2).fill(0.0);
    let moved = v + (h / scale * tangential + Vector3::z() * c[2]) * dt;
    let (s, co) = (omega * dt).sin_cos();
    let rot = M3::new(co, -s, 0.0, s, co, 0.0, 0.0, 0.0, 1.0);
    let d_rot = M3::new(-s, -co, 0.0, co, -s, 0.0, 0.0, 0.0, 0.0);
    let dv_dv = rot * (M3::identity() + along_dv * (tangential * dt));
    let mut dv_dc = M3::zeros();
    dv_dc.set_column(0, &(d_rot * moved * dt));
    dv_dc.set_column(1, &(rot * h * (dt / scale)));
    dv_dc.set_column(2, &(Vector3::z() * dt));
    let half = 0.5 * dt;
    f.fixed_view_mut::<3, 3>(o, o + 3)
        .copy_from(&((M3::identity() + dv_dv) * half));
    f.fixed_view_mut::<3, 3>(o + 3, o + 3).copy_from(&dv_dv);
    f.fixed_view_mut::<3, 3>(o, o + 6)
        .copy_from(&(dv_dc * half));
    f.fixed_view_mut::<3, 3>(o + 3, o + 6).copy_from(&dv_dc);
}

macro_rules! joint_process {
    ($x:literal, $d:literal) => {
        impl ProcessModel<$x, $d, 10> for JointModel {
            fn propagate(
                &self,
                x: &SVector<f64, $x>,
                u: &JointInput,
                dt_s: f64,
            ) -> SVector<f64, $x> {
                propagate(self, x, u, dt_s)
            }
            fn boxplus(&self, x: &SVector<f64, $x>, dx: &SVector<f64, $d>) -> SVector<f64, $x> {
                boxplus(x, dx)
            }
            fn boxplus_pair(
                &self,
                x: &SVector<f64, $x>,
                dx: &SVector<f64, $d>,
            ) -> (SVector<f64, $x>, SVector<f64, $x>) {
                boxplus_pair(x, dx)
            }
            fn boxminus(&self, a: &SVector<f64, $x>, b: &SVector<f64, $x>) -> SVector<f64, $d> {
                boxminus(a, b)
            }
            fn jacobian(
                &self,
                x: &SVector<f64, $x>,
                u: &JointInput,
                dt_s: f64,
            ) -> Option<SMatrix<f64, $d, $d>> {
                jacobian(self, x, u, dt_s)
            }
        }
    };
}
joint_process!(19, 18);
joint_process!(22, 21);
joint_process!(25, 24);
joint_process!(28, 27);

/// The vehicle's position (ENU, m), e.g. from motion capture or RTK GNSS.
#[derive(Debug, Clone, Copy, Default)]
pub struct VehiclePosition;

/// The vehicle's attitude (Hamilton quaternion, FLU body to ENU), with a
/// 3-dimensional rotation-vector residual.
#[derive(Debug, Clone, Copy, Default)]
pub struct VehicleAttitude;

/// The platform's position (ENU, m): the pad centre's surface point,
/// `age_s` before the state's time.
#[derive(Debug, Clone, Copy)]
pub struct PlatformPosition {
    /// Where the platform block sits in the state.
    pub layout: JointLayout,
    /// How long before the state's time the sample was taken, s (0: at it).
    /// The platform's state is predicted back by it
    /// ([`super::PlatformEstimate::predict`]) and measured there: the
    /// retrodicted measurement of out-of-sequence tracking, which reads a
    /// late sample's innovation through the estimate's velocity and
    /// acceleration uncertainty, not as the position's alone.
    pub age_s: f64,
}

/// The platform's velocity (ENU, m/s): its own odometry, GNSS velocity or
/// inertial navigation, sent over the link; `age_s` as
/// [`PlatformPosition::age_s`].
#[derive(Debug, Clone, Copy)]
pub struct PlatformVelocity {
    /// Where the platform block sits in the state.
    pub layout: JointLayout,
    /// How long before the state's time the sample was taken, s.
    pub age_s: f64,
}

impl PlatformPosition {
    fn retrodicted<const X: usize>(&self, x: &SVector<f64, X>) -> SVector<f64, 3> {
        platform(x, &self.layout).predict(-self.age_s).position_m
    }
}

impl PlatformVelocity {
    fn retrodicted<const X: usize>(&self, x: &SVector<f64, X>) -> SVector<f64, 3> {
        platform(x, &self.layout).predict(-self.age_s).velocity_mps
    }
}

/// The pad centre seen by a camera on the vehicle: its position in the
/// camera's optical frame (x right, y down, z along the optical axis), m,
/// as a fiducial detector reports it.
#[derive(Debug, Clone, Copy)]
pub struct PadInCamera {
    /// Where the platform block sits in the state.
    pub layout: JointLayout,
    /// The camera's position, body FLU, m.
    pub position_m: Vector3<f64>,
    /// The camera's optical axes in the body frame (columns x, y, z).
    pub axes: nalgebra::Matrix3<f64>,
}

impl PadInCamera {
    fn see<const X: usize>(&self, x: &SVector<f64, X>) -> Vector3<f64> {
        let q = x.fixed_rows::<4>(quad_model::QUAT).into_owned();
        let pad = x.fixed_rows::<3>(self.layout.platform());
        let body = quat::rotation_matrix(&q).transpose() * (pad - x.fixed_rows::<3>(POS));
        self.axes.transpose() * (body - self.position_m)
    }
}

/// The range a rangefinder on the vehicle measures along the body's down
/// axis to a horizontal surface: the pad's (`deck`) or the ground's, at
/// height zero, m.
#[derive(Debug, Clone, Copy)]
pub struct RangeToSurface {
    /// Where the platform block sits in the state.
    pub layout: JointLayout,
    /// The rangefinder's position, body FLU, m.
    pub position_m: Vector3<f64>,
    /// Whether the ray meets the pad (else the ground).
    pub deck: bool,
}

impl RangeToSurface {
    fn range<const X: usize>(&self, x: &SVector<f64, X>) -> f64 {
        let (from, down) = self.ray(x);
        let surface = if self.deck {
            x[self.layout.platform() + 2]
        } else {
            0.0
        };
        (from[2] - surface) / -down[2]
    }

    /// The ray's origin and direction, ENU.
    pub(crate) fn ray<const X: usize>(&self, x: &SVector<f64, X>) -> (Vector3<f64>, Vector3<f64>) {
        let r = quat::rotation_matrix(&x.fixed_rows::<4>(quad_model::QUAT).into_owned());
        (
            x.fixed_rows::<3>(POS) + r * self.position_m,
            -r.column(2).into_owned(),
        )
    }
}

/// `d h(x ⊞ dx) / d dx` at 0 by central differences on the tangent, for
/// a plain-vector measurement: the EKF's Jacobian of the relative sensors,
/// whose closed forms are long for what they are used for.
fn measurement_jacobian<const X: usize, const D: usize, const Z: usize>(
    x: &SVector<f64, X>,
    h: impl Fn(&SVector<f64, X>) -> SVector<f64, Z>,
) -> SMatrix<f64, Z, D> {
    central_differences(x, |a, b| h(a) - h(b))
}

/// `d z / d dx`: identity on three tangent components starting at `col`.
fn selector<const D: usize>(col: usize) -> SMatrix<f64, 3, D> {
    let mut h = SMatrix::<f64, 3, D>::zeros();
    h.fixed_view_mut::<3, 3>(0, col).fill_with_identity();
    h
}

macro_rules! joint_sensors {
    ($x:literal, $d:literal) => {
        impl MeasurementModel<$x, $d, 3, 3> for VehiclePosition {
            fn measure(&self, x: &SVector<f64, $x>) -> SVector<f64, 3> {
                x.fixed_rows::<3>(quad_model::POS).into_owned()
            }
            fn jacobian(&self, _x: &SVector<f64, $x>) -> Option<SMatrix<f64, 3, $d>> {
                Some(selector(0))
            }
        }
        impl MeasurementModel<$x, $d, 4, 3> for VehicleAttitude {
            fn measure(&self, x: &SVector<f64, $x>) -> SVector<f64, 4> {
                x.fixed_rows::<4>(quad_model::QUAT).into_owned()
            }
            fn residual(&self, z: &SVector<f64, 4>, z_ref: &SVector<f64, 4>) -> SVector<f64, 3> {
                quat::boxminus(z, z_ref)
            }
            fn boxplus(&self, z: &SVector<f64, 4>, dz: &SVector<f64, 3>) -> SVector<f64, 4> {
                quat::boxplus(z, dz)
            }
            // Body-frame errors on both sides: (q ⊞ d) ⊟ q = d.
            fn jacobian(&self, _x: &SVector<f64, $x>) -> Option<SMatrix<f64, 3, $d>> {
                Some(selector(3))
            }
        }
        impl MeasurementModel<$x, $d, 3, 3> for PlatformPosition {
            fn measure(&self, x: &SVector<f64, $x>) -> SVector<f64, 3> {
                if self.age_s == 0.0 {
                    return x.fixed_rows::<3>(self.layout.platform()).into_owned();
                }
                self.retrodicted(x)
            }
            fn jacobian(&self, x: &SVector<f64, $x>) -> Option<SMatrix<f64, 3, $d>> {
                if self.age_s == 0.0 {
                    return Some(selector(self.layout.platform_tangent()));
                }
                Some(measurement_jacobian::<$x, $d, 3>(x, |y| {
                    self.retrodicted(y)
                }))
            }
        }
        impl MeasurementModel<$x, $d, 3, 3> for PadInCamera {
            fn measure(&self, x: &SVector<f64, $x>) -> SVector<f64, 3> {
                self.see(x)
            }
            fn jacobian(&self, x: &SVector<f64, $x>) -> Option<SMatrix<f64, 3, $d>> {
                Some(measurement_jacobian::<$x, $d, 3>(x, |y| self.see(y)))
            }
        }
        impl MeasurementModel<$x, $d, 1, 1> for RangeToSurface {
            fn measure(&self, x: &SVector<f64, $x>) -> SVector<f64, 1> {
                SVector::<f64, 1>::new(self.range(x))
            }
            fn jacobian(&self, x: &SVector<f64, $x>) -> Option<SMatrix<f64, 1, $d>> {
                Some(measurement_jacobian::<$x, $d, 1>(x, |y| {
                    SVector::<f64, 1>::new(self.range(y))
                }))
            }
        }
        // The velocity follows the position in storage and tangent alike.
        impl MeasurementModel<$x, $d, 3, 3> for PlatformVelocity {
            fn measure(&self, x: &SVector<f64, $x>) -> SVector<f64, 3> {
                if self.age_s == 0.0 {
                    return x.fixed_rows::<3>(self.layout.platform() + 3).into_owned();
                }
                self.retrodicted(x)
            }
            fn jacobian(&self, x: &SVector<f64, $x>) -> Option<SMatrix<f64, 3, $d>> {
                if self.age_s == 0.0 {
                    return Some(selector(self.layout.platform_tangent() + 3));
                }
                Some(measurement_jacobian::<$x, $d, 3>(x, |y| {
                    self.retrodicted(y)
                }))
            }
        }
    };
}
joint_sensors!(19, 18);
joint_sensors!(22, 21);
joint_sensors!(25, 24);
joint_sensors!(28, 27);

#[cfg(test)]
mod tests {
    use super::*;

    fn estimate(p: Vector3<f64>, v: Vector3<f64>, a: Vector3<f64>, w: f64) -> PlatformEstimate {
        PlatformEstimate {
            position_m: p,
            velocity_mps: v,
            acceleration_mps2: a,
            turn_rate_radps: w,
            heave: None,
        }
    }

    /// Without a turn the step is the constant-acceleration one, exactly;
    /// with one, a platform on a circle stays on it, a lap later.
    #[test]
    fn the_platform_step_is_constant_acceleration_or_a_turn() {
        let (p, v, a) = (
            Vector3::new(1.0, -2.0, 0.3),
            Vector3::new(0.7, 0.2, 0.05),
            Vector3::new(-0.3, 0.4, 0.1),
        );
        let dt = 0.37;
        let next = platform_step(&estimate(p, v, a, 0.0), dt);
        assert!((next.position_m - (p + v * dt + a * (0.5 * dt * dt))).amax() < 1e-15);
        assert!((next.velocity_mps - (v + a * dt)).amax() < 1e-15);
        assert_eq!(next.acceleration_mps2, a);
        // Radius 2 m at 1.5 m/s, counter-clockwise, from (2, 0).
        let (r, speed) = (2.0, 1.5);
        let w = speed / r;
        let mut e = estimate(
            Vector3::new(r, 0.0, 0.1),
            Vector3::new(0.0, speed, 0.0),
            Vector3::new(-speed * w, 0.0, 0.0),
            w,
        );
        let lap = core::f64::consts::TAU / w;
        let steps = 1000;
        for _ in 0..steps {
            e = platform_step(&e, lap / steps as f64);
        }
        // Trapezoidal positions: an error of order (w dt)^2 r per lap.
        assert!(
            (e.position_m - Vector3::new(r, 0.0, 0.1)).norm() < 1e-3,
            "{e:?}"
        );
        assert!((e.velocity_mps - Vector3::new(0.0, speed, 0.0)).norm() < 1e-9);
        assert!((e.acceleration_mps2 - Vector3::new(-speed * w, 0.0, 0.0)).norm() < 1e-9);
        // The state's turn block gives the same acceleration.
        let c = Vector3::new(w, 0.0, 0.0);
        assert!((turn_acceleration(&e.velocity_mps, &c) - e.acceleration_mps2).norm() < 1e-9);
    }

    /// Below the pad and over it, the vehicle sinks no faster than the
    /// pad, where it is; beside it, or above it, nothing changes.
    #[test]
    fn the_pad_stops_a_vehicle_only_over_it() {
        let s = PadSupport {
            radius_m: 0.25,
            gear_height_m: 0.1,
        };
        let pad_p = Vector3::new(1.0, 2.0, 0.5);
        let pad_v = Vector3::new(0.3, 0.0, 0.05);
        let run = |s: &PadSupport, p: Vector3<f64>, v: Vector3<f64>| {
            let mut v = v;
            s.hold(&p, &mut v, &pad_p, &pad_v);
            v
        };
        let sinking = Vector3::new(0.3, 0.0, -0.4);
        let below = Vector3::new(1.1, 2.0, 0.55);
        assert_eq!(run(&s, below, sinking), Vector3::new(0.3, 0.0, 0.05));
        // Rising off the pad faster than it rises: kept.
        let rising = Vector3::new(0.0, 0.0, 0.4);
        assert_eq!(run(&s, below, rising), rising);
        // Beside the pad, above it, or without a pad: free.
        for p in [Vector3::new(1.3, 2.0, 0.55), Vector3::new(1.1, 2.0, 0.65)] {
            assert_eq!(run(&s, p, sinking), sinking);
        }
        assert_eq!(run(&PadSupport::NONE, below, sinking), sinking);
    }
}
