// collide.wgsl: docs/physics.md §4-5 on one point, after its step, against
// every collider in the scene's order, each seeing the previous one's result.
// Mirrors the CPU reference: crates/tela/src/cpu/contact.rs (which path a
// collider takes), colliders.rs (`project`, `reflect_on`), shapes.rs (sdf,
// normal, entry) and collide.rs (the paper's sphere methods).
//
// The decisions and responses are in double-float (docs/physics.md §3.1):
// positions relative to a collider, every sdf and its threshold, normals,
// reflected velocities, ray-sphere's entry and placed point, as the CPU does
// them in f64; only the step's small motion d and a rotation by the f32
// quaternion are f32. An f32 pre-test skips the points far from a collider;
// ahead of it, before any double-float work, a looser one in f32 alone
// (`coarse_rel`) that lets every point through that the pre-test would.
//
// Per point and collider, for step s of S (1-based):
// 1. Poses (§4.4): the step starts at the pose after substep s - 1 and ends at
//    the pose after substep s: translation a + (b - a) s / S, rotation the
//    slerp, taken as q(f) = turn(f angle) q_start with the frame's turn (axis,
//    angle) computed on the host in f64 (the same function as the CPU's slerp;
//    acos of a near-1 dot product in f32 would lose a small turn); the last
//    substep ends at the frame's end pose exactly.
// 2. The paper's methods on a sphere (`reflect`, `ray-sphere`; §5.1-5.2), the
//    CPU's fast path, at the lerped centre c = start + (end - start) s / S:
//    detection |p - c| < R = r + o; reflect: n = (p - c) / |p - c|, if v . n < 0,
//    v <- v - 2 (v . n) n; ray-sphere: the smallest root t in [0, 1] of
//    |p0 + t d - c| = R (stable roots), move there and reflect; no root:
//    p <- c + R n.
// 3. `reflect` on any other shape (§5.1): if sdf(p_l) - o < 0 at the end pose,
//    reflect an approaching velocity on the outward normal; the position stays.
// 4. `project` (§5.3, its steps 1-6, sdf evaluations in double-float, with a skin):
//    4.1 Relative path: p_l = R_end^T (p - t_end), and the step's motion
//        relative to the collider
//        d = R_start^T ((p - p0) - (t_end - t_start) + (turn^T - 1)(p - t_end)),
//        every term small or rotated by a small turn, so that d keeps f32's
//        relative precision; p0_l = p_l - d. Pre-test first: a path that keeps
//        farther from the translation than the bounding radius plus o cannot
//        touch (|d| <= |p - p0| + |t_end - t_start| + |turn| |p - t_end|;
//        planes are always tested).
//    4.2 Contact if p_l is inside the GPU's collision surface or the path
//        dips into it. The GPU's surface is the CPU's dilated by one skin,
//        SKIN_REL scale + SKIN_MIN with scale = |p - t| (for a plane the terms
//        of n . p): it covers a rotation by the f32 quaternion and the f32
//        metrics, so that a point found outside is outside in any of them.
//    4.3 Entry and slide (p0_l outside the GPU's surface): the smallest root t
//        in [0, 1] of sdf(p0_l + t d) - o = 0 on the bracket [0, t_in] (t_in = 1
//        if the end is inside, else the minimum of the convex sdf along the
//        segment: closed form for spheres and planes, golden section
//        otherwise), by regula falsi with the Illinois modification, then
//        bisection, ENTRY_STEPS evaluations at most; skipped when the segment
//        is shorter than its ends' distances. A point resting on the surface
//        starts within its skin (rounding puts it on either side): it is
//        touching, t = 0 if it ends inside. With n the normal at the entry,
//        r = (1 - t) d, r_t = r - (r . n) n, the point moves by
//        -(r . n) n - r_t min(1, mu max(0, -(r . n)) / |r_t|) from p_l: to the
//        entry, then along the tangent plane, shortened by Coulomb friction.
//    4.4 Already inside (p0_l deeper than the skin, p_l inside): to the
//        closest surface point, a move of -(sdf(p_l) - o) n(p_l).
//    4.5 Skin and final check: the move is rotated into the world and added to
//        the two-float position; the stored position is evaluated again and,
//        while it is less than half a skin outside the CPU's surface, pushed out
//        along its normal to the GPU's surface (at most 4 pushes, each growing).
//    4.6 Velocity, relative to the collider's at the contact,
//        v_c = ((t_end - t_start) + (turn - 1) R_start x_l) / dt: if v_n < 0,
//        v_n <- -e v_n and v_t <- v_t max(0, 1 - mu (1 + e) |v_n| / |v_t|), added
//        to the two-float velocity as one increment.

const SHAPE_SPHERE: u32 = 0u;
const SHAPE_CAPSULE: u32 = 1u;
const SHAPE_PLANE: u32 = 2u;
const SHAPE_BOX: u32 = 3u;

const RESPONSE_REFLECT: u32 = 0u;
const RESPONSE_RAY_SPHERE: u32 = 1u;
const RESPONSE_PROJECT: u32 = 2u;

