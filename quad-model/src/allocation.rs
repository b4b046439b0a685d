//! The rotor allocation matrix G: wrench `[f_c, tau_x, tau_y, tau_z] = G T`.
//!
//! The paper prints a G whose second and third rows are proportional, so its
//! G is singular (paper-notes, erratum 1). This module derives G from the
//! rotor positions and spin directions instead:
//! `tau = sum_i r_i x (0, 0, T_i) + s_i (k_q / k_t) T_i e_z`,
//! which for PX4's quad X reproduces the corrected rows of the notes.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)] // Float methods without std: nalgebra's traits, on libm.
use nalgebra::{ComplexField, RealField};
use nalgebra::{Matrix4, Vector3, Vector4};

use crate::{ModelError, QuadParams};

/// Smallest singular value over largest below which G counts as singular.
/// A real airframe sits near 1e-2 (the yaw row is k_q/k_t ~ 0.016 m against
/// arms of ~0.2 m); 1e-9 only rejects geometry that is degenerate.
const SINGULAR_RATIO: f64 = 1e-9;

/// A wrench: collective thrust (N, along body +z) and body torque (N m, FLU).
pub type Wrench = Vector4<f64>;

/// Rotor allocation of one vehicle, built once from validated parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Allocation {
    g: Matrix4<f64>,
    g_inv: Matrix4<f64>,
    thrust_min_n: f64,
    thrust_max_n: f64,
    thrust_coefficient: f64,
}

/// A wrench after [`Allocation::saturate`], with the rotor thrusts that make it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Saturation {
    /// The feasible wrench actually produced.
    pub wrench: Wrench,
    /// Rotor thrusts, N, each inside the rotor limits.
    pub thrusts_n: Vector4<f64>,
    /// Whether the requested wrench had to be changed.
    pub clipped: bool,
}

/// A product set of a thrust interval and a symmetric torque box that lies
/// entirely inside the vehicle's feasible wrench set.
///
/// The feasible set of `T_min <= G^-1 u <= T_max` is a polytope, not a
/// product: at the extremes of collective thrust no torque is left. The paper's
/// analysis treats it as "thrust interval x torque box"; this is the honest
/// version of that box, for a thrust interval the caller chooses.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct WrenchBox {
    /// Lower end of the collective-thrust interval, N.
    pub thrust_min_n: f64,
    /// Upper end of the collective-thrust interval, N.
    pub thrust_max_n: f64,
    /// Half-widths of the torque box, N m: `|tau_j| <= torque_max_nm[j]`.
    pub torque_max_nm: Vector3<f64>,
}

impl Allocation {
    /// Derives G from the rotor geometry and checks that it is invertible and
    /// that zero torque is reachable with every rotor pushing.
    pub fn new(params: &QuadParams) -> Result<Self, ModelError> {
        params.validate()?;
        let yaw_per_thrust = params.torque_coefficient / params.thrust_coefficient;
        let mut g = Matrix4::zeros();
        for (i, rotor) in params.rotors.iter().enumerate() {
            let torque = rotor.position_m.cross(&Vector3::z());
            g[(0, i)] = 1.0;
            g[(1, i)] = torque[0];
            g[(2, i)] = torque[1];
            g[(3, i)] = torque[2] + rotor.spin.yaw_sign() * yaw_per_thrust;
        }
        let sv = g.singular_values();
        let ratio = sv.min() / sv.max();
        let g_inv = match g.try_inverse() {
            Some(inv) if ratio > SINGULAR_RATIO => inv,
            _ => return Err(ModelError::SingularAllocation { ratio }),
        };
        if g_inv.column(0).iter().any(|&a| a <= 0.0) {
            return Err(ModelError::UnbalancedGeometry);
        }
        Ok(Self {
            g,
            g_inv,
            thrust_min_n: params.rotor_thrust_min_n,
            thrust_max_n: params.rotor_thrust_max_n,
            thrust_coefficient: params.thrust_coefficient,
        })
    }

    /// G itself.
    pub fn matrix(&self) -> &Matrix4<f64> {
        &self.g
    }

    /// G^-1, wrench to rotor thrusts.
    pub fn inverse(&self) -> &Matrix4<f64> {
        &self.g_inv
    }

    /// Per-rotor thrust limits `(T_min, T_max)`, N.
    pub fn rotor_thrust_limits_n(&self) -> (f64, f64) {
        (self.thrust_min_n, self.thrust_max_n)
    }

    /// Wrench produced by rotor thrusts (N).
    pub fn wrench(&self, thrusts_n: &Vector4<f64>) -> Wrench {
        self.g * thrusts_n
    }

    /// Rotor thrusts (N) that produce a wrench, ignoring limits.
    pub fn thrusts(&self, wrench: &Wrench) -> Vector4<f64> {
        self.g_inv * wrench
    }

    /// Rotor speeds (rad/s) for rotor thrusts, from `T = k_t Omega^2`.
    pub fn rotor_speeds(&self, thrusts_n: &Vector4<f64>) -> Result<Vector4<f64>, ModelError> {
        if thrusts_n.iter().any(|t| !t.is_finite()) {
            return Err(ModelError::NonFiniteInput("rotor thrusts"));
        }
        if let Some((index, &thrust_n)) = thrusts_n.iter().enumerate().find(|(_, t)| **t < 0.0) {
            return Err(ModelError::NegativeThrust { index, thrust_n });
        }
        Ok(thrusts_n.map(|t| (t / self.thrust_coefficient).sqrt()))
    }

    /// Rotor thrusts (N) for rotor speeds (rad/s); the sign of a speed is ignored.
    pub fn thrusts_from_speeds(&self, speeds_radps: &Vector4<f64>) -> Vector4<f64> {
        speeds_radps.map(|w| self.thrust_coefficient * w * w)
    }

