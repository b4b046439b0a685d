//! What a filter needs to know about a system: the traits a user implements.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)] // Float methods without std: nalgebra's traits, on libm.
use nalgebra::{ComplexField, RealField};
use nalgebra::{SMatrix, SVector};

/// A discrete-time process `x_{k+1} = f(x_k, u_k, dt)` on a state that may
/// live on a manifold.
///
/// `X` is the size of the state's storage, `D` the dimension of its tangent
/// space (the covariance is `D x D`), `U` the input size. For a state that
/// is a plain vector, `X == D` and the default boxplus/boxminus (addition
/// and subtraction) are right; a state holding a unit quaternion stores 4
/// numbers but has a 3-dimensional attitude error, and overrides both.
pub trait ProcessModel<const X: usize, const D: usize, const U: usize> {
    /// Propagates the state over `dt_s` with input `u`.
    fn propagate(&self, x: &SVector<f64, X>, u: &SVector<f64, U>, dt_s: f64) -> SVector<f64, X>;

    /// `x ⊞ dx`. Default: componentwise addition (requires `X == D`).
    fn boxplus(&self, x: &SVector<f64, X>, dx: &SVector<f64, D>) -> SVector<f64, X> {
        SVector::from_fn(|i, _| x[i] + if i < D { dx[i] } else { 0.0 })
    }

    /// `(x ⊞ dx, x ⊞ -dx)`: sigma points come in such symmetric pairs.
    /// Default: two calls of [`Self::boxplus`]. Override where the two share
    /// work -- for a unit quaternion `exp(-d)` is the conjugate of `exp(d)`.
    fn boxplus_pair(
        &self,
        x: &SVector<f64, X>,
        dx: &SVector<f64, D>,
    ) -> (SVector<f64, X>, SVector<f64, X>) {
        (self.boxplus(x, dx), self.boxplus(x, &-dx))
    }

    /// `a ⊟ b`, the tangent vector taking `b` to `a`. Default: subtraction.
    fn boxminus(&self, a: &SVector<f64, X>, b: &SVector<f64, X>) -> SVector<f64, D> {
        SVector::from_fn(|i, _| if i < X { a[i] - b[i] } else { 0.0 })
    }

    /// `d (f(x ⊞ dx) ⊟ f(x)) / d dx` at `dx = 0`, for the EKF. Default: none.
    fn jacobian(
        &self,
        _x: &SVector<f64, X>,
        _u: &SVector<f64, U>,
        _dt_s: f64,
    ) -> Option<SMatrix<f64, D, D>> {
        None
    }
}

/// A sensor `z = h(x)`, with measurements that may live on a manifold too
/// (an angle, a quaternion).
///
/// `Z` is the size of a measurement's storage, `R` the dimension of its
/// residual (the noise covariance is `R x R`).
pub trait MeasurementModel<const X: usize, const D: usize, const Z: usize, const R: usize> {
    /// The measurement a state would produce, without noise.
    fn measure(&self, x: &SVector<f64, X>) -> SVector<f64, Z>;

    /// `z ⊟ z_ref`: e.g. an angle difference wrapped to (-pi, pi]. Default: subtraction.
    fn residual(&self, z: &SVector<f64, Z>, z_ref: &SVector<f64, Z>) -> SVector<f64, R> {
        SVector::from_fn(|i, _| if i < Z { z[i] - z_ref[i] } else { 0.0 })
    }

    /// `z ⊞ dz`. Default: addition.
    fn boxplus(&self, z: &SVector<f64, Z>, dz: &SVector<f64, R>) -> SVector<f64, Z> {
        SVector::from_fn(|i, _| z[i] + if i < R { dz[i] } else { 0.0 })
    }

    /// `d (h(x ⊞ dx) ⊟ h(x)) / d dx` at `dx = 0`, for the EKF. Default: none.
    fn jacobian(&self, _x: &SVector<f64, X>) -> Option<SMatrix<f64, R, D>> {
        None
    }
}
