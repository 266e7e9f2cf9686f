//! XPBD (docs/physics.md §10) against physics and against RK4: stability on
//! every preset, colliders kept out, the hanging cloth's equilibrium stretch
//! converging to RK4's as the substeps grow, and (ignored: slow) the drape of
//! paper-static against RK4 at the paper's step.

use tela::{Fabric, Integrator, Precision, Scene, Simulation, PRESETS};

/// Mean and largest strain `|x_a - x_b| / l - 1` over every spring.
fn strains(fabric: &Fabric, pos: &[[f64; 3]]) -> (f64, f64) {
    let (mut sum, mut max, mut n) = (0.0, f64::NEG_INFINITY, 0usize);
    for (a, b, fi) in fabric.springs() {
        let d: f64 = (0..3).map(|k| (pos[a][k] - pos[b][k]).powi(2)).sum::<f64>().sqrt();
        let s = d / fabric.families[fi].rest_m - 1.0;
        sum += s;
        max = max.max(s);
        n += 1;
    }
    (sum / n as f64, max)
}

fn xpbd(mut s: Scene, substeps: i64) -> Scene {
    s.solver.integrator = Integrator::Xpbd;
    s.solver.xpbd_substeps = substeps;
    s.validate().expect("valid");
    s
}

#[test]
fn every_preset_is_stable_for_10_s_at_60_hz_with_10_substeps() {
    every_preset_is_stable_for_10_s(10);
}

#[test]
fn every_preset_is_stable_for_10_s_at_60_hz_with_20_substeps() {
    every_preset_is_stable_for_10_s(20);
}

fn every_preset_is_stable_for_10_s(substeps: i64) {
    for (name, _) in PRESETS {
        {
            let scene = xpbd(Scene::load(name).unwrap(), substeps);
            let mut sim = Simulation::cpu(&scene, Precision::F32);
            let frames = (10.0 / scene.frame_s()).round() as u64;
            assert_eq!(frames, 600);
            // The largest kinetic energy in the first and the last 2 s, the largest strain.
            let (mut early, mut late, mut strain) = (0.0f64, 0.0f64, 0.0f64);
            sim.run_frames(frames, |_, m| {
                if m.frame <= 120 {
                    early = early.max(m.kinetic_j);
                }
                if m.frame > frames - 120 {
                    late = late.max(m.kinetic_j);
                }
                strain = strain.max(m.max_strain);
                Ok(())
            })
            .unwrap_or_else(|e| panic!("{name}, {substeps} substeps: {e}"));
            assert!((sim.time_s() - 10.0).abs() < 1e-9);
            println!(
                "{name}, {substeps} substeps: largest strain {strain:.4}; largest kinetic energy in the first 2 s {early:.4e} J, in the last 2 s {late:.4e} J"
            );
            // run_frames has checked every frame for non-finite values and torn
            // springs (strain 10). An unstable mode would also pump energy in:
            // every preset comes to rest or keeps the motion its colliders
            // give it, except slope, where the cloth slides down for good.
            if *name == "slope" {
                assert_slides_as_coulomb_says(&scene, &mut sim);
            } else {
                assert!(
                    late <= early,
                    "{name}, {substeps} substeps: the kinetic energy grew from {early:e} to {late:e} J"
                );
            }
        }
    }
}

/// On the slope (friction mu below the tangent of the incline) the cloth
/// accelerates at `|g_t| - mu |g_n|`: its mean velocity after the run is that times t.
fn assert_slides_as_coulomb_says(scene: &Scene, sim: &mut Simulation) {
    let g = tela::DVec3::from_array(scene.solver.gravity_m_s2);
    let n = tela::DVec3::from_array(scene.colliders[0].normal.expect("plane"));
    let (gn, gt) = (g.dot(n), g - g.dot(n) * n);
    let a = gt.length() - scene.colliders[0].friction * gn.abs();
    let v = sim.velocities().unwrap();
    let mean = v.iter().map(|v| tela::DVec3::from_array(*v)).sum::<tela::DVec3>() / v.len() as f64;
    let expected = a * sim.time_s();
    println!("slope: mean velocity {:.5} m/s along the slope, Coulomb's {expected:.5} m/s", mean.dot(gt.normalize()));
    assert!((mean.dot(gt.normalize()) - expected).abs() < 1e-3 * expected, "{mean:?} against {expected}");
}

