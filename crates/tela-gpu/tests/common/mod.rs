//! Shared by the GPU tests: one device per test binary, scenes that reach
//! contact within a few hundred steps, and the CPU f64 reference.
#![allow(dead_code)]

use std::sync::OnceLock;

use tela::{Precision, Scene, Solver};
use tela_gpu::{GpuContext, GpuOptions, GpuSolver, KernelPath};

/// The device every GPU test uses. No adapter is a failure, never a skip: CI
/// installs lavapipe (`mesa-vulkan-drivers`), and a GPU test that silently
/// passes without a GPU proves nothing.
pub fn context() -> GpuContext {
    static CTX: OnceLock<Result<GpuContext, String>> = OnceLock::new();
    match CTX.get_or_init(|| GpuContext::request().map_err(|e| e.to_string())) {
        Ok(ctx) => ctx.clone(),
        Err(e) => panic!("GPU tests need an adapter and found none:\n{e}"),
    }
}

pub fn gpu(scene: &Scene, path: KernelPath) -> GpuSolver {
    GpuSolver::with_context(scene, context(), GpuOptions { path })
        .unwrap_or_else(|e| panic!("GpuSolver::with_context: {e}"))
}

pub fn cpu64(scene: &Scene) -> Box<dyn Solver + Send> {
    tela::cpu_solver(scene, Precision::F64)
}

pub fn cpu32(scene: &Scene) -> Box<dyn Solver + Send> {
    tela::cpu_solver(scene, Precision::F32)
}

/// A preset with a coarser step (stable: the paper grid's limit is above 1e-4 s)
/// and the cloth starting `gap_m` above the top of the collision sphere, so
/// that contact starts within a few frames instead of after 10 ms of free fall.
pub fn contact_scene(preset: &str, gap_m: f64, dt_s: f64, substeps: i64) -> Scene {
    let mut s = Scene::load(preset).expect("preset loads");
    s.solver.dt_s = dt_s;
    s.solver.substeps = substeps;
    let fabric = tela::Fabric::from_scene(&s);
    let sphere = s.sphere.as_ref().expect("preset has a sphere");
    let o = tela::collide::radius_offset(sphere.radius_m, fabric.structural_rest_m());
    s.cloth.origin_m[1] = sphere.center_m[1] + sphere.radius_m + o + gap_m;
    s.validate().expect("test scene is valid");
    s
}

/// Largest distance between corresponding points, in m.
pub fn max_distance(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(p, q)| ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt())
        .fold(0.0, f64::max)
}

/// Steps `frames` frames.
pub fn run(solver: &mut dyn Solver, frames: u64) {
    for _ in 0..frames {
        solver.step_frame().unwrap_or_else(|e| panic!("step_frame: {e}"));
    }
}
