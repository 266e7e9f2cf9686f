//! Colliders: a shape, its pose and motion, and how the cloth responds to it
//! (docs/physics.md §4-5). Backends see a collider through [`ColliderFrame`]:
//! its poses at the frame's start and end, from which every substep takes its
//! own pose.

use glam::{DQuat, DVec3, EulerRot};
use serde::{Deserialize, Serialize};

use crate::collide::radius_offset;
use crate::scene::{ColliderParams, Motion, Response, Scene, ShapeKind};
use crate::shapes::Shape;

/// A rigid placement: world point = `rotation * local + translation`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Where the local origin (the shape's reference point) is, in m.
    pub translation: [f64; 3],
    /// Unit quaternion `[x, y, z, w]`.
    pub rotation: [f64; 4],
}

impl Default for Pose {
    fn default() -> Self {
        Self { translation: [0.0; 3], rotation: [0.0, 0.0, 0.0, 1.0] }
    }
}

impl Pose {
    /// A pose from a translation and a unit quaternion.
    pub fn new(translation: DVec3, rotation: DQuat) -> Self {
        Self { translation: translation.to_array(), rotation: rotation.to_array() }
    }
    /// The translation as a vector.
    #[inline]
    pub fn t(&self) -> DVec3 {
        DVec3::from_array(self.translation)
    }
    /// The rotation as a quaternion.
    pub fn q(&self) -> DQuat {
        DQuat::from_array(self.rotation)
    }
    /// Local to world.
    #[inline]
    pub fn apply(&self, p: DVec3) -> DVec3 {
        self.rotate(p) + self.t()
    }
    /// World to local.
    #[inline]
    pub fn inverse_apply(&self, p: DVec3) -> DVec3 {
        let d = p - self.t();
        // Most colliders never turn: skip the quaternion arithmetic (exact either way).
        if self.is_unrotated() {
            d
        } else {
            self.q().inverse() * d
        }
    }
    /// Rotates a local direction into the world.
    #[inline]
    pub fn rotate(&self, v: DVec3) -> DVec3 {
        if self.is_unrotated() {
            v
        } else {
            self.q() * v
        }
    }
    /// The pose a fraction `f` of the way to `end`: translation linear (each
    /// component `a + (b - a) f`), rotation by slerp.
    pub fn lerp(&self, end: &Pose, f: f64) -> Pose {
        let translation = std::array::from_fn(|k| self.translation[k] + (end.translation[k] - self.translation[k]) * f);
        let rotation =
            if self.rotation == end.rotation { self.rotation } else { self.q().slerp(end.q(), f).to_array() };
        Pose { translation, rotation }
    }
    /// Whether the rotation is the identity (the paper's sphere path needs no transform).
    #[inline]
    pub fn is_unrotated(&self) -> bool {
        self.rotation == [0.0, 0.0, 0.0, 1.0]
    }
}

/// Euler XYZ angles in degrees (x applied first) as a quaternion.
pub fn euler_xyz_deg(deg: [f64; 3]) -> DQuat {
    let [x, y, z] = deg.map(f64::to_radians);
    DQuat::from_euler(EulerRot::ZYX, z, y, x)
}

/// What the cloth does on contact with one collider.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ContactModel {
    /// Which response the collider applies.
    pub response: Response,
    /// Radius offset `o` in m (0 when switched off, or for a plane).
    pub offset: f64,
    /// `e` in [0, 1].
    pub restitution: f64,
    /// `mu` >= 0.
    pub friction: f64,
    /// Face-aware contact after the point response (docs/physics.md §9).
    pub faces: bool,
}

/// A collider's motion state between frames (the paper's lerp carries one).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ColliderState {
    /// The pose at the start of the coming frame.
    pub pose: Pose,
    /// The lerp's current target (its reference point), if it moves by lerp.
    pub lerp_target: [f64; 3],
    /// The lerp's other end.
    pub lerp_other: [f64; 3],
    /// A translation added by the user (dragging) to keyframed or static motion.
    pub user_offset: [f64; 3],
}

/// One collider of a scene, with its motion.
#[derive(Debug, Clone, PartialEq)]
pub struct Collider {
    /// `collider[k]` or `sphere`, for reports.
    pub name: String,
    /// The shape's kind, as the scene names it.
    pub kind: ShapeKind,
    /// The shape in its own frame.
    pub shape: Shape,
    /// Response, radius offset, restitution and friction.
    pub contact: ContactModel,
    /// The pose as the scene defines it.
    pub base: Pose,
    motion: Motion,
    state: ColliderState,
    initial: ColliderState,
}

