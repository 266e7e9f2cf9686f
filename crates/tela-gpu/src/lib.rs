//! tela-gpu: tela's mass-spring cloth on wgpu compute shaders (WGSL), the
//! paper's GPGPU path.
//!
//! - [`GpuBackend`] implements [`tela::Backend`]: same scenes, same physics as
//!   the CPU reference (`tela::CpuBackend`), every collider included
//!   (docs/physics.md §4-5), f32 on the device with two-float (hi + lo)
//!   positions and velocities (docs/physics.md §3).
//! - Kernels are in `src/shaders/*.wgsl`, one per phase, named after the
//!   physics; [`SHADER_MODULES`] says how they compose, and the `#[repr(C)]`
//!   structs here ([`Params`], [`ColliderRecord`], ...) mirror their layouts.
//! - Two paths: per-stage (one invocation per point, 16 x 16 workgroups,
//!   `ceil(nx/16) x ceil(ny/16)` of them, one dispatch per phase) and fused
//!   small-cloth (one workgroup, barriers between phases, many substeps per
//!   dispatch); see [`KernelPath`].
//! - On the web, where nothing may block, [`Readback`] reads the metrics and
//!   positions back asynchronously.
//! - [`adapter_report`] describes the device; without one, [`GpuError::NoAdapter`]
//!   says how to get one.

#![warn(missing_docs)]

mod context;
mod error;
mod faces;
mod layout;
mod shaders;
mod solver;
mod xpbd;

pub use context::{adapter_report, AdapterReport, GpuContext, LimitsUsed};
pub use error::GpuError;
pub use layout::{
    ColliderRecord, FamilyGpu, MetricsPartial, Params, Step, INTEGRATOR_RK4, INTEGRATOR_SYMPLECTIC_EULER,
    INTEGRATOR_VERLET, MAX_FAMILIES, RESPONSE_PROJECT, RESPONSE_RAY_SPHERE, RESPONSE_REFLECT, SHAPE_BOX, SHAPE_CAPSULE,
    SHAPE_PLANE, SHAPE_SPHERE,
};
pub use shaders::{shader_source, SHADER_FILES, SHADER_MODULES};
pub use solver::{
    GpuBackend, GpuOptions, KernelPath, Readback, FUSED_MAX_POINTS, FUSED_POINT_STEPS_PER_DISPATCH, GROUP,
};
