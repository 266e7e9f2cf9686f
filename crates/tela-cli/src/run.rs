//! `tela run`: simulate a scene and write its metrics, final mesh and run
//! record; checkpoint it, and resume it from a checkpoint.
//!
//! `--out DIR` gets metrics.csv (a row per frame), final.obj, run.json (with
//! the digest of the final state, [`tela::State::digest`]) and, with
//! `--checkpoint-every K` or when interrupted, checkpoint.tela
//! ([`tela::Checkpoint`]: the scene, the state and this command's record).
//!
//! `--resume DIR` reads DIR/checkpoint.tela, cuts metrics.csv back to the
//! checkpoint's frame (a run killed after its last checkpoint wrote later
//! rows), and goes on appending. On the backend and precision that wrote the
//! checkpoint, every output is what one uninterrupted run of the same length
//! writes, bit for bit (run.json's timings aside).

use indicatif::{ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize};
use serde_json::json;
use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use tela::estimate_stability as estimate;
use tela::write_obj;
use tela::{
    BackendKind, Checkpoint, CheckpointSettings, ContactFigures, CpuOptions, FrameMetrics, Precision, Scene,
    SceneError, SimdLevel, Simulation, SolverError, CHECKPOINT_FILE,
};

use tela_export::{ExportError, Format, Recorder};

use crate::backend::make_solver;
use crate::cli::RunArgs;
use crate::{interrupt, io_failure, Failure};

/// Refuses a scene whose time step exceeds the stability estimate.
pub fn check_stable(scene: &Scene, origin: &str) -> Result<(), Failure> {
    let est = estimate(scene, scene.solver.integrator);
    if scene.step_s() > est.dt_max_s {
        return Err(SceneError::Unstable {
            origin: origin.to_string(),
            dt_s: scene.step_s(),
            stable_dt_s: est.dt_max_s,
            integrator: scene.solver.integrator.name().to_string(),
            reason: est.reason(),
        }
        .into());
    }
    Ok(())
}

pub fn progress(frames: u64) -> ProgressBar {
    let bar = ProgressBar::new(frames);
    bar.set_style(
        ProgressStyle::with_template("{spinner} {msg} [{bar:40}] {pos}/{len} frames, {per_sec}, eta {eta}")
            .expect("template")
            .progress_chars("=> "),
    );
    bar
}

/// The simulation of `scene` on `backend`; on the CPU with `threads` workers
/// and at SIMD level `simd` if given.
pub fn solver(
    scene: &Scene,
    backend: BackendKind,
    precision: Precision,
    threads: Option<usize>,
    simd: Option<SimdLevel>,
) -> Result<Simulation, Failure> {
    match (backend, threads, simd) {
        (_, Some(0), _) => Err(Failure::Input("--threads 0: give a positive thread count, e.g. --threads 2".into())),
        (BackendKind::Gpu, Some(_), _) => Err(Failure::Input(
            "--threads sets the CPU backend's worker threads; the GPU backend has none\n  fix: drop --threads, or \
             use --backend cpu"
                .into(),
        )),
        (BackendKind::Gpu, _, Some(_)) => Err(Failure::Input(
            "--simd sets the CPU backend's vector instructions; the GPU backend has none\n  fix: drop --simd, or use \
             --backend cpu"
                .into(),
        )),
        (BackendKind::Cpu, None, None) | (BackendKind::Gpu, ..) => make_solver(scene, backend, precision),
        (BackendKind::Cpu, threads, simd) => {
            let default = CpuOptions::default();
            let simd = match simd {
                Some(level) => SimdLevel::choose(Some(level)).map_err(|e| Failure::Input(format!("--simd: {e}")))?,
                None => default.simd,
            };
            let options = CpuOptions { threads: threads.unwrap_or(default.threads), simd, ..default };
            Ok(Simulation::new(scene, tela::cpu_backend_with(scene, precision, options)))
        }
    }
}

/// The CPU model and the SIMD level of a run's solver, for run.json and
/// `tela bench` (none on the GPU).
pub fn cpu_figures(sim: &Simulation) -> Option<(String, SimdLevel)> {
    let any = sim.backend().as_any();
    let simd = any
        .downcast_ref::<tela::CpuBackend<f32>>()
        .map(|b| b.simd())
        .or_else(|| any.downcast_ref::<tela::CpuBackend<f64>>().map(|b| b.simd()))?;
    Some((tela::cpu_name(), simd))
}

