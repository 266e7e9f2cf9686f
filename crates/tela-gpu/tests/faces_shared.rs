//! The face-contact test bodies of the CPU (`crates/tela/tests/faces_common`),
//! run on the GPU backend (docs/physics.md §9), those whose runs are short
//! enough for lavapipe.

mod common;
#[path = "../../tela/tests/faces_common/mod.rs"]
mod faces_common;

use common::gpu;
use faces_common as f;
use tela::{Scene, Simulation};
use tela_gpu::KernelPath;

fn on_gpu(scene: &Scene) -> Simulation {
    gpu(scene, KernelPath::Auto)
}

#[test]
fn rod_sweep_faces_carry_the_curtain() {
    f::rod_sweep_faces_carry_the_curtain(&on_gpu);
}

/// Under XPBD on the scene's own frames (20 substeps each): the face pass
/// runs after every substep's collision, as the CPU's does.
#[test]
fn rod_sweep_faces_carry_the_curtain_under_xpbd() {
    f::rod_sweep_faces_carry_the_curtain(&|s: &Scene| {
        let mut x = s.clone();
        x.solver.integrator = tela::Integrator::Xpbd;
        x.solver.xpbd_frame_s = s.frame_s();
        x.solver.xpbd_substeps = 20;
        x.validate().expect("valid");
        on_gpu(&x)
    });
}

#[test]
fn drape_with_stretched_cells() {
    f::drape_with_stretched_cells(&on_gpu);
}
