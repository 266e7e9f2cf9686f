// Segment-segment and segment-triangle queries shared by the metrics
// (metrics.wgsl) and the face contact (faces.wgsl): one implementation each,
// mirroring crates/tela/src/shapes.rs.

// Closest points of segments p1q1 and p2q2 (Ericson 5.1.9, shapes.rs
// segment_segment_closest): (distance, s along p1q1, t along p2q2).
fn segment_segment_closest(p1: vec3<f32>, q1: vec3<f32>, p2: vec3<f32>, q2: vec3<f32>) -> vec3<f32> {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = dot(d1, d1);
    let e = dot(d2, d2);
    let f = dot(d2, r);
    if a <= 0.0 && e <= 0.0 {
        return vec3<f32>(length(r), 0.0, 0.0);
    }
    var s = 0.0;
    var t = 0.0;
    if a <= 0.0 {
        t = clamp(f / e, 0.0, 1.0);
    } else {
        let c = dot(d1, r);
        if e <= 0.0 {
            s = clamp(-c / a, 0.0, 1.0);
        } else {
            let b = dot(d1, d2);
            let denom = a * e - b * b;
            var s0 = 0.0;
            if denom > 0.0 {
                s0 = clamp((b * f - c * e) / denom, 0.0, 1.0);
            }
            let t0 = (b * s0 + f) / e;
            if t0 < 0.0 {
                s = clamp(-c / a, 0.0, 1.0);
            } else if t0 > 1.0 {
                t = 1.0;
                s = clamp((b - c) / a, 0.0, 1.0);
            } else {
                t = t0;
                s = s0;
            }
        }
    }
    return vec3<f32>(length((p1 + d1 * s) - (p2 + d2 * t)), s, t);
}

// Where segment s0 s1 crosses triangle abc (Moller-Trumbore) as (u, v, 1), or (0, 0, 0).
fn segment_triangle_crossing(s0: vec3<f32>, s1: vec3<f32>, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> vec3<f32> {
    let none = vec3<f32>(0.0);
    let d = s1 - s0;
    let e1 = b - a;
    let e2 = c - a;
    let pv = cross(d, e2);
    let det = dot(e1, pv);
    if abs(det) <= 1e-30 {
        return none;
    }
    let inv = 1.0 / det;
    let tv = s0 - a;
    let u = dot(tv, pv) * inv;
    if !(u >= 0.0 && u <= 1.0) {
        return none;
    }
    let qv = cross(tv, e1);
    let v = dot(d, qv) * inv;
    if v < 0.0 || u + v > 1.0 {
        return none;
    }
    let t = dot(e2, qv) * inv;
    if !(t >= 0.0 && t <= 1.0) {
        return none;
    }
    return vec3<f32>(u, v, 1.0);
}
