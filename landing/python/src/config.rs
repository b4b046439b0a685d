//! `LanderConfig` from a dict or JSON text over a preset, and vehicles
//! from what a user knows of them.
//!
//! A dict names only what it changes; the rest is the preset's
//! (`LanderConfig::robust()` unless told otherwise). A key the
//! configuration does not have is refused rather than ignored, so that a
//! typo does not fly. Matrices are written as rows (`[[..], [..], [..]]`)
//! on the way in and out; the flat column-major form serde uses is
//! accepted too.

use landing::LanderConfig;
use nalgebra::{Matrix3, Vector3};
use pyo3::prelude::*;
use pyo3::types::PyString;
use quad_model::{QuadParams, QuadParamsBuilder as Builder};
use serde_json::Value;

use crate::errors::{InvalidConfig, InvalidVehicle, to_py};

/// Matrix fields of a configuration: path and side.
const CONFIG_MATRICES: [(&[&str], usize); 4] = [
    (&["vehicle", "inertia_kgm2"], 3),
    (&["state_weight"], 12),
    (&["terminal_weight"], 12),
    (&["input_weight"], 4),
];
/// Matrix fields of a vehicle.
const VEHICLE_MATRICES: [(&[&str], usize); 1] = [(&["inertia_kgm2"], 3)];

/// The lander's configuration (`landing::LanderConfig`).
#[pyclass(name = "LanderConfig", module = "dynamic_landing", eq)]
#[derive(Debug, Clone, PartialEq)]
pub struct PyLanderConfig {
    pub inner: LanderConfig,
}

#[pymethods]
impl PyLanderConfig {
    /// `overrides` (a dict, or JSON text) over `preset` ("robust", "ship"
    /// or "paper"), for `vehicle` (a dict as `vehicle()` returns) if given.
    #[new]
    #[pyo3(signature = (overrides=None, *, preset="robust", vehicle=None))]
    fn new(
        overrides: Option<&Bound<'_, PyAny>>,
        preset: &str,
        vehicle: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let mut config = match preset {
            "robust" => LanderConfig::robust(),
            "ship" => LanderConfig::ship(),
            "paper" => LanderConfig::default(),
            other => {
                return Err(InvalidConfig::new_err(format!(
                    "unknown preset `{other}`: \"robust\", \"ship\" or \"paper\""
                )));
            }
        };
        if let Some(v) = vehicle {
            config = config.with_vehicle(vehicle_from_py(v)?);
        }
        if let Some(o) = overrides {
            config = apply_overrides(config, o)?;
        }
        Ok(Self { inner: config })
    }

    /// This configuration for another vehicle (a dict), with the thrust
    /// map derived from it (`LanderConfig::with_vehicle`).
    fn with_vehicle(&self, vehicle: &Bound<'_, PyAny>) -> PyResult<Self> {
        Ok(Self {
            inner: self.inner.clone().with_vehicle(vehicle_from_py(vehicle)?),
        })
    }

    /// Raises the exception `Lander(config)` would raise, or returns None.
    fn validate(&self) -> PyResult<()> {
        self.inner.validate().map_err(to_py)
    }

    /// Every field, as plain Python objects (matrices as lists of rows).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let value = to_value(&self.inner, &CONFIG_MATRICES)?;
        Ok(pythonize::pythonize(py, &value)?)
    }

    /// Every field as JSON text, which `LanderConfig(text)` reads back.
    fn to_json(&self) -> PyResult<String> {
        let value = to_value(&self.inner, &CONFIG_MATRICES)?;
        serde_json::to_string_pretty(&value).map_err(|e| InvalidConfig::new_err(e.to_string()))
    }

    /// The vehicle, as a dict.
    #[getter]
    fn vehicle<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let value = to_value(&self.inner.vehicle, &VEHICLE_MATRICES)?;
        Ok(pythonize::pythonize(py, &value)?)
    }

    fn __repr__(&self) -> String {
        format!(
            "LanderConfig(vehicle mass {} kg, horizon {}, control period {} s)",
            self.inner.vehicle.mass_kg, self.inner.horizon, self.inner.control_period_s
        )
    }
}

