//! `collide_sphere` over a block of points: a branch-free pre-test per group
//! of points in `T` (with a margin), then detection and response in f64 for
//! the few points near the surface. A contact decides, point by point, whether
//! a trajectory is bent: resolving it in f64 keeps an f32 run's contacts those
//! of the f64 reference, where f32 rounding (1.5e-8 m at r = 0.3) would flip them.

use crate::collide::respond;
use crate::real::{Real, V3};
use crate::scene::Response;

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
