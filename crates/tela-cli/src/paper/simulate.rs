//! The two ways the experiments run a scene: traced (every frame's metrics,
//! the fastest point, and snapshots at chosen frames) and timed (wall time of
//! each window of frames, over several runs).

use indicatif::ProgressBar;
use std::time::Instant;

use tela::{Collider, FrameMetrics, Precision, Scene, Shape, SolverError, SolverInfo};
use tela_render::Snapshot;

use crate::backend::{make_solver, Backend};
use crate::Failure;

/// Every frame of one run.
#[derive(Debug, Clone)]
pub struct Trace {
    pub scene: Scene,
    pub solver: SolverInfo,
    /// Metrics of frames 1..=n, in order.
    pub metrics: Vec<FrameMetrics>,
    /// Fastest point's speed at the end of each frame, in m/s.
    pub max_speed_m_s: Vec<f64>,
    /// Fastest approach toward the sphere's centre, `max(-v . n)`, of the points
    /// within [`NEAR_M`] of its surface at the end of each frame, in m/s (0 if none).
    pub max_approach_m_s: Vec<f64>,
    /// `(frame, state)` at each requested snapshot frame that was reached.
    pub snapshots: Vec<(u64, Snapshot)>,
    pub wall_s: f64,
    /// CPU time of this process over the run (every thread: the solver runs on
    /// its own pool), in s, where the system reports it ([`process_cpu_s`]):
    /// unlike the wall time, not stretched by other load on the machine.
    pub cpu_s: Option<f64>,
    /// Set when the state stopped being finite (the run ends there).
    pub blew_up: Option<String>,
}

/// The worst figures of a trace.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Worst {
    pub frames: u64,
    pub max_point_depth_m: f64,
    pub point_depth_frame: Option<u64>,
    pub max_face_depth_m: f64,
    pub face_depth_frame: Option<u64>,
    pub max_points_inside: u64,
    /// Frames that ended with at least one point inside the true radius.
    pub frames_with_points_inside: u64,
    pub first_frame_inside: Option<u64>,
    pub max_speed_m_s: f64,
    pub max_approach_m_s: f64,
}

impl Trace {
    /// Metrics of `frame` (1-based), if the run got there.
    pub fn at(&self, frame: u64) -> Option<&FrameMetrics> {
        frame.checked_sub(1).and_then(|i| self.metrics.get(i as usize))
    }

    pub fn worst(&self) -> Worst {
        let mut w = Worst { frames: self.metrics.len() as u64, ..Worst::default() };
        for m in &self.metrics {
            if m.max_point_depth_m > w.max_point_depth_m {
                w.max_point_depth_m = m.max_point_depth_m;
                w.point_depth_frame = Some(m.frame);
            }
            if m.max_face_depth_m > w.max_face_depth_m {
                w.max_face_depth_m = m.max_face_depth_m;
                w.face_depth_frame = Some(m.frame);
            }
            w.max_points_inside = w.max_points_inside.max(m.points_inside);
            if m.points_inside > 0 {
                w.frames_with_points_inside += 1;
                w.first_frame_inside.get_or_insert(m.frame);
            }
        }
        w.max_speed_m_s = self.max_speed_m_s.iter().copied().fold(0.0, f64::max);
        w.max_approach_m_s = self.max_approach_m_s.iter().copied().fold(0.0, f64::max);
        w
    }

    /// `tela run`'s metrics.csv columns plus the fastest point's speed.
    pub fn csv(&self) -> String {
        let mut out = format!("{},max_speed_m_s,max_approach_m_s\n", FrameMetrics::CSV_HEADER);
        for ((m, v), a) in self.metrics.iter().zip(&self.max_speed_m_s).zip(&self.max_approach_m_s) {
            out.push_str(&format!("{},{v:.6e},{a:.6e}\n", m.csv_row()));
        }
        out
    }
}

/// Points this close to the sphere's true surface count for `max_approach_m_s`, in m.
pub const NEAR_M: f64 = 0.05;

/// Fastest approach toward `sphere`'s centre of the points within [`NEAR_M`] of its surface.
fn max_approach(pos: &[[f64; 3]], vel: &[[f64; 3]], colliders: &[Collider]) -> f64 {
    let Some((center, radius)) = colliders.iter().find_map(|c| match c.shape {
        Shape::Sphere { radius } => Some((c.pose().translation, radius)),
        _ => None,
    }) else {
        return 0.0;
    };
    let mut best: f64 = 0.0;
    for (p, v) in pos.iter().zip(vel) {
        let d = [p[0] - center[0], p[1] - center[1], p[2] - center[2]];
        let dist = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        if dist > 0.0 && dist < radius + NEAR_M {
            best = best.max(-(v[0] * d[0] + v[1] * d[1] + v[2] * d[2]) / dist);
        }
    }
    best
}

