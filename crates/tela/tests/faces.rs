//! Face-aware contact on the CPU f64 reference (docs/physics.md §9); the
//! bodies are in `faces_common`, shared with the GPU's tests.

mod faces_common;

use faces_common as f;
use tela::{Precision, Scene, Simulation};

fn cpu(scene: &Scene) -> Simulation {
    Simulation::cpu(scene, Precision::F64)
}

#[test]
fn rod_sweep_points_only_tunnels() {
    f::rod_sweep_points_only_tunnels(&cpu);
}

#[test]
fn rod_sweep_faces_carry_the_curtain() {
    f::rod_sweep_faces_carry_the_curtain(&cpu);
}

/// Points alone let faces dip from frame 118 (paper-static) and 128
/// (paper-moving) on; these frame counts reach into that. In f32 to keep
/// the test short: the face pass is f64 on either.
#[test]
fn paper_static_faces_stay_out() {
    f::paper_faces_stay_out(&|s: &Scene| Simulation::cpu(s, Precision::F32), "paper-static", 160);
}

#[test]
fn paper_moving_faces_stay_out() {
    f::paper_faces_stay_out(&|s: &Scene| Simulation::cpu(s, Precision::F32), "paper-moving", 150);
}

#[test]
fn drape_with_stretched_cells() {
    f::drape_with_stretched_cells(&cpu);
}
