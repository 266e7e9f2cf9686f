//! Collider geometry in each collider's own frame (docs/physics.md §4): signed
//! distance, outward normal, where a segment enters, and how deep a triangle
//! reaches in. Every shape is convex, so its signed distance is a convex
//! function and a segment meets it in one interval: entry points are unique.

use glam::DVec3;

/// A collider's shape about its reference point (the local origin).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// Ball about the origin.
    Sphere {
        /// Radius in m.
        radius: f64,
    },
    /// A segment swept by a ball.
    Capsule {
        /// First end of the axis, in m.
        a: DVec3,
        /// Second end of the axis, in m.
        b: DVec3,
        /// Radius in m.
        radius: f64,
    },
    /// The half-space `normal . p < 0` is inside.
    Plane {
        /// Outward unit normal.
        normal: DVec3,
    },
    /// A box about the origin, along the local axes, with rounded edges.
    Box {
        /// Outer half size in m.
        half: DVec3,
        /// Edge rounding radius in m.
        rounding: f64,
    },
}

/// Bisection steps for entry points: the bracket shrinks to 2^-60 of the step.
const BISECT: usize = 60;
/// How close outside the surface an entry point must be, in m.
const ROOT_TOLERANCE_M: f64 = 1e-13;
/// Golden-section steps for the minimum of a convex function on [0, 1].
const GOLDEN: usize = 48;

impl Shape {
    /// Signed distance to the true surface: negative inside.
    #[inline]
    pub fn sdf(&self, p: DVec3) -> f64 {
        match *self {
            Shape::Sphere { radius } => p.length() - radius,
            Shape::Capsule { a, b, radius } => (p - closest_on_segment(p, a, b)).length() - radius,
            Shape::Plane { normal } => normal.dot(p),
            Shape::Box { half, rounding } => box_core_sdf(p, half - DVec3::splat(rounding)) - rounding,
        }
    }

    /// Outward unit normal at (or nearest to) `p`: the gradient of [`Shape::sdf`].
    pub fn normal(&self, p: DVec3) -> DVec3 {
        match *self {
            Shape::Sphere { .. } => p.try_normalize().unwrap_or(DVec3::Y),
            Shape::Capsule { a, b, .. } => {
                let off = p - closest_on_segment(p, a, b);
                off.try_normalize().unwrap_or_else(|| any_perpendicular(b - a))
            }
            Shape::Plane { normal } => normal,
            Shape::Box { half, rounding } => box_normal(p, half - DVec3::splat(rounding)),
        }
    }

    /// Radius of a ball about the origin that holds the shape (infinite for a plane).
    pub fn bound_radius(&self) -> f64 {
        match *self {
            Shape::Sphere { radius } => radius,
            Shape::Capsule { a, b, radius } => a.length().max(b.length()) + radius,
            Shape::Plane { .. } => f64::INFINITY,
            Shape::Box { half, .. } => half.length(),
        }
    }

    /// The smallest `t` in [0, 1] where `p0 + t d` meets the surface dilated by
    /// `offset`, with `p0` outside it; `None` if the segment stays outside. The
    /// point returned is on the outside of the surface to within rounding.
    pub fn entry(&self, p0: DVec3, d: DVec3, offset: f64) -> Option<f64> {
        let f = |t: f64| self.sdf(p0 + d * t) - offset;
        let f0 = f(0.0);
        // Inside at the start, or NaN: no entry.
        if f0.is_nan() || f0 < 0.0 {
            return None;
        }
        let f1 = f(1.0);
        let (hi, f_hi) = if f1 < 0.0 {
            (1.0, f1)
        } else {
            // The sdf is 1-Lipschitz: a segment shorter than its ends' distances cannot dip in.
            if f0.min(f1) >= d.length() {
                return None;
            }
            let (t, v) = self.segment_min(p0, d, offset);
            if v >= 0.0 {
                return None;
            }
            (t, v)
        };
        Some(outside_root(f, (0.0, f0), (hi, f_hi)))
    }

