//! The page's asynchronous reads (`tela_gpu::Readback`, through
//! [`SharedGpu`]) give the same bits as the blocking `tela::Backend` reads,
//! here natively (lavapipe), on the test scene the browser test runs
//! (tests/scenes/paper-moving-contact.toml, where the cloth meets the sphere).
//! No adapter is a failure, never a skip.

use tela::{Scene, Simulation};
use tela_gpu::{GpuBackend, GpuContext, GpuOptions, KernelPath};
use tela_web::SharedGpu;

fn contact_scene() -> Scene {
    let text = include_str!("scenes/paper-moving-contact.toml");
    Scene::parse(text, "paper-moving-contact.toml", "paper-moving-contact").expect("the test scene is valid")
}

fn shared_sim(scene: &Scene) -> (Simulation, SharedGpu) {
    let ctx = GpuContext::request().unwrap_or_else(|e| panic!("the test needs a GPU adapter (lavapipe in CI):\n{e}"));
    let backend = GpuBackend::with_context(scene, ctx, GpuOptions { path: KernelPath::PerStage })
        .unwrap_or_else(|e| panic!("GpuBackend::with_context: {e}"));
    let gpu = SharedGpu::new(backend);
    (Simulation::new(scene, Box::new(gpu.clone())), gpu)
}

#[test]
fn readbacks_give_the_blocking_reads_bits_after_contact() {
    let scene = contact_scene();
    let (mut sim, gpu) = shared_sim(&scene);
    for _ in 0..scene.solver.frames {
        sim.step_frame().expect("step");
    }
    let at: Vec<_> = sim.colliders().iter().map(|c| c.at()).collect();
    let blocking = sim.metrics().expect("metrics");
    let readback = gpu.lock().metrics_readback(&at).expect("submit metrics");
    let mut asynchronous = pollster::block_on(readback.read()).expect("read metrics");
    (asynchronous.frame, asynchronous.time_s) = (sim.frame(), sim.time_s());
    // Compared as printed: NaN (a figure not computed) is not == itself; every other value prints exactly.
    assert_eq!(format!("{asynchronous:?}"), format!("{blocking:?}"));
    assert!(blocking.points_inside == 0 && blocking.finite, "ray-sphere keeps every point outside: {blocking:?}");

    let positions = sim.positions().expect("positions");
    let readback = gpu.lock().positions_readback().expect("submit positions");
    assert_eq!(pollster::block_on(readback.read()).expect("read positions"), positions);
    // The cloth reached the sphere: some point within 1 mm of its collision surface.
    let c = &sim.colliders()[0];
    let gap = positions
        .iter()
        .map(|p| c.shape.sdf(c.pose().inverse_apply(tela::DVec3::from_array(*p))) - c.contact.offset)
        .fold(f64::INFINITY, f64::min);
    assert!(gap < 1e-3, "the closest point is {gap:.3e} m from the collision surface: no contact");
}

#[test]
fn an_unread_readback_leaves_the_backend_readable() {
    let scene = contact_scene();
    let (mut sim, gpu) = shared_sim(&scene);
    sim.step_frame().expect("step");
    drop(gpu.lock().positions_readback().expect("submit positions"));
    let positions = sim.positions().expect("the blocking read still maps the buffer");
    let readback = gpu.lock().positions_readback().expect("submit positions");
    assert_eq!(pollster::block_on(readback.read()).expect("read positions"), positions);
}
