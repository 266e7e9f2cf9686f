//! Face-aware contact (`faces = true`, docs/physics.md §9) on the GPU backend:
//! triangles kept out of a sphere where the points alone let them dip, and a
//! thin rod that crosses a whole cell in one step carrying the face ahead of
//! it where the points alone let it pass.

mod common;

use common::*;
use tela::{Backend, ColliderAt, ColliderFrame, ContactModel, DVec3, Pose, Response, Scene, Shape, ShapeKind};
use tela_gpu::KernelPath;

/// The paper's static sphere with the radius offset off, the cloth starting
/// 0.2 mm above the true surface: rest-length cells dip their faces inside
/// within a few frames (about l^2 / 4r = 8e-4 m).
fn paper_without_offset(faces: bool) -> Scene {
    let mut s = contact_scene("paper-static", 2e-4, 5e-5, 20);
    let o = tela::radius_offset(0.3, tela::Fabric::from_scene(&s).structural_rest_m());
    s.cloth.origin_m[1] -= o;
    s.collision.radius_offset = false;
    s.collision.faces = faces;
    s.validate().expect("valid");
    s
}

/// The deepest face (at the frames' ends, and during them: NaN where not
/// computed) and point over `frames` frames, checked every frame.
fn deepest(scene: &Scene, frames: u64) -> (f64, f64, f64) {
    let mut g = gpu(scene, KernelPath::Auto);
    let (mut face, mut swept, mut point) = (0.0_f64, 0.0_f64, 0.0_f64);
    for _ in 0..frames {
        g.step_frame().expect("frame");
        let m = g.metrics().expect("metrics");
        assert!(m.finite);
        face = face.max(m.max_face_depth_m);
        swept = if m.max_face_depth_swept_m.is_nan() { f64::NAN } else { swept.max(m.max_face_depth_swept_m) };
        point = point.max(m.max_point_depth_m);
    }
    (face, swept, point)
}

#[test]
fn faces_stay_out_of_the_sphere_where_points_alone_let_them_dip() {
    let frames = 10;
    let (face_points_only, swept, _) = deepest(&paper_without_offset(false), frames);
    assert!(swept.is_nan(), "without face contact the GPU does not compute the swept depth: NaN, got {swept}");
    assert!(
        face_points_only > 1e-4,
        "points alone should let faces dip (got {face_points_only:e} m): the test would prove nothing"
    );
    let (face, swept, point) = deepest(&paper_without_offset(true), frames);
    println!("face depth: points only {face_points_only:.3e} m, faces {face:.3e} m (swept {swept:.3e} m)");
    assert!(face <= 1e-6, "a face went {face:e} m inside with faces on");
    assert!(swept <= 1e-6, "a face went {swept:e} m inside during a step with faces on");
    assert_eq!(point, 0.0, "a point went inside with faces on");
}

/// A vertical curtain (8 x 8 points, 0.3 m, spacing 4.3 cm) pinned along its
/// top row, and a capsule of radius 1 cm with its axis vertical through the
/// middle of a cell column: the corners stay 2.1 cm from its axis.
fn curtain(faces: bool) -> (Scene, ColliderFrame) {
    let text = r#"
        [cloth]
        nx = 8
        ny = 8
        width_m = 0.3
        height_m = 0.3
        mass_kg = 0.05
        plane = "xy"
        origin_m = [-0.15, 0.3, 0.0]
        pins = [[0, 0], [1, 0], [2, 0], [3, 0], [4, 0], [5, 0], [6, 0], [7, 0]]
        [springs.structural]
        enabled = true
        k_n_per_m = 200.0
        c_ns_per_m = 0.02
        [springs.shear]
        enabled = true
        k_n_per_m = 50.0
        c_ns_per_m = 0.01
        [solver]
        dt_s = 1e-3
        substeps = 1
    "#;
    let scene = Scene::parse(text, "curtain", "curtain").expect("curtain scene");
    let spacing = 0.3 / 7.0;
    let x = -0.15 + 3.5 * spacing;
    let rod = ColliderFrame {
        kind: ShapeKind::Capsule,
        shape: Shape::Capsule { a: DVec3::new(0.0, -0.08, 0.0), b: DVec3::new(0.0, 0.08, 0.0), radius: 0.01 },
        contact: ContactModel { response: Response::Project, offset: 0.0, restitution: 0.0, friction: 0.0, faces },
        start: Pose { translation: [x, 0.15, -0.03], ..Default::default() },
        end: Pose { translation: [x, 0.15, 0.03], ..Default::default() },
    };
    (scene, rod)
}

