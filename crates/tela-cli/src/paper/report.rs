//! Writes what the experiments measured: the CSVs, the plots, report.md and
//! summary.json. Every figure in report.md is formatted from the same value
//! that its CSV holds.

use plotters::prelude::SeriesLabelPosition;
use serde_json::{json, Value};
use std::fmt::Write as _;
use std::path::Path;

use tela::{Response, Scene};

use super::experiments::{Adapter, Comparison, Contact, FaceScene, Faces, Fps, GpuVsCpu, Sweep};
use super::plots::{self, Panel, Rule, Scale, Series, COLORS};
use super::settings::Settings;
use super::simulate::{Timing, Trace};
use super::table::{Cell, Table};
use super::tables;
use super::verdicts::{m, offset_of, run_means, stats, Verdict, FACE_TOL_M};
use crate::{io_failure, Failure};

/// Picture files `(frame, name)` per snapshot frame, or why none were drawn.
pub type Pictures = Result<Vec<(u64, String)>, String>;

/// Everything one invocation measured.
pub struct Results {
    pub command: String,
    pub backend: String,
    pub settings: Settings,
    pub cpu: String,
    pub threads: usize,
    pub adapter: Adapter,
    pub exp1: Comparison,
    pub exp2: Comparison,
    pub no_offset: Trace,
    pub fps: Fps,
    pub gpu: GpuVsCpu,
    pub sweep: Sweep,
    pub faces: Faces,
    /// Picture files per snapshot frame, or why none were drawn.
    pub pictures1: Pictures,
    pub pictures2: Pictures,
    /// Experiment 7's pictures `(file, what it shows)`, or why none were drawn.
    pub pictures7: Result<Vec<(String, String)>, String>,
    pub verdicts: Vec<Verdict>,
    /// Wall time of each phase, in s.
    pub phases: Vec<(String, f64)>,
    pub started_utc: String,
}

/// The files written, each with what it holds (for the report and summary.json).
pub struct Files {
    dir: std::path::PathBuf,
    pub list: Vec<(String, String)>,
}

impl Files {
    pub fn new(dir: &Path) -> Files {
        Files { dir: dir.to_path_buf(), list: Vec::new() }
    }
    fn write(&mut self, name: &str, what: &str, text: &str) -> Result<(), Failure> {
        let path = self.dir.join(name);
        std::fs::write(&path, text).map_err(|e| io_failure(&path, e))?;
        self.add(name, what);
        Ok(())
    }
    pub fn add(&mut self, name: &str, what: &str) {
        self.list.push((name.to_string(), what.to_string()));
    }
    fn table(&mut self, t: &Table, what: &str) -> Result<(), Failure> {
        self.write(&t.file, what, &t.csv())
    }
    fn plot(&mut self, name: &str, what: &str, size: (u32, u32), panels: &[Panel]) -> Result<(), Failure> {
        plots::draw(&self.dir.join(name), size, panels)?;
        self.add(name, what);
        Ok(())
    }
}

fn depth_plot(exp: &Comparison, title: &str) -> Panel {
    let mut p = Panel::new(title, "frame", "depth inside the true radius r (mm)");
    p.legend = SeriesLabelPosition::UpperLeft;
    for (k, r) in Response::PAPER.into_iter().enumerate() {
        let t = exp.trace(r);
        let pts = |f: fn(&tela::FrameMetrics) -> f64| t.metrics.iter().map(|m| (m.frame as f64, 1e3 * f(m))).collect();
        p.series.push(Series::line(format!("{} point depth", r.name()), COLORS[2 * k], pts(|m| m.max_point_depth_m)));
        p.series.push(Series::line(format!("{} face depth", r.name()), COLORS[2 * k + 1], pts(|m| m.max_face_depth_m)));
    }
    p
}

