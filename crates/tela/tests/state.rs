//! `State` is a value: read at frame k and written into a fresh simulation of
//! the same scene, it continues bit for bit as the original does, for every
//! integrator and precision, with moving colliders (the paper's lerp carries
//! a target that swaps, keyframes depend on the clock). Reset replays frame 0.

use tela::{Integrator, Precision, Scene, Simulation};

fn scene(preset: &str, integrator: Integrator) -> Scene {
    let mut s = Scene::load(preset).expect("preset");
    s.solver.integrator = integrator;
    if preset.starts_with("paper") {
        // Coarser steps (stable at 32 x 32), so that a few frames reach the sphere.
        s.solver.dt_s = 5e-5;
        s.solver.substeps = 40;
        s.cloth.origin_m[1] = 0.802;
    }
    // XPBD on the same clock as the others, so that the same frames reach the collider.
    s.solver.xpbd_frame_s = s.solver.dt_s * s.solver.substeps as f64;
    s.solver.xpbd_substeps = 4;
    s.validate().expect("valid");
    s
}

/// Positions, velocities and metrics rows of `frames` more frames.
fn continue_run(sim: &mut Simulation, frames: u64) -> (Vec<[f64; 3]>, Vec<[f64; 3]>, Vec<String>) {
    let mut rows = Vec::new();
    sim.run_frames(frames, |_, m| {
        rows.push(m.csv_row());
        Ok(())
    })
    .expect("frames");
    (sim.positions().expect("positions"), sim.velocities().expect("velocities"), rows)
}

/// Whether some point is within 1 mm of some collider's collision surface.
fn in_contact(sim: &mut Simulation) -> bool {
    let pos = sim.positions().expect("positions");
    sim.colliders().iter().any(|c| {
        pos.iter().any(|p| {
            let local = c.pose().inverse_apply(tela::DVec3::from_array(*p));
            c.shape.sdf(local) - c.contact.offset < 1e-3
        })
    })
}

#[test]
fn a_state_written_back_continues_bit_for_bit() {
    // capsule-arm is saved just after its arm starts to swing (0.5 s).
    for (preset, warm) in [("paper-moving", 12), ("capsule-arm", 130)] {
        for integrator in Integrator::ALL {
            for precision in [Precision::F32, Precision::F64] {
                let s = scene(preset, integrator);
                let mut a = Simulation::cpu(&s, precision);
                continue_run(&mut a, warm);
                let saved = a.state().expect("state");
                let original = continue_run(&mut a, 10);
                let mut b = Simulation::cpu(&s, precision);
                b.set_state(&saved).expect("set_state");
                assert_eq!((b.frame(), b.time_s()), (warm, saved.steps as f64 * s.step_s()));
                let resumed = continue_run(&mut b, 10);
                let what = format!("{preset}, {}, {}", integrator.name(), precision.name());
                assert!(in_contact(&mut a), "{what}: the run never reached a collider");
                assert!(original.0 == resumed.0, "{what}: positions differ after resuming");
                assert!(original.1 == resumed.1, "{what}: velocities differ after resuming");
                assert!(original.2 == resumed.2, "{what}: metrics rows differ after resuming");
                // A state read again is the same value.
                assert!(a.state().expect("state") == b.state().expect("state"), "{what}: the states read back differ");
            }
        }
    }
}

#[test]
fn reset_replays_from_frame_zero() {
    let s = scene("paper-moving", Integrator::Verlet);
    let mut sim = Simulation::cpu(&s, Precision::F32);
    let first = continue_run(&mut sim, 8);
    sim.reset().expect("reset");
    assert_eq!(sim.frame(), 0);
    assert!(continue_run(&mut sim, 8) == first, "a reset run differs from the first");
}

#[test]
fn a_state_of_another_scene_is_refused() {
    let mut small = Scene::load("paper-static").expect("preset");
    small.cloth.nx = 8;
    let mut a = Simulation::cpu(&small, Precision::F64);
    let saved = a.state().expect("state");
    let mut b = Simulation::cpu(&Scene::load("paper-static").expect("preset"), Precision::F64);
    let e = b.set_state(&saved).expect_err("sizes differ");
    assert!(e.to_string().contains("points"), "{e}");
}

#[test]
fn one_two_and_four_threads_give_the_same_bits() {
    // Both reach the sphere (see `scene`): XPBD's banded collision runs too.
    for (integrator, frames) in [(Integrator::Rk4, 6), (Integrator::Xpbd, 40)] {
        let mut s = scene("paper-moving", integrator);
        s.cloth.nx = 64;
        s.cloth.ny = 48;
        same_bits_on_1_2_4_threads(&s, frames);
    }
}

