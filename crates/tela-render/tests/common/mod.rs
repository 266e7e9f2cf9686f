//! Shared by the image tests: the deterministic states, colour classes and
//! reference comparison.
#![allow(dead_code)]

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::OnceLock;

use image::{Rgba, RgbaImage};
use tela_render::{ClothMesh, ColliderShape, Snapshot};

/// paper-static with the same 2 ms frames as the paper but dt = 1e-4 s and 20
/// substeps (the stable limit is 2.6e-3 s): 20x fewer steps, so frame 150
/// takes about a second on the CPU f64 solver, deterministically.
pub fn quick_paper_static() -> tela::Scene {
    let mut s = tela::Scene::load("paper-static").expect("the paper-static preset loads");
    s.solver.dt_s = 1e-4;
    s.solver.substeps = 20;
    s
}

/// The quick paper-static state at `frame`, simulated once per test binary.
pub fn paper_static_at_150() -> &'static Snapshot {
    static SNAP: OnceLock<Snapshot> = OnceLock::new();
    SNAP.get_or_init(|| {
        let mut solver = tela::Simulation::cpu(&quick_paper_static(), tela::Precision::F64);
        for _ in 0..150 {
            solver.step_frame().expect("paper-static steps");
        }
        Snapshot::from_simulation(&mut solver).expect("positions read back")
    })
}

/// A flat `n x n` cloth at height `y` over x, z in [-0.5, 0.5], its front (+y) up.
pub fn flat_cloth(n: usize, y: f32) -> Snapshot {
    let positions = (0..n * n)
        .map(|p| {
            let (i, j) = ((p % n) as f32, (p / n) as f32);
            [-0.5 + i / (n - 1) as f32, y, -0.5 + j / (n - 1) as f32]
        })
        .collect();
    Snapshot { mesh: ClothMesh::grid(n, n), positions, colliders: Vec::new() }
}

pub fn sphere(center: [f32; 3], radius: f32) -> ColliderShape {
    ColliderShape::Sphere { center, radius }
}

/// The colour classes of the default palette, by hue (lighting and the checker
/// change brightness, not hue).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Class {
    /// Cloth front, orange.
    Front,
    /// Cloth back, blue.
    Back,
    /// Spheres, green.
    Sphere,
    /// Capsules, violet.
    Capsule,
    /// Boxes, rose.
    Box,
    /// Plane colliders' floor, olive.
    Plane,
    /// Ground, background, shadows: grey.
    Other,
}

pub fn classify(p: &Rgba<u8>) -> Class {
    let [r, g, b] = [p[0], p[1], p[2]].map(|c| c as f32 / 255.0);
    let max = r.max(g).max(b);
    let min = r.min(g).min(b);
    let sat = if max > 0.0 { (max - min) / max } else { 0.0 };
    if sat < 0.3 || max < 0.08 {
        return Class::Other;
    }
    let d = max - min;
    let h = if max == r {
        60.0 * ((g - b) / d).rem_euclid(6.0)
    } else if max == g {
        60.0 * ((b - r) / d + 2.0)
    } else {
        60.0 * ((r - g) / d + 4.0)
    };
    match h {
        h if (5.0..50.0).contains(&h) => Class::Front,
        h if (195.0..240.0).contains(&h) => Class::Back,
        h if (110.0..170.0).contains(&h) => Class::Sphere,
        h if (250.0..300.0).contains(&h) => Class::Capsule,
        h if (305.0..350.0).contains(&h) => Class::Box,
        h if (55.0..100.0).contains(&h) => Class::Plane,
        _ => Class::Other,
    }
}

/// Share of the image's pixels in `class`, and their centroid in units of the image size.
pub fn coverage(img: &RgbaImage, class: Class) -> (f64, (f64, f64)) {
    let (mut n, mut sx, mut sy) = (0u64, 0f64, 0f64);
    for (x, y, p) in img.enumerate_pixels() {
        if classify(p) == class {
            n += 1;
            sx += x as f64;
            sy += y as f64;
        }
    }
    let total = (img.width() * img.height()) as f64;
    if n == 0 {
        return (0.0, (f64::NAN, f64::NAN));
    }
    (n as f64 / total, (sx / n as f64 / img.width() as f64, sy / n as f64 / img.height() as f64))
}

