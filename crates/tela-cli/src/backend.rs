//! Which backend runs a scene: the CPU reference or the wgpu compute shaders.

use clap::ValueEnum;
use serde::Serialize;

use tela::{Precision, Scene, Simulation};
use tela_gpu::GpuBackend;

use crate::Failure;

/// The backends, as the command line names them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// Multi-threaded CPU solver (f32 or f64).
    Cpu,
    /// wgpu compute shaders (f32 two-float state; Vulkan, Metal, DX12).
    Gpu,
}

/// The simulation of `scene` on `backend`; the GPU runs f32 only (WGSL has no f64).
pub fn make_solver(scene: &Scene, backend: Backend, precision: Precision) -> Result<Simulation, Failure> {
    match backend {
        Backend::Cpu => Ok(Simulation::cpu(scene, precision)),
        Backend::Gpu => {
            if precision == Precision::F64 {
                return Err(Failure::Input(
                    "--precision f64 with --backend gpu: WGSL has no f64; the GPU runs f32 with two-float state\n  fix: drop --precision f64, or use --backend cpu for the f64 reference".into(),
                ));
            }
            let gpu = GpuBackend::new(scene).map_err(|e| Failure::Run(e.to_string()))?;
            Ok(Simulation::new(scene, Box::new(gpu)))
        }
    }
}