/// `config` with the fields `overrides` names changed.
fn apply_overrides(config: LanderConfig, overrides: &Bound<'_, PyAny>) -> PyResult<LanderConfig> {
    let mut over = value_from_py(overrides)?;
    flatten_matrices(&mut over);
    let mut base =
        serde_json::to_value(&config).map_err(|e| InvalidConfig::new_err(e.to_string()))?;
    merge(&mut base, over, "").map_err(InvalidConfig::new_err)?;
    from_value(base).map_err(InvalidConfig::new_err)
}

/// `T` from a JSON value; the error names the field that failed.
fn from_value<T: serde::de::DeserializeOwned>(value: Value) -> Result<T, String> {
    serde_path_to_error::deserialize(value).map_err(|e| format!("`{}`: {}", e.path(), e.inner()))
}

/// A dict (or other plain Python data) or JSON text as a JSON value.
fn value_from_py(obj: &Bound<'_, PyAny>) -> PyResult<Value> {
    if let Ok(text) = obj.cast::<PyString>() {
        let text = text.to_str()?;
        return serde_json::from_str(text).map_err(|e| InvalidConfig::new_err(e.to_string()));
    }
    pythonize::depythonize(obj).map_err(|e| InvalidConfig::new_err(e.to_string()))
}

/// Writes `over` into `base`: objects key by key (an enum's variant is
/// replaced when `over` names another), everything else whole.
fn merge(base: &mut Value, over: Value, path: &str) -> Result<(), String> {
    match (base, over) {
        (Value::Object(b), Value::Object(o)) if !is_other_variant(b, &o) => {
            for (key, value) in o {
                let here = format!("{path}{key}");
                match b.get_mut(&key) {
                    Some(slot) => merge(slot, value, &format!("{here}."))?,
                    None => return Err(format!("the configuration has no key `{here}`")),
                }
            }
            Ok(())
        }
        (slot, value) => {
            *slot = value;
            Ok(())
        }
    }
}

/// Whether `b` is an enum's variant (serde's `{"Variant": ..}`) and `o`
/// names another one.
fn is_other_variant(
    b: &serde_json::Map<String, Value>,
    o: &serde_json::Map<String, Value>,
) -> bool {
    let variant = |m: &serde_json::Map<String, Value>| {
        (m.len() == 1)
            .then(|| m.keys().next().cloned())
            .flatten()
            .filter(|k| k.starts_with(char::is_uppercase))
    };
    variant(b).is_some() && variant(b) != variant(o)
}

/// Rewrites every list of equal-length lists of numbers (a matrix by rows)
/// as serde's flat column-major list.
fn flatten_matrices(v: &mut Value) {
    match v {
        Value::Object(m) => m.values_mut().for_each(flatten_matrices),
        Value::Array(rows) => {
            if let Some(flat) = column_major(rows) {
                *v = Value::Array(flat);
            } else {
                rows.iter_mut().for_each(flatten_matrices);
            }
        }
        _ => {}
    }
}

/// The column-major entries of `rows`, if they are a matrix of numbers.
fn column_major(rows: &[Value]) -> Option<Vec<Value>> {
    let rows: Vec<&Vec<Value>> = rows.iter().map(Value::as_array).collect::<Option<_>>()?;
    let cols = rows.first()?.len();
    let numeric = |r: &&Vec<Value>| r.len() == cols && r.iter().all(Value::is_number);
    if cols == 0 || !rows.iter().all(numeric) {
        return None;
    }
    Some(
        (0..cols)
            .flat_map(|j| rows.iter().map(move |r| r[j].clone()))
            .collect(),
    )
}

/// `x` as a JSON value, with the matrices at `matrices` as lists of rows.
fn to_value<T: serde::Serialize>(x: &T, matrices: &[(&[&str], usize)]) -> PyResult<Value> {
    let mut value = serde_json::to_value(x).map_err(|e| InvalidConfig::new_err(e.to_string()))?;
    for (path, n) in matrices {
        let slot = path.iter().try_fold(&mut value, |v, k| v.get_mut(*k));
        if let Some(slot) = slot
            && let Some(flat) = slot.as_array().filter(|a| a.len() == n * n)
        {
            let rows =
                (0..*n).map(|i| Value::Array((0..*n).map(|j| flat[j * n + i].clone()).collect()));
            *slot = Value::Array(rows.collect());
        }
    }
    Ok(value)
}