// Evaluations of the entry search (half regula falsi, half bisection): the
// bracket ends below f32's resolution of t.
const ENTRY_STEPS: u32 = 40u;
// Golden-section steps for the minimum of a convex function on [0, 1]:
// 0.618^32 = 2e-7 of the interval.
const GOLDEN_STEPS: u32 = 32u;
const GOLDEN_R: f32 = 0.618033988749895;
// The skin, SKIN_REL scale + SKIN_MIN (step 4.2): 2^-21 is eight f32 half-ulps
// of the numbers the sdf cancels, so that half a skin stays above the rounding
// of relative_to, a rotation by an f32 quaternion and the sdf itself;
// SKIN_MIN is the CPU's SKIN_M, for points at the reference point itself.
const SKIN_REL: f32 = 4.76837158e-7;
const SKIN_MIN: f32 = 1e-12;
const F32_EPSILON: f32 = 1.1920929e-7;

// One collider through one frame (mirrored by `crate::layout::ColliderRecord`).
struct ColliderRecord {
    // Translation at the frame's start, hi + lo, in m.
    start_hi: vec3<f32>,
    // SHAPE_*.
    kind: u32,
    start_lo: vec3<f32>,
    // RESPONSE_*.
    response: u32,
    // Translation at the frame's end, hi + lo.
    end_hi: vec3<f32>,
    // Radius offset o in m.
    offset: f32,
    end_lo: vec3<f32>,
    // Restitution e.
    restitution: f32,
    // Rotations at the frame's start and end, [x, y, z, w].
    rot_start: vec4<f32>,
    rot_end: vec4<f32>,
    // rot_end = turn * rot_start: unit axis (xyz, world) and angle in rad (w).
    turn: vec4<f32>,
    // Sphere: unused; capsule: a; plane: the unit normal; box: half - rounding.
    p0: vec3<f32>,
    // Sphere, capsule: the radius; box: the rounding.
    radius: f32,
    // Capsule: b.
    p1: vec3<f32>,
    // Coulomb friction mu.
    friction: f32,
    // end - start of the translation, in f64 rounded once.
    motion: vec3<f32>,
    // Bounding radius plus offset: a point farther than this from the
    // translation is outside; negative: unbounded (a plane).
    reach: f32,
    // How far the collision surface lies outside the core (sphere, capsule:
    // r + o; box: rounding + o; plane: o), f64 split hi + lo; a sphere's R.
    collision_radius: f32,
    collision_radius_lo: f32,
    // R^2 as the CPU rounds it, hi + lo (spheres).
    radius2: vec2<f32>,
    // The low part of `motion`.
    motion_lo: vec3<f32>,
    _pad0: f32,
    // The low parts of p0 and p1 (the f64 values split hi + lo).
    p0_lo: vec3<f32>,
    _pad1: f32,
    p1_lo: vec3<f32>,
    _pad2: f32,
}

@group(0) @binding(7) var<storage, read> colliders: array<ColliderRecord>;

// ---- Double-float arithmetic (docs/physics.md §3.1) ----
// A value is hi + lo (|lo| <= ulp(hi) / 2 after renormalising), 48 bits:
// two-sum for sums, Dekker's two-product for products. Every rounded
// result that an error term is taken from is multiplied by `params.one`, so
// that the compiler cannot fold the error term to zero (see two_sum).

// A scalar double-float.
struct Df1 {
    hi: f32,
    lo: f32,
}

fn df1(x: f32) -> Df1 {
    return Df1(x, 0.0);
}

fn two_sum1(a: f32, b: f32) -> Df1 {
    let s = (a + b) * params.one;
    let bb = (s - a) * params.one;
    return Df1(s, (a - (s - bb)) + (b - bb));
}

// a + b = s + err exactly if |a| >= |b| or a = 0.
fn fast_two_sum1(a: f32, b: f32) -> Df1 {
    let s = (a + b) * params.one;
    return Df1(s, b - (s - a) * params.one);
}

fn fast_two_sum3(a: vec3<f32>, b: vec3<f32>) -> Df3 {
    let s = (a + b) * params.one;
    return Df3(s, b - (s - a) * params.one);
}

// a b = p + err exactly: Dekker's product on Veltkamp's halves (12 bits
// each, so every partial product is exact). Not `fma`: lavapipe lowers it to a
// multiply and an add, which loses err (crates/tela-gpu/tests/double_float.rs).
fn split_halves1(a: f32) -> Df1 {
    let c = (4097.0 * a) * params.one;
    let big = (c - a) * params.one;
    let hi = (c - big) * params.one;
    return Df1(hi, a - hi);
}

fn two_prod1(a: f32, b: f32) -> Df1 {
    let p = (a * b) * params.one;
    let x = split_halves1(a);
    let y = split_halves1(b);
    return Df1(p, (((x.hi * y.hi - p) + x.hi * y.lo) + x.lo * y.hi) + x.lo * y.lo);
}

fn split_halves3(a: vec3<f32>) -> Df3 {
    let c = (4097.0 * a) * params.one;
    let big = (c - a) * params.one;
    let hi = (c - big) * params.one;
    return Df3(hi, a - hi);
}

fn two_prod3(a: vec3<f32>, b: vec3<f32>) -> Df3 {
    let p = (a * b) * params.one;
    let x = split_halves3(a);
    let y = split_halves3(b);
    return Df3(p, (((x.hi * y.hi - p) + x.hi * y.lo) + x.lo * y.hi) + x.lo * y.lo);
}

