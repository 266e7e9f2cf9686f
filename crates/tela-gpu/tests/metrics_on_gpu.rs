//! The GPU's metrics reduction against `tela::compute_metrics` (f64) on the
//! very same positions and velocities (read back from the GPU): the paper's
//! sphere along a run, and every shape, per collider, on cloths placed
//! through them.

mod common;

use common::*;
use tela::{compute_metrics as compute, PointState, Response, Scene};
use tela_gpu::KernelPath;

#[test]
fn gpu_metrics_equal_cpu_metrics_on_the_same_positions() {
    // Method 1 without the radius offset lets points and faces sink inside r,
    // so depths and counts are not all zero.
    let mut scene = contact_scene("paper-static", 5e-3, 5e-5, 40);
    scene.collision.response = Response::Reflect;
    scene.collision.radius_offset = false;
    let mut gpu = gpu(&scene, KernelPath::Auto);
    let (mut checked_inside, mut checked_face) = (false, false);
    for frame in 1..=30u64 {
        gpu.step_frame().expect("frame");
        if frame < 16 {
            continue;
        }
        let g = gpu.metrics().expect("gpu metrics");
        let pos = gpu.positions().expect("positions");
        let vel = gpu.velocities().expect("velocities");
        let (center, radius, _) = sphere_of(&gpu);
        let at: Vec<tela::ColliderAt> = gpu.colliders().iter().map(|c| c.at()).collect();
        let fabric = gpu.fabric().clone();
        let c = compute(&fabric, scene.solver.gravity_m_s2, &pos, &vel, &at);

        // Depths: the GPU works in f32 coordinates relative to the centre (0.3 m
        // at 6e-8 relative: 2e-8 m), then a length: 1e-7 m covers both.
        assert!((g.max_point_depth_m - c.max_point_depth_m).abs() < 1e-7, "frame {frame}: point depth {g:?} vs {c:?}");
        assert!((g.max_face_depth_m - c.max_face_depth_m).abs() < 1e-7, "frame {frame}: face depth {g:?} vs {c:?}");
        // Points inside: equal, except points within that 1e-7 m of r.
        let band = pos
            .iter()
            .filter(|p| {
                let d = ((p[0] - center[0]).powi(2) + (p[1] - center[1]).powi(2) + (p[2] - center[2]).powi(2)).sqrt();
                (d - radius).abs() < 1e-7
            })
            .count() as u64;
        assert!(
            g.points_inside.abs_diff(c.points_inside) <= band,
            "frame {frame}: inside {} vs {}",
            g.points_inside,
            c.points_inside
        );
        checked_inside |= c.points_inside > 0;
        checked_face |= c.max_face_depth_m > 0.0;
        // Energies: f32 per point and per workgroup (256 terms, a tree), f64
        // across workgroups: relative error a few 1e-7 of the sum of |terms|.
        let m = fabric.point_mass;
        let kinetic_scale: f64 = vel.iter().map(|v| 0.5 * m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2])).sum();
        assert!(
            (g.kinetic_j - c.kinetic_j).abs() <= 2e-6 * kinetic_scale + 1e-9,
            "frame {frame}: kinetic {} vs {}",
            g.kinetic_j,
            c.kinetic_j
        );
        let g_abs = scene.solver.gravity_m_s2.map(f64::abs);
        let grav_scale: f64 =
            pos.iter().map(|p| m * (g_abs[0] * p[0].abs() + g_abs[1] * p[1].abs() + g_abs[2] * p[2].abs())).sum();
        // Elastic: an extension is known to ~4e-9 m (f32 at a 0.03 m spring
        // vector), so each spring's energy to k |ext| 4e-9.
        let elastic_slack: f64 = fabric
            .springs()
            .map(|(a, b, fi)| {
                let f = &fabric.families[fi];
                let d = ((pos[a][0] - pos[b][0]).powi(2)
                    + (pos[a][1] - pos[b][1]).powi(2)
                    + (pos[a][2] - pos[b][2]).powi(2))
                .sqrt();
                f.k * (d - f.rest_m).abs() * 4e-9 + 0.5 * f.k * 16e-18
            })
            .sum();
        let tol = 2e-6 * grav_scale + elastic_slack;
        assert!(
            (g.potential_j - c.potential_j).abs() <= tol,
            "frame {frame}: potential {} vs {} (tolerance {tol:e})",
            g.potential_j,
            c.potential_j
        );
        // Strain: 4e-9 m over the shortest rest length (1/31 m).
        assert!(
            (g.max_strain - c.max_strain).abs() < 4e-9 * 31.0 * 2.0,
            "frame {frame}: strain {} vs {}",
            g.max_strain,
            c.max_strain
        );
        assert_eq!(g.finite, c.finite);
        assert!(g.finite);
    }
    assert!(checked_inside, "no frame had points inside r: depths and counts were not exercised");
    assert!(checked_face, "no frame had a face inside r: face depth was not exercised");
}

