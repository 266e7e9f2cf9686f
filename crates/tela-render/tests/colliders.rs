//! Every collider in the picture: the new presets drawn headless on the CPU
//! solver (small pictures, few frames), each kind of collider in its own
//! colour where it stands, the floor a plane collider makes instead of the
//! ground; and boxes drawn turned and rounded as their shape says.

mod common;

use common::*;
use glam::{Mat3, Quat, Vec3};
use image::RgbaImage;
use tela_render::{scene_bounds, Camera, ColliderShape, RenderOptions, Renderer, Snapshot, View};

const W: u32 = 192;
const H: u32 = 108;

/// `preset` at `frame` on the CPU solver, seen from `view`, with the camera
/// `render_frames` framed it with and the colliders where they stood.
fn picture(preset: &str, frame: u64, view: View) -> (RgbaImage, Camera, Vec<ColliderShape>) {
    let scene = tela::Scene::load(preset).unwrap_or_else(|e| panic!("{preset}: {e}"));
    let mut sim = tela::Simulation::cpu(&scene, tela::Precision::F32);
    let mut r = Renderer::headless(W, H).unwrap_or_else(|e| panic!("{e}"));
    let img = r.render_frames(&mut sim, &[frame], &[view]).unwrap().remove(0).image;
    let cam = Camera::framing(view, &scene_bounds(sim.fabric(), sim.colliders()), W as f32 / H as f32);
    if std::env::var_os("TELA_KEEP_PICTURES").is_some() {
        img.save(std::env::temp_dir().join(format!("tela-{preset}-{frame}.png"))).unwrap();
    }
    (img, cam, ColliderShape::all(sim.colliders()))
}

/// Share of the picture that is lit grey ground (the background is darker).
fn ground_share(img: &RgbaImage) -> f64 {
    let n = img.pixels().filter(|p| classify(p) == Class::Other && p[0].max(p[1]).max(p[2]) > 80).count();
    n as f64 / (img.width() * img.height()) as f64
}

/// Asserts that `class` covers more than `min` of the picture, centred within
/// `tol` (in picture sizes) of where `camera` sees `at`, if given.
fn assert_shows(img: &RgbaImage, what: &str, class: Class, min: f64, at: Option<(Vec3, &Camera, f64)>) {
    let (share, (cx, cy)) = coverage(img, class);
    assert!(share > min, "{what} covers {:.2}% of the picture, expected over {:.2}%", 100.0 * share, 100.0 * min);
    if let Some((p, cam, tol)) = at {
        let (px, py) = cam.project(p, W, H).expect("in front of the camera");
        let (ex, ey) = (px as f64 / W as f64, py as f64 / H as f64);
        assert!(
            (cx - ex).abs() < tol && (cy - ey).abs() < tol,
            "{what} is centred at {cx:.2}, {cy:.2} of the picture; the camera sees it at {ex:.2}, {ey:.2}"
        );
    }
}

#[test]
fn drape_table_shows_the_box_on_the_plane_floor() {
    let (img, cam, colliders) = picture("drape-table", 5, View::Front);
    let ColliderShape::Box { center, .. } = colliders[0] else { panic!("drape-table's first collider is the table") };
    assert_shows(&img, "the table", Class::Box, 0.05, Some((Vec3::from(center), &cam, 0.08)));
    assert_shows(&img, "the floor", Class::Plane, 0.2, None);
    assert_shows(&img, "the cloth", Class::Front, 0.03, None);
    let g = ground_share(&img);
    assert!(g < 0.01, "with a plane collider the plane is the floor, yet {:.1}% is grey ground", 100.0 * g);
}

#[test]
fn capsule_arm_shows_the_capsule_over_the_ground() {
    let (img, cam, colliders) = picture("capsule-arm", 5, View::Front);
    let ColliderShape::Capsule { a, b, .. } = colliders[0] else { panic!("capsule-arm's collider is the arm") };
    let mid = 0.5 * (Vec3::from(a) + Vec3::from(b));
    assert_shows(&img, "the arm", Class::Capsule, 0.01, Some((mid, &cam, 0.08)));
    // Seen nearly edge on from the front, 15 degrees above.
    assert_shows(&img, "the cloth", Class::Front, 0.01, None);
    let g = ground_share(&img);
    assert!(g > 0.2, "without a plane collider the ground stays, but it covers {:.1}%", 100.0 * g);
    let (plane, _) = coverage(&img, Class::Plane);
    assert!(plane < 0.005, "no plane collider, yet {:.2}% is the plane's colour", 100.0 * plane);
}

#[test]
fn slope_shows_the_cloth_lying_on_the_plane_floor() {
    let (img, cam, _) = picture("slope", 0, View::Default);
    assert_shows(&img, "the floor", Class::Plane, 0.3, None);
    assert_shows(&img, "the cloth", Class::Front, 0.05, None);
    assert!(ground_share(&img) < 0.01, "the plane is the floor: no grey ground");
    // The cloth lies exactly on the plane: it is drawn over it everywhere, not fighting it for depth.
    let scene = tela::Scene::load("slope").unwrap();
    let fabric = tela::Fabric::from_scene(&scene);
    let (nx, ny) = (fabric.nx, fabric.ny);
    let mut on_cloth = 0;
    let mut inner = 0;
    for j in 1..ny - 1 {
        for i in 1..nx - 1 {
            let p = fabric.rest_positions[j * nx + i];
            let (x, y) = cam.project(Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32), W, H).unwrap();
            inner += 1;
            on_cloth += usize::from(classify(img.get_pixel(x as u32, y as u32)) == Class::Front);
        }
    }
    assert_eq!(
        on_cloth,
        inner,
        "the floor shows through the cloth lying on it at {} of {inner} points",
        inner - on_cloth
    );
}

