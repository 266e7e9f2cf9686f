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
    let dt = scene.step_s();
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
        "substeps": scene.substeps(),
        "frame_time_s": scene.frame_s(),
        "integrator": integrator.name(),
        "response": colliders.first().map_or(scene.collision.response, |c| c.contact.response).name(),
        "colliders": listed,
        "stable_dt_s": stab.dt_max_s,
        "stability": {
            "stable": stable,
            "limited_by": stab.limited_by,
            "omega_max_rad_s": stab.omega_max_rad_s,
            "damping_rate_per_s": stab.gamma_max_per_s,
            "note": if stab.limited_by == "none" {
                stab.reason()
            } else if stable {
                format!("dt = {dt:e} s is within the estimate {:.3e} s", stab.dt_max_s)
            } else {
                format!("dt = {dt:e} s exceeds the estimate {:.3e} s: this scene will blow up; `tela run` refuses it unless --force", stab.dt_max_s)
            },
        },
    });
    let mut out = out;
    if integrator == tela::Integrator::Xpbd {
        let k = tela::xpbd_constants(&scene);
        out["xpbd"] = json!({
            "substep_s": k.substep_s,
            "constraints_per_point": k.constraints_per_point,
            "position_split": k.position_split,
            "damping_split": k.damping_split,
            "stiffness_ratio": k.stiffness_ratio,
            "damping_ratio": k.damping_ratio,
            "note": format!(
                "one Jacobi iteration a substep: springs act with {:.1}% of k and {:.1}% of c (docs/physics.md §10); more substeps bring both to 100%",
                100.0 * k.stiffness_ratio,
                100.0 * k.damping_ratio
            ),
        });
    }
    crate::print_json(&out)
}