fn timing_plot(title: &str, groups: &[(&str, &Timing)]) -> Panel {
    let mut p = Panel::new(title, "last frame of the window", "frames per second (mean, bar: min to max)");
    p.legend = SeriesLabelPosition::LowerRight;
    let last = groups.iter().map(|(_, t)| t.window_s.first().map_or(0, |w| w.len()) as u64 * t.window_frames).max();
    let window = groups.iter().map(|(_, t)| t.window_frames).max().unwrap_or(1);
    p.x_range = Some((0.0, (last.unwrap_or(1) + window / 2) as f64));
    for (k, (label, t)) in groups.iter().enumerate() {
        let windows = t.window_s.first().map_or(0, |w| w.len());
        let mut s = Series::line(*label, COLORS[k], Vec::new()).with_markers();
        for w in 0..windows {
            let v: Vec<f64> = (0..t.window_s.len()).map(|r| t.fps(r, w)).collect();
            let (mean, min, max, _) = stats(&v);
            // Side by side at each window so the bars do not hide each other.
            let x = ((w as u64 + 1) * t.window_frames) as f64 * (1.0 + 0.01 * (k as f64 - 0.5));
            s.points.push((x, mean));
            s.bars.push((x, min, max));
        }
        p.series.push(s);
    }
    // Rates far apart (a CPU device's GPU path) read better on a log axis.
    let means: Vec<f64> = p.series.iter().flat_map(|s| s.points.iter().map(|q| q.1)).filter(|v| *v > 0.0).collect();
    let (lo, hi) = (means.iter().copied().fold(f64::INFINITY, f64::min), means.iter().copied().fold(0.0, f64::max));
    if hi > 10.0 * lo {
        p.y_scale = Scale::Log;
        p.y_label = "frames per second (mean, bar: min to max; log)".into();
    }
    p
}

fn sweep_plots(s: &Sweep, floor: f64) -> Vec<Panel> {
    let v = s.approach_m_s();
    let mut panels = Vec::new();
    for (title, face) in [("max point depth vs dt", false), ("max face depth vs dt", true)] {
        let mut p = Panel::new(
            format!("paper-static: {title}"),
            "time step dt (s), 2 ms of simulated time per frame",
            format!("depth inside r (m); 0 drawn at {floor:.0e}"),
        );
        p.x_scale = Scale::Log;
        p.y_scale = Scale::Log;
        p.y_floor = Some(floor);
        p.legend = SeriesLabelPosition::UpperLeft;
        for (k, r) in Response::PAPER.into_iter().enumerate() {
            let pts = s
                .of(r)
                .map(|q| (q.dt_s, if face { q.worst.max_face_depth_m } else { q.worst.max_point_depth_m }))
                .collect();
            p.series.push(Series::line(r.name(), COLORS[k], pts).with_markers());
        }
        p.rules.push(Rule {
            label: format!("stable estimate {:.2e} s", s.stable.dt_max_s),
            vertical: true,
            at: s.stable.dt_max_s,
        });
        if v > 0.0 {
            let at = s.offset_m / v;
            p.rules.push(Rule { label: format!("o / v_approach = {at:.2e} s"), vertical: true, at });
        }
        p.rules.push(Rule {
            label: format!("radius offset o = {:.2e} m", s.offset_m),
            vertical: false,
            at: s.offset_m,
        });
        panels.push(p);
    }
    panels
}

fn offset_plot(with: &Trace, without: &Trace) -> Panel {
    let mut p = Panel::new("paper-static, ray-sphere: face depth", "frame", "max face depth inside r (mm)");
    p.legend = SeriesLabelPosition::UpperLeft;
    for (k, (label, t)) in [("radius offset on", with), ("radius offset off", without)].into_iter().enumerate() {
        let pts = t.metrics.iter().map(|m| (m.frame as f64, 1e3 * m.max_face_depth_m)).collect();
        p.series.push(Series::line(label, COLORS[k + 1], pts));
    }
    p
}

/// Experiment 7: face depth of each contact over the run, one panel per scene.
fn faces_plot(sc: &FaceScene, floor: f64) -> Panel {
    let mut p = Panel::new(
        format!("{}: deepest face inside r", sc.preset),
        "frame",
        format!("max face depth inside r (m); 0 drawn at {floor:.0e}"),
    );
    p.y_scale = Scale::Log;
    p.y_floor = Some(floor);
    p.legend = SeriesLabelPosition::UpperRight;
    for (k, r) in sc.runs.iter().enumerate() {
        let pts = r.trace.metrics.iter().map(|m| (m.frame as f64, m.max_face_depth_m)).collect();
        p.series.push(Series::line(r.contact.name(), COLORS[k], pts));
    }
    p.rules.push(Rule { label: format!("tolerance {FACE_TOL_M:.0e} m"), vertical: false, at: FACE_TOL_M });
    let o = offset_of(&sc.run(Contact::Offset).trace);
    p.rules.push(Rule { label: format!("radius offset o = {o:.2e} m"), vertical: false, at: o });
    // A decade below the floor, so that a run at 0 shows as a line above the
    // axis; two above the data, room for the legend.
    let top = p.series.iter().flat_map(|s| s.points.iter().map(|q| q.1)).fold(o, f64::max);
    p.y_range = Some((floor / 10.0, 10f64.powf(top.log10().ceil() + 2.0)));
    p
}

