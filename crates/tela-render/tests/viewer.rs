//! The viewer in a real window on a virtual X server: `--frames 60 --screenshot`.
//! Needs Xvfb (`apt-get install xvfb`) and an adapter (lavapipe:
//! `apt-get install mesa-vulkan-drivers`); without them the test fails, saying so.

mod common;

use common::*;
use tela::BackendKind;
use tela_render::{Pace, ViewOptions};

#[test]
fn viewer_runs_60_frames_under_xvfb_and_its_screenshot_shows_the_cloth() {
    let x = Xvfb::start();
    // Only this test runs in this binary: the environment is ours.
    std::env::set_var("DISPLAY", &x.display);
    std::env::remove_var("WAYLAND_DISPLAY");
    let shot = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("viewer-60.png");
    let _ = std::fs::remove_file(&shot);
    let scene = quick_paper_static();
    let factory: tela_render::SolverFactory = Box::new(move |b, _| match b {
        BackendKind::Cpu => Ok(tela::Simulation::cpu(&scene, tela::Precision::F64)),
        BackendKind::Gpu => Err("no GPU solver in this test".into()),
    });
    let mut opts = ViewOptions::new(factory);
    opts.title = "paper-static (test)".into();
    opts.size = (320, 240);
    opts.vsync = false;
    // One frame per picture: the same pictures however fast this machine draws.
    opts.pace = Pace::EveryPicture;
    opts.frames = Some(60);
    opts.screenshot = Some(shot.clone());
    let report = tela_render::run_viewer(opts).unwrap_or_else(|e| panic!("{e}"));
    eprintln!("{report:?}");
    assert_eq!(report.sim_frames, 60);
    assert!(report.frames_drawn >= 60);
    assert_eq!(report.pictures_from_gpu_buffer, 0, "a CPU solver's positions are read, not drawn from a GPU buffer");
    assert_eq!(report.screenshot.as_deref(), Some(shot.as_path()));
    assert!(
        report.screenshot_from_window,
        "lavapipe's X11 surface can be copied from: the screenshot should be the window's own picture"
    );
    let img = image::open(&shot).expect("the screenshot is a PNG").to_rgba8();
    assert_eq!(img.dimensions(), (320, 240));
    let (front, (cx, cy)) = coverage(&img, Class::Front);
    let (sphere, _) = coverage(&img, Class::Sphere);
    assert!(front > 0.05, "the cloth covers {:.1}% of the screenshot", 100.0 * front);
    assert!((cx - 0.5).abs() < 0.2 && (cy - 0.5).abs() < 0.25, "cloth centred at {cx:.2}, {cy:.2}");
    assert!(sphere > 0.002, "the sphere shows on {:.2}% of the screenshot", 100.0 * sphere);
}
