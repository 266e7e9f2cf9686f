//! The paper's claim on the GPU: method 2 (ray-sphere) never lets a mass point
//! inside the true radius r. Method 1 (reflect) on the same drop, without the
//! radius offset, does: the check can fail.

mod common;

use common::*;
use tela::{Response, Scene};
use tela_gpu::KernelPath;

/// Deepest point inside r over a run, from the GPU's metrics every frame and
/// from its positions (in f64 on the host) at the end.
fn deepest(scene: &Scene, frames: u64, path: KernelPath) -> (f64, u64) {
    let mut gpu = gpu(scene, path);
    let (mut depth, mut inside) = (0.0f64, 0u64);
    for _ in 0..frames {
        gpu.step_frame().expect("frame");
        let m = gpu.metrics().expect("metrics");
        depth = depth.max(m.max_point_depth_m);
        inside = inside.max(m.points_inside);
    }
    let (c, r, _) = sphere_of(&gpu);
    for p in gpu.positions().expect("positions") {
        let d = ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2)).sqrt();
        depth = depth.max(r - d);
    }
    (depth, inside)
}

fn scene(preset: &str, response: Response) -> Scene {
    // A 2 mm drop: contact from frame 10, at 0.2 m/s.
    let mut s = contact_scene(preset, 2e-3, 5e-5, 40);
    s.collision.response = response;
    s
}

#[test]
fn ray_sphere_on_gpu_never_lets_a_point_inside_r() {
    for preset in ["paper-static", "paper-moving"] {
        for path in [KernelPath::PerStage, KernelPath::FusedSmallCloth] {
            let (depth, inside) = deepest(&scene(preset, Response::RaySphere), 20, path);
            assert_eq!(inside, 0, "{preset} [{path:?}]: ray-sphere let {inside} points inside r");
            assert!(depth <= 0.0, "{preset} [{path:?}]: a point reached {depth:.3e} m inside r");
        }
    }
}

#[test]
fn reflect_on_gpu_lets_points_inside_r() {
    // A 5 mm drop (0.3 m/s at contact, from frame 16), R = r: points sink in.
    let mut s = contact_scene("paper-static", 5e-3, 5e-5, 40);
    s.collision.response = Response::Reflect;
    s.collision.radius_offset = false;
    let (depth, inside) = deepest(&s, 30, KernelPath::Auto);
    assert!(inside > 0 && depth > 0.0, "method 1 should penetrate on this run (depth {depth:.3e} m, {inside} points)");
}
