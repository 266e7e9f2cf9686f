//! How far the GPU's two-float state ends from the CPU f64 reference
//! (docs/physics.md §3.1), scene by scene, with the CPU f32 beside it and the
//! sensitivity of the f64 run itself to its contact threshold.
//!
//! `precision_table` (outside CI: the paper scenes take minutes on lavapipe)
//! prints, per configuration, the largest vertex distance from CPU f64 at the
//! last frame for the GPU and the CPU f32, and how far two f64 runs end apart
//! when the collision radius of one is moved by one f32 ulp (the paper's
//! scenes: the threshold `|p - c| < R` of every contact decision). It asserts
//! the targets at frame 200 of the paper scenes: within 1e-4 m of f64, or, where
//! f64 itself ends farther than that from its one-ulp nudged runs, within that
//! sensitivity; and on static reflect no farther than the CPU f32.
//!
//! Run: `cargo test --release -p tela-gpu --test precision -- --ignored --nocapture`
//! (`TELA_PRECISION_CASES=paper-static/reflect,slope` runs some rows only,
//! `TELA_PRECISION_NUDGE=0` leaves out the two nudged f64 runs per row, and
//! with them the sensitivity bound: 1e-4 m is then asserted as it is).

mod common;

use common::*;
use tela::{Response, Scene, Simulation};
use tela_gpu::KernelPath;

/// The paper scenes' target (docs/physics.md §3.1).
const PAPER_TARGET_M: f64 = 1e-4;
const PAPER_FRAMES: u64 = 200;

/// One row of the table.
struct Case {
    name: String,
    scene: Scene,
    frames: u64,
    /// A paper scene: the targets apply, and the threshold is nudged.
    paper: bool,
}

fn paper(preset: &str, response: Response) -> Case {
    let mut scene = Scene::load(preset).expect("preset");
    scene.set_response_all(response);
    Case { name: format!("{preset}/{}", response.name()), scene, frames: PAPER_FRAMES, paper: true }
}

fn cases() -> Vec<Case> {
    let mut all = Vec::new();
    for preset in ["paper-static", "paper-moving"] {
        for r in [Response::RaySphere, Response::Reflect] {
            all.push(paper(preset, r));
        }
    }
    for preset in ["drape-bend", "drape-table", "capsule-arm", "slope", "sphere-field"] {
        let scene = Scene::load(preset).expect("preset");
        let frames = scene.solver.frames as u64;
        all.push(Case { name: preset.to_string(), scene, frames, paper: false });
    }
    let only = std::env::var("TELA_PRECISION_CASES").unwrap_or_default();
    if !only.is_empty() {
        let keep: Vec<&str> = only.split(',').collect();
        all.retain(|c| keep.contains(&c.name.as_str()));
    }
    all
}

/// The paper scene with its collision radius `R = r + o` given explicitly
/// and moved by `ulps` f32 ulps of R.
fn nudged(scene: &Scene, ulps: i32) -> Scene {
    let mut s = scene.clone();
    let probe = Simulation::cpu(scene, tela::Precision::F64);
    let (_, _, big_r) = sphere_of(&probe);
    let r32 = big_r as f32;
    let ulp = (f32::from_bits(r32.to_bits() + 1) - r32) as f64;
    let sphere = s.sphere.as_mut().expect("a paper scene has a sphere");
    sphere.radius_m = big_r + ulps as f64 * ulp;
    s.collision.radius_offset = false;
    s.validate().expect("nudged scene is valid");
    s
}

/// Steps every run frame by frame; at each checkpoint frame, the largest
/// distance of each run after the first from the first.
fn distances(mut runs: Vec<Simulation>, checkpoints: &[u64]) -> Vec<Vec<f64>> {
    let last = *checkpoints.last().expect("a checkpoint");
    let mut out = Vec::new();
    for frame in 1..=last {
        for sim in &mut runs {
            sim.step_frame().unwrap_or_else(|e| panic!("frame {frame}: {e}"));
        }
        if checkpoints.contains(&frame) {
            let x: Vec<_> = runs.iter_mut().map(|r| r.positions().expect("positions")).collect();
            out.push(x[1..].iter().map(|p| max_distance(p, &x[0])).collect());
        }
    }
    out
}

#[test]
#[ignore = "the paper scenes run 80,000 steps each: minutes on lavapipe; run with --ignored"]
fn precision_table() {
    println!("largest vertex distance from CPU f64, in m");
    println!("| configuration | frame | GPU | CPU f32 | f64, R + 1 f32 ulp | f64, R - 1 f32 ulp |");
    println!("|---|---|---|---|---|---|");
    let nudge = std::env::var("TELA_PRECISION_NUDGE").as_deref() != Ok("0");
    let mut failures = Vec::new();
    for case in cases() {
        let t0 = std::time::Instant::now();
        let mut runs = vec![cpu64(&case.scene), gpu(&case.scene, KernelPath::Auto), cpu32(&case.scene)];
        let nudged_runs = case.paper && nudge;
        if nudged_runs {
            runs.push(cpu64(&nudged(&case.scene, 1)));
            runs.push(cpu64(&nudged(&case.scene, -1)));
        }
        // The new scenes also at the paper's 200 frames.
        let checkpoints: Vec<u64> =
            if case.frames > PAPER_FRAMES { vec![PAPER_FRAMES, case.frames] } else { vec![case.frames] };
        let rows = distances(runs, &checkpoints);
        for (frame, d) in checkpoints.iter().zip(&rows) {
            let (d_gpu, d_f32) = (d[0], d[1]);
            let (up, down) =
                if nudged_runs { (format!("{:.2e}", d[2]), format!("{:.2e}", d[3])) } else { ("-".into(), "-".into()) };
            println!("| {} | {frame} | {d_gpu:.2e} | {d_f32:.2e} | {up} | {down} |", case.name);
        }
        println!("({}: {:.0} s)", case.name, t0.elapsed().as_secs_f64());
        let (d_gpu, d_f32) = (rows[0][0], rows[0][1]);
        // Where f64 itself ends farther than 1e-4 m from its own run with the
        // threshold one f32 ulp off, that is the bound (docs/physics.md §3.1).
        let sensitivity = if nudged_runs { rows[0][2].max(rows[0][3]) } else { 0.0 };
        let bound = PAPER_TARGET_M.max(sensitivity);
        if case.paper && (d_gpu.is_nan() || d_gpu >= bound) {
            failures.push(format!(
                "{}: GPU {d_gpu:.3e} m from f64 (target {PAPER_TARGET_M:e} m, f64's one-ulp sensitivity {sensitivity:.3e} m)",
                case.name
            ));
        }
        if case.name == "paper-static/reflect" && (d_gpu.is_nan() || d_gpu > d_f32) {
            failures
                .push(format!("{}: GPU {d_gpu:.3e} m from f64, farther than the CPU f32's {d_f32:.3e} m", case.name));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
