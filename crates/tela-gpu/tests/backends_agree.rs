//! One test body, two backends: the GPU solver against the CPU f64 reference
//! on the paper's scenes (both responses), a non-square cloth with bend
//! springs, every integrator, and both kernel paths.
//!
//! The scenes start the cloth just above the collision sphere and use a coarser
//! step (stable for 32 x 32: the estimate is above 1e-4 s), so a few hundred
//! steps include contact; `assert_contact` proves that they did.
//!
//! Tolerance, `TOL_M = 2e-7` m after the run: about 3 f32 ulps at 1 m, 8x
//! the largest GPU drift measured on these runs (2.5e-8 m, the same as the
//! CPU f32 path's, printed beside it). The GPU does the CPU f32 path's
//! arithmetic (two-float positions and velocities, stage offsets in the low
//! part); what is left between them is f32 rounding of sqrt and division,
//! contractions the shader compiler may choose, and contact detection in f32
//! relative coordinates (2e-8 m at r = 0.3) where the CPU uses f64. Anything
//! else shows above it: a contact decided differently moves a point by about
//! `|v| dt` (1e-5 m here), and a formula that differs (Verlet's damping
//! evaluated at v_half instead of the predicted velocity) by 1.1e-7 m in 20 frames.

mod common;

use common::*;
use tela::{Integrator, Response, Scene, Simulation};
use tela_gpu::KernelPath;

const TOL_M: f64 = 2e-7;

/// Points within 1 mm of the collision sphere at the end: proof of contact.
fn assert_contact(solver: &mut Simulation) {
    let (c, _, big_r) = sphere_of(solver);
    let near = solver
        .positions()
        .expect("positions")
        .iter()
        .filter(|p| ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2)).sqrt() < big_r + 1e-3)
        .count();
    assert!(near > 0, "the run never reached the sphere: the test would not exercise collision");
}

fn agree(name: &str, scene: &Scene, frames: u64, path: KernelPath) {
    let mut gpu = gpu(scene, path);
    let mut cpu = cpu64(scene);
    let mut cpu32 = cpu32(scene);
    run(&mut gpu, frames);
    run(&mut cpu, frames);
    run(&mut cpu32, frames);
    assert_contact(&mut cpu);
    let reference = cpu.positions().expect("cpu positions");
    let d = max_distance(&gpu.positions().expect("gpu positions"), &reference);
    let d32 = max_distance(&cpu32.positions().expect("cpu f32 positions"), &reference);
    println!("{name} [{path:?}] after {frames} frames: GPU {d:.3e} m, CPU f32 {d32:.3e} m from CPU f64");
    assert!(d < TOL_M, "{name} [{path:?}]: GPU is {d:.3e} m from CPU f64 after {frames} frames (tolerance {TOL_M:e} m; CPU f32 is {d32:.3e} m)");
    assert!(gpu.metrics().expect("metrics").finite);
}

fn paper(preset: &str, response: Response) -> Scene {
    let mut s = contact_scene(preset, 2e-4, 5e-5, 20);
    s.collision.response = response;
    s
}

#[test]
fn paper_static_reflect_agrees_with_cpu_f64() {
    agree("paper-static reflect", &paper("paper-static", Response::Reflect), 16, KernelPath::PerStage);
}

#[test]
fn paper_static_ray_sphere_agrees_with_cpu_f64() {
    agree("paper-static ray-sphere", &paper("paper-static", Response::RaySphere), 16, KernelPath::PerStage);
}

#[test]
fn paper_moving_reflect_agrees_with_cpu_f64() {
    agree("paper-moving reflect", &paper("paper-moving", Response::Reflect), 16, KernelPath::PerStage);
}

#[test]
fn paper_moving_ray_sphere_agrees_with_cpu_f64() {
    agree("paper-moving ray-sphere", &paper("paper-moving", Response::RaySphere), 16, KernelPath::PerStage);
}

#[test]
fn fused_path_agrees_with_cpu_f64() {
    agree("paper-moving ray-sphere", &paper("paper-moving", Response::RaySphere), 16, KernelPath::FusedSmallCloth);
    agree("paper-static reflect", &paper("paper-static", Response::Reflect), 16, KernelPath::FusedSmallCloth);
}

/// 40 x 24 points (non-square, so nx and ny cannot be swapped unnoticed), bend
/// springs (offsets 2 and 2 nx), three pins, draped over the sphere.
#[test]
fn drape_bend_non_square_agrees_with_cpu_f64() {
    let scene = contact_scene("drape-bend", 5e-4, 1e-4, 10);
    assert_eq!((scene.nx(), scene.ny()), (40, 24));
    assert!(scene.springs.bend.enabled);
    for path in [KernelPath::PerStage, KernelPath::FusedSmallCloth] {
        agree("drape-bend", &scene, 20, path);
    }
}

#[test]
fn symplectic_euler_and_verlet_agree_with_cpu_f64() {
    for integrator in [Integrator::SymplecticEuler, Integrator::Verlet] {
        // Both are stable at 2e-5 s on the paper grid (RK4's limit is above 1e-4 s).
        let mut scene = contact_scene("paper-moving", 2e-4, 2e-5, 50);
        scene.solver.integrator = integrator;
        for path in [KernelPath::PerStage, KernelPath::FusedSmallCloth] {
            agree(integrator.name(), &scene, 20, path);
        }
    }
}

#[test]
fn reset_replays_the_same_run() {
    let scene = paper("paper-moving", Response::RaySphere);
    let mut gpu = gpu(&scene, KernelPath::Auto);
    run(&mut gpu, 3);
    let first = gpu.positions().expect("positions");
    gpu.reset().expect("reset");
    assert_eq!(gpu.frame(), 0);
    run(&mut gpu, 3);
    assert_eq!(gpu.positions().expect("positions"), first, "a reset run must repeat bit for bit");
}