fn date_utc() -> String {
    let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs()) as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Civil date from days since 1970-01-01 (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let mo = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(mo <= 2);
    format!("{y:04}-{mo:02}-{d:02} {:02}:{:02}:{:02} UTC", rem / 3600, rem / 60 % 60, rem % 60)
}

pub fn now_utc() -> String {
    date_utc()
}

fn scene_line(s: &Scene) -> String {
    let sp = s.sphere.as_ref();
    format!(
        "{} x {} points, {} m x {} m, {} kg, k = {} N/m, c = {} N s/m, {} at dt = {:e} s, {} steps per frame, \
         sphere r = {} m at {:?}",
        s.cloth.nx,
        s.cloth.ny,
        s.cloth.width_m,
        s.cloth.height_m,
        s.cloth.mass_kg,
        s.springs.structural.k_n_per_m,
        s.springs.structural.c_ns_per_m,
        s.solver.integrator.name(),
        s.solver.dt_s,
        s.solver.substeps,
        sp.map_or(0.0, |p| p.radius_m),
        sp.map_or([0.0; 3], |p| p.center_m)
    )
}

fn verdict_md(v: &Verdict) -> String {
    let paper = match v.agrees_with_paper {
        Some(true) => "agrees with the paper",
        Some(false) => "**differs from the paper**",
        None => "the paper has no comparable figure",
    };
    format!(
        "- <a id=\"{}\"></a>**{}: {}.** {}\n  - Paper: {}; {}.\n",
        v.id,
        v.claim,
        v.outcome.word(),
        v.statement,
        v.paper,
        paper
    )
}

/// The report being written: its files, its tables for summary.json, its Markdown.
struct Writer {
    files: Files,
    tables: serde_json::Map<String, Value>,
}

/// Plot sizes in pixels.
const WIDE: (u32, u32) = (1200, 640);
const SWEEP: (u32, u32) = (1400, 620);

impl Writer {
    /// Writes `t`'s CSV and keeps its rows for summary.json.
    fn table(&mut self, t: &Table, what: &str) -> Result<(), Failure> {
        self.files.table(t, what)?;
        self.tables.insert(t.file.clone(), tables::json(t));
        Ok(())
    }

    /// Experiments 1 and 2: tables, per-frame CSVs, the depth plot, the pictures.
    fn comparison(&mut self, k: u32, exp: &Comparison, prefix: &str, pics: &Pictures) -> Result<String, Failure> {
        let (snap, whole) = (tables::snapshots(exp, prefix), tables::whole_run(exp, prefix));
        self.table(&snap, &format!("experiment {k}: figures at the snapshot frames"))?;
        self.table(&whole, &format!("experiment {k}: worst figures over the whole run"))?;
        let mut per_frame = Vec::new();
        for resp in Response::PAPER {
            let name = format!("{prefix}_{}_{}.csv", exp.preset, resp.name());
            let what = format!("experiment {k}: every frame of {}", resp.name());
            self.files.write(&name, &what, &exp.trace(resp).csv())?;
            per_frame.push(format!("[`{name}`]({name})"));
        }
        let plot = format!("{prefix}_depth.png");
        let title = format!("{}: deepest point and face inside the sphere", exp.preset);
        self.files.plot(&plot, &format!("experiment {k}: depth over time"), WIDE, &[depth_plot(exp, &title)])?;

        let mut s = String::new();
        let _ = writeln!(s, "Scene `{}`: {}.\n", exp.preset, scene_line(&exp.reflect.scene));
        let _ = writeln!(
            s,
            "Both responses ran {} frames on the {} solver ({}; {:.1} s and {:.1} s of wall time).\n",
            exp.reflect.metrics.len(),
            exp.reflect.solver.backend,
            exp.reflect.solver.device,
            exp.reflect.wall_s,
            exp.ray_sphere.wall_s
        );
        let _ = writeln!(s, "At the snapshot frames:\n\n{}", snap.markdown());
        let _ = writeln!(s, "Over the whole run (worst frame of each figure):\n\n{}", whole.markdown());
        let _ = writeln!(s, "![depth over time]({plot})\n\n(data: {}: one row per frame)\n", per_frame.join(", "));
        match pics {
            Ok(files) => {
                for (f, name) in files {
                    let _ =
                        writeln!(s, "Frame {f} (reflect front, reflect back, ray-sphere front, ray-sphere back):\n");
                    let _ = writeln!(s, "![frame {f}]({name})\n");
                }
            }
            Err(why) => {
                let _ = writeln!(s, "Pictures were not drawn: {why}\n");
            }
        }
        Ok(s)
    }

