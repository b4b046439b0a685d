//! The model a controller needs: one discrete step and its Jacobians.

use nalgebra::{SMatrix, SVector};

/// A discrete-time model `x_{k+1} = f(x_k, u_k)` with a fixed sample time,
/// whose state may live on a manifold.
///
/// `NX` is the state's storage size, `NE` the dimension of its error (tangent)
/// space, `NU` the input size. For a quaternion state, `NX = 13` and `NE = 12`:
/// the attitude error is a rotation vector, so the cost and the QP see 12
/// numbers. For a plain vector state the defaults (`NX == NE`, addition,
/// subtraction, identity) are right.
pub trait DiscreteModel<const NX: usize, const NE: usize, const NU: usize> {
    /// The error coordinates `first..first + len` on which
    /// [`DiscreteModel::error_jacobian`] may differ from the identity (a
    /// rotation vector's three), or `None` (the default): the identity
    /// everywhere, as for vector states. The controller forms `J' Q J` and
    /// `J' Q e` on this block only, and the QP's sparsity allows for it.
    const ERROR_JACOBIAN_BLOCK: Option<(usize, usize)> = None;

    /// One step.
    fn step(&self, x: &SVector<f64, NX>, u: &SVector<f64, NU>) -> SVector<f64, NX>;

    /// The step and its error-state Jacobians at `(x, u)`:
    /// `f(x ⊞ dx, u + du) ⊟ f(x, u) ≈ A dx + B du`.
    fn linearize(
        &self,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
    ) -> (SVector<f64, NX>, SMatrix<f64, NE, NE>, SMatrix<f64, NE, NU>);

    /// `x ⊞ dx`. Default: addition (requires `NX == NE`).
    fn boxplus(&self, x: &SVector<f64, NX>, dx: &SVector<f64, NE>) -> SVector<f64, NX> {
        SVector::from_fn(|i, _| x[i] + if i < NE { dx[i] } else { 0.0 })
    }

    /// `a ⊟ b`, the error penalised by the cost. Default: subtraction.
    fn boxminus(&self, a: &SVector<f64, NX>, b: &SVector<f64, NX>) -> SVector<f64, NE> {
        SVector::from_fn(|i, _| if i < NX { a[i] - b[i] } else { 0.0 })
    }

    /// Which entries of `(A, B)` from [`DiscreteModel::linearize`] can ever
    /// be nonzero (1.0) and which never are (0.0). Default: all can. The QP's
    /// sparsity is fixed from this at construction; a linearisation that
    /// breaks it makes the tick fall back (`Fallback::StructureChanged`).
    fn jacobian_pattern(&self) -> Option<(SMatrix<f64, NE, NE>, SMatrix<f64, NE, NU>)> {
        None
    }

    /// `d ((x ⊞ dx) ⊟ r) / d dx` at `dx = 0`, given `error = x ⊟ r`: how the
    /// penalised error moves with the QP's step. Only its
    /// [`DiscreteModel::ERROR_JACOBIAN_BLOCK`] is read. Default: identity,
    /// exact for vector states. For a rotation `q ⊟ r = log(r^-1 ⊗ q)` with
    /// `q ⊞ d = q ⊗ exp(d)` it is the inverse right Jacobian of SO(3) at
    /// the error; the identity there is exact only at zero error, and an
    /// SQP iterated with it converges to a point that is not optimal.
    fn error_jacobian(
        &self,
        _x: &SVector<f64, NX>,
        _r: &SVector<f64, NX>,
        _error: &SVector<f64, NE>,
    ) -> SMatrix<f64, NE, NE> {
        SMatrix::identity()
    }
}
