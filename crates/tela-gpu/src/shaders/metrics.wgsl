// metrics.wgsl: SPEC §6 figures of the current state, reduced on the GPU so a
// run reads back one 32-byte record per 16 x 16 workgroup instead of the cloth
// (mirrors crates/tela/src/metrics.rs; the host sums the records in f64).
//
// Per point p = (i, j), then a tree reduction over the workgroup:
// 1. depth r - |p - c| (> 0: inside; count and max), with p - c a two-float difference;
// 2. kinetic m |v|^2 / 2 and gravitational -m g . p;
// 3. for each spring whose first point is p: elastic k (|d| - l)^2 / 2 and strain (|d| - l) / l;
// 4. for the cell whose corner (0, 0) is p: face depth r - |q - c| of its two
//    triangles (q: the triangle's nearest point to c, Ericson 5.1.5);
// 5. any non-finite position or velocity part.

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

fn metrics_centre() -> Centre {
    return Centre(params.metrics_center_hi, params.metrics_center_lo);
}

// Nearest point of triangle abc to the origin (all relative to the sphere's centre).
fn closest_to_origin(a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> vec3<f32> {
    let ab = b - a;
    let ac = c - a;
    let ap = -a;
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = -b;
    let d3 = dot(ab, bp);
    let d4 = dot(ac, bp);
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = -c;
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

fn relative_point(q: u32) -> vec3<f32> {
    return relative_to(position(q), metrics_centre());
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
    if id.x < params.nx && id.y < params.ny {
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
        if params.has_sphere != 0u {
            let r = params.radius;
            let rel = relative_point(p);
            let depth = r - length(rel);
            if depth > 0.0 {
                inside = 1u;
                point_depth = depth;
            }
            if id.x + 1u < nx && id.y + 1u < params.ny {
                // The cell's two triangles [a, c, b] and [a, d, c], as Fabric::triangles.
                let b = relative_point(p + 1u);
                let c = relative_point(p + nx + 1u);
                let d = relative_point(p + nx);
                let q1 = closest_to_origin(rel, c, b);
                let q2 = closest_to_origin(rel, d, c);
                face_depth = max(0.0, max(r - length(q1), r - length(q2)));
            }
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
        partials[group.y * groups.x + group.x] = MetricsPartial(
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