    /// Where along `p0 + t d`, t in [0, 1], the dilated signed distance is
    /// smallest, and its value there.
    pub fn segment_min(&self, p0: DVec3, d: DVec3, offset: f64) -> (f64, f64) {
        let f = |t: f64| self.sdf(p0 + d * t) - offset;
        let t = match *self {
            Shape::Sphere { .. } => {
                let dd = d.length_squared();
                if dd > 0.0 {
                    (-p0.dot(d) / dd).clamp(0.0, 1.0)
                } else {
                    0.0
                }
            }
            Shape::Plane { normal } => {
                if normal.dot(d) < 0.0 {
                    1.0
                } else {
                    0.0
                }
            }
            _ => golden_min(f),
        };
        (t, f(t))
    }

    /// A lower bound of the signed distance over the triangle `abc`, from the
    /// tangent planes at its vertices (the sdf is convex, so it lies above
    /// each of them). Flat contact, a triangle lying on a face, is bounded exactly.
    pub fn triangle_lower_bound(&self, a: DVec3, b: DVec3, c: DVec3) -> f64 {
        let v = [a, b, c];
        v.iter()
            .map(|&p| {
                let (f, g) = (self.sdf(p), self.normal(p));
                v.iter().map(|&q| f + g.dot(q - p)).fold(f64::INFINITY, f64::min)
            })
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// How deep the triangle `abc` reaches inside the true surface: the largest
    /// `-sdf` over its points (0 or negative when it stays outside).
    pub fn triangle_depth(&self, a: DVec3, b: DVec3, c: DVec3) -> f64 {
        self.triangle_deepest(a, b, c).0
    }

    /// [`Shape::triangle_depth`] and where it is reached: the barycentric
    /// weights `[w_a, w_b, w_c]` of the triangle's deepest point (for a
    /// triangle outside, its point nearest to the surface).
    pub fn triangle_deepest(&self, a: DVec3, b: DVec3, c: DVec3) -> (f64, [f64; 3]) {
        match *self {
            Shape::Sphere { radius } => {
                let (q, w) = closest_point_on_triangle_weights(DVec3::ZERO, a, b, c);
                (radius - q.length(), w)
            }
            Shape::Plane { normal } => {
                let (da, db, dc) = (normal.dot(a), normal.dot(b), normal.dot(c));
                let w = if da <= db && da <= dc {
                    [1.0, 0.0, 0.0]
                } else if db <= dc {
                    [0.0, 1.0, 0.0]
                } else {
                    [0.0, 0.0, 1.0]
                };
                (-(da.min(db).min(dc)), w)
            }
            Shape::Capsule { a: s0, b: s1, radius } => {
                let (d, w) = segment_triangle_closest(s0, s1, a, b, c);
                (radius - d, w)
            }
            Shape::Box { half, rounding } => {
                let core = half - DVec3::splat(rounding);
                let (inside, u, v) = box_triangle_inside_depth(core, a, b, c);
                if inside > 0.0 || rounding == 0.0 {
                    (inside + rounding, [1.0 - u - v, u, v])
                } else {
                    // Outside the core box: the convex distance to it, minimised over the triangle.
                    let dist = |u: f64, v: f64| box_core_sdf(a + (b - a) * u + (c - a) * v, core);
                    let (d, u, v) = golden_min_triangle(dist);
                    (rounding - d, [1.0 - u - v, u, v])
                }
            }
        }
    }

    /// How far the triangle `abc` certainly stays outside, by a test much
    /// cheaper than [`Shape::triangle_deepest`]: a lower bound on the distance
    /// from the triangle to the surface, positive only where that depth is
    /// <= 0 (0: no claim). The triangle's plane separates it from the core:
    /// for a sphere the centre lies farther than the radius from the plane
    /// (the case of a face resting on it); for a capsule both ends of the
    /// axis lie on one side, farther than the radius. The bound is the
    /// plane's distance from the core less the radius and a margin (1e-9 of
    /// the coordinates' size) far above the tests' rounding, which a corner
    /// angle of at least 1e-3 rad at `a` keeps small. A thinner corner, a
    /// non-finite triangle, and the other shapes (a plane's exact test costs
    /// less; a box would need another test): 0.
    #[inline]
    pub fn triangle_clearance(&self, a: DVec3, b: DVec3, c: DVec3) -> f64 {
        self.triangle_separation(a, b, c).0
    }

    /// [`Shape::triangle_clearance`] and, where it is positive, the normal of
    /// the triangle's plane that points from the core towards the triangle
    /// (not of unit length; zero where the clearance is 0).
    #[inline]
    pub fn triangle_separation(&self, a: DVec3, b: DVec3, c: DVec3) -> (f64, DVec3) {
        let none = (0.0, DVec3::ZERO);
        let (s0, s1, radius) = match *self {
            Shape::Capsule { a: s0, b: s1, radius } => (s0, s1, radius),
            Shape::Sphere { radius } => (DVec3::ZERO, DVec3::ZERO, radius),
            _ => return none,
        };
        let (e1, e2) = (b - a, c - a);
        let n = e1.cross(e2);
        let nn = n.length_squared();
        if !(nn.is_finite() && nn > 1e-6 * e1.length_squared() * e2.length_squared()) {
            return none;
        }
        let size = |v: DVec3| v.abs().element_sum();
        // A sphere's two ends are one point: the same values, computed once.
        let (h0, h1, ends) = if s0 == s1 {
            let h = n.dot(s0 - a);
            (h, h, size(s0 - a))
        } else {
            (n.dot(s0 - a), n.dot(s1 - a), size(s0 - a).max(size(s1 - a)))
        };
        if !((h0 > 0.0 && h1 > 0.0) || (h0 < 0.0 && h1 < 0.0)) || !(h0.is_finite() && h1.is_finite()) {
            return none;
        }
        let margin = 1e-9 * (ends + size(e1) + size(e2));
        let reach2 = (radius + margin) * (radius + margin) * nn;
        let h2 = (h0 * h0).min(h1 * h1);
        if h2 > reach2 {
            // The core is on the side `n` points to where `h > 0`.
            ((h2 / nn).sqrt() - radius - margin, if h0 > 0.0 { -n } else { n })
        } else {
            none
        }
    }

    /// The support function: the largest `u . p` over the shape's points
    /// (for a plane, 0 along its normal and infinite along any other `u`).
    pub fn support(&self, u: DVec3) -> f64 {
        match *self {
            Shape::Sphere { radius } => radius * u.length(),
            Shape::Capsule { a, b, radius } => a.dot(u).max(b.dot(u)) + radius * u.length(),
            Shape::Plane { normal } => {
                if u == normal {
                    0.0
                } else {
                    f64::INFINITY
                }
            }
            Shape::Box { half, rounding } => (half - DVec3::splat(rounding)).dot(u.abs()) + rounding * u.length(),
        }
    }

    /// Distance from `p` to the shape's core (the centre of a sphere, the
    /// axis of a capsule), where the normal is undefined; infinite for shapes
    /// whose normal is defined everywhere (planes, boxes).
    pub fn core_distance(&self, p: DVec3) -> f64 {
        match *self {
            Shape::Sphere { .. } => p.length(),
            Shape::Capsule { a, b, .. } => (p - closest_on_segment(p, a, b)).length(),
            Shape::Plane { .. } | Shape::Box { .. } => f64::INFINITY,
        }
    }
}

/// The root of `f` in `[lo, hi]` with `f(lo) >= 0 > f(hi)`, as the outside end
/// of the final bracket (so `f` there is never negative): regula falsi with the
/// Illinois modification, which converges superlinearly, then bisection if
/// it stalls.
fn outside_root(f: impl Fn(f64) -> f64, (mut lo, mut f_lo): (f64, f64), (mut hi, mut f_hi): (f64, f64)) -> f64 {
    let mut side = 0i8;
    for k in 0..BISECT {
        // Within 0.1 pm of the surface (outside) is the root: far below the skin a response adds.
        if f_lo <= ROOT_TOLERANCE_M || hi - lo <= f64::EPSILON * hi.abs().max(1e-300) {
            break;
        }
        let t = if k < BISECT / 2 { (lo * f_hi - hi * f_lo) / (f_hi - f_lo) } else { 0.5 * (lo + hi) };
        let t = if t > lo && t < hi { t } else { 0.5 * (lo + hi) };
        if t <= lo || t >= hi {
            break;
        }
        let ft = f(t);
        if ft < 0.0 {
            (hi, f_hi) = (t, ft);
            if side == -1 {
                f_lo *= 0.5;
            }
            side = -1;
        } else {
            (lo, f_lo) = (t, ft);
            if side == 1 {
                f_hi *= 0.5;
            }
            side = 1;
        }
    }
    lo
}

/// Signed distance to the box `|p_k| <= h_k`.
fn box_core_sdf(p: DVec3, h: DVec3) -> f64 {
    let q = p.abs() - h;
    q.max(DVec3::ZERO).length() + q.max_element().min(0.0)
}

fn box_normal(p: DVec3, h: DVec3) -> DVec3 {
    let q = p.abs() - h;
    let sign = DVec3::new(sign(p.x), sign(p.y), sign(p.z));
    if q.max_element() > 0.0 {
        return (q.max(DVec3::ZERO) * sign).normalize();
    }
    // Inside: the face nearest to p.
    let axis = if q.x >= q.y && q.x >= q.z {
        DVec3::X
    } else if q.y >= q.z {
        DVec3::Y
    } else {
        DVec3::Z
    };
    axis * sign
}

fn sign(x: f64) -> f64 {
    if x < 0.0 {
        -1.0
    } else {
        1.0
    }
}

fn any_perpendicular(axis: DVec3) -> DVec3 {
    axis.try_normalize().map(|a| a.any_orthonormal_vector()).unwrap_or(DVec3::Y)
}

/// Nearest point of segment `ab` to `p`.
pub fn closest_on_segment(p: DVec3, a: DVec3, b: DVec3) -> DVec3 {
    let ab = b - a;
    let len2 = ab.length_squared();
    if len2 <= 0.0 {
        return a;
    }
    a + ab * ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
}

/// Minimum of a convex `f` on [0, 1] by golden-section search; returns its argument.
fn golden_min(f: impl Fn(f64) -> f64) -> f64 {
    const R: f64 = 0.618_033_988_749_894_9;
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    let (mut x1, mut x2) = (hi - R * (hi - lo), lo + R * (hi - lo));
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..GOLDEN {
        if f1 <= f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - R * (hi - lo);
            f1 = f(x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + R * (hi - lo);
            f2 = f(x2);
        }
    }
    let mid = 0.5 * (lo + hi);
    // The ends are candidates too: golden section never evaluates them.
    [0.0, mid, 1.0].into_iter().min_by(|&a, &b| f(a).total_cmp(&f(b))).unwrap_or(mid)
}

/// Minimum value of a convex `f(u, v)` over the triangle `u, v >= 0, u + v <= 1`, and where.
fn golden_min_triangle(f: impl Fn(f64, f64) -> f64) -> (f64, f64, f64) {
    let best_v = |u: f64| {
        let span = 1.0 - u;
        golden_min(|s| f(u, s * span)) * span
    };
    let u = golden_min(|u| f(u, best_v(u)));
    let v = best_v(u);
    (f(u, v), u, v)
}

/// Largest `min_k (h_k - |p_k|)` over the triangle: how deep its deepest point
/// is inside the box `|p_k| <= h_k` (negative if none is inside). The depth is
/// the minimum of six linear functions over the triangle, a concave function,
/// so its maximum is at a vertex, where two of them cross on an edge, or where
/// three meet inside: those candidates are checked exactly. Returns the depth
/// and its point's `(u, v)` (the point `a + (b - a) u + (c - a) v`).
fn box_triangle_inside_depth(h: DVec3, a: DVec3, b: DVec3, c: DVec3) -> (f64, f64, f64) {
    // Each face k: depth_k(p) = h_axis - s p_axis, linear in the barycentrics (u, v).
    let faces: [(usize, f64); 6] = [(0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0), (2, 1.0), (2, -1.0)];
    let at = |p: DVec3, (k, s): (usize, f64)| h[k] - s * p[k];
    let point = |u: f64, v: f64| a + (b - a) * u + (c - a) * v;
    let depth = |u: f64, v: f64| {
        let p = point(u, v);
        faces.iter().map(|&f| at(p, f)).fold(f64::INFINITY, f64::min)
    };
    // Linear coefficients: depth_k = c0 + cu u + cv v.
    let coef = |f: (usize, f64)| {
        let c0 = at(a, f);
        (c0, at(b, f) - c0, at(c, f) - c0)
    };
    let mut best = (f64::NEG_INFINITY, 0.0, 0.0);
    let mut consider = |u: f64, v: f64| {
        let d = depth(u, v);
        if d > best.0 {
            best = (d, u, v);
        }
    };
    consider(0.0, 0.0);
    consider(1.0, 0.0);
    consider(0.0, 1.0);
    let edges = [((0.0, 0.0), (1.0, 0.0)), ((1.0, 0.0), (0.0, 1.0)), ((0.0, 1.0), (0.0, 0.0))];
    for i in 0..6 {
        for j in i + 1..6 {
            let (ci, cj) = (coef(faces[i]), coef(faces[j]));
            for &((u0, v0), (u1, v1)) in &edges {
                // Along the edge, depth_i - depth_j is linear in s: find its zero.
                let g = |s: f64| {
                    let (u, v) = (u0 + (u1 - u0) * s, v0 + (v1 - v0) * s);
                    (ci.0 - cj.0) + (ci.1 - cj.1) * u + (ci.2 - cj.2) * v
                };
                let (g0, g1) = (g(0.0), g(1.0));
                if (g0 - g1).abs() > 0.0 {
                    let s = g0 / (g0 - g1);
                    if (0.0..=1.0).contains(&s) {
                        consider(u0 + (u1 - u0) * s, v0 + (v1 - v0) * s);
                    }
                }
            }
            for &fk in &faces[j + 1..] {
                let ck = coef(fk);
                // depth_i = depth_j = depth_k: two linear equations in (u, v).
                let (a1, b1, r1) = (ci.1 - cj.1, ci.2 - cj.2, cj.0 - ci.0);
                let (a2, b2, r2) = (ci.1 - ck.1, ci.2 - ck.2, ck.0 - ci.0);
                let det = a1 * b2 - a2 * b1;
                if det.abs() > 1e-300 {
                    let (u, v) = ((r1 * b2 - r2 * b1) / det, (a1 * r2 - a2 * r1) / det);
                    if u >= 0.0 && v >= 0.0 && u + v <= 1.0 {
                        consider(u, v);
                    }
                }
            }
        }
    }
    best
}

/// Nearest point of triangle `abc` to `p` (Ericson, Real-Time Collision Detection, 5.1.5).
pub fn closest_point_on_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    closest_point_on_triangle_weights(p, a, b, c).0
}