#[test]
fn metrics_report_a_blow_up_as_not_finite() {
    // 20 ms steps on a cloth whose stable limit is about 0.1 ms: it explodes.
    let mut scene = tela::Scene::load("paper-static").expect("preset");
    scene.solver.integrator = tela::Integrator::SymplecticEuler;
    scene.solver.dt_s = 2e-2;
    scene.solver.substeps = 20;
    let mut gpu = gpu(&scene, KernelPath::PerStage);
    let mut finite = true;
    for _ in 0..10 {
        gpu.step_frame().expect("frame");
        finite &= gpu.metrics().expect("metrics").finite;
    }
    assert!(!finite, "a run at 200 x the stable step must stop being finite");
}

/// A 48 x 48 cloth over 2 m x 2 m and one collider of each kind under it:
/// a sphere, a capsule, a tilted plane, a rotated box and a rotated rounded box.
fn every_shape_scene() -> Scene {
    let text = r#"
        [cloth]
        nx = 48
        ny = 48
        width_m = 2.0
        height_m = 2.0
        mass_kg = 1.0
        origin_m = [-1.0, 0.0, -1.0]
        [[collider]]
        shape = "sphere"
        center_m = [-0.55, 0.0, -0.55]
        radius_m = 0.25
        [[collider]]
        shape = "capsule"
        a_m = [0.25, 0.0, -0.8]
        b_m = [0.85, 0.05, -0.35]
        radius_m = 0.12
        [[collider]]
        shape = "plane"
        point_m = [0.0, -0.12, 0.0]
        normal = [0.05, 1.0, 0.03]
        [[collider]]
        shape = "box"
        center_m = [-0.55, 0.0, 0.55]
        half_extents_m = [0.25, 0.15, 0.2]
        rotation_deg = [10.0, 30.0, 5.0]
        [[collider]]
        shape = "box"
        center_m = [0.55, 0.0, 0.55]
        half_extents_m = [0.25, 0.15, 0.2]
        rotation_deg = [0.0, 20.0, 4.0]
        rounding_m = 0.05
        "#;
    Scene::parse(text, "every-shape", "every-shape").unwrap_or_else(|e| panic!("{e}"))
}

/// Tolerance on depths for every shape, 1e-7 m, as for the sphere: the GPU
/// takes a point in a collider's frame from a two-float difference rounded
/// once (1.5e-8 m at 0.3 m, where the surfaces are) and rotates it by an f32
/// quaternion (as much again), then runs each shape's exact method in f32; the
/// rounded box's distance to its core takes 32 golden-section steps instead
/// of 48 (0.618^32 of a 6 cm edge: 1e-8 m). Measured: 2.7e-8 m at most.
const SHAPE_TOL_M: f64 = 1e-7;

