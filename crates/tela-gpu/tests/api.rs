//! The solver's contract beyond the physics: paths, reports, errors.

mod common;

use common::*;
use tela::{Scene, Simulation, SolverError};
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