    /// Experiment 6: ray-sphere with the radius offset on and off.
    fn offset(&mut self, r: &Results) -> Result<String, Failure> {
        let o = r.sweep.offset_m;
        let t = tables::offset(&r.exp1.ray_sphere, &r.no_offset, o);
        self.table(&t, "radius offset on vs off: worst figures")?;
        let csv = "exp6_paper-static_ray-sphere_no-offset.csv";
        self.files.write(csv, "radius offset off: every frame", &r.no_offset.csv())?;
        let plot = "exp6_offset_depth.png";
        let panel = offset_plot(&r.exp1.ray_sphere, &r.no_offset);
        self.files.plot(plot, "face depth with and without the radius offset", WIDE, &[panel])?;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "Ray-sphere on paper-static, the same {} frames, with the collision radius r + o (o = {}) and with r \
             alone:\n\n{}",
            r.no_offset.metrics.len(),
            m(o),
            t.markdown()
        );
        let with = "exp1_paper-static_ray-sphere.csv";
        let _ = writeln!(s, "![face depth with and without the offset]({plot})\n");
        let _ = writeln!(s, "(data: [`{with}`]({with}), [`{csv}`]({csv}))");
        Ok(s)
    }

    /// Experiment 7: face contact.
    fn faces(&mut self, r: &Results) -> Result<String, Failure> {
        let f = &r.faces;
        let t = tables::faces(f);
        self.table(&t, "experiment 7: face depth and cost of each contact")?;
        let rod = tables::rod_sweep(f);
        self.table(&rod, "experiment 7: rod-sweep, the rod and the curtain after the pass")?;
        let mut csvs = Vec::new();
        for sc in &f.scenes {
            for run in &sc.runs {
                let name = match run.from {
                    Some(6) => "exp6_paper-static_ray-sphere_no-offset.csv".to_string(),
                    Some(k) => format!("exp{k}_{}_ray-sphere.csv", sc.preset),
                    None => {
                        let name = format!("exp7_{}_{}.csv", sc.preset, run.contact.name().replace(" + ", "-"));
                        let what = format!("experiment 7: every frame of {}, {}", sc.preset, run.contact.name());
                        self.files.write(&name, &what, &run.trace.csv())?;
                        name
                    }
                };
                csvs.push(format!("[`{name}`]({name}) ({}, {})", sc.preset, run.contact.name()));
            }
        }
        let floor = 1e-9;
        let plot = "exp7_faces_depth.png";
        let panels: Vec<Panel> = f.scenes.iter().map(|sc| faces_plot(sc, floor)).collect();
        self.files.plot(plot, "experiment 7: face depth over time of each contact (log axis)", SWEEP, &panels)?;

        let mut s = String::new();
        let _ = writeln!(
            s,
            "The faces between the points, with three contacts (docs/physics.md §9), all with the ray-sphere \
             response: **points**, point contact with the radius offset off; **points + offset**, the paper's \
             method (experiments 1 and 2's runs); **faces**, face-aware contact (`faces = true`) with the radius \
             offset off, so the faces alone keep the cloth out and it rests on the true radius r, not on r + o. \
             The same frames as experiments 1 and 2, on the {} solver. A face is out when its depth is at most {} \
             (the face tests' tolerance). Rates are of the traced runs (per-frame metrics and read-backs \
             included), one run each: steps per second of wall time, and on the CPU solver steps per second of \
             this process's CPU time, which other load on the machine does not stretch; `cost_vs_offset` is the \
             time per step over that of points + offset, by CPU time where measured, else by wall time.\n",
            f.scenes[0].run(Contact::Faces).trace.solver.backend,
            m(FACE_TOL_M)
        );
        let _ = writeln!(s, "{}", t.markdown());
        let _ = writeln!(
            s,
            "![face depth of each contact]({plot})\n\nOn the log axis a depth of 0 is drawn at {floor:.0e} m.\n"
        );
        let _ = writeln!(s, "(data: {}: one row per frame)\n", csvs.join(", "));
        let (rod_z, points_z) = tables::rod_and_curtain_z(&f.rod.points);
        let (_, faces_z) = tables::rod_and_curtain_z(&f.rod.faces);
        let side = |z: f64| {
            if z > rod_z {
                "ahead of the rod: carried by it"
            } else {
                "behind the rod: it passed between the points"
            }
        };
        let _ = writeln!(
            s,
            "`rod-sweep` (a 1 cm capsule driven through the curtain at 10 m/s, one cell per step) at frame {}, the \
             first frame that ends after the rod stopped: its axis is at z = {} m; the curtain's furthest point is \
             at z = {} m with points only ({}) and at z = {} m with faces ({}).\n",
            f.rod.frame,
            super::table::sig4(rod_z),
            super::table::sig4(points_z),
            side(points_z),
            super::table::sig4(faces_z),
            side(faces_z)
        );
        let _ = writeln!(s, "{}", rod.markdown());
        match &r.pictures7 {
            Ok(files) => {
                for (name, what) in files {
                    let _ = writeln!(s, "![{name}]({name})\n\n{what}.\n");
                }
            }
            Err(why) => {
                let _ = writeln!(s, "Pictures were not drawn: {why}\n");
            }
        }
        Ok(s)
    }

    /// Experiment 3.
    fn fps(&mut self, f: &Fps) -> Result<String, Failure> {
        let (t, runs) = tables::fps_tables(f);
        self.table(&t, "experiment 3: frames per second per window, over the runs")?;
        self.files.table(&runs, "experiment 3: every window of every run")?;
        let groups = [("reflect", &f.reflect), ("ray-sphere", &f.ray_sphere)];
        let panel = timing_plot("paper-static: frames per second per window", &groups);
        self.files.plot("exp3_fps.png", "experiment 3: frames per second", WIDE, &[panel])?;
        let (w, tm) = (f.windows, &f.reflect);
        let mut s = String::new();
        let _ = writeln!(
            s,
            "paper-static on the {} solver: {} runs per response of {} windows of {} frames; the solver is built \
             once (not timed) and reset between runs. A frame is {} RK4 steps of {:e} s with the collision response \
             after each, plus the per-frame metrics read-back. Rates: frames/s = window frames / window wall time; \
             steps/s = frames/s x {}; particle-steps/s = steps/s x {} points.\n",
            tm.solver.backend,
            w.runs,
            w.windows,
            w.window_frames,
            tm.steps_per_frame,
            tm.dt_s,
            tm.steps_per_frame,
            tm.points
        );
        let _ = writeln!(s, "{}", t.markdown());
        let _ = writeln!(s, "![frames per second](exp3_fps.png)\n");
        let _ = writeln!(s, "(data: [`{0}`]({0}): every window of every run)", runs.file);
        Ok(s)
    }

    /// Experiment 4, or why it was skipped.
    fn gpu(&mut self, g: &GpuVsCpu) -> Result<String, Failure> {
        let g = match g {
            GpuVsCpu::Ran(g) => g,
            GpuVsCpu::Skipped(why) => return Ok(format!("Skipped: {why}.\n")),
        };
        let (t, runs) = tables::gpu_tables(g);
        self.table(&t, "experiment 4: ray-sphere CPU vs GPU per window")?;
        self.files.table(&runs, "experiment 4: every window of every run")?;
        let groups = [("cpu", &g.cpu), ("gpu", &g.gpu)];
        let panel = timing_plot("paper-static, ray-sphere: CPU vs GPU", &groups);
        self.files.plot("exp4_cpu_gpu.png", "experiment 4: CPU vs GPU frames per second", WIDE, &[panel])?;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "GPU: {} (solver set-up {:.2} s, not timed). CPU: {}.\n",
            g.gpu.solver.device, g.gpu.setup_s, g.cpu.solver.device
        );
        if let Some(why) = &g.scaled {
            let _ = writeln!(s, "**Scaled down:** {why}.\n");
        }
        if g.cpu_from_fps {
            let _ = writeln!(s, "The CPU figures are experiment 3's ray-sphere runs (the same windows).\n");
        }
        let _ = writeln!(s, "{}", t.markdown());
        let _ = writeln!(s, "![CPU vs GPU](exp4_cpu_gpu.png)\n\n(data: [`{0}`]({0}))", runs.file);
        Ok(s)
    }

    /// Experiment 5.
    fn sweep(&mut self, sw: &Sweep) -> Result<String, Failure> {
        let t = tables::sweep(sw);
        self.table(&t, "experiment 5: depth vs time step, both responses")?;
        let floor = 1e-7;
        let plot = "exp5_dt_sweep.png";
        self.files.plot(plot, "experiment 5: depth vs time step (log axes)", SWEEP, &sweep_plots(sw, floor))?;
        let smallest = sw.points.iter().map(|p| p.dt_s).fold(f64::INFINITY, f64::min);
        let mut s = String::new();
        let _ = writeln!(
            s,
            "paper-static with both responses at time steps from {smallest:.1e} s up to near the stable limit, \
             each at the same {:.0e} s of simulated time per frame (steps per frame = {:.0e} s / dt), {} frames \
             each. Reflect moves no point: a point reaching the collision radius r + o within a step stops before \
             the true sphere r only while its step |v| dt is shorter than the radius offset o = {}. The stable \
             estimate for RK4 (`tela info`) is {:.3e} s ({}).",
            sw.frame_time_s,
            sw.frame_time_s,
            sw.frames,
            m(sw.offset_m),
            sw.stable.dt_max_s,
            sw.stable.reason()
        );
        if !sw.above_stable.is_empty() {
            let _ = writeln!(s, "Left out above the estimate: dt = {:?} s.", sw.above_stable);
        }
        let _ = writeln!(s, "\n{}", t.markdown());
        let _ = writeln!(s, "![depth vs dt]({plot})\n\nOn the log axes a depth of 0 is drawn at {floor:.0e} m.");
        Ok(s)
    }
}

