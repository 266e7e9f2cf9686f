//! No subnormal floats in the state: far from a contact, velocity low parts
//! and RK4 sums decay toward zero, and on Intel cores every operation on a
//! subnormal costs a microcode assist. The CPU backend's threads flush them.

use tela::{Precision, Scene, Simulation};

/// Subnormals anywhere in the CPU backend's arrays.
fn subnormals(sim: &Simulation) -> usize {
    sim.backend().as_any().downcast_ref::<tela::CpuBackend<f32>>().expect("the CPU backend").subnormals()
}

#[test]
fn a_128_x_128_cloth_in_free_fall_holds_no_subnormal() {
    // Without flushing, this is where they were: the interior falls rigidly while
    // the wave from the pins spreads, and its spring forces and stage offsets
    // decay into the subnormal range (about 6,000 to 20,000 values in frames 1-15
    // here, and a 128 x 128 step at 0.25x the speed of the same step without them).
    let mut s = Scene::load("paper-static").expect("preset");
    s.cloth.nx = 128;
    s.cloth.ny = 128;
    s.solver.substeps = 100;
    let mut sim = Simulation::cpu(&s, Precision::F32);
    for f in 1..=12 {
        sim.step_frame().expect("frame");
        assert_eq!(subnormals(&sim), 0, "subnormal values after frame {f}");
    }
}

#[test]
fn the_stepping_threads_flush_subnormals_and_the_caller_is_untouched() {
    let before = tela::flushes_subnormals();
    let mut sim = Simulation::cpu(&Scene::load("paper-static").expect("preset"), Precision::F32);
    sim.step_frame().expect("frame");
    assert_eq!(tela::flushes_subnormals(), before, "stepping changed the caller's float mode");
}