/// One collider as a backend steps it through a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColliderFrame {
    /// The shape's kind, as the scene names it.
    pub kind: ShapeKind,
    /// The shape in its own frame.
    pub shape: Shape,
    /// Response, radius offset, restitution and friction.
    pub contact: ContactModel,
    /// The pose at the frame's start.
    pub start: Pose,
    /// The pose at the frame's end.
    pub end: Pose,
}

impl ColliderFrame {
    /// The pose after substep `s` (1-based) of `substeps`; `s = 0` is the frame's start.
    pub fn pose_at(&self, s: u32, substeps: u32) -> Pose {
        self.start.lerp(&self.end, s as f64 / substeps as f64)
    }
}

/// Where a collider is for metrics: its shape and pose at the end of a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColliderAt {
    /// The shape in its own frame.
    pub shape: Shape,
    /// Where the shape stands.
    pub pose: Pose,
}

impl Collider {
    /// Builds collider `index` of the scene's resolved list (the legacy
    /// `[sphere]` comes first, named `sphere`).
    pub fn from_params(name: String, p: &ColliderParams, structural_rest_m: f64) -> Collider {
        let (shape, base) = shape_and_pose(p);
        let offset = if p.radius_offset.unwrap_or(true) { collider_offset(&shape, structural_rest_m) } else { 0.0 };
        let contact = ContactModel {
            response: p.response,
            offset,
            restitution: p.restitution,
            friction: p.friction,
            faces: p.faces,
        };
        let (lerp_target, lerp_other) = match &p.motion {
            Motion::Lerp { target_m, .. } => (*target_m, base.translation),
            _ => (base.translation, base.translation),
        };
        let state = ColliderState { pose: base, lerp_target, lerp_other, user_offset: [0.0; 3] };
        let mut c =
            Collider { name, kind: p.shape, shape, contact, base, motion: p.motion.clone(), state, initial: state };
        c.state.pose = c.pose_at_time(0.0);
        c.initial = c.state;
        c
    }

    /// The pose at the start of the coming frame.
    pub fn pose(&self) -> Pose {
        self.state.pose
    }

    /// The motion state (for [`crate::State`]).
    pub fn state(&self) -> ColliderState {
        self.state
    }

    /// Puts back a motion state read with [`Collider::state`].
    pub fn set_state(&mut self, s: ColliderState) {
        self.state = s;
    }

    /// Back to the scene's frame 0.
    pub fn reset(&mut self) {
        self.state = self.initial;
    }

    /// How the collider moves.
    pub fn motion(&self) -> &Motion {
        &self.motion
    }

    /// The pose at the end of the frame that ends at `time_end_s`.
    pub fn frame_end(&self, time_end_s: f64) -> Pose {
        match &self.motion {
            Motion::Static | Motion::Keyframes { .. } => self.pose_at_time(time_end_s),
            Motion::Lerp { factor, .. } => {
                let c = self.state.pose.translation;
                let t = self.state.lerp_target;
                Pose { translation: std::array::from_fn(|k| c[k] + (t[k] - c[k]) * factor), ..self.state.pose }
            }
        }
    }

    /// The frame's poses, for a backend.
    pub fn frame(&self, time_end_s: f64) -> ColliderFrame {
        ColliderFrame {
            kind: self.kind,
            shape: self.shape,
            contact: self.contact,
            start: self.state.pose,
            end: self.frame_end(time_end_s),
        }
    }

    /// Moves to the frame's end; the lerp swaps ends once close to its target.
    pub fn finish_frame(&mut self, time_end_s: f64) {
        self.state.pose = self.frame_end(time_end_s);
        if let Motion::Lerp { switch_within_m, .. } = &self.motion {
            let (c, t) = (self.state.pose.translation, self.state.lerp_target);
            let d2: f64 = (0..3).map(|k| (c[k] - t[k]).powi(2)).sum();
            if d2.sqrt() < *switch_within_m {
                std::mem::swap(&mut self.state.lerp_target, &mut self.state.lerp_other);
            }
        }
    }

    /// Places the collider's reference point (a user dragging it); its motion
    /// continues from there.
    pub fn set_position(&mut self, p: [f64; 3], time_s: f64) {
        match &self.motion {
            Motion::Lerp { .. } => self.state.pose.translation = p,
            _ => {
                let base = self.pose_at_time_without_user(time_s).translation;
                self.state.user_offset = std::array::from_fn(|k| p[k] - base[k]);
                self.state.pose.translation = p;
            }
        }
    }

    /// Switches the response (live, e.g. from the viewer).
    pub fn set_response(&mut self, r: Response) {
        self.contact.response = r;
    }