fn df1_add(a: Df1, b: Df1) -> Df1 {
    let s = two_sum1(a.hi, b.hi);
    return fast_two_sum1(s.hi, s.lo + (a.lo + b.lo));
}

fn df1_neg(a: Df1) -> Df1 {
    return Df1(-a.hi, -a.lo);
}

fn df1_mul(a: Df1, b: Df1) -> Df1 {
    let p = two_prod1(a.hi, b.hi);
    return fast_two_sum1(p.hi, p.lo + (a.hi * b.lo + a.lo * b.hi));
}

fn df1_div(a: Df1, b: Df1) -> Df1 {
    let q = a.hi / b.hi;
    let p = two_prod1(q, b.hi);
    let r = ((a.hi - p.hi) - p.lo) + (a.lo - q * b.lo);
    return fast_two_sum1(q, r / b.hi);
}

// sqrt of a >= 0 (0 for a <= 0), one Newton correction on f32's root.
fn df1_sqrt(a: Df1) -> Df1 {
    if !(a.hi > 0.0) {
        return df1(0.0);
    }
    let s = sqrt(a.hi);
    let p = two_prod1(s, s);
    let r = ((a.hi - p.hi) - p.lo) + a.lo;
    return fast_two_sum1(s, r / (2.0 * s));
}

fn df3_add(a: Df3, b: Df3) -> Df3 {
    let s = two_sum(a.hi, b.hi);
    return fast_two_sum3(s.hi, s.lo + (a.lo + b.lo));
}

fn df3_sub(a: Df3, b: Df3) -> Df3 {
    return df3_add(a, Df3(-b.hi, -b.lo));
}

fn df3_scale(a: Df3, k: Df1) -> Df3 {
    let p = two_prod3(a.hi, vec3<f32>(k.hi));
    return fast_two_sum3(p.hi, p.lo + (a.hi * k.lo + a.lo * k.hi));
}

fn df3_div(a: Df3, k: Df1) -> Df3 {
    let q = a.hi / k.hi;
    let p = two_prod3(q, vec3<f32>(k.hi));
    let r = ((a.hi - p.hi) - p.lo) + (a.lo - q * k.lo);
    return fast_two_sum3(q, r / k.hi);
}

// a . b.
fn df3_dot(a: Df3, b: Df3) -> Df1 {
    let p = two_prod3(a.hi, b.hi);
    let s1 = two_sum1(p.hi.x, p.hi.y);
    let s2 = two_sum1(s1.hi, p.hi.z);
    let low = (s1.lo + s2.lo) + ((p.lo.x + p.lo.y + p.lo.z) + (dot(a.hi, b.lo) + dot(a.lo, b.hi)));
    return fast_two_sum1(s2.hi, low);
}

fn df3_length(a: Df3) -> Df1 {
    return df1_sqrt(df3_dot(a, a));
}

// The value rounded to f32.
fn df3_f32(a: Df3) -> vec3<f32> {
    return a.hi + a.lo;
}

// A translation as hi + offset (offset = lo + motion so far).
struct Centre {
    hi: vec3<f32>,
    offset: vec3<f32>,
}

// x - c for a two-float x, rounded once at the end.
fn relative_to(x: Df3, c: Centre) -> vec3<f32> {
    let d = two_sum(x.hi, -c.hi);
    return d.hi + (d.lo + (x.lo - c.offset));
}

// q1 q2.
fn quat_mul(a: vec4<f32>, b: vec4<f32>) -> vec4<f32> {
    return vec4<f32>(a.w * b.xyz + b.w * a.xyz + cross(a.xyz, b.xyz), a.w * b.w - dot(a.xyz, b.xyz));
}

// The rotation after substep s of the frame (0: its start).
fn rotation_at(c: ColliderRecord, s: u32) -> vec4<f32> {
    if s >= params.substeps {
        return c.rot_end;
    }
    if s == 0u || c.turn.w == 0.0 {
        return c.rot_start;
    }
    let half = 0.5 * c.turn.w * (f32(s) / f32(params.substeps));
    return normalize(quat_mul(vec4<f32>(c.turn.xyz * sin(half), cos(half)), c.rot_start));
}

// q v q^-1 (glam's DQuat * DVec3).
fn rotate(q: vec4<f32>, v: vec3<f32>) -> vec3<f32> {
    let b = q.xyz;
    return v * (q.w * q.w - dot(b, b)) + b * (2.0 * dot(v, b)) + cross(b, v) * (2.0 * q.w);
}

fn rotate_inv(q: vec4<f32>, v: vec3<f32>) -> vec3<f32> {
    return rotate(vec4<f32>(-q.xyz, q.w), v);
}

// (R - 1) v for the rotation by `angle` about the unit `axis` (Rodrigues),
// with the relative precision of a small angle.
fn turn_minus_one(axis: vec3<f32>, angle: f32, v: vec3<f32>) -> vec3<f32> {
    let s = sin(0.5 * angle);
    let across = cross(axis, v);
    return sin(angle) * across + (2.0 * s * s) * cross(axis, across);
}

