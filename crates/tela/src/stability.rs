//! Largest stable time step, accounting for stiffness and damping.
//!
//! 1. Linearise the cloth at rest: stiffness `K = sum k u u^T` and axis damping
//!    `C = sum c u u^T` over springs, both divided by the point mass.
//! 2. Find their largest eigenvalues `kappa = lambda_max(M^-1 K)` and
//!    `gamma = lambda_max(M^-1 C)` by power iteration on a patch of up to
//!    32 x 32 points with the scene's spacing and point mass (the extreme modes
//!    of a regular grid are short-wave and converge with patch size at once).
//! 3. Take the worst mode `x'' = -kappa x - gamma x'` (exact when every spring
//!    type has the same `c/k`, as in the paper) and bisect for the largest `dt`
//!    at which one step of the integrator has spectral radius <= 1.
//!
//! With the paper's total mass split over `N x N` points, `c/m` grows as `N^2`
//! and the overdamped mode's real eigenvalue `~ -gamma` sets the limit: RK4 at
//! dt = 5e-6 becomes unstable near 600 x 600.
//!
//! XPBD (docs/physics.md §10) runs the same worst mode through one substep of
//! its own (drift, position projection with `kappa` softened by the mass
//! splitting, damping pass with `gamma` softened the same way). The splitting
//! grows with `h` just enough to keep the substep stable, so no substep is
//! too long: the estimate is infinite and `limited_by` is `"none"`; what a
//! long substep costs is stiffness (`XpbdConstants::stiffness_ratio`).

use serde::Serialize;

use crate::fabric::Fabric;
use crate::scene::{Integrator, Scene};

/// The largest stable time step of a scene and what limits it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StabilityEstimate {
    /// Largest stable time step in s.
    pub dt_max_s: f64,
    /// Highest angular frequency `sqrt(kappa)` in rad/s.
    pub omega_max_rad_s: f64,
    /// Largest damping rate `gamma` in 1/s.
    pub gamma_max_per_s: f64,
    /// `"damping"` when the worst mode is overdamped, else `"stiffness"`;
    /// `"none"` when every step is stable (XPBD).
    pub limited_by: &'static str,
}

impl StabilityEstimate {
    /// What limits the step, in words.
    pub fn reason(&self) -> String {
        if self.limited_by == "none" {
            return format!(
                "stable at every substep: the mass splitting bounds every mode (omega_max = {:.3e} rad/s, \
                 damping rate c/m = {:.3e} 1/s); a longer substep softens the springs instead",
                self.omega_max_rad_s, self.gamma_max_per_s
            );
        }
        format!(
            "limited by {}: omega_max = {:.3e} rad/s, damping rate c/m = {:.3e} 1/s",
            self.limited_by, self.omega_max_rad_s, self.gamma_max_per_s
        )
    }
}

const PATCH: i64 = 32;
const ITERATIONS: usize = 400;

/// The stable-step estimate of `scene` with `integrator` (see the module docs).
pub fn estimate(scene: &Scene, integrator: Integrator) -> StabilityEstimate {
    let (kappa, gamma) = extreme_rates(scene);
    if integrator == Integrator::Xpbd {
        let fabric = Fabric::from_scene(scene);
        let dt_max_s = xpbd_largest_stable_dt(&fabric, kappa, gamma);
        return StabilityEstimate {
            dt_max_s,
            omega_max_rad_s: kappa.sqrt(),
            gamma_max_per_s: gamma,
            limited_by: if dt_max_s.is_finite() { "stiffness" } else { "none" },
        };
    }
    let dt_max_s = largest_stable_dt(integrator, kappa, gamma);
    StabilityEstimate {
        dt_max_s,
        omega_max_rad_s: kappa.sqrt(),
        gamma_max_per_s: gamma,
        limited_by: if gamma * gamma / 4.0 > kappa { "damping" } else { "stiffness" },
    }
}

/// `(lambda_max(M^-1 K), lambda_max(M^-1 C))` on a representative patch.
fn extreme_rates(scene: &Scene) -> (f64, f64) {
    let mut patch = scene.clone();
    let c = &mut patch.cloth;
    let (nx, ny) = (c.nx.min(PATCH), c.ny.min(PATCH));
    if c.nx > 1 {
        c.width_m *= (nx - 1) as f64 / (c.nx - 1) as f64;
    }
    if c.ny > 1 {
        c.height_m *= (ny - 1) as f64 / (c.ny - 1) as f64;
    }
    c.mass_kg *= (nx * ny) as f64 / (c.nx * c.ny) as f64;
    c.nx = nx;
    c.ny = ny;
    c.pins.clear();
    let fabric = Fabric::from_scene(&patch);
    let stiff = largest_eigenvalue(&fabric, |f| f.k);
    let damp = largest_eigenvalue(&fabric, |f| f.c);
    (stiff, damp)
}

