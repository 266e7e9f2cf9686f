// collide_sphere.wgsl: SPEC §4 on one point, after its step (mirrors
// crates/tela/src/collide.rs). Positions are taken relative to the sphere's
// centre as two-float differences, so a point 0.3 m from the centre is known
// to f32 resolution at 0.3 m (2e-8 m), not at its 1 m world coordinate.
//
// 1. The centre after substep s: start + delta * s / substeps (linear within the frame).
// 2. Detection: |p - c| < R, R = r + o.
// 3. Reflect (method 1): n = (p - c) / |p - c|; if v . n < 0, v <- v - 2 (v . n) n.
// 4. Ray-sphere (method 2): the smallest root t in [0, 1] of |p0 + t d - c| = R
//    (stable roots), move there and reflect; no root: project radially, p <- c + R n.

// The sphere's centre after substep s, as hi + offset (offset = lo + motion so far).
struct Centre {
    hi: vec3<f32>,
    offset: vec3<f32>,
}

fn centre_at(s: u32) -> Centre {
    let f = f32(s) / f32(params.substeps);
    return Centre(params.sphere_start_hi, params.sphere_start_lo + params.sphere_delta * f);
}

// x - c for a two-float x, rounded once at the end.
fn relative_to(x: Df3, c: Centre) -> vec3<f32> {
    let d = two_sum(x.hi, -c.hi);
    return d.hi + (d.lo + (x.lo - c.offset));
}

// v - 2 (v . n) n if v . n < 0, added to v's two floats.
fn reflect_velocity(v: Df3, n: vec3<f32>) -> Df3 {
    let vs = v.hi + v.lo;
    let vn = dot(vs, n);
    if vn < 0.0 {
        return add_increment(v, n * (-2.0 * vn));
    }
    return v;
}

// Smallest t in [0, 1] with |p0 + t d| = big_r (p0 relative to the centre),
// from q = -(b + sign(b) sqrt(b^2 - 4ae)) / 2, t = q / a and t = e / q;
// negative when there is none.
fn ray_sphere_entry(p0: vec3<f32>, d: vec3<f32>, big_r: f32) -> f32 {
    let a = dot(d, d);
    let b = 2.0 * dot(d, p0);
    let e = dot(p0, p0) - big_r * big_r;
    let disc = b * b - 4.0 * a * e;
    if !(a > 0.0) || disc < 0.0 {
        return -1.0;
    }
    let sign_b = select(-1.0, 1.0, b >= 0.0);
    let q = -(b + sign_b * sqrt(disc)) * 0.5;
    if q == 0.0 {
        return -1.0;
    }
    let t0 = q / a;
    let t1 = e / q;
    let lo = min(t0, t1);
    let hi = max(t0, t1);
    if lo >= 0.0 && lo <= 1.0 {
        return lo;
    }
    if hi >= 0.0 && hi <= 1.0 {
        return hi;
    }
    return -1.0;
}

// A point's state around its step.
struct Contact {
    x: Df3,
    v: Df3,
}

// Applies the scene's response to point p at x (after the step; x0 before it)
// with velocity v, against the sphere after substep s.
fn collide_sphere(p: u32, x0: Df3, x: Df3, v: Df3, s: u32) -> Contact {
    var out = Contact(x, v);
    if params.has_sphere == 0u || !is_free(p) {
        return out;
    }
    let c = centre_at(s);
    let big_r = params.collision_radius;
    let rel = relative_to(x, c);
    let dist2 = dot(rel, rel);
    if !(dist2 < big_r * big_r) {
        return out;
    }
    if params.response == RESPONSE_REFLECT {
        let dist = sqrt(dist2);
        if dist > 0.0 {
            out.v = reflect_velocity(v, rel * (1.0 / dist));
        }
        return out;
    }
    // The step's motion as a two-float difference: exact to f32 at its own size.
    let d = (x.hi - x0.hi) + (x.lo - x0.lo);
    let p0 = relative_to(x0, c);
    let t = ray_sphere_entry(p0, d, big_r);
    var hit: vec3<f32>;
    if t >= 0.0 {
        hit = p0 + d * t;
    } else {
        let dist = sqrt(dist2);
        // A point exactly at the centre has no radial direction: push it up.
        var n = vec3<f32>(0.0, 1.0, 0.0);
        if dist > 0.0 {
            n = rel * (1.0 / dist);
        }
        hit = n * big_r;
    }
    let placed = two_sum(c.hi, hit);
    out.x = two_sum(placed.hi, placed.lo + c.offset);
    out.v = reflect_velocity(v, hit * (1.0 / length(hit)));
    return out;
}