/// `closest_point_on_triangle` and its barycentric weights `[w_a, w_b, w_c]`.
#[inline]
pub fn closest_point_on_triangle_weights(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> (DVec3, [f64; 3]) {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, [1.0, 0.0, 0.0]);
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return (b, [0.0, 1.0, 0.0]);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let t = d1 / (d1 - d3);
        return (a + ab * t, [1.0 - t, t, 0.0]);
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return (c, [0.0, 0.0, 1.0]);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let t = d2 / (d2 - d6);
        return (a + ac * t, [1.0 - t, 0.0, t]);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let t = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + (c - b) * t, [0.0, 1.0 - t, t]);
    }
    let denom = 1.0 / (va + vb + vc);
    let (v, w) = (vb * denom, vc * denom);
    (a + ab * v + ac * w, [1.0 - v - w, v, w])
}

/// Distance between segments `p1q1` and `p2q2` (Ericson 5.1.9).
pub fn segment_segment_distance(p1: DVec3, q1: DVec3, p2: DVec3, q2: DVec3) -> f64 {
    segment_segment_closest(p1, q1, p2, q2).0
}

/// [`segment_segment_distance`] and where: the parameters `s` along `p1q1`
/// and `t` along `p2q2` of the closest points.
pub fn segment_segment_closest(p1: DVec3, q1: DVec3, p2: DVec3, q2: DVec3) -> (f64, f64, f64) {
    let (d1, d2, r) = (q1 - p1, q2 - p2, p1 - p2);
    let (a, e, f) = (d1.length_squared(), d2.length_squared(), d2.dot(r));
    let (s, t);
    if a <= 0.0 && e <= 0.0 {
        return (r.length(), 0.0, 0.0);
    }
    if a <= 0.0 {
        s = 0.0;
        t = (f / e).clamp(0.0, 1.0);
    } else {
        let c = d1.dot(r);
        if e <= 0.0 {
            t = 0.0;
            s = (-c / a).clamp(0.0, 1.0);
        } else {
            let b = d1.dot(d2);
            let denom = a * e - b * b;
            let s0 = if denom > 0.0 { ((b * f - c * e) / denom).clamp(0.0, 1.0) } else { 0.0 };
            let t0 = (b * s0 + f) / e;
            if t0 < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t0 > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            } else {
                t = t0;
                s = s0;
            }
        }
    }
    (((p1 + d1 * s) - (p2 + d2 * t)).length(), s, t)
}

