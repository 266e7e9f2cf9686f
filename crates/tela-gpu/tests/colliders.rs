//! Colliders against physics: Coulomb friction on a slope against the
//! analytic law, restitution against the rebound height, and `project`
//! keeping every point outside every shape, static and moving, with depths
//! computed here in f64 from the positions (not from the solver's metrics).
//!
//! Each test body runs on every backend of [`backends`].

// The normal equations index rows and columns together.
#![allow(clippy::needless_range_loop)]
mod common;

use tela::{Motion, Precision, Response, Scene, Simulation};
use tela_gpu::KernelPath;

/// Builds a simulation of a scene on one backend.
type Make = fn(&Scene) -> Simulation;

/// The backends every body runs on.
fn backends() -> Vec<(&'static str, Make)> {
    vec![
        ("cpu f64", |s| Simulation::cpu(s, Precision::F64)),
        ("cpu f32", |s| Simulation::cpu(s, Precision::F32)),
        ("gpu", |s| common::gpu(s, KernelPath::Auto)),
    ]
}

const G: f64 = 9.80665;

/// The `slope` preset at angle `theta_deg` and friction `mu`.
fn slope(theta_deg: f64, mu: f64) -> Scene {
    let mut s = Scene::load("slope").expect("preset");
    let t = theta_deg.to_radians();
    s.solver.gravity_m_s2 = [G * t.sin(), -G * t.cos(), 0.0];
    s.colliders[0].friction = mu;
    s.validate().expect("valid");
    s
}

fn centroid_x(sim: &mut Simulation) -> f64 {
    let p = sim.positions().expect("positions");
    p.iter().map(|q| q[0]).sum::<f64>() / p.len() as f64
}

/// Centroid x over `frames` frames after `settle` frames, as (t, x) pairs.
fn slide(scene: &Scene, make: Make, settle: u64, frames: u64) -> Vec<(f64, f64)> {
    let mut sim = make(scene);
    for _ in 0..settle {
        sim.step_frame().expect("frame");
    }
    let mut out = Vec::new();
    for _ in 0..=frames {
        out.push((sim.time_s(), centroid_x(&mut sim)));
        sim.step_frame().expect("frame");
    }
    out
}

/// Least-squares `x = c0 + c1 t + c2 t^2`; returns the acceleration `2 c2`.
fn fitted_acceleration(samples: &[(f64, f64)]) -> f64 {
    let t0 = samples[0].0;
    let mut m = [[0.0f64; 3]; 3];
    let mut r = [0.0f64; 3];
    for &(t, x) in samples {
        let b = [1.0, t - t0, (t - t0).powi(2)];
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] += b[i] * b[j];
            }
            r[i] += b[i] * x;
        }
    }
    // Gaussian elimination on the 3 x 3 normal equations.
    for k in 0..3 {
        for i in k + 1..3 {
            let f = m[i][k] / m[k][k];
            for j in k..3 {
                m[i][j] -= f * m[k][j];
            }
            r[i] -= f * r[k];
        }
    }
    let mut c = [0.0; 3];
    for i in (0..3).rev() {
        c[i] = (r[i] - (i + 1..3).map(|j| m[i][j] * c[j]).sum::<f64>()) / m[i][i];
    }
    2.0 * c[2]
}

