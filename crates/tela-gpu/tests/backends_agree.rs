//! One test body, two backends: the GPU solver against the CPU f64 reference
//! on the paper's scenes (both responses), a non-square cloth with bend
//! springs, every integrator, both kernel paths, and the presets with every
//! kind of collider (drape-table, capsule-arm, slope, sphere-field).
//!
//! The scenes start the cloth just above a collider and use shortened runs
//! (and, for the paper's, a coarser step: stable for 32 x 32, the estimate is
//! above 1e-4 s), so that a few hundred steps include contact;
//! `assert_contact` proves that they did.
//!
//! Tolerance on the paper's scenes, `TOL_M = 2e-7` m after the run: about 3
//! f32 ulps at 1 m, 8x the largest GPU drift measured on these runs (2.5e-8 m,
//! the same as the CPU f32 path's, printed beside it). The GPU does the CPU
//! f32 path's arithmetic (two-float positions and velocities, stage offsets in
//! the low part); what is left between them is f32 rounding of sqrt and
//! division, contractions the shader compiler may choose, and contact
//! detection in f32 relative coordinates (2e-8 m at r = 0.3) where the CPU uses
//! f64. Anything else shows above it: a contact decided differently moves a
//! point by about `|v| dt` (1e-5 m here), and a formula that differs (Verlet's
//! damping evaluated at v_half instead of the predicted velocity) by 1.1e-7 m
//! in 20 frames.
//!
//! Tolerance on the collider presets, `PRESET_TOL_M` (see there).

mod common;

use common::*;
use tela::{Integrator, Motion, Response, Scene, Simulation};
use tela_gpu::KernelPath;

const TOL_M: f64 = 2e-7;

/// Points within 1 mm of each collider's collision surface (`sdf - o`, in
/// f64 from the positions) at the end of the run, per collider.
fn near_surface(solver: &mut Simulation) -> Vec<usize> {
    let positions = solver.positions().expect("positions");
    solver
        .colliders()
        .iter()
        .map(|c| {
            positions
                .iter()
                .filter(|p| c.shape.sdf(c.pose().inverse_apply(tela::DVec3::from_array(**p))) - c.contact.offset < 1e-3)
                .count()
        })
        .collect()
}

/// Some point within 1 mm of a collider's collision surface at the end: proof of contact.
fn assert_contact(solver: &mut Simulation) {
    let near = near_surface(solver);
    assert!(near.iter().any(|&n| n > 0), "the run never reached a collider: the test would not exercise collision");
}

/// Runs `scene` on the GPU, CPU f64 and CPU f32; returns the GPU's and CPU
/// f32's largest distance from CPU f64, in m, and the CPU f64 simulation.
fn distances(scene: &Scene, frames: u64, path: KernelPath) -> (f64, f64, Simulation) {
    let mut gpu = gpu(scene, path);
    let mut cpu = cpu64(scene);
    let mut cpu32 = cpu32(scene);
    run(&mut gpu, frames);
    run(&mut cpu, frames);
    run(&mut cpu32, frames);
    let reference = cpu.positions().expect("cpu positions");
    let d = max_distance(&gpu.positions().expect("gpu positions"), &reference);
    let d32 = max_distance(&cpu32.positions().expect("cpu f32 positions"), &reference);
    assert!(gpu.metrics().expect("metrics").finite);
    (d, d32, cpu)
}

