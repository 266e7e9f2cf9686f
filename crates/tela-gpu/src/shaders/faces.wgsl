// faces.wgsl: face-aware contact (docs/physics.md §9) on the GPU, the steps
// of crates/tela/src/faces.rs in f32 relative coordinates, for each collider
// with `faces = true`, after every collider's point response (collide.wgsl)
// of each substep. No atomics: `faces_triangles` (one invocation per cell,
// its two triangles) writes one correction record per triangle from the
// current positions; `faces_gather` (one invocation per point) reads the
// records of the six triangles around its point in ascending triangle order,
// as the spring forces gather per point; `faces_velocity` (one per point)
// treats the velocities. Every record and every point has one writer, so the
// result does not depend on scheduling.
//
// Triangle t of Fabric::triangles: cell (i, j), corner a = j nx + i,
// b = a + 1, c = a + nx + 1, d = a + nx, gives 2 (j (nx - 1) + i) = [a, c, b]
// and + 1 = [a, d, c]; point (i, j) is in cell (i-1, j-1)'s both (slots 1, 2),
// (i, j-1)'s second (slot 1), (i-1, j)'s first (slot 2), (i, j)'s both (slot 0).
//
// For one collider and step s (start pose S, end pose E), w_i = 1 for a free
// point, 0 for a pinned one:
// 1. Local frames: the end p = E^-1 x from a two-float difference, and the
//    step's motion relative to the collider d as collide.wgsl's step 4.1, so
//    the start a = p - d; T(t) = a + d t.
// 2. Per triangle (faces_triangles), from the current positions only:
//    2.1 Deepest point (`triangle_deepest`, shapes.rs's): sphere, the
//        closest point to the centre with its barycentrics (Ericson 5.1.5);
//        plane, the deepest vertex; capsule, the segment-triangle closest
//        point (the crossing if the axis passes through); box, the sdf
//        minimised over the triangle by nested golden section (the CPU finds
//        a box's inside depth exactly: the same point where it is unique).
//        Normal: the shape's, or where it is undefined (within CORE_REL of a
//        sphere's centre or a capsule's axis) the triangle's, turned against
//        its mean motion (toward its centroid if it did not move).
//    2.2 Continuous case, iteration 0 only: D = max |d|, h = the collider's
//        thickness (2 r sphere and capsule, smallest half extent of a box,
//        infinite plane), N = ceil(4 D / h) samples (at most MAX_SAMPLES).
//        If N >= 2 and T(0) is outside: the first sample t = 1/N, ..., 1
//        inside, FACE_BISECTIONS bisections for the entry t_e (outside end),
//        then the end's point with the entry's weights goes out to the
//        tangent plane there: depth n . (z_e - y1) + skin. No sample inside:
//        none. T(0) inside or N = 1: 2.3.
//    2.3 Closest-point push: the end's depth plus the skin, if positive.
//    2.4 PBD weights: s = depth / sum w b^2, vertex i moves by w_i b_i s n.
//        The record: (E n, s), (b, 0).
// 3. Gather (faces_gather): among the point's triangles in ascending order,
//    the largest move b_slot s (a strictly larger one replaces), added to the
//    two-float position; the point keeps that normal (face_kept, w = the
//    iteration + 1).
// 4. FACE_ITERATIONS iterations of 2-3 (an iteration without corrections
//    changes nothing, so running all of them gives the CPU's early stop).
//    After the first, a cell none of whose corners moved in the iteration
//    before keeps its records: its triangles have the inputs with which they
//    had no correction (one with a correction moves a free corner), as the
//    CPU tests only the triangles around a moved vertex.
// 5. faces_velocity: a point that moved gets collide.wgsl's step 4.6
//    velocity treatment (restitution, friction relative to the collider's
//    velocity at the point) with the normal it kept, and forgets it.
//
// The skin is collide.wgsl's (SKIN_REL scale + SKIN_MIN, scale = |p|), as
// the CPU's face skin (faces.rs face_skin): f32 evaluates a depth to a few
// ulps of the coordinates it cancels. The shader keeps every heavy function
// at one call site (state loops), so that a CPU driver's compiler does not
// inline copies.

