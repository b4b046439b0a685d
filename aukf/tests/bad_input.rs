//! Bad input anywhere gives a typed error and leaves the filter usable and unchanged.

use aukf::{
    Adaptation, Filter, FilterConfig, FilterError, Gate, MeasurementModel, Method, ProcessModel,
    Sensor, SigmaParams,
};
use nalgebra::{SMatrix, SVector, Vector2};
use proptest::prelude::*;

type V2 = Vector2<f64>;

/// x' = x + dt (v, a u) with a blow-up above |x| = 1e6, to test divergence.
struct Toy;

impl ProcessModel<2, 2, 1> for Toy {
    fn propagate(&self, x: &V2, u: &SVector<f64, 1>, dt: f64) -> V2 {
        if x[0].abs() > 1e6 {
            return V2::repeat(f64::NAN);
        }
        V2::new(x[0] + dt * x[1], x[1] + dt * u[0])
    }
}

struct First;

impl MeasurementModel<2, 2, 1, 1> for First {
    fn measure(&self, x: &V2) -> SVector<f64, 1> {
        SVector::from([x[0]])
    }
}

fn filter(method: Method, adaptation: Adaptation) -> Filter<Toy, 2, 2, 1> {
    let config = FilterConfig {
        method,
        adaptation,
        process_noise: SMatrix::identity() * 1e-4,
    };
    Filter::new(Toy, config, V2::new(0.0, 1.0), SMatrix::identity() * 0.1).unwrap()
}

fn sensor() -> Sensor<First, 1, 1> {
    Sensor::new(First, SMatrix::identity() * 0.01, Gate::ChiSquare(0.999)).unwrap()
}

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        prop::num::f64::ANY,
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(-0.0),
        Just(1e300),
        -10.0f64..10.0,
    ]
}