/// Distance between segment `s0 s1` and triangle `abc` (0 if they cross).
pub fn segment_triangle_distance(s0: DVec3, s1: DVec3, a: DVec3, b: DVec3, c: DVec3) -> f64 {
    segment_triangle_closest(s0, s1, a, b, c).0
}

/// [`segment_triangle_distance`] and the barycentric weights of the
/// triangle's point nearest to the segment (where it crosses, if it does).
pub fn segment_triangle_closest(s0: DVec3, s1: DVec3, a: DVec3, b: DVec3, c: DVec3) -> (f64, [f64; 3]) {
    if let Some((u, v)) = segment_crosses_triangle(s0, s1, a, b, c) {
        return (0.0, [1.0 - u - v, u, v]);
    }
    let ends = [s0, s1].map(|p| {
        let (q, w) = closest_point_on_triangle_weights(p, a, b, c);
        ((p - q).length(), w)
    });
    let edge = |p: DVec3, q: DVec3, place: fn(f64) -> [f64; 3]| {
        let (d, _, t) = segment_segment_closest(s0, s1, p, q);
        (d, place(t))
    };
    let edges =
        [edge(a, b, |t| [1.0 - t, t, 0.0]), edge(b, c, |t| [0.0, 1.0 - t, t]), edge(c, a, |t| [t, 0.0, 1.0 - t])];
    ends.into_iter().chain(edges).fold((f64::INFINITY, [1.0, 0.0, 0.0]), |best, x| if x.0 < best.0 { x } else { best })
}

