//! Physics against physics: analytic solutions and invariants.

use tela::{Integrator, Precision, Scene, Simulation};

/// One spring of stiffness `k` hanging from a pin with a point of mass `m`
/// below it, starting at rest length: it oscillates about the equilibrium
/// `m g / k` lower, as `m x'' = -k x - c x'` (the motion stays on the spring axis).
fn hanging_spring(k: f64, c: f64, m: f64, integrator: Integrator, dt: f64) -> Scene {
    let text = format!(
        r#"
        [cloth]
        nx = 1
        ny = 2
        height_m = 0.5
        mass_kg = {total}
        plane = "xy"
        origin_m = [0.0, 1.0, 0.0]
        pins = [[0, 0]]
        [springs.structural]
        enabled = true
        k_n_per_m = {k}
        c_ns_per_m = {c}
        [springs.shear]
        enabled = false
        [solver]
        integrator = "{integ}"
        dt_s = {dt:e}
        substeps = 1
        "#,
        total = 2.0 * m,
        integ = integrator.name()
    );
    Scene::parse(&text, "hanging-spring", "hanging-spring").unwrap()
}

/// Analytic displacement from equilibrium of the damped oscillator released at `x0` from rest.
fn damped_oscillator(x0: f64, k: f64, c: f64, m: f64, t: f64) -> f64 {
    let w0 = (k / m).sqrt();
    let zeta = c / (2.0 * (k * m).sqrt());
    let wd = w0 * (1.0 - zeta * zeta).sqrt();
    (-zeta * w0 * t).exp() * x0 * ((wd * t).cos() + zeta * w0 / wd * (wd * t).sin())
}

const G: f64 = 9.80665;

/// Position error at time `t_end` of the hanging point against the analytic solution.
fn hanging_error(integrator: Integrator, dt: f64, t_end: f64) -> f64 {
    let (k, c, m) = (400.0, 2.0, 1.0);
    let mut s = Simulation::cpu(&hanging_spring(k, c, m, integrator, dt), Precision::F64);
    let steps = (t_end / dt).round() as u64;
    for _ in 0..steps {
        s.step_frame().unwrap();
    }
    let y = s.positions().unwrap()[1][1];
    // Rest position 0.5 m below the pin, equilibrium m g / k lower still.
    let eq = 0.5 - m * G / k;
    let x0 = m * G / k; // starts above equilibrium
    (y - (eq + damped_oscillator(x0, k, c, m, s.time_s()))).abs()
}

#[test]
fn spring_period_matches_analytic() {
    let (k, m) = (100.0, 1.0);
    let dt = 1e-4;
    let mut s = Simulation::cpu(&hanging_spring(k, 0.0, m, Integrator::Rk4, dt), Precision::F64);
    // Upward crossings of the equilibrium give the period.
    let eq = 0.5 - m * G / k;
    let mut crossings = Vec::new();
    let mut prev = s.positions().unwrap()[1][1] - eq;
    for step in 1..=30_000u64 {
        s.step_frame().unwrap();
        let x = s.positions().unwrap()[1][1] - eq;
        if prev < 0.0 && x >= 0.0 {
            // Linear interpolation inside the step.
            crossings.push((step as f64 - x / (x - prev)) * dt);
        }
        prev = x;
    }
    assert!(crossings.len() >= 4, "{crossings:?}");
    let periods: Vec<f64> = crossings.windows(2).map(|w| w[1] - w[0]).collect();
    let expected = 2.0 * std::f64::consts::PI * (m / k).sqrt();
    for p in periods {
        assert!((p - expected).abs() < 1e-6, "period {p} s, analytic {expected} s");
    }
}

#[test]
fn free_fall_matches_g_t_squared_over_2() {
    // No pins, no collider: the cloth falls as one body and its springs stay at rest.
    let mut scene = Scene::load("paper-static").unwrap();
    scene.cloth.pins.clear();
    scene.sphere = None;
    scene.solver.substeps = 100;
    for precision in [Precision::F64, Precision::F32] {
        let mut s = Simulation::cpu(&scene, precision);
        for _ in 0..100 {
            s.step_frame().unwrap();
        }
        let t = s.time_s();
        let want = 1.0 - 0.5 * G * t * t;
        let tol = if precision == Precision::F64 { 1e-12 } else { 1e-6 };
        for p in s.positions().unwrap() {
            assert!((p[1] - want).abs() < tol, "{precision:?}: y = {}, want {want}", p[1]);
        }
        for v in s.velocities().unwrap() {
            assert!((v[1] + G * t).abs() < tol * 10.0, "{precision:?}: vy = {}", v[1]);
        }
    }
}

fn order(errors: &[f64]) -> f64 {
    let n = errors.len();
    (errors[n - 2] / errors[n - 1]).log2()
}

#[test]
fn rk4_converges_at_fourth_order() {
    let errors: Vec<f64> = [4e-3, 2e-3, 1e-3].iter().map(|&dt| hanging_error(Integrator::Rk4, dt, 1.0)).collect();
    let p = order(&errors);
    assert!((p - 4.0).abs() < 0.2, "RK4 order {p}, errors {errors:?}");
}

