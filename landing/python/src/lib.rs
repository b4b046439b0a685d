//! Python bindings of the `landing` crate: the compiled half of the
//! `dynamic_landing` package (`dynamic_landing._native`), built with
//! maturin. The package's own `__init__.py` and type stubs sit in
//! `python/dynamic_landing/`; `docs/python.md` is the user's page.
//!
//! Everything crossing the boundary is checked: a value of the wrong type
//! or shape raises `TypeError` or `ValueError`, a [`landing::LanderError`]
//! its own exception class (with the Rust error's message), and no input
//! reaches a panic.

mod config;
mod errors;
mod lander;
mod trial;

use pyo3::prelude::*;

/// The module `dynamic_landing._native`.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<config::PyLanderConfig>()?;
    m.add_class::<lander::PyLander>()?;
    m.add_function(wrap_pyfunction!(config::vehicle, m)?)?;
    m.add_function(wrap_pyfunction!(config::vehicle_preset, m)?)?;
    m.add_function(wrap_pyfunction!(trial::simulate_trial, m)?)?;
    errors::register(m)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
