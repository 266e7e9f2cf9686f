//! `tela bench`: paper-static at several resolutions (same size, total mass,
//! k, c, dt, integrator, response), or any scene with `--scene`, timed after a
//! warm-up. Each run is one frame of as many steps as fill `--seconds`; the
//! median of `--runs` is reported with the spread (min and max).
//!
//! Under XPBD a run is one frame of that many substeps of the scene's own
//! substep (`xpbd_frame_s / xpbd_substeps`). Every result gives the simulated
//! seconds per wall second (`sim_s_per_wall_s`: 1 is real time).
//!
//! With `--scene`, a scene with colliders is also timed without them in the
//! same run, and the difference is reported as the cost of one collider for
//! one point in one step (`--after-frames` first simulates into contact).
//!
//! With `--faces-cost`, the scene (or each size) is timed with face-aware
//! contact off and on for every collider, a run of each in turn, and the step
//! time with faces over that without is reported per round: on a shared
//! machine whose speed drifts, the two runs of a round see about the same
//! load, so their ratio holds where steps/s of separate runs do not.
//!
//! On the CPU it names the CPU model and the SIMD level (`--simd` forces a
//! lower one), and gives the spring kernel's flop rate as a fraction of the
//! level's measured FMA bound (crate::peak) on the solver's threads.

use serde::Serialize;
use std::time::Instant;

use tela::estimate_stability as estimate;
use tela::{Fabric, Scene, Simulation};

use crate::cli::BenchArgs;
use crate::peak::fma_bound;
use crate::run::{cpu_figures, solver};
use crate::{io_failure, Failure};

#[derive(Serialize)]
pub struct BenchResult {
    pub nx: usize,
    pub ny: usize,
    pub backend: String,
    pub threads: usize,
    pub precision: String,
    pub integrator: String,
    pub response: String,
    pub dt_s: f64,
    /// Why dt differs from the scene's, if it does.
    pub dt_note: Option<String>,
    pub steps_per_run: u64,
    pub runs: usize,
    pub steps_per_s: f64,
    pub steps_per_s_min: f64,
    pub steps_per_s_max: f64,
    /// Simulated seconds per wall second (median): `steps_per_s * dt_s`.
    pub sim_s_per_wall_s: f64,
    pub particle_steps_per_s: f64,
    pub spring_evals_per_s: f64,
    /// The scene's name.
    pub scene: String,
    /// Colliders in the scene.
    pub colliders: usize,
    /// Whether a collider has face-aware contact on.
    pub faces: bool,
    /// Frames simulated before timing.
    pub after_frames: u64,
    /// The CPU model (CPU backend only).
    pub cpu: Option<String>,
    /// The SIMD level of the CPU sweeps.
    pub simd: Option<tela::SimdLevel>,
    /// The spring kernel's flop rate (`spring_evals_per_s` x [`FLOP_PER_SPRING`])
    /// over the level's measured FMA bound on `threads` threads.
    pub fma_bound_fraction: Option<f64>,
}

/// Flops of one spring evaluation: the force (eq. 1 with damping: 36, a square
/// root and a division counted as one each) and its two ends' gather (6).
pub const FLOP_PER_SPRING: f64 = 42.0;

/// A level's FMA bound, measured once per thread count.
#[derive(Serialize, Clone, Copy)]
pub struct FmaBound {
    pub simd: tela::SimdLevel,
    pub threads: usize,
    pub flop_per_s: f64,
}

/// paper-static at `n x n`, at a stable dt: returns the scene and a note if dt changed.
pub fn bench_scene(n: usize, args: &BenchArgs) -> Result<(Scene, Option<String>), Failure> {
    let mut scene = Scene::load("paper-static")?;
    scene.cloth.nx = n as i64;
    scene.cloth.ny = n as i64;
    scene.set_response_all(args.method.unwrap_or(tela::Response::RaySphere));
    scene.solver.integrator = args.integrator;
    let scene = Scene::parse(&scene.to_toml(), &format!("paper-static at {n} x {n}"), "paper-static")?;
    let est = estimate(&scene, args.integrator);
    if scene.solver.dt_s <= est.dt_max_s {
        return Ok((scene, None));
    }
    // 80 % of the estimate, rounded down to two significant digits.
    let target = 0.8 * est.dt_max_s;
    let scale = 10f64.powf(target.log10().floor() - 1.0);
    let dt = (target / scale).floor() * scale;
    let note = format!(
        "dt {:e} s is above the stable estimate {:.3e} s at {n} x {n}; using dt = {dt:.2e} s",
        scene.solver.dt_s, est.dt_max_s
    );
    let mut s = scene;
    s.solver.dt_s = dt;
    Ok((s, Some(note)))
}

