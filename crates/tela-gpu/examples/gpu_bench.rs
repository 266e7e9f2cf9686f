//! GPU benchmark: steps/s, particle-steps/s and spring-evaluations/s of the
//! paper scene at several grid sizes, for each kernel path, written as JSON.
//!
//! ```text
//! cargo run --release -p tela-gpu --example gpu_bench -- \
//!     --sizes 32,64,128,256,512,1024 --paths per-stage,fused --min-seconds 2 --json out/gpu-bench.json
//! ```
//!
//! Each size is `paper-static` resampled to `size x size` points (same cloth,
//! same total mass). Where the scene's dt exceeds the stable estimate for that
//! size (`tela::estimate_stability`), the benchmark uses 0.8 of the estimate
//! and says so. A spring evaluation is one spring at one force stage (RK4: 4
//! per step); the gathered kernels compute each spring at both ends, so the GPU
//! does twice that arithmetic.

use std::time::Instant;

use serde::Serialize;
use tela::{Integrator, Scene, Simulation};
use tela_gpu::{AdapterReport, GpuBackend, GpuContext, GpuOptions, KernelPath};

#[derive(Serialize)]
struct Row {
    size: usize,
    points: usize,
    springs: usize,
    path: KernelPath,
    integrator: Integrator,
    dt_s: f64,
    dt_reduced_for_stability: bool,
    substeps: u32,
    frames: u64,
    steps: u64,
    wall_s: f64,
    steps_per_s: f64,
    particle_steps_per_s: f64,
    spring_evals_per_s: f64,
    finite: bool,
}

#[derive(Serialize)]
struct Report {
    adapter: AdapterReport,
    scene: String,
    min_seconds: f64,
    results: Vec<Row>,
}

struct Args {
    sizes: Vec<usize>,
    paths: Vec<KernelPath>,
    integrator: Integrator,
    substeps: Option<u32>,
    min_seconds: f64,
    json: Option<String>,
}

fn parse_args() -> Result<Args, String> {
    let mut a = Args {
        sizes: vec![32, 64, 128, 256, 512, 1024],
        paths: vec![KernelPath::PerStage, KernelPath::FusedSmallCloth],
        integrator: Integrator::Rk4,
        substeps: None,
        min_seconds: 2.0,
        json: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or_else(|| format!("{flag} needs a value"));
        match flag.as_str() {
            "--sizes" => {
                a.sizes = value()?
                    .split(',')
                    .map(|s| s.trim().parse().map_err(|e| format!("--sizes: {e}")))
                    .collect::<Result<_, _>>()?
            }
            "--paths" => a.paths = value()?.split(',').map(|s| s.trim().parse()).collect::<Result<_, _>>()?,
            "--integrator" => a.integrator = value()?.parse()?,
            "--substeps" => a.substeps = Some(value()?.parse().map_err(|e| format!("--substeps: {e}"))?),
            "--min-seconds" => a.min_seconds = value()?.parse().map_err(|e| format!("--min-seconds: {e}"))?,
            "--json" => a.json = Some(value()?),
            "-h" | "--help" => {
                println!("gpu_bench [--sizes 32,64,...] [--paths per-stage,fused] [--integrator rk4] [--substeps N] [--min-seconds S] [--json FILE]");
                std::process::exit(0);
            }
            other => return Err(format!("unknown argument `{other}` (try --help)")),
        }
    }
    Ok(a)
}

fn scene_for(size: usize, integrator: Integrator, substeps: Option<u32>) -> Result<(Scene, bool), String> {
    let mut s = Scene::load("paper-static").map_err(|e| e.to_string())?;
    s.name = format!("paper-static-{size}");
    s.cloth.nx = size as i64;
    s.cloth.ny = size as i64;
    s.solver.integrator = integrator;
    if let Some(n) = substeps {
        s.solver.substeps = n as i64;
    }
    let stable = tela::estimate_stability(&s, integrator).dt_max_s;
    let reduced = s.solver.dt_s > stable;
    if reduced {
        s.solver.dt_s = 0.8 * stable;
    }
    s.validate().map_err(|e| format!("{}: {}", e.key, e.problem))?;
    Ok((s, reduced))
}

