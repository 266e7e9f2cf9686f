//! Headless pictures on the adapter at hand (lavapipe in CI: `apt-get install
//! mesa-vulkan-drivers`). Without an adapter these tests fail, with the fix in the message.

mod common;

use common::*;
use std::sync::{Arc, Mutex};

use tela_render::{scene_bounds, Camera, ClothSource, PositionLayout, RenderOptions, Renderer, Snapshot, View};
use wgpu::util::DeviceExt;

const W: u32 = 256;
const H: u32 = 144;

fn renderer() -> Renderer {
    Renderer::headless(W, H).unwrap_or_else(|e| panic!("{e}"))
}

fn paper_camera(view: View) -> Camera {
    let scene = quick_paper_static();
    let fabric = tela::Fabric::from_scene(&scene);
    let colliders = tela::scene_colliders(&scene, fabric.structural_rest_m());
    Camera::framing(view, &scene_bounds(&fabric, &colliders), W as f32 / H as f32)
}

/// Share of the picture that paper-static's 1 m x 1 m cloth would cover seen
/// face-on at the camera's target distance: what the draped cloth, seen at any
/// angle, cannot much exceed (perspective and stretching allow a little more).
fn face_on_share(cam: &Camera) -> f64 {
    let px_per_m = (H as f32 / 2.0) / (cam.fov_y_deg.to_radians() / 2.0).tan() / (cam.eye - cam.target).length();
    (px_per_m * px_per_m) as f64 / (W * H) as f64
}

#[test]
fn flat_cloth_is_front_coloured_from_above_and_back_coloured_from_below() {
    let mut r = renderer();
    let snap = flat_cloth(16, 1.0);
    let bounds = snap.bounds();
    let top = r.render(&snap, &Camera::framing(View::Top, &bounds, r.aspect())).unwrap();
    let below = r.render(&snap, &Camera::framing(View::Below, &bounds, r.aspect())).unwrap();
    let (front_top, (cx, cy)) = coverage(&top, Class::Front);
    let (back_top, _) = coverage(&top, Class::Back);
    let (front_below, _) = coverage(&below, Class::Front);
    let (back_below, (bx, by)) = coverage(&below, Class::Back);
    assert!(front_top > 0.15, "from above only {:.1}% of the picture is the front colour", 100.0 * front_top);
    assert!(back_top < 0.002, "from above {:.2}% is the back colour", 100.0 * back_top);
    assert!(back_below > 0.15, "from below only {:.1}% is the back colour", 100.0 * back_below);
    assert!(front_below < 0.002, "from below {:.2}% is the front colour", 100.0 * front_below);
    // The camera points at the cloth: it sits in the middle of the picture.
    for (x, y) in [(cx, cy), (bx, by)] {
        assert!((x - 0.5).abs() < 0.05 && (y - 0.5).abs() < 0.05, "cloth centred at {x:.2}, {y:.2}");
    }
}

#[test]
fn smooth_normals_follow_the_surface() {
    let mut r = renderer();
    // A cloth bent into a ridge y = 0.2 cos(3x): normals tilt with the slope.
    let mut snap = flat_cloth(24, 1.0);
    for p in &mut snap.positions {
        p[1] = 1.0 + 0.2 * (3.0 * p[0]).cos();
    }
    let verts = r.cloth_vertices(&snap).unwrap();
    assert_eq!(verts.len(), 24 * 24);
    for (k, v) in verts.iter().enumerate() {
        let (i, j) = (k % 24, k / 24);
        assert_eq!(v.position, snap.positions[k]);
        assert!((v.u - i as f32 / 23.0).abs() < 1e-6 && (v.v - j as f32 / 23.0).abs() < 1e-6);
        let x = v.position[0];
        // Analytic normal of y = 0.2 cos(3x): (0.6 sin(3x), 1, 0), normalised.
        let (nx, ny) = (0.6 * (3.0 * x).sin(), 1.0f32);
        let l = (nx * nx + ny * ny).sqrt();
        let dot = (v.normal[0] * nx + v.normal[1] * ny) / l;
        let len = (v.normal.iter().map(|c| c * c).sum::<f32>()).sqrt();
        assert!((len - 1.0).abs() < 1e-4, "normal {k} has length {len}");
        // Edge points see one side of the slope only: a few degrees off there.
        let tol = if i == 0 || i == 23 { 0.99 } else { 0.999 };
        assert!(dot > tol, "normal at {i},{j} is {:?}, the surface's is ({:.3}, {:.3}, 0)", v.normal, nx / l, ny / l);
    }
}