// ---- Shapes in their local frame (shapes.rs) ----

fn closest_on_segment(p: vec3<f32>, a: vec3<f32>, b: vec3<f32>) -> vec3<f32> {
    let ab = b - a;
    let len2 = dot(ab, ab);
    if len2 <= 0.0 {
        return a;
    }
    return a + ab * clamp(dot(p - a, ab) / len2, 0.0, 1.0);
}

// Signed distance to the box |p_k| <= h_k.
fn box_core_sdf(p: vec3<f32>, h: vec3<f32>) -> f32 {
    let q = abs(p) - h;
    return length(max(q, vec3<f32>(0.0))) + min(max(q.x, max(q.y, q.z)), 0.0);
}

fn sign_of(x: f32) -> f32 {
    return select(1.0, -1.0, x < 0.0);
}

fn box_normal(p: vec3<f32>, h: vec3<f32>) -> vec3<f32> {
    let q = abs(p) - h;
    let sg = vec3<f32>(sign_of(p.x), sign_of(p.y), sign_of(p.z));
    if max(q.x, max(q.y, q.z)) > 0.0 {
        return normalize(max(q, vec3<f32>(0.0)) * sg);
    }
    // Inside: the face nearest to p.
    if q.x >= q.y && q.x >= q.z {
        return vec3<f32>(sg.x, 0.0, 0.0);
    }
    if q.y >= q.z {
        return vec3<f32>(0.0, sg.y, 0.0);
    }
    return vec3<f32>(0.0, 0.0, sg.z);
}

// glam's any_orthonormal_vector of the normalised axis (+y for a zero axis).
fn any_perpendicular(axis: vec3<f32>) -> vec3<f32> {
    let len = length(axis);
    if !(len > 0.0) {
        return vec3<f32>(0.0, 1.0, 0.0);
    }
    let u = axis / len;
    let sg = sign_of(u.z);
    let a = -1.0 / (sg + u.z);
    return vec3<f32>(u.x * u.y * a, sg + u.y * u.y * a, -u.y);
}

// Signed distance to the true surface (negative inside).
fn shape_sdf(c: ColliderRecord, p: vec3<f32>) -> f32 {
    if c.kind == SHAPE_SPHERE {
        return length(p) - c.radius;
    }
    if c.kind == SHAPE_CAPSULE {
        return length(p - closest_on_segment(p, c.p0, c.p1)) - c.radius;
    }
    if c.kind == SHAPE_PLANE {
        return dot(c.p0, p);
    }
    return box_core_sdf(p, c.p0) - c.radius;
}

// Outward unit normal at (or nearest to) p.
fn shape_normal(c: ColliderRecord, p: vec3<f32>) -> vec3<f32> {
    if c.kind == SHAPE_SPHERE {
        let len = length(p);
        if len > 0.0 {
            return p * (1.0 / len);
        }
        return vec3<f32>(0.0, 1.0, 0.0);
    }
    if c.kind == SHAPE_CAPSULE {
        let off = p - closest_on_segment(p, c.p0, c.p1);
        let len = length(off);
        if len > 0.0 {
            return off * (1.0 / len);
        }
        return any_perpendicular(c.p1 - c.p0);
    }
    if c.kind == SHAPE_PLANE {
        return c.p0;
    }
    return box_normal(p, c.p0);
}

// sdf - o - skin along p0 + t d (p0 double-float, t d exact), in double-float
// rounded once: the entry is found to f32's resolution of t, not of p0.
fn along(c: ColliderRecord, p0: Df3, d: vec3<f32>, skin: f32, t: f32) -> f32 {
    return collision_sdf_df(c, df3_add(p0, two_prod3(d, vec3<f32>(t)))).hi - skin;
}

// Where along p0 + t d, t in [0, 1], sdf - o is smallest: (t, value).
fn segment_min(c: ColliderRecord, p0: Df3, d: vec3<f32>, o: f32) -> vec2<f32> {
    var t = 0.0;
    if c.kind == SHAPE_SPHERE {
        let dd = dot(d, d);
        if dd > 0.0 {
            t = clamp(-dot(df3_f32(p0), d) / dd, 0.0, 1.0);
        }
    } else if c.kind == SHAPE_PLANE {
        t = select(0.0, 1.0, dot(c.p0, d) < 0.0);
    } else {
        // Golden section on the convex sdf.
        var lo = 0.0;
        var hi = 1.0;
        var x1 = hi - GOLDEN_R * (hi - lo);
        var x2 = lo + GOLDEN_R * (hi - lo);
        var f1 = along(c, p0, d, o, x1);
        var f2 = along(c, p0, d, o, x2);
        for (var k = 0u; k < GOLDEN_STEPS; k++) {
            if f1 <= f2 {
                hi = x2;
                x2 = x1;
                f2 = f1;
                x1 = hi - GOLDEN_R * (hi - lo);
                f1 = along(c, p0, d, o, x1);
            } else {
                lo = x1;
                x1 = x2;
                f1 = f2;
                x2 = lo + GOLDEN_R * (hi - lo);
                f2 = along(c, p0, d, o, x2);
            }
        }
        // The ends are candidates too: golden section never evaluates them.
        t = 0.5 * (lo + hi);
        var best = along(c, p0, d, o, t);
        let f_start = along(c, p0, d, o, 0.0);
        if f_start <= best {
            t = 0.0;
            best = f_start;
        }
        if along(c, p0, d, o, 1.0) < best {
            t = 1.0;
        }
    }
    return vec2<f32>(t, along(c, p0, d, o, t));
}

