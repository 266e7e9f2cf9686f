//! The viewer on the GPU solver, in a real window on a virtual X server: the
//! solver runs on the viewer's device and every picture draws the cloth
//! straight from the solver's position buffer, nothing read back. Its own test
//! binary: one viewer per process (winit), and it sets DISPLAY. Needs Xvfb and
//! an adapter (lavapipe), like tests/viewer.rs.

mod common;

use common::*;
use tela::BackendKind;
use tela_gpu::{GpuBackend, GpuContext, GpuOptions};
use tela_render::{Pace, ViewOptions};

#[test]
fn viewer_draws_a_gpu_simulation_from_its_position_buffer() {
    let x = Xvfb::start();
    // Only this test runs in this binary: the environment is ours.
    std::env::set_var("DISPLAY", &x.display);
    std::env::remove_var("WAYLAND_DISPLAY");
    let shot = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("viewer-gpu.png");
    let _ = std::fs::remove_file(&shot);
    let scene = quick_paper_static();
    let factory: tela_render::SolverFactory = Box::new(move |kind, device: &GpuContext| match kind {
        BackendKind::Gpu => GpuBackend::with_context(&scene, device.clone(), GpuOptions::default())
            .map(|b| tela::Simulation::new(&scene, Box::new(b)))
            .map_err(|e| e.to_string()),
        BackendKind::Cpu => Err("only the GPU solver in this test".into()),
    });
    let mut opts = ViewOptions::new(factory);
    opts.backend = BackendKind::Gpu;
    opts.size = (320, 240);
    opts.vsync = false;
    // One frame per picture: the same pictures however fast this machine draws.
    opts.pace = Pace::EveryPicture;
    opts.frames = Some(20);
    opts.screenshot = Some(shot.clone());
    let report = tela_render::run_viewer(opts).unwrap_or_else(|e| panic!("{e}"));
    eprintln!("{report:?}");
    assert_eq!(report.sim_frames, 20);
    assert!(report.frames_drawn >= 20);
    assert_eq!(
        report.pictures_from_gpu_buffer, report.frames_drawn,
        "every picture of a GPU solver on the viewer's device is drawn from its buffer"
    );
    let img = image::open(&shot).expect("the screenshot is a PNG").to_rgba8();
    let (front, (cx, cy)) = coverage(&img, Class::Front);
    let (sphere, _) = coverage(&img, Class::Sphere);
    assert!(front > 0.05, "the cloth covers {:.1}% of the screenshot", 100.0 * front);
    assert!((cx - 0.5).abs() < 0.2 && (cy - 0.5).abs() < 0.25, "cloth centred at {cx:.2}, {cy:.2}");
    assert!(sphere > 0.002, "the sphere shows on {:.2}% of the screenshot", 100.0 * sphere);
}
