//! `tela info`: what a scene is, as JSON.

use serde_json::json;

use tela::estimate_stability as estimate;
use tela::{scene_colliders, Fabric, SpringKind};

use crate::cli::InfoArgs;
use crate::Failure;

pub fn info(args: InfoArgs) -> Result<(), Failure> {
    let scene = args.scene.load()?;
    let fabric = Fabric::from_scene(&scene);
    let integrator = scene.solver.integrator;
    let stab = estimate(&scene, integrator);
    let colliders = scene_colliders(&scene, fabric.structural_rest_m());
    // The first collider's offset, as the paper's one sphere had it.
    let offset = colliders.first().map_or(0.0, |c| c.contact.offset);
    let listed: Vec<serde_json::Value> = colliders
        .iter()
        .map(|c| {
            json!({
                "name": c.name,
                "shape": c.kind.name(),
                "response": c.contact.response.name(),
                "radius_offset_m": c.contact.offset,
                "restitution": c.contact.restitution,
                "friction": c.contact.friction,
                "motion": c.motion(),
            })
        })
        .collect();
    let dt = scene.solver.dt_s;
    let stable = dt <= stab.dt_max_s;
    let out = json!({
        "scene": scene.name,
        "nx": fabric.nx,
        "ny": fabric.ny,
        "particles": fabric.points(),
        "pinned": fabric.pins.len(),
        "springs": {
            "structural": fabric.spring_count(SpringKind::Structural),
            "shear": fabric.spring_count(SpringKind::Shear),
            "bend": fabric.spring_count(SpringKind::Bend),
            "total": fabric.total_springs(),
        },
        "point_mass_kg": fabric.point_mass,
        "spacing_m": [fabric.dx, fabric.dy],
        "radius_offset_m": offset,
        "dt_s": dt,
        "substeps": scene.solver.substeps,
        "frame_time_s": dt * scene.solver.substeps as f64,
        "integrator": integrator.name(),
        "response": colliders.first().map_or(scene.collision.response, |c| c.contact.response).name(),
        "colliders": listed,
        "stable_dt_s": stab.dt_max_s,
        "stability": {
            "stable": stable,
            "limited_by": stab.limited_by,
            "omega_max_rad_s": stab.omega_max_rad_s,
            "damping_rate_per_s": stab.gamma_max_per_s,
            "note": if stable {
                format!("dt = {dt:e} s is within the estimate {:.3e} s", stab.dt_max_s)
            } else {
                format!("dt = {dt:e} s exceeds the estimate {:.3e} s: this scene will blow up; `tela run` refuses it unless --force", stab.dt_max_s)
            },
        },
    });
    crate::print_json(&out)
}