// The root in [lo, hi] with f(lo) >= 0 > f(hi), as the outside end of the
// final bracket: regula falsi with the Illinois modification, then bisection.
fn outside_root(c: ColliderRecord, p0: Df3, d: vec3<f32>, o: f32, lo_in: f32, f_lo_in: f32, hi_in: f32, f_hi_in: f32) -> f32 {
    var lo = lo_in;
    var f_lo = f_lo_in;
    var hi = hi_in;
    var f_hi = f_hi_in;
    var side = 0;
    for (var k = 0u; k < ENTRY_STEPS; k++) {
        if f_lo <= 0.0 || hi - lo <= F32_EPSILON * max(abs(hi), 1e-30) {
            break;
        }
        var t = 0.5 * (lo + hi);
        if k < ENTRY_STEPS / 2u {
            t = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
        }
        if !(t > lo && t < hi) {
            t = 0.5 * (lo + hi);
        }
        if t <= lo || t >= hi {
            break;
        }
        let ft = along(c, p0, d, o, t);
        if ft < 0.0 {
            hi = t;
            f_hi = ft;
            if side == -1 {
                f_lo *= 0.5;
            }
            side = -1;
        } else {
            lo = t;
            f_lo = ft;
            if side == 1 {
                f_hi *= 0.5;
            }
            side = 1;
        }
    }
    return lo;
}

// The smallest t in [0, 1] where p0 + t d (p0 outside) meets the surface
// dilated by o; negative if the segment stays outside.
fn entry(c: ColliderRecord, p0: Df3, d: vec3<f32>, o: f32) -> f32 {
    let f0 = along(c, p0, d, o, 0.0);
    if !(f0 >= 0.0) {
        return -1.0;
    }
    let f1 = along(c, p0, d, o, 1.0);
    var hi = 1.0;
    var f_hi = f1;
    if !(f1 < 0.0) {
        // The sdf is 1-Lipschitz: a segment shorter than its ends' distances cannot dip in.
        if min(f0, f1) >= length(d) {
            return -1.0;
        }
        let m = segment_min(c, p0, d, o);
        if m.y >= 0.0 {
            return -1.0;
        }
        hi = m.x;
        f_hi = m.y;
    }
    return outside_root(c, p0, d, o, 0.0, f0, hi, f_hi);
}

// ---- Shapes in double-float (the decisions and normals of steps 3-4) ----
// The shape's parameters and its surface distance (r + o, rounding + o, o)
// are the f64 values split hi + lo, so that sdf - o is known to ~1e-15 of the
// numbers it cancels, as on the CPU.

fn surface_df(c: ColliderRecord) -> Df1 {
    return Df1(c.collision_radius, c.collision_radius_lo);
}

fn df3_abs(a: Df3) -> Df3 {
    return Df3(abs(a.hi), select(a.lo, -a.lo, a.hi < vec3<f32>(0.0)));
}

// q v q^-1 of a double-float v: exact for the identity, f32's rotation otherwise.
fn rotate_df(q: vec4<f32>, v: Df3) -> Df3 {
    return two_sum(rotate(q, v.hi), rotate(q, v.lo));
}

fn rotate_inv_df(q: vec4<f32>, v: Df3) -> Df3 {
    return rotate_df(vec4<f32>(-q.xyz, q.w), v);
}

// The closest point to p of the capsule's axis, a + (b - a) t, on that
// line to double-float (t itself in f32: an error along the axis changes the
// distance only in second order).
fn capsule_axis_point(c: ColliderRecord, p: Df3) -> Df3 {
    let a = Df3(c.p0, c.p0_lo);
    let ab = df3_sub(Df3(c.p1, c.p1_lo), a);
    let abf = df3_f32(ab);
    let len2 = dot(abf, abf);
    if len2 <= 0.0 {
        return a;
    }
    let t = clamp(dot(df3_f32(p) - c.p0, abf) / len2, 0.0, 1.0);
    if t == 0.0 {
        return a;
    }
    if t == 1.0 {
        return Df3(c.p1, c.p1_lo);
    }
    return df3_add(a, df3_scale(ab, df1(t)));
}

// q = |p| - h of the box core, and its positive part.
fn box_q_df(c: ColliderRecord, p: Df3) -> Df3 {
    return df3_sub(df3_abs(p), Df3(c.p0, c.p0_lo));
}

fn df3_positive(a: Df3) -> Df3 {
    let keep = a.hi > vec3<f32>(0.0);
    return Df3(select(vec3<f32>(0.0), a.hi, keep), select(vec3<f32>(0.0), a.lo, keep));
}

// The larger of two double-floats.
fn df1_max(a: Df1, b: Df1) -> Df1 {
    if a.hi > b.hi || (a.hi == b.hi && a.lo >= b.lo) {
        return a;
    }
    return b;
}