/// Runs `scene` for `frames` frames on `backend`, recording every frame and
/// the state at each of `snapshot_at`. A blow-up ends the run and is recorded;
/// any other solver failure is an error.
pub fn trace(
    scene: &Scene,
    backend: Backend,
    frames: u64,
    snapshot_at: &[u64],
    bar: &ProgressBar,
) -> Result<Trace, Failure> {
    let mut solver = make_solver(scene, backend, Precision::F32)?;
    let info = solver.info();
    let mut metrics = Vec::with_capacity(frames as usize);
    let mut speeds = Vec::with_capacity(frames as usize);
    let mut approach = Vec::with_capacity(frames as usize);
    let mut snapshots = Vec::new();
    let cpu_start = process_cpu_s();
    let started = Instant::now();
    let outcome = solver.run_frames(frames, |s, m| {
        let (pos, vel) = (s.positions()?, s.velocities()?);
        speeds.push(vel.iter().map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()).fold(0.0, f64::max));
        approach.push(max_approach(&pos, &vel, s.colliders()));
        metrics.push(m.clone());
        if snapshot_at.contains(&m.frame) {
            snapshots.push((m.frame, Snapshot::from_fabric(s.fabric(), &pos, s.colliders())));
        }
        bar.inc(1);
        if crate::interrupt::requested() {
            return Err(crate::interrupt::stop());
        }
        Ok(())
    });
    let wall_s = started.elapsed().as_secs_f64();
    let cpu_s = cpu_start.zip(process_cpu_s()).map(|(a, b)| b - a);
    let blew_up = match outcome {
        Ok(()) => None,
        Err(e @ SolverError::BlowUp { .. }) => {
            bar.inc(frames.saturating_sub(metrics.len() as u64));
            Some(e.to_string().lines().next().unwrap_or("blew up").to_string())
        }
        Err(e) => return Err(e.into()),
    };
    Ok(Trace {
        scene: scene.clone(),
        solver: info,
        metrics,
        max_speed_m_s: speeds,
        max_approach_m_s: approach,
        snapshots,
        wall_s,
        cpu_s,
        blew_up,
    })
}

/// Clock ticks per second of `/proc`'s times (Linux's `USER_HZ`: 100 on x86
/// and ARM).
const USER_HZ: f64 = 100.0;

/// CPU time this process has used, user and system, in s (to 10 ms): Linux's
/// `/proc/self/stat`; `None` elsewhere.
pub fn process_cpu_s() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name (which may hold spaces, in parentheses):
    // state is field 3, utime 14 and stime 15.
    let rest: Vec<&str> = s.rsplit_once(')')?.1.split_whitespace().collect();
    let tick = |k: usize| rest.get(k - 3)?.parse::<u64>().ok();
    Some((tick(14)? + tick(15)?) as f64 / USER_HZ)
}

/// Wall times of each window of each run.
#[derive(Debug, Clone)]
pub struct Timing {
    pub solver: SolverInfo,
    /// Building the solver (device, buffers, pipelines), in s: not in the windows.
    pub setup_s: f64,
    /// `window_s[run][window]`.
    pub window_s: Vec<Vec<f64>>,
    pub window_frames: u64,
    pub steps_per_frame: u64,
    /// Time step in s.
    pub dt_s: f64,
    pub points: u64,
}

impl Timing {
    pub fn fps(&self, run: usize, window: usize) -> f64 {
        self.window_frames as f64 / self.window_s[run][window]
    }
}

/// Times `runs` runs of `windows` windows of `window_frames` frames on one
/// solver, reset between runs. A frame is the scene's substeps with collision,
/// plus the per-frame metrics read-back that [`tela::Simulation::run_frames`] does.
pub fn time_windows(
    scene: &Scene,
    backend: Backend,
    w: super::settings::Windows,
    bar: &ProgressBar,
) -> Result<Timing, Failure> {
    let t = Instant::now();
    let mut solver = make_solver(scene, backend, Precision::F32)?;
    solver.finish()?;
    let setup_s = t.elapsed().as_secs_f64();
    let info = solver.info();
    let mut window_s = Vec::with_capacity(w.runs);
    for run in 0..w.runs {
        if run > 0 {
            solver.reset()?;
        }
        let mut times = Vec::with_capacity(w.windows);
        let mut start = Instant::now();
        solver.run_frames(w.frames_per_run(), |s, m| {
            if m.frame % w.window_frames == 0 {
                s.finish()?;
                times.push(start.elapsed().as_secs_f64());
                start = Instant::now();
            }
            bar.inc(1);
            if crate::interrupt::requested() {
                return Err(crate::interrupt::stop());
            }
            Ok(())
        })?;
        window_s.push(times);
    }
    Ok(Timing {
        solver: info,
        setup_s,
        window_s,
        window_frames: w.window_frames,
        steps_per_frame: scene.substeps() as u64,
        dt_s: scene.solver.dt_s,
        points: scene.points() as u64,
    })
}