@group(0) @binding(8) var<storage, read_write> face_records: array<vec4<f32>>;

// Step 2.2's bisections and sample bound (faces.rs FACE_BISECTIONS, MAX_FACE_SAMPLES).
const FACE_BISECTIONS: u32 = 30u;
const MAX_SAMPLES: u32 = 4096u;
// Step 2.1: closer than this (times |p|, plus SKIN_MIN) to a sphere's centre or a
// capsule's axis, the normal is the triangle's (f32 resolves the core to a few ulps).
const CORE_REL: f32 = 4.76837158e-7;

// A triangle's deepest point: depth (-sdf, true surface) and barycentrics.
struct Deepest {
    depth: f32,
    w: vec3<f32>,
}

// Closest point of triangle abc to p as barycentrics (Ericson 5.1.5).
fn closest_barycentric(p: vec3<f32>, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> vec3<f32> {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return vec3<f32>(1.0, 0.0, 0.0);
    }
    let bp = p - b;
    let d3 = dot(ab, bp);
    let d4 = dot(ac, bp);
    if d3 >= 0.0 && d4 <= d3 {
        return vec3<f32>(0.0, 1.0, 0.0);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return vec3<f32>(1.0 - v, v, 0.0);
    }
    let cp = p - c;
    let d5 = dot(ab, cp);
    let d6 = dot(ac, cp);
    if d6 >= 0.0 && d5 <= d6 {
        return vec3<f32>(0.0, 0.0, 1.0);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return vec3<f32>(1.0 - w, 0.0, w);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return vec3<f32>(0.0, 1.0 - w, w);
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    return vec3<f32>(1.0 - v - w, v, w);
}

fn at_barycentric(w: vec3<f32>, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> vec3<f32> {
    return a * w.x + b * w.y + c * w.z;
}



// Capsule: the segment-triangle closest point (shapes.rs segment_triangle_closest):
// the crossing, else the nearest of the ends' closest points and the edges'.
fn capsule_deepest(k: ColliderRecord, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> Deepest {
    let cross_at = segment_triangle_crossing(k.p0, k.p1, a, b, c);
    if cross_at.z > 0.0 {
        return Deepest(k.radius, vec3<f32>(1.0 - cross_at.x - cross_at.y, cross_at.x, cross_at.y));
    }
    var best = Deepest(3.0e38, vec3<f32>(1.0, 0.0, 0.0));
    var corners = array<vec3<f32>, 3>(a, b, c);
    for (var e = 0u; e < 5u; e++) {
        var dist: f32;
        var w: vec3<f32>;
        if e < 2u {
            let p = select(k.p0, k.p1, e == 1u);
            w = closest_barycentric(p, a, b, c);
            dist = length(p - at_barycentric(w, a, b, c));
        } else {
            let i = e - 2u;
            let j = (i + 1u) % 3u;
            let r = segment_segment_closest(k.p0, k.p1, corners[i], corners[j]);
            dist = r.x;
            w = vec3<f32>(0.0);
            w[i] = 1.0 - r.z;
            w[j] = r.z;
        }
        if dist < best.depth {
            best = Deepest(dist, w);
        }
    }
    return Deepest(k.radius - best.depth, best.w);
}

// Box: argmin of the convex sdf over the triangle by nested golden section,
// as shapes.rs golden_min_triangle (ends and middle as the final candidates).
// One sdf evaluation site: the outer search over u drives an inner search
// over v for each u it evaluates.
fn golden_next(lo: f32, hi: f32, first: bool) -> f32 {
    if first {
        return hi - GOLDEN_R * (hi - lo);
    }
    return lo + GOLDEN_R * (hi - lo);
}

// The search over one variable on [0, 1]: bracket, probes, and the phase.
struct Golden {
    lo: f32,
    hi: f32,
    x1: f32,
    x2: f32,
    f1: f32,
    f2: f32,
    // 0, 1: initial probes x1, x2; 2: a step probing x1 (left) or 3: x2;
    // 4, 5, 6: the candidates 0, mid, 1; 7: the best again; 8: done.
    phase: u32,
    steps: u32,
    best_x: f32,
    best_f: f32,
}

fn golden_start() -> Golden {
    return Golden(0.0, 1.0, 1.0 - GOLDEN_R, GOLDEN_R, 0.0, 0.0, 0u, 0u, 0.0, 3.0e38);
}

// Where the search evaluates next.
fn golden_probe(g: Golden) -> f32 {
    switch g.phase {
        case 0u, 2u: {
            return g.x1;
        }
        case 1u, 3u: {
            return g.x2;
        }
        case 4u: {
            return 0.0;
        }
        case 5u: {
            return 0.5 * (g.lo + g.hi);
        }
        case 6u: {
            return 1.0;
        }
        default: {
            return g.best_x;
        }
    }
}

// The search after the value f at golden_probe(g).
fn golden_step(g_in: Golden, f: f32) -> Golden {
    var g = g_in;
    switch g.phase {
        case 0u: {
            g.f1 = f;
            g.phase = 1u;
            return g;
        }
        case 1u, 2u, 3u: {
            if g.phase == 1u || g.phase == 3u {
                g.f2 = f;
            } else {
                g.f1 = f;
            }
            if g.phase != 1u {
                g.steps += 1u;
            }
            if g.steps == GOLDEN_STEPS {
                g.phase = 4u;
                return g;
            }
            if g.f1 <= g.f2 {
                g.hi = g.x2;
                g.x2 = g.x1;
                g.f2 = g.f1;
                g.x1 = golden_next(g.lo, g.hi, true);
                g.phase = 2u;
            } else {
                g.lo = g.x1;
                g.x1 = g.x2;
                g.f1 = g.f2;
                g.x2 = golden_next(g.lo, g.hi, false);
                g.phase = 3u;
            }
            return g;
        }
        case 4u, 5u, 6u: {
            // First minimum wins (Rust's min_by), in the order 0, mid, 1.
            if f < g.best_f {
                g.best_f = f;
                g.best_x = golden_probe(g);
            }
            g.phase += 1u;
            return g;
        }
        default: {
            g.phase = 8u;
            return g;
        }
    }
}

fn box_deepest(k: ColliderRecord, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> Deepest {
    var outer = golden_start();
    var inner = golden_start();
    // The inner search's result for the outer probe u, and the final v.
    var v_best = 0.0;
    loop {
        let u = golden_probe(outer);
        let span = 1.0 - u;
        let f = shape_sdf(k, a + (b - a) * u + (c - a) * (golden_probe(inner) * span));
        inner = golden_step(inner, f);
        if inner.phase < 7u {
            continue;
        }
        // The inner search has its best v for this u: f(u, v) is the outer value.
        v_best = inner.best_x * span;
        let outer_value = inner.best_f;
        inner = golden_start();
        if outer.phase == 7u {
            // The outer search's best u, evaluated again for its v: done.
            return Deepest(-outer_value, vec3<f32>(1.0 - u - v_best, u, v_best));
        }
        outer = golden_step(outer, outer_value);
    }
    return Deepest(0.0, vec3<f32>(1.0, 0.0, 0.0));
}

// Step 2.1 (shapes.rs triangle_deepest).
fn triangle_deepest(k: ColliderRecord, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> Deepest {
    if k.kind == SHAPE_SPHERE {
        let w = closest_barycentric(vec3<f32>(0.0), a, b, c);
        return Deepest(k.radius - length(at_barycentric(w, a, b, c)), w);
    }
    if k.kind == SHAPE_PLANE {
        let da = dot(k.p0, a);
        let db = dot(k.p0, b);
        let dc = dot(k.p0, c);
        if da <= db && da <= dc {
            return Deepest(-da, vec3<f32>(1.0, 0.0, 0.0));
        }
        if db <= dc {
            return Deepest(-db, vec3<f32>(0.0, 1.0, 0.0));
        }
        return Deepest(-dc, vec3<f32>(0.0, 0.0, 1.0));
    }
    if k.kind == SHAPE_CAPSULE {
        return capsule_deepest(k, a, b, c);
    }
    return box_deepest(k, a, b, c);
}

// Distance to the core where the normal is undefined (shapes.rs core_distance).
fn core_distance(k: ColliderRecord, p: vec3<f32>) -> f32 {
    if k.kind == SHAPE_SPHERE {
        return length(p);
    }
    if k.kind == SHAPE_CAPSULE {
        return length(p - closest_on_segment(p, k.p0, k.p1));
    }
    return 3.0e38;
}

// Step 2.1's normal at y on triangle (a, b, c) that moved by `motion` on average.
fn face_normal(k: ColliderRecord, y: vec3<f32>, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>, motion: vec3<f32>) -> vec3<f32> {
    if core_distance(k, y) > CORE_REL * length(y) + SKIN_MIN {
        return shape_normal(k, y);
    }
    let m = cross(b - a, c - a);
    var n = vec3<f32>(0.0, 1.0, 0.0);
    if length(m) > 0.0 {
        n = normalize(m);
    }
    let along = dot(n, motion);
    var facing = dot(n, a + b + c);
    if along != 0.0 {
        facing = -along;
    }
    return select(n, -n, facing < 0.0);
}

// Step 2.2's thickness (faces.rs face_thickness).
fn face_thickness(k: ColliderRecord) -> f32 {
    if k.kind == SHAPE_SPHERE || k.kind == SHAPE_CAPSULE {
        return 2.0 * k.radius;
    }
    if k.kind == SHAPE_BOX {
        let half = k.p0 + vec3<f32>(k.radius);
        return min(half.x, min(half.y, half.z));
    }
    return 3.0e38;
}

fn face_samples(k: ColliderRecord, max_disp: f32) -> u32 {
    let n = ceil(4.0 * max_disp / face_thickness(k));
    if n > 1.0 {
        return u32(min(n, f32(MAX_SAMPLES)));
    }
    return 1u;
}

// b - a of two translations.
fn centre_difference(b: Centre, a: Centre) -> vec3<f32> {
    return (b.hi - a.hi) + (b.offset - a.offset);
}

// The collider's translation after substep s of the frame (0: its start), as
// an f32 offset from its high part: the face pass works in f32 coordinates
// relative to the collider (the point contact's double-float centre is
// collide.wgsl's translation_df).
fn translation_at(c: ColliderRecord, s: u32) -> Centre {
    if s >= params.substeps {
        return Centre(c.end_hi, c.end_lo);
    }
    let f = f32(s) / f32(params.substeps);
    return Centre(c.start_hi, c.start_lo + c.motion * f);
}

// Step 1 for point p: (p_end, d) as collide.wgsl's step 4.1.
fn local_path(k: ColliderRecord, p: u32, s: u32) -> array<vec3<f32>, 2> {
    let t_end = translation_at(k, s);
    let t_start = translation_at(k, s - 1u);
    let x = position(p);
    let x0 = Df3(work_at(WORK_PREV_HI, p), work_at(WORK_PREV_LO, p));
    let rel1 = relative_to(x, t_end);
    let dx = (x.hi - x0.hi) + (x.lo - x0.lo);
    let moved = centre_difference(t_end, t_start);
    let angle = k.turn.w / f32(params.substeps);
    let l1 = rotate_inv(rotation_at(k, s), rel1);
    let d = rotate_inv(rotation_at(k, s - 1u), dx - moved + turn_minus_one(k.turn.xyz, -angle, rel1));
    return array<vec3<f32>, 2>(l1, d);
}

// faces.rs out_of_reach: the smallest vertex sdf (less its motion) `lo` is
// beyond every point of the triangle (the sdf is 1-Lipschitz).
fn out_of_reach(lo: f32, e2: f32) -> bool {
    return lo > 0.0 && lo * lo >= e2;
}

fn longest_edge2(a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> f32 {
    return max(dot(b - a, b - a), max(dot(c - b, c - b), dot(a - c, a - c)));
}

// Steps 2.1-2.4 for the triangle with points v: the record pair (E n, s), (b, 0).
fn triangle_correction(k: ColliderRecord, v: array<u32, 3>, s: u32, iteration: u32) -> array<vec4<f32>, 2> {
    let none = array<vec4<f32>, 2>(vec4<f32>(0.0), vec4<f32>(0.0));
    let wt = vec3<f32>(select(0.0, 1.0, is_free(v[0])), select(0.0, 1.0, is_free(v[1])), select(0.0, 1.0, is_free(v[2])));
    if all(wt == vec3<f32>(0.0)) {
        return none;
    }
    let pa = local_path(k, v[0], s);
    let pb = local_path(k, v[1], s);
    let pc = local_path(k, v[2], s);
    let end = array<vec3<f32>, 3>(pa[0], pb[0], pc[0]);
    let d = array<vec3<f32>, 3>(pa[1], pb[1], pc[1]);
    let start = array<vec3<f32>, 3>(end[0] - d[0], end[1] - d[1], end[2] - d[2]);
    let first = iteration == 0u;
    let disp = vec3<f32>(length(d[0]), length(d[1]), length(d[2]));
    let sdf = vec3<f32>(shape_sdf(k, end[0]), shape_sdf(k, end[1]), shape_sdf(k, end[2]));
    var lo = min(sdf.x, min(sdf.y, sdf.z));
    var e2 = longest_edge2(end[0], end[1], end[2]);
    var max_disp = 0.0;
    if first {
        let m = sdf - disp;
        lo = min(m.x, min(m.y, m.z));
        e2 = max(e2, longest_edge2(start[0], start[1], start[2]));
        max_disp = max(disp.x, max(disp.y, disp.z));
    }
    if out_of_reach(lo, e2) {
        return none;
    }
    let motion = (d[0] + d[1] + d[2]) / 3.0;
    let n_samples = select(1u, face_samples(k, max_disp), first);
    let step = 1.0 / f32(n_samples);
    // One evaluation site: mode 0 tests T(0), 1 samples, 2 bisects, 3 the
    // entry, 4 the end (step 2.3).
    var mode = select(4u, 0u, n_samples >= 2u);
    var sample = 1u;
    var out_t = 0.0;
    var in_t = 1.0;
    var bisections = 0u;
    loop {
        var t = 1.0;
        if mode == 0u {
            t = 0.0;
        } else if mode == 1u {
            t = select(f32(sample) * step, 1.0, sample == n_samples);
        } else if mode == 2u {
            t = 0.5 * (out_t + in_t);
        } else if mode == 3u {
            t = out_t;
        }
        let tri = array<vec3<f32>, 3>(start[0] + d[0] * t, start[1] + d[1] * t, start[2] + d[2] * t);
        let deep = triangle_deepest(k, tri[0], tri[1], tri[2]);
        if mode == 0u {
            mode = select(1u, 4u, deep.depth > 0.0);
            continue;
        }
        if mode == 1u {
            if deep.depth > 0.0 {
                out_t = f32(sample - 1u) * step;
                in_t = t;
                mode = 2u;
            } else if sample == n_samples {
                return none;
            } else {
                sample += 1u;
            }
            continue;
        }
        if mode == 2u {
            if deep.depth > 0.0 {
                in_t = t;
            } else {
                out_t = t;
            }
            bisections += 1u;
            if bisections == FACE_BISECTIONS {
                mode = 3u;
            }
            continue;
        }
        let y = at_barycentric(deep.w, tri[0], tri[1], tri[2]);
        let skin = SKIN_REL * length(y) + SKIN_MIN;
        let n = face_normal(k, y, tri[0], tri[1], tri[2], motion);
        var depth = deep.depth + skin;
        if mode == 3u {
            // Step 2.2: the entry's surface point z_e = y_e + n d_e, the end's y1.
            let y1 = at_barycentric(deep.w, end[0], end[1], end[2]);
            depth = dot(n, (y + n * deep.depth) - y1) + skin;
        } else if !(deep.depth > 0.0) {
            return none;
        }
        // Step 2.4.
        let denom = dot(wt * deep.w, deep.w);
        if !(depth > 0.0) || !(denom > 0.0) {
            return none;
        }
        return array<vec4<f32>, 2>(vec4<f32>(rotate(rotation_at(k, s), n), depth / denom), vec4<f32>(deep.w, 0.0));
    }
    return none;
}

// Where the kept normals start in face_records: after the triangles' records.
fn kept_base() -> u32 {
    return 4u * (params.nx - 1u) * (params.ny - 1u);
}

// Step 2, one invocation per cell with corner (i, j): its two triangles.
@compute @workgroup_size(16, 16, 1)
fn faces_triangles(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x + 1u >= params.nx || id.y + 1u >= params.ny {
        return;
    }
    let k = colliders[dispatch_step.collider];
    let s = dispatch_step.s;
    let it = dispatch_step.iteration;
    let a = id.y * params.nx + id.x;
    let b = a + 1u;
    let c = a + params.nx + 1u;
    let d = a + params.nx;
    let t = 2u * (id.y * (params.nx - 1u) + id.x);
    if it > 0u {
        // Step 4: moved in the iteration before, a corner's kept w is `it`.
        let kept = kept_base();
        let mark = f32(it);
        let moved = face_records[kept + a].w == mark || face_records[kept + b].w == mark
            || face_records[kept + c].w == mark || face_records[kept + d].w == mark;
        if !moved {
            return;
        }
    }
    for (var h = 0u; h < 2u; h++) {
        let tv = select(vec3<u32>(a, c, b), vec3<u32>(a, d, c), h == 1u);
        let r = triangle_correction(k, array<u32, 3>(tv.x, tv.y, tv.z), s, it);
        face_records[2u * (t + h)] = r[0];
        face_records[2u * (t + h) + 1u] = r[1];
    }
}

// Triangle t's move of the vertex in `slot` (0..2): (world normal, length).
fn triangle_move(t: u32, slot: u32) -> vec4<f32> {
    let r = face_records[2u * t];
    let w = face_records[2u * t + 1u];
    return vec4<f32>(r.xyz, w[slot] * r.w);
}

// Step 3, one invocation per point.
@compute @workgroup_size(16, 16, 1)
fn faces_gather(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.nx || id.y >= params.ny {
        return;
    }
    let p = id.y * params.nx + id.x;
    if !is_free(p) {
        return;
    }
    let row = params.nx - 1u;
    let i = id.x;
    let j = id.y;
    // The adjacent triangles in ascending order, with p's slot in each.
    var ts = array<u32, 6>(0u, 0u, 0u, 0u, 0u, 0u);
    var slots = array<u32, 6>(0u, 0u, 0u, 0u, 0u, 0u);
    var count = 0u;
    if i > 0u && j > 0u {
        let t = 2u * ((j - 1u) * row + i - 1u);
        ts[0] = t;
        slots[0] = 1u;
        ts[1] = t + 1u;
        slots[1] = 2u;
        count = 2u;
    }
    if i < row && j > 0u {
        ts[count] = 2u * ((j - 1u) * row + i) + 1u;
        slots[count] = 1u;
        count += 1u;
    }
    if i > 0u && j < params.ny - 1u {
        ts[count] = 2u * (j * row + i - 1u);
        slots[count] = 2u;
        count += 1u;
    }
    if i < row && j < params.ny - 1u {
        let t = 2u * (j * row + i);
        ts[count] = t;
        slots[count] = 0u;
        ts[count + 1u] = t + 1u;
        slots[count + 1u] = 0u;
        count += 2u;
    }
    var best = vec4<f32>(0.0);
    for (var q = 0u; q < count; q++) {
        let mv = triangle_move(ts[q], slots[q]);
        if mv.w > best.w {
            best = mv;
        }
    }
    if !(best.w > 0.0) {
        return;
    }
    store_position(p, add_increment(position(p), best.xyz * best.w));
    face_records[kept_base() + p] = vec4<f32>(best.xyz, f32(dispatch_step.iteration + 1u));
}

// Step 5, one invocation per point: the velocity of a point that moved.
@compute @workgroup_size(16, 16, 1)
fn faces_velocity(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.nx || id.y >= params.ny {
        return;
    }
    let p = id.y * params.nx + id.x;
    let kept = face_records[kept_base() + p];
    if kept.w == 0.0 {
        return;
    }
    face_records[kept_base() + p] = vec4<f32>(0.0);
    let n = kept.xyz;
    let k = colliders[dispatch_step.collider];
    let s = dispatch_step.s;
    let t_end = translation_at(k, s);
    let moved = centre_difference(t_end, translation_at(k, s - 1u));
    let angle = k.turn.w / f32(params.substeps);
    let l = rotate_inv(rotation_at(k, s), relative_to(position(p), t_end));
    let vc = (moved + turn_minus_one(k.turn.xyz, angle, rotate(rotation_at(k, s - 1u), l))) * (1.0 / params.dt);
    let v = velocity(p);
    let rel_v = (v.hi + v.lo) - vc;
    let vn = dot(rel_v, n);
    if vn < 0.0 {
        let vt = rel_v - n * vn;
        let speed = length(vt);
        let dvn = (1.0 + k.restitution) * -vn;
        var lost = 1.0;
        if speed > 0.0 {
            lost = min(1.0, k.friction * dvn / speed);
        }
        store_velocity(p, add_increment(v, -(vt * lost) - n * (vn * (1.0 + k.restitution))));
    }
}

// Where collider k's swept depths start in face_records: after the kept normals.
fn swept_base(k: u32) -> u32 {
    return kept_base() + params.n + k * (params.nx - 1u) * (params.ny - 1u);
}

// max_face_depth_swept_m (docs/physics.md §6) for a collider with faces on,
// one invocation per cell: the deeper of its two triangles against the
// step's end pose, after the face pass, kept as the frame's running maximum
// (x of the cell's record; the host clears them at the frame's start).
@compute @workgroup_size(16, 16, 1)
fn faces_swept_depth(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x + 1u >= params.nx || id.y + 1u >= params.ny {
        return;
    }
    let slot = dispatch_step.collider;
    let k = colliders[slot];
    let s = dispatch_step.s;
    let a = id.y * params.nx + id.x;
    var v = array<u32, 4>(a, a + 1u, a + params.nx + 1u, a + params.nx);
    var l = array<vec3<f32>, 4>(vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0));
    var f = vec4<f32>(0.0);
    for (var q = 0u; q < 4u; q++) {
        l[q] = rotate_inv(rotation_at(k, s), relative_to(position(v[q]), translation_at(k, s)));
        f[q] = shape_sdf(k, l[q]);
    }
    var depth = 0.0;
    // [a, c, b] and [a, d, c], as Fabric::triangles.
    for (var h = 0u; h < 2u; h++) {
        let i1 = select(2u, 3u, h == 1u);
        let i2 = select(1u, 2u, h == 1u);
        let lo = min(f[0], min(f[i1], f[i2]));
        if !out_of_reach(lo, longest_edge2(l[0], l[i1], l[i2])) {
            depth = max(depth, triangle_deepest(k, l[0], l[i1], l[i2]).depth);
        }
    }
    let at = swept_base(slot) + id.y * (params.nx - 1u) + id.x;
    face_records[at] = vec4<f32>(max(face_records[at].x, depth), 0.0, 0.0, 0.0);
}