/// The report's opening: what ran, where, and in which mode.
fn header(r: &Results, total_s: f64) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# tela paper: the paper's experiments, rerun and judged by numbers\n");
    let _ = writeln!(
        s,
        "The paper, *Real-time Collision Response Between Cloth and Sphere Object in Unity* (J. Internet Comput. \
         Serv. 19(6), 2018), judged its experiments by eye. This report reruns them with tela and judges each claim \
         from the measured figures. Every number below comes from runs made by this invocation; the CSV named under \
         each table and plot holds the same values at full precision.\n"
    );
    let mode = if r.settings.quick {
        "quick (--quick: fewer frames and runs than the paper)"
    } else {
        "full (the paper's frames and runs)"
    };
    let _ = writeln!(s, "- Command: `{}`", r.command);
    let _ = writeln!(s, "- Started: {}; total wall time {total_s:.1} s", r.started_utc);
    let _ = writeln!(s, "- Mode: {mode}");
    let _ = writeln!(s, "- tela {}", env!("CARGO_PKG_VERSION"));
    s.push_str("\n## Machine\n\n");
    let one_thread = if r.exp1.reflect.scene.points() < tela::PARALLEL_POINTS {
        "; the 32 x 32 cloth is below the CPU solver's parallel threshold and runs on one thread"
    } else {
        ""
    };
    let (os, arch) = (std::env::consts::OS, std::env::consts::ARCH);
    let _ = writeln!(s, "- CPU: {} ({} threads available{one_thread}; {os}/{arch})", r.cpu, r.threads);
    match &r.adapter {
        Adapter::Found(a) => {
            let cpu = if r.adapter.is_cpu_device() { ": a CPU device (software Vulkan), not a GPU" } else { "" };
            let _ = writeln!(
                s,
                "- GPU adapter: {} ({} backend, driver {} {}, device type {}){cpu}",
                a.name, a.backend, a.driver, a.driver_info, a.device_type
            );
        }
        Adapter::Missing(why) => {
            let _ = writeln!(s, "- GPU adapter: none ({})", why.lines().next().unwrap_or(why));
        }
    }
    let _ = writeln!(
        s,
        "- Solvers: `--backend {}`: experiments 1, 2, 3, 5, 6 and 7 ran on the {} solver ({}); state in f32 with \
         two-float (compensated) positions and velocities, metrics computed in f64.",
        r.backend, r.exp1.reflect.solver.backend, r.exp1.reflect.solver.device
    );
    if r.settings.quick {
        s.push_str(
            "\n## Quick settings\n\nThis is a `--quick` run: every experiment ran, smaller than the paper's. \
             Its verdicts are about these runs:\n\n",
        );
        for line in r.settings.describe() {
            let _ = writeln!(s, "- {line}");
        }
    }
    s
}

