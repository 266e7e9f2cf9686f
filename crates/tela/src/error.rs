//! Errors a user can act on: each names the problem and the fix.

use std::path::PathBuf;

/// A scene that cannot be used; every variant names its source and a fix.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("no scene file or preset named `{what}`\n  fix: give a path to a .toml scene file, or one of the presets: {presets}")]
    /// The name is neither a file nor a preset.
    NotFound {
        /// What was asked for.
        what: String,
        /// The preset names, comma separated.
        presets: String,
    },
    #[error("cannot read scene file `{}`: {message}\n  fix: check the path and its permissions", path.display())]
    /// The file cannot be read.
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's message.
        message: String,
    },
    #[error("scene `{origin}` is not valid TOML for a tela scene: {message}\n  fix: correct the key or value shown above (every key is documented in crates/tela/src/scene.rs)")]
    /// Not TOML, or not tela's keys and types.
    Syntax {
        /// The file or preset.
        origin: String,
        /// The parser's message (with the line and the key).
        message: String,
    },
    #[error("scene `{origin}`: key `{key}`: {problem}\n  fix: {fix}")]
    /// A value out of its range.
    Invalid {
        /// The file or preset.
        origin: String,
        /// The key.
        key: String,
        /// What is wrong.
        problem: String,
        /// What would fix it.
        fix: String,
    },
    #[error("scene `{origin}`: solver.dt_s = {dt_s:e} s is above the largest stable time step for {integrator}, about {stable_dt_s:.3e} s ({reason})\n  fix: set solver.dt_s to at most {stable_dt_s:.2e} (or pass --force to run it anyway)")]
    /// A time step that will blow up.
    Unstable {
        /// The file or preset.
        origin: String,
        /// The scene's time step in s.
        dt_s: f64,
        /// The largest stable step in s.
        stable_dt_s: f64,
        /// The integrator's name.
        integrator: String,
        /// What limits the step.
        reason: String,
    },
}

/// A failure while stepping.
#[derive(Debug, thiserror::Error)]
pub enum SolverError {
    #[error("the simulation blew up at frame {frame} (t = {time_s:.6} s): {what}\n  fix: use a smaller solver.dt_s (`tela info` prints the stable estimate)")]
    /// The state stopped being finite, or stretched past any cloth.
    BlowUp {
        /// The frame at which it was found.
        frame: u64,
        /// Simulated time in s.
        time_s: f64,
        /// What was found.
        what: String,
    },
    #[error("the GPU device was lost at frame {frame}: {message}")]
    /// The GPU device was lost or reported an error.
    DeviceLost {
        /// Frames submitted when it happened.
        frame: u64,
        /// The driver's message.
        message: String,
    },
    #[error("{0}")]
    /// Any other failure of a backend, in words.
    Backend(String),
}
