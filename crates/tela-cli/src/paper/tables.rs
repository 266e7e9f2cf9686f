//! The tables of each experiment, built from its results. The report and
//! summary.json show these tables; their CSVs are written beside them.

use tela::Response;

use tela_render::ColliderShape;

use super::experiments::{Comparison, Contact, Faces, Fps, GpuRun, Sweep};
use super::simulate::{Timing, Trace};
use super::table::{Cell, Table};
use super::verdicts::{offset_of, run_means, stats, FACE_TOL_M};

fn opt(v: Option<u64>) -> Cell {
    v.map_or(Cell::Empty, Cell::Int)
}

/// Experiments 1 and 2 at their snapshot frames.
pub fn snapshots(exp: &Comparison, prefix: &str) -> Table {
    let mut t = Table::new(
        format!("{prefix}_snapshots.csv"),
        &["method", "frame", "max_point_depth_m", "max_face_depth_m", "points_inside"],
    );
    for r in Response::PAPER {
        for &f in &exp.frames {
            if let Some(m) = exp.trace(r).at(f) {
                t.push(vec![
                    Cell::text(r.name()),
                    Cell::Int(f),
                    Cell::Num(m.max_point_depth_m),
                    Cell::Num(m.max_face_depth_m),
                    Cell::Int(m.points_inside),
                ]);
            }
        }
    }
    t
}

const WHOLE_RUN: [&str; 9] = [
    "method",
    "frames",
    "max_point_depth_m",
    "point_depth_frame",
    "max_face_depth_m",
    "face_depth_frame",
    "max_points_inside",
    "frames_with_points_inside",
    "first_frame_inside",
];

fn whole_run_row(label: &str, t: &Trace) -> Vec<Cell> {
    let w = t.worst();
    vec![
        Cell::text(label),
        Cell::Int(w.frames),
        Cell::Num(w.max_point_depth_m),
        opt(w.point_depth_frame),
        Cell::Num(w.max_face_depth_m),
        opt(w.face_depth_frame),
        Cell::Int(w.max_points_inside),
        Cell::Int(w.frames_with_points_inside),
        opt(w.first_frame_inside),
    ]
}

/// Experiments 1 and 2 over the whole run: the worst frame of each figure.
pub fn whole_run(exp: &Comparison, prefix: &str) -> Table {
    let mut t = Table::new(format!("{prefix}_whole_run.csv"), &WHOLE_RUN);
    for r in Response::PAPER {
        t.push(whole_run_row(r.name(), exp.trace(r)));
    }
    t
}

/// Experiment 6: ray-sphere with and without the radius offset.
pub fn offset(with: &Trace, without: &Trace, offset_m: f64) -> Table {
    let mut t = Table::new(
        "exp6_radius_offset.csv",
        &[
            "radius_offset",
            "radius_offset_m",
            "frames",
            "max_point_depth_m",
            "max_face_depth_m",
            "face_depth_frame",
            "max_points_inside",
        ],
    );
    for (label, o, tr) in [("on", offset_m, with), ("off", 0.0, without)] {
        let w = tr.worst();
        t.push(vec![
            Cell::text(label),
            Cell::Num(o),
            Cell::Int(w.frames),
            Cell::Num(w.max_point_depth_m),
            Cell::Num(w.max_face_depth_m),
            opt(w.face_depth_frame),
            Cell::Int(w.max_points_inside),
        ]);
    }
    t
}

fn steps(t: &Trace) -> f64 {
    t.metrics.len() as f64 * t.scene.substeps() as f64
}

/// Steps per second of wall time of a traced run (its per-frame metrics and read-backs included).
pub fn steps_per_s(t: &Trace) -> f64 {
    steps(t) / t.wall_s
}

/// Steps per second of this process's CPU time, on the CPU solver (a GPU run's
/// CPU time is not its cost); `None` where the system does not report it.
pub fn steps_per_cpu_s(t: &Trace) -> Option<f64> {
    t.cpu_s.filter(|&s| s > 0.0 && t.solver.backend == "cpu").map(|s| steps(t) / s)
}

