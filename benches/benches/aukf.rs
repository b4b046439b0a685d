//! `aukf/*`: one predict + update of the paper's joint vehicle-platform
//! filter (`landing::estimator::JointModel`): 19 stored states (vehicle 13 with a
//! quaternion, platform position and velocity 6), an 18-dimensional tangent
//! (37 sigma points), and one 9-dimensional measurement residual (vehicle
//! position, attitude as a quaternion with a 3-dimensional residual,
//! platform position) -- the paper's single stacked update.

use std::hint::black_box;

use aukf::{Adaptation, Filter, FilterConfig, Gate, MeasurementModel, Method, Sensor, SigmaParams};
use criterion::{Criterion, criterion_group, criterion_main};
use landing::estimator::JointModel;
use nalgebra::{SMatrix, SVector, Vector3, Vector4};
use quad_model::{QuadParams, Quadrotor, quat};

type Joint = SVector<f64, 19>;

struct PoseAndPad;

impl MeasurementModel<19, 18, 10, 9> for PoseAndPad {
    fn measure(&self, x: &Joint) -> SVector<f64, 10> {
        let mut z = SVector::<f64, 10>::zeros();
        z.fixed_rows_mut::<7>(0).copy_from(&x.fixed_rows::<7>(0));
        z.fixed_rows_mut::<3>(7).copy_from(&x.fixed_rows::<3>(13));
        z
    }
    fn residual(&self, z: &SVector<f64, 10>, z_ref: &SVector<f64, 10>) -> SVector<f64, 9> {
        let mut r = SVector::<f64, 9>::zeros();
        r.fixed_rows_mut::<3>(0)
            .copy_from(&(z.fixed_rows::<3>(0) - z_ref.fixed_rows::<3>(0)));
        let (q, q0): (Vector4<f64>, Vector4<f64>) = (
            z.fixed_rows::<4>(3).into_owned(),
            z_ref.fixed_rows::<4>(3).into_owned(),
        );
        r.fixed_rows_mut::<3>(3).copy_from(&quat::boxminus(&q, &q0));
        r.fixed_rows_mut::<3>(6)
            .copy_from(&(z.fixed_rows::<3>(7) - z_ref.fixed_rows::<3>(7)));
        r
    }
    fn boxplus(&self, z: &SVector<f64, 10>, dz: &SVector<f64, 9>) -> SVector<f64, 10> {
        let mut y = *z;
        y.fixed_rows_mut::<3>(0)
            .copy_from(&(z.fixed_rows::<3>(0) + dz.fixed_rows::<3>(0)));
        let q: Vector4<f64> = z.fixed_rows::<4>(3).into_owned();
        let d: Vector3<f64> = dz.fixed_rows::<3>(3).into_owned();
        y.fixed_rows_mut::<4>(3).copy_from(&quat::boxplus(&q, &d));
        y.fixed_rows_mut::<3>(7)
            .copy_from(&(z.fixed_rows::<3>(7) + dz.fixed_rows::<3>(6)));
        y
    }
}

fn bench(c: &mut Criterion) {
    let quad = Quadrotor::new(QuadParams::paper()).expect("valid preset");
    let mut u = landing::estimator::JointInput::zeros();
    u.fixed_rows_mut::<4>(0).copy_from(&quad.hover_input());
    let mut x0 = Joint::zeros();
    x0.fixed_rows_mut::<13>(0)
        .copy_from(&Quadrotor::hover_state(&Vector3::new(2.0, 2.0, 2.0)));
    x0.fixed_rows_mut::<6>(13)
        .copy_from(&SVector::<f64, 6>::from([4.0, 6.0, 0.1, 0.2, 0.1, 0.0]));
    let z = PoseAndPad.measure(&x0);
    let mut group = c.benchmark_group("aukf");
    for (name, method, adaptation) in [
        (
            "predict_update_n18_m9",
            Method::Unscented(SigmaParams::paper()),
            Adaptation::default(),
        ),
        (
            "predict_update_n18_m9_ukf",
            Method::Unscented(SigmaParams::paper()),
            Adaptation::None,
        ),
    ] {
        let config = FilterConfig {
            method,
            adaptation,
            process_noise: SMatrix::identity() * 1e-4,
        };
        let mut filter = Filter::new(
            JointModel::paper(quad.clone()),
            config,
            x0,
            SMatrix::identity() * 0.1,
        )
        .expect("valid");
        let mut sensor =
            Sensor::new(PoseAndPad, SMatrix::identity() * 0.01, Gate::Off).expect("valid");
        group.bench_function(name, |b| {
            b.iter(|| {
                filter.predict(black_box(&u), 0.01).expect("finite");
                filter.update(&mut sensor, black_box(&z)).expect("finite")
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
