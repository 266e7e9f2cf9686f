//! `tela paper`: the paper's experiments, rerun and judged by numbers.
//!
//! 1. Check `--out` and `--backend`; open a staging directory beside `--out`.
//! 2. Run the experiments ([`experiments`]): static and moving sphere with
//!    both responses, the radius offset off, frames per second, CPU vs GPU,
//!    the time-step sweep, and face contact; draw the snapshots ([`pictures`]).
//! 3. Judge the claims from the figures ([`verdicts`]).
//! 4. Write the CSVs, plots, report.md and summary.json ([`report`]) into the
//!    staging directory, then rename it to `--out`: an interrupted run leaves
//!    no half-written report there.

mod experiments;
mod pictures;
mod plots;
mod report;
mod settings;
mod simulate;
mod table;
mod tables;
mod verdicts;

use clap::Args;
use std::path::{Path, PathBuf};
use std::time::Instant;

use tela::BackendKind;

use crate::backend::Backend;
use crate::run::progress;
use crate::{io_failure, Failure};
use experiments::{Adapter, Ctx, GpuVsCpu};
use settings::Settings;

#[derive(Args)]
pub struct PaperArgs {
    /// Output directory for report.md, summary.json, CSVs and PNGs.
    #[arg(long)]
    pub out: PathBuf,
    /// Fewer frames and runs: a few minutes on a 2-core machine.
    #[arg(long)]
    pub quick: bool,
    /// Which solvers run the experiments.
    #[arg(long, default_value = "cpu", value_name = "cpu|gpu|both")]
    pub backend: String,
}

/// What `--backend` asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Backends {
    /// Every experiment on this backend.
    One(BackendKind),
    /// The CPU backend, plus experiment 4: CPU vs GPU.
    Both,
}

impl Backends {
    fn parse(s: &str) -> Result<Backends, Failure> {
        match s {
            "both" => Ok(Backends::Both),
            _ => s.parse().map(Backends::One).map_err(|_| {
                Failure::Input(format!(
                    "--backend {s}: unknown backend\n  fix: use cpu (all experiments on the CPU solver), gpu (on the \
                     GPU solver) or both (the CPU solver, plus experiment 4: CPU vs GPU)"
                ))
            }),
        }
    }
    /// The solver of experiments 1, 2, 3, 5, 6 and 7.
    fn main(self) -> Backend {
        match self {
            Backends::One(kind) => Backend(kind),
            Backends::Both => Backend::Cpu,
        }
    }
}

/// The staging directory beside `--out`, renamed to it at the end.
struct Staging {
    out: PathBuf,
    tmp: PathBuf,
}

/// Marks a directory as a report this command wrote (and may replace).
const MARKER: &str = "\"tela_paper\"";

impl Staging {
    fn open(out: &Path) -> Result<Staging, Failure> {
        let name = out.file_name().and_then(|n| n.to_str()).ok_or_else(|| {
            Failure::Input(format!("--out {}: give a directory name, e.g. --out out/paper", out.display()))
        })?;
        if out.exists() {
            if !out.is_dir() {
                return Err(Failure::Input(format!(
                    "--out {}: is a file\n  fix: give a directory path (it is created)",
                    out.display()
                )));
            }
            let empty = std::fs::read_dir(out).map_err(|e| io_failure(out, e))?.next().is_none();
            let ours = std::fs::read_to_string(out.join("summary.json")).is_ok_and(|s| s.contains(MARKER));
            if !empty && !ours {
                return Err(Failure::Input(format!(
                    "--out {}: the directory exists and is not a tela paper report; it would be replaced\n  fix: \
                     choose a new directory, or empty this one",
                    out.display()
                )));
            }
        }
        let parent = match out.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&parent).map_err(|e| io_failure(&parent, e))?;
        let tmp = parent.join(format!(".{name}.partial-{}", std::process::id()));
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp).map_err(|e| io_failure(&tmp, e))?;
        }
        std::fs::create_dir(&tmp).map_err(|e| io_failure(&tmp, e))?;
        Ok(Staging { out: out.to_path_buf(), tmp })
    }

    /// Puts the finished report in place of `--out` (replacing an older report).
    fn commit(self) -> Result<(), Failure> {
        let old = self.tmp.with_file_name(format!(
            ".{}.old-{}",
            self.out.file_name().and_then(|n| n.to_str()).unwrap_or("out"),
            std::process::id()
        ));
        let had_old = self.out.exists();
        if had_old {
            std::fs::rename(&self.out, &old).map_err(|e| io_failure(&self.out, e))?;
        }
        std::fs::rename(&self.tmp, &self.out).map_err(|e| io_failure(&self.out, e))?;
        if had_old {
            std::fs::remove_dir_all(&old).map_err(|e| io_failure(&old, e))?;
        }
        Ok(())
    }
}

pub fn paper(args: PaperArgs) -> Result<(), Failure> {
    let backends = Backends::parse(&args.backend)?;
    let settings = if args.quick { Settings::quick() } else { Settings::full() };
    crate::interrupt::install();
    let staging = Staging::open(&args.out)?;
    let result = run_all(&args, backends, &settings, &staging.tmp);
    if result.is_err() && crate::interrupt::requested() {
        // Stopped at a frame's end: --out is as it was, and the half-made report goes.
        let _ = std::fs::remove_dir_all(&staging.tmp);
        crate::interrupt::exit(&format!(
            "paper: interrupted; {} is as it was (no report was written)\n  resume: the experiments keep no \
             checkpoint, so run `tela paper --out {}{} --backend {}` again to start them over",
            args.out.display(),
            args.out.display(),
            if args.quick { " --quick" } else { "" },
            args.backend
        ));
    }
    match result {
        Ok(()) => {
            staging.commit()?;
            eprintln!("paper: wrote {}", args.out.join("report.md").display());
            Ok(())
        }
        Err(e) => {
            let keep = |msg: String| {
                format!("{msg}\n  (partial output left in {}; remove it when done)", staging.tmp.display())
            };
            Err(match e {
                Failure::Input(m) => Failure::Input(keep(m)),
                Failure::Run(m) => Failure::Run(keep(m)),
            })
        }
    }
}