pub fn bench(args: BenchArgs) -> Result<(), Failure> {
    if args.runs == 0 || args.seconds.is_nan() || args.seconds <= 0.0 {
        return Err(Failure::Input("--runs and --seconds must be positive, e.g. --runs 7 --seconds 0.3".into()));
    }
    if let Some(&n) = args.sizes.iter().find(|&&n| n < 2) {
        return Err(Failure::Input(format!(
            "--sizes: {n} is too small; give resolutions of 2 or more, e.g. --sizes 32,64,128"
        )));
    }
    let mut results = Vec::new();
    let mut bounds: Vec<FmaBound> = Vec::new();
    let mut faces = Vec::new();
    println!(
        "{:>14} {:>8} {:>7} {:>13} {:>20} {:>10} {:>17} {:>9}",
        "scene", "backend", "threads", "steps/s", "(min..max)", "sim s/s", "particle-steps/s", "springs/s"
    );
    let make = |s: &Scene| solver(s, args.backend.into(), args.precision, args.threads, args.simd);
    let mut add = |label: String, mut r: BenchResult| {
        if let Some(simd) = r.simd {
            let bound = match bounds.iter().find(|b| b.simd == simd && b.threads == r.threads) {
                Some(b) => Some(*b),
                None => fma_bound(simd, r.threads, std::time::Duration::from_millis(200)).map(|flop_per_s| {
                    let b = FmaBound { simd, threads: r.threads, flop_per_s };
                    println!(
                        "  cpu: {}, simd {simd}: FMA bound {:.1} GFLOP/s on {} threads (f32, measured)",
                        r.cpu.as_deref().unwrap_or("?"),
                        flop_per_s * 1e-9,
                        r.threads
                    );
                    bounds.push(b);
                    b
                }),
            };
            r.fma_bound_fraction = bound.map(|b| r.spring_evals_per_s * FLOP_PER_SPRING / b.flop_per_s);
        }
        println!(
            "{:>14} {:>8} {:>7} {:>13.0} {:>20} {:>10.4} {:>17.3e} {:>9.3e}{}",
            label,
            r.backend,
            r.threads,
            r.steps_per_s,
            format!("({:.0}..{:.0})", r.steps_per_s_min, r.steps_per_s_max),
            r.sim_s_per_wall_s,
            r.particle_steps_per_s,
            r.spring_evals_per_s,
            match (r.simd, r.fma_bound_fraction) {
                (Some(l), Some(f)) => format!("  {l}, {:.1} % of FMA bound", f * 100.0),
                (Some(l), None) => format!("  {l}"),
                _ => String::new(),
            }
        );
        results.push(r);
    };
    if let Some(name) = &args.scene {
        let mut scene = Scene::load(name)?;
        if let Some(m) = args.method {
            scene.set_response_all(m);
        }
        scene.solver.integrator = args.integrator;
        let scene = Scene::parse(&scene.to_toml(), name, &scene.name)?;
        if args.faces_cost {
            let (off, on, ratios) = time_faces(&scene, &args, None, make)?;
            faces.push(report_faces(&mut add, scene.name.clone(), off, on, ratios));
            return finish(&args, results, bounds, faces);
        }
        let with = time_scene(&scene, &args, None, make)?;
        let count = with.colliders;
        let (points, rate) = (scene.points() as f64, with.steps_per_s);
        add(scene.name.clone(), with);
        if count > 0 {
            let mut bare = scene.clone();
            bare.sphere = None;
            bare.colliders.clear();
            let without = time_scene(&bare, &args, None, make)?;
            let per = (1.0 / rate - 1.0 / without.steps_per_s) / (count as f64 * points);
            add(format!("{} bare", scene.name), without);
            println!(
                "  colliders: {count} x {points} points cost {:.2} ns per collider per point per step ({:.0} vs {:.0} steps/s)",
                per * 1e9,
                rate,
                results.last().map_or(0.0, |r| r.steps_per_s)
            );
        }
    } else {
        for &n in &args.sizes {
            let (scene, note) = bench_scene(n, &args)?;
            if let Some(note) = &note {
                println!("  note: {note}");
            }
            if args.faces_cost {
                let (off, on, ratios) = time_faces(&scene, &args, note, make)?;
                faces.push(report_faces(&mut add, format!("{n} x {n}"), off, on, ratios));
            } else {
                add(format!("{n} x {n}"), time_scene(&scene, &args, note, make)?);
            }
        }
    }
    finish(&args, results, bounds, faces)
}

