//! One simulated trial (`landing_sim::trial`), for campaigns fanned out
//! on an engine of the user's (Ray, Dask, multiprocessing).

use landing_sim::trial::TrialSpec;
use pyo3::prelude::*;

use crate::config::PyLanderConfig;
use crate::errors::InvalidConfig;

/// Flies the trial of `seed`: its scenario drawn from the ranges `spec`
/// names (a dict of `landing_sim::trial::TrialSpec`'s fields: `paper`,
/// `deck`, `faults`, `actuation` ("rate-loop" or "rotor-thrusts"),
/// `nominal_vehicle`, `no_deadline`, `qp_time_limit_s`,
/// `platform_velocity_sigma_mps`, `platform_attitude_sigma_rad`,
/// `sensors` ("mocap", "gnss" or "vision"); what it leaves out is the
/// full range with the deadline on), flown with `config` (default the robust preset)
/// and judged as `monte_carlo` judges it. The GIL is released while it
/// flies. Returns the trial's record as a dict, with `landed`.
#[pyfunction]
#[pyo3(signature = (seed, spec=None, config=None))]
pub fn simulate_trial<'py>(
    py: Python<'py>,
    seed: u64,
    spec: Option<&Bound<'py, PyAny>>,
    config: Option<PyRef<'py, PyLanderConfig>>,
) -> PyResult<Bound<'py, PyAny>> {
    let spec: TrialSpec = match spec {
        Some(s) => pythonize::depythonize(s)
            .map_err(|e| InvalidConfig::new_err(format!("trial spec: {e}")))?,
        None => TrialSpec::default(),
    };
    let base = config.map_or_else(landing::LanderConfig::robust, |c| c.inner.clone());
    let trial = py.detach(|| spec.fly_with(base, seed));
    let record = pythonize::pythonize(py, &trial)?;
    record.set_item("landed", trial.landed())?;
    Ok(record)
}
