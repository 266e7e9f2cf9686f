// cloth.wgsl: the shared prelude of every tela kernel. Layouts (mirrored by
// `crate::layout`), bindings, two-float helpers, and `accumulate_spring_forces`,
// eq. (1) with axis damping, gathered per point (no atomics).
//
// Precision (docs/physics.md §3): a position is `hi + lo` (two f32s) and so is a velocity;
// increments are added with two-sum. The RK4 stage offset `h k` lives in the
// low part, and a spring vector is `(hi_a - hi_b) + (lo_a - lo_b)`, so that a
// 1e-6 m stage displacement survives next to a 1 m position.

// One spring family: every spring joins (i, j) to (i + di, j + dj).
struct Family {
    // Stiffness in N/m, axis damping in N s/m, rest length in m.
    k: f32,
    c: f32,
    rest: f32,
    _pad0: f32,
    di: i32,
    dj: i32,
    _pad1: i32,
    _pad2: i32,
}

const MAX_FAMILIES: u32 = 6u;

// Everything a frame needs that does not change from step to step.
struct Params {
    nx: u32,
    ny: u32,
    n: u32,
    families: u32,
    // Time step, dt / 2 and dt / 6 in s.
    dt: f32,
    half_dt: f32,
    sixth_dt: f32,
    substeps: u32,
    gravity: vec3<f32>,
    // Mass of every point in kg.
    point_mass: f32,
    // Records in `colliders` (collide.wgsl) that the kernels read.
    colliders: u32,
    // Substeps per dispatch of the fused path.
    fused_chunk: u32,
    // Always 1.0, but unknown to the shader compiler: see two_sum.
    one: f32,
    // Colliders with face contact this frame (faces.wgsl): the integrators
    // keep each step's start position for it.
    faces: u32,
    family: array<Family, MAX_FAMILIES>,
}