fn methods() -> impl Strategy<Value = (Method, Adaptation)> {
    prop_oneof![
        Just((Method::Unscented(SigmaParams::default()), Adaptation::None)),
        Just((
            Method::Unscented(SigmaParams::paper()),
            Adaptation::PaperMap
        )),
        Just((
            Method::Unscented(SigmaParams::default()),
            Adaptation::default()
        )),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn random_steps_never_panic_and_errors_change_nothing(
        (method, adaptation) in methods(),
        steps in prop::collection::vec((any_f64(), any_f64(), any_f64()), 1..40),
    ) {
        let mut f = filter(method, adaptation);
        let mut s = sensor();
        for (dt, u, z) in steps {
            let before = (*f.state(), *f.covariance(), *f.process_noise(), *s.noise());
            let r = f.predict(&SVector::from([u]), dt);
            if r.is_err() {
                prop_assert_eq!(before, (*f.state(), *f.covariance(), *f.process_noise(), *s.noise()));
            }
            let before = (*f.state(), *f.covariance(), *f.process_noise(), *s.noise());
            match f.update(&mut s, &SVector::from([z])) {
                Err(_) => prop_assert_eq!(before, (*f.state(), *f.covariance(), *f.process_noise(), *s.noise())),
                Ok(rep) if rep.rejected => prop_assert_eq!(before.0, *f.state()),
                Ok(_) => {}
            }
            // Whatever happened, the estimate and the noise estimates stay finite.
            prop_assert!(f
                .state()
                .iter()
                .chain(f.covariance().iter())
                .chain(f.process_noise().iter())
                .chain(s.noise().iter())
                .all(|v| v.is_finite()));
        }
    }
}

/// A step so long that the squared correction overflows: found by the
/// property above on CI. The MAP estimate would be NaN; it is refused and
/// the filter keeps what it had.
#[test]
fn an_overflowing_noise_estimate_is_refused() {
    let mut f = filter(
        Method::Unscented(SigmaParams::paper()),
        Adaptation::PaperMap,
    );
    let mut s = sensor();
    f.predict(&SVector::from([1.6219708860764885]), 1.4025337722625507e154)
        .unwrap();
    let before = (*f.state(), *f.covariance(), *f.process_noise(), *s.noise());
    assert_eq!(
        f.update(&mut s, &SVector::from([0.0])),
        Err(FilterError::ModelDiverged("noise estimate"))
    );
    assert_eq!(
        before,
        (*f.state(), *f.covariance(), *f.process_noise(), *s.noise())
    );
    assert!(f.process_noise().iter().all(|v| v.is_finite()));
}

#[test]
fn typed_errors_for_each_kind_of_bad_input() {
    let mut f = filter(Method::Unscented(SigmaParams::default()), Adaptation::None);
    let u = SVector::from([0.0]);
    assert_eq!(f.predict(&u, 0.0), Err(FilterError::InvalidTimeStep(0.0)));
    assert_eq!(
        f.predict(&u, -0.01),
        Err(FilterError::InvalidTimeStep(-0.01))
    );
    assert!(matches!(
        f.predict(&SVector::from([f64::NAN]), 0.01),
        Err(FilterError::NonFinite(_))
    ));
    let mut s = sensor();
    assert!(matches!(
        f.update(&mut s, &SVector::from([f64::INFINITY])),
        Err(FilterError::NonFinite(_))
    ));
    let indefinite = SMatrix::<f64, 2, 2>::new(1.0, 2.0, 2.0, 1.0);
    assert!(matches!(
        f.reset(V2::zeros(), indefinite),
        Err(FilterError::NotPositiveDefinite(_))
    ));
    assert!(matches!(
        f.reset(V2::new(f64::NAN, 0.0), SMatrix::identity()),
        Err(FilterError::NonFinite(_))
    ));
    // A model that diverges is reported, and the filter still works after.
    f.reset(V2::new(2e6, 0.0), SMatrix::identity()).unwrap();
    assert!(matches!(
        f.predict(&u, 0.01),
        Err(FilterError::ModelDiverged(_))
    ));
    f.reset(V2::zeros(), SMatrix::identity()).unwrap();
    f.predict(&u, 0.01).unwrap();
    // Construction validates.
    let config = FilterConfig {
        method: Method::Unscented(SigmaParams {
            alpha: 0.0,
            ..SigmaParams::default()
        }),
        adaptation: Adaptation::None,
        process_noise: SMatrix::identity(),
    };
    assert!(matches!(
        Filter::new(Toy, config, V2::zeros(), SMatrix::identity()),
        Err(FilterError::InvalidConfig(_))
    ));
    let config = FilterConfig {
        method: Method::Extended,
        adaptation: Adaptation::None,
        process_noise: indefinite,
    };
    assert!(matches!(
        Filter::new(Toy, config, V2::zeros(), SMatrix::identity()),
        Err(FilterError::NotPositiveDefinite(_))
    ));
    assert!(Sensor::<First, 1, 1>::new(First, SMatrix::identity() * -1.0, Gate::Off).is_err());
    assert!(Sensor::<First, 1, 1>::new(First, SMatrix::identity(), Gate::ChiSquare(1.5)).is_err());
    // The EKF needs Jacobians the toy model does not have.
    let mut ekf = filter(Method::Extended, Adaptation::None);
    assert_eq!(
        ekf.predict(&u, 0.01),
        Err(FilterError::MissingJacobian("process"))
    );
}

/// A projection moves the mean and keeps the covariance; one to a
/// non-finite mean is refused and changes nothing.
#[test]
fn a_projection_moves_the_mean_only_and_refuses_nan() {
    let mut f = filter(Method::Unscented(SigmaParams::default()), Adaptation::None);
    let p = *f.covariance();
    f.project(|x| x[1] = x[1].max(2.0)).unwrap();
    assert_eq!(*f.state(), V2::new(0.0, 2.0));
    assert_eq!(*f.covariance(), p);
    assert!(f.project(|x| x[0] = f64::NAN).is_err());
    assert_eq!(*f.state(), V2::new(0.0, 2.0));
}

/// A new process noise is taken where it is a covariance, and refused
/// (non-finite, asymmetric, indefinite) with the filter unchanged.
#[test]
fn a_new_process_noise_must_be_a_covariance() {
    let mut f = filter(Method::Unscented(SigmaParams::default()), Adaptation::None);
    let q = SMatrix::<f64, 2, 2>::new(2e-4, 1e-5, 1e-5, 3e-4);
    f.set_process_noise(q).unwrap();
    assert_eq!(*f.process_noise(), q);
    for bad in [
        SMatrix::<f64, 2, 2>::new(f64::NAN, 0.0, 0.0, 1e-4),
        SMatrix::<f64, 2, 2>::new(1e-4, 1e-5, 0.0, 1e-4),
        SMatrix::<f64, 2, 2>::new(1e-4, 0.0, 0.0, -1e-4),
    ] {
        assert!(f.set_process_noise(bad).is_err(), "{bad}");
        assert_eq!(*f.process_noise(), q);
    }
    // The next prediction runs on the noise taken.
    let p = *f.covariance();
    f.predict(&SVector::from([0.0]), 0.01).unwrap();
    let moved = SMatrix::<f64, 2, 2>::new(1.0, 0.01, 0.0, 1.0);
    let expected = moved * p * moved.transpose() + q;
    assert!((*f.covariance() - expected).abs().max() < 1e-12);
}