/// Time per step of `t` over that of `base`: by CPU time where both have it
/// (other load on the machine does not stretch it), else by wall time.
pub fn cost_vs(t: &Trace, base: &Trace) -> f64 {
    match (steps_per_cpu_s(t), steps_per_cpu_s(base)) {
        (Some(a), Some(b)) => b / a,
        _ => steps_per_s(base) / steps_per_s(t),
    }
}

/// Experiment 7: each contact on each paper scene, worst frame and cost.
pub fn faces(f: &Faces) -> Table {
    let mut t = Table::new(
        "exp7_faces.csv",
        &[
            "scene",
            "contact",
            "radius_offset_m",
            "frames",
            "max_face_depth_m",
            "face_depth_frame",
            "frames_face_above_tol",
            "max_point_depth_m",
            "max_points_inside",
            "wall_s",
            "steps_per_s",
            "cpu_s",
            "steps_per_cpu_s",
            "cost_vs_offset",
            "run",
        ],
    );
    for sc in &f.scenes {
        let base = &sc.run(Contact::Offset).trace;
        for r in &sc.runs {
            let (tr, w) = (&r.trace, r.trace.worst());
            let above = tr.metrics.iter().filter(|m| m.max_face_depth_m > FACE_TOL_M).count() as u64;
            t.push(vec![
                Cell::text(sc.preset),
                Cell::text(r.contact.name()),
                Cell::Num(offset_of(tr)),
                Cell::Int(w.frames),
                Cell::Num(w.max_face_depth_m),
                opt(w.face_depth_frame),
                Cell::Int(above),
                Cell::Num(w.max_point_depth_m),
                Cell::Int(w.max_points_inside),
                Cell::Num(tr.wall_s),
                Cell::Num(steps_per_s(tr)),
                tr.cpu_s.map_or(Cell::Empty, Cell::Num),
                steps_per_cpu_s(tr).map_or(Cell::Empty, Cell::Num),
                Cell::Num(cost_vs(tr, base)),
                r.from.map_or(Cell::Empty, |k| Cell::text(format!("experiment {k}'s"))),
            ]);
        }
    }
    t
}

/// The rod's axis and the cloth's furthest point along the rod's motion
/// (+z), in m, at a trace's last snapshot.
pub fn rod_and_curtain_z(t: &Trace) -> (f64, f64) {
    let Some((_, snap)) = t.snapshots.last() else {
        return (f64::NAN, f64::NAN);
    };
    let rod = snap.colliders.iter().find_map(|c| match c {
        ColliderShape::Capsule { a, b, .. } => Some(0.5 * (a[2] + b[2]) as f64),
        _ => None,
    });
    let cloth = snap.positions.iter().map(|p| p[2] as f64).fold(f64::NEG_INFINITY, f64::max);
    (rod.unwrap_or(f64::NAN), cloth)
}

/// Experiment 7's rod-sweep runs at the frame after the pass.
pub fn rod_sweep(f: &Faces) -> Table {
    let mut t = Table::new("exp7_rod_sweep.csv", &["contact", "frame", "rod_z_m", "cloth_max_z_m"]);
    for (label, tr) in [("points", &f.rod.points), ("faces", &f.rod.faces)] {
        let (rod, cloth) = rod_and_curtain_z(tr);
        t.push(vec![Cell::text(label), Cell::Int(f.rod.frame), Cell::Num(rod), Cell::Num(cloth)]);
    }
    t
}

/// Every window of every run (the data behind a timing plot).
pub fn timing_runs(file: &str, groups: &[(&str, &Timing)]) -> Table {
    let mut t = Table::new(
        file,
        &["solver", "run", "window", "first_frame", "last_frame", "wall_s", "frames_per_s", "steps_per_s"],
    );
    for (label, tm) in groups {
        for (r, windows) in tm.window_s.iter().enumerate() {
            for (w, &s) in windows.iter().enumerate() {
                let fps = tm.fps(r, w);
                t.push(vec![
                    Cell::text(*label),
                    Cell::Int(r as u64 + 1),
                    Cell::Int(w as u64 + 1),
                    Cell::Int(w as u64 * tm.window_frames + 1),
                    Cell::Int((w as u64 + 1) * tm.window_frames),
                    Cell::Num(s),
                    Cell::Num(fps),
                    Cell::Num(fps * tm.steps_per_frame as f64),
                ]);
            }
        }
    }
    t
}