    /// The collider where metrics see it: at the start of the coming frame
    /// (the end of the frame just finished).
    pub fn at(&self) -> ColliderAt {
        ColliderAt { shape: self.shape, pose: self.state.pose }
    }

    fn pose_at_time(&self, t: f64) -> Pose {
        let mut p = self.pose_at_time_without_user(t);
        let u = self.state.user_offset;
        p.translation = std::array::from_fn(|k| p.translation[k] + u[k]);
        p
    }

    fn pose_at_time_without_user(&self, t: f64) -> Pose {
        match &self.motion {
            Motion::Keyframes { times_s, positions_m, rotations_deg, looping } => {
                let (i, f) = key_interval(times_s, t, *looping);
                let j = (i + 1).min(times_s.len() - 1);
                let tr = std::array::from_fn(|k| positions_m[i][k] + (positions_m[j][k] - positions_m[i][k]) * f);
                let translation = (self.base.t() + DVec3::from_array(tr)).to_array();
                let rotation = match rotations_deg {
                    Some(r) => {
                        let q = euler_xyz_deg(r[i]).slerp(euler_xyz_deg(r[j]), f);
                        (q * self.base.q()).normalize().to_array()
                    }
                    None => self.base.rotation,
                };
                Pose { translation, rotation }
            }
            // The scene's place (the user's offset is added by the caller) in the pose's current rotation.
            Motion::Static => Pose { translation: self.base.translation, ..self.state.pose },
            Motion::Lerp { .. } => self.state.pose,
        }
    }
}

/// Key `i` and the fraction toward key `i + 1` at time `t`.
fn key_interval(times: &[f64], t: f64, looping: bool) -> (usize, f64) {
    let (first, last) = (times[0], times[times.len() - 1]);
    let t = if looping && last > first && t > last { first + (t - first).rem_euclid(last - first) } else { t };
    if times.len() == 1 || t <= first {
        return (0, 0.0);
    }
    if t >= last {
        return (times.len() - 1, 0.0);
    }
    let i = times.partition_point(|&k| k <= t) - 1;
    (i, (t - times[i]) / (times[i + 1] - times[i]))
}

/// The radius offset of a shape (docs/physics.md §4): eq. (13) for spheres and
/// capsules, the rounding radius's for a rounded box, 0 for flat shapes.
pub fn collider_offset(shape: &Shape, structural_rest_m: f64) -> f64 {
    match *shape {
        Shape::Sphere { radius } | Shape::Capsule { radius, .. } => radius_offset(radius, structural_rest_m),
        Shape::Box { rounding, .. } if rounding > 0.0 => radius_offset(rounding, structural_rest_m),
        Shape::Box { .. } | Shape::Plane { .. } => 0.0,
    }
}

/// The shape in its own frame and the pose that places it, from scene keys
/// (validated, so every key the shape needs is there).
fn shape_and_pose(p: &ColliderParams) -> (Shape, Pose) {
    let v = |x: Option<[f64; 3]>| DVec3::from_array(x.unwrap_or_default());
    match p.shape {
        ShapeKind::Sphere => {
            (Shape::Sphere { radius: p.radius_m.unwrap_or(0.0) }, Pose::new(v(p.center_m), DQuat::IDENTITY))
        }
        ShapeKind::Capsule => {
            let (a, b) = (v(p.a_m), v(p.b_m));
            let mid = (a + b) * 0.5;
            let shape = Shape::Capsule { a: a - mid, b: b - mid, radius: p.radius_m.unwrap_or(0.0) };
            (shape, Pose::new(mid, DQuat::IDENTITY))
        }
        ShapeKind::Plane => {
            let normal = v(p.normal).normalize();
            (Shape::Plane { normal }, Pose::new(v(p.point_m), DQuat::IDENTITY))
        }
        ShapeKind::Box => {
            let rot = euler_xyz_deg(p.rotation_deg.unwrap_or_default());
            let shape = Shape::Box { half: v(p.half_extents_m), rounding: p.rounding_m.unwrap_or(0.0) };
            (shape, Pose::new(v(p.center_m), rot))
        }
    }
}

/// Every collider of a scene: the legacy `[sphere]` first, then `[[collider]]` in order.
pub fn scene_colliders(scene: &Scene, structural_rest_m: f64) -> Vec<Collider> {
    scene
        .resolved_colliders()
        .iter()
        .map(|(name, p)| Collider::from_params(name.clone(), p, structural_rest_m))
        .collect()
}