fn largest_eigenvalue(fabric: &Fabric, coef: impl Fn(&crate::fabric::Family) -> f64) -> f64 {
    let n = fabric.points();
    let springs: Vec<(usize, usize, [f64; 3], f64)> = fabric
        .springs()
        .map(|(a, b, fi)| {
            let (pa, pb) = (fabric.rest_positions[a], fabric.rest_positions[b]);
            let d = [pa[0] - pb[0], pa[1] - pb[1], pa[2] - pb[2]];
            let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            (a, b, [d[0] / l, d[1] / l, d[2] / l], coef(&fabric.families[fi]))
        })
        .collect();
    // A deterministic start with every short-wave component present.
    let mut x: Vec<[f64; 3]> = (0..n)
        .map(|p| {
            let h = (p as f64 * 0.618_034).fract();
            [1.0 + h, 0.7 - h, 0.3 + 0.5 * h]
        })
        .collect();
    let mut y = vec![[0.0; 3]; n];
    let mut lambda = 0.0;
    for _ in 0..ITERATIONS {
        y.iter_mut().for_each(|v| *v = [0.0; 3]);
        for &(a, b, u, k) in &springs {
            let s = k * ((x[a][0] - x[b][0]) * u[0] + (x[a][1] - x[b][1]) * u[1] + (x[a][2] - x[b][2]) * u[2]);
            for d in 0..3 {
                y[a][d] += s * u[d];
                y[b][d] -= s * u[d];
            }
        }
        let inv_m = 1.0 / fabric.point_mass;
        let (mut xy, mut yy) = (0.0, 0.0);
        for (xv, yv) in x.iter().zip(&mut y) {
            for d in 0..3 {
                yv[d] *= inv_m;
                xy += xv[d] * yv[d];
                yy += yv[d] * yv[d];
            }
        }
        let xx: f64 = x.iter().flat_map(|v| v.iter()).map(|a| a * a).sum();
        lambda = xy / xx;
        let norm = yy.sqrt();
        if norm == 0.0 {
            return 0.0;
        }
        x.iter_mut().zip(&y).for_each(|(xv, yv)| *xv = yv.map(|a| a / norm));
    }
    lambda
}

/// One step of `integrator` on `x'' = -kappa x - gamma x'`.
fn scalar_step(integrator: Integrator, x: f64, v: f64, h: f64, kappa: f64, gamma: f64) -> (f64, f64) {
    let acc = |x: f64, v: f64| -kappa * x - gamma * v;
    match integrator {
        Integrator::Rk4 => {
            let (k1x, k1v) = (v, acc(x, v));
            let (k2x, k2v) = (v + 0.5 * h * k1v, acc(x + 0.5 * h * k1x, v + 0.5 * h * k1v));
            let (k3x, k3v) = (v + 0.5 * h * k2v, acc(x + 0.5 * h * k2x, v + 0.5 * h * k2v));
            let (k4x, k4v) = (v + h * k3v, acc(x + h * k3x, v + h * k3v));
            (x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x), v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v))
        }
        Integrator::SymplecticEuler => {
            let v1 = v + h * acc(x, v);
            (x + h * v1, v1)
        }
        Integrator::Verlet => {
            let vh = v + 0.5 * h * acc(x, v);
            let x1 = x + h * vh;
            let a0 = acc(x, v);
            (x1, vh + 0.5 * h * acc(x1, vh + 0.5 * h * a0))
        }
        // Without splitting (the mode's kappa and gamma as given); see `xpbd_step`.
        Integrator::Xpbd => xpbd_step(x, v, h, kappa, gamma),
    }
}

/// One XPBD substep on the mode `x'' = -kappa x - gamma x'` whose rates are
/// already softened by the splitting: drift, project, velocity from the
/// positions, then the damping pass.
fn xpbd_step(x: f64, v: f64, h: f64, kappa: f64, gamma: f64) -> (f64, f64) {
    let predicted = x + h * v;
    let x1 = predicted - h * h * kappa * predicted;
    let v1 = (x1 - x) / h;
    (x1, v1 * (1.0 - h * gamma))
}

