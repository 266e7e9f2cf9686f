//! `tela run`: simulate a scene and write its metrics, final mesh and run record.

use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::time::Instant;

use tela::estimate_stability as estimate;
use tela::write_obj;
use tela::{ContactFigures, FrameMetrics, Scene, SceneError, Simulation, SolverError};

use crate::backend::make_solver;
use crate::cli::RunArgs;
use crate::{io_failure, Failure};

/// Refuses a scene whose time step exceeds the stability estimate.
pub fn check_stable(scene: &Scene, origin: &str) -> Result<(), Failure> {
    let est = estimate(scene, scene.solver.integrator);
    if scene.solver.dt_s > est.dt_max_s {
        return Err(SceneError::Unstable {
            origin: origin.to_string(),
            dt_s: scene.solver.dt_s,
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

pub fn run(args: RunArgs) -> Result<(), Failure> {
    let scene = args.scene.load()?;
    if !args.force {
        check_stable(&scene, &args.scene.scene)?;
    }
    if args.every == 0 {
        return Err(Failure::Input("--every 0: give a positive frame interval, e.g. --every 10".into()));
    }
    let frames = args.frames.unwrap_or(scene.solver.frames as u64);
    std::fs::create_dir_all(&args.out).map_err(|e| io_failure(&args.out, e))?;
    if let Some(dir) = &args.export_obj {
        std::fs::create_dir_all(dir).map_err(|e| io_failure(dir, e))?;
    }
    let mut solver = make_solver(&scene, args.backend, args.precision)?;
    let csv_path = args.out.join("metrics.csv");
    let mut csv = BufWriter::new(File::create(&csv_path).map_err(|e| io_failure(&csv_path, e))?);
    writeln!(csv, "{}", FrameMetrics::CSV_HEADER).map_err(|e| io_failure(&csv_path, e))?;

    let bar = progress(frames);
    bar.set_message(scene.name.clone());
    let started = Instant::now();
    let mut last: Option<FrameMetrics> = None;
    let mut worst = Worst::default();
    let mut per_collider: Vec<ContactFigures> = Vec::new();
    let outcome = solver.run_frames(frames, |s, m| {
        writeln!(csv, "{}", m.csv_row())
            .map_err(|e| SolverError::Backend(format!("cannot write {}: {e}", csv_path.display())))?;
        if let Some(dir) = &args.export_obj {
            if m.frame % args.every == 0 {
                export_frame(s, &dir.join(format!("frame_{:04}.obj", m.frame)))?;
            }
        }
        worst.add(m);
        per_collider.resize(m.colliders.len(), ContactFigures::default());
        for (w, c) in per_collider.iter_mut().zip(&m.colliders) {
            *w = w.worst(*c);
        }
        last = Some(m.clone());
        bar.inc(1);
        Ok(())
    });
    bar.finish_and_clear();
    let wall_s = started.elapsed().as_secs_f64();
    csv.flush().map_err(|e| io_failure(&csv_path, e))?;

    export_frame(&mut solver, &args.out.join("final.obj"))?;
    let done = solver.frame() - u64::from(outcome.is_err());
    let steps = done * scene.substeps() as u64;
    let record = json!({
        "scene": &scene,
        "solver": solver.info(),
        "frames_requested": frames,
        "frames_completed": done,
        "outcome": match &outcome { Ok(()) => "completed".to_string(), Err(e) => e.to_string() },
        "timings": {
            "wall_s": wall_s,
            "steps": steps,
            "steps_per_s": steps as f64 / wall_s,
            "frames_per_s": done as f64 / wall_s,
        },
        "summary": worst.json(last),
        "colliders": solver.colliders().iter().enumerate().map(|(k, c)| {
            let w = per_collider.get(k).copied().unwrap_or_default();
            json!({
                "name": c.name,
                "shape": c.kind.name(),
                "response": c.contact.response.name(),
                "radius_offset_m": c.contact.offset,
                "max_point_depth_m": w.max_point_depth_m,
                "max_face_depth_m": w.max_face_depth_m,
                "max_points_inside": w.points_inside,
            })
        }).collect::<Vec<_>>(),
    });
    let json_path = args.out.join("run.json");
    std::fs::write(&json_path, serde_json::to_string_pretty(&record).expect("json"))
        .map_err(|e| io_failure(&json_path, e))?;
    outcome?;
    eprintln!(
        "{}: {} frames in {:.2} s ({:.0} steps/s); max point depth {:.3e} m, max face depth {:.3e} m; wrote {}",
        scene.name,
        done,
        wall_s,
        steps as f64 / wall_s,
        worst.point_depth,
        worst.face_depth,
        args.out.display()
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
#[derive(Default)]
struct Worst {
    point_depth: f64,
    point_depth_frame: u64,
    face_depth: f64,
    face_depth_frame: u64,
    points_inside: u64,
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
