//! Test bodies of face-aware contact (docs/physics.md §9), one per claim,
//! each taking the backend to run on, so that every backend runs the same
//! body: `crates/tela/tests/faces.rs` runs them on the CPU; another crate
//! includes this file with `#[path = "../../tela/tests/faces_common/mod.rs"]`.

#![allow(dead_code)]

use tela::{FrameMetrics, Scene, Simulation};

/// Builds a simulation of a scene on the backend under test.
pub type Make<'a> = &'a dyn Fn(&Scene) -> Simulation;

/// Tolerance of "no face inside", in m.
pub const FACE_TOL_M: f64 = 1e-6;

/// rod-sweep with every collider's faces on or off.
pub fn rod_sweep(faces: bool) -> Scene {
    let mut s = Scene::load("rod-sweep").expect("preset");
    s.set_faces_all(faces);
    s
}

fn run(make: Make, scene: &Scene, frames: u64) -> (Simulation, Vec<FrameMetrics>) {
    let mut sim = make(scene);
    let ms = (0..frames)
        .map(|_| {
            sim.step_frame().expect("frame");
            sim.metrics().expect("metrics")
        })
        .collect();
    (sim, ms)
}

/// The rod's z after the run (its keyframes end at the base + 0.32 m).
fn rod_z(sim: &Simulation) -> f64 {
    sim.colliders()[0].pose().translation[2]
}

/// Points only: the rod passes between the points. The swept figure sees the
/// face it went through (inside frame 1), the end of that frame does not, and
/// the curtain barely moves.
pub fn rod_sweep_points_only_tunnels(make: Make) {
    let scene = rod_sweep(false);
    let (mut sim, ms) = run(make, &scene, 4);
    let r = 0.01;
    assert!(ms[0].max_face_depth_swept_m > 0.9 * r, "the rod went through a face: {}", ms[0].max_face_depth_swept_m);
    assert_eq!(ms[0].max_face_depth_m, 0.0, "and out again within the frame");
    assert!(rod_z(&sim) > 0.25, "the rod ended in front of the curtain");
    let pos = sim.positions().unwrap();
    let dz = pos.iter().map(|p| p[2].abs()).fold(0.0, f64::max);
    assert!(dz < 1e-3, "the curtain barely moves: |z| <= {dz} m");
}

/// Faces on: no face is ever inside the rod, and after the pass the curtain
/// lies in front of the rod, draped over it: a ray from the rod's axis along
/// its motion (+z) meets the cloth at every height of the rod's middle, where
/// with points only it meets nothing (the curtain stayed behind). Later the
/// stretched curtain rides up over the rod's top end, still over most of it.
pub fn rod_sweep_faces_carry_the_curtain(make: Make) {
    let scene = rod_sweep(true);
    let (mut sim, ms) = run(make, &scene, 20);
    for m in &ms {
        assert!(
            m.max_face_depth_swept_m <= FACE_TOL_M,
            "frame {}: a face {} m inside",
            m.frame,
            m.max_face_depth_swept_m
        );
        assert_eq!(m.max_point_depth_m, 0.0, "frame {}", m.frame);
    }
    // Frame 3: the frame after the pass (the rod stops at the end of frame 2).
    let (mut after, _) = run(make, &scene, 3);
    assert_eq!(cloth_ahead_of_rod(&mut after), 7, "the curtain lies in front of the rod at every height");
    let lying = cloth_ahead_of_rod(&mut sim);
    assert!(lying >= 4, "and still over it at the end: {lying} of 7 heights");
    let (mut alone, _) = run(make, &rod_sweep(false), 3);
    assert_eq!(cloth_ahead_of_rod(&mut alone), 0, "with points only the curtain stays behind");
}

/// Of 7 heights along the rod's middle (y 0.35..0.65), those where the ray
/// from its axis along +z crosses a cloth triangle.
fn cloth_ahead_of_rod(sim: &mut Simulation) -> usize {
    let z = rod_z(sim);
    let pos: Vec<tela::DVec3> = sim.positions().unwrap().into_iter().map(tela::DVec3::from_array).collect();
    let tris: Vec<[usize; 3]> = sim.fabric().triangles().collect();
    (0..7)
        .filter(|k| {
            let o = tela::DVec3::new(0.0, 0.35 + 0.05 * *k as f64, z);
            tris.iter().any(|t| ray_hits(o, tela::DVec3::Z, pos[t[0]], pos[t[1]], pos[t[2]]))
        })
        .count()
}

/// Whether the ray `o + s d`, s > 0, crosses triangle `abc` (Moller-Trumbore).
fn ray_hits(o: tela::DVec3, d: tela::DVec3, a: tela::DVec3, b: tela::DVec3, c: tela::DVec3) -> bool {
    let (e1, e2) = (b - a, c - a);
    let pv = d.cross(e2);
    let det = e1.dot(pv);
    if det.abs() < 1e-300 {
        return false;
    }
    let tv = o - a;
    let u = tv.dot(pv) / det;
    let qv = tv.cross(e1);
    let v = d.dot(qv) / det;
    (0.0..=1.0).contains(&u) && v >= 0.0 && u + v <= 1.0 && e2.dot(qv) / det > 0.0
}

/// A paper scene with faces on: no face inside and no point inside at any of
/// `frames` frames from the start, and the cloth ends on the sphere (within
/// 5 mm of it), so the bound is met in contact.
pub fn paper_faces_stay_out(make: Make, preset: &str, frames: u64) {
    let mut scene = Scene::load(preset).expect("preset");
    scene.set_faces_all(true);
    let (mut sim, ms) = run(make, &scene, frames);
    for m in &ms {
        assert!(m.max_face_depth_m <= FACE_TOL_M, "{preset} frame {}: face depth {}", m.frame, m.max_face_depth_m);
        assert_eq!(m.max_point_depth_m, 0.0, "{preset} frame {}", m.frame);
    }
    let c = tela::DVec3::from_array(sim.colliders()[0].pose().translation);
    let r = 0.3;
    let gap = sim
        .positions()
        .unwrap()
        .iter()
        .map(|p| (tela::DVec3::from_array(*p) - c).length() - r)
        .fold(f64::INFINITY, f64::min);
    assert!(gap < 5e-3, "{preset}: the cloth ends {gap} m from the sphere");
}