/// Where segment `s0 s1` passes through triangle `abc` (Moller-Trumbore), as
/// the crossing's `(u, v)` (the point `a + (b - a) u + (c - a) v`).
fn segment_crosses_triangle(s0: DVec3, s1: DVec3, a: DVec3, b: DVec3, c: DVec3) -> Option<(f64, f64)> {
    let d = s1 - s0;
    let (e1, e2) = (b - a, c - a);
    let pv = d.cross(e2);
    let det = e1.dot(pv);
    if det.abs() <= 1e-300 {
        return None;
    }
    let inv = 1.0 / det;
    let tv = s0 - a;
    let u = tv.dot(pv) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let qv = tv.cross(e1);
    let v = d.dot(qv) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(qv) * inv;
    (0.0..=1.0).contains(&t).then_some((u, v))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shapes() -> Vec<Shape> {
        vec![
            Shape::Sphere { radius: 0.3 },
            Shape::Capsule { a: DVec3::new(-0.4, 0.0, 0.0), b: DVec3::new(0.4, 0.1, 0.0), radius: 0.1 },
            Shape::Plane { normal: DVec3::new(0.2, 1.0, -0.1).normalize() },
            Shape::Box { half: DVec3::new(0.3, 0.2, 0.4), rounding: 0.0 },
            Shape::Box { half: DVec3::new(0.3, 0.2, 0.4), rounding: 0.05 },
        ]
    }

    /// Points spread around the origin, deterministic.
    fn probes() -> Vec<DVec3> {
        (0..400)
            .map(|k| {
                let f = k as f64;
                DVec3::new((f * 0.731).sin(), (f * 1.37).cos(), (f * 0.291).sin() * (f * 0.07).cos()) * 0.7
            })
            .collect()
    }

    #[test]
    fn closest_surface_point_is_on_the_surface_and_sdf_is_its_distance() {
        for s in shapes() {
            for p in probes() {
                let d = s.sdf(p);
                let n = s.normal(p);
                let q = p - n * d;
                assert!(s.sdf(q).abs() < 1e-12, "{s:?} at {p}: sdf of the projection {}", s.sdf(q));
                // The sdf is 1-Lipschitz and the normal points to larger sdf.
                let ahead = s.sdf(q + n * 1e-3);
                assert!((ahead - 1e-3).abs() < 1e-6, "{s:?}: sdf 1 mm out along n = {ahead}");
            }
        }
    }

    #[test]
    fn entry_lands_on_the_dilated_surface_from_outside() {
        for s in shapes() {
            let offset = 0.01;
            for p in probes() {
                let p0 = p * 2.5 + DVec3::new(0.0, 0.9, 0.0);
                let d = -p0 * 1.2;
                match s.entry(p0, d, offset) {
                    Some(t) => {
                        let f = s.sdf(p0 + d * t) - offset;
                        assert!((0.0..=1.0).contains(&t));
                        assert!((0.0..=ROOT_TOLERANCE_M).contains(&f), "{s:?}: entry at sdf {f}");
                        // No earlier crossing.
                        for k in 0..50 {
                            let tk = t * k as f64 / 50.0;
                            assert!(s.sdf(p0 + d * tk) - offset >= -1e-12);
                        }
                    }
                    None => {
                        let start_outside = s.sdf(p0) - offset >= 0.0;
                        let (_, min) = s.segment_min(p0, d, offset);
                        assert!(!start_outside || min >= -1e-9, "{s:?}: missed an entry, min {min}");
                    }
                }
            }
        }
    }

    #[test]
    fn a_segment_passing_through_is_caught() {
        // Both ends outside a thin capsule, the segment crossing its axis.
        let s = Shape::Capsule { a: DVec3::new(0.0, 0.0, -1.0), b: DVec3::new(0.0, 0.0, 1.0), radius: 0.01 };
        let (p0, d) = (DVec3::new(-0.2, 0.05, 0.0), DVec3::new(0.4, -0.1, 0.0));
        assert!(s.sdf(p0) > 0.0 && s.sdf(p0 + d) > 0.0);
        let t = s.entry(p0, d, 0.0).expect("the segment crosses");
        assert!(s.sdf(p0 + d * t).abs() < 1e-9);
    }

    #[test]
    fn triangle_depth_matches_dense_sampling() {
        for s in shapes() {
            for (k, p) in probes().into_iter().enumerate().step_by(7) {
                let a = p * 0.6;
                let b = a + DVec3::new(0.15, 0.02 * (k as f64).sin(), 0.05);
                let c = a + DVec3::new(-0.03, -0.04, 0.17);
                let exact = s.triangle_depth(a, b, c);
                let mut sampled = f64::NEG_INFINITY;
                let m = 60;
                for i in 0..=m {
                    for j in 0..=m - i {
                        let (u, v) = (i as f64 / m as f64, j as f64 / m as f64);
                        sampled = sampled.max(-s.sdf(a + (b - a) * u + (c - a) * v));
                    }
                }
                assert!(exact >= sampled - 1e-9, "{s:?}: depth {exact} below a sample {sampled}");
                let lower = s.triangle_lower_bound(a, b, c);
                assert!(lower <= -sampled + 1e-12, "{s:?}: lower bound {lower} above a sampled sdf {}", -sampled);
                if exact > 0.0 {
                    assert!(exact - sampled < 5e-3, "{s:?}: depth {exact}, sampled {sampled}");
                }
            }
        }
    }

    #[test]
    fn the_support_bounds_every_point_and_is_reached() {
        // Along each direction (of any length), no probe point inside or on a
        // shape lies beyond its support, and surface points come within 2 %
        // of the shape's size of it.
        let pts = probes();
        for s in shapes() {
            let size = s.bound_radius().min(1.0);
            for (k, &d) in pts.iter().enumerate().step_by(7) {
                let u = (d + DVec3::new(0.1, 0.2, 0.3) * (k % 3) as f64) * (1.0 + (k % 5) as f64);
                let h = s.support(u);
                if !h.is_finite() {
                    assert!(matches!(s, Shape::Plane { .. }), "{s:?}: support {h} along {u}");
                    continue;
                }
                let mut best = f64::NEG_INFINITY;
                for &p in &pts {
                    let on = p - s.normal(p) * s.sdf(p);
                    for q in [on, p] {
                        if s.sdf(q) <= 1e-12 {
                            assert!(u.dot(q) <= h + 1e-9 * u.length(), "{s:?}: {q} beyond support {h} along {u}");
                            best = best.max(u.dot(q));
                        }
                    }
                }
                assert!(best >= h - 0.02 * size * u.length(), "{s:?}: support {h} along {u}, best point {best}");
            }
        }
        let n = DVec3::new(0.0, 0.6, 0.8);
        assert_eq!(Shape::Plane { normal: n }.support(n), 0.0);
    }

    #[test]
    fn a_clear_triangle_has_no_depth() {
        // Triangles of cloth-cell size and larger around and through each shape,
        // then triangles in planes parallel to a capsule's axis at the radius
        // plus or minus a little (down to 10x the margin): where the cheap test
        // says clear, the exact depth is <= 0.
        let pts = probes();
        let mut clear = 0;
        let mut check = |s: &Shape, a: DVec3, b: DVec3, c: DVec3| {
            let clearance = s.triangle_clearance(a, b, c);
            let is_clear = clearance > 0.0;
            let depth = s.triangle_depth(a, b, c);
            assert!(!is_clear || clearance <= -depth, "{s:?}: clear by {clearance}, yet {depth} deep: {a} {b} {c}");
            clear += usize::from(is_clear);
            (is_clear, depth)
        };
        for s in shapes() {
            for (k, &p) in pts.iter().enumerate() {
                for scale in [0.03, 0.3] {
                    let (u, v) = (pts[(k * 7 + 3) % pts.len()], pts[(k * 13 + 5) % pts.len()]);
                    check(&s, p, p + u * scale, p + v * scale);
                }
            }
        }
        let (s0, s1, r) = (DVec3::new(-0.4, 0.0, 0.0), DVec3::new(0.4, 0.1, 0.0), 0.1);
        let rod = Shape::Capsule { a: s0, b: s1, radius: r };
        let axis = (s1 - s0).normalize();
        let mut grazing = 0;
        for k in 0..200 {
            let turn = k as f64 * 0.37;
            let m = glam::DQuat::from_axis_angle(axis, turn) * axis.any_orthonormal_vector();
            let side = axis.cross(m);
            let off = [1e-3, 1e-6, 1e-8, -1e-8, -1e-6][k % 5];
            let base = s0 + (s1 - s0) * ((k as f64 * 0.61).fract()) + m * (r + off);
            let l = [0.03, 0.2][k % 2];
            let (a, b, c) = (base, base + axis * l + side * (0.3 * l), base + side * l - axis * (0.2 * l));
            let (is_clear, depth) = check(&rod, a, b, c);
            // Parallel to the axis at `off` outside: clear, and the claim is tight.
            assert_eq!(is_clear, off > 0.0, "{off}: depth {depth}");
            grazing += usize::from(is_clear && depth > -1e-7);
        }
        // A sphere, with triangles in tangent planes at the radius plus or
        // minus a little, around the point of contact.
        let ball = Shape::Sphere { radius: 0.3 };
        for k in 0..200 {
            let d = DVec3::new((k as f64 * 0.7).sin(), (k as f64 * 1.3).cos(), 0.4).normalize();
            let (u, w) = (d.any_orthonormal_vector(), d.cross(d.any_orthonormal_vector()));
            let off = [1e-3, 1e-6, 1e-8, -1e-8, -1e-6][k % 5];
            let l = [0.03, 0.2][k % 2];
            let base = d * (0.3 + off) - u * (0.3 * l) - w * (0.3 * l);
            let (is_clear, depth) = check(&ball, base, base + u * l, base + w * l);
            assert_eq!(is_clear, off > 0.0, "{off}: depth {depth}");
            grazing += usize::from(is_clear && depth > -1e-7);
        }
        // The test has to claim something, also right at the surface, to be tested.
        assert!(clear > 500 && grazing >= 80, "{clear} clear, {grazing} within 0.1 um");
    }
}
