//! Which solver runs a scene: the CPU reference or the wgpu compute solver.

use clap::ValueEnum;
use serde::Serialize;

use tela::{cpu_solver, Precision, Scene, Solver};
use tela_gpu::GpuSolver;

use crate::Failure;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// Multi-threaded CPU solver (f32 or f64).
    Cpu,
    /// wgpu compute shaders (f32 two-float state; Vulkan, Metal, DX12).
    Gpu,
}

/// Builds the solver for `scene`; the GPU runs f32 only (WGSL has no f64).
pub fn make_solver(scene: &Scene, backend: Backend, precision: Precision) -> Result<Box<dyn Solver + Send>, Failure> {
    match backend {
        Backend::Cpu => Ok(cpu_solver(scene, precision)),
        Backend::Gpu => {
            if precision == Precision::F64 {
                return Err(Failure::Input(
                    "--precision f64 with --backend gpu: WGSL has no f64; the GPU runs f32 with two-float state\n  fix: drop --precision f64, or use --backend cpu for the f64 reference".into(),
                ));
            }
            let solver = GpuSolver::new(scene).map_err(|e| Failure::Run(e.to_string()))?;
            Ok(Box::new(solver))
        }
    }
}