/// The number of points inside some collider's collision surface, at every
/// frame of `frames`, summed.
fn points_inside(scene: &Scene, frames: u64) -> (u64, f64) {
    let mut sim = Simulation::cpu(scene, Precision::F64);
    let (mut inside, mut deepest) = (0, 0.0f64);
    sim.run_frames(frames, |_, m| {
        inside += m.points_inside;
        deepest = deepest.max(m.max_point_depth_m);
        Ok(())
    })
    .expect("runs");
    (inside, deepest)
}

#[test]
fn project_keeps_points_out_under_xpbd_as_under_rk4() {
    // The table (a rounded box, friction 0.4) and floor, and the capsule arm
    // that turns under the cloth: every point outside every collider at
    // every frame, with either integrator.
    for (name, rk4_frames) in [("drape-table", 150), ("capsule-arm", 300)] {
        let rk4 = Scene::load(name).unwrap();
        let x = xpbd(rk4.clone(), 20);
        let xpbd_frames = (rk4_frames as f64 * rk4.frame_s() / x.frame_s()).ceil() as u64;
        let (a, da) = points_inside(&rk4, rk4_frames);
        let (b, db) = points_inside(&x, xpbd_frames);
        println!("{name}: points inside over the run: rk4 {a} (deepest {da:e} m), xpbd {b} (deepest {db:e} m)");
        assert_eq!((a, b), (0, 0), "{name}");
        // And the cloth did reach the collider.
        let mut sim = Simulation::cpu(&x, Precision::F64);
        sim.run_frames(xpbd_frames, |_, _| Ok(())).unwrap();
        let pos = sim.positions().unwrap();
        let c = &sim.colliders()[0];
        let near = pos
            .iter()
            .filter(|p| c.shape.sdf(c.pose().inverse_apply(tela::DVec3::from_array(**p))) - c.contact.offset < 1e-3)
            .count();
        assert!(near > 0, "{name}: the cloth never reached the collider");
    }
}

/// A cloth of 8 x 8 points hanging from its top row (the paper's springs and
/// point mass), after `seconds`: mean and largest strain.
fn hanging(integrator: Integrator, substeps: i64, seconds: f64) -> (f64, f64) {
    let text = r#"
        [cloth]
        nx = 8
        ny = 8
        width_m = 0.25
        height_m = 0.25
        mass_kg = 32.0
        plane = "xy"
        origin_m = [0.0, 1.0, 0.0]
        pins = [[0, 0], [1, 0], [2, 0], [3, 0], [4, 0], [5, 0], [6, 0], [7, 0]]
        [solver]
        dt_s = 5e-5
        substeps = 200
        "#;
    let mut s = Scene::parse(text, "hanging", "hanging").unwrap();
    s.solver.integrator = integrator;
    s.solver.xpbd_substeps = substeps;
    let mut sim = Simulation::cpu(&s, Precision::F64);
    let frames = (seconds / s.frame_s()).round() as u64;
    sim.run_frames(frames, |_, _| Ok(())).unwrap();
    let speed = sim.velocities().unwrap().iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(speed < 1e-5, "{} {substeps}: still moving at {speed} m/s", integrator.name());
    let pos = sim.positions().unwrap();
    strains(sim.fabric(), &pos)
}

#[test]
fn hanging_cloth_stretch_approaches_rk4_as_substeps_grow() {
    let (rk4_mean, rk4_max) = hanging(Integrator::Rk4, 0, 3.0);
    println!("rk4 at 5e-5 s: mean strain {rk4_mean:.6e}, largest {rk4_max:.6e}");
    let mut last = f64::INFINITY;
    for substeps in [10, 20, 40, 80, 160] {
        let (mean, max) = hanging(Integrator::Xpbd, substeps, 3.0);
        let gap = (mean - rk4_mean).abs() / rk4_mean;
        println!(
            "xpbd, 1/60 s in {substeps:>3} substeps: mean strain {mean:.6e} ({:+.3}% of rk4's), largest {max:.6e} ({:+.3}%)",
            100.0 * (mean / rk4_mean - 1.0),
            100.0 * (max / rk4_max - 1.0)
        );
        assert!(gap < last, "{substeps} substeps: {gap} is no closer than {last}");
        last = gap;
    }
    assert!(last < 0.01, "160 substeps: mean strain {:.3}% from rk4's", 100.0 * last);
}