/// A vehicle dict (every field of `quad_model::QuadParams`), validated.
pub fn vehicle_from_py(obj: &Bound<'_, PyAny>) -> PyResult<QuadParams> {
    let mut value = value_from_py(obj)?;
    flatten_matrices(&mut value);
    let params: QuadParams = from_value(value).map_err(InvalidVehicle::new_err)?;
    params
        .validate()
        .map_err(|e| InvalidVehicle::new_err(format!("invalid vehicle: {e}")))?;
    Ok(params)
}

/// A vehicle as a dict.
fn vehicle_to_py<'py>(py: Python<'py>, v: &QuadParams) -> PyResult<Bound<'py, PyAny>> {
    Ok(pythonize::pythonize(py, &to_value(v, &VEHICLE_MATRICES)?)?)
}

/// One of the builder's setters of a number.
type Setter = fn(Builder, f64) -> Builder;

/// A vehicle (`quad_model::QuadParams`) from what a user knows of it: a
/// quad X of arm length `arm_length_m` (or its rotor hubs
/// `rotor_positions_m`, FLU, in PX4's order), its mass and each rotor's
/// largest thrust; every other value has a documented default.
#[pyfunction]
#[pyo3(signature = (mass_kg, arm_length_m, rotor_thrust_max_n, *, thrust_model_factor=None,
    inertia_kgm2=None, rotor_positions_m=None, motor_time_constant_s=None,
    idle_thrust_fraction=None, torque_to_thrust_m=None, rotor_speed_max_radps=None,
    drag_coefficient_nspm=None, gravity_mps2=None))]
pub fn vehicle<'py>(
    py: Python<'py>,
    mass_kg: f64,
    arm_length_m: f64,
    rotor_thrust_max_n: f64,
    thrust_model_factor: Option<f64>,
    inertia_kgm2: Option<[[f64; 3]; 3]>,
    rotor_positions_m: Option<[[f64; 3]; 4]>,
    motor_time_constant_s: Option<f64>,
    idle_thrust_fraction: Option<f64>,
    torque_to_thrust_m: Option<f64>,
    rotor_speed_max_radps: Option<f64>,
    drag_coefficient_nspm: Option<[f64; 3]>,
    gravity_mps2: Option<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let mut b = QuadParams::builder(mass_kg, arm_length_m, rotor_thrust_max_n);
    if let Some(j) = inertia_kgm2 {
        b = b.inertia_kgm2(Matrix3::from_fn(|r, c| j[r][c]));
    }
    if let Some(p) = rotor_positions_m {
        b = b.rotor_positions_m(p.map(Vector3::from));
    }
    if let Some(d) = drag_coefficient_nspm {
        b = b.drag_coefficient_nspm(Vector3::from(d));
    }
    let scalars: [(Option<f64>, Setter); 6] = [
        (thrust_model_factor, Builder::thrust_model_factor),
        (motor_time_constant_s, Builder::motor_time_constant_s),
        (idle_thrust_fraction, Builder::idle_thrust_fraction),
        (torque_to_thrust_m, Builder::torque_to_thrust_m),
        (rotor_speed_max_radps, Builder::rotor_speed_max_radps),
        (gravity_mps2, Builder::gravity_mps2),
    ];
    for (value, set) in scalars {
        if let Some(x) = value {
            b = set(b, x);
        }
    }
    let params = b
        .build()
        .map_err(|e| InvalidVehicle::new_err(format!("invalid vehicle: {e}")))?;
    vehicle_to_py(py, &params)
}

/// A preset vehicle as a dict: "paper" (2.3 kg), "x500" (2.0 kg) or
/// "hummingbird" (0.5 kg, rotorpy's).
#[pyfunction]
pub fn vehicle_preset<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
    let params = match name {
        "paper" => QuadParams::paper(),
        "x500" => QuadParams::x500(),
        "hummingbird" => QuadParams::hummingbird(),
        other => {
            return Err(InvalidVehicle::new_err(format!(
                "unknown vehicle preset `{other}`: \"paper\", \"x500\" or \"hummingbird\""
            )));
        }
    };
    vehicle_to_py(py, &params)
}
