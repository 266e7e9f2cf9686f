// fused_small_cloth.wgsl: the whole cloth in one workgroup of 16 x 16
// invocations, each owning the points lid, lid + 256, lid + 512, ...; the
// phases of a step are separated by storageBarrier (a control barrier that
// also orders storage memory within the workgroup) instead of dispatch
// boundaries, and one dispatch runs `params.fused_chunk` substeps. For small
// cloths (the paper's 1,024 points) this removes thousands of dispatches per
// frame. Same point functions, same order of operations as per_stage.wgsl.

// The scene's integrator, one of INTEGRATOR_* (mirrored in layout.rs).
const INTEGRATOR_RK4: u32 = 0u;
const INTEGRATOR_SYMPLECTIC_EULER: u32 = 1u;
const INTEGRATOR_VERLET: u32 = 2u;
override INTEGRATOR: u32 = INTEGRATOR_RK4;

const GROUP_INVOCATIONS: u32 = 256u;

@compute @workgroup_size(16, 16, 1)
fn fused_small_cloth(@builtin(local_invocation_index) lid: u32) {
    let n = params.n;
    let nx = params.nx;
    let first = dispatch_step.s;
    let end = min(first + params.fused_chunk, params.substeps + 1u);
    for (var s = first; s < end; s++) {
        if INTEGRATOR == INTEGRATOR_RK4 {
            for (var k = 0u; k < 4u; k++) {
                for (var p = lid; p < n; p += GROUP_INVOCATIONS) {
                    rk4_stage_point(p, p % nx, p / nx, k);
                }
                storageBarrier();
            }
            for (var p = lid; p < n; p += GROUP_INVOCATIONS) {
                rk4_finish_point(p, s);
            }
            storageBarrier();
        } else if INTEGRATOR == INTEGRATOR_SYMPLECTIC_EULER {
            for (var p = lid; p < n; p += GROUP_INVOCATIONS) {
                store_acceleration_point(p, p % nx, p / nx, 0u);
            }
            storageBarrier();
            for (var p = lid; p < n; p += GROUP_INVOCATIONS) {
                symplectic_euler_point(p, s);
            }
            storageBarrier();
        } else {
            for (var p = lid; p < n; p += GROUP_INVOCATIONS) {
                verlet_drift_point(p);
            }
            storageBarrier();
            for (var p = lid; p < n; p += GROUP_INVOCATIONS) {
                store_acceleration_point(p, p % nx, p / nx, 1u);
            }
            storageBarrier();
            for (var p = lid; p < n; p += GROUP_INVOCATIONS) {
                verlet_kick_point(p, s);
            }
            storageBarrier();
        }
    }
}