pub fn reference_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests").join("reference")
}

/// Compares `actual` with `tests/reference/NAME.png`.
///
/// Passes when the mean absolute channel difference is at most `mean_tol` (of
/// 255) and at most `outlier_share` of the pixels differ by more than 32 in a
/// channel (anti-aliased edges may differ between drivers). With
/// `TELA_UPDATE_REFERENCE=1` the reference is (re)written instead. On failure
/// `NAME-actual.png` and `NAME-difference.png` (differences x4) are written next to it.
pub fn check_reference(name: &str, actual: &RgbaImage, mean_tol: f64, outlier_share: f64) {
    let dir = reference_dir();
    let path = dir.join(format!("{name}.png"));
    if std::env::var("TELA_UPDATE_REFERENCE").as_deref() == Ok("1") {
        std::fs::create_dir_all(&dir).unwrap();
        actual.save(&path).unwrap();
        eprintln!("wrote reference {}", path.display());
        return;
    }
    let expected = image::open(&path)
        .unwrap_or_else(|e| {
            panic!("cannot read reference {}: {e}\n  fix: run the test with TELA_UPDATE_REFERENCE=1 to write it, look at it, and commit it", path.display())
        })
        .to_rgba8();
    let actual_path = dir.join(format!("{name}-actual.png"));
    let diff_path = dir.join(format!("{name}-difference.png"));
    if expected.dimensions() != actual.dimensions() {
        actual.save(&actual_path).unwrap();
        panic!(
            "{name}: picture is {:?}, reference {:?}; wrote {}",
            actual.dimensions(),
            expected.dimensions(),
            actual_path.display()
        );
    }
    let mut diff = RgbaImage::new(actual.width(), actual.height());
    let (mut sum, mut outliers) = (0u64, 0u64);
    for ((a, e), d) in actual.pixels().zip(expected.pixels()).zip(diff.pixels_mut()) {
        let dc = [0, 1, 2].map(|c| (a[c] as i32 - e[c] as i32).unsigned_abs());
        sum += dc.iter().map(|&x| x as u64).sum::<u64>();
        if dc.iter().any(|&x| x > 32) {
            outliers += 1;
        }
        let amp = dc.map(|x| (x * 4).min(255) as u8);
        *d = Rgba([amp[0], amp[1], amp[2], 255]);
    }
    let px = (actual.width() * actual.height()) as f64;
    let mean = sum as f64 / (3.0 * px);
    let share = outliers as f64 / px;
    if mean > mean_tol || share > outlier_share {
        actual.save(&actual_path).unwrap();
        diff.save(&diff_path).unwrap();
        panic!(
            "{name}: differs from its reference: mean channel difference {mean:.3} (allowed {mean_tol}), \
             {:.3}% of pixels off by more than 32 (allowed {:.3}%)\n  wrote {} and {}\n  \
             if the change is intended, rerun with TELA_UPDATE_REFERENCE=1 and commit the new reference",
            100.0 * share,
            100.0 * outlier_share,
            actual_path.display(),
            diff_path.display()
        );
    }
    let _ = std::fs::remove_file(&actual_path);
    let _ = std::fs::remove_file(&diff_path);
}

/// An Xvfb server on a free display, stopped when dropped.
pub struct Xvfb {
    child: Child,
    /// e.g. `:1`.
    pub display: String,
}

impl Xvfb {
    pub fn start() -> Xvfb {
        let mut child = Command::new("Xvfb")
            .args(["-displayfd", "1", "-screen", "0", "800x600x24", "-nolisten", "tcp"])
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start Xvfb ({e})\n  fix: apt-get install xvfb"));
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap()).read_line(&mut line).expect("Xvfb prints its display number");
        let n = line.trim();
        assert!(!n.is_empty(), "Xvfb did not report a display");
        Xvfb { child, display: format!(":{n}") }
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