/// f64 fields as their bits: a JSON number need not parse back to the same float.
mod bits {
    use serde::{Deserialize, Deserializer, Serializer};
    pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u64(x.to_bits())
    }
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        u64::deserialize(d).map(f64::from_bits)
    }
}

/// What a run keeps in its checkpoint besides the simulation: its options and
/// the figures it has gathered so far.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Record {
    /// The run's total length in frames.
    frames: u64,
    export_obj: Option<PathBuf>,
    every: u64,
    checkpoint_every: Option<u64>,
    threads: Option<usize>,
    /// Wall time of the sessions before this one, in s.
    #[serde(with = "bits")]
    wall_s: f64,
    /// Sessions so far: 1 for a run never resumed.
    sessions: u64,
    worst: Worst,
    per_collider: Vec<Figures>,
}

/// One collider's worst figures.
#[derive(Serialize, Deserialize, Clone, Copy, Default)]
struct Figures {
    #[serde(with = "bits")]
    point_depth: f64,
    #[serde(with = "bits")]
    face_depth: f64,
    inside: u64,
    #[serde(with = "bits", default)]
    face_depth_swept: f64,
}

impl Figures {
    fn add(&mut self, c: &ContactFigures) {
        let w = self.contact().worst(*c);
        *self = Figures {
            point_depth: w.max_point_depth_m,
            face_depth: w.max_face_depth_m,
            inside: w.points_inside,
            face_depth_swept: w.max_face_depth_swept_m,
        };
    }
    fn contact(self) -> ContactFigures {
        ContactFigures {
            max_point_depth_m: self.point_depth,
            max_face_depth_m: self.face_depth,
            points_inside: self.inside,
            max_face_depth_swept_m: self.face_depth_swept,
        }
    }
}

/// A run ready to go on: from frame 0, or from a checkpoint.
struct Job {
    sim: Simulation,
    out: PathBuf,
    csv: BufWriter<File>,
    csv_path: PathBuf,
    record: Record,
    settings: CheckpointSettings,
    /// The checkpoint's frame, when resumed.
    resumed_from: Option<u64>,
}

pub fn run(args: RunArgs) -> Result<(), Failure> {
    interrupt::install();
    let job = match &args.resume {
        Some(dir) => resume(dir, &args)?,
        None => start(&args)?,
    };
    // --export conflicts with --resume: a resumed run has none.
    let exports = recorders(&args.export, &job.sim, args.every)?;
    execute(job, exports)
}

fn start(args: &RunArgs) -> Result<Job, Failure> {
    let scene = args.scene.load()?;
    if !args.force {
        check_stable(&scene, &args.scene.scene)?;
    }
    if args.every == 0 {
        return Err(Failure::Input("--every 0: give a positive frame interval, e.g. --every 10".into()));
    }
    if args.checkpoint_every == Some(0) {
        return Err(Failure::Input("--checkpoint-every 0: give a positive frame interval, e.g. 100".into()));
    }
    let out = args.out.clone().expect("clap requires --out without --resume");
    let frames = args.frames.unwrap_or(scene.solver.frames as u64);
    std::fs::create_dir_all(&out).map_err(|e| io_failure(&out, e))?;
    if let Some(dir) = &args.export_obj {
        std::fs::create_dir_all(dir).map_err(|e| io_failure(dir, e))?;
    }
    let backend = args.backend.map_or(BackendKind::Cpu, BackendKind::from);
    let precision = args.precision.unwrap_or_default();
    let sim = solver(&scene, backend, precision, args.threads, args.simd)?;
    // A checkpoint of an earlier run here would no longer match metrics.csv.
    let stale = out.join(CHECKPOINT_FILE);
    if stale.exists() {
        std::fs::remove_file(&stale).map_err(|e| io_failure(&stale, e))?;
    }
    let csv_path = out.join("metrics.csv");
    let mut csv = BufWriter::new(File::create(&csv_path).map_err(|e| io_failure(&csv_path, e))?);
    writeln!(csv, "{}", FrameMetrics::CSV_HEADER).map_err(|e| io_failure(&csv_path, e))?;
    let record = Record {
        frames,
        export_obj: args.export_obj.clone(),
        every: args.every,
        checkpoint_every: args.checkpoint_every,
        threads: args.threads,
        wall_s: 0.0,
        sessions: 1,
        worst: Worst::default(),
        per_collider: Vec::new(),
    };
    let settings = CheckpointSettings {
        backend,
        precision,
        integrator: scene.solver.integrator,
        threads: args.threads.unwrap_or(0),
    };
    Ok(Job { sim, out, csv, csv_path, record, settings, resumed_from: None })
}