/// The verdicts and how the figures behind them are measured.
fn verdicts_md(r: &Results) -> String {
    let mut s = String::from("\n## Verdicts\n\n");
    for v in &r.verdicts {
        s.push_str(&verdict_md(v));
    }
    s.push_str("\nHow the figures are measured (docs/physics.md §6), at the end of every frame, in f64 from the positions:\n\n");
    s.push_str(
        "- `max_point_depth_m`: how far the deepest mass point is inside the sphere's true radius r (0: none).\n",
    );
    s.push_str(
        "- `max_face_depth_m`: r minus the distance from the sphere's centre to the nearest point of each cloth \
         triangle, worst triangle (0 if none reaches inside).\n",
    );
    s.push_str("- `points_inside`: mass points closer to the centre than r.\n");
    let _ = writeln!(
        s,
        "- The collision radius is r + o with the radius offset o = sqrt(r^2 + l^2/2) - r = {} (l = structural rest \
         length): a point inside r + o but outside r is not a penetration.",
        m(r.sweep.offset_m)
    );
    s
}

/// Writes every file of the report into `dir` (the staging directory).
pub fn write(dir: &Path, r: &Results, total_s: f64) -> Result<Vec<(String, String)>, Failure> {
    let mut w = Writer { files: Files::new(dir), tables: serde_json::Map::new() };
    for (name, pics) in [("experiment 1", &r.pictures1), ("experiment 2", &r.pictures2)] {
        for (f, file) in pics.iter().flatten() {
            w.files.add(file, &format!("{name}: both responses at frame {f}, front and back"));
        }
    }
    for (file, what) in r.pictures7.iter().flatten() {
        w.files.add(file, &format!("experiment 7: {what}"));
    }
    let exp1 = w.comparison(1, &r.exp1, "exp1", &r.pictures1)?;
    let exp2 = w.comparison(2, &r.exp2, "exp2", &r.pictures2)?;
    let offset = w.offset(r)?;
    let fps = w.fps(&r.fps)?;
    let gpu = w.gpu(&r.gpu)?;
    let sweep = w.sweep(&r.sweep)?;
    let faces = w.faces(r)?;
    let mut wall = Table::new("wall_time.csv", &["phase", "wall_s"]);
    for (phase, secs) in &r.phases {
        wall.push(vec![Cell::text(phase.as_str()), Cell::Num(*secs)]);
    }
    w.table(&wall, "wall time of each phase")?;
    w.files.add("report.md", "this report");
    w.files.add("summary.json", "the figures and verdicts, machine-readable");

    let mut md = header(r, total_s);
    md.push_str(&verdicts_md(r));
    let sections = [
        ("Experiment 1: static sphere (paper Table 3)", exp1),
        ("Experiment 2: moving sphere (paper Table 4)", exp2),
        ("Experiment 3: frames per second of the two responses (paper Fig. 9)", fps),
        ("Experiment 4: ray-sphere on the CPU vs the GPU (paper Fig. 10)", gpu),
        ("Experiment 5: why reflect failed on the paper's static sphere (beyond the paper)", sweep),
        ("Experiment 6: the radius offset on vs off (paper section 6.2)", offset),
        ("Experiment 7: face contact keeps the faces out (beyond the paper)", faces),
    ];
    for (title, body) in sections {
        let _ = writeln!(md, "\n## {title}\n\n{body}");
    }
    let _ = writeln!(
        md,
        "\n## Wall time\n\nOn this machine, in s (total {total_s:.1} s, with writing the report):\n\n{}",
        wall.markdown()
    );
    md.push_str("\n## Files\n\n");
    for (name, what) in &w.files.list {
        let _ = writeln!(md, "- [`{name}`]({name}): {what}");
    }

    let summary = summary_json(r, total_s, Value::Object(w.tables), &w.files.list);
    let path = dir.join("summary.json");
    std::fs::write(&path, serde_json::to_string_pretty(&summary).expect("json")).map_err(|e| io_failure(&path, e))?;
    let path = dir.join("report.md");
    std::fs::write(&path, md).map_err(|e| io_failure(&path, e))?;
    Ok(w.files.list)
}

