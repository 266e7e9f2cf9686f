//! The two exceptions, carrying the CLI's messages.

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::PyErr;

create_exception!(
    _tela,
    SceneError,
    PyException,
    "A scene or an input that cannot be used; the message names the key and the fix."
);
create_exception!(
    _tela,
    SolverError,
    PyException,
    "A failure while stepping (a blow-up, a lost GPU device); the message names the frame and the fix."
);

/// A bad input, in words that name the key.
pub fn scene_error(message: impl Into<String>) -> PyErr {
    SceneError::new_err(message.into())
}

/// [`tela::SceneError`] as the CLI prints it.
pub fn from_scene(e: tela::SceneError) -> PyErr {
    SceneError::new_err(e.to_string())
}

/// [`tela::SolverError`] as the CLI prints it.
pub fn from_solver(e: tela::SolverError) -> PyErr {
    SolverError::new_err(e.to_string())
}