fn resume(dir: &Path, args: &RunArgs) -> Result<Job, Failure> {
    let path = if dir.is_file() { dir.to_path_buf() } else { dir.join(CHECKPOINT_FILE) };
    let out = path.parent().map_or_else(|| PathBuf::from("."), Path::to_path_buf);
    let ck = Checkpoint::read(&path).map_err(|e| Failure::Input(e.to_string()))?;
    let mut record: Record = serde_json::from_value(ck.record.clone()).map_err(|e| {
        Failure::Input(format!(
            "checkpoint `{}` holds no record of `tela run` ({e})\n  fix: resume a directory that `tela run` wrote",
            path.display()
        ))
    })?;
    let at = ck.state.frame;
    let frames = args.frames.unwrap_or(record.frames);
    if frames <= at {
        return Err(Failure::Input(format!(
            "--resume {}: the run is at frame {at}, and {frames} frames were asked for\n  fix: give --frames N with \
             N > {at} to run it further",
            dir.display()
        )));
    }
    if args.checkpoint_every == Some(0) {
        return Err(Failure::Input("--checkpoint-every 0: give a positive frame interval, e.g. 100".into()));
    }
    let was = ck.settings;
    let backend = args.backend.map_or(was.backend, BackendKind::from);
    let precision = args.precision.unwrap_or(was.precision);
    if (backend, precision) != (was.backend, was.precision) {
        eprintln!(
            "note: the checkpoint was written by the {} backend in {}; resuming on the {backend} backend in {} \
             continues the run, but not bit for bit as an uninterrupted run would",
            was.backend,
            was.precision.name(),
            precision.name()
        );
    }
    // Thread counts never change the bits; a GPU has none to set.
    let threads = args.threads.or(record.threads.filter(|_| backend == BackendKind::Cpu));
    let mut sim = solver(&ck.scene, backend, precision, threads, args.simd)?;
    sim.set_state(&ck.state)?;
    let csv_path = out.join("metrics.csv");
    cut_csv(&csv_path, at)?;
    let file = OpenOptions::new().append(true).open(&csv_path).map_err(|e| io_failure(&csv_path, e))?;
    record.frames = frames;
    record.checkpoint_every = args.checkpoint_every.or(record.checkpoint_every);
    record.threads = threads;
    record.sessions += 1;
    let settings = CheckpointSettings {
        backend,
        precision,
        integrator: ck.scene.solver.integrator,
        threads: threads.unwrap_or(0),
    };
    eprintln!("{}: resuming at frame {at} of {frames} from {}", ck.scene.name, path.display());
    Ok(Job { sim, out, csv: BufWriter::new(file), csv_path, record, settings, resumed_from: Some(at) })
}

/// Keeps metrics.csv's header and its first `rows` rows (frames 1..=rows).
fn cut_csv(path: &Path, rows: u64) -> Result<(), Failure> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        Failure::Input(format!(
            "cannot read `{}` to continue it: {e}\n  fix: resume the directory the run wrote, with its metrics.csv",
            path.display()
        ))
    })?;
    let mut lines = text.split_inclusive('\n');
    let header = lines.next().unwrap_or("");
    let kept: Vec<&str> = lines.take(rows as usize).collect();
    let last_ok = rows == 0 || kept.last().is_some_and(|l| l.starts_with(&format!("{rows},")) && l.ends_with('\n'));
    if header.trim_end() != FrameMetrics::CSV_HEADER || kept.len() as u64 != rows || !last_ok {
        return Err(Failure::Input(format!(
            "`{}` does not hold the checkpoint's {rows} frames: it cannot be continued row for row\n  fix: resume \
             the directory as the run left it, or start the run again",
            path.display()
        )));
    }
    let len = header.len() + kept.iter().map(|l| l.len()).sum::<usize>();
    let f = OpenOptions::new().write(true).open(path).map_err(|e| io_failure(path, e))?;
    f.set_len(len as u64).map_err(|e| io_failure(path, e))
}