#[test]
fn friction_follows_coulombs_law_on_a_slope() {
    for (name, make) in backends() {
        // Sliding: mu < tan(theta), a = g (sin - mu cos).
        for (theta, mu) in [(20.0f64, 0.0), (20.0, 0.2), (30.0, 0.3), (35.0, 0.5)] {
            let s = slope(theta, mu);
            let samples = slide(&s, make, 20, 200);
            let a = fitted_acceleration(&samples);
            let t = theta.to_radians();
            let want = G * (t.sin() - mu * t.cos());
            println!(
                "{name}: theta {theta} mu {mu}: a = {a:.5} m/s^2, law {want:.5} ({:+.3}%)",
                100.0 * (a / want - 1.0)
            );
            assert!((a / want - 1.0).abs() < 0.05, "{name}: theta {theta}, mu {mu}: a = {a}, law says {want}");
        }
        // Holding: mu >= tan(theta): after settling, under 1 mm in 1 s.
        for (theta, mu) in [(20.0f64, 0.4), (30.0, 0.6), (20.0, 20f64.to_radians().tan())] {
            let s = slope(theta, mu);
            let frames = (1.0 / (s.solver.dt_s * s.substeps() as f64)).round() as u64;
            let samples = slide(&s, make, 20, frames);
            let moved = (samples.last().unwrap().1 - samples[0].1).abs();
            println!("{name}: theta {theta} mu {mu:.4}: moved {moved:.3e} m in 1 s");
            assert!(moved < 1e-3, "{name}: theta {theta}, mu {mu}: the cloth crept {moved} m in 1 s");
        }
    }
}

/// A two-point cloth (one spring) dropped flat from `h` onto a floor with
/// restitution `e`. A step of 0.1 ms (stable many times over for one soft
/// spring) moves the contact by at most g dt^2 = 1e-7 m and changes the
/// impact speed by g dt / v = 3e-4 relative, far inside the 2% the test asks.
fn drop_scene(h: f64, e: f64) -> Scene {
    let text = format!(
        r#"
        [cloth]
        nx = 2
        ny = 1
        width_m = 0.1
        height_m = 0.1
        mass_kg = 0.01
        origin_m = [0.0, {h}, 0.0]
        [springs.shear]
        enabled = false
        [springs.structural]
        enabled = true
        k_n_per_m = 10.0
        c_ns_per_m = 0.0
        [solver]
        dt_s = 1e-4
        substeps = 10
        [[collider]]
        shape = "plane"
        point_m = [0.0, 0.0, 0.0]
        normal = [0.0, 1.0, 0.0]
        restitution = {e}
        "#
    );
    Scene::parse(&text, "drop", "drop").expect("valid")
}

#[test]
fn restitution_rebounds_to_e_squared_of_the_drop_height() {
    for (name, make) in backends() {
        for (h, e) in [(0.5f64, 0.5f64), (0.2, 0.8), (0.3, 0.0)] {
            let mut sim = make(&drop_scene(h, e));
            // Falling until the first contact turns the velocity; then the top of the rebound.
            let (mut landed_at, mut top, mut rising) = (None, 0.0f64, false);
            while sim.time_s() < 3.0 {
                sim.step_frame().expect("frame");
                let p = sim.positions().expect("positions");
                let vy = sim.velocities().expect("velocities")[0][1];
                assert!(p.iter().all(|q| q[1] >= 0.0), "{name}: a point went below the floor");
                match landed_at {
                    None if vy >= 0.0 => landed_at = Some(sim.time_s()),
                    None => {}
                    Some(t) => {
                        top = top.max(p[0][1]);
                        rising |= vy > 0.0;
                        if (rising && vy <= 0.0) || sim.time_s() > t + 1.0 {
                            break;
                        }
                    }
                }
            }
            assert!(landed_at.is_some(), "{name}: h {h}: never reached the floor");
            let want = e * e * h;
            println!("{name}: h {h}, e {e}: rebound {top:.6} m, e^2 h = {want:.6} m");
            if e == 0.0 {
                assert!(top < 1e-4, "{name}: e = 0 bounced to {top} m");
            } else {
                assert!((top / want - 1.0).abs() < 0.02, "{name}: h {h}, e {e}: rebound {top}, want {want}");
            }
        }
    }
}

