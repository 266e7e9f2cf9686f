//! Every SIMD level the CPU runs gives the same bits as SSE2 (the baseline),
//! in f32 and f64, on a scene with contact, bend springs and many bands, and
//! with the face pass (whose per vertex sweep runs at the level too).

use tela::{cpu_backend_with, CpuOptions, Precision, Scene, SimdLevel, Simulation, State};

/// `near`: how close to the collider some point must end, in m.
fn run(scene: &Scene, precision: Precision, simd: SimdLevel, near: f64) -> State {
    let options = CpuOptions { simd, parallel_points: 512, ..CpuOptions::default() };
    let mut sim = Simulation::new(scene, cpu_backend_with(scene, precision, options));
    assert!(sim.info().device.contains(simd.name()), "run.json names the level: {}", sim.info().device);
    for _ in 0..16 {
        sim.step_frame().expect("frame");
    }
    let m = sim.metrics().expect("metrics");
    let pos = sim.positions().expect("positions");
    let c = &sim.colliders()[0];
    let near =
        pos.iter().any(|p| c.shape.sdf(c.pose().inverse_apply(tela::DVec3::from_array(*p))) - c.contact.offset < near);
    assert!(m.finite && near, "{}: no contact in the run", scene.name);
    sim.state().expect("state")
}

#[test]
fn every_level_gives_the_baselines_bits() {
    let levels: Vec<SimdLevel> = SimdLevel::ALL.into_iter().filter(|l| l.available()).collect();
    println!("levels on this CPU: {levels:?} (best {})", SimdLevel::best());
    let mut paper = Scene::load("paper-moving").expect("preset");
    paper.solver.dt_s = 5e-5;
    paper.solver.substeps = 40;
    paper.cloth.origin_m[1] = 0.8012;
    let mut drape = Scene::load("drape-bend").expect("preset");
    drape.cloth.origin_m[1] = 0.7515;
    let mut faces = paper.clone();
    (faces.name, faces.collision.faces, faces.collision.radius_offset) = ("paper-moving, faces".into(), true, false);
    // Starting on the sphere's top: the face pass holds the points up to a
    // cell's sagitta (0.4 mm) off the surface.
    faces.cloth.origin_m[1] = 0.8;
    let mut points = faces.clone();
    points.collision.faces = false;
    let moved = run(&faces, Precision::F32, levels[0], 1e-3) != run(&points, Precision::F32, levels[0], 1e-3);
    assert!(moved, "the face pass moved no point");
    for (scene, near) in [(paper, 1e-4), (drape, 1e-4), (faces, 1e-3)] {
        for precision in [Precision::F32, Precision::F64] {
            let base = run(&scene, precision, levels[0], near);
            for &l in &levels[1..] {
                let s = run(&scene, precision, l, near);
                assert!(s == base, "{}: {} differs from {} in {}", scene.name, l, levels[0], precision.name());
            }
        }
    }
}

#[test]
fn an_unavailable_level_is_refused_by_name() {
    if let Some(missing) = SimdLevel::ALL.into_iter().find(|l| !l.available()) {
        let e = SimdLevel::choose(Some(missing)).expect_err("not on this CPU");
        assert!(e.contains(missing.name()) && e.contains("fix"), "{e}");
    }
    assert_eq!(SimdLevel::choose(None), Ok(SimdLevel::best()));
}