#[test]
fn gpu_metrics_per_collider_equal_cpu_metrics_for_every_shape() {
    let scene = every_shape_scene();
    let mut gpu = gpu(&scene, KernelPath::Auto);
    let fabric = gpu.fabric().clone();
    let colliders: Vec<tela::Collider> = gpu.colliders().to_vec();
    let at: Vec<tela::ColliderAt> = colliders.iter().map(|c| c.at()).collect();
    let mut state = gpu.state().expect("state");
    let (mut worst, mut between_points) = (0.0f64, false);
    let mut reached = vec![(false, false); colliders.len()];
    // Wavy sheets at heights through the shapes: into their cores, their
    // rounded edges, above their tops.
    for (k, y0) in [-0.2, -0.13, -0.09, -0.02, 0.05, 0.11, 0.14, 0.17, 0.2].into_iter().enumerate() {
        let pos: Vec<[f64; 3]> = fabric
            .rest_positions
            .iter()
            .map(|p| {
                let wave = 0.03 * (3.0 * p[0] + k as f64).sin() * (2.0 * p[2]).cos();
                [p[0], y0 + wave, p[2]]
            })
            .collect();
        let split = |v: f64| (v as f32 as f64, v - v as f32 as f64);
        state.points = PointState {
            pos_hi: pos.iter().map(|p| p.map(|x| split(x).0)).collect(),
            pos_lo: pos.iter().map(|p| p.map(|x| split(x).1)).collect(),
            vel_hi: vec![[0.0; 3]; pos.len()],
            vel_lo: vec![[0.0; 3]; pos.len()],
            verlet_accel: None,
        };
        gpu.set_state(&state).expect("set state");
        let g = gpu.metrics().expect("gpu metrics");
        let pos = gpu.positions().expect("positions");
        let c = compute(&fabric, scene.solver.gravity_m_s2, &pos, &vec![[0.0; 3]; pos.len()], &at);
        assert_eq!(g.colliders.len(), colliders.len(), "one set of figures per collider");
        for (i, (gc, cc)) in g.colliders.iter().zip(&c.colliders).enumerate() {
            let name = &colliders[i].name;
            let dp = (gc.max_point_depth_m - cc.max_point_depth_m).abs();
            let df = (gc.max_face_depth_m - cc.max_face_depth_m).abs();
            worst = worst.max(dp).max(df);
            assert!(dp < SHAPE_TOL_M, "y0 {y0}, {name}: point depth GPU {gc:?}, CPU {cc:?}");
            assert!(df < SHAPE_TOL_M, "y0 {y0}, {name}: face depth GPU {gc:?}, CPU {cc:?}");
            // Points inside: equal, except points within the tolerance of the surface.
            let band = pos
                .iter()
                .filter(|p| {
                    let l = colliders[i].pose().inverse_apply(tela::DVec3::from_array(**p));
                    colliders[i].shape.sdf(l).abs() < SHAPE_TOL_M
                })
                .count() as u64;
            assert!(
                gc.points_inside.abs_diff(cc.points_inside) <= band,
                "y0 {y0}, {name}: inside GPU {} vs CPU {}",
                gc.points_inside,
                cc.points_inside
            );
            reached[i].0 |= cc.points_inside > 0;
            reached[i].1 |= cc.max_face_depth_m > 0.0;
            between_points |= cc.max_face_depth_m > cc.max_point_depth_m + 1e-4;
        }
        // The worst over the colliders, as the CPU reports it.
        assert!((g.max_point_depth_m - c.max_point_depth_m).abs() < SHAPE_TOL_M);
        assert!((g.max_face_depth_m - c.max_face_depth_m).abs() < SHAPE_TOL_M);
    }
    println!("every shape: largest GPU - CPU depth difference {worst:.3e} m (tolerance {SHAPE_TOL_M:e} m)");
    for (i, (points, faces)) in reached.iter().enumerate() {
        assert!(*points && *faces, "{}: no sheet reached inside it: its depths were not exercised", colliders[i].name);
    }
    assert!(between_points, "no collider poked between points: face depth beyond point depth was not exercised");
}