/// Sweeps the rod through the curtain in one step (60 m/s, 6 cm: more than
/// a cell), then holds it there for `hold` frames; returns the points right
/// after the pass, the largest face depth seen at the frames' ends and
/// during them (swept: NaN where the GPU does not compute it), and the rod's end pose.
fn sweep(faces: bool, hold: usize) -> (Vec<[f64; 3]>, f64, f64, Pose) {
    let (scene, pass) = curtain(faces);
    let mut g = gpu_backend(&scene, KernelPath::Auto);
    let at = [ColliderAt { shape: pass.shape, pose: pass.end }];
    let held = ColliderFrame { start: pass.end, ..pass };
    g.step_frame(&[pass]).expect("pass");
    let after = g.positions().expect("positions");
    let m = g.metrics(&at).expect("metrics");
    let (mut face, mut swept) = (m.max_face_depth_m, m.max_face_depth_swept_m);
    for _ in 0..hold {
        g.step_frame(&[held]).expect("hold");
        let m = g.metrics(&at).expect("metrics");
        face = face.max(m.max_face_depth_m);
        swept = swept.max(m.max_face_depth_swept_m);
    }
    (after, face, swept, pass.end)
}

#[test]
fn a_thin_fast_rod_carries_the_faces_that_points_let_through() {
    let (before, _) = curtain(false);
    let rest: Vec<[f64; 3]> = tela::Fabric::from_scene(&before).rest_positions;
    let max_z = |p: &[[f64; 3]]| p.iter().map(|q| q[2]).fold(f64::NEG_INFINITY, f64::max);
    // Points only: the rod passes between the points; the curtain barely moves.
    let (through, _, swept, rod) = sweep(false, 0);
    assert!(swept.is_nan(), "without face contact the GPU does not compute the swept depth: NaN, got {swept}");
    let moved = max_distance(&through, &rest);
    assert!(moved < 1e-3, "points alone moved the curtain by {moved:e} m: the rod should pass through");
    assert!(max_z(&through) < rod.translation[2], "the curtain should stay behind the rod");
    // Faces: the crossed faces go ahead of the rod, the curtain drapes over it.
    let (pushed, face, swept, rod) = sweep(true, 5);
    let ahead = max_z(&pushed) - rod.translation[2];
    println!("faces: curtain {ahead:.4} m ahead of the rod's axis, face depth {face:.2e} m, swept {swept:.2e} m");
    assert!(ahead >= 0.01 - 1e-6, "the curtain should lie ahead of the rod (by its radius), it is {ahead} m");
    assert!(ahead < 0.3 / 7.0, "the curtain is {ahead} m ahead of the rod, more than a cell: carried, not thrown");
    assert!(face <= 1e-6, "a face went {face:e} m inside the rod");
    assert!(swept <= 1e-6, "a face went {swept:e} m inside the rod during a step");
    // Free points near the rod's axis (within a cell) are all on its far side.
    let x = rod.translation[0];
    for (p, r) in pushed.iter().zip(&rest) {
        if (r[0] - x).abs() < 0.3 / 7.0 && r[1] < 0.3 - 1e-9 && (r[1] - 0.15).abs() < 0.08 {
            assert!(p[2] > rod.translation[2], "a point near the rod stayed behind it: {p:?}");
        }
    }
}

#[test]
fn a_face_no_point_can_move_shows_in_the_swept_depth() {
    // Rows 0 and 1 pinned: the cell between them has no free vertex, so the
    // face pass leaves it; a sphere of radius 1 cm centred on that face
    // (its corners 3 cm away) reaches 1 cm through it at every step.
    let (mut scene, _) = curtain(true);
    scene.cloth.pins.extend((0..8).map(|i| [i, 1]));
    let spacing = 0.3 / 7.0;
    let centre = [-0.15 + 3.5 * spacing, 0.3 - 0.5 * spacing, 0.0];
    let sphere = ColliderFrame {
        kind: ShapeKind::Sphere,
        shape: Shape::Sphere { radius: 0.01 },
        contact: ContactModel {
            response: Response::Project,
            offset: 0.0,
            restitution: 0.0,
            friction: 0.0,
            faces: true,
        },
        start: Pose { translation: centre, ..Default::default() },
        end: Pose { translation: centre, ..Default::default() },
    };
    let mut g = gpu_backend(&scene, KernelPath::Auto);
    g.step_frame(&[sphere]).expect("frame");
    let m = g.metrics(&[ColliderAt { shape: sphere.shape, pose: sphere.end }]).expect("metrics");
    println!("pinned face: depth {:.6e} m, swept {:.6e} m", m.max_face_depth_m, m.max_face_depth_swept_m);
    assert!((m.max_face_depth_m - 0.01).abs() < 1e-6, "the face is 1 cm deep: {:e}", m.max_face_depth_m);
    assert!(
        (m.max_face_depth_swept_m - m.max_face_depth_m).abs() < 1e-6,
        "the swept depth {:e} m should see the face that stayed {:e} m deep",
        m.max_face_depth_swept_m,
        m.max_face_depth_m
    );
}
