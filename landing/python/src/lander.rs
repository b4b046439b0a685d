//! `Lander`: the state machine, called once per tick.

use std::sync::{Mutex, MutexGuard};

use landing::{Lander, LanderInput};
use nalgebra::{Vector2, Vector3, Vector4};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;

use crate::config::PyLanderConfig;
use crate::errors::to_py;

/// The lander (`landing::Lander`): built once, ticked at the control
/// period with whatever measurements arrived.
#[pyclass(name = "Lander", module = "dynamic_landing")]
pub struct PyLander {
    // A lander is Send, not Sync (the filter caches in Cells); Python
    // objects may be reached from any thread.
    inner: Mutex<Lander>,
}

impl PyLander {
    fn lander(&self) -> MutexGuard<'_, Lander> {
        // Nothing panics while the lock is held; a poisoned lock still holds a whole lander.
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }
}

#[pymethods]
impl PyLander {
    /// Validates `config` (default `LanderConfig()`, the robust preset) and
    /// allocates everything the ticks need.
    #[new]
    #[pyo3(signature = (config=None))]
    fn new(config: Option<PyRef<'_, PyLanderConfig>>) -> PyResult<Self> {
        let config = config.map_or_else(landing::LanderConfig::robust, |c| c.inner.clone());
        Ok(Self {
            inner: Mutex::new(Lander::new(config).map_err(to_py)?),
        })
    }

    /// One control tick. Positions ENU in m, velocity in m/s, attitude the
    /// Hamilton quaternion (w, x, y, z) from body FLU to ENU; each a
    /// sequence or numpy array, or None when that sensor sent nothing this
    /// tick. `sample_times` (keys `vehicle_position_s`, `vehicle_attitude_s`,
    /// `platform_position_s`, `platform_velocity_s`) says when samples were
    /// taken, on the clock of `time_s`; one left out was taken the
    /// configured measurement delay before the tick. `imu` (keys
    /// `interval_s`, `delta_angle_rad`, `delta_velocity_mps`, body FLU) is
    /// what the IMU integrated since the last tick. `pad_in_camera_m` is the
    /// pad centre in a downward camera's optical frame (x right, y down, z
    /// along the axis), `range_m` a rangefinder's range along the body's
    /// down axis; `sample_times` takes `pad_in_camera_s` and `range_s` too.
    /// `platform_attitude` (w, x, y, z, the platform's FLU frame to ENU) and
    /// `platform_rates_radps` (its frame) are a ship's INS output, timed by
    /// `platform_attitude_s` and `platform_rates_s`.
    /// `vehicle_position_accuracy_m` and `platform_position_accuracy_m`
    /// (horizontal, vertical; a GNSS receiver's eph and epv) are each
    /// position sample's reported one-sigma accuracy. Returns the output as a
    /// dict (`command`, `phase`, `telemetry`). On an exception the lander is
    /// as it was before the call.
    #[pyo3(signature = (time_s, vehicle_position_m=None, vehicle_attitude=None,
        platform_position_m=None, platform_velocity_mps=None, pad_in_camera_m=None, range_m=None,
        sample_times=None, imu=None, platform_attitude=None, platform_rates_radps=None,
        vehicle_position_accuracy_m=None, platform_position_accuracy_m=None))]
    fn tick<'py>(
        &mut self,
        py: Python<'py>,
        time_s: f64,
        vehicle_position_m: Option<[f64; 3]>,
        vehicle_attitude: Option<[f64; 4]>,
        platform_position_m: Option<[f64; 3]>,
        platform_velocity_mps: Option<[f64; 3]>,
        pad_in_camera_m: Option<[f64; 3]>,
        range_m: Option<f64>,
        sample_times: Option<Bound<'py, PyAny>>,
        imu: Option<Bound<'py, PyAny>>,
        platform_attitude: Option<[f64; 4]>,
        platform_rates_radps: Option<[f64; 3]>,
        vehicle_position_accuracy_m: Option<[f64; 2]>,
        platform_position_accuracy_m: Option<[f64; 2]>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let sample_times = match sample_times {
            Some(d) => pythonize::depythonize(&d)
                .map_err(|e| PyTypeError::new_err(format!("sample_times: {e}")))?,
            None => landing::SampleTimes::default(),
        };
        let imu = match imu {
            Some(d) => Some(
                pythonize::depythonize(&d)
                    .map_err(|e| PyTypeError::new_err(format!("imu: {e}")))?,
            ),
            None => None,
        };
        let input = LanderInput {
            time_s,
            vehicle_position_m: vehicle_position_m.map(Vector3::from),
            vehicle_attitude: vehicle_attitude.map(Vector4::from),
            platform_position_m: platform_position_m.map(Vector3::from),
            platform_velocity_mps: platform_velocity_mps.map(Vector3::from),
            pad_in_camera_m: pad_in_camera_m.map(Vector3::from),
            range_m,
            platform_attitude: platform_attitude.map(Vector4::from),
            platform_rates_radps: platform_rates_radps.map(Vector3::from),
            vehicle_position_accuracy_m: vehicle_position_accuracy_m.map(Vector2::from),
            platform_position_accuracy_m: platform_position_accuracy_m.map(Vector2::from),
            sample_times,
            imu,
        };
        let out = self.lander().tick(&input).map_err(to_py)?;
        Ok(pythonize::pythonize(py, &out)?)
    }

    /// The phase: "Settle", "Approach", "Track", "Descend", "Touchdown",
    /// "Landed", "GoAround", "Hold", "TakeOff" or "MotorsOff".
    #[getter]
    fn phase(&self) -> String {
        format!("{:?}", self.lander().phase())
    }

    /// The configuration it was built with.
    #[getter]
    fn config(&self) -> PyLanderConfig {
        PyLanderConfig {
            inner: self.lander().config().clone(),
        }
    }

    /// Abandons the descent now: the vehicle goes around. Only while
    /// descending; elsewhere `CommandRefused`.
    fn abort(&mut self) -> PyResult<()> {
        self.lander().abort().map_err(to_py)
    }

    /// Holds from the next tick (brakes, climbs to the tracking height over
    /// the platform) until `resume()`. In the air only; on the pad `CommandRefused`.
    fn hold(&mut self) -> PyResult<()> {
        self.lander().hold().map_err(to_py)
    }

    /// Leaves a hold for the approach. Only in "Hold"; elsewhere `CommandRefused`.
    fn resume(&mut self) -> PyResult<()> {
        self.lander().resume().map_err(to_py)
    }

    /// Emergency stop: every command from the next tick has its motors off,
    /// whatever the phase, until `take_off()`. A vehicle in the air falls.
    fn motors_off(&mut self) {
        self.lander().motors_off();
    }

    /// Lifts off again after a landing (from "Landed" or "MotorsOff";
    /// elsewhere `CommandRefused`), to track the platform and land again.
    fn take_off(&mut self) -> PyResult<()> {
        self.lander().take_off().map_err(to_py)
    }

    fn __repr__(&self) -> String {
        format!("Lander(phase {:?})", self.lander().phase())
    }
}
