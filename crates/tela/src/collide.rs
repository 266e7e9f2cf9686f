//! The paper's sphere collision (docs/physics.md §4.3, §5.1-5.2): the radius
//! offset and its two responses. Every other shape and response is in
//! `colliders`.
//!
//! Response, for a point found inside the collision radius `R = r + o`:
//! 1. `Reflect` (method 1, eq. 7): `n = (p - c)/|p - c|`; if `v . n < 0`,
//!    `v <- v - 2 (v . n) n`. The position is kept.
//! 2. `RaySphere` (method 2, eqs. 8-12): solve `|p0 + t d - c| = R` for the
//!    step's motion `d = p - p0` with the stable quadratic roots, take the
//!    smallest root in [0, 1], move the point there and reflect as above. With
//!    no such root (no motion, `p0` already inside because the sphere moved onto
//!    it, rounding) project radially: `p <- c + R n`.

use crate::real::{Real, V3};
use crate::scene::Response;

/// Eq. (13) as reconstructed: with the four corners of a cell of side `l` on the
/// sphere of radius `r + o`, the cell's centre lies exactly on radius `r`.
pub fn radius_offset(r: f64, l: f64) -> f64 {
    (r * r + 0.5 * l * l).sqrt() - r
}

/// Reflects an approaching velocity on the unit normal `n`; a leaving one is kept.
#[inline(always)]
pub fn reflect_velocity<T: Real>(v: V3<T>, n: V3<T>) -> V3<T> {
    let vn = v.dot(n);
    if vn < T::zero() {
        v - n * (vn + vn)
    } else {
        v
    }
}

/// Smallest `t` in [0, 1] with `|p0 + t d| = big_r` (positions relative to the
/// centre), from the cancellation-free roots `q = -(b + sign(b) sqrt(disc))/2`,
/// `t = q/a` and `t = e/q`.
#[inline(always)]
pub fn ray_sphere_entry<T: Real>(p0: V3<T>, d: V3<T>, big_r: T) -> Option<T> {
    let a = d.dot(d);
    let b = (d.dot(p0)) * T::of(2.0);
    let e = p0.dot(p0) - big_r * big_r;
    let disc = b * b - T::of(4.0) * a * e;
    if a.is_nan() || a <= T::zero() || disc < T::zero() {
        return None;
    }
    let q = -(b + b.signum() * disc.sqrt()) * T::of(0.5);
    if q == T::zero() {
        return None;
    }
    let (t0, t1) = (q / a, e / q);
    let (lo, hi) = if t0 <= t1 { (t0, t1) } else { (t1, t0) };
    let unit = |t: T| t >= T::zero() && t <= T::one();
    if unit(lo) {
        Some(lo)
    } else if unit(hi) {
        Some(hi)
    } else {
        None
    }
}

/// What a response did to one point inside the collision radius.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact<T> {
    /// New position relative to the centre, if the response moved the point.
    pub moved_to: Option<V3<T>>,
    /// New velocity.
    pub velocity: V3<T>,
}