// sdf(p) - o, negative inside the collision surface.
fn collision_sdf_df(c: ColliderRecord, p: Df3) -> Df1 {
    let surface = df1_neg(surface_df(c));
    if c.kind == SHAPE_SPHERE {
        return df1_add(df3_length(p), surface);
    }
    if c.kind == SHAPE_CAPSULE {
        return df1_add(df3_length(df3_sub(p, capsule_axis_point(c, p))), surface);
    }
    if c.kind == SHAPE_PLANE {
        return df1_add(df3_dot(Df3(c.p0, c.p0_lo), p), surface);
    }
    let q = box_q_df(c, p);
    let inner = df1_max(Df1(q.hi.x, q.lo.x), df1_max(Df1(q.hi.y, q.lo.y), Df1(q.hi.z, q.lo.z)));
    var core = df3_length(df3_positive(q));
    if inner.hi < 0.0 {
        core = inner;
    }
    return df1_add(core, surface);
}

fn df3_normalize(a: Df3) -> Df3 {
    return df3_div(a, df3_length(a));
}

// The outward unit normal at (or nearest to) p, in double-float (as shape_normal).
fn shape_normal_df(c: ColliderRecord, p: Df3) -> Df3 {
    if c.kind == SHAPE_SPHERE {
        if df3_f32(p).x == 0.0 && df3_f32(p).y == 0.0 && df3_f32(p).z == 0.0 {
            return Df3(vec3<f32>(0.0, 1.0, 0.0), vec3<f32>(0.0));
        }
        return df3_normalize(p);
    }
    if c.kind == SHAPE_CAPSULE {
        let off = df3_sub(p, capsule_axis_point(c, p));
        if !(length(df3_f32(off)) > 0.0) {
            return Df3(any_perpendicular(c.p1 - c.p0), vec3<f32>(0.0));
        }
        return df3_normalize(off);
    }
    if c.kind == SHAPE_PLANE {
        return Df3(c.p0, c.p0_lo);
    }
    let q = box_q_df(c, p);
    let sg = vec3<f32>(sign_of(p.hi.x), sign_of(p.hi.y), sign_of(p.hi.z));
    if max(q.hi.x, max(q.hi.y, q.hi.z)) > 0.0 {
        let out = df3_positive(q);
        return df3_normalize(Df3(out.hi * sg, out.lo * sg));
    }
    // Inside: the face nearest to p.
    let n = box_normal(df3_f32(p), c.p0);
    return Df3(n, vec3<f32>(0.0));
}

// The translation after substep s in double-float (step 1): the frame's end
// pose at s = S, else start + motion s / S as the CPU's lerp.
fn translation_df(c: ColliderRecord, s: u32) -> Df3 {
    if s >= params.substeps {
        return Df3(c.end_hi, c.end_lo);
    }
    return paper_centre(c, s);
}

// ---- Responses ----

// x - (translation after substep s) in f32 alone, and a bound on how far it
// can be from the double-float one rounded to f32: 1e-4 of the magnitudes
// involved, some 1000 times f32's rounding of them. The coarse tests reject
// only what the pre-test after them rejects too; a NaN or an infinity either
// makes both reject or lets the pre-test decide, as before.
fn coarse_rel(c: ColliderRecord, x: Df3, s: u32) -> vec4<f32> {
    var t = c.end_hi;
    if s < params.substeps {
        t = c.start_hi + c.motion * (f32(s) / f32(params.substeps));
    }
    let size = dot(abs(x.hi), vec3<f32>(1.0)) + dot(abs(c.start_hi) + abs(c.end_hi) + abs(c.motion), vec3<f32>(1.0));
    return vec4<f32>(x.hi - t, 1e-4 * size);
}

// The paper's centre after substep s, start + motion s / S as the CPU
// computes it in f64 (step 2), in double-float: s / S too, exactly enough.
fn paper_centre(c: ColliderRecord, s: u32) -> Df3 {
    let big_s = f32(params.substeps);
    let f_hi = f32(s) / big_s;
    let back = two_prod1(f_hi, big_s);
    let f = Df1(f_hi, ((f32(s) - back.hi) - back.lo) / big_s);
    return df3_add(Df3(c.start_hi, c.start_lo), df3_scale(Df3(c.motion, c.motion_lo), f));
}

// v - 2 (v . n) n if v . n < 0, in double-float (n a unit double-float).
fn reflect_velocity_df(v: Df3, n: Df3) -> Df3 {
    let vn = df3_dot(v, n);
    if vn.hi < 0.0 {
        return df3_add(v, df3_scale(n, Df1(-2.0 * vn.hi, -2.0 * vn.lo)));
    }
    return v;
}

// |q|^2 - r2, in double-float, rounded to f32 (its sign and size).
fn sphere_excess(q: Df3, r2: Df1) -> f32 {
    return df1_add(df3_dot(q, q), df1_neg(r2)).hi;
}