#[test]
fn paper_static_start_shows_the_cloth_above_a_visible_sphere() {
    let mut r = renderer();
    let mut solver = tela::Simulation::cpu(&quick_paper_static(), tela::Precision::F64);
    let snap = Snapshot::from_simulation(&mut solver).unwrap();
    let img = r.render(&snap, &paper_camera(View::Side)).unwrap();
    let (sphere, (sx, sy)) = coverage(&img, Class::Sphere);
    let (front, (_, fy)) = coverage(&img, Class::Front);
    assert!(sphere > 0.04, "the sphere covers {:.1}% of the side view", 100.0 * sphere);
    assert!((sx - 0.5).abs() < 0.05, "sphere centred at x = {sx:.2}");
    // Seen from the side, the flat cloth at y = 1 is a band above the sphere (y = 0.5).
    assert!(front > 0.005, "the cloth covers {:.2}% of the side view", 100.0 * front);
    assert!(fy < sy, "cloth at picture height {fy:.2} is not above the sphere at {sy:.2}");
}

#[test]
fn draped_cloth_covers_the_view_and_shows_its_back_face_from_below() {
    let mut r = renderer();
    let snap = paper_static_at_150();
    let default = r.render(snap, &paper_camera(View::Default)).unwrap();
    let below = r.render(snap, &paper_camera(View::Below)).unwrap();
    // Plausible area: between a quarter of the cloth's face-on size (seen
    // obliquely, partly hidden) and a little over it.
    let face_on = face_on_share(&paper_camera(View::Default));
    let (front, (fx, fy)) = coverage(&default, Class::Front);
    let (back, _) = coverage(&default, Class::Back);
    let (sphere, _) = coverage(&default, Class::Sphere);
    let cloth = front + back;
    eprintln!(
        "default view: cloth {:.1}% (front {:.1}%), face-on {:.1}%, sphere {:.2}%",
        100.0 * cloth,
        100.0 * front,
        100.0 * face_on,
        100.0 * sphere
    );
    assert!(
        cloth > 0.25 * face_on && cloth < 1.3 * face_on,
        "the draped cloth covers {:.1}% of the default view; face-on it would {:.1}%",
        100.0 * cloth,
        100.0 * face_on
    );
    assert!(
        front > 0.8 * cloth,
        "seen from above, {:.1}% of the cloth is front, {:.1}% back",
        100.0 * front,
        100.0 * back
    );
    assert!((fx - 0.5).abs() < 0.15 && (fy - 0.5).abs() < 0.25, "cloth centred at {fx:.2}, {fy:.2}");
    // Mostly hidden under the cloth from above: its lower rim shows.
    assert!(sphere > 0.002, "the sphere under the cloth shows on {:.2}% of the default view", 100.0 * sphere);
    let (back, _) = coverage(&below, Class::Back);
    let (sphere_below, _) = coverage(&below, Class::Sphere);
    eprintln!("below: back {:.1}%, sphere {:.1}%", 100.0 * back, 100.0 * sphere_below);
    assert!(back > 0.08, "from below the back face covers {:.1}%", 100.0 * back);
    assert!(sphere_below > 0.04, "from below the sphere covers {:.1}%", 100.0 * sphere_below);
}

#[test]
fn paper_static_frame_150_matches_reference() {
    let mut r = renderer();
    let img = r.render(paper_static_at_150(), &paper_camera(View::Default)).unwrap();
    check_reference("paper_static_frame_150_default", &img, 1.5, 0.01);
}

#[test]
fn position_buffer_on_the_device_draws_like_uploaded_positions() {
    let mut r = renderer();
    let snap = paper_static_at_150();
    let cam = paper_camera(View::Default);
    let uploaded = r.render(snap, &cam).unwrap();
    // A GPU solver's layout: vec4 per point, xyz + inverse mass in w.
    let vec4: Vec<f32> = snap.positions.iter().flat_map(|p| [p[0], p[1], p[2], 2.0]).collect();
    let buffer = r.gpu().device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("solver positions"),
        contents: bytemuck::cast_slice(&vec4),
        usage: wgpu::BufferUsages::STORAGE,
    });
    let in_place = r
        .render_source(
            &snap.mesh,
            ClothSource::Buffer { buffer: &buffer, layout: PositionLayout::VEC4 },
            &snap.colliders,
            &cam,
        )
        .unwrap();
    assert!(uploaded == in_place, "drawing from a device buffer differs from drawing uploaded positions");
    // A buffer too small for the grid is an error, not a GPU fault.
    let small = r.gpu().device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: 64,
        usage: wgpu::BufferUsages::STORAGE,
        mapped_at_creation: false,
    });
    let e = r
        .render_source(&snap.mesh, ClothSource::Buffer { buffer: &small, layout: PositionLayout::VEC4 }, &[], &cam)
        .unwrap_err();
    assert!(e.to_string().contains("cannot hold"), "{e}");
}

