//! Proptest strategies and finite differences shared by the tests.
#![allow(dead_code)]

use nalgebra::{SMatrix, SVector, Vector3, Vector4};
use proptest::prelude::*;
use quad_model::{Input, POS, QUAT, RATE, State, VEL};

/// A unit quaternion drawn uniformly enough: a normalised 4-vector away from 0.
pub fn unit_quaternion() -> impl Strategy<Value = Vector4<f64>> {
    prop::array::uniform4(-1.0f64..1.0)
        .prop_filter("away from zero", |a| {
            a.iter().map(|x| x * x).sum::<f64>() > 0.05
        })
        .prop_map(|a| Vector4::from(a).normalize())
}

fn vec3(range: f64) -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(-range..range).prop_map(Vector3::from)
}

/// States a flying quadrotor meets: any attitude, up to 5 m/s and 3 rad/s.
pub fn state() -> impl Strategy<Value = State> {
    (vec3(10.0), unit_quaternion(), vec3(5.0), vec3(3.0)).prop_map(|(p, q, v, w)| {
        let mut s = State::zeros();
        s.fixed_rows_mut::<3>(POS).copy_from(&p);
        s.fixed_rows_mut::<4>(QUAT).copy_from(&q);
        s.fixed_rows_mut::<3>(VEL).copy_from(&v);
        s.fixed_rows_mut::<3>(RATE).copy_from(&w);
        s
    })
}

/// Inputs inside the paper vehicle's reach.
pub fn input() -> impl Strategy<Value = Input> {
    (2.0f64..46.0, vec3(1.5)).prop_map(|(f, t)| Input::new(f, t[0], t[1], t[2]))
}

/// Central finite differences of `f` at `x`, step `h`.
pub fn central_difference<const N: usize, const M: usize>(
    x: &SVector<f64, N>,
    h: f64,
    f: impl Fn(&SVector<f64, N>) -> SVector<f64, M>,
) -> SMatrix<f64, M, N> {
    let mut jac = SMatrix::<f64, M, N>::zeros();
    for j in 0..N {
        let mut xp = *x;
        let mut xm = *x;
        xp[j] += h;
        xm[j] -= h;
        jac.set_column(j, &((f(&xp) - f(&xm)) / (2.0 * h)));
    }
    jac
}
