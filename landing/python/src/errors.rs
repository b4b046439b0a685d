//! `LanderError` as a hierarchy of Python exceptions: one base class, a
//! subclass per kind, each raised with the Rust error's message.

use landing::LanderError as E;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

pyo3::create_exception!(
    dynamic_landing,
    LanderError,
    PyException,
    "Base class of everything the lander refuses."
);
pyo3::create_exception!(
    dynamic_landing,
    InvalidConfig,
    LanderError,
    "A configuration value out of its range, an unknown key, or a value of the wrong type."
);
pyo3::create_exception!(
    dynamic_landing,
    CannotLand,
    LanderError,
    "The vehicle and the configuration cannot land together."
);
pyo3::create_exception!(
    dynamic_landing,
    InvalidVehicle,
    LanderError,
    "The vehicle parameters were refused."
);
pyo3::create_exception!(
    dynamic_landing,
    EstimatorError,
    LanderError,
    "The estimator refused its configuration or its first measurements."
);
pyo3::create_exception!(
    dynamic_landing,
    ControllerError,
    LanderError,
    "The controller refused its configuration."
);
pyo3::create_exception!(
    dynamic_landing,
    TimeNotIncreasing,
    LanderError,
    "A tick's time was not finite, or not later than the previous tick's."
);
pyo3::create_exception!(
    dynamic_landing,
    BadMeasurement,
    LanderError,
    "A measurement held NaN or infinity (or a quaternion of zero length), or a sample's time was not finite or after the tick's."
);
pyo3::create_exception!(
    dynamic_landing,
    NotInitialised,
    LanderError,
    "The first tick lacked the vehicle's position or attitude or the platform's position."
);
pyo3::create_exception!(
    dynamic_landing,
    CommandRefused,
    LanderError,
    "An operator command in a phase it has no meaning in."
);

/// The Python exception of a lander error, with its message.
pub fn to_py(e: E) -> PyErr {
    let m = e.to_string();
    match e {
        E::InvalidConfig { .. } => InvalidConfig::new_err(m),
        E::CannotLand { .. } => CannotLand::new_err(m),
        E::Vehicle(_) => InvalidVehicle::new_err(m),
        E::Estimator(_) => EstimatorError::new_err(m),
        E::Controller(_) => ControllerError::new_err(m),
        E::TimeNotIncreasing { .. } => TimeNotIncreasing::new_err(m),
        E::BadMeasurement(_)
        | E::AccuracyWithoutSample(_)
        | E::BadSampleTime { .. }
        | E::BadImu(_) => BadMeasurement::new_err(m),
        E::NotInitialised => NotInitialised::new_err(m),
        E::NotLanded(_) | E::CommandRefused { .. } => CommandRefused::new_err(m),
        _ => LanderError::new_err(m),
    }
}

/// Adds the exception classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("LanderError", py.get_type::<LanderError>())?;
    m.add("InvalidConfig", py.get_type::<InvalidConfig>())?;
    m.add("CannotLand", py.get_type::<CannotLand>())?;
    m.add("InvalidVehicle", py.get_type::<InvalidVehicle>())?;
    m.add("EstimatorError", py.get_type::<EstimatorError>())?;
    m.add("ControllerError", py.get_type::<ControllerError>())?;
    m.add("TimeNotIncreasing", py.get_type::<TimeNotIncreasing>())?;
    m.add("BadMeasurement", py.get_type::<BadMeasurement>())?;
    m.add("NotInitialised", py.get_type::<NotInitialised>())?;
    m.add("CommandRefused", py.get_type::<CommandRefused>())?;
    Ok(())
}
