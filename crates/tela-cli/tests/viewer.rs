//! `tela view --frames 60 --screenshot` in a real window on a virtual X server,
//! on both solvers. Needs Xvfb (`apt-get install xvfb`) and a Vulkan device
//! (lavapipe: `apt-get install mesa-vulkan-drivers`); without them it fails.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};

struct Xvfb(Child, String);

impl Xvfb {
    fn start() -> Xvfb {
        let mut child = Command::new("Xvfb")
            .args(["-displayfd", "1", "-screen", "0", "800x600x24", "-nolisten", "tcp"])
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start Xvfb ({e})\n  fix: apt-get install xvfb"));
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap()).read_line(&mut line).unwrap();
        assert!(!line.trim().is_empty(), "Xvfb did not report a display");
        let display = format!(":{}", line.trim());
        Xvfb(child, display)
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[test]
fn viewer_screenshot_shows_the_cloth_on_both_backends() {
    let x = Xvfb::start();
    let dir = std::env::temp_dir().join(format!("tela-view-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for backend in ["cpu", "gpu"] {
        let shot = dir.join(format!("{backend}.png"));
        let o = Command::new(env!("CARGO_BIN_EXE_tela"))
            .args(["view", "paper-static", "--substeps", "20", "--dt", "1e-4", "--frames", "60", "--size", "320x240"])
            .args(["--no-vsync", "--backend", backend, "--screenshot", shot.to_str().unwrap()])
            .env("DISPLAY", &x.1)
            .env_remove("WAYLAND_DISPLAY")
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{backend}: {err}");
        assert!(err.contains("60 simulation frames"), "{backend}: {err}");
        let img = image::open(&shot).unwrap().to_rgba8();
        assert_eq!(img.dimensions(), (320, 240));
        // The cloth's front is orange (red well above blue) on a grey ground.
        let orange = img.pixels().filter(|p| p[0] as i32 > p[2] as i32 + 60 && p[0] > 120).count();
        let share = orange as f64 / (320.0 * 240.0);
        assert!(share > 0.05, "{backend}: the cloth covers {:.1}% of the screenshot", 100.0 * share);
    }
}