/// The signed distance of `p` to each test shape's true surface, written here
/// independently of the library.
fn signed_distance(c: &tela::Collider, p: [f64; 3]) -> f64 {
    let q = c.pose().inverse_apply(tela::DVec3::from_array(p));
    match c.shape {
        tela::Shape::Sphere { radius } => q.length() - radius,
        tela::Shape::Capsule { a, b, radius } => {
            let ab = b - a;
            let t = ((q - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
            (q - (a + ab * t)).length() - radius
        }
        tela::Shape::Plane { normal } => normal.dot(q),
        tela::Shape::Box { half, rounding } => {
            let h = half - tela::DVec3::splat(rounding);
            let d = q.abs() - h;
            d.max(tela::DVec3::ZERO).length() + d.x.max(d.y).max(d.z).min(0.0) - rounding
        }
    }
}

/// A 16 x 16 cloth dropped onto one collider of each kind, still or moving.
fn shape_scene(collider: &str, moving: bool, response: &str) -> Scene {
    let motion = if moving {
        // Up into the cloth and turning, 0.5 m/s and 60 deg/s.
        r#"motion = { kind = "keyframes", times_s = [0.0, 0.4], positions_m = [[0.0, 0.0, 0.0], [0.0, 0.2, 0.05]]"#
    } else {
        ""
    };
    let rot = if moving && (collider.contains("capsule") || collider.contains("box")) {
        r#", rotations_deg = [[0.0, 0.0, 0.0], [10.0, 24.0, 5.0]] }"#
    } else if moving {
        " }"
    } else {
        ""
    };
    let text = format!(
        r#"
        [cloth]
        nx = 16
        ny = 16
        width_m = 0.6
        height_m = 0.6
        mass_kg = 0.2
        origin_m = [-0.3, 0.47, -0.3]
        [springs.structural]
        k_n_per_m = 300.0
        c_ns_per_m = 0.05
        enabled = true
        [springs.shear]
        k_n_per_m = 100.0
        c_ns_per_m = 0.02
        enabled = true
        [solver]
        dt_s = 2e-4
        substeps = 10
        [[collider]]
        {collider}
        response = "{response}"
        friction = 0.3
        {motion}{rot}
        "#
    );
    Scene::parse(&text, "shape", "shape").unwrap_or_else(|e| panic!("{e}"))
}

const SHAPES: [(&str, &str); 5] = [
    (
        "sphere",
        r#"shape = "sphere"
        center_m = [0.0, 0.3, 0.0]
        radius_m = 0.15"#,
    ),
    (
        "capsule",
        r#"shape = "capsule"
        a_m = [-0.2, 0.35, 0.0]
        b_m = [0.2, 0.4, 0.05]
        radius_m = 0.04"#,
    ),
    (
        "plane",
        r#"shape = "plane"
        point_m = [0.0, 0.35, 0.0]
        normal = [0.1, 1.0, 0.05]"#,
    ),
    (
        "box",
        r#"shape = "box"
        center_m = [0.0, 0.3, 0.0]
        half_extents_m = [0.15, 0.08, 0.1]
        rotation_deg = [0.0, 30.0, 10.0]"#,
    ),
    (
        "rounded box",
        r#"shape = "box"
        center_m = [0.0, 0.3, 0.0]
        half_extents_m = [0.15, 0.08, 0.1]
        rounding_m = 0.03"#,
    ),
];

/// Deepest point inside the collider over `frames` frames, from positions.
fn deepest_inside(scene: &Scene, make: Make, frames: u64) -> (f64, u64) {
    let mut sim = make(scene);
    let (mut deepest, mut touching) = (0.0f64, 0u64);
    for _ in 0..frames {
        sim.step_frame().expect("frame");
        let c = sim.colliders()[0].clone();
        for p in sim.positions().expect("positions") {
            let d = signed_distance(&c, p);
            deepest = deepest.max(-d);
            touching += u64::from(d < c.contact.offset + 2e-3);
        }
    }
    (deepest, touching)
}

#[test]
fn project_keeps_every_point_outside_every_shape() {
    for (name, make) in backends() {
        for (label, collider) in SHAPES {
            for moving in [false, true] {
                let scene = shape_scene(collider, moving, "project");
                let (deepest, touching) = deepest_inside(&scene, make, 100);
                println!("{name}: {label} moving {moving}: deepest {deepest:e} m, {touching} point-frames within 2 mm of the collision surface");
                assert!(touching > 0, "{name}: {label}: the cloth never reached the collider");
                assert_eq!(deepest, 0.0, "{name}: {label} (moving: {moving}): a point reached {deepest:e} m inside");
            }
        }
    }
}

#[test]
fn reflect_against_a_fast_collider_lets_points_in() {
    // The check above can fail: method 1 keeps positions, so a box rising at
    // 2.5 m/s into the cloth overtakes points.
    for (name, make) in backends() {
        let mut scene = shape_scene(SHAPES[3].1, true, "reflect");
        if let Motion::Keyframes { times_s, .. } = &mut scene.colliders[0].motion {
            times_s[1] = 0.08;
        }
        let (deepest, _) = deepest_inside(&scene, make, 60);
        println!("{name}: reflect against a fast box: deepest {deepest:e} m");
        assert!(deepest > 1e-4, "{name}: reflect kept every point out ({deepest:e} m): the check would prove nothing");
        let mut scene = shape_scene(SHAPES[3].1, true, "project");
        if let Motion::Keyframes { times_s, .. } = &mut scene.colliders[0].motion {
            times_s[1] = 0.08;
        }
        let (deepest, _) = deepest_inside(&scene, make, 60);
        assert_eq!(deepest, 0.0, "{name}: project against the same fast box let a point {deepest:e} m in");
    }
}

#[test]
fn old_scene_format_means_one_sphere_collider() {
    let s = Scene::load("paper-static").expect("preset");
    let all = s.resolved_colliders();
    assert_eq!(all.len(), 1);
    assert_eq!(all[0].1.response, Response::RaySphere);
    let sim = Simulation::cpu(&s, Precision::F64);
    let c = &sim.colliders()[0];
    assert_eq!(c.pose().translation, [0.0, 0.5, 0.0]);
    let o = tela::radius_offset(0.3, 1.0 / 31.0);
    assert_eq!(c.contact.offset, o);
}

#[test]
fn bad_collider_values_name_the_key_and_the_fix() {
    let base = "[[collider]]\n";
    for (body, key) in [
        ("shape = \"plane\"\npoint_m = [0.0, 0.0, 0.0]\nnormal = [0.0, 0.0, 0.0]\n", "collider[0].normal"),
        ("shape = \"capsule\"\na_m = [0.0, 0.0, 0.0]\nb_m = [0.0, 0.0, 0.0]\n", "collider[0].radius_m"),
        ("shape = \"box\"\ncenter_m = [0.0, 0.0, 0.0]\nhalf_extents_m = [0.1, -0.1, 0.1]\n", "collider[0].half_extents_m"),
        (
            "shape = \"sphere\"\ncenter_m = [0.0, 0.0, 0.0]\nradius_m = 0.1\nmotion = { kind = \"keyframes\", times_s = [0.0, 1.0, 1.0], positions_m = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]] }\n",
            "collider[0].motion.times_s[2]",
        ),
        ("shape = \"sphere\"\ncenter_m = [0.0, 0.0, 0.0]\nradius_m = 0.1\nfriction = -0.1\n", "collider[0].friction"),
        ("shape = \"sphere\"\ncenter_m = [0.0, 0.0, 0.0]\nradius_m = 0.1\nrestitution = 1.5\n", "collider[0].restitution"),
        ("shape = \"plane\"\npoint_m = [0.0, 0.0, 0.0]\nnormal = [0.0, 1.0, 0.0]\nresponse = \"ray-sphere\"\n", "collider[0].response"),
        ("shape = \"plane\"\npoint_m = [0.0, 0.0, 0.0]\nnormal = [0.0, 1.0, 0.0]\nradius_m = 1.0\n", "collider[0].radius_m"),
    ] {
        let e = Scene::parse(&format!("{base}{body}"), "bad.toml", "bad").expect_err(key);
        let msg = e.to_string();
        assert!(msg.contains(key) && msg.contains("fix"), "{key}: {msg}");
    }
}
