//! tela: real-time mass-spring cloth with robust sphere collision.
//!
//! The four nouns: a [`Scene`] (data, from TOML), its [`Fabric`] (immutable
//! topology), the state a [`Solver`] steps, and the solvers themselves
//! ([`CpuSolver`] here; the GPU solver lives in `tela-gpu`).

pub mod collide;
pub mod cpu;
pub mod error;
pub mod export;
pub mod fabric;
pub mod metrics;
pub mod real;
pub mod scene;
pub mod solver;
pub mod stability;

pub use collide::SphereTrack;
pub use cpu::{cpu_solver, CpuOptions, CpuSolver};
pub use error::{SceneError, SolverError};
pub use fabric::{Fabric, SpringKind};
pub use metrics::FrameMetrics;
pub use scene::{Integrator, Response, Scene};
pub use solver::{run_frames, Precision, Solver, SolverInfo};
pub use stability::StabilityEstimate;