fn run_all(args: &PaperArgs, backends: Backends, settings: &Settings, dir: &Path) -> Result<(), Failure> {
    let started = Instant::now();
    let started_utc = report::now_utc();
    let adapter = Adapter::query();
    if backends == Backends::One(BackendKind::Gpu) {
        if let Adapter::Missing(why) = &adapter {
            return Err(Failure::Run(format!("--backend gpu: {why}")));
        }
    }
    let exp4 = backends == Backends::Both && matches!(adapter, Adapter::Found(_));
    let gpu_frames = if exp4 { 2 * experiments::gpu_windows(settings, &adapter).0.total_frames() } else { 0 };
    let total = 3 * settings.static_run_frames()
        + 2 * settings.moving_run_frames()
        + 2 * settings.fps.total_frames()
        + gpu_frames
        + experiments::sweep_frames(settings)
        + experiments::faces_frames(settings)?;
    if backends == Backends::One(BackendKind::Gpu) && adapter.is_cpu_device() {
        eprintln!(
            "paper: warning: --backend gpu on a CPU device runs every experiment's {total} frames through software \
             Vulkan, far slower than the CPU solver\n  fix: use --backend both (the CPU solver, plus the GPU in \
             experiment 4)"
        );
    }
    let bar = progress(total);
    let ctx = Ctx { settings, backend: backends.main(), bar: &bar };
    let mut phases = Vec::new();
    let mut phase = |name: &str, t: Instant| phases.push((name.to_string(), t.elapsed().as_secs_f64()));

    let t = Instant::now();
    let exp1 = experiments::compare(&ctx, "paper-static", &settings.static_frames)?;
    phase("experiment 1: paper-static, both responses", t);
    let t = Instant::now();
    let no_offset = experiments::no_offset(&ctx)?;
    phase("experiment 6: paper-static, radius offset off", t);
    let t = Instant::now();
    let exp2 = experiments::compare(&ctx, "paper-moving", &settings.moving_frames)?;
    phase("experiment 2: paper-moving, both responses", t);
    let t = Instant::now();
    let faces = experiments::faces(&ctx, &exp1, &no_offset, &exp2)?;
    phase("experiment 7: face contact", t);
    let t = Instant::now();
    let fps = experiments::fps(&ctx)?;
    phase("experiment 3: frames per second", t);
    let t = Instant::now();
    let gpu = match backends {
        Backends::Both => experiments::gpu_vs_cpu(&ctx, &adapter, &fps)?,
        Backends::One(BackendKind::Cpu) => {
            GpuVsCpu::Skipped("not requested: --backend cpu (run with --backend both)".into())
        }
        Backends::One(BackendKind::Gpu) => GpuVsCpu::Skipped(
            "not requested: --backend gpu runs every experiment on the GPU (run with --backend both to compare)".into(),
        ),
    };
    phase("experiment 4: ray-sphere CPU vs GPU", t);
    let t = Instant::now();
    let sweep = experiments::dt_sweep(&ctx, &exp1)?;
    phase("experiment 5: time-step sweep", t);

    let t = Instant::now();
    bar.set_message("drawing the snapshots");
    let (pictures1, pictures2, pictures7) =
        match tela_render::Renderer::headless(settings.panel.0, settings.panel.1).map_err(|e| e.to_string()) {
            Ok(mut renderer) => (
                pictures::draw(&mut renderer, &exp1, "exp1", dir),
                pictures::draw(&mut renderer, &exp2, "exp2", dir),
                pictures::faces(&mut renderer, &faces, dir),
            ),
            Err(why) => (Err(why.clone()), Err(why.clone()), Err(why)),
        };
    let failed = [pictures1.as_ref().err(), pictures2.as_ref().err(), pictures7.as_ref().err()];
    for why in failed.into_iter().flatten() {
        bar.suspend(|| eprintln!("paper: warning: pictures not drawn: {why}"));
    }
    phase("pictures", t);
    bar.finish_and_clear();

    let verdicts = verdicts::all(&verdicts::Inputs {
        exp1: &exp1,
        exp2: &exp2,
        no_offset: &no_offset,
        fps: &fps,
        gpu: &gpu,
        sweep: &sweep,
        faces: &faces,
        gpu_is_cpu_device: adapter.is_cpu_device(),
    });
    let command = format!(
        "tela paper --out {}{} --backend {}",
        args.out.display(),
        if args.quick { " --quick" } else { "" },
        args.backend
    );
    let results = report::Results {
        command,
        backend: args.backend.clone(),
        settings: settings.clone(),
        cpu: tela::cpu_name(),
        threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
        adapter,
        exp1,
        exp2,
        no_offset,
        fps,
        gpu,
        sweep,
        faces,
        pictures1,
        pictures2,
        pictures7,
        verdicts,
        phases,
        started_utc,
    };
    report::write(dir, &results, started.elapsed().as_secs_f64())?;
    for v in &results.verdicts {
        eprintln!("paper: {}: {}", v.claim, v.outcome.word());
    }
    Ok(())
}
