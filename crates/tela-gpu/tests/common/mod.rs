//! Shared by the GPU tests: one device per test binary, scenes that reach
//! contact within a few hundred steps, and the CPU f64 reference.
#![allow(dead_code)]

use std::sync::OnceLock;

use tela::{Precision, Scene, Shape, Simulation};
use tela_gpu::{GpuBackend, GpuContext, GpuOptions, KernelPath};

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

pub fn gpu_backend(scene: &Scene, path: KernelPath) -> GpuBackend {
    GpuBackend::with_context(scene, context(), GpuOptions { path })
        .unwrap_or_else(|e| panic!("GpuBackend::with_context: {e}"))
}

/// The scene on the GPU backend.
pub fn gpu(scene: &Scene, path: KernelPath) -> Simulation {
    Simulation::new(scene, Box::new(gpu_backend(scene, path)))
}

/// The GPU backend inside a simulation made by [`gpu`].
pub fn backend_of(sim: &Simulation) -> &GpuBackend {
    sim.backend().as_any().downcast_ref::<GpuBackend>().expect("a GPU simulation")
}

pub fn cpu64(scene: &Scene) -> Simulation {
    Simulation::cpu(scene, Precision::F64)
}

pub fn cpu32(scene: &Scene) -> Simulation {
    Simulation::cpu(scene, Precision::F32)
}

/// The first collider, a sphere: (centre, true radius, collision radius).
pub fn sphere_of(sim: &Simulation) -> ([f64; 3], f64, f64) {
    let c = sim.colliders().first().expect("scene has a collider");
    match c.shape {
        Shape::Sphere { radius } => (c.pose().translation, radius, radius + c.contact.offset),
        _ => panic!("the first collider is not a sphere"),
    }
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
    let o = tela::radius_offset(sphere.radius_m, fabric.structural_rest_m());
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
pub fn run(solver: &mut Simulation, frames: u64) {
    for _ in 0..frames {
        solver.step_frame().unwrap_or_else(|e| panic!("step_frame: {e}"));
    }
}
