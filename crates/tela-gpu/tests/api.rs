//! The solver's contract beyond the physics: paths, reports, errors.

mod common;

use common::*;
use tela::{Response, Scene, Simulation, SolverError};
use tela_gpu::{adapter_report, GpuBackend, GpuContext, GpuError, GpuOptions, KernelPath};

#[test]
fn no_adapter_error_says_how_to_get_one() {
    let e = GpuError::NoAdapter { message: "none".into() };
    let text = e.to_string();
    assert!(text.contains("install a GPU driver") && text.contains("apt-get install mesa-vulkan-drivers"), "{text}");
}

#[test]
fn adapter_report_names_the_device_and_serializes() {
    let r = adapter_report().unwrap_or_else(|e| panic!("{e}"));
    assert!(!r.name.is_empty());
    let json = serde_json::to_string(&r).expect("serializes");
    for key in ["name", "backend", "driver", "driver_info", "device_type", "max_storage_buffer_binding_size"] {
        assert!(json.contains(key), "{key} missing from {json}");
    }
}

#[test]
fn auto_path_fuses_small_cloths_on_gpus_only() {
    let small = Scene::load("paper-static").expect("preset");
    // On a CPU device (lavapipe) per-stage measured faster; on a GPU, fused.
    let cpu_device = context().info.device_type == wgpu::DeviceType::Cpu;
    let want = if cpu_device { KernelPath::PerStage } else { KernelPath::FusedSmallCloth };
    assert_eq!(gpu_backend(&small, KernelPath::Auto).kernel_path(), want);
    assert_eq!(gpu_backend(&small, KernelPath::PerStage).kernel_path(), KernelPath::PerStage);
    let mut big = small.clone();
    big.cloth.nx = 80;
    big.cloth.ny = 80;
    assert_eq!(gpu_backend(&big, KernelPath::Auto).kernel_path(), KernelPath::PerStage);
    // Asked for, the fused path takes any size the device allows.
    assert_eq!(gpu_backend(&big, KernelPath::FusedSmallCloth).kernel_path(), KernelPath::FusedSmallCloth);
}

#[test]
fn a_lost_device_is_an_error_not_a_panic() {
    // A device of its own: destroying the shared one would break other tests.
    let ctx = GpuContext::request().unwrap_or_else(|e| panic!("{e}"));
    let scene = contact_scene("paper-static", 2e-4, 5e-5, 4);
    let backend = GpuBackend::with_context(&scene, ctx, GpuOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let device = backend.device().clone();
    let mut solver = Simulation::new(&scene, Box::new(backend));
    solver.step_frame().expect("a frame before the loss");
    device.destroy();
    let step = solver.step_frame().and_then(|_| solver.positions().map(|_| ()));
    assert!(matches!(step, Err(SolverError::DeviceLost { .. })), "got {step:?}");
    assert!(matches!(solver.metrics(), Err(SolverError::DeviceLost { .. })));
}

#[test]
fn position_buffers_hold_the_positions() {
    let scene = Scene::load("paper-static").expect("preset");
    let solver = gpu_backend(&scene, KernelPath::Auto);
    let (hi, lo) = solver.position_buffers();
    let bytes = (scene.points() * 16) as u64;
    assert_eq!((hi.size(), lo.size()), (bytes, bytes));
    assert!(hi.usage().contains(wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::STORAGE));
}

/// A soft 16 x 16 cloth with no collider, 1 cm above y = 0.
fn bare_cloth() -> Scene {
    let text = r#"
        [cloth]
        nx = 16
        ny = 16
        width_m = 0.3
        height_m = 0.3
        mass_kg = 0.1
        origin_m = [-0.15, 0.01, -0.15]
        [springs.structural]
        enabled = true
        k_n_per_m = 300.0
        c_ns_per_m = 0.05
        [springs.shear]
        enabled = true
        k_n_per_m = 100.0
        c_ns_per_m = 0.02
        [solver]
        dt_s = 1e-4
        substeps = 10
        "#;
    Scene::parse(text, "bare", "bare").unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn a_scene_without_colliders_runs_and_reports_none() {
    let scene = bare_cloth();
    let mut gpu = gpu(&scene, KernelPath::Auto);
    run(&mut gpu, 3);
    let m = gpu.metrics().expect("metrics");
    assert!(m.colliders.is_empty() && m.points_inside == 0 && m.max_face_depth_m == 0.0, "{m:?}");
    assert!(m.finite);
    let mut cpu = cpu64(&scene);
    run(&mut cpu, 3);
    let d = max_distance(&gpu.positions().expect("gpu"), &cpu.positions().expect("cpu"));
    assert!(d < 2e-7, "free fall: GPU {d:e} m from CPU f64");
}

#[test]
fn the_backend_takes_more_colliders_than_its_scene_had() {
    // Built for no collider, then stepped with two floors (a backend is told
    // each frame's colliders): the collider buffer must grow, and the result
    // match the CPU given the same frames.
    let scene = bare_cloth();
    let floor = |y: f64, friction: f64| tela::ColliderFrame {
        kind: tela::ShapeKind::Plane,
        shape: tela::Shape::Plane { normal: tela::DVec3::Y },
        contact: tela::ContactModel {
            response: Response::Project,
            offset: 0.0,
            restitution: 0.0,
            friction,
            faces: false,
        },
        start: tela::Pose { translation: [0.0, y, 0.0], ..Default::default() },
        end: tela::Pose { translation: [0.0, y, 0.0], ..Default::default() },
    };
    let frames = [floor(0.0, 0.2), floor(0.008, 0.3)];
    let mut g = gpu_backend(&scene, KernelPath::Auto);
    let mut c = tela::cpu_backend(&scene, tela::Precision::F64);
    for _ in 0..30 {
        tela::Backend::step_frame(&mut g, &frames).expect("gpu frame");
        c.step_frame(&frames).expect("cpu frame");
    }
    let (pg, pc) = (tela::Backend::positions(&mut g).expect("gpu"), c.positions().expect("cpu"));
    assert!(pg.iter().all(|p| p[1] >= 0.008), "a point went through the upper floor");
    let low = pc.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min);
    assert!(low < 0.008 + 1e-6, "the cloth never reached the upper floor (lowest {low})");
    let d = max_distance(&pg, &pc);
    assert!(d < 2e-7, "GPU {d:e} m from CPU f64");
    let at: Vec<tela::ColliderAt> = frames.iter().map(|f| tela::ColliderAt { shape: f.shape, pose: f.end }).collect();
    assert_eq!(tela::Backend::metrics(&mut g, &at).expect("metrics").colliders.len(), 2);
}