// Step 2's entry parameter: the smallest t in [0, 1] with |p0 + t d| = R
// (p0 relative to the centre) from the stable roots
// q = -(b + sign(b) sqrt(b^2 - 4ae)) / 2, t = q / a and t = e / q, in f32 but
// for e = |p0|^2 - R^2, which cancels and is taken in double-float; then one
// Newton step on the double-float |p0 + t d|^2 - R^2. Negative when none.
fn ray_sphere_entry_df(p0: Df3, d: Df3, r2: Df1) -> Df1 {
    let df = df3_f32(d);
    let a = dot(df, df);
    let b = 2.0 * dot(df, df3_f32(p0));
    let e = sphere_excess(p0, r2);
    let disc = b * b - 4.0 * a * e;
    if !(a > 0.0) || disc < 0.0 {
        return df1(-1.0);
    }
    let sign_b = select(-1.0, 1.0, b >= 0.0);
    let q = -(b + sign_b * sqrt(disc)) * 0.5;
    if q == 0.0 {
        return df1(-1.0);
    }
    let t0 = q / a;
    let t1 = e / q;
    let lo = min(t0, t1);
    let hi = max(t0, t1);
    var t = -1.0;
    if lo >= 0.0 && lo <= 1.0 {
        t = lo;
    } else if hi >= 0.0 && hi <= 1.0 {
        t = hi;
    } else {
        return df1(-1.0);
    }
    let at = df3_add(p0, df3_scale(d, df1(t)));
    let slope = 2.0 * dot(df3_f32(at), df);
    if slope != 0.0 {
        let step = sphere_excess(at, r2) / slope;
        // The correction is a rounding's worth: it stays within [0, 1] but at its ends.
        if abs(step) < 1e-3 {
            let tt = two_sum1(t, -step);
            if tt.hi >= 0.0 && tt.hi <= 1.0 {
                return tt;
            }
        }
    }
    return df1(t);
}

// A point's state around its step.
struct Contact {
    x: Df3,
    v: Df3,
}

// Step 2: the paper's methods on a sphere, in double-float: relative
// position x - c, the test |x - c|^2 < R^2 (R^2 as the CPU rounds it), the
// normal, the reflected velocity, the entry and the placed point. An f32
// pre-test with a margin far above its rounding skips the far points.
fn collide_paper_sphere(c: ColliderRecord, x0: Df3, x: Df3, v: Df3, s: u32) -> Contact {
    var out = Contact(x, v);
    let big_r = c.collision_radius;
    let coarse = coarse_rel(c, x, s);
    let reach = big_r * 1.001 + coarse.w;
    if !(dot(coarse.xyz, coarse.xyz) < reach * reach) {
        return out;
    }
    let centre = paper_centre(c, s);
    let rel = df3_sub(x, centre);
    let near = df3_f32(rel);
    if !(dot(near, near) < big_r * big_r * (1.0 + 1e-5)) {
        return out;
    }
    let r2 = Df1(c.radius2.x, c.radius2.y);
    let dist2 = df3_dot(rel, rel);
    if !(df1_add(dist2, df1_neg(r2)).hi < 0.0) {
        return out;
    }
    if c.response == RESPONSE_REFLECT {
        let dist = df1_sqrt(dist2);
        if dist.hi > 0.0 {
            out.v = reflect_velocity_df(v, df3_div(rel, dist));
        }
        return out;
    }
    let p0 = df3_sub(x0, centre);
    let t = ray_sphere_entry_df(p0, df3_sub(x, x0), r2);
    var hit: Df3;
    if t.hi >= 0.0 {
        hit = df3_add(p0, df3_scale(df3_sub(x, x0), t));
    } else {
        let dist = df1_sqrt(dist2);
        // A point exactly at the centre has no radial direction: push it up.
        var n = Df3(vec3<f32>(0.0, 1.0, 0.0), vec3<f32>(0.0));
        if dist.hi > 0.0 {
            n = df3_div(rel, dist);
        }
        hit = df3_scale(n, Df1(c.collision_radius, c.collision_radius_lo));
    }
    out.x = df3_add(centre, hit);
    out.v = reflect_velocity_df(v, df3_div(hit, df3_length(hit)));
    return out;
}

// Step 3: reflect on any shape, at the step's end pose, in double-float:
// the local position, the test sdf - o < 0, the normal and the reflection.
fn collide_reflect(c: ColliderRecord, x: Df3, v: Df3, s: u32) -> Df3 {
    let coarse = coarse_rel(c, x, s);
    let reach = c.reach * 1.001 + coarse.w;
    if c.reach >= 0.0 && !(dot(coarse.xyz, coarse.xyz) <= reach * reach) {
        return v;
    }
    let rel = df3_sub(x, translation_df(c, s));
    let near = df3_f32(rel);
    if c.reach >= 0.0 && !(dot(near, near) <= c.reach * c.reach) {
        return v;
    }
    let q = rotation_at(c, s);
    let l = rotate_inv_df(q, rel);
    // A NaN position is not a contact.
    if !(collision_sdf_df(c, l).hi < 0.0) {
        return v;
    }
    return reflect_velocity_df(v, rotate_df(q, shape_normal_df(c, l)));
}