/// What `project` does to one point (docs/physics.md §5): `p0`, `p` the
/// world positions before and after the step, `v` the velocity after it.
/// Returns the new position and velocity, or `None` without contact.
pub fn project(
    f: &ColliderFrame,
    start: &Pose,
    end: &Pose,
    p0: DVec3,
    p: DVec3,
    v: DVec3,
    dt: f64,
) -> Option<(DVec3, DVec3)> {
    let (shape, c) = (&f.shape, &f.contact);
    let o = c.offset;
    let (l0, l1) = (start.inverse_apply(p0), end.inverse_apply(p));
    let inside_end = shape.sdf(l1) - o < 0.0;
    let d = l1 - l0;
    let start_outside = shape.sdf(l0) - o >= 0.0;
    let local = if start_outside {
        let t = shape.entry(l0, d, o)?;
        let xe = l0 + d * t;
        let n = shape.normal(xe);
        // The rest of the step slides along the tangent plane, shortened by friction.
        let rest = d * (1.0 - t);
        let rn = rest.dot(n);
        let rt = rest - n * rn;
        let len = rt.length();
        let keep = if len > 0.0 { ((len - c.friction * (-rn).max(0.0)) / len).max(0.0) } else { 0.0 };
        xe + rt * keep
    } else if inside_end {
        l1 - shape.normal(l1) * (shape.sdf(l1) - o)
    } else {
        return None;
    };
    let local = push_out(shape, o + SKIN_M, local);
    let n = end.rotate(shape.normal(local));
    let x = end.apply(local);
    // The collider's velocity at the contact, from the point's two placements.
    let vc = (x - start.apply(local)) / dt;
    Some((x, contact_velocity(c, n, v, vc)))
}

/// The velocity after contact (docs/physics.md §5): relative to the
/// collider's velocity `vc` at the contact, an approaching normal part
/// becomes `-e v_n` and the tangential speed drops by `mu (1 + e) |v_n|`,
/// never reversing; `n` is the outward unit normal.
pub fn contact_velocity(c: &ContactModel, n: DVec3, v: DVec3, vc: DVec3) -> DVec3 {
    let rel = v - vc;
    let vn = rel.dot(n);
    let rel = if vn < 0.0 {
        let vt = rel - n * vn;
        let dvn = (1.0 + c.restitution) * -vn;
        let speed = vt.length();
        let keep = if speed > 0.0 { ((speed - c.friction * dvn) / speed).max(0.0) } else { 0.0 };
        vt * keep - n * (c.restitution * vn)
    } else {
        rel
    };
    vc + rel
}

/// How far outside the collision surface `project` leaves a point, in m: far
/// above the rounding of a position (2^-48 m at 1 m in two-float f32), so
/// that the stored point is outside by any evaluation of the surface, and far
/// below anything physical.
pub const SKIN_M: f64 = 1e-12;

/// Moves a local point that rounding left inside the dilated surface out along its normal.
pub fn push_out(shape: &Shape, offset: f64, mut x: DVec3) -> DVec3 {
    let mut extra = 0.0;
    for _ in 0..8 {
        let s = shape.sdf(x) - offset;
        if s >= 0.0 {
            break;
        }
        x -= shape.normal(x) * (s - extra);
        extra = if extra == 0.0 { 1e-15 } else { extra * 4.0 };
    }
    x
}