#[test]
fn sphere_field_shows_the_spheres_under_the_cloth() {
    let (img, cam, colliders) = picture("sphere-field", 5, View::Front);
    assert_eq!(colliders.iter().filter(|c| matches!(c, ColliderShape::Sphere { .. })).count(), 64);
    assert_shows(&img, "the spheres", Class::Sphere, 0.02, None);
    assert_shows(&img, "the cloth", Class::Front, 0.05, None);
    // The field is symmetric about x = 0: so are its spheres in the picture.
    let (_, (sx, _)) = coverage(&img, Class::Sphere);
    let (ex, _) = cam.project(Vec3::new(0.0, 0.3, 0.0), W, H).unwrap();
    assert!((sx - ex as f64 / W as f64).abs() < 0.03, "spheres centred at x = {sx:.2}");
    assert!(ground_share(&img) > 0.2, "without a plane collider the ground stays");
}

/// A box alone in front of a camera looking along -z, the cloth out of sight.
fn box_picture(rotation_z_deg: f32, rounding: f32) -> (RgbaImage, Camera) {
    let mut snap = flat_cloth(2, 0.0);
    for p in &mut snap.positions {
        p[0] += 100.0;
    }
    let rotation = Quat::from_rotation_z(rotation_z_deg.to_radians()).to_array();
    snap.colliders = vec![ColliderShape::Box { center: [0.0; 3], rotation, half: HALF, rounding }];
    let mut r = Renderer::headless(256, 144).unwrap_or_else(|e| panic!("{e}"));
    r.set_options(RenderOptions { ground_y: Some(-10.0), ..RenderOptions::default() });
    let cam = Camera::look_at(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO);
    let img = r.render(&snap, &cam).unwrap();
    if std::env::var_os("TELA_KEEP_PICTURES").is_some() {
        img.save(std::env::temp_dir().join(format!("tela-box-{rotation_z_deg}-{rounding}.png"))).unwrap();
    }
    (img, cam)
}

const HALF: [f32; 3] = [1.0, 0.6, 0.2];

/// Whether the pixel where the camera sees the box's front face at `local`
/// (x, y in the box's frame) shows the box.
fn shows_box(img: &RgbaImage, cam: &Camera, rotation_z_deg: f32, local: [f32; 2]) -> bool {
    let m = Mat3::from_rotation_z(rotation_z_deg.to_radians());
    let p = m * Vec3::new(local[0], local[1], HALF[2]);
    let (x, y) = cam.project(p, img.width(), img.height()).unwrap();
    classify(img.get_pixel(x as u32, y as u32)) == Class::Box
}

#[test]
fn boxes_are_drawn_turned_and_rounded_as_their_shape_says() {
    let (hx, hy, r) = (HALF[0], HALF[1], 0.3);
    let inside = [[0.0, 0.0], [hx - 0.08, 0.0], [0.0, hy - 0.08], [0.85, 0.45], [-0.85, -0.45]];
    let outside = [[hx + 0.08, 0.0], [0.0, -hy - 0.08]];
    // Inside the sharp corner, outside the rounding (1.27 r from the rounding's centre).
    let corner = [hx - 0.1 * r, hy - 0.1 * r];
    for angle in [0.0, 30.0] {
        let (rounded, cam) = box_picture(angle, r);
        let (sharp, _) = box_picture(angle, 0.0);
        for p in inside {
            assert!(shows_box(&rounded, &cam, angle, p), "turned {angle} deg: {p:?} should show the box");
        }
        for p in outside {
            assert!(!shows_box(&rounded, &cam, angle, p), "turned {angle} deg: {p:?} should not show the box");
        }
        assert!(!shows_box(&rounded, &cam, angle, corner), "turned {angle} deg: the rounded corner is drawn sharp");
        assert!(shows_box(&sharp, &cam, angle, corner), "turned {angle} deg: the sharp corner is drawn rounded");
    }
    // Turned: where the box is not, had it not been turned.
    let (turned, cam) = box_picture(30.0, r);
    let m = Mat3::from_rotation_z(-30f32.to_radians());
    let unturned_inside = m * Vec3::new(0.95, -0.5, 0.0);
    assert!(!shows_box(&turned, &cam, 30.0, [unturned_inside.x, unturned_inside.y]), "the box is drawn unturned");
}

#[test]
fn snapshots_hold_every_collider_where_it_stands() {
    let scene = tela::Scene::load("drape-table").unwrap();
    let mut sim = tela::Simulation::cpu(&scene, tela::Precision::F32);
    sim.set_collider_position(0, [0.2, 0.3, -0.1]);
    let snap = Snapshot::from_simulation(&mut sim).unwrap();
    let kinds: Vec<&str> = snap.colliders.iter().map(ColliderShape::kind).collect();
    assert_eq!(kinds, ["box", "plane"]);
    let ColliderShape::Box { center, half, rounding, .. } = snap.colliders[0] else { unreachable!() };
    assert_eq!((center, half, rounding), ([0.2, 0.3, -0.1], [0.5, 0.3, 0.3], 0.05));
}