/// The largest stable XPBD substep of `fabric`'s worst mode (infinite when
/// every substep up to 1000 s is stable).
fn xpbd_largest_stable_dt(fabric: &Fabric, kappa: f64, gamma: f64) -> f64 {
    let stable = |h: f64| {
        let c = crate::xpbd::constants_for(fabric, h);
        let (k, g) = (kappa * c.stiffness_ratio, gamma * c.damping_ratio);
        spectral_radius(Integrator::Xpbd, h, k, g) <= 1.0 + 1e-9
    };
    let rate = kappa.sqrt().max(gamma).max(1e-9);
    let mut h = 1e-3 / rate;
    while stable(h) {
        h *= 1.05;
        if h > 1e3 {
            return f64::INFINITY;
        }
    }
    h / 1.05
}

/// Spectral radius of the step's 2 x 2 amplification matrix.
fn spectral_radius(integrator: Integrator, h: f64, kappa: f64, gamma: f64) -> f64 {
    let (a, c) = scalar_step(integrator, 1.0, 0.0, h, kappa, gamma);
    let (b, d) = scalar_step(integrator, 0.0, 1.0, h, kappa, gamma);
    let (tr, det) = (a + d, a * d - b * c);
    let disc = tr * tr / 4.0 - det;
    if disc < 0.0 {
        det.abs().sqrt()
    } else {
        (tr / 2.0).abs() + disc.sqrt()
    }
}

pub fn largest_stable_dt(integrator: Integrator, kappa: f64, gamma: f64) -> f64 {
    let stable = |h: f64| spectral_radius(integrator, h, kappa, gamma) <= 1.0 + 1e-9;
    // Start where |h lambda| ~ 1e-3: stable for every integrator, and clear of rounding.
    let rate = kappa.sqrt().max(gamma).max(1e-9);
    let mut lo = 1e-3 / rate;
    let mut hi = lo;
    while stable(hi) {
        lo = hi;
        hi *= 1.05;
        if hi > 1e3 {
            return hi;
        }
    }
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if stable(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn undamped_limits_match_textbook_values() {
        // RK4 on the imaginary axis: |h omega| <= 2 sqrt 2; symplectic Euler and Verlet: h omega <= 2.
        let w: f64 = 1000.0;
        let rk4 = largest_stable_dt(Integrator::Rk4, w * w, 0.0) * w;
        assert!((rk4 - 2.0 * 2f64.sqrt()).abs() < 1e-3, "{rk4}");
        let se = largest_stable_dt(Integrator::SymplecticEuler, w * w, 0.0) * w;
        assert!((se - 2.0).abs() < 1e-3, "{se}");
        let vv = largest_stable_dt(Integrator::Verlet, w * w, 0.0) * w;
        assert!((vv - 2.0).abs() < 1e-3, "{vv}");
        // Pure damping, RK4 on the negative real axis: h gamma <= 2.785.
        let g = 1e5;
        let r = largest_stable_dt(Integrator::Rk4, 0.0, g) * g;
        assert!((r - 2.7853).abs() < 1e-3, "{r}");
        // XPBD's substep without splitting: stable up to h^2 kappa = 4/3 (docs/physics.md §10).
        let x = largest_stable_dt(Integrator::Xpbd, w * w, 0.0) * w;
        assert!((x - (4.0f64 / 3.0).sqrt()).abs() < 1e-3, "{x}");
    }

    #[test]
    fn xpbd_is_stable_at_every_substep_on_every_grid() {
        for n in [8, 32, 128, 512] {
            let mut s = Scene::load("paper-static").unwrap();
            s.cloth.nx = n;
            s.cloth.ny = n;
            s.springs.bend.enabled = true;
            let e = estimate(&s, Integrator::Xpbd);
            assert!(e.dt_max_s.is_infinite() && e.limited_by == "none", "{n}: {e:?}");
        }
    }

    #[test]
    fn paper_grid_turns_unstable_near_600_at_5us() {
        let at = |n: i64| {
            let mut s = Scene::load("paper-static").unwrap();
            s.cloth.nx = n;
            s.cloth.ny = n;
            estimate(&s, Integrator::Rk4)
        };
        let paper = at(32);
        assert!(paper.dt_max_s > 1e-4, "{paper:?}");
        assert!(at(560).dt_max_s > 5e-6, "{:?}", at(560));
        let e640 = at(640);
        assert!(e640.dt_max_s < 5e-6, "{e640:?}");
        assert_eq!(e640.limited_by, "damping");
    }
}
