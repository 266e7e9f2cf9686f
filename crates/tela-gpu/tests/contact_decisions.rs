//! The GPU decides every contact as CPU f64 does (docs/physics.md §3.1).
//!
//! Free particles (springs of 1e-6 N/m) fall with symplectic Euler at a
//! dyadic dt and gravity, so that until contact the GPU's two-float state and
//! the f64 state are the same numbers (to the 48 bits of the start positions). They meet a `reflect` collider (the
//! response that keeps no position, so that a decision one step early or late
//! shows as ~2 |v_n| dt) at heights spread over the fall, each crossing its
//! threshold at a different step, many within f32's resolution of it. The
//! GPU must end where f64 ends, far below one step's motion; the same f64 run
//! with the threshold moved by one f32 ulp ends far from it. (The f32
//! decisions of earlier builds passed this scene too: it guards the
//! double-float path against regressions, it does not show their difference.)

mod common;

use common::*;
use tela::{Scene, Simulation};
use tela_gpu::KernelPath;

/// dt = 2^-16 s and g = 8 m/s^2: v += g dt and x += v dt are exact in f32.
fn falling(cloth_m: f64, top_m: f64, collider: &str) -> Scene {
    let half = cloth_m / 2.0;
    let text = format!(
        r#"
name = "falling-particles"
[cloth]
nx = 32
ny = 32
width_m = {cloth_m}
height_m = {cloth_m}
mass_kg = 512.0
plane = "xz"
origin_m = [{x0}, {top_m}, {x0}]
pins = []
[springs.structural]
enabled = true
k_n_per_m = 1e-6
c_ns_per_m = 0.0
[springs.shear]
enabled = false
[springs.bend]
enabled = false
[solver]
integrator = "symplectic-euler"
dt_s = 1.52587890625e-5
substeps = 100
frames = 20
gravity_m_s2 = [0.0, -8.0, 0.0]
{collider}
"#,
        x0 = -half,
    );
    Scene::parse(&text, "contact_decisions", "falling-particles").expect("test scene parses")
}

/// A sphere (the paper's path) of R = 0.3 m; the cloth's corners lie 3 mm
/// lower on it than its centre, and the cloth falls 3.7 mm.
fn on_sphere(radius_m: f64) -> Scene {
    let sphere = format!(
        "[collision]\nresponse = \"reflect\"\nradius_offset = false\n[sphere]\ncenter_m = [0.0, 0.5, 0.0]\nradius_m = {radius_m}\nmotion = {{ kind = \"static\" }}"
    );
    falling(0.06, 0.5 + 0.3 + 2e-4, &sphere)
}

/// A plane (the general path) tilted by 3e-3 under a 1 m cloth.
fn on_plane(height_m: f64) -> Scene {
    let plane = format!(
        "[[collider]]\nshape = \"plane\"\npoint_m = [0.0, {height_m}, 0.0]\nnormal = [0.003, 1.0, 0.0015]\nresponse = \"reflect\""
    );
    falling(1.0, 0.5 + 2e-4 + 2.3e-3, &plane)
}

fn end(mut sim: Simulation) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let frames = sim.scene().solver.frames as u64;
    run(&mut sim, frames);
    (sim.positions().expect("positions"), sim.velocities().expect("velocities"))
}

/// Points moving up at the end: they were reflected at least once.
fn bounced(v: &[[f64; 3]]) -> usize {
    v.iter().filter(|v| v[1] > 0.0).count()
}

fn check(name: &str, scene: &Scene, nudged: &Scene) {
    let (x64, v64) = end(cpu64(scene));
    let (x_gpu, _) = end(gpu(scene, KernelPath::Auto));
    let (x_nudged, _) = end(cpu64(nudged));
    let d_gpu = max_distance(&x_gpu, &x64);
    let d_nudged = max_distance(&x_nudged, &x64);
    let n = bounced(&v64);
    println!("{name}: {n} of {} points reflected; GPU {d_gpu:.2e} m from f64, f64 with the threshold one f32 ulp off {d_nudged:.2e} m", v64.len());
    assert!(n > 100, "{name}: only {n} points reached the collider: the scene tests too few decisions");
    // A decision one step off moves a point by ~2 |v_n| dt ~ 1e-6 m; after a
    // reflection x += dt f32(v) rounds v (1e-7 of its ~4e-6 m step, 1,000
    // steps: ~1e-10 m), the GPU's and CPU f32's integrator alike.
    assert!(
        d_nudged > 1e-7,
        "{name}: one f32 ulp of threshold moves no point ({d_nudged:.2e} m): the check would prove nothing"
    );
    assert!(d_gpu < 1e-8, "{name}: the GPU ends {d_gpu:.2e} m from f64: it decided a contact at another step");
}

#[test]
fn gpu_reflects_at_the_steps_f64_does_on_a_sphere() {
    let r = 0.3f64;
    let ulp = (f32::from_bits((r as f32).to_bits() + 1) - r as f32) as f64;
    check("sphere", &on_sphere(r), &on_sphere(r + ulp));
}

#[test]
fn gpu_reflects_at_the_steps_f64_does_on_a_tilted_plane() {
    let h = 0.5f64;
    let ulp = (f32::from_bits((h as f32).to_bits() + 1) - h as f32) as f64;
    check("plane", &on_plane(h), &on_plane(h + ulp));
}