fn agree(name: &str, scene: &Scene, frames: u64, path: KernelPath) {
    let (d, d32, mut cpu) = distances(scene, frames, path);
    assert_contact(&mut cpu);
    println!("{name} [{path:?}] after {frames} frames: GPU {d:.3e} m, CPU f32 {d32:.3e} m from CPU f64");
    assert!(d < TOL_M, "{name} [{path:?}]: GPU is {d:.3e} m from CPU f64 after {frames} frames (tolerance {TOL_M:e} m; CPU f32 is {d32:.3e} m)");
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

/// Tolerance on the collider presets (`project` with friction, every shape,
/// rotation), 2e-6 m after the run: 3x the largest GPU distance measured on
/// these runs (6.8e-7 m, capsule-arm fused, where CPU f32 is 7.6e-7 m away
/// itself; drape-table 4.4e-7, sphere-field 5.9e-8, slope 5.4e-9 m). Beyond
/// the paper scenes' sources, the GPU's collision surface lies one skin
/// outside the CPU's (collide.wgsl: 2^-21 |p - t|, up to 4e-7 m 0.8 m from a
/// collider's reference point, the f32 rounding it covers), so points in
/// contact rest up to that much higher, and `project` resolves the contact in
/// f32 local coordinates (1e-7 m at 1 m). A contact missed or a slide lost
/// shows above it: `|v| dt` is 3e-5 m at the landing speeds here, and friction
/// that held one step less moves a point by `g sin(theta) dt^2 / 2` per step,
/// 1e-6 m in a few dozen steps.
const PRESET_TOL_M: f64 = 2e-6;

/// A preset with the cloth's origin moved to height `y` (just above the
/// collider it lands on) so that contact starts at once.
fn preset(name: &str, y: Option<f64>) -> Scene {
    let mut s = Scene::load(name).expect("preset");
    if let Some(y) = y {
        s.cloth.origin_m[1] = y;
    }
    s.validate().expect("valid");
    s
}

/// The preset on the GPU against CPU f64; `reached` lists the colliders that
/// the run must bring the cloth within 1 mm of.
fn agree_preset(name: &str, scene: &Scene, frames: u64, reached: &[usize], path: KernelPath) {
    let (d, d32, mut cpu) = distances(scene, frames, path);
    let near = near_surface(&mut cpu);
    println!("{name} [{path:?}] after {frames} frames: GPU {d:.3e} m, CPU f32 {d32:.3e} m from CPU f64; points within 1 mm of each collider: {near:?}");
    for &k in reached {
        assert!(near[k] > 0, "{name}: the run never reached collider {k}: the test would not exercise it");
    }
    assert!(d < PRESET_TOL_M, "{name} [{path:?}]: GPU is {d:.3e} m from CPU f64 after {frames} frames (tolerance {PRESET_TOL_M:e} m; CPU f32 is {d32:.3e} m)");
}

#[test]
fn drape_table_agrees_with_cpu_f64() {
    // 5 mm above the table's collision surface (top 0.6 m, offset 6.9 mm); the
    // floor, 0.6 m below, is not reached this soon (slope has a floor).
    let scene = preset("drape-table", Some(0.6 + 0.0069 + 0.005));
    agree_preset("drape-table", &scene, 15, &[0], KernelPath::PerStage);
}

#[test]
fn capsule_arm_agrees_with_cpu_f64() {
    // The arm turns from the start, 30 degrees in 0.25 s (instead of after
    // 0.5 s, in 0.5 s), under a cloth dropped 3 mm above its collision
    // surface: friction carries the cloth round.
    let mut scene = preset("capsule-arm", None);
    let o = tela::radius_offset(0.06, scene.cloth.width_m / (scene.cloth.nx - 1) as f64);
    scene.cloth.origin_m[1] = 0.8 + 0.06 + o + 0.003;
    if let Motion::Keyframes { times_s, .. } = &mut scene.colliders[0].motion {
        *times_s = vec![0.0, 0.001, 0.25, 0.75, 1.0];
    }
    scene.validate().expect("valid");
    for path in [KernelPath::PerStage, KernelPath::FusedSmallCloth] {
        agree_preset("capsule-arm", &scene, 20, &[0], path);
    }
}

#[test]
fn slope_agrees_with_cpu_f64() {
    for path in [KernelPath::PerStage, KernelPath::FusedSmallCloth] {
        agree_preset("slope", &preset("slope", None), 30, &[0], path);
    }
}

#[test]
fn sphere_field_agrees_with_cpu_f64() {
    // 3 mm above the spheres' tops (0.35 m, plus their offset).
    let mut scene = preset("sphere-field", None);
    let o = tela::radius_offset(0.05, scene.cloth.width_m / (scene.cloth.nx - 1) as f64);
    scene.cloth.origin_m[1] = 0.35 + o + 0.003;
    scene.validate().expect("valid");
    let every: Vec<usize> = (0..64).collect();
    agree_preset("sphere-field", &scene, 15, &every, KernelPath::PerStage);
}

/// Faces resting on the paper's sphere (radius offset off, so that the faces
/// between rest-length points dip and the face pass holds them up, every
/// frame), cloth starting 0.2 mm above the surface, 10 frames: the GPU within
/// `PRESET_TOL_M` of CPU f64 (measured 4.7e-7 m; CPU f32 6e-9 m). A resting
/// face sinks g dt^2 (2.5e-8 m at dt = 5e-5 s) a step, about f32's resolution
/// of its depth; both backends push a face out to one skin (2^-21 |y|, 1.4e-7 m
/// here) outside, above that resolution, so they agree on which faces need a
/// push. With the CPU's skin at 1e-12 m, below it, they disagreed on some:
/// 1.6e-5 m.
#[test]
fn resting_faces_agree_with_cpu_f64() {
    let mut scene = contact_scene("paper-static", 2e-4, 5e-5, 20);
    scene.cloth.origin_m[1] -= tela::radius_offset(0.3, tela::Fabric::from_scene(&scene).structural_rest_m());
    scene.collision.radius_offset = false;
    scene.collision.faces = true;
    scene.validate().expect("valid");
    let (d, d32, mut cpu) = distances(&scene, 10, KernelPath::Auto);
    assert_contact(&mut cpu);
    println!("resting faces after 10 frames: GPU {d:.3e} m, CPU f32 {d32:.3e} m from CPU f64");
    assert!(
        d < PRESET_TOL_M,
        "resting faces: GPU is {d:.3e} m from CPU f64 (tolerance {PRESET_TOL_M:e} m; CPU f32 is {d32:.3e} m)"
    );
}

/// XPBD (docs/physics.md §10) at 1/60 s in 20 substeps: the GPU's Jacobi
/// passes are the CPU's, operation for operation, so they agree as the other
/// integrators do: paper-moving with ray-sphere under `TOL_M`, drape-table
/// (`project` with friction on a rounded box) under `PRESET_TOL_M`.
#[test]
fn xpbd_agrees_with_cpu_f64() {
    let mut scene = paper("paper-moving", Response::RaySphere);
    scene.solver.integrator = Integrator::Xpbd;
    agree("xpbd paper-moving ray-sphere", &scene, 3, KernelPath::Auto);
    let mut table = preset("drape-table", Some(0.6 + 0.0069 + 0.005));
    table.solver.integrator = Integrator::Xpbd;
    agree_preset("xpbd drape-table", &table, 4, &[0], KernelPath::Auto);
}

#[test]
fn xpbd_reset_replays_the_same_run() {
    let mut scene = paper("paper-moving", Response::RaySphere);
    scene.solver.integrator = Integrator::Xpbd;
    let mut gpu = gpu(&scene, KernelPath::Auto);
    run(&mut gpu, 2);
    let first = gpu.positions().expect("positions");
    gpu.reset().expect("reset");
    run(&mut gpu, 2);
    assert_eq!(gpu.positions().expect("positions"), first, "a reset XPBD run must repeat bit for bit");
}

/// Face contact (`faces = true`, docs/physics.md §9), the same scheme on both
/// backends: a 3 x 3 cloth (0.2 m) falls onto a sphere of radius 6 cm centred
/// 5 cm below its middle point, off-centre so that no symmetry hides a wrong
/// weight or order: the point and face passes lift the middle 1.3 cm in the
/// first step (four Jacobi iterations, the per-point gather). After two
/// frames of one step each, the GPU is within `TOL_M` of CPU f64 (measured
/// 1.1e-8 m; the correction is resolved in f32 coordinates relative to the
/// sphere, 0.1 m from it). Resting contact: `resting_faces_agree_with_cpu_f64`.
#[test]
fn faces_push_a_cell_out_of_a_sphere_as_the_cpu_does() {
    let text = r#"
        [cloth]
        nx = 3
        ny = 3
        width_m = 0.2
        height_m = 0.2
        mass_kg = 0.01
        origin_m = [-0.1, 0.0, -0.1]
        [springs.structural]
        enabled = true
        k_n_per_m = 50.0
        c_ns_per_m = 0.01
        [springs.shear]
        enabled = true
        k_n_per_m = 20.0
        c_ns_per_m = 0.01
        [solver]
        dt_s = 1e-3
        substeps = 1
    "#;
    let scene = Scene::parse(text, "cell", "cell").expect("scene");
    let c = [0.02, -0.05, 0.01];
    let sphere = tela::ColliderFrame {
        kind: tela::ShapeKind::Sphere,
        shape: tela::Shape::Sphere { radius: 0.06 },
        contact: tela::ContactModel {
            response: Response::Project,
            offset: 0.0,
            restitution: 0.0,
            friction: 0.0,
            faces: true,
        },
        start: tela::Pose { translation: c, ..Default::default() },
        end: tela::Pose { translation: c, ..Default::default() },
    };
    let mut g = gpu_backend(&scene, KernelPath::Auto);
    let mut cpu = tela::cpu_backend(&scene, tela::Precision::F64);
    for _ in 0..2 {
        tela::Backend::step_frame(&mut g, &[sphere]).expect("gpu frame");
        cpu.step_frame(&[sphere]).expect("cpu frame");
    }
    let (pg, pc) = (tela::Backend::positions(&mut g).expect("gpu"), cpu.positions().expect("cpu"));
    let rise = pc[4][1];
    assert!(rise > 5e-3, "the middle point should be carried out of the sphere (it is at y = {rise})");
    let d = max_distance(&pg, &pc);
    println!("faces on a cell: GPU {d:.3e} m from CPU f64 (middle point lifted {rise:.4} m)");
    assert!(d < TOL_M, "faces: GPU {d:e} m from CPU f64 (tolerance {TOL_M:e} m)");
}