/// Per window over the runs: mean, spread and rates; then each solver over all windows.
pub fn timing_summary(file: &str, groups: &[(&str, &Timing)]) -> Table {
    let mut t = Table::new(
        file,
        &[
            "solver",
            "window",
            "frames",
            "runs",
            "fps_mean",
            "fps_min",
            "fps_max",
            "fps_sd",
            "steps_per_s",
            "particle_steps_per_s",
        ],
    );
    for (label, tm) in groups {
        let windows = tm.window_s.first().map_or(0, |w| w.len());
        let steps = tm.steps_per_frame as f64;
        let mut row = |window: Cell, frames: String, v: &[f64]| {
            let (mean, min, max, sd) = stats(v);
            t.push(vec![
                Cell::text(*label),
                window,
                Cell::text(frames),
                Cell::Int(v.len() as u64),
                Cell::Num(mean),
                Cell::Num(min),
                Cell::Num(max),
                Cell::Num(sd),
                Cell::Num(mean * steps),
                Cell::Num(mean * steps * tm.points as f64),
            ]);
        };
        for w in 0..windows {
            let v: Vec<f64> = (0..tm.window_s.len()).map(|r| tm.fps(r, w)).collect();
            let frames = format!("{}-{}", w as u64 * tm.window_frames + 1, (w as u64 + 1) * tm.window_frames);
            row(Cell::Int(w as u64 + 1), frames, &v);
        }
        let all = run_means(tm);
        row(Cell::text("all"), format!("1-{}", windows as u64 * tm.window_frames), &all);
    }
    t
}

pub fn fps_tables(f: &Fps) -> (Table, Table) {
    let groups = [("reflect", &f.reflect), ("ray-sphere", &f.ray_sphere)];
    (timing_summary("exp3_fps.csv", &groups), timing_runs("exp3_fps_runs.csv", &groups))
}

pub fn gpu_tables(g: &GpuRun) -> (Table, Table) {
    let groups = [("cpu", &g.cpu), ("gpu", &g.gpu)];
    (timing_summary("exp4_cpu_gpu.csv", &groups), timing_runs("exp4_cpu_gpu_runs.csv", &groups))
}

/// Experiment 5: each response at each time step.
pub fn sweep(s: &Sweep) -> Table {
    let mut t = Table::new(
        "exp5_dt_sweep.csv",
        &[
            "method",
            "dt_s",
            "substeps",
            "frames",
            "max_point_depth_m",
            "point_depth_frame",
            "max_face_depth_m",
            "max_points_inside",
            "max_speed_m_s",
            "max_approach_m_s",
            "note",
        ],
    );
    for r in Response::PAPER {
        for p in s.of(r) {
            let note = match (&p.blew_up, p.from_exp1) {
                (Some(e), _) => e.clone(),
                (None, true) => "experiment 1's run".into(),
                (None, false) => String::new(),
            };
            t.push(vec![
                Cell::text(r.name()),
                Cell::Num(p.dt_s),
                Cell::Int(p.substeps as u64),
                Cell::Int(p.worst.frames),
                Cell::Num(p.worst.max_point_depth_m),
                opt(p.worst.point_depth_frame),
                Cell::Num(p.worst.max_face_depth_m),
                Cell::Int(p.worst.max_points_inside),
                Cell::Num(p.worst.max_speed_m_s),
                Cell::Num(p.worst.max_approach_m_s),
                if note.is_empty() { Cell::Empty } else { Cell::text(note) },
            ]);
        }
    }
    t
}

/// A table as JSON rows keyed by column name (numbers as numbers).
pub fn json(t: &Table) -> serde_json::Value {
    let rows: Vec<serde_json::Value> = t
        .rows
        .iter()
        .map(|row| {
            let obj: serde_json::Map<String, serde_json::Value> = t
                .columns
                .iter()
                .zip(row)
                .map(|(c, v)| {
                    let v = match v {
                        Cell::Text(s) => serde_json::Value::from(s.clone()),
                        Cell::Int(i) => serde_json::Value::from(*i),
                        Cell::Num(x) => serde_json::Value::from(*x),
                        Cell::Empty => serde_json::Value::Null,
                    };
                    (c.to_string(), v)
                })
                .collect();
            serde_json::Value::Object(obj)
        })
        .collect();
    serde_json::Value::Array(rows)
}