fn faces_json(r: &Results) -> Value {
    let f = &r.faces;
    let scenes: Vec<Value> = f
        .scenes
        .iter()
        .map(|sc| {
            let runs: Vec<Value> = sc
                .runs
                .iter()
                .map(|run| {
                    json!({
                        "contact": run.contact.name(),
                        "frames": run.trace.metrics.len(),
                        "radius_offset_m": offset_of(&run.trace),
                        "from_experiment": run.from,
                        "solver": run.trace.solver,
                    })
                })
                .collect();
            json!({ "scene": sc.preset, "runs": runs })
        })
        .collect();
    let pictures = match &r.pictures7 {
        Ok(list) => {
            json!({ "drawn": true, "files": list.iter().map(|(n, w)| json!({"file": n, "what": w})).collect::<Vec<_>>() })
        }
        Err(why) => json!({ "drawn": false, "reason": why }),
    };
    json!({
        "face_tolerance_m": FACE_TOL_M,
        "scenes": scenes,
        "rod_sweep_frame": f.rod.frame,
        "pictures": pictures,
    })
}

fn summary_json(r: &Results, total_s: f64, tables: Value, files: &[(String, String)]) -> Value {
    let adapter = match &r.adapter {
        Adapter::Found(a) => json!({ "found": true, "report": a, "cpu_device": r.adapter.is_cpu_device() }),
        Adapter::Missing(why) => json!({ "found": false, "error": why }),
    };
    let pics = |p: &Pictures| match p {
        Ok(list) => {
            let files: Vec<Value> = list.iter().map(|(f, n)| json!({"frame": f, "file": n})).collect();
            json!({ "drawn": true, "files": files })
        }
        Err(why) => json!({ "drawn": false, "reason": why }),
    };
    let comparison = |e: &Comparison, p: &Pictures| {
        let solver = &e.reflect.solver;
        json!({ "scene": e.preset, "frames": e.frames, "solver": solver, "pictures": pics(p) })
    };
    let gpu = match &r.gpu {
        GpuVsCpu::Ran(g) => json!({
            "ran": true,
            "windows": g.windows,
            "scaled": g.scaled,
            "cpu_from_experiment_3": g.cpu_from_fps,
            "gpu_device": g.gpu.solver.device,
            "gpu_setup_s": g.gpu.setup_s,
            "cpu_fps_mean": stats(&run_means(&g.cpu)).0,
            "gpu_fps_mean": stats(&run_means(&g.gpu)).0,
        }),
        GpuVsCpu::Skipped(why) => json!({ "ran": false, "skipped": why }),
    };
    let verdicts: serde_json::Map<String, Value> =
        r.verdicts.iter().map(|v| (v.id.to_string(), serde_json::to_value(v).expect("json"))).collect();
    json!({
        "tela_paper": 1,
        "tela_version": env!("CARGO_PKG_VERSION"),
        "command": r.command,
        "mode": if r.settings.quick { "quick" } else { "full" },
        "started_utc": r.started_utc,
        "wall_s": total_s,
        "phases_wall_s": r.phases.iter().map(|(p, s)| json!({"phase": p, "wall_s": s})).collect::<Vec<_>>(),
        "settings": r.settings,
        "machine": { "cpu": r.cpu, "threads": r.threads, "os": std::env::consts::OS, "arch": std::env::consts::ARCH },
        "adapter": adapter,
        "backend": r.backend,
        "experiments": {
            "1_static": comparison(&r.exp1, &r.pictures1),
            "2_moving": comparison(&r.exp2, &r.pictures2),
            "3_fps": { "windows": r.fps.windows, "solver": r.fps.reflect.solver },
            "4_gpu_vs_cpu": gpu,
            "5_dt_sweep": {
                "frame_time_s": r.sweep.frame_time_s,
                "frames": r.sweep.frames,
                "stable_dt_s": r.sweep.stable.dt_max_s,
                "radius_offset_m": r.sweep.offset_m,
                "above_stable_dt_s": r.sweep.above_stable,
            },
            "6_radius_offset": { "frames": r.no_offset.metrics.len() },
            "7_faces": faces_json(r),
        },
        "tables": tables,
        "verdicts": verdicts,
        "files": files.iter().map(|(n, w)| json!({"file": n, "what": w})).collect::<Vec<_>>(),
    })
}
