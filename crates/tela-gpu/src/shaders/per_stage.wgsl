// per_stage.wgsl: the general path. One invocation per mass point in 16 x 16
// workgroups, dispatched ceil(nx / 16) x ceil(ny / 16); every dispatch boundary
// is the global barrier the algorithm needs between phases.
//
// A step is, per integrator:
// - RK4: rk4_stage (STAGE = 0, 1, 2, 3), rk4_finish.
// - Symplectic Euler: accumulate_spring_forces, symplectic_euler.
// - Verlet: [accumulate_spring_forces, once after a reset], verlet_drift,
//   verlet_accumulate_spring_forces, verlet_kick.

// The RK4 stage a pipeline runs (0..3).
override STAGE: u32 = 0u;

fn point_of(id: vec3<u32>) -> u32 {
    return id.y * params.nx + id.x;
}

fn outside(id: vec3<u32>) -> bool {
    return id.x >= params.nx || id.y >= params.ny;
}

@compute @workgroup_size(16, 16, 1)
fn rk4_stage(@builtin(global_invocation_id) id: vec3<u32>) {
    if outside(id) {
        return;
    }
    rk4_stage_point(point_of(id), id.x, id.y, STAGE);
}

@compute @workgroup_size(16, 16, 1)
fn rk4_finish(@builtin(global_invocation_id) id: vec3<u32>) {
    if outside(id) {
        return;
    }
    rk4_finish_point(point_of(id), dispatch_step.s);
}

@compute @workgroup_size(16, 16, 1)
fn accumulate_spring_forces(@builtin(global_invocation_id) id: vec3<u32>) {
    if outside(id) {
        return;
    }
    store_acceleration_point(point_of(id), id.x, id.y, 0u);
}

// Verlet's second evaluation, at the stage input verlet_drift wrote.
@compute @workgroup_size(16, 16, 1)
fn verlet_accumulate_spring_forces(@builtin(global_invocation_id) id: vec3<u32>) {
    if outside(id) {
        return;
    }
    store_acceleration_point(point_of(id), id.x, id.y, 1u);
}

@compute @workgroup_size(16, 16, 1)
fn symplectic_euler(@builtin(global_invocation_id) id: vec3<u32>) {
    if outside(id) {
        return;
    }
    symplectic_euler_point(point_of(id), dispatch_step.s);
}

@compute @workgroup_size(16, 16, 1)
fn verlet_drift(@builtin(global_invocation_id) id: vec3<u32>) {
    if outside(id) {
        return;
    }
    verlet_drift_point(point_of(id));
}

@compute @workgroup_size(16, 16, 1)
fn verlet_kick(@builtin(global_invocation_id) id: vec3<u32>) {
    if outside(id) {
        return;
    }
    verlet_kick_point(point_of(id), dispatch_step.s);
}
