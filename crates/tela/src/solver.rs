//! The interface every backend implements, and the frame loop around it.

use serde::Serialize;

use crate::collide::SphereTrack;
use crate::error::SolverError;
use crate::fabric::Fabric;
use crate::metrics::FrameMetrics;
use crate::scene::{Integrator, Response, Scene};

/// Float type of a solver's state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    #[default]
    F32,
    F64,
}

impl Precision {
    pub fn name(self) -> &'static str {
        match self {
            Self::F32 => "f32",
            Self::F64 => "f64",
        }
    }
}

impl std::str::FromStr for Precision {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "f32" => Ok(Self::F32),
            "f64" => Ok(Self::F64),
            _ => Err(format!("unknown precision `{s}`: use f32 or f64")),
        }
    }
}

/// What a solver is, for reports.
#[derive(Debug, Clone, Serialize)]
pub struct SolverInfo {
    pub backend: String,
    pub precision: Precision,
    pub integrator: Integrator,
    pub response: Response,
    pub threads: usize,
    /// Adapter or CPU description.
    pub device: String,
}

/// A cloth solver: one scene, stepped a frame at a time.
pub trait Solver {
    fn info(&self) -> SolverInfo;
    fn scene(&self) -> &Scene;
    fn fabric(&self) -> &Fabric;
    /// Frames completed since the start.
    fn frame(&self) -> u64;
    /// Simulated time in s.
    fn time_s(&self) -> f64;
    /// Advances one frame: `substeps` steps, collision after each. A device
    /// backend may return once the work is submitted: see [`Solver::finish`].
    fn step_frame(&mut self) -> Result<(), SolverError>;
    /// Waits until every submitted frame has run (for timing); a no-op on the CPU.
    fn finish(&mut self) -> Result<(), SolverError> {
        Ok(())
    }
    /// SPEC §6 figures of the current state.
    fn metrics(&mut self) -> Result<FrameMetrics, SolverError>;
    fn positions(&mut self) -> Result<Vec<[f64; 3]>, SolverError>;
    fn velocities(&mut self) -> Result<Vec<[f64; 3]>, SolverError>;
    /// The sphere at the start of the next frame, if the scene has one.
    fn sphere(&self) -> Option<SphereTrack>;
    fn set_response(&mut self, response: Response);
    fn set_sphere_center(&mut self, center: [f64; 3]);
    /// Back to frame 0.
    fn reset(&mut self);
}

/// A spring stretched to this many times its rest length (strain 10) means the
/// integration has diverged: no cloth stretches like that.
pub const BLOW_UP_STRAIN: f64 = 10.0;

/// Steps `frames` frames, calling `on_frame` with each frame's metrics; stops
/// with [`SolverError::BlowUp`] at the first frame whose state is not finite or
/// whose strain exceeds [`BLOW_UP_STRAIN`], before that frame is reported.
pub fn run_frames(
    solver: &mut dyn Solver,
    frames: u64,
    mut on_frame: impl FnMut(&mut dyn Solver, &FrameMetrics) -> Result<(), SolverError>,
) -> Result<(), SolverError> {
    for _ in 0..frames {
        solver.step_frame()?;
        let m = solver.metrics()?;
        if !m.finite {
            return Err(SolverError::BlowUp {
                frame: m.frame,
                time_s: m.time_s,
                what: "a position or velocity is no longer finite".into(),
            });
        }
        if m.max_strain > BLOW_UP_STRAIN {
            return Err(SolverError::BlowUp {
                frame: m.frame,
                time_s: m.time_s,
                what: format!("a spring is stretched to {:.3e} times its rest length", 1.0 + m.max_strain),
            });
        }
        on_frame(solver, &m)?;
    }
    Ok(())
}
