//! `tela` from Python: the native module `tela._tela`, which the pure-Python
//! package `tela` (crates/tela-py/python/tela) re-exports with its sweeps.
//!
//! Everything binds [`tela::Simulation`]; errors are Python exceptions whose
//! message is the CLI's ([`tela::SceneError`] and [`tela::SolverError`]'s
//! `Display`). Units are SI, as in scene files: m, kg, s.

#![warn(missing_docs)]

use pyo3::prelude::*;

mod arrays;
mod colliders;
mod errors;
mod scene_arg;
mod simulation;
mod state;

pub use errors::{SceneError, SolverError};

/// The names of the presets shipped with tela (`scenes/*.toml`, embedded).
#[pyfunction]
fn presets() -> Vec<&'static str> {
    tela::PRESETS.iter().map(|(name, _)| *name).collect()
}

/// Loads and validates `scene` (a preset name, a path, a TOML string or a
/// dict) and returns it resolved, every default filled in, as a dict that
/// `Simulation` and `validate` take back. Raises `SceneError` with the CLI's
/// message, naming the key, when it is not a valid scene.
#[pyfunction]
#[pyo3(signature = (scene, force = false))]
fn validate<'py>(py: Python<'py>, scene: &Bound<'py, PyAny>, force: bool) -> PyResult<Bound<'py, PyAny>> {
    let scene = scene_arg::load(scene, force)?;
    scene_arg::to_dict(py, &scene)
}

/// The native module.
#[pymodule]
fn _tela(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("SceneError", py.get_type::<SceneError>())?;
    m.add("SolverError", py.get_type::<SolverError>())?;
    m.add("METRICS", tela::FrameMetrics::CSV_HEADER.split(',').collect::<Vec<_>>())?;
    m.add_function(wrap_pyfunction!(presets, m)?)?;
    m.add_function(wrap_pyfunction!(validate, m)?)?;
    m.add_class::<simulation::Simulation>()?;
    m.add_class::<state::State>()?;
    m.add_class::<colliders::Colliders>()?;
    m.add_class::<colliders::Collider>()?;
    Ok(())
}
