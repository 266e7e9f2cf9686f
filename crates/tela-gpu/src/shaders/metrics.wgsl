// metrics.wgsl: docs/physics.md §6 figures of the current state, reduced on
// the GPU so a run reads back 32-byte records, one per 16 x 16 workgroup and
// figure set, instead of the cloth (mirrors crates/tela/src/metrics.rs and
// shapes.rs; the host sums the records in f64). Dispatched over
// ceil(nx / 16) x ceil(ny / 16) x (1 + colliders) workgroups: layer z = 0
// takes the cloth's figures, layer z = 1 + k collider k's, against its true
// surface (no offset) where it stands (`end_*`, `rot_end` of its record).
//
// Per point p = (i, j), then a tree reduction over the workgroup:
// 1. (z = 0) kinetic m |v|^2 / 2 and gravitational -m g . p;
// 2. (z = 0) for each spring whose first point is p: elastic k (|d| - l)^2 / 2
//    and strain (|d| - l) / l;
// 3. (z = 0) any non-finite position or velocity part;
// 4. (z = 1 + k) point depth -sdf(p_l) (> 0: inside; count and max), p_l the
//    point in the collider's frame from a two-float difference;
// 5. (z = 1 + k) for the cell whose corner (0, 0) is p, the depth of its two
//    triangles' deepest points: skipped when the tangent planes at the
//    vertices bound the sdf above 0 over the triangle (not for spheres);
//    sphere: r - |q| (q the triangle's nearest point to the centre, Ericson
//    5.1.5); plane: the deepest vertex; capsule: r - the segment-triangle
//    distance; box: the exact maximum over the triangle of the depth inside
//    the core box (vertices, edge crossings and triple points of the six face
//    depths) plus the rounding, or, for a triangle outside the core of a
//    rounded box, the rounding minus its distance to the core by nested
//    golden section (GOLDEN_STEPS each).

struct MetricsPartial {
    max_point_depth: f32,
    max_face_depth: f32,
    kinetic: f32,
    gravitational: f32,
    elastic: f32,
    max_strain: f32,
    points_inside: u32,
    non_finite: u32,
}

@group(0) @binding(6) var<storage, read_write> partials: array<MetricsPartial>;

const METRICS_GROUP: u32 = 256u;
// Below every real strain: "no spring here".
const NO_STRAIN: f32 = -3.0e38;

var<workgroup> red_point_depth: array<f32, METRICS_GROUP>;
var<workgroup> red_face_depth: array<f32, METRICS_GROUP>;
var<workgroup> red_kinetic: array<f32, METRICS_GROUP>;
var<workgroup> red_gravitational: array<f32, METRICS_GROUP>;
var<workgroup> red_elastic: array<f32, METRICS_GROUP>;
var<workgroup> red_strain: array<f32, METRICS_GROUP>;
var<workgroup> red_inside: array<u32, METRICS_GROUP>;
var<workgroup> red_non_finite: array<u32, METRICS_GROUP>;

fn non_finite3(x: vec3<f32>) -> u32 {
    let bits = bitcast<vec3<u32>>(x) & vec3<u32>(0x7f800000u);
    return select(0u, 1u, any(bits == vec3<u32>(0x7f800000u)));
}

