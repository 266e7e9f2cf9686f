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