/// Writes the simulation's checkpoint with the run's record.
fn save(sim: &mut Simulation, settings: CheckpointSettings, record: &Record, path: &Path) -> Result<(), SolverError> {
    let ck = Checkpoint {
        scene: sim.scene().clone(),
        settings,
        state: sim.state()?,
        record: serde_json::to_value(record).expect("plain data"),
    };
    ck.write(path).map_err(|e| SolverError::Backend(e.to_string()))
}

fn execute(job: Job, mut exports: Vec<Recorder>) -> Result<(), Failure> {
    let Job { mut sim, out, mut csv, csv_path, mut record, settings, resumed_from } = job;
    let scene = sim.scene().clone();
    let ck_path = out.join(CHECKPOINT_FILE);
    let frames = record.frames;
    let bar = progress(frames);
    bar.set_position(sim.frame());
    bar.set_message(scene.name.clone());
    let started = Instant::now();
    let mut last: Option<FrameMetrics> = None;
    let csv_err = |e: std::io::Error| SolverError::Backend(format!("cannot write {}: {e}", csv_path.display()));
    let export_err = |e: ExportError| SolverError::Backend(e.to_string());
    for r in &mut exports {
        r.frame(&mut sim).map_err(export_err)?;
    }
    let outcome = sim.run_frames(frames - sim.frame(), |s, m| {
        writeln!(csv, "{}", m.csv_row()).map_err(csv_err)?;
        for r in &mut exports {
            r.frame(s).map_err(export_err)?;
        }
        if let Some(dir) = &record.export_obj {
            if m.frame % record.every == 0 {
                export_frame(s, &dir.join(format!("frame_{:04}.obj", m.frame)))?;
            }
        }
        record.worst.add(m);
        record.per_collider.resize(m.colliders.len(), Figures::default());
        for (w, c) in record.per_collider.iter_mut().zip(&m.colliders) {
            w.add(c);
        }
        last = Some(m.clone());
        bar.inc(1);
        if interrupt::requested() {
            return Err(interrupt::stop());
        }
        // The last frame's checkpoint is written with the outputs, below.
        if record.checkpoint_every.is_some_and(|k| m.frame % k == 0) && m.frame < frames {
            csv.flush().map_err(csv_err)?;
            let wall_s = record.wall_s;
            record.wall_s += started.elapsed().as_secs_f64();
            let saved = save(s, settings, &record, &ck_path);
            record.wall_s = wall_s;
            saved?;
        }
        Ok(())
    });
    bar.finish_and_clear();
    let session_s = started.elapsed().as_secs_f64();
    csv.flush().map_err(|e| io_failure(&csv_path, e))?;
    let interrupted = matches!(&outcome, Err(e) if interrupt::is_stop(e));
    let outcome = if interrupted { Ok(()) } else { outcome };

    export_frame(&mut sim, &out.join("final.obj"))?;
    // A blow-up is found after the frame ran, before it is reported.
    let done = sim.frame() - u64::from(outcome.is_err());
    let state = sim.state()?;
    record.wall_s += session_s;
    // A checkpoint of the state as it ended, when asked for, when interrupted, and
    // when resumed (the one it came from would be stale). A blown-up state is not worth resuming.
    let checkpoint = outcome.is_ok() && (interrupted || record.checkpoint_every.is_some() || resumed_from.is_some());
    if checkpoint {
        save(&mut sim, settings, &record, &ck_path)?;
    }
    let steps = done * scene.substeps() as u64;
    let session_steps = (done - resumed_from.unwrap_or(0)) * scene.substeps() as u64;
    let status = match &outcome {
        Ok(()) if interrupted => format!("interrupted at frame {done} (SIGINT or SIGTERM)"),
        Ok(()) => "completed".to_string(),
        Err(e) => e.to_string(),
    };
    let run_record = json!({
        "scene": &scene,
        "solver": sim.info(),
        "threads_requested": record.threads,
        "cpu": cpu_figures(&sim).map(|(model, simd)| json!({ "model": model, "simd": simd })),
        "frames_requested": frames,
        "frames_completed": done,
        "outcome": status,
        "state_digest": format!("{:016x}", state.digest()),
        "checkpoint": checkpoint.then(|| ck_path.display().to_string()),
        "resumed_from_frame": resumed_from,
        "sessions": record.sessions,
        "timings": {
            "wall_s": record.wall_s,
            "steps": steps,
            "session_wall_s": session_s,
            "session_steps": session_steps,
            "steps_per_s": session_steps as f64 / session_s,
            "frames_per_s": (done - resumed_from.unwrap_or(0)) as f64 / session_s,
        },
        "summary": record.worst.json(last),
        "colliders": sim.colliders().iter().enumerate().map(|(k, c)| {
            let w = record.per_collider.get(k).copied().unwrap_or_default();
            json!({
                "name": c.name,
                "shape": c.kind.name(),
                "response": c.contact.response.name(),
                "radius_offset_m": c.contact.offset,
                "max_point_depth_m": w.point_depth,
                "max_face_depth_m": w.face_depth,
                "max_face_depth_swept_m": w.face_depth_swept,
                "max_points_inside": w.inside,
            })
        }).collect::<Vec<_>>(),
    });
    let json_path = out.join("run.json");
    std::fs::write(&json_path, serde_json::to_string_pretty(&run_record).expect("json"))
        .map_err(|e| io_failure(&json_path, e))?;
    // The frames recorded up to a blow-up or an interrupt make a whole file too.
    for r in exports {
        let s = r.finish().map_err(export_failure)?;
        let (first, last) = s.frame_range;
        eprintln!("wrote {} ({}: {} frames, {first} to {last})", s.path.display(), s.format, s.frames);
    }
    outcome?;
    if interrupted {
        interrupt::exit(&format!(
            "{}: interrupted at frame {done} of {frames}; wrote {} and {}\n  resume: tela run --resume {}",
            scene.name,
            out.display(),
            ck_path.display(),
            out.display()
        ));
    }
    eprintln!(
        "{}: {} frames in {:.2} s ({:.0} steps/s); max point depth {:.3e} m, max face depth {:.3e} m; wrote {}",
        scene.name,
        done,
        session_s,
        session_steps as f64 / session_s,
        record.worst.point_depth,
        record.worst.face_depth,
        out.display()
    );
    Ok(())
}