fn distance(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    a.iter().zip(b).map(|(p, q)| (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>().sqrt()).fold(0.0, f64::max)
}

/// Positions of `scene` (f64) at each of `times` s.
fn positions_at(scene: &Scene, times: &[f64]) -> Vec<Vec<[f64; 3]>> {
    let mut sim = Simulation::cpu(scene, Precision::F64);
    times
        .iter()
        .map(|&t| {
            let frames = (t / scene.frame_s()).round() as u64 - sim.frame();
            sim.run_frames(frames, |_, _| Ok(())).unwrap();
            sim.positions().unwrap()
        })
        .collect()
}

/// paper-static at 0.25 s (falling, first contact) and 2 s (draped): RK4 at
/// the paper's 5e-6 s against XPBD at 1/60 s in 10 to 80 substeps, and
/// against RK4 at 1e-5 s (how far two RK4 runs drift apart).
/// `cargo test --release -p tela --test xpbd -- --ignored --nocapture`.
#[test]
#[ignore = "slow: 600,000 RK4 steps"]
fn paper_static_drape_against_rk4() {
    let times = [0.25, 2.0];
    let rk4 = Scene::load("paper-static").unwrap();
    let fabric = Fabric::from_scene(&rk4);
    let reference = positions_at(&rk4, &times);
    let report = |what: &str, got: &[Vec<[f64; 3]>]| {
        for (k, &t) in times.iter().enumerate() {
            let (mean, max) = strains(&fabric, &got[k]);
            println!(
                "{what}, t = {t} s: mean strain {mean:.4e}, largest {max:.4e}; largest vertex distance from rk4 at 5e-6 s {:.4e} m",
                distance(&got[k], &reference[k])
            );
        }
    };
    report("rk4, dt 5e-6 s", &reference);
    let mut coarse = rk4.clone();
    coarse.solver.dt_s = 1e-5;
    coarse.solver.substeps = 200;
    report("rk4, dt 1e-5 s", &positions_at(&coarse, &times));
    for substeps in [10, 20, 40, 80] {
        let x = xpbd(rk4.clone(), substeps);
        let k = tela::xpbd_constants(&x);
        report(
            &format!("xpbd, {substeps} substeps (stiffness ratio {:.4})", k.stiffness_ratio),
            &positions_at(&x, &times),
        );
    }
}

mod faces_common;

/// XPBD on the scene's own clock (frames of `frame_s`, 20 substeps), so that
/// frame numbers mean what they mean under RK4.
fn xpbd_same_frames(s: &Scene) -> Scene {
    let mut x = s.clone();
    x.solver.xpbd_frame_s = s.frame_s();
    xpbd(x, 20)
}

#[test]
fn faces_stay_out_under_xpbd_as_under_rk4() {
    // paper-static without the radius offset, 2 s: points alone let faces dip
    // into the sphere, the face pass (after each substep's point response)
    // keeps every face out.
    // Points are out to f64 rounding: the contact test compares |x - c|^2 with
    // R^2, the metric takes R - |x - c|, and the two round differently by an
    // ulp or so of R (2.8e-17 m) for a point placed on the surface.
    const POINT_TOL_M: f64 = 1e-15;
    let (mut depth, mut point) = ([0.0f64; 2], [0.0f64; 2]);
    for (k, faces) in [false, true].into_iter().enumerate() {
        let mut s = xpbd(Scene::load("paper-static").unwrap(), 20);
        s.collision.radius_offset = false;
        s.set_faces_all(faces);
        let mut sim = Simulation::cpu(&s, Precision::F64);
        let frames = (2.0 / s.frame_s()).round() as u64;
        sim.run_frames(frames, |_, m| {
            depth[k] = depth[k].max(m.max_face_depth_m);
            point[k] = point[k].max(m.max_point_depth_m);
            Ok(())
        })
        .expect("runs");
    }
    println!(
        "paper-static under xpbd, 2 s: deepest face {:e} m with points only, {:e} m with faces; deepest point {:e}, {:e} m",
        depth[0], depth[1], point[0], point[1]
    );
    assert!(point[0] <= POINT_TOL_M && point[1] <= POINT_TOL_M, "points inside: {point:?}");
    assert!(depth[0] > 10.0 * faces_common::FACE_TOL_M, "points alone let faces in: {:e} m", depth[0]);
    assert!(depth[1] <= faces_common::FACE_TOL_M, "faces on: {:e} m", depth[1]);
}

#[test]
fn the_thin_fast_rod_is_caught_by_faces_under_xpbd() {
    let make = |s: &Scene| Simulation::cpu(&xpbd_same_frames(s), Precision::F64);
    faces_common::rod_sweep_points_only_tunnels(&make);
    faces_common::rod_sweep_faces_carry_the_curtain(&make);
}