/// Prints the two results of `--faces-cost` and the ratios; returns their summary.
fn report_faces(
    add: &mut impl FnMut(String, BenchResult),
    label: String,
    off: BenchResult,
    on: BenchResult,
    ratios: Vec<f64>,
) -> FacesCost {
    let (rate_off, rate_on) = (off.steps_per_s, on.steps_per_s);
    add(format!("{label} points"), off);
    add(format!("{label} faces"), on);
    let cost = FacesCost::new(label, ratios);
    println!(
        "  faces: step time {:.2}x that of point contact (median of {} rounds, {:.2}..{:.2}; {:.0} vs {:.0} steps/s)",
        cost.ratio_median,
        cost.ratios.len(),
        cost.ratio_min,
        cost.ratio_max,
        rate_on,
        rate_off
    );
    cost
}

/// Writes `--json`, if asked.
fn finish(
    args: &BenchArgs,
    results: Vec<BenchResult>,
    bounds: Vec<FmaBound>,
    faces: Vec<FacesCost>,
) -> Result<(), Failure> {
    if let Some(path) = &args.json {
        let json = serde_json::json!({
            "cpu": results.iter().find_map(|r| r.cpu.clone()),
            "flop_per_spring": FLOP_PER_SPRING,
            "fma_bounds": bounds,
            "results": results,
            "faces_cost": faces,
        });
        let text = serde_json::to_string_pretty(&json).expect("json");
        std::fs::write(path, text).map_err(|e| io_failure(path, e))?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

/// Times one scene on the solver `make` builds.
pub fn time_scene(
    scene: &Scene,
    args: &BenchArgs,
    dt_note: Option<String>,
    make: impl Fn(&Scene) -> Result<Simulation, Failure>,
) -> Result<BenchResult, Failure> {
    let mut timer = Timer::new(scene, args, &make, None)?;
    for _ in 0..args.runs {
        timer.run()?;
    }
    timer.result(scene, args, dt_note)
}

/// `scene` with face-aware contact off and on for every collider, a run of
/// each in turn: both results and, per round, the step time with faces over
/// that without.
fn time_faces(
    scene: &Scene,
    args: &BenchArgs,
    dt_note: Option<String>,
    make: impl Fn(&Scene) -> Result<Simulation, Failure>,
) -> Result<(BenchResult, BenchResult, Vec<f64>), Failure> {
    let variant = |on: bool| {
        let mut s = scene.clone();
        s.set_faces_all(on);
        s
    };
    let (points, faces) = (variant(false), variant(true));
    // Runs of the same steps, so that a round's two runs simulate the same span.
    let mut on = Timer::new(&faces, args, &make, None)?;
    if on.solver.colliders().is_empty() {
        return Err(Failure::Input(format!(
            "--faces-cost: {} has no collider to switch face contact on for; give a scene with one",
            scene.name
        )));
    }
    let mut off = Timer::new(&points, args, &make, Some(on.steps))?;
    let mut ratios = Vec::with_capacity(args.runs);
    for _ in 0..args.runs {
        ratios.push(off.run()? / on.run()?);
    }
    Ok((off.result(&points, args, dt_note.clone())?, on.result(&faces, args, dt_note)?, ratios))
}

/// A solver set up to time `scene`: from the state `--after-frames` reach,
/// its frames as many steps as fill `--seconds` (or `steps`), warmed up.
struct Timer {
    solver: Simulation,
    steps: i64,
    rates: Vec<f64>,
}

impl Timer {
    fn new(
        scene: &Scene,
        args: &BenchArgs,
        make: &impl Fn(&Scene) -> Result<Simulation, Failure>,
        steps: Option<i64>,
    ) -> Result<Self, Failure> {
        // Into contact first, if asked: every timed simulation starts from that state.
        let start = if args.after_frames > 0 {
            let mut warm = make(scene)?;
            for _ in 0..args.after_frames {
                warm.step_frame()?;
            }
            Some(warm.state()?)
        } else {
            None
        };
        let from_start = |sim: &mut Simulation| -> Result<(), Failure> {
            if let Some(s) = &start {
                sim.set_state(s)?;
            }
            Ok(())
        };
        // Size a run: time a short probe, then choose the steps that fill --seconds.
        let steps = match steps {
            Some(k) => k,
            None => {
                let probe_scene = with_steps(scene, 20);
                let mut probe = make(&probe_scene)?;
                from_start(&mut probe)?;
                probe.step_frame()?;
                probe.finish()?;
                let t = Instant::now();
                probe.step_frame()?;
                probe.finish()?;
                let per_step = t.elapsed().as_secs_f64() / 20.0;
                ((args.seconds / per_step) as i64).clamp(1, 1_000_000)
            }
        };
        let timed = with_steps(scene, steps);
        let mut solver = make(&timed)?;
        from_start(&mut solver)?;
        solver.step_frame()?; // warm-up
        solver.finish()?;
        Ok(Self { solver, steps, rates: Vec::with_capacity(args.runs) })
    }

    /// One timed run (a frame): its steps/s.
    fn run(&mut self) -> Result<f64, Failure> {
        let t = Instant::now();
        self.solver.step_frame()?;
        self.solver.finish()?;
        let rate = self.steps as f64 / t.elapsed().as_secs_f64();
        self.rates.push(rate);
        Ok(rate)
    }

    fn result(mut self, scene: &Scene, args: &BenchArgs, dt_note: Option<String>) -> Result<BenchResult, Failure> {
        let solver = &mut self.solver;
        if !solver.metrics()?.finite {
            return Err(Failure::Run(format!("benchmark state blew up at {} x {}", scene.nx(), scene.ny())));
        }
        let (median, min, max) = median_min_max(&self.rates);
        let fabric = Fabric::from_scene(scene);
        let info = solver.info();
        let cpu = cpu_figures(solver);
        Ok(BenchResult {
            nx: scene.nx(),
            ny: scene.ny(),
            backend: info.backend,
            threads: info.threads,
            precision: info.precision.name().into(),
            integrator: scene.solver.integrator.name().into(),
            response: info.response.name().into(),
            dt_s: scene.step_s(),
            dt_note,
            steps_per_run: self.steps as u64,
            runs: args.runs,
            steps_per_s: median,
            steps_per_s_min: min,
            steps_per_s_max: max,
            sim_s_per_wall_s: median * scene.step_s(),
            particle_steps_per_s: median * fabric.points() as f64,
            spring_evals_per_s: median
                * (fabric.total_springs() as u64 * scene.solver.integrator.stages() as u64) as f64,
            scene: scene.name.clone(),
            colliders: solver.colliders().len(),
            faces: solver.colliders().iter().any(|c| c.contact.faces),
            after_frames: args.after_frames,
            cpu: cpu.as_ref().map(|c| c.0.clone()),
            simd: cpu.map(|c| c.1),
            fma_bound_fraction: None,
        })
    }
}

/// The per-round ratios of `--faces-cost`, summarised.
#[derive(Serialize)]
pub struct FacesCost {
    pub scene: String,
    /// Step time with faces over that without: median, least and largest of the rounds.
    pub ratio_median: f64,
    pub ratio_min: f64,
    pub ratio_max: f64,
    pub ratios: Vec<f64>,
}

impl FacesCost {
    fn new(scene: String, ratios: Vec<f64>) -> Self {
        let (ratio_median, ratio_min, ratio_max) = median_min_max(&ratios);
        Self { scene, ratio_median, ratio_min, ratio_max, ratios }
    }
}

/// The median (the upper one of an even count), least and largest of `values` (not empty).
fn median_min_max(values: &[f64]) -> (f64, f64, f64) {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    (sorted[sorted.len() / 2], sorted[0], sorted[sorted.len() - 1])
}

/// `scene` with frames of `steps` steps of its own step (XPBD: its substep).
fn with_steps(scene: &Scene, steps: i64) -> Scene {
    let mut s = scene.clone();
    if s.solver.integrator == tela::Integrator::Xpbd {
        s.solver.xpbd_frame_s = scene.step_s() * steps as f64;
        s.solver.xpbd_substeps = steps;
    } else {
        s.solver.substeps = steps;
    }
    s
}
