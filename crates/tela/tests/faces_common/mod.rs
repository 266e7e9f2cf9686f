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

/// A taut sheet: 12 x 12 points, 4 cm apart, every border point pinned and
/// every spring's rest length 0.8 of the spacing, so the pins hold it 25 %
/// stretched (it cannot shrink, as a sheet pinned at two corners does). A
/// sphere of radius 10 cm rises from under it to 5 cm above its plane in
/// 0.1 s and stays: the sheet tents over it and the cells in contact stretch
/// further. `faces` and `offset` switch face contact and the radius offset.
pub fn taut_sheet(faces: bool, offset: bool) -> Scene {
    let n = 12;
    let pins: Vec<String> = (0..n)
        .flat_map(|j| (0..n).map(move |i| (i, j)))
        .filter(|&(i, j)| i == 0 || j == 0 || i == n - 1 || j == n - 1)
        .map(|(i, j)| format!("[{i}, {j}]"))
        .collect();
    // k and the point mass put RK4's stable step (`tela info`) at 2.3e-3 s, 4.5 times this dt.
    let toml = format!(
        r#"
name = "taut-sheet"
[cloth]
nx = {n}
ny = {n}
width_m = 0.44
height_m = 0.44
mass_kg = 1.44
plane = "xz"
origin_m = [-0.22, 1.0, -0.22]
rest_length_scale = 0.8
pins = [{pins}]
[springs.structural]
enabled = true
k_n_per_m = 2000.0
c_ns_per_m = 1.0
[springs.shear]
enabled = true
k_n_per_m = 2000.0
c_ns_per_m = 1.0
[solver]
integrator = "rk4"
dt_s = 5e-4
substeps = 20
frames = 40
[collision]
response = "ray-sphere"
radius_offset = {offset}
faces = {faces}
[sphere]
center_m = [0.0, 0.85, 0.0]
radius_m = 0.1
motion = {{ kind = "keyframes", times_s = [0.0, 0.1], positions_m = [[0.0, 0.0, 0.0], [0.0, 0.1, 0.0]] }}
"#,
        pins = pins.join(", ")
    );
    Scene::parse(&toml, "taut_sheet", "taut-sheet").expect("taut sheet")
}

/// The deepest triangle's depth inside the first collider's true surface
/// (negative: its gap), and of the triangles reaching inside it, the largest
/// edge length over the same edge at the starting spacing (the length the
/// radius offset is computed for; 0 if none reaches inside).
fn deepest_face(sim: &mut Simulation) -> (f64, f64) {
    let c = sim.colliders()[0].clone();
    let centre = tela::DVec3::from_array(c.pose().translation);
    let pos: Vec<tela::DVec3> =
        sim.positions().unwrap().into_iter().map(|p| tela::DVec3::from_array(p) - centre).collect();
    let f = sim.fabric();
    let grid = |p: usize, q: usize| {
        let (di, dj) = ((p % f.nx).abs_diff(q % f.nx) as f64, (p / f.nx).abs_diff(q / f.nx) as f64);
        (di * f.dx).hypot(dj * f.dy)
    };
    let depths: Vec<([usize; 3], f64)> =
        f.triangles().map(|t| (t, c.shape.triangle_depth(pos[t[0]], pos[t[1]], pos[t[2]]))).collect();
    let deepest = depths.iter().map(|d| d.1).fold(f64::NEG_INFINITY, f64::max);
    let stretch = depths
        .iter()
        .filter(|d| d.1 > 0.0)
        .flat_map(|(t, _)| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .map(|(p, q)| (pos[p] - pos[q]).length() / grid(p, q))
        .fold(0.0, f64::max);
    (deepest, stretch)
}

/// Drape with stretched cells: the radius offset assumes cells at the
/// starting spacing, so where the sphere stretches them further the faces
/// between points dip into it; face contact keeps them out (offset off: faces
/// alone), with no point inside and the sheet in contact with the sphere.
pub fn drape_with_stretched_cells(make: Make) {
    let (mut alone, ms_alone) = run(make, &taut_sheet(false, true), 40);
    let (mut faces, ms_faces) = run(make, &taut_sheet(true, false), 40);
    let worst = |ms: &[FrameMetrics], f: fn(&FrameMetrics) -> f64| ms.iter().map(f).fold(0.0, f64::max);
    let (alone_face, alone_point) =
        (worst(&ms_alone, |m| m.max_face_depth_m), worst(&ms_alone, |m| m.max_point_depth_m));
    let (faces_face, faces_point) =
        (worst(&ms_faces, |m| m.max_face_depth_m), worst(&ms_faces, |m| m.max_point_depth_m));
    let (_, stretch) = deepest_face(&mut alone);
    // Faces touch the sphere between the points (the points stand off it by the cells' sag).
    let (faces_end, _) = deepest_face(&mut faces);
    let offset = alone.colliders()[0].contact.offset;
    println!(
        "taut sheet, 40 frames: radius offset alone ({offset:.3e} m): max face depth {alone_face:.3e} m, max point \
         depth {alone_point:.3e} m, dipping cells' edges up to {stretch:.3} x the spacing; faces (offset off): max \
         face depth {faces_face:.3e} m, max point depth {faces_point:.3e} m, face gap at the end {:.3e} m",
        -faces_end
    );
    // The offset run must fail the face bound by far, for the reason the offset
    // does not cover: its dipping cells are wider than the spacing.
    assert!(alone_face > 100.0 * FACE_TOL_M, "the offset alone keeps faces within {alone_face} m");
    assert_eq!(alone_point, 0.0, "the offset alone keeps the points out");
    assert!(stretch > 1.0, "the dipping cells are stretched beyond the spacing: {stretch}");
    for m in &ms_faces {
        assert!(m.max_face_depth_m <= FACE_TOL_M, "frame {}: face depth {}", m.frame, m.max_face_depth_m);
        assert_eq!(m.max_point_depth_m, 0.0, "frame {}", m.frame);
    }
    assert!(-faces_end < FACE_TOL_M, "the sheet ends {} m from the sphere: it must rest on it", -faces_end);
}
