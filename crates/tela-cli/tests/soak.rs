//! Long runs: paper-moving (the paper's lerping sphere) with both responses,
//! through `tela run`, checked frame by frame:
//!
//! - the state stays finite (every metrics.csv figure, and the run completes);
//! - the total energy `E = kinetic + potential` (gravitational + elastic)
//!   stays within bounds, both from the physics:
//!   - above: `E <= E0 + M (2 v_max)^2 / 2`. The cloth starts at rest with
//!     `E0 = M g y0`; springs and damping only lose energy, so the one source
//!     is the moving sphere, whose top speed is the lerp's first step per
//!     frame, `v_max = factor |target - centre| / frame time` (1.5 m/s). A
//!     point bounced off it leaves at most `2 v_max` faster, and the whole
//!     cloth at that speed holds `M (2 v_max)^2 / 2` (2304 J; E0 = 5021 J).
//!     An integration that gains energy, however slowly, crosses it.
//!   - below: kinetic and elastic energy are >= 0, and no point can hang lower
//!     than its shortest spring path to a pin (structural and shear springs)
//!     stretched by the largest strain seen, so `E >= sum m g (y_pin - L_p (1 + strain))`.
//! - ray-sphere keeps every point out of the sphere: point depth 0 in every frame;
//! - memory is flat: the peak RSS (VmHWM) at the end is within 5 % + 4 MiB of
//!   the peak a tenth of the way from the solver's construction to the end.
//!
//! CI runs 100,000 steps on the CPU and 10,000 on the GPU backend (lavapipe
//! here) per response; scripts/soak.sh sets TELA_SOAK_CPU_STEPS=10000000 and
//! TELA_SOAK_GPU_STEPS=1000000, and TELA_SOAK_DIR for the figures as JSON.

mod common;

use common::*;
use std::time::{Duration, Instant};
use tela::{Motion, Scene};

fn steps(var: &str, default: u64) -> u64 {
    std::env::var(var).ok().map_or(default, |v| v.parse::<f64>().expect("a step count, e.g. 1e7") as u64)
}

/// VmRSS and VmHWM of a process in KiB.
fn memory(pid: u32) -> Option<(u64, u64)> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let field = |name: &str| -> Option<u64> {
        status.lines().find(|l| l.starts_with(name))?.split_whitespace().nth(1)?.parse().ok()
    };
    Some((field("VmRSS:")?, field("VmHWM:")?))
}

/// The energy bounds of the module docs for `scene`, given the largest strain.
fn energy_bounds(scene: &Scene, max_strain: f64) -> (f64, f64, f64) {
    let c = &scene.cloth;
    let (nx, ny) = (c.nx as usize, c.ny as usize);
    let g = -scene.solver.gravity_m_s2[1];
    let m = c.mass_kg / (nx * ny) as f64;
    assert!(c.origin_m[1] == 1.0 && scene.solver.gravity_m_s2[0] == 0.0 && scene.solver.gravity_m_s2[2] == 0.0);
    let e0 = c.mass_kg * g * c.origin_m[1];
    let sphere = scene.sphere.as_ref().expect("paper-moving's sphere");
    let Motion::Lerp { target_m, factor, .. } = sphere.motion else { panic!("paper-moving's sphere lerps") };
    let d = (0..3).map(|k| (target_m[k] - sphere.center_m[k]).powi(2)).sum::<f64>().sqrt();
    let v_max = factor * d / (scene.solver.dt_s * scene.solver.substeps as f64);
    let upper = e0 + 0.5 * c.mass_kg * (2.0 * v_max).powi(2);
    let (dx, dy) = (c.width_m / (nx - 1) as f64, c.height_m / (ny - 1) as f64);
    let pins = scene.resolved_pins();
    let mut lower = 0.0;
    for j in 0..ny {
        for i in 0..nx {
            let path = pins
                .iter()
                .map(|&(pi, pj)| {
                    let (a, b) = (i.abs_diff(pi) as f64, j.abs_diff(pj) as f64);
                    let diag = a.min(b);
                    diag * dx.hypot(dy) + (a - diag) * dx + (b - diag) * dy
                })
                .fold(f64::INFINITY, f64::min);
            lower += m * g * (c.origin_m[1] - path * (1.0 + max_strain));
        }
    }
    (e0, lower, upper)
}

