//! XPBD's constants (docs/physics.md §10), shared by the CPU kernel, the GPU
//! kernel and the stability estimate, so that every backend projects with the
//! same numbers.
//!
//! Each substep projects every distance constraint once, all of them from the
//! same positions (Jacobi: race-free and order-free, the same on every
//! backend). A point shared by `n` constraints receives `n` corrections at
//! once; summed as they are, they overshoot. *Mass splitting* gives each
//! constraint the point with its inverse mass times `s >= 1` in the
//! denominator. `s` is the least value that the Gershgorin bound proves stable
//! (docs/physics.md §10): `s = max(1, n / a - 1 / (2 k h^2 w))`, `a` =
//! [`POSITION_TARGET`], and the same for the damping pass with `c h` for
//! `k h^2` and [`DAMPING_TARGET`].

use serde::Serialize;

use crate::fabric::Fabric;
use crate::scene::Scene;

/// Largest `h^2 lambda_eff` the position pass may reach in any mode: the
/// substep map (drift, project, velocity from positions) is stable up to 4/3;
/// this keeps 10% from it.
pub const POSITION_TARGET: f64 = 1.2;
/// Largest `h lambda_eff` of the damping pass (`v <- (1 - d) v` per mode,
/// stable up to 2 with the position pass); 10% from it.
pub const DAMPING_TARGET: f64 = 1.8;

/// XPBD's constants for one scene.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct XpbdConstants {
    /// The substep `h` in s.
    pub substep_s: f64,
    /// Constraints a point can share at most: two per spring family.
    pub constraints_per_point: u32,
    /// Mass splitting `s_x` of the position pass (>= 1).
    pub position_split: f64,
    /// Mass splitting `s_d` of the damping pass (>= 1).
    pub damping_split: f64,
    /// A spring's stiffness after one projection per substep, as a fraction of
    /// `k`: `1 / (1 + k h^2 2 s_x w)` (two free points; the stiffest family).
    pub stiffness_ratio: f64,
    /// The same for the damping `c`: `1 / (1 + c h 2 s_d w)`.
    pub damping_ratio: f64,
}

/// The constants of `scene` (its `step_s()` is the substep).
pub fn xpbd_constants(scene: &Scene) -> XpbdConstants {
    constants_for(&Fabric::from_scene(scene), scene.step_s())
}

/// The constants of `fabric` at substep `h`.
pub fn constants_for(fabric: &Fabric, h: f64) -> XpbdConstants {
    let n = 2 * fabric.families.len() as u32;
    let w = 1.0 / fabric.point_mass;
    let k = fabric.families.iter().map(|f| f.k).fold(0.0, f64::max);
    let c = fabric.families.iter().map(|f| f.c).fold(0.0, f64::max);
    let split = |coef: f64, target: f64| {
        if coef > 0.0 {
            (n as f64 / target - 1.0 / (2.0 * coef * w)).max(1.0)
        } else {
            1.0
        }
    };
    let (kh2, ch) = (k * h * h, c * h);
    let (sx, sd) = (split(kh2, POSITION_TARGET), split(ch, DAMPING_TARGET));
    XpbdConstants {
        substep_s: h,
        constraints_per_point: n,
        position_split: sx,
        damping_split: sd,
        stiffness_ratio: 1.0 / (1.0 + kh2 * 2.0 * sx * w),
        damping_ratio: 1.0 / (1.0 + ch * 2.0 * sd * w),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Integrator;

    #[test]
    fn splitting_is_one_where_not_needed_and_bounds_every_mode_where_it_is() {
        let mut s = Scene::load("paper-static").unwrap();
        s.solver.integrator = Integrator::Xpbd;
        let c = xpbd_constants(&s);
        assert_eq!(c.constraints_per_point, 8);
        assert_eq!(c.position_split, 1.0, "{c:?}");
        // Denser grids need splitting; then the bound 2 n w k'' h^2 meets the target exactly.
        for n in [64, 128, 256] {
            s.cloth.nx = n;
            s.cloth.ny = n;
            let f = Fabric::from_scene(&s);
            let c = constants_for(&f, s.step_s());
            let w = 1.0 / f.point_mass;
            let h = c.substep_s;
            let bound = 2.0 * 8.0 * w * 35000.0 * h * h * c.stiffness_ratio;
            if c.position_split > 1.0 {
                assert!((bound - POSITION_TARGET).abs() < 1e-9, "{n}: {bound}");
            } else {
                assert!(bound <= POSITION_TARGET, "{n}: {bound}");
            }
            let damp = 2.0 * 8.0 * w * 100.0 * h * c.damping_ratio;
            assert!(damp <= DAMPING_TARGET + 1e-9, "{n}: {damp}");
        }
    }
}
