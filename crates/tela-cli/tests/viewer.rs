//! `tela view --frames 60 --screenshot` in a real window on a virtual X server,
//! on both solvers: the GPU solver runs on the viewer's device and is drawn
//! from its position buffer. Needs Xvfb (`apt-get install xvfb`) and a Vulkan
//! device (lavapipe: `apt-get install mesa-vulkan-drivers`); without them it fails.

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
            .args(["--pace", "picture"])
            .args(["--no-vsync", "--backend", backend, "--screenshot", shot.to_str().unwrap()])
            .env("DISPLAY", &x.1)
            .env_remove("WAYLAND_DISPLAY")
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{backend}: {err}");
        assert!(err.contains("60 simulation frames"), "{backend}: {err}");
        // "N pictures (M from the GPU solver's buffer)": all of them on the GPU, none on the CPU.
        let counts = err.split_once(" pictures (").and_then(|(a, b)| {
            let drawn: u64 = a.rsplit(' ').next()?.parse().ok()?;
            let from_buffer: u64 = b.split(' ').next()?.parse().ok()?;
            Some((drawn, from_buffer))
        });
        let (drawn, from_buffer) = counts.unwrap_or_else(|| panic!("{backend}: no picture counts in {err}"));
        assert!(drawn >= 60, "{backend}: {drawn} pictures");
        let expected = if backend == "gpu" { drawn } else { 0 };
        assert_eq!(from_buffer, expected, "{backend}: pictures drawn from the GPU solver's buffer");
        let img = image::open(&shot).unwrap().to_rgba8();
        assert_eq!(img.dimensions(), (320, 240));
        // The cloth's front is orange (red well above blue) on a grey ground.
        let orange = img.pixels().filter(|p| p[0] as i32 > p[2] as i32 + 60 && p[0] > 120).count();
        let share = orange as f64 / (320.0 * 240.0);
        assert!(share > 0.05, "{backend}: the cloth covers {:.1}% of the screenshot", 100.0 * share);
    }
}