/// Runs paper-moving for `steps` steps and checks it; returns its figures.
fn soak(backend: &str, response: &str, steps: u64) -> serde_json::Value {
    let scene = Scene::load("paper-moving").unwrap();
    let frames = (steps / scene.solver.substeps as u64).max(1);
    let dir = temp_dir(&format!("soak-{backend}-{response}"));
    let frames_arg = frames.to_string();
    let args = ["run", "paper-moving", "--backend", backend, "--method", response, "--frames", &frames_arg];
    let started = Instant::now();
    let mut child = spawn(&[&args[..], &["--out", s(&dir)]].concat());
    let interval = Duration::from_millis(if steps > 1_000_000 { 1000 } else { 100 });
    // (time, VmRSS, VmHWM); and when metrics.csv appeared, once the solver was built.
    let mut samples: Vec<(f64, u64, u64)> = Vec::new();
    let mut built_s = None;
    while child.try_wait().unwrap().is_none() {
        if let Some((rss, hwm)) = memory(child.id()) {
            let t = started.elapsed().as_secs_f64();
            samples.push((t, rss, hwm));
            if built_s.is_none() && dir.join("metrics.csv").exists() {
                built_s = Some(t);
            }
        }
        std::thread::sleep(interval);
    }
    let wall_s = started.elapsed().as_secs_f64();
    let o = child.wait_with_output().unwrap();
    let what = format!("{backend} {response} {steps} steps");
    assert!(o.status.success(), "{what}: {}", stderr(&o));
    let rec = run_json(&dir);
    assert_eq!(rec["outcome"], "completed", "{what}");

    let csv = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    let (mut e_min, mut e_max, mut depth, mut strain, mut rows) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64, 0.0f64, 0);
    // NaN in max_face_depth_swept_m means "not computed" (f32 and the GPU without face contact); every
    // other figure must be finite.
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let swept = header.iter().position(|h| *h == "max_face_depth_swept_m");
    for line in csv.lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let finite = v.iter().enumerate().all(|(k, x)| x.is_finite() || (Some(k) == swept && x.is_nan()));
        assert!(finite, "{what}: a figure is not finite: {line}");
        let e = v[5] + v[6];
        e_min = e_min.min(e);
        e_max = e_max.max(e);
        depth = depth.max(v[2]);
        strain = strain.max(v[7]);
        rows += 1;
    }
    assert_eq!(rows, frames, "{what}: one row per frame");
    let (e0, lower, upper) = energy_bounds(&scene, strain);
    assert!(
        lower <= e_min && e_max <= upper,
        "{what}: energy {e_min:.1}..{e_max:.1} J outside [{lower:.1}, {upper:.1}]"
    );
    if response == "ray-sphere" {
        assert_eq!(depth, 0.0, "{what}: ray-sphere let a point into the sphere");
    }
    // "Start": a tenth of the way from the solver's construction (a GPU
    // device's set-up allocates) to the end.
    let (_, rss_end, hwm_end) = *samples.last().expect("memory samples");
    let built_s = built_s.unwrap_or(0.0);
    let start_s = built_s + 0.1 * (wall_s - built_s);
    let &(_, rss_start, hwm_start) =
        samples.iter().rev().find(|s| s.0 <= start_s).or(samples.first()).expect("memory samples");
    assert!(
        hwm_end as f64 <= hwm_start as f64 * 1.05 + 4096.0,
        "{what}: peak RSS grew from {hwm_start} KiB to {hwm_end} KiB"
    );
    let figures = serde_json::json!({
        "backend": backend,
        "response": response,
        "steps": frames * scene.solver.substeps as u64,
        "frames": frames,
        "wall_s": wall_s,
        "steps_per_s": rec["timings"]["steps_per_s"],
        "finite": true,
        "energy_j": { "initial": e0, "min": e_min, "max": e_max, "bound_low": lower, "bound_high": upper },
        "max_strain": strain,
        "max_point_depth_m": depth,
        "rss_kib": { "start": rss_start, "end": rss_end },
        "peak_rss_kib": { "start": hwm_start, "end": hwm_end },
        "memory_samples": samples.len(),
        "memory_start_s": start_s,
        "state_digest": rec["state_digest"],
    });
    println!("{}", serde_json::to_string(&figures).unwrap());
    let _ = std::fs::remove_dir_all(&dir);
    figures
}

fn soak_backend(backend: &str, steps: u64) {
    let figures: Vec<_> = ["ray-sphere", "reflect"].into_iter().map(|r| soak(backend, r, steps)).collect();
    if let Some(dir) = std::env::var_os("TELA_SOAK_DIR") {
        let path = std::path::Path::new(&dir).join(format!("soak-{backend}.json"));
        std::fs::write(&path, serde_json::to_string_pretty(&figures).unwrap()).unwrap();
    }
}

#[test]
fn paper_moving_soaks_on_the_cpu() {
    soak_backend("cpu", steps("TELA_SOAK_CPU_STEPS", 100_000));
}

#[test]
fn paper_moving_soaks_on_the_gpu() {
    soak_backend("gpu", steps("TELA_SOAK_GPU_STEPS", 10_000));
}