// Per dispatch (dynamic offset): the 1-based substep this dispatch works on
// and, for the face passes (faces.wgsl), the collider and the iteration.
struct Step {
    s: u32,
    collider: u32,
    iteration: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<uniform> dispatch_step: Step;
// xyz: high part of the position in m; w: inverse mass in 1/kg (0 = pinned).
@group(0) @binding(2) var<storage, read_write> pos_hi: array<vec4<f32>>;
// xyz: low part of the position in m.
@group(0) @binding(3) var<storage, read_write> pos_lo: array<vec4<f32>>;
// [0, n): high part of the velocity in m/s; [n, 2n): low part.
@group(0) @binding(4) var<storage, read_write> vel: array<vec4<f32>>;
// Scratch, 8 regions of n (see the WORK_* offsets).
@group(0) @binding(5) var<storage, read_write> work: array<vec4<f32>>;

// Regions of `work`, in units of n. RK4 stage inputs ping-pong between two
// halves of (low part + offset, velocity); stage k >= 1 reads half (k - 1) % 2,
// stage k <= 2 writes half k % 2.
const WORK_STAGE_LO: u32 = 0u; // + 2 * half
const WORK_STAGE_V: u32 = 1u; // + 2 * half
const WORK_SUM_X: u32 = 4u; // RK4: weighted sum of k_x
const WORK_SUM_V: u32 = 5u; // RK4: weighted sum of k_v; Euler and Verlet: acceleration
const WORK_PREV_HI: u32 = 6u; // Verlet, and faces on: position at the step's start
const WORK_PREV_LO: u32 = 7u;

fn work_at(region: u32, p: u32) -> vec3<f32> {
    return work[region * params.n + p].xyz;
}

fn set_work(region: u32, p: u32, value: vec3<f32>) {
    work[region * params.n + p] = vec4<f32>(value, 0.0);
}

// A two-float vector: value = hi + lo, |lo| <= ulp(hi) / 2.
struct Df3 {
    hi: vec3<f32>,
    lo: vec3<f32>,
}

// Knuth's two-sum: a + b = s + err exactly, per component.
//
// Shader compilers may simplify floating-point expressions as if they were
// real numbers (Mesa's NIR rewrites (a + b) - a to b unless an instruction is
// marked exact, which WGSL cannot say), and that turns err into 0. Multiplying
// s and bb by `params.one`, a runtime 1.0 the compiler cannot see through,
// keeps both from being matched, and changes no value.
fn two_sum(a: vec3<f32>, b: vec3<f32>) -> Df3 {
    let s = (a + b) * params.one;
    let bb = (s - a) * params.one;
    let err = (a - (s - bb)) + (b - bb);
    return Df3(s, err);
}

// hi + lo += increment: the increment joins the low part, then renormalise.
fn add_increment(x: Df3, increment: vec3<f32>) -> Df3 {
    return two_sum(x.hi, x.lo + increment);
}

fn position(p: u32) -> Df3 {
    return Df3(pos_hi[p].xyz, pos_lo[p].xyz);
}

fn velocity(p: u32) -> Df3 {
    return Df3(vel[p].xyz, vel[params.n + p].xyz);
}

fn store_position(p: u32, x: Df3) {
    pos_hi[p] = vec4<f32>(x.hi, pos_hi[p].w);
    pos_lo[p] = vec4<f32>(x.lo, 0.0);
}

fn store_velocity(p: u32, v: Df3) {
    vel[p] = vec4<f32>(v.hi, 0.0);
    vel[params.n + p] = vec4<f32>(v.lo, 0.0);
}

fn is_free(p: u32) -> bool {
    return pos_hi[p].w > 0.0;
}

// What a force evaluation reads at point q for RK4 stage k: the position's low
// part plus the stage offset, and the stage velocity. Stage 0 (and every
// evaluation of Euler and Verlet) reads the state itself.
fn stage_lo(q: u32, k: u32) -> vec3<f32> {
    if k == 0u {
        return pos_lo[q].xyz;
    }
    return work_at(WORK_STAGE_LO + 2u * ((k - 1u) % 2u), q);
}

fn stage_v(q: u32, k: u32) -> vec3<f32> {
    if k == 0u {
        return vel[q].xyz + vel[params.n + q].xyz;
    }
    return work_at(WORK_STAGE_V + 2u * ((k - 1u) % 2u), q);
}

// One point's stage input.
struct StagePoint {
    hi: vec3<f32>,
    lo: vec3<f32>,
    v: vec3<f32>,
}

fn stage_point(q: u32, k: u32) -> StagePoint {
    return StagePoint(pos_hi[q].xyz, stage_lo(q, k), stage_v(q, k));
}

// Force on `a` from the spring (a, b) of family f, eq. (1):
// F_a = -k (|d| - l) u - c ((v_a - v_b) . u) u, d = p_a - p_b, u = d / |d|.
fn spring_force(a: StagePoint, b: StagePoint, f: Family) -> vec3<f32> {
    let d = (a.hi - b.hi) + (a.lo - b.lo);
    // Clamped so that two coinciding points stay finite (as on the CPU).
    let len = max(sqrt(d.x * d.x + d.y * d.y + d.z * d.z), 1.17549435e-38);
    let u = d * (1.0 / len);
    let dv = a.v - b.v;
    let closing = dv.x * u.x + dv.y * u.y + dv.z * u.z;
    let mag = -(f.k * (len - f.rest) + f.c * closing);
    return mag * u;
}

fn in_grid(i: i32, j: i32) -> bool {
    return i >= 0 && j >= 0 && i < i32(params.nx) && j < i32(params.ny);
}

// acceleration_at (the CPU's accumulate_spring_forces): the acceleration of point p = (i, j) at stage k.
// Each family contributes the spring where p is the first point (partner
// p + offset) minus the force on the first point of the spring where p is the
// second (partner p - offset): F_j = -F_i, computed exactly as the first point
// computes it, so both ends see the same spring. Then a = F / m + g (0 if pinned).
fn acceleration_at(p: u32, i: u32, j: u32, k: u32) -> vec3<f32> {
    let me = stage_point(p, k);
    let nx = i32(params.nx);
    var acc = vec3<f32>(0.0);
    for (var fi = 0u; fi < params.families; fi++) {
        let f = params.family[fi];
        let offset = f.dj * nx + f.di;
        var own = vec3<f32>(0.0);
        var other = vec3<f32>(0.0);
        if in_grid(i32(i) + f.di, i32(j) + f.dj) {
            own = spring_force(me, stage_point(u32(i32(p) + offset), k), f);
        }
        if in_grid(i32(i) - f.di, i32(j) - f.dj) {
            other = spring_force(stage_point(u32(i32(p) - offset), k), me, f);
        }
        acc = acc + (own - other);
    }
    let inv_mass = pos_hi[p].w;
    let movable = select(0.0, 1.0, inv_mass > 0.0);
    return acc * inv_mass + params.gravity * movable;
}

fn grid_i(p: u32) -> u32 {
    return p % params.nx;
}

fn grid_j(p: u32) -> u32 {
    return p / params.nx;
}