#[test]
fn symplectic_euler_converges_at_first_order() {
    let errors: Vec<f64> =
        [4e-4, 2e-4, 1e-4].iter().map(|&dt| hanging_error(Integrator::SymplecticEuler, dt, 1.0)).collect();
    let p = order(&errors);
    assert!((p - 1.0).abs() < 0.2, "symplectic Euler order {p}, errors {errors:?}");
}

#[test]
fn verlet_converges_at_second_order() {
    let errors: Vec<f64> = [4e-4, 2e-4, 1e-4].iter().map(|&dt| hanging_error(Integrator::Verlet, dt, 1.0)).collect();
    let p = order(&errors);
    assert!((p - 2.0).abs() < 0.2, "Verlet order {p}, errors {errors:?}");
}

/// The paper cloth without damping or collider, started stretched so that
/// springs work from the first step.
fn undamped_cloth(integrator: Integrator, pinned: bool) -> Scene {
    let mut s = Scene::load("paper-static").unwrap();
    s.springs.structural.c_ns_per_m = 0.0;
    s.springs.shear.c_ns_per_m = 0.0;
    s.springs.bend.enabled = true;
    s.springs.bend.c_ns_per_m = 0.0;
    s.cloth.rest_length_scale = 0.98;
    if !pinned {
        s.cloth.pins.clear();
    }
    s.sphere = None;
    s.solver.integrator = integrator;
    s.solver.substeps = 100;
    s
}

fn energy(s: &mut Simulation) -> (f64, f64) {
    let m = s.metrics().unwrap();
    (m.kinetic_j + m.potential_j, m.kinetic_j)
}

#[test]
fn energy_is_conserved_without_damping() {
    for (integrator, tol) in [(Integrator::Rk4, 1e-7), (Integrator::Verlet, 1e-4), (Integrator::SymplecticEuler, 1e-3)]
    {
        let mut s = Simulation::cpu(&undamped_cloth(integrator, true), Precision::F64);
        let (e0, _) = energy(&mut s);
        let mut max_kinetic: f64 = 0.0;
        let mut max_drift: f64 = 0.0;
        for _ in 0..40 {
            s.step_frame().unwrap();
            let (e, k) = energy(&mut s);
            max_kinetic = max_kinetic.max(k);
            max_drift = max_drift.max((e - e0).abs());
        }
        assert!(max_kinetic > 1.0, "the cloth moves ({max_kinetic} J)");
        let rel = max_drift / max_kinetic;
        assert!(rel < tol, "{integrator:?}: energy drift {max_drift} J = {rel:e} of the kinetic energy");
    }
}

#[test]
fn damping_dissipates_energy() {
    let mut scene = undamped_cloth(Integrator::Rk4, true);
    scene.springs.structural.c_ns_per_m = 100.0;
    let mut s = Simulation::cpu(&scene, Precision::F64);
    let (mut prev, _) = energy(&mut s);
    for _ in 0..20 {
        s.step_frame().unwrap();
        let (e, _) = energy(&mut s);
        assert!(e <= prev + 1e-9, "energy rose from {prev} to {e} J");
        prev = e;
    }
}

#[test]
fn momentum_changes_only_by_gravity() {
    // Free, stretched cloth: internal forces cancel pairwise, so P(t) = M g t.
    let scene = undamped_cloth(Integrator::Rk4, false);
    let mut s = Simulation::cpu(&scene, Precision::F64);
    let total_mass = scene.cloth.mass_kg;
    let m = s.fabric().point_mass;
    for _ in 0..20 {
        s.step_frame().unwrap();
    }
    let t = s.time_s();
    let v = s.velocities().unwrap();
    let p: [f64; 3] = std::array::from_fn(|d| v.iter().map(|v| m * v[d]).sum());
    let spread = v.iter().map(|v| (v[0].powi(2) + v[2].powi(2)).sqrt()).fold(0.0, f64::max);
    assert!(spread > 1e-2, "internal forces act ({spread} m/s)");
    assert!(p[0].abs() < 1e-9 && p[2].abs() < 1e-9, "horizontal momentum {p:?}");
    assert!(
        (p[1] + total_mass * G * t).abs() < 1e-8 * total_mass * G * t,
        "vertical momentum {} vs {}",
        p[1],
        -total_mass * G * t
    );
}

#[test]
fn pins_never_move() {
    let scene = Scene::load("paper-moving").unwrap();
    for precision in [Precision::F32, Precision::F64] {
        let mut s = Simulation::cpu(&scene, precision);
        let rest = s.fabric().rest_positions.clone();
        let pins = s.fabric().pins.clone();
        for _ in 0..30 {
            s.step_frame().unwrap();
            let p = s.positions().unwrap();
            let v = s.velocities().unwrap();
            for &i in &pins {
                assert_eq!(p[i], rest[i], "{precision:?}: pin {i} moved");
                assert_eq!(v[i], [0.0; 3]);
            }
        }
    }
}
