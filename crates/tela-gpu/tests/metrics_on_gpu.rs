//! The GPU's metrics reduction against `tela::metrics::compute` (f64) on the
//! very same positions and velocities (read back from the GPU).

mod common;

use common::*;
use tela::{compute_metrics as compute, Response};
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
