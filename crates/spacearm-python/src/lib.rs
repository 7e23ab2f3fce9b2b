//! # spacearm-python
//!
//! The `spacearm._spacearm` extension module of the `spacearm` Python package (docs/python.md):
//! numpy in and out, errors as `ValueError` / `spacearm.ModelError` / `spacearm.SingularError`,
//! batch calls over many postures on every core with the GIL released. Built by maturin from
//! `python/pyproject.toml`; the pure-Python parts (plots, type stubs) live in `python/spacearm`.

use pyo3::prelude::*;

mod alloc;
mod batch;
mod batch_results;
mod capability_args;
mod convert;
mod ellipsoid;
mod errors;
mod free_flying;
mod optimize;
mod payload;
mod polytope;
mod robot;
mod robot_capability;
mod robot_dynamics;
mod robot_polytope;
mod scenario;
mod simulate;
mod simulate_events;

/// Floating-base dynamics and the Impedance Matching Ellipsoid (the Rust core of `spacearm`).
#[pymodule]
fn _spacearm(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<robot::Robot>()?;
    m.add_class::<payload::Payload>()?;
    m.add_class::<ellipsoid::Ellipsoid>()?;
    m.add_class::<polytope::Polytope>()?;
    m.add_class::<free_flying::FreeFlying>()?;
    m.add_class::<batch_results::EllipsoidBatch>()?;
    m.add_class::<batch_results::FreeFlyingBatch>()?;
    m.add_class::<simulate::Trajectory>()?;
    m.add_class::<optimize::OptimizeResult>()?;
    m.add_class::<scenario::Scenario>()?;
    m.add_function(wrap_pyfunction!(optimize::optimize_release, m)?)?;
    m.add_function(wrap_pyfunction!(optimize::optimize_capture, m)?)?;
    m.add("ModelError", py.get_type::<errors::ModelError>())?;
    m.add("SingularError", py.get_type::<errors::SingularError>())?;
    m.add("NonFiniteError", py.get_type::<errors::NonFiniteError>())?;
    m.add("SolverError", py.get_type::<errors::SolverError>())?;
    m.add("ScenarioError", py.get_type::<errors::ScenarioError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