// Nearest point of triangle abc to p (Ericson 5.1.5, as tela's metrics.rs).
fn closest_on_triangle(p: vec3<f32>, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> vec3<f32> {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let d3 = dot(ab, bp);
    let d4 = dot(ac, bp);
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let d5 = dot(ab, cp);
    let d6 = dot(ac, cp);
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    return a + ab * (vb * denom) + ac * (vc * denom);
}

// Distance between segments p1q1 and p2q2 (Ericson 5.1.9; triangles.wgsl).
fn segment_segment_distance(p1: vec3<f32>, q1: vec3<f32>, p2: vec3<f32>, q2: vec3<f32>) -> f32 {
    return segment_segment_closest(p1, q1, p2, q2).x;
}

// Whether segment s0 s1 passes through triangle abc (Moller-Trumbore; triangles.wgsl).
fn segment_crosses_triangle(s0: vec3<f32>, s1: vec3<f32>, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> bool {
    return segment_triangle_crossing(s0, s1, a, b, c).z > 0.0;
}

fn segment_triangle_distance(s0: vec3<f32>, s1: vec3<f32>, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> f32 {
    if segment_crosses_triangle(s0, s1, a, b, c) {
        return 0.0;
    }
    var best = min(length(s0 - closest_on_triangle(s0, a, b, c)), length(s1 - closest_on_triangle(s1, a, b, c)));
    best = min(best, segment_segment_distance(s0, s1, a, b));
    best = min(best, segment_segment_distance(s0, s1, b, c));
    return min(best, segment_segment_distance(s0, s1, c, a));
}

// Face f of the box |p_k| <= h_k (0: +x, 1: -x, 2: +y, ...): how far p is inside it.
fn box_face_depth(h: vec3<f32>, p: vec3<f32>, f: u32) -> f32 {
    let k = f / 2u;
    let s = select(1.0, -1.0, f % 2u == 1u);
    return h[k] - s * p[k];
}

fn box_depth_at(h: vec3<f32>, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>, u: f32, v: f32) -> f32 {
    let p = a + (b - a) * u + (c - a) * v;
    var depth = box_face_depth(h, p, 0u);
    for (var f = 1u; f < 6u; f++) {
        depth = min(depth, box_face_depth(h, p, f));
    }
    return depth;
}

// Face f's depth as c0 + cu u + cv v over the triangle.
fn box_face_coefficients(h: vec3<f32>, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>, f: u32) -> vec3<f32> {
    let c0 = box_face_depth(h, a, f);
    return vec3<f32>(c0, box_face_depth(h, b, f) - c0, box_face_depth(h, c, f) - c0);
}

// Largest min_k (h_k - |p_k|) over the triangle (shapes.rs
// box_triangle_inside_depth): a concave function, so its maximum is at a
// vertex, where two faces' depths cross on an edge, or where three meet inside.
fn box_triangle_inside_depth(h: vec3<f32>, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> f32 {
    var best = max(box_depth_at(h, a, b, c, 0.0, 0.0), max(box_depth_at(h, a, b, c, 1.0, 0.0), box_depth_at(h, a, b, c, 0.0, 1.0)));
    let edge_start = array<vec2<f32>, 3>(vec2<f32>(0.0, 0.0), vec2<f32>(1.0, 0.0), vec2<f32>(0.0, 1.0));
    let edge_end = array<vec2<f32>, 3>(vec2<f32>(1.0, 0.0), vec2<f32>(0.0, 1.0), vec2<f32>(0.0, 0.0));
    for (var i = 0u; i < 6u; i++) {
        let ci = box_face_coefficients(h, a, b, c, i);
        for (var j = i + 1u; j < 6u; j++) {
            let cj = box_face_coefficients(h, a, b, c, j);
            for (var e = 0u; e < 3u; e++) {
                let w0 = edge_start[e];
                let w1 = edge_end[e];
                // Along the edge, depth_i - depth_j is linear in s: its zero.
                let g0 = (ci.x - cj.x) + (ci.y - cj.y) * w0.x + (ci.z - cj.z) * w0.y;
                let g1 = (ci.x - cj.x) + (ci.y - cj.y) * w1.x + (ci.z - cj.z) * w1.y;
                if abs(g0 - g1) > 0.0 {
                    let s = g0 / (g0 - g1);
                    if s >= 0.0 && s <= 1.0 {
                        let w = w0 + (w1 - w0) * s;
                        best = max(best, box_depth_at(h, a, b, c, w.x, w.y));
                    }
                }
            }
            for (var k = j + 1u; k < 6u; k++) {
                let ck = box_face_coefficients(h, a, b, c, k);
                // depth_i = depth_j = depth_k: two linear equations in (u, v).
                let a1 = ci.y - cj.y;
                let b1 = ci.z - cj.z;
                let r1 = cj.x - ci.x;
                let a2 = ci.y - ck.y;
                let b2 = ci.z - ck.z;
                let r2 = ck.x - ci.x;
                let det = a1 * b2 - a2 * b1;
                if abs(det) > 1e-30 {
                    let u = (r1 * b2 - r2 * b1) / det;
                    let v = (a1 * r2 - a2 * r1) / det;
                    if u >= 0.0 && v >= 0.0 && u + v <= 1.0 {
                        best = max(best, box_depth_at(h, a, b, c, u, v));
                    }
                }
            }
        }
    }
    return best;
}

fn box_core_sdf_on(h: vec3<f32>, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>, u: f32, v: f32) -> f32 {
    return box_core_sdf(a + (b - a) * u + (c - a) * v, h);
}

// min over v in [0, 1 - u] of the core distance at (u, v), by golden section.
fn box_core_min_at(h: vec3<f32>, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>, u: f32) -> f32 {
    let span = 1.0 - u;
    var lo = 0.0;
    var hi = 1.0;
    var x1 = hi - GOLDEN_R * (hi - lo);
    var x2 = lo + GOLDEN_R * (hi - lo);
    var f1 = box_core_sdf_on(h, a, b, c, u, x1 * span);
    var f2 = box_core_sdf_on(h, a, b, c, u, x2 * span);
    for (var k = 0u; k < GOLDEN_STEPS; k++) {
        if f1 <= f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - GOLDEN_R * (hi - lo);
            f1 = box_core_sdf_on(h, a, b, c, u, x1 * span);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + GOLDEN_R * (hi - lo);
            f2 = box_core_sdf_on(h, a, b, c, u, x2 * span);
        }
    }
    let mid = box_core_sdf_on(h, a, b, c, u, 0.5 * (lo + hi) * span);
    return min(mid, min(box_core_sdf_on(h, a, b, c, u, 0.0), box_core_sdf_on(h, a, b, c, u, span)));
}

// Distance from the triangle to the box |p_k| <= h_k (outside it): the convex
// distance minimised by nested golden section, as shapes.rs does.
fn box_core_triangle_distance(h: vec3<f32>, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> f32 {
    var lo = 0.0;
    var hi = 1.0;
    var x1 = hi - GOLDEN_R * (hi - lo);
    var x2 = lo + GOLDEN_R * (hi - lo);
    var f1 = box_core_min_at(h, a, b, c, x1);
    var f2 = box_core_min_at(h, a, b, c, x2);
    for (var k = 0u; k < GOLDEN_STEPS; k++) {
        if f1 <= f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - GOLDEN_R * (hi - lo);
            f1 = box_core_min_at(h, a, b, c, x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + GOLDEN_R * (hi - lo);
            f2 = box_core_min_at(h, a, b, c, x2);
        }
    }
    let mid = box_core_min_at(h, a, b, c, 0.5 * (lo + hi));
    return min(mid, min(box_core_min_at(h, a, b, c, 0.0), box_core_min_at(h, a, b, c, 1.0)));
}

// How deep the triangle abc (local coordinates) reaches inside the true surface.
fn triangle_depth(c: ColliderRecord, a: vec3<f32>, b: vec3<f32>, cc: vec3<f32>) -> f32 {
    if c.kind == SHAPE_SPHERE {
        return c.radius - length(closest_on_triangle(vec3<f32>(0.0), a, b, cc));
    }
    if c.kind == SHAPE_PLANE {
        return -min(dot(c.p0, a), min(dot(c.p0, b), dot(c.p0, cc)));
    }
    if c.kind == SHAPE_CAPSULE {
        return c.radius - segment_triangle_distance(c.p0, c.p1, a, b, cc);
    }
    let inside = box_triangle_inside_depth(c.p0, a, b, cc);
    if inside > 0.0 || c.radius == 0.0 {
        return inside + c.radius;
    }
    return c.radius - box_core_triangle_distance(c.p0, a, b, cc);
}

// A lower bound of the sdf over the triangle from the tangent planes at its
// vertices (the sdf is convex): a triangle whose bound is not negative
// cannot reach inside.
fn triangle_lower_bound(c: ColliderRecord, a: vec3<f32>, b: vec3<f32>, cc: vec3<f32>) -> f32 {
    let v = array<vec3<f32>, 3>(a, b, cc);
    var best = -3.0e38;
    for (var i = 0u; i < 3u; i++) {
        let f = shape_sdf(c, v[i]);
        let g = shape_normal(c, v[i]);
        var m = 3.0e38;
        for (var j = 0u; j < 3u; j++) {
            m = min(m, f + dot(g, v[j] - v[i]));
        }
        best = max(best, m);
    }
    return best;
}

// Point q relative to collider c where metrics see it, in its local frame.
fn local_point(c: ColliderRecord, q: u32) -> vec3<f32> {
    return rotate_inv(c.rot_end, relative_to(position(q), Centre(c.end_hi, c.end_lo)));
}

// The deeper of the two triangles of the cell with corner a = (i, j),
// [a, c, b] and [a, d, c] as Fabric::triangles; 0 if neither reaches inside.
fn cell_face_depth(c: ColliderRecord, la: vec3<f32>, lb: vec3<f32>, lc: vec3<f32>, ld: vec3<f32>) -> f32 {
    var depth = 0.0;
    // Spheres: always exact (as the CPU); other shapes: only triangles the bound cannot clear.
    let sphere = c.kind == SHAPE_SPHERE;
    if sphere || triangle_lower_bound(c, la, lc, lb) < 0.0 {
        depth = max(depth, triangle_depth(c, la, lc, lb));
    }
    if sphere || triangle_lower_bound(c, la, ld, lc) < 0.0 {
        depth = max(depth, triangle_depth(c, la, ld, lc));
    }
    return depth;
}

@compute @workgroup_size(16, 16, 1)
fn metrics_reduce(
    @builtin(global_invocation_id) id: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
    @builtin(workgroup_id) group: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
) {
    var point_depth = 0.0;
    var face_depth = 0.0;
    var kinetic = 0.0;
    var gravitational = 0.0;
    var elastic = 0.0;
    var strain = NO_STRAIN;
    var inside = 0u;
    var non_finite = 0u;
    if id.x < params.nx && id.y < params.ny && group.z == 0u {
        let nx = params.nx;
        let p = id.y * nx + id.x;
        let x = position(p);
        let v = velocity(p);
        non_finite = max(max(non_finite3(x.hi), non_finite3(x.lo)), max(non_finite3(v.hi), non_finite3(v.lo)));
        let vs = v.hi + v.lo;
        let m = params.point_mass;
        kinetic = 0.5 * m * dot(vs, vs);
        gravitational = -m * (dot(params.gravity, x.hi) + dot(params.gravity, x.lo));
        for (var fi = 0u; fi < params.families; fi++) {
            let f = params.family[fi];
            let i2 = i32(id.x) + f.di;
            let j2 = i32(id.y) + f.dj;
            if in_grid(i2, j2) {
                let q = u32(j2) * nx + u32(i2);
                let d = (x.hi - pos_hi[q].xyz) + (x.lo - pos_lo[q].xyz);
                let ext = length(d) - f.rest;
                elastic += 0.5 * f.k * ext * ext;
                strain = max(strain, ext / f.rest);
            }
        }
    }
    if id.x < params.nx && id.y < params.ny && group.z > 0u {
        let nx = params.nx;
        let p = id.y * nx + id.x;
        let c = colliders[group.z - 1u];
        let la = local_point(c, p);
        let depth = -shape_sdf(c, la);
        if depth > 0.0 {
            inside = 1u;
            point_depth = depth;
        }
        if id.x + 1u < nx && id.y + 1u < params.ny {
            let lb = local_point(c, p + 1u);
            let lc = local_point(c, p + nx + 1u);
            let ld = local_point(c, p + nx);
            face_depth = cell_face_depth(c, la, lb, lc, ld);
        }
    }
    red_point_depth[lid] = point_depth;
    red_face_depth[lid] = face_depth;
    red_kinetic[lid] = kinetic;
    red_gravitational[lid] = gravitational;
    red_elastic[lid] = elastic;
    red_strain[lid] = strain;
    red_inside[lid] = inside;
    red_non_finite[lid] = non_finite;
    workgroupBarrier();
    for (var stride = METRICS_GROUP / 2u; stride > 0u; stride = stride / 2u) {
        if lid < stride {
            let o = lid + stride;
            red_point_depth[lid] = max(red_point_depth[lid], red_point_depth[o]);
            red_face_depth[lid] = max(red_face_depth[lid], red_face_depth[o]);
            red_kinetic[lid] += red_kinetic[o];
            red_gravitational[lid] += red_gravitational[o];
            red_elastic[lid] += red_elastic[o];
            red_strain[lid] = max(red_strain[lid], red_strain[o]);
            red_inside[lid] += red_inside[o];
            red_non_finite[lid] += red_non_finite[o];
        }
        workgroupBarrier();
    }
    if lid == 0u {
        partials[(group.z * groups.y + group.y) * groups.x + group.x] = MetricsPartial(
            red_point_depth[0],
            red_face_depth[0],
            red_kinetic[0],
            red_gravitational[0],
            red_elastic[0],
            red_strain[0],
            red_inside[0],
            red_non_finite[0],
        );
    }
}