    /// Whether a wrench is producible, with rotor thrusts allowed `tol_n` outside the limits.
    pub fn is_feasible(&self, wrench: &Wrench, tol_n: f64) -> bool {
        self.thrusts(wrench)
            .iter()
            .all(|&t| t >= self.thrust_min_n - tol_n && t <= self.thrust_max_n + tol_n)
    }

    /// Collective thrust interval (N) reachable with zero torque.
    pub fn collective_thrust_range_n(&self) -> (f64, f64) {
        let share = self.g_inv.column(0);
        let lo = share
            .iter()
            .map(|a| self.thrust_min_n / a)
            .fold(f64::MIN, f64::max);
        let hi = share
            .iter()
            .map(|a| self.thrust_max_n / a)
            .fold(f64::MAX, f64::min);
        (lo, hi)
    }

    /// The feasible wrench nearest to the request, by priority: collective
    /// thrust first, then roll/pitch torque, then yaw torque.
    ///
    /// Collective thrust is clamped to [`Self::collective_thrust_range_n`];
    /// the roll/pitch torque is then scaled down (keeping its direction) as
    /// far as needed, and the yaw torque likewise with what is left. This is
    /// the order a multirotor needs to stay upright, and the one PX4's mixer
    /// uses. Non-finite requests give every rotor its minimum thrust,
    /// with `clipped` set, so that no NaN ever reaches a rotor.
    pub fn saturate(&self, wrench: &Wrench) -> Saturation {
        if wrench.iter().any(|x| !x.is_finite()) {
            let thrusts_n = Vector4::repeat(self.thrust_min_n);
            return Saturation {
                wrench: self.wrench(&thrusts_n),
                thrusts_n,
                clipped: true,
            };
        }
        let (f_lo, f_hi) = self.collective_thrust_range_n();
        let f = wrench[0].clamp(f_lo, f_hi);
        let mut t = self.g_inv.column(0) * f;
        let roll_pitch = self.g_inv.column(1) * wrench[1] + self.g_inv.column(2) * wrench[2];
        let s_rp = self.max_step(&t, &roll_pitch).min(1.0);
        t += roll_pitch * s_rp;
        let yaw = self.g_inv.column(3) * wrench[3];
        let s_y = self.max_step(&t, &yaw).min(1.0);
        t += yaw * s_y;
        // Rounding can leave a thrust a few ulps outside; the clamp changes
        // the wrench by far less than any tolerance a caller would use.
        let thrusts_n = t.map(|x| x.clamp(self.thrust_min_n, self.thrust_max_n));
        let produced = self.wrench(&thrusts_n);
        Saturation {
            wrench: produced,
            thrusts_n,
            clipped: f != wrench[0] || s_rp < 1.0 || s_y < 1.0,
        }
    }

    /// Largest `s >= 0` with `t + s d` inside the rotor limits (`t` inside them).
    fn max_step(&self, t: &Vector4<f64>, d: &Vector4<f64>) -> f64 {
        let mut s = f64::INFINITY;
        for i in 0..4 {
            if d[i] > 0.0 {
                s = s.min((self.thrust_max_n - t[i]) / d[i]);
            } else if d[i] < 0.0 {
                s = s.min((self.thrust_min_n - t[i]) / d[i]);
            }
        }
        s.max(0.0)
    }

    /// Largest symmetric torque about one body axis (N m) available at
    /// collective thrust `thrust_n` with the other torques zero.
    pub fn torque_authority_nm(&self, thrust_n: f64, axis: usize) -> f64 {
        let t = self.g_inv.column(0) * thrust_n;
        let d = self.g_inv.column(axis + 1).into_owned();
        self.max_step(&t, &d).min(self.max_step(&t, &-d))
    }

    /// The largest [`WrenchBox`] over the thrust interval `[thrust_min_n,
    /// thrust_max_n]` whose torque box has the shape of the single-axis
    /// authorities at the interval's midpoint.
    pub fn wrench_box(
        &self,
        thrust_min_n: f64,
        thrust_max_n: f64,
    ) -> Result<WrenchBox, ModelError> {
        let (f_lo, f_hi) = self.collective_thrust_range_n();
        if !(thrust_min_n.is_finite() && thrust_max_n.is_finite())
            || thrust_min_n > thrust_max_n
            || thrust_min_n < f_lo
            || thrust_max_n > f_hi
        {
            return Err(ModelError::InvalidThrustLimits {
                min_n: thrust_min_n,
                max_n: thrust_max_n,
            });
        }
        let mid = 0.5 * (thrust_min_n + thrust_max_n);
        let shape = Vector3::from_fn(|j, _| self.torque_authority_nm(mid, j));
        // Worst rotor excursion per unit box scale: sum_j |G^-1_{i,j+1}| shape_j.
        let mut scale = f64::INFINITY;
        for i in 0..4 {
            let reach: f64 = (0..3)
                .map(|j| self.g_inv[(i, j + 1)].abs() * shape[j])
                .sum();
            if reach <= 0.0 {
                continue;
            }
            for f in [thrust_min_n, thrust_max_n] {
                let ti = self.g_inv[(i, 0)] * f;
                scale = scale.min((self.thrust_max_n - ti) / reach);
                scale = scale.min((ti - self.thrust_min_n) / reach);
            }
        }
        let scale = if scale.is_finite() {
            scale.max(0.0)
        } else {
            0.0
        };
        Ok(WrenchBox {
            thrust_min_n,
            thrust_max_n,
            torque_max_nm: shape * scale,
        })
    }
}
