//! Collision over a block of points (docs/physics.md §5): a cheap pre-test
//! per group of points, then detection and response in f64 for the few points
//! near a surface. A contact decides, point by point, whether a trajectory is
//! bent: resolving it in f64 keeps an f32 run's contacts those of the f64
//! reference, where f32 rounding (1.5e-8 m at r = 0.3) would flip them.
//!
//! - `collide_sphere`: the paper's two methods on a sphere, with a
//!   branch-free pre-test in `T`.
//! - `collide_general`: every shape and response; the pre-test bounds each
//!   group of points (before and after the step) by a box and skips colliders
//!   whose swept bound misses it.

use glam::DVec3;

use crate::collide::respond;
use crate::colliders::{project, push_out, reflect_on, ColliderFrame, Pose, SKIN_M};
use crate::real::{Real, V3};
use crate::scene::Response;
use crate::shapes::Shape;

/// The sphere as one step's collision sees it.
#[derive(Debug, Clone, Copy)]
pub struct SphereStep {
    pub center: [f64; 3],
    /// Collision radius `R = r + o`.
    pub big_r: f64,
    pub response: Response,
}

/// Position and velocity of a block, as two-float parts.
pub struct PointsMut<'a, T> {
    pub pos_hi: [&'a mut [T]; 3],
    pub pos_lo: [&'a mut [T]; 3],
    pub vel_hi: [&'a mut [T]; 3],
    pub vel_lo: [&'a mut [T]; 3],
}

/// Points per group of the pre-test.
const GROUP: usize = 16;

/// Applies the response to every free point of the block inside `R`; `prev`
/// holds the block's positions before the step (hi, lo) and `free` its flags.
#[inline(never)]
pub fn collide_sphere<T: Real>(pts: PointsMut<'_, T>, prev: [[&[T]; 3]; 2], free: &[T], s: SphereStep) {
    let PointsMut { pos_hi, pos_lo, vel_hi, vel_lo } = pts;
    let len = free.len();
    let c = s.center;
    let ct = c.map(T::of);
    let margin = T::of(s.big_r * s.big_r * (1.0 + 1e-5));
    let rel64 = |hi: [&[T]; 3], lo: [&[T]; 3], i: usize| {
        V3::new(
            (hi[0][i].f64() - c[0]) + lo[0][i].f64(),
            (hi[1][i].f64() - c[1]) + lo[1][i].f64(),
            (hi[2][i].f64() - c[2]) + lo[2][i].f64(),
        )
    };
    let split = |x: f64| {
        let h = T::of(x);
        (h, T::of(x - h.f64()))
    };
    for g0 in (0..len).step_by(GROUP) {
        let g1 = (g0 + GROUP).min(len);
        let (hx, hy, hz) = (&pos_hi[0][g0..g1], &pos_hi[1][g0..g1], &pos_hi[2][g0..g1]);
        let (lx, ly, lz) = (&pos_lo[0][g0..g1], &pos_lo[1][g0..g1], &pos_lo[2][g0..g1]);
        let mut near = 0u32;
        for q in 0..g1 - g0 {
            let (x, y, z) = ((hx[q] - ct[0]) + lx[q], (hy[q] - ct[1]) + ly[q], (hz[q] - ct[2]) + lz[q]);
            near += u32::from(x * x + y * y + z * z < margin);
        }
        if near == 0 {
            continue;
        }
        for q in g0..g1 {
            if free[q] == T::zero() {
                continue;
            }
            let p = rel64([&*pos_hi[0], &*pos_hi[1], &*pos_hi[2]], [&*pos_lo[0], &*pos_lo[1], &*pos_lo[2]], q);
            let vel = V3::new(
                vel_hi[0][q].f64() + vel_lo[0][q].f64(),
                vel_hi[1][q].f64() + vel_lo[1][q].f64(),
                vel_hi[2][q].f64() + vel_lo[2][q].f64(),
            );
            let Some(contact) = respond(s.response, rel64(prev[0], prev[1], q), p, vel, s.big_r) else {
                continue;
            };
            if let Some(m) = contact.moved_to {
                for (d, md) in [m.x, m.y, m.z].into_iter().enumerate() {
                    (pos_hi[d][q], pos_lo[d][q]) = split(c[d] + md);
                }
            }
            for (d, vd) in [contact.velocity.x, contact.velocity.y, contact.velocity.z].into_iter().enumerate() {
                (vel_hi[d][q], vel_lo[d][q]) = split(vd);
            }
        }
    }
}

/// A collider as one step sees it: its poses at the step's start and end.
#[derive(Debug, Clone, Copy)]
pub struct StepCollider {
    pub frame: ColliderFrame,
    pub start: Pose,
    /// The pose after this step (exactly the frame's end after its last step).
    pub end: Pose,
    /// The sphere's centre after this step as the paper's path has always
    /// computed it, `start + (end - start) s / substeps`, so its runs stay bit for bit.
    pub paper_center: [f64; 3],
    pub dt: f64,
    /// How far any point of the collider moves in the step, in m (bounds the pre-test).
    pub sweep: f64,
}

impl StepCollider {
    pub fn new(frame: &ColliderFrame, s: u32, substeps: u32, dt: f64) -> Self {
        let start = frame.pose_at(s - 1, substeps);
        let lerped = frame.pose_at(s, substeps);
        let end = if s == substeps { frame.end } else { lerped };
        let moved = (end.t() - start.t()).length();
        let turn = start.q().angle_between(end.q());
        let bound = frame.shape.bound_radius();
        let sweep = moved + if turn > 0.0 && bound.is_finite() { turn * bound } else { 0.0 };
        Self { frame: *frame, start, end, paper_center: lerped.translation, dt, sweep }
    }

    /// The paper's sphere methods take the fast path.
    pub fn as_sphere(&self) -> Option<SphereStep> {
        match (self.frame.shape, self.frame.contact.response) {
            (Shape::Sphere { radius }, r @ (Response::Reflect | Response::RaySphere)) => {
                Some(SphereStep { center: self.paper_center, big_r: radius + self.frame.contact.offset, response: r })
            }
            _ => None,
        }
    }

    /// Whether the box `lo..hi` (holding some points before and after the step) may touch the collider.
    fn may_touch(&self, lo: DVec3, hi: DVec3) -> bool {
        let margin = self.frame.contact.offset + self.sweep + 1e-9;
        let c = self.end.t();
        match self.frame.shape {
            Shape::Plane { normal } => {
                let n = self.end.rotate(normal);
                // The box corner deepest along -n.
                let corner = DVec3::new(
                    if n.x > 0.0 { lo.x } else { hi.x },
                    if n.y > 0.0 { lo.y } else { hi.y },
                    if n.z > 0.0 { lo.z } else { hi.z },
                );
                n.dot(corner - c) < margin
            }
            shape => {
                let nearest = c.clamp(lo, hi);
                (nearest - c).length() < shape.bound_radius() + margin
            }
        }
    }
}

/// Applies every collider's response, in order, to the free points of the
/// block; `prev` holds the block's positions before the step (hi, lo).
#[inline(never)]
pub fn collide_general<T: Real>(pts: PointsMut<'_, T>, prev: [[&[T]; 3]; 2], free: &[T], colliders: &[StepCollider]) {
    let PointsMut { pos_hi, pos_lo, vel_hi, vel_lo } = pts;
    let len = free.len();
    let at = |hi: [&[T]; 3], lo: [&[T]; 3], i: usize| {
        DVec3::new(hi[0][i].f64() + lo[0][i].f64(), hi[1][i].f64() + lo[1][i].f64(), hi[2][i].f64() + lo[2][i].f64())
    };
    let split = |x: f64| {
        let h = T::of(x);
        (h, T::of(x - h.f64()))
    };
    let mut near: Vec<usize> = Vec::with_capacity(colliders.len());
    for g0 in (0..len).step_by(GROUP) {
        let g1 = (g0 + GROUP).min(len);
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for q in g0..g1 {
            for p in [
                at([&*pos_hi[0], &*pos_hi[1], &*pos_hi[2]], [&*pos_lo[0], &*pos_lo[1], &*pos_lo[2]], q),
                at(prev[0], prev[1], q),
            ] {
                lo = lo.min(p);
                hi = hi.max(p);
            }
        }
        near.clear();
        near.extend((0..colliders.len()).filter(|&k| colliders[k].may_touch(lo, hi)));
        if near.is_empty() {
            continue;
        }
        for q in g0..g1 {
            if free[q] == T::zero() {
                continue;
            }
            for &k in &near {
                let c = &colliders[k];
                let p = at([&*pos_hi[0], &*pos_hi[1], &*pos_hi[2]], [&*pos_lo[0], &*pos_lo[1], &*pos_lo[2]], q);
                let v = DVec3::new(
                    vel_hi[0][q].f64() + vel_lo[0][q].f64(),
                    vel_hi[1][q].f64() + vel_lo[1][q].f64(),
                    vel_hi[2][q].f64() + vel_lo[2][q].f64(),
                );
                let (x, v) = match c.frame.contact.response {
                    Response::Reflect => match reflect_on(&c.frame, &c.end, p, v) {
                        Some(v) => (None, v),
                        None => continue,
                    },
                    _ => match project(&c.frame, &c.start, &c.end, at(prev[0], prev[1], q), p, v, c.dt) {
                        Some((x, v)) => (Some(x), v),
                        None => continue,
                    },
                };
                if let Some(mut x) = x {
                    // The stored two-float position must be outside too, not only its f64 value.
                    let (shape, offset) = (&c.frame.shape, c.frame.contact.offset);
                    for k in 0..4 {
                        for d in 0..3 {
                            (pos_hi[d][q], pos_lo[d][q]) = split(x[d]);
                        }
                        let stored =
                            at([&*pos_hi[0], &*pos_hi[1], &*pos_hi[2]], [&*pos_lo[0], &*pos_lo[1], &*pos_lo[2]], q);
                        let local = c.end.inverse_apply(stored);
                        if shape.sdf(local) - offset >= 0.5 * SKIN_M {
                            break;
                        }
                        x = c.end.apply(push_out(shape, offset + SKIN_M * (2 << k) as f64, local));
                    }
                }
                for d in 0..3 {
                    (vel_hi[d][q], vel_lo[d][q]) = split(v[d]);
                }
            }
        }
    }
}