/// The paper's method 1 on any shape (docs/physics.md §5): reflect an
/// approaching absolute velocity on the outward normal; the position is kept.
pub fn reflect_on(f: &ColliderFrame, end: &Pose, p: DVec3, v: DVec3) -> Option<DVec3> {
    let l = end.inverse_apply(p);
    // A NaN position is not a contact.
    let inside = f.shape.sdf(l) - f.contact.offset < 0.0;
    if !inside {
        return None;
    }
    let n = end.rotate(f.shape.normal(l));
    Some(crate::collide::reflect_velocity(crate::real::V3::new(v.x, v.y, v.z), crate::real::V3::new(n.x, n.y, n.z)))
        .map(|r| DVec3::new(r.x, r.y, r.z))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane_frame(friction: f64, restitution: f64) -> ColliderFrame {
        ColliderFrame {
            kind: ShapeKind::Plane,
            shape: Shape::Plane { normal: DVec3::Y },
            contact: ContactModel { response: Response::Project, offset: 0.0, restitution, friction, faces: false },
            start: Pose::default(),
            end: Pose::default(),
        }
    }

    #[test]
    fn project_slides_a_resting_point_and_friction_holds_it() {
        let dt = 1e-3;
        // A point on the floor moving along x, pushed 1e-6 m in by one step.
        let (p0, p, v) = (DVec3::new(0.0, 0.0, 0.0), DVec3::new(1e-3, -1e-6, 0.0), DVec3::new(1.0, -1e-3, 0.0));
        let (x, v1) = project(&plane_frame(0.0, 0.0), &Pose::default(), &Pose::default(), p0, p, v, dt).unwrap();
        assert_eq!(x.y, SKIN_M, "on the floor, a skin above it");
        assert!((x.x - 1e-3).abs() < 1e-15, "slides the whole step: {x}");
        assert_eq!(v1, DVec3::new(1.0, 0.0, 0.0));
        // mu = 0.5: the speed drops by mu * |dv_n| = 5e-4, the slide by mu * depth.
        let (x, v1) = project(&plane_frame(0.5, 0.0), &Pose::default(), &Pose::default(), p0, p, v, dt).unwrap();
        assert!((v1.x - (1.0 - 0.5e-3)).abs() < 1e-12, "{v1}");
        assert!((x.x - (1e-3 - 0.5e-6)).abs() < 1e-15, "{x}");
    }

    #[test]
    fn project_restitution_flips_normal_speed() {
        let (p0, p, v) = (DVec3::new(0.0, 0.01, 0.0), DVec3::new(0.0, -0.01, 0.0), DVec3::new(0.0, -2.0, 0.0));
        let (x, v1) = project(&plane_frame(0.0, 0.5), &Pose::default(), &Pose::default(), p0, p, v, 0.01).unwrap();
        assert!(x.y >= SKIN_M && x.y < 2.0 * SKIN_M);
        assert!((v1.y - 1.0).abs() < 1e-12);
    }

    #[test]
    fn moving_collider_carries_the_point_with_its_velocity() {
        let f = ColliderFrame {
            kind: ShapeKind::Sphere,
            shape: Shape::Sphere { radius: 0.3 },
            contact: ContactModel {
                response: Response::Project,
                offset: 0.0,
                restitution: 0.0,
                friction: 0.0,
                faces: false,
            },
            start: Pose::new(DVec3::new(0.0, 0.0, 0.0), DQuat::IDENTITY),
            end: Pose::new(DVec3::new(0.0, 0.01, 0.0), DQuat::IDENTITY),
        };
        // A point at rest on the pole; the sphere rises 1 cm in the step.
        let p = DVec3::new(0.0, 0.3, 0.0);
        let (x, v) = project(&f, &f.start, &f.end, p, p, DVec3::ZERO, 0.01).unwrap();
        assert!((x.y - 0.31 - SKIN_M).abs() < 1e-14, "{x}");
        assert!((v.y - 1.0).abs() < 1e-9, "takes the sphere's velocity: {v}");
    }

    #[test]
    fn keyframes_interpolate_and_loop() {
        let times = [0.0, 1.0, 3.0];
        assert_eq!(key_interval(&times, -1.0, false), (0, 0.0));
        assert_eq!(key_interval(&times, 0.5, false), (0, 0.5));
        assert_eq!(key_interval(&times, 2.0, false), (1, 0.5));
        assert_eq!(key_interval(&times, 5.0, false), (2, 0.0));
        assert_eq!(key_interval(&times, 3.5, true), (0, 0.5));
    }

    #[test]
    fn lerp_motion_swaps_ends_near_target() {
        let mut p = ColliderParams::sphere([0.0, 0.5, 0.5], 0.3);
        p.motion = Motion::Lerp { target_m: [0.0, 0.5, -0.5], factor: 0.003, switch_within_m: 0.01 };
        let mut c = Collider::from_params("s".into(), &p, 1.0 / 31.0);
        let f = c.frame(0.002);
        assert!((f.end.translation[2] - (0.5 - 0.003)).abs() < 1e-15);
        let mid = f.pose_at(200, 400);
        assert!((mid.translation[2] - (0.5 - 0.0015)).abs() < 1e-15);
        let mut frames = 0;
        while c.state().lerp_target[2] < 0.0 {
            c.finish_frame(0.0);
            frames += 1;
            assert!(frames < 10_000);
        }
        // (1 - 0.003)^n < 0.01 / 1.0  => n = ceil(ln 0.01 / ln 0.997) = 1533
        assert_eq!(frames, 1533);
        assert!(c.pose().translation[2] < -0.49);
    }

    #[test]
    fn euler_xyz_applies_x_first() {
        let q = euler_xyz_deg([90.0, 90.0, 0.0]);
        // x by 90: y -> z; then y by 90: z -> x.
        let r = q * DVec3::Y;
        assert!((r - DVec3::X).length() < 1e-12, "{r}");
    }
}
