//! `tela info`: what a scene is, as JSON.

use serde_json::json;

use tela::collide::radius_offset;
use tela::stability::estimate;
use tela::{Fabric, SpringKind};

use crate::cli::InfoArgs;
use crate::Failure;

pub fn info(args: InfoArgs) -> Result<(), Failure> {
    let scene = args.scene.load()?;
    let fabric = Fabric::from_scene(&scene);
    let integrator = scene.solver.integrator;
    let stab = estimate(&scene, integrator);
    let offset = match (&scene.sphere, scene.collision.radius_offset) {
        (Some(s), true) => radius_offset(s.radius_m, fabric.structural_rest_m()),
        _ => 0.0,
    };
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
        "response": scene.collision.response.name(),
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