// Step 4: project.
fn collide_project(c: ColliderRecord, x0: Df3, x: Df3, v: Df3, s: u32) -> Contact {
    var out = Contact(x, v);
    let dx = (x.hi - x0.hi) + (x.lo - x0.lo);
    let angle = c.turn.w / f32(params.substeps);
    if c.reach >= 0.0 {
        // 4.1's pre-test on coarse_rel: its far and moved are within
        // coarse.w of 4.1's (moved: of each end's), so this bound is looser.
        let coarse = coarse_rel(c, x, s);
        let cfar = length(coarse.xyz);
        let cmoved = length(coarse_rel(c, x, s - 1u).xyz - coarse.xyz);
        let slack = 3.0 * coarse.w * (1.0 + abs(angle)) + 1e-3 * c.reach;
        if cfar - length(dx) - cmoved - abs(angle) * cfar > c.reach + slack {
            return out;
        }
    }
    let t_end = translation_df(c, s);
    let t_start = translation_df(c, s - 1u);
    let rel1 = df3_sub(x, t_end);
    let rel1f = df3_f32(rel1);
    let moved = df3_f32(df3_sub(t_end, t_start));
    // 4.1, the pre-test: |d| <= |dx| + |moved| + |angle| |rel1|.
    let far = length(rel1f);
    if c.reach >= 0.0 && far - length(dx) - length(moved) - abs(angle) * far > c.reach {
        return out;
    }
    let q_end = rotation_at(c, s);
    let q_start = rotation_at(c, s - 1u);
    // 4.1, p_l in double-float, d (small) in f32.
    let l1 = rotate_inv_df(q_end, rel1);
    let d = rotate_inv(q_start, dx - moved + turn_minus_one(c.turn.xyz, -angle, rel1f));
    let l0 = df3_sub(l1, Df3(d, vec3<f32>(0.0)));
    // 4.2.
    var scale = far;
    if c.kind == SHAPE_PLANE {
        // n . p cancels only the terms it sums (a floor's height is known far below ulp(|p|)).
        scale = dot(abs(c.p0), abs(df3_f32(l1)));
    }
    let skin = SKIN_REL * scale + SKIN_MIN;
    let f0 = along(c, l0, d, skin, 0.0);
    let f1 = collision_sdf_df(c, l1).hi - skin;
    var shift: vec3<f32>;
    if f0 >= -2.0 * skin && (f0 >= 0.0 || f1 < 0.0) {
        // 4.3, from outside or from within the skin (touching: entry at t = 0).
        var t = 0.0;
        if f0 >= 0.0 {
            t = entry(c, l0, d, skin);
            if t < 0.0 {
                return out;
            }
        }
        let n = shape_normal(c, df3_f32(l0) + d * t);
        let r = d * (1.0 - t);
        let rn = dot(r, n);
        let rt = r - n * rn;
        let len = length(rt);
        var lost = 1.0;
        if len > 0.0 {
            lost = min(1.0, c.friction * max(0.0, -rn) / len);
        }
        shift = -(n * rn) - rt * lost;
    } else if f1 < 0.0 {
        // 4.4.
        shift = -shape_normal(c, df3_f32(l1)) * f1;
    } else {
        return out;
    }
    // 4.5, the check in double-float.
    var xn = add_increment(x, rotate(q_end, shift));
    var l = l1;
    for (var k = 0u; k < 5u; k++) {
        l = rotate_inv_df(q_end, df3_sub(xn, t_end));
        let out_by = collision_sdf_df(c, l).hi;
        if out_by >= 0.5 * skin || k == 4u {
            break;
        }
        let push = (skin - out_by) * f32(1u << k);
        xn = add_increment(xn, rotate(q_end, shape_normal(c, df3_f32(l)) * push));
    }
    out.x = xn;
    // 4.6, the normal part in double-float.
    let lf = df3_f32(l);
    let n = rotate_df(q_end, shape_normal_df(c, l));
    let vc = (moved + turn_minus_one(c.turn.xyz, angle, rotate(q_start, lf))) * (1.0 / params.dt);
    let rel_v = df3_sub(v, Df3(vc, vec3<f32>(0.0)));
    let vn = df3_dot(rel_v, n);
    if vn.hi < 0.0 {
        let vt = df3_f32(rel_v) - n.hi * vn.hi;
        let speed = length(vt);
        let dvn = (1.0 + c.restitution) * -vn.hi;
        var lost = 1.0;
        if speed > 0.0 {
            lost = min(1.0, c.friction * dvn / speed);
        }
        let normal = df3_scale(n, df1_mul(vn, Df1(-(1.0 + c.restitution), 0.0)));
        out.v = add_increment(df3_add(v, normal), -(vt * lost));
    }
    return out;
}

// Every collider in order on point p at x (after the step; x0 before it) with
// velocity v, for substep s; pinned points are never moved.
fn collide(p: u32, x0: Df3, x: Df3, v: Df3, s: u32) -> Contact {
    var out = Contact(x, v);
    if !is_free(p) {
        return out;
    }
    for (var k = 0u; k < params.colliders; k++) {
        let c = colliders[k];
        if c.kind == SHAPE_SPHERE && c.response != RESPONSE_PROJECT {
            out = collide_paper_sphere(c, x0, out.x, out.v, s);
        } else if c.response == RESPONSE_REFLECT {
            out.v = collide_reflect(c, out.x, out.v, s);
        } else {
            out = collide_project(c, x0, out.x, out.v, s);
        }
    }
    return out;
}
