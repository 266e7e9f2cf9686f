//! `tela.State`: a simulation's whole state as a value, pickled as the bytes
//! of a [`tela::Checkpoint`] (every float as its bits, checksummed), so it
//! comes back exactly, in another process too.

use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyTuple, PyType};

use crate::errors::scene_error;

/// A simulation's whole state: every point's position and velocity (high and
/// low parts), the colliders' poses and motion, the frame and the step count.
/// `Simulation.set_state` puts it back and the run continues bit for bit.
/// Pickles (and `bytes(state)`) as a tela checkpoint.
#[pyclass(module = "tela._tela", name = "State", frozen)]
pub struct State {
    pub checkpoint: tela::Checkpoint,
}

#[pymethods]
impl State {
    /// A state from the bytes `bytes(state)` (or a checkpoint file) holds.
    #[new]
    fn new(data: &[u8]) -> PyResult<State> {
        let checkpoint = tela::Checkpoint::from_bytes(data, "State bytes").map_err(|e| scene_error(e.to_string()))?;
        Ok(State { checkpoint })
    }

    /// Frames completed.
    #[getter]
    fn frame(&self) -> u64 {
        self.checkpoint.state.frame
    }

    /// Simulated time in s.
    #[getter]
    fn time_s(&self) -> f64 {
        self.checkpoint.time_s()
    }

    /// FNV-1a 64 of the bits of every position and velocity, in hex (as run.json's `state_digest`).
    #[getter]
    fn digest(&self) -> String {
        format!("{:016x}", self.checkpoint.state.digest())
    }

    /// The name of the scene it was read from.
    #[getter]
    fn scene_name(&self) -> &str {
        &self.checkpoint.scene.name
    }

    fn __bytes__<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.checkpoint.to_bytes())
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let bytes = PyBytes::new(py, &slf.get().checkpoint.to_bytes());
        let cls: Bound<'py, PyType> = py.get_type::<State>();
        PyTuple::new(py, [cls.into_any(), PyTuple::new(py, [bytes])?.into_any()])
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<State>().is_ok_and(|o| o.get().checkpoint.state == self.checkpoint.state)
    }

    fn __repr__(&self) -> String {
        format!(
            "State(scene={:?}, frame={}, time_s={}, digest={})",
            self.checkpoint.scene.name,
            self.frame(),
            self.time_s(),
            self.digest()
        )
    }
}
