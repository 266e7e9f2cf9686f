//! tela-gpu: tela's mass-spring cloth on wgpu compute shaders (WGSL), the
//! paper's GPGPU path (SPEC §7).
//!
//! - [`GpuBackend`] implements [`tela::Backend`]: same scenes, same physics as
//!   the CPU reference (`tela::CpuBackend`), f32 on the device with two-float
//!   (hi + lo) positions and velocities (SPEC §3).
//! - Kernels are in `src/shaders/*.wgsl`, one per phase, named after the
//!   physics; [`shaders`] says how they compose.
//! - Two paths: per-stage (one invocation per point, 16 x 16 workgroups,
//!   `ceil(nx/16) x ceil(ny/16)` of them, one dispatch per phase) and fused
//!   small-cloth (one workgroup, barriers between phases, many substeps per
//!   dispatch); see [`KernelPath`].
//! - [`adapter_report`] describes the device; without one, [`GpuError::NoAdapter`]
//!   says how to get one.

mod context;
mod error;
pub mod layout;
pub mod shaders;
mod solver;

pub use context::{adapter_report, AdapterReport, GpuContext, LimitsUsed};
pub use error::GpuError;
pub use solver::{GpuBackend, GpuOptions, KernelPath, FUSED_MAX_POINTS, FUSED_POINT_STEPS_PER_DISPATCH, GROUP};
