//! The precision target, outside CI (80,000 RK4 steps take minutes
//! on lavapipe): after 200 frames of `paper-static`, well past first contact,
//! the GPU's f32 (two-float) positions are within 1e-4 m of CPU f64.
//!
//! Run: `cargo test --release -p tela-gpu --test precision_target -- --ignored --nocapture`

mod common;

use common::*;
use tela::Scene;
use tela_gpu::KernelPath;

const TARGET_M: f64 = 1e-4;

fn paper_static_agrees_after_200_frames(path: KernelPath) {
    let scene = Scene::load("paper-static").expect("preset");
    let mut gpu = gpu(&scene, path);
    let mut cpu = cpu64(&scene);
    let mut worst: f64 = 0.0;
    for frame in 1..=200u64 {
        gpu.step_frame().expect("gpu frame");
        cpu.step_frame().expect("cpu frame");
        if frame % 25 == 0 {
            let d = max_distance(&gpu.positions().expect("gpu positions"), &cpu.positions().expect("cpu positions"));
            let m = gpu.metrics().expect("gpu metrics");
            worst = worst.max(d);
            println!("{path:?} frame {frame}: max |x_gpu - x_f64| = {d:.3e} m, points inside r = {}, max face depth = {:.3e} m", m.points_inside, m.max_face_depth_m);
        }
    }
    println!("{path:?}: worst over the run {worst:.3e} m (target {TARGET_M:e} m)");
    assert!(worst < TARGET_M, "{path:?}: GPU positions drift {worst:.3e} m from f64 (target {TARGET_M:e} m)");
}

#[test]
#[ignore = "80,000 steps: minutes on lavapipe; run with --ignored"]
fn paper_static_200_frames_within_1e4_m_of_f64_per_stage() {
    paper_static_agrees_after_200_frames(KernelPath::PerStage);
}

#[test]
#[ignore = "80,000 steps: minutes on lavapipe; run with --ignored"]
fn paper_static_200_frames_within_1e4_m_of_f64_fused() {
    paper_static_agrees_after_200_frames(KernelPath::FusedSmallCloth);
}
