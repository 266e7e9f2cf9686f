// integrators.wgsl: one point's share of each integrator (docs/physics.md §2-3), as in
// crates/tela/src/cpu/mod.rs. The per-stage entry points (per_stage.wgsl) run
// one of these per invocation; the fused kernel (fused_small_cloth.wgsl) loops
// them over the points an invocation owns, with barriers in between.
//
// RK4, with h = (dt/2, dt/2, dt) and weights (1, 2, 2, 1):
// 1. Stage k (rk4_stage): a = accumulate_spring_forces at the stage input;
//    k_x = stage velocity, k_v = a; sums += w k; for k < 3 the next stage's
//    input is (lo + h k_x, v_hi + (v_lo + h k_v)), the offset kept in the low part.
// 2. rk4_finish: x += dt/6 sum_x and v += dt/6 sum_v by two-sum; collide (collide.wgsl).

// RK4 stage k at point p = (i, j).
fn rk4_stage_point(p: u32, i: u32, j: u32, k: u32) {
    let a = acceleration_at(p, i, j, k);
    let kx = stage_v(p, k);
    let w = select(2.0, 1.0, k == 0u || k == 3u);
    var sum_x = w * kx;
    var sum_v = w * a;
    if k > 0u {
        sum_x = work_at(WORK_SUM_X, p) + sum_x;
        sum_v = work_at(WORK_SUM_V, p) + sum_v;
    }
    set_work(WORK_SUM_X, p, sum_x);
    set_work(WORK_SUM_V, p, sum_v);
    if k < 3u {
        let h = select(params.half_dt, params.dt, k == 2u);
        let half = 2u * (k % 2u);
        set_work(WORK_STAGE_LO + half, p, pos_lo[p].xyz + h * kx);
        set_work(WORK_STAGE_V + half, p, vel[p].xyz + (vel[params.n + p].xyz + h * a));
    }
}

// The step's start position, for the face passes (Verlet keeps it anyway).
fn keep_start_for_faces(p: u32, x0: Df3) {
    if params.faces != 0u {
        set_work(WORK_PREV_HI, p, x0.hi);
        set_work(WORK_PREV_LO, p, x0.lo);
    }
}

// The RK4 update and the collision response after substep s.
fn rk4_finish_point(p: u32, s: u32) {
    let x0 = position(p);
    keep_start_for_faces(p, x0);
    let x = add_increment(x0, params.sixth_dt * work_at(WORK_SUM_X, p));
    let v = add_increment(velocity(p), params.sixth_dt * work_at(WORK_SUM_V, p));
    let done = collide(p, x0, x, v, s);
    store_position(p, done.x);
    store_velocity(p, done.v);
}

// The acceleration at stage input k (0: the state itself), kept for the
// update that follows.
fn store_acceleration_point(p: u32, i: u32, j: u32, k: u32) {
    set_work(WORK_SUM_V, p, acceleration_at(p, i, j, k));
}

// Symplectic Euler: v += dt a(x, v); x += dt v; then the response.
fn symplectic_euler_point(p: u32, s: u32) {
    let x0 = position(p);
    keep_start_for_faces(p, x0);
    let v = add_increment(velocity(p), params.dt * work_at(WORK_SUM_V, p));
    let x = add_increment(x0, params.dt * (v.hi + v.lo));
    let done = collide(p, x0, x, v, s);
    store_position(p, done.x);
    store_velocity(p, done.v);
}

// Velocity Verlet, first half: v_half = v + dt/2 a; x1 = x + dt v_half (the
// step's start position is kept for the response). The next force evaluation
// reads stage input 1: (x1, v_half + dt/2 a), the predicted end-of-step
// velocity, so that damping stays second order (as the CPU solver does).
fn verlet_drift_point(p: u32) {
    let x0 = position(p);
    set_work(WORK_PREV_HI, p, x0.hi);
    set_work(WORK_PREV_LO, p, x0.lo);
    let kick = params.half_dt * work_at(WORK_SUM_V, p);
    let v = add_increment(velocity(p), kick);
    let x1 = add_increment(x0, params.dt * (v.hi + v.lo));
    store_position(p, x1);
    store_velocity(p, v);
    set_work(WORK_STAGE_LO, p, x1.lo);
    set_work(WORK_STAGE_V, p, (v.hi + v.lo) + kick);
}

// Velocity Verlet, second half: v = v_half + dt/2 a(x1, v_half + dt/2 a); then the
// response. The acceleration is kept for the next step's first half.
fn verlet_kick_point(p: u32, s: u32) {
    let v = add_increment(velocity(p), params.half_dt * work_at(WORK_SUM_V, p));
    let x0 = Df3(work_at(WORK_PREV_HI, p), work_at(WORK_PREV_LO, p));
    let done = collide(p, x0, position(p), v, s);
    store_position(p, done.x);
    store_velocity(p, done.v);
}
