//! The paper's claims (docs/physics.md §6), checked from metrics. Figures in brackets
//! are those of an independent f64 implementation of the model in docs/physics.md.

use tela::{FrameMetrics, Precision, Response, Scene, Simulation};

fn run(scene: &Scene, frames: u64, precision: Precision) -> Vec<FrameMetrics> {
    let mut s = Simulation::cpu(scene, precision);
    let mut out = Vec::new();
    s.run_frames(frames, |_, m| {
        out.push(m.clone());
        Ok(())
    })
    .unwrap();
    out
}

fn scene(name: &str, response: Response) -> Scene {
    let mut s = Scene::load(name).unwrap();
    s.collision.response = response;
    s
}

fn worst(ms: &[FrameMetrics], f: impl Fn(&FrameMetrics) -> f64) -> f64 {
    ms.iter().map(f).fold(0.0, f64::max)
}

#[test]
fn ray_sphere_keeps_every_point_out_of_the_static_sphere() {
    let ms = run(&scene("paper-static", Response::RaySphere), 800, Precision::F64);
    assert!(ms.iter().all(|m| m.max_point_depth_m == 0.0 && m.points_inside == 0));
    let face = worst(&ms, |m| m.max_face_depth_m);
    // [1.6e-4 m]
    assert!(face > 0.0 && face <= 2.5e-4, "max face depth {face:e} m");
    // The cloth did reach the sphere: faces touched it over many frames.
    assert!(ms.iter().filter(|m| m.max_face_depth_m > 0.0).count() > 100);
}

#[test]
fn radius_offset_keeps_faces_out() {
    let mut s = scene("paper-static", Response::RaySphere);
    s.collision.radius_offset = false;
    let ms = run(&s, 800, Precision::F64);
    let face = worst(&ms, |m| m.max_face_depth_m);
    // [1.06e-3 m without the offset, 1.6e-4 m with it]
    assert!(face > 8e-4, "without the offset faces sink {face:e} m into the sphere");
}

#[test]
fn reflect_holds_a_static_sphere_at_the_papers_dt() {
    let ms = run(&scene("paper-static", Response::Reflect), 800, Precision::F64);
    // [point depth 0, faces 2.1e-4 m]: |v| dt is microns, the offset 0.87 mm.
    assert!(ms.iter().all(|m| m.max_point_depth_m == 0.0), "max point depth {:e}", worst(&ms, |m| m.max_point_depth_m));
    let face = worst(&ms, |m| m.max_face_depth_m);
    assert!(face <= 2.5e-4, "max face depth {face:e} m");
}

#[test]
fn reflect_fails_on_a_static_sphere_once_v_dt_exceeds_the_offset() {
    // 2 ms per frame as in the paper scene, but in 2 steps of 1 ms: a point
    // falling at ~2 m/s moves 2 mm per step, more than the 0.87 mm offset.
    let mut s = scene("paper-static", Response::Reflect);
    s.solver.dt_s = 1e-3;
    s.solver.substeps = 2;
    let ms = run(&s, 400, Precision::F64);
    let depth = worst(&ms, |m| m.max_point_depth_m);
    assert!(depth > 1e-4, "reflect at dt = 1 ms: max point depth {depth:e} m");
    // The same step with ray-sphere still holds.
    s.collision.response = Response::RaySphere;
    let ms = run(&s, 400, Precision::F64);
    assert!(ms.iter().all(|m| m.max_point_depth_m == 0.0));
}

#[test]
fn moving_sphere_ray_sphere_holds_and_reflect_lets_it_through() {
    let ray = run(&scene("paper-moving", Response::RaySphere), 300, Precision::F64);
    assert!(ray.iter().all(|m| m.max_point_depth_m == 0.0 && m.points_inside == 0));
    let face = worst(&ray, |m| m.max_face_depth_m);
    // [faces <= 2.1e-4 m]
    assert!(face <= 2.5e-4, "ray-sphere max face depth {face:e} m");

    let reflect = run(&scene("paper-moving", Response::Reflect), 300, Precision::F64);
    let depth = worst(&reflect, |m| m.max_point_depth_m);
    // The paper's Table 4 finding: [2.0 cm at frame 150, 6.4 cm at frame 200].
    assert!(depth > 1e-2, "reflect max point depth {depth:e} m");
    let at = |f: u64| reflect[f as usize - 1].max_point_depth_m;
    assert!((at(150) - 2.0e-2).abs() < 0.2e-2, "frame 150: {:e}", at(150));
    assert!((at(200) - 6.4e-2).abs() < 0.5e-2, "frame 200: {:e}", at(200));
}

#[test]
fn f32_stays_within_1e4_m_of_f64_after_200_frames() {
    let s = Scene::load("paper-static").unwrap();
    let mut a = Simulation::cpu(&s, Precision::F32);
    let mut b = Simulation::cpu(&s, Precision::F64);
    for _ in 0..200 {
        a.step_frame().unwrap();
        b.step_frame().unwrap();
    }
    let (pa, pb) = (a.positions().unwrap(), b.positions().unwrap());
    let dev = pa
        .iter()
        .zip(&pb)
        .map(|(x, y)| ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2) + (x[2] - y[2]).powi(2)).sqrt())
        .fold(0.0, f64::max);
    println!("max |f32 - f64| after 200 frames (80,000 steps): {dev:.3e} m");
    assert!(dev < 1e-4, "f32 deviates {dev:e} m from f64");
}
