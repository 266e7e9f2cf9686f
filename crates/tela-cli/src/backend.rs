//! Which backend runs a scene: the CPU reference or the wgpu compute shaders,
//! named by the one enum the core, the viewer and reports share, [`BackendKind`].

use clap::builder::PossibleValue;
use clap::ValueEnum;

use tela::{BackendKind, Precision, Scene, Simulation};
use tela_gpu::{GpuBackend, GpuContext, GpuOptions};

use crate::Failure;

/// `--backend`: a [`BackendKind`] as clap reads it. A wrapper only because
/// cli.rs parses the flag with `value_enum` and clap's `ValueEnum` cannot be
/// implemented here for tela's type; with `value_parser` instead (clap then
/// uses `BackendKind`'s `FromStr`) this can become `pub use tela::BackendKind as Backend`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Backend(pub BackendKind);

#[allow(non_upper_case_globals)] // named as the variants they stand for, so `Backend::Cpu` reads as before
impl Backend {
    /// Multi-threaded CPU solver (f32 or f64).
    pub const Cpu: Backend = Backend(BackendKind::Cpu);
    /// wgpu compute shaders (f32 two-float state; Vulkan, Metal, DX12).
    pub const Gpu: Backend = Backend(BackendKind::Gpu);
}

impl From<Backend> for BackendKind {
    fn from(b: Backend) -> BackendKind {
        b.0
    }
}

impl ValueEnum for Backend {
    fn value_variants<'a>() -> &'a [Self] {
        &[Backend::Cpu, Backend::Gpu]
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        let help = match self.0 {
            BackendKind::Cpu => "Multi-threaded CPU solver (f32 or f64)",
            BackendKind::Gpu => "wgpu compute shaders (f32 two-float state; Vulkan, Metal, DX12)",
        };
        Some(PossibleValue::new(self.0.name()).help(help))
    }
}

/// The simulation of `scene` on `backend`; the GPU runs f32 only (WGSL has no f64).
pub fn make_solver(
    scene: &Scene,
    backend: impl Into<BackendKind>,
    precision: Precision,
) -> Result<Simulation, Failure> {
    make_solver_on(scene, backend, precision, None)
}

/// [`make_solver`], a GPU solver on `device` where one is given (a renderer's,
/// so it draws the solver's buffers in place), else on a device of its own.
pub fn make_solver_on(
    scene: &Scene,
    backend: impl Into<BackendKind>,
    precision: Precision,
    device: Option<&GpuContext>,
) -> Result<Simulation, Failure> {
    match backend.into() {
        BackendKind::Cpu => Ok(Simulation::cpu(scene, precision)),
        BackendKind::Gpu => {
            if precision == Precision::F64 {
                return Err(Failure::Input(
                    "--precision f64 with --backend gpu: WGSL has no f64; the GPU runs f32 with two-float state\n  fix: drop --precision f64, or use --backend cpu for the f64 reference".into(),
                ));
            }
            let gpu = match device {
                Some(ctx) => GpuBackend::with_context(scene, ctx.clone(), GpuOptions::default()),
                None => GpuBackend::new(scene),
            };
            Ok(Simulation::new(scene, Box::new(gpu.map_err(|e| Failure::Run(e.to_string()))?)))
        }
    }
}
