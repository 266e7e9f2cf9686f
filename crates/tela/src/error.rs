//! Errors a user can act on: each names the problem and the fix.

use std::path::PathBuf;

/// A scene that cannot be used; every variant names its source and a fix.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("no scene file or preset named `{what}`\n  fix: give a path to a .toml scene file, or one of the presets: {presets}")]
    NotFound { what: String, presets: String },
    #[error("cannot read scene file `{}`: {message}\n  fix: check the path and its permissions", path.display())]
    Io { path: PathBuf, message: String },
    #[error("scene `{origin}` is not valid TOML for a tela scene: {message}\n  fix: correct the key or value shown above (every key is documented in crates/tela/src/scene.rs)")]
    Syntax { origin: String, message: String },
    #[error("scene `{origin}`: key `{key}`: {problem}\n  fix: {fix}")]
    Invalid { origin: String, key: String, problem: String, fix: String },
    #[error("scene `{origin}`: solver.dt_s = {dt_s:e} s is above the largest stable time step for {integrator}, about {stable_dt_s:.3e} s ({reason})\n  fix: set solver.dt_s to at most {stable_dt_s:.2e} (or pass --force to run it anyway)")]
    Unstable { origin: String, dt_s: f64, stable_dt_s: f64, integrator: String, reason: String },
}

/// A failure while stepping.
#[derive(Debug, thiserror::Error)]
pub enum SolverError {
    #[error("the simulation blew up at frame {frame} (t = {time_s:.6} s): {what}\n  fix: use a smaller solver.dt_s (`tela info` prints the stable estimate)")]
    BlowUp { frame: u64, time_s: f64, what: String },
    #[error("the GPU device was lost at frame {frame}: {message}")]
    DeviceLost { frame: u64, message: String },
    #[error("{0}")]
    Backend(String),
}
