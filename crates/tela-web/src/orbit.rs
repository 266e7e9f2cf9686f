//! The page's camera and mouse: an orbit camera, the cursor's ray, and which
//! collider that ray meets (exact geometry: tela's own signed distances).

use glam::{DVec3, Vec2, Vec3, Vec4Swizzles};
use tela::{Collider, ShapeKind};
use tela_render::Camera;

/// Orbit camera: a target, a distance and two angles (the viewer's controls).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orbit {
    /// The point looked at, in m.
    pub target: Vec3,
    /// From the target to the eye, in m.
    pub distance: f32,
    /// Around +y from +z towards +x, radians.
    pub azimuth: f32,
    /// Above the horizon, radians, within +-[`MAX_ELEVATION`].
    pub elevation: f32,
}

/// The camera never looks straight down or up (the up vector would be undefined).
pub const MAX_ELEVATION: f32 = 89.0 * std::f32::consts::PI / 180.0;

/// Radians per pixel of an orbiting drag.
const RADIANS_PER_PIXEL: f32 = 0.008;

impl Orbit {
    /// The orbit that sees what `c` sees.
    pub fn from_camera(c: &Camera) -> Self {
        let d = c.eye - c.target;
        let distance = d.length().max(1e-3);
        // Straight above or below: keep +z at the bottom of the picture, as the named views do.
        let azimuth = if d.x.abs() < 1e-6 && d.z.abs() < 1e-6 { 0.0 } else { d.x.atan2(d.z) };
        let elevation = (d.y / distance).clamp(-1.0, 1.0).asin().clamp(-MAX_ELEVATION, MAX_ELEVATION);
        Orbit { target: c.target, distance, azimuth, elevation }
    }

    /// The camera at this orbit (near and far planes scaled with the distance).
    pub fn camera(&self) -> Camera {
        let (sa, ca) = self.azimuth.sin_cos();
        let (se, ce) = self.elevation.sin_cos();
        let eye = self.target + self.distance * Vec3::new(sa * ce, se, ca * ce);
        Camera { near: self.distance * 0.02, far: self.distance * 40.0, ..Camera::look_at(eye, self.target) }
    }

    /// Turns by a drag of `(dx, dy)` pixels.
    pub fn rotate(&mut self, dx: f32, dy: f32) {
        self.azimuth -= dx * RADIANS_PER_PIXEL;
        self.elevation = (self.elevation + dy * RADIANS_PER_PIXEL).clamp(-MAX_ELEVATION, MAX_ELEVATION);
    }

    /// Moves closer (`steps > 0`) or away, 10% a step.
    pub fn zoom(&mut self, steps: f32) {
        self.distance = (self.distance * 0.9f32.powf(steps)).clamp(0.05, 1e4);
    }
}

/// The ray through pixel `cursor` of a `size` picture seen by `camera`: (origin on the near plane, direction).
pub fn cursor_ray(camera: &Camera, cursor: Vec2, size: (u32, u32)) -> (Vec3, Vec3) {
    let (w, h) = (size.0.max(1) as f32, size.1.max(1) as f32);
    let ndc = Vec2::new(2.0 * cursor.x / w - 1.0, 1.0 - 2.0 * cursor.y / h);
    let inv = camera.view_proj(w / h).inverse();
    let near = inv * ndc.extend(0.0).extend(1.0);
    let far = inv * ndc.extend(1.0).extend(1.0);
    let (a, b) = (near.xyz() / near.w, far.xyz() / far.w);
    (a, (b - a).normalize())
}

/// Where the ray meets the plane through `point` with `normal`, if ahead of it.
pub fn ray_on_plane(ray: (Vec3, Vec3), point: Vec3, normal: Vec3) -> Option<Vec3> {
    let (a, d) = ray;
    let den = d.dot(normal);
    if den.abs() < 1e-9 {
        return None;
    }
    let t = (point - a).dot(normal) / den;
    (t > 0.0).then(|| a + t * d)
}