#[test]
fn checker_shows_on_the_cloth_and_can_be_switched_off() {
    let snap = flat_cloth(16, 1.0);
    let cam = Camera::framing(View::Top, &snap.bounds(), W as f32 / H as f32);
    let mut r = renderer();
    // Four squares a side: wide squares, so few pixels sit on their anti-aliased edges.
    r.set_options(RenderOptions { checker_cells: 4, ..RenderOptions::default() });
    let checked = r.render(&snap, &cam).unwrap();
    r.set_options(RenderOptions { checker_cells: 0, ..RenderOptions::default() });
    let plain = r.render(&snap, &cam).unwrap();
    // Pixel by pixel, in linear light: the checker darkens half the cloth by
    // `checker_darkening` (0.3, so to 0.7) and leaves the other half as it is.
    let lin = |c: u8| tela_render::srgb_to_linear(c);
    let (mut dark, mut light, mut cloth) = (0, 0, 0);
    for (c, p) in checked.pixels().zip(plain.pixels()) {
        if classify(p) != Class::Front {
            continue;
        }
        cloth += 1;
        let ratio = lin(c[1]) / lin(p[1]).max(1e-6);
        if (0.65..0.75).contains(&ratio) {
            dark += 1;
        } else if (0.97..1.03).contains(&ratio) {
            light += 1;
        }
    }
    let (d, l) = (dark as f64 / cloth as f64, light as f64 / cloth as f64);
    assert!(cloth > 2000, "only {cloth} cloth pixels");
    eprintln!("dark squares {:.1}%, light {:.1}% of {cloth} cloth pixels", 100.0 * d, 100.0 * l);
    assert!(
        (0.8..1.25).contains(&(d / l)),
        "dark squares {:.1}%, light {:.1}% of the cloth: not half and half",
        100.0 * d,
        100.0 * l
    );
    assert!(
        d + l > 0.85,
        "{:.1}% of the cloth is neither dark nor light (only square edges should be)",
        100.0 * (1.0 - d - l)
    );
}

/// Counts the frames a backend steps and its resets.
struct Counting {
    inner: Box<dyn tela::Backend>,
    counts: Arc<Mutex<(u64, u64)>>,
}

impl tela::Backend for Counting {
    fn info(&self) -> tela::BackendInfo {
        self.inner.info()
    }
    fn step_frame(&mut self, colliders: &[tela::ColliderFrame]) -> Result<(), tela::SolverError> {
        self.counts.lock().unwrap().0 += 1;
        self.inner.step_frame(colliders)
    }
    fn reset(&mut self) -> Result<(), tela::SolverError> {
        self.counts.lock().unwrap().1 += 1;
        self.inner.reset()
    }
    fn read_points(&mut self) -> Result<tela::PointState, tela::SolverError> {
        self.inner.read_points()
    }
    fn write_points(&mut self, s: &tela::PointState) -> Result<(), tela::SolverError> {
        self.inner.write_points(s)
    }
    fn positions(&mut self) -> Result<Vec<[f64; 3]>, tela::SolverError> {
        self.inner.positions()
    }
    fn velocities(&mut self) -> Result<Vec<[f64; 3]>, tela::SolverError> {
        self.inner.velocities()
    }
    fn metrics(&mut self, c: &[tela::ColliderAt]) -> Result<tela::FrameMetrics, tela::SolverError> {
        self.inner.metrics(c)
    }
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}

#[test]
fn render_frames_simulates_each_frame_once_in_order() {
    let mut scene = quick_paper_static();
    scene.cloth.nx = 8;
    scene.cloth.ny = 8;
    let counts = Arc::new(Mutex::new((0, 0)));
    let inner = tela::cpu_backend(&scene, tela::Precision::F64);
    let mut s = tela::Simulation::new(&scene, Box::new(Counting { inner, counts: counts.clone() }));
    let mut r = Renderer::headless(64, 48).unwrap_or_else(|e| panic!("{e}"));
    let pics = r.render_frames(&mut s, &[5, 2, 5, 0], &[View::Front, View::Back]).unwrap();
    let got: Vec<(u64, View)> = pics.iter().map(|p| (p.frame, p.view)).collect();
    assert_eq!(
        got,
        [(0, View::Front), (0, View::Back), (2, View::Front), (2, View::Back), (5, View::Front), (5, View::Back)]
    );
    assert_eq!(*counts.lock().unwrap(), (5, 0), "5 frames need 5 steps and no reset");
    assert!(pics.iter().all(|p| p.image.dimensions() == (64, 48)));
    // Asking for an earlier frame resets once, then steps up to it.
    let pics = r.render_frames(&mut s, &[1, 3], &[View::Side]).unwrap();
    assert_eq!(pics.len(), 2);
    assert_eq!(*counts.lock().unwrap(), (8, 1));
}
