// xpbd.wgsl: XPBD with small substeps (docs/physics.md §10), one invocation
// per point in 16 x 16 workgroups, the CPU's crates/tela/src/cpu/xpbd.rs
// operation for operation. A substep is five dispatches (each boundary the
// global barrier between them):
// 1. xpbd_predict: keep x0; v += h g; x += h v (free points).
// 2. xpbd_project: dx = w sum(+-dlambda u) over p's distance constraints,
//    dlambda = -(k h^2 C) / (1 + k h^2 (s_x w_a + s_x w_b)), into work.
// 3. xpbd_correct: x += dx, v += dx / h.
// 4. xpbd_damp: dv = w sum(+-dlambda u), dlambda = -(c h (v_a - v_b) . u) /
//    (1 + c h (s_d w_a + s_d w_b)), into work.
// 5. xpbd_finish: v += dv; every collider's response on the path x0 -> x.
//
// Jacobi with a per-point gather (as acceleration_at gathers spring forces):
// each invocation evaluates every constraint it belongs to from the pass's
// input alone and writes only its own point, so no two invocations write the
// same word (race-free, no atomics) and every sum runs in one fixed order,
// families in turn, own constraint then partner's (deterministic). A
// constraint is evaluated by both its points, with the same inputs in the
// same order, so both see the same dlambda.

// Mass splitting of the position and damping passes (XpbdConstants).
override XPBD_POSITION_SPLIT: f32 = 1.0;
override XPBD_DAMPING_SPLIT: f32 = 1.0;

// Regions of `work` (cloth.wgsl) XPBD uses besides WORK_PREV_HI / WORK_PREV_LO.
const WORK_XPBD_DX: u32 = 0u;
const WORK_XPBD_DV: u32 = 1u;

const XPBD_POSITION: u32 = 0u;
const XPBD_DAMPING: u32 = 1u;

fn xpbd_outside(id: vec3<u32>) -> bool {
    return id.x >= params.nx || id.y >= params.ny;
}

// dlambda u of constraint (a, b) of family f in `pass`, `coef` its k h^2 or c h.
fn xpbd_dlambda_u(kind: u32, a: u32, b: u32, f: Family, coef: f32, split: f32) -> vec3<f32> {
    let d = (pos_hi[a].xyz - pos_hi[b].xyz) + (pos_lo[a].xyz - pos_lo[b].xyz);
    // Clamped so that two coinciding points stay finite (as on the CPU).
    let l = max(sqrt(d.x * d.x + d.y * d.y + d.z * d.z), 1.17549435e-38);
    let inv = 1.0 / l;
    let u = d * inv;
    var measure = l - f.rest;
    if kind == XPBD_DAMPING {
        let r = (vel[a].xyz + vel[params.n + a].xyz) - (vel[b].xyz + vel[params.n + b].xyz);
        measure = r.x * u.x + r.y * u.y + r.z * u.z;
    }
    let dl = -(coef * measure) / (1.0 + coef * (split * pos_hi[a].w + split * pos_hi[b].w));
    return u * dl;
}

// w_p sum(+-dlambda u) over point p = (i, j)'s constraints.
fn xpbd_gather(p: u32, i: u32, j: u32, kind: u32) -> vec3<f32> {
    let nx = i32(params.nx);
    let h = params.dt;
    let split = select(XPBD_POSITION_SPLIT, XPBD_DAMPING_SPLIT, kind == XPBD_DAMPING);
    var acc = vec3<f32>(0.0);
    for (var fi = 0u; fi < params.families; fi++) {
        let f = params.family[fi];
        let coef = select(f.k * (h * h), f.c * h, kind == XPBD_DAMPING);
        let offset = f.dj * nx + f.di;
        if in_grid(i32(i) + f.di, i32(j) + f.dj) {
            acc = acc + xpbd_dlambda_u(kind, p, u32(i32(p) + offset), f, coef, split);
        }
        if in_grid(i32(i) - f.di, i32(j) - f.dj) {
            acc = acc - xpbd_dlambda_u(kind, u32(i32(p) - offset), p, f, coef, split);
        }
    }
    return acc * pos_hi[p].w;
}

@compute @workgroup_size(16, 16, 1)
fn xpbd_predict(@builtin(global_invocation_id) id: vec3<u32>) {
    if xpbd_outside(id) {
        return;
    }
    let p = id.y * params.nx + id.x;
    let x0 = position(p);
    set_work(WORK_PREV_HI, p, x0.hi);
    set_work(WORK_PREV_LO, p, x0.lo);
    let movable = select(0.0, 1.0, pos_hi[p].w > 0.0);
    let v = add_increment(velocity(p), (params.dt * params.gravity) * movable);
    store_position(p, add_increment(x0, params.dt * (v.hi + v.lo)));
    store_velocity(p, v);
}

@compute @workgroup_size(16, 16, 1)
fn xpbd_project(@builtin(global_invocation_id) id: vec3<u32>) {
    if xpbd_outside(id) {
        return;
    }
    set_work(WORK_XPBD_DX, id.y * params.nx + id.x, xpbd_gather(id.y * params.nx + id.x, id.x, id.y, XPBD_POSITION));
}

@compute @workgroup_size(16, 16, 1)
fn xpbd_correct(@builtin(global_invocation_id) id: vec3<u32>) {
    if xpbd_outside(id) {
        return;
    }
    let p = id.y * params.nx + id.x;
    let dx = work_at(WORK_XPBD_DX, p);
    store_position(p, add_increment(position(p), dx));
    store_velocity(p, add_increment(velocity(p), dx * (1.0 / params.dt)));
}

@compute @workgroup_size(16, 16, 1)
fn xpbd_damp(@builtin(global_invocation_id) id: vec3<u32>) {
    if xpbd_outside(id) {
        return;
    }
    set_work(WORK_XPBD_DV, id.y * params.nx + id.x, xpbd_gather(id.y * params.nx + id.x, id.x, id.y, XPBD_DAMPING));
}

@compute @workgroup_size(16, 16, 1)
fn xpbd_finish(@builtin(global_invocation_id) id: vec3<u32>) {
    if xpbd_outside(id) {
        return;
    }
    let p = id.y * params.nx + id.x;
    let v = add_increment(velocity(p), work_at(WORK_XPBD_DV, p));
    let x0 = Df3(work_at(WORK_PREV_HI, p), work_at(WORK_PREV_LO, p));
    let done = collide(p, x0, position(p), v, dispatch_step.s);
    store_position(p, done.x);
    store_velocity(p, done.v);
}