#[test]
fn rk4s_wavefront_gives_the_bits_of_four_sweeps() {
    // 128 x 128: big enough for the wavefront, in contact after a few frames;
    // 4 threads give bands of 32 rows, with three seams.
    let mut s = scene("paper-moving", Integrator::Rk4);
    s.cloth.nx = 128;
    s.cloth.ny = 128;
    for precision in [Precision::F32, Precision::F64] {
        let run = |threads, wavefront| {
            let options = tela::CpuOptions { threads, wavefront, swept_faces: false, ..tela::CpuOptions::default() };
            let mut sim = Simulation::new(&s, tela::cpu_backend_with(&s, precision, options));
            continue_run(&mut sim, 8);
            assert!(in_contact(&mut sim), "the cloth reaches the sphere");
            sim.state().expect("state")
        };
        let sweeps = run(1, false);
        for (threads, wavefront) in [(2, false), (1, true), (2, true), (3, true), (4, true)] {
            let what = format!("{} threads, wavefront {wavefront}, {}", threads, precision.name());
            assert!(run(threads, wavefront) == sweeps, "{what}: not the bits of four sweeps on one thread");
        }
    }
}

#[test]
fn face_corrections_leave_the_stage_input_a_full_reload_gives() {
    // After a step whose face pass moved points, RK4 reloads its stage input
    // (and the wavefront's high parts) for those points alone. A run that
    // writes its state back after every step, which reloads all of them,
    // must give the same bits: with and without the wavefront (128 x 128 and
    // 32 x 32), one step a frame, faces pushed out (no radius offset).
    for (n, frames) in [(32, 600), (128, 260)] {
        let mut s = scene("paper-moving", Integrator::Rk4);
        (s.cloth.nx, s.cloth.ny) = (n, n);
        (s.solver.substeps, s.collision.faces, s.collision.radius_offset) = (1, true, false);
        s.cloth.origin_m[1] = 0.8;
        s.validate().expect("valid");
        for precision in [Precision::F32, Precision::F64] {
            let mut a = Simulation::cpu(&s, precision);
            let mut b = Simulation::cpu(&s, precision);
            let mut deepest: f64 = 0.0;
            for frame in 0..frames {
                let (pa, ..) = continue_run(&mut a, 1);
                let (pb, ..) = continue_run(&mut b, 1);
                let state = b.state().expect("state");
                b.set_state(&state).expect("set_state");
                assert!(pa == pb, "{n} x {n}, {}: frame {frame} differs from the reloaded run", precision.name());
                deepest = deepest.max(b.metrics().expect("metrics").max_face_depth_m);
            }
            assert!(in_contact(&mut a), "{n} x {n}: the cloth reaches the sphere");
            assert!(deepest <= 1e-6, "{n} x {n}: faces stayed out ({deepest} m)");
        }
    }
}

#[test]
fn bands_on_one_thread_beside_the_face_pass_give_the_bits_of_bands_on_two() {
    // A small cloth with faces on runs its bands one after another while the
    // face pass runs each step (`FACE_PARALLEL_POINTS`): the same bits as on
    // their threads.
    let mut s = scene("paper-moving", Integrator::Rk4);
    (s.collision.faces, s.collision.radius_offset) = (true, false);
    s.cloth.origin_m[1] = 0.8;
    s.validate().expect("valid");
    for precision in [Precision::F32, Precision::F64] {
        let run = |face_parallel_points| {
            let options = tela::CpuOptions { threads: 2, face_parallel_points, ..Default::default() };
            let mut sim = Simulation::new(&s, tela::cpu_backend_with(&s, precision, options));
            assert_eq!(sim.info().threads, 2, "two bands");
            continue_run(&mut sim, 40);
            assert!(in_contact(&mut sim), "the cloth reaches the sphere");
            sim.state().expect("state")
        };
        assert!(run(tela::FACE_PARALLEL_POINTS) == run(0), "{}: serial bands differ", precision.name());
    }
}

fn same_bits_on_1_2_4_threads(s: &Scene, frames: u64) {
    for precision in [Precision::F32, Precision::F64] {
        let states: Vec<tela::State> = [1, 2, 4]
            .into_iter()
            .map(|threads| {
                // Bands on their threads even beside the face pass (the swept face depth, in f64).
                let (parallel_points, face_parallel_points) = (1024, 0);
                let options = tela::CpuOptions { parallel_points, face_parallel_points, threads, ..Default::default() };
                let mut sim = Simulation::new(s, tela::cpu_backend_with(s, precision, options));
                assert_eq!(sim.info().threads, threads, "bands follow the thread count");
                continue_run(&mut sim, frames);
                sim.state().expect("state")
            })
            .collect();
        let what = format!("{} {}", s.solver.integrator.name(), precision.name());
        assert!(states[0] == states[1] && states[1] == states[2], "{what}: thread counts differ");
    }
}