/// Applies the paper's method `response` to a point at `p` (relative to the
/// centre) that was at `p0` before the step; `None` if the point is outside
/// `big_r`. Anything but `Reflect` is method 2 here (`project` has its own path).
#[inline(always)]
pub fn respond<T: Real>(response: Response, p0: V3<T>, p: V3<T>, v: V3<T>, big_r: T) -> Option<Contact<T>> {
    let dist2 = p.dot(p);
    if dist2.is_nan() || dist2 >= big_r * big_r {
        return None;
    }
    match response {
        Response::Reflect => {
            let dist = dist2.sqrt();
            if dist.is_nan() || dist <= T::zero() {
                return Some(Contact { moved_to: None, velocity: v });
            }
            Some(Contact { moved_to: None, velocity: reflect_velocity(v, p * (T::one() / dist)) })
        }
        Response::RaySphere | Response::Project => {
            let hit = match ray_sphere_entry(p0, p - p0, big_r) {
                Some(t) => p0 + (p - p0) * t,
                None => {
                    let dist = dist2.sqrt();
                    // A point exactly at the centre has no radial direction: push it up.
                    let n =
                        if dist > T::zero() { p * (T::one() / dist) } else { V3::new(T::zero(), T::one(), T::zero()) };
                    n * big_r
                }
            };
            let n = hit * (T::one() / hit.norm());
            Some(Contact { moved_to: Some(hit), velocity: reflect_velocity(v, n) })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, z: f64) -> V3<f64> {
        V3::new(x, y, z)
    }

    #[test]
    fn offset_puts_cell_centre_on_true_radius() {
        let (r, l) = (0.3, 1.0 / 31.0);
        let o = radius_offset(r, l);
        // Corners of a cell tangent-centred over the pole, on radius r + o.
        let big_r = r + o;
        let h = (big_r * big_r - 0.5 * l * l).sqrt();
        assert!((h - r).abs() < 1e-12, "cell centre at {h}, want {r}");
        assert!((o - 8.6e-4).abs() < 1e-5, "o = {o}");
    }

    #[test]
    fn ray_sphere_places_point_on_surface_at_entry() {
        let big_r = 0.3008;
        // Straight down through the pole: entry at y = +R, not the exit at -R.
        let p0 = v(0.0, 0.31, 0.0);
        let p = v(0.0, 0.29, 0.0);
        let c = respond(Response::RaySphere, p0, p, v(0.0, -2.0, 0.0), big_r).unwrap();
        let hit = c.moved_to.unwrap();
        assert!((hit.norm() - big_r).abs() < 1e-6);
        assert!((hit.y - big_r).abs() < 1e-12, "entry point, got {hit:?}");
        assert!((c.velocity.y - 2.0).abs() < 1e-12, "reflected upward");
        // Oblique cases land on the surface within 1e-6 m, in f32 too.
        for k in 0..200 {
            let a = k as f64 * 0.031;
            let p0 = v(0.31 * a.cos(), 0.05 * a.sin(), 0.31 * a.sin());
            let d = v(-0.02 * a.cos() + 0.001, -0.003, -0.02 * a.sin());
            let t = ray_sphere_entry(p0, d, big_r).expect("crosses the surface");
            let hit = p0 + d * t;
            assert!((0.0..=1.0).contains(&t));
            assert!((hit.norm() - big_r).abs() < 1e-6);
            let p0f = V3::<f32>::of(p0.to_f64());
            let df = V3::<f32>::of(d.to_f64());
            let tf = ray_sphere_entry(p0f, df, big_r as f32).unwrap();
            assert!(((p0f + df * tf).norm() as f64 - big_r).abs() < 1e-6);
        }
    }

    #[test]
    fn ray_sphere_falls_back_to_radial_projection_when_already_inside() {
        let big_r = 0.3;
        // The sphere moved onto p0: both p0 and p inside, no entry in [0, 1].
        let p0 = v(0.1, 0.2, 0.0);
        let p = v(0.1, 0.21, 0.0);
        assert!(ray_sphere_entry(p0, p - p0, big_r).is_none());
        let c = respond(Response::RaySphere, p0, p, v(0.0, 1.0, 0.0), big_r).unwrap();
        let hit = c.moved_to.unwrap();
        assert!((hit.norm() - big_r).abs() < 1e-12);
        let dir = p * (1.0 / p.norm());
        assert!((hit * (1.0 / big_r) - dir).norm() < 1e-12, "radial");
        // No motion at all: radial too.
        let c = respond(Response::RaySphere, p, p, v(0.0, 0.0, 0.0), big_r).unwrap();
        assert!((c.moved_to.unwrap().norm() - big_r).abs() < 1e-12);
    }

    #[test]
    fn reflect_keeps_position_and_flips_only_approach() {
        let n = v(0.0, 1.0, 0.0);
        assert_eq!(reflect_velocity(v(1.0, -2.0, 0.5), n), v(1.0, 2.0, 0.5));
        assert_eq!(reflect_velocity(v(1.0, 2.0, 0.5), n), v(1.0, 2.0, 0.5));
        let c = respond(Response::Reflect, v(0.0, 0.5, 0.0), v(0.0, 0.29, 0.0), v(0.0, -1.0, 0.0), 0.3).unwrap();
        assert_eq!(c.moved_to, None);
        assert_eq!(c.velocity, v(0.0, 1.0, 0.0));
        assert!(respond(Response::Reflect, v(0.0, 0.5, 0.0), v(0.0, 0.31, 0.0), v(0.0, -1.0, 0.0), 0.3).is_none());
    }
}