fn bench(ctx: &GpuContext, size: usize, path: KernelPath, args: &Args) -> Result<Row, String> {
    let (scene, reduced) = scene_for(size, args.integrator, args.substeps)?;
    let backend = GpuBackend::with_context(&scene, ctx.clone(), GpuOptions { path }).map_err(|e| e.to_string())?;
    let actual = backend.kernel_path();
    let mut solver = Simulation::new(&scene, Box::new(backend));
    // Warm-up: pipelines are compiled and memory touched before timing.
    solver.step_frame().map_err(|e| e.to_string())?;
    solver.finish().map_err(|e| e.to_string())?;
    let t = Instant::now();
    let (mut frames, mut in_flight) = (0u64, 0u32);
    while frames == 0 || t.elapsed().as_secs_f64() < args.min_seconds {
        solver.step_frame().map_err(|e| e.to_string())?;
        frames += 1;
        // Keep at most a few frames in flight.
        in_flight += 1;
        if in_flight == 4 {
            solver.finish().map_err(|e| e.to_string())?;
            in_flight = 0;
        }
    }
    solver.finish().map_err(|e| e.to_string())?;
    let wall_s = t.elapsed().as_secs_f64();
    let finite = solver.metrics().map_err(|e| e.to_string())?.finite;
    let fabric = solver.fabric();
    let (points, springs) = (fabric.points(), fabric.total_springs());
    let steps = frames * scene.substeps() as u64;
    let steps_per_s = steps as f64 / wall_s;
    Ok(Row {
        size,
        points,
        springs,
        path: actual,
        integrator: args.integrator,
        dt_s: scene.solver.dt_s,
        dt_reduced_for_stability: reduced,
        substeps: scene.substeps(),
        frames,
        steps,
        wall_s,
        steps_per_s,
        particle_steps_per_s: steps_per_s * points as f64,
        spring_evals_per_s: steps_per_s * (springs as u64 * args.integrator.stages() as u64) as f64,
        finite,
    })
}

fn main() {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("gpu_bench: {e}");
            std::process::exit(2);
        }
    };
    let ctx = match GpuContext::request() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("gpu_bench: {e}");
            std::process::exit(1);
        }
    };
    let adapter = AdapterReport::of(&ctx);
    eprintln!("adapter: {} ({}, {} {})", adapter.name, adapter.backend, adapter.driver, adapter.driver_info);
    let mut results = Vec::new();
    for &size in &args.sizes {
        for &path in &args.paths {
            match bench(&ctx, size, path, &args) {
                Ok(r) => {
                    if r.path != path {
                        eprintln!(
                            "{size} x {size} {path:?}: runs as {:?} (fused needs <= {} points)",
                            r.path,
                            tela_gpu::FUSED_MAX_POINTS
                        );
                        if results.iter().any(|q: &Row| q.size == size && q.path == r.path) {
                            continue;
                        }
                    }
                    eprintln!(
                        "{size:>5} x {size:<5} {:<16} dt {:.2e}{} {:>12.0} steps/s {:>14.3e} particle-steps/s {:>14.3e} spring-evals/s{}",
                        format!("{:?}", r.path),
                        r.dt_s,
                        if r.dt_reduced_for_stability { " (0.8 x stable)" } else { "" },
                        r.steps_per_s,
                        r.particle_steps_per_s,
                        r.spring_evals_per_s,
                        if r.finite { "" } else { "  NOT FINITE" }
                    );
                    results.push(r);
                }
                Err(e) => eprintln!("{size} x {size} {path:?}: {e}"),
            }
        }
    }
    let report = Report { adapter, scene: "paper-static".into(), min_seconds: args.min_seconds, results };
    let text = match serde_json::to_string_pretty(&report) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("gpu_bench: {e}");
            std::process::exit(1);
        }
    };
    match &args.json {
        Some(path) => {
            if let Some(dir) = std::path::Path::new(path).parent() {
                let _ = std::fs::create_dir_all(dir);
            }
            if let Err(e) = std::fs::write(path, text) {
                eprintln!("gpu_bench: cannot write {path}: {e}");
                std::process::exit(1);
            }
            eprintln!("wrote {path}");
        }
        None => println!("{text}"),
    }
}