/// The first collider the ray meets (planes excluded: they cannot be dragged),
/// found by sphere tracing each collider's signed distance; with the distance along the ray.
pub fn pick_collider(colliders: &[Collider], ray: (Vec3, Vec3), max_distance: f64) -> Option<(usize, f64)> {
    let (o, d) = (ray.0.as_dvec3(), ray.1.as_dvec3());
    colliders
        .iter()
        .enumerate()
        .filter(|(_, c)| c.kind != ShapeKind::Plane)
        .filter_map(|(k, c)| trace(c, o, d, max_distance).map(|t| (k, t)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
}

/// Distance along the ray to `c`'s surface, if it is met within `max_distance`.
fn trace(c: &Collider, o: DVec3, d: DVec3, max_distance: f64) -> Option<f64> {
    let pose = c.pose();
    let mut t = 0.0;
    for _ in 0..256 {
        let s = c.shape.sdf(pose.inverse_apply(o + t * d));
        if s < 1e-5 * (1.0 + t) {
            return Some(t);
        }
        t += s;
        if t > max_distance {
            return None;
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper_colliders() -> Vec<Collider> {
        let scene = tela::Scene::load("paper-static").expect("preset");
        let fabric = tela::Fabric::from_scene(&scene);
        tela::scene_colliders(&scene, fabric.structural_rest_m())
    }

    #[test]
    fn orbit_round_trips_a_camera() {
        let c = Camera::look_at(Vec3::new(1.0, 2.0, 3.0), Vec3::new(0.0, 0.5, 0.0));
        let back = Orbit::from_camera(&c).camera();
        assert!((back.eye - c.eye).length() < 1e-5, "{:?} vs {:?}", back.eye, c.eye);
        assert_eq!(back.target, c.target);
    }

    #[test]
    fn elevation_stays_below_the_pole() {
        let mut o = Orbit { target: Vec3::ZERO, distance: 2.0, azimuth: 0.0, elevation: 0.0 };
        o.rotate(0.0, 1e6);
        assert_eq!(o.elevation, MAX_ELEVATION);
        o.zoom(1.0);
        assert!((o.distance - 1.8).abs() < 1e-6);
    }

    #[test]
    fn the_ray_through_the_sphere_s_picture_picks_it_at_its_surface() {
        let colliders = paper_colliders();
        let c = &colliders[0];
        let center = c.pose().t().as_vec3();
        let tela::Shape::Sphere { radius } = c.shape else { panic!("paper's collider is a sphere") };
        let camera = Camera::look_at(center + Vec3::new(0.0, 0.0, 3.0), center);
        let size = (640, 360);
        let (px, py) = camera.project(center, size.0, size.1).expect("centre in view");
        let ray = cursor_ray(&camera, Vec2::new(px, py), size);
        let (k, t) = pick_collider(&colliders, ray, 100.0).expect("the sphere is hit");
        assert_eq!(k, 0);
        let hit = ray.0.as_dvec3() + t * ray.1.as_dvec3();
        let from_eye = (ray.0 - center).length() as f64;
        assert!((hit - center.as_dvec3()).length() - radius < 1e-4, "hit at {hit:?}");
        assert!((t - (from_eye - radius)).abs() < 1e-4, "t = {t}, expected {}", from_eye - radius);
        // A pixel at the picture's corner passes beside the sphere.
        assert_eq!(pick_collider(&colliders, cursor_ray(&camera, Vec2::new(1.0, 1.0), size), 100.0), None);
    }

    #[test]
    fn the_cursor_ray_meets_a_plane_where_the_camera_projects_the_point() {
        let camera = Camera::look_at(Vec3::new(0.5, 1.5, 2.0), Vec3::ZERO);
        let p = Vec3::new(0.2, 0.0, -0.1);
        let (px, py) = camera.project(p, 800, 600).expect("in view");
        let hit = ray_on_plane(cursor_ray(&camera, Vec2::new(px, py), (800, 600)), Vec3::ZERO, Vec3::Y).expect("hit");
        assert!((hit - p).length() < 1e-4, "{hit:?} vs {p:?}");
    }
}