fn export_frame(solver: &mut Simulation, path: &Path) -> Result<(), SolverError> {
    let pos = solver.positions()?;
    let to_err = |e: std::io::Error| SolverError::Backend(format!("cannot write {}: {e}", path.display()));
    let mut f = BufWriter::new(File::create(path).map_err(to_err)?);
    let comment = format!("{} frame {}", solver.scene().name, solver.frame());
    write_obj(&mut f, solver.fabric(), &pos, &comment).map_err(to_err)?;
    f.flush().map_err(to_err)
}

/// Worst figures over a run.
#[derive(Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Worst {
    #[serde(with = "bits")]
    point_depth: f64,
    point_depth_frame: u64,
    #[serde(with = "bits")]
    face_depth: f64,
    face_depth_frame: u64,
    points_inside: u64,
    #[serde(with = "bits")]
    max_strain: f64,
}

impl Worst {
    fn add(&mut self, m: &FrameMetrics) {
        if m.max_point_depth_m > self.point_depth {
            self.point_depth = m.max_point_depth_m;
            self.point_depth_frame = m.frame;
        }
        if m.max_face_depth_m > self.face_depth {
            self.face_depth = m.max_face_depth_m;
            self.face_depth_frame = m.frame;
        }
        self.points_inside = self.points_inside.max(m.points_inside);
        self.max_strain = self.max_strain.max(m.max_strain);
    }
    fn json(&self, last: Option<FrameMetrics>) -> serde_json::Value {
        json!({
            "max_point_depth_m": self.point_depth,
            "max_point_depth_frame": self.point_depth_frame,
            "max_face_depth_m": self.face_depth,
            "max_face_depth_frame": self.face_depth_frame,
            "max_points_inside": self.points_inside,
            "max_strain": self.max_strain,
            "last_frame": last,
        })
    }
}

/// The `--export FORMAT FILE` recorders of a run starting at `sim`'s frame.
fn recorders(pairs: &[String], sim: &Simulation, every: u64) -> Result<Vec<Recorder>, Failure> {
    pairs
        .chunks(2)
        .map(|p| {
            let format: Format = p[0].parse().map_err(export_failure)?;
            Recorder::create(&p[1], format, sim, every).map_err(export_failure)
        })
        .collect()
}

fn export_failure(e: ExportError) -> Failure {
    match e {
        ExportError::Input(m) => Failure::Input(m),
        e => Failure::Run(e.to_string()),
    }
}
