//! Verdicts: each claim judged from the measured figures, with those figures,
//! and set against what the paper said.

use serde::Serialize;
use serde_json::{json, Value};

use tela::Response;

use super::experiments::{Comparison, Contact, Faces, Fps, GpuVsCpu, Sweep};
use super::simulate::{Timing, Trace};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Outcome {
    /// The claim is true of every run it covers.
    Holds,
    /// The claim is false.
    Fails,
    /// True of some runs or to some degree, not all.
    Partly,
    /// The data cannot decide the claim: the difference is within the run-to-run
    /// spread, or it was measured on a stand-in (a GPU claim on a CPU device).
    Inconclusive,
    /// Not measured in this invocation (the statement says why).
    NotMeasured,
}

impl Outcome {
    pub fn word(self) -> &'static str {
        match self {
            Outcome::Holds => "holds",
            Outcome::Fails => "fails",
            Outcome::Partly => "partly",
            Outcome::Inconclusive => "inconclusive",
            Outcome::NotMeasured => "not measured",
        }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct Verdict {
    pub id: &'static str,
    pub claim: String,
    pub outcome: Outcome,
    /// The finding in one paragraph, with its numbers.
    pub statement: String,
    pub figures: Value,
    /// What the paper said about it.
    pub paper: &'static str,
    /// Whether our finding agrees with the paper; null where the paper said nothing comparable.
    pub agrees_with_paper: Option<bool>,
}

/// Depth in m as the verdicts write it: 4 significant digits.
pub fn m(x: f64) -> String {
    if x == 0.0 {
        "0 m".into()
    } else {
        format!("{x:.3e} m")
    }
}

fn frames_list(v: &[u64]) -> String {
    v.iter().map(|f| f.to_string()).collect::<Vec<_>>().join(", ")
}

pub struct Inputs<'a> {
    pub exp1: &'a Comparison,
    pub exp2: &'a Comparison,
    pub no_offset: &'a Trace,
    pub fps: &'a Fps,
    pub gpu: &'a GpuVsCpu,
    pub sweep: &'a Sweep,
    pub faces: &'a Faces,
    pub gpu_is_cpu_device: bool,
}

pub fn all(i: &Inputs) -> Vec<Verdict> {
    vec![
        ray_sphere_outside(i),
        reflect_moving(i.exp2),
        reflect_static_paper_dt(i.exp1),
        reflect_dt_threshold(i.sweep),
        offset_faces(i.exp1, i.no_offset),
        ray_sphere_cost(i.fps),
        gpu_vs_cpu(i.gpu, i.gpu_is_cpu_device),
        faces_outside(i.faces),
    ]
}

fn ray_sphere_outside(i: &Inputs) -> Verdict {
    let (s, mv) = (i.exp1.ray_sphere.worst(), i.exp2.ray_sphere.worst());
    let sweep_max = i.sweep.of(Response::RaySphere).map(|p| p.worst.max_point_depth_m).fold(0.0, f64::max);
    let sweep_bad: Vec<f64> =
        i.sweep.of(Response::RaySphere).filter(|p| p.worst.max_point_depth_m > 0.0).map(|p| p.dt_s).collect();
    let paper_ok = s.max_point_depth_m == 0.0 && mv.max_point_depth_m == 0.0;
    let outcome = match (paper_ok, sweep_bad.is_empty()) {
        (true, true) => Outcome::Holds,
        (false, _) => Outcome::Fails,
        (true, false) => Outcome::Partly,
    };
    let mut statement = format!(
        "Ray-sphere: max point depth {} over {} frames of paper-static and {} over {} frames of paper-moving; \
         {} over the dt sweep of experiment 5.",
        m(s.max_point_depth_m),
        s.frames,
        m(mv.max_point_depth_m),
        mv.frames,
        m(sweep_max)
    );
    if !sweep_bad.is_empty() {
        statement.push_str(&format!(
            " Points enter the sphere at dt = {} s.",
            sweep_bad.iter().map(|d| format!("{d:.3e}")).collect::<Vec<_>>().join(", ")
        ));
    }
    if !paper_ok {
        statement.push_str(" This differs from the paper, which shows method 2 never penetrating.");
    }
    Verdict {
        id: "ray_sphere_keeps_points_outside",
        claim: "ray-sphere keeps every point outside the sphere".into(),
        outcome,
        statement,
        figures: json!({
            "static_max_point_depth_m": s.max_point_depth_m,
            "static_frames": s.frames,
            "moving_max_point_depth_m": mv.max_point_depth_m,
            "moving_frames": mv.frames,
            "sweep_max_point_depth_m": sweep_max,
            "sweep_dt_with_points_inside_s": sweep_bad,
        }),
        paper: "Tables 3 and 4: the second method does not penetrate at any of the frames shown",
        agrees_with_paper: Some(paper_ok),
    }
}

/// Frames at which the paper says method 1 let the moving sphere penetrate.
const PAPER_MOVING_PENETRATION_FRAMES: [u64; 2] = [1300, 3100];

fn reflect_moving(exp2: &Comparison) -> Verdict {
    let w = exp2.reflect.worst();
    let at: Vec<(u64, f64)> =
        exp2.frames.iter().filter_map(|&f| exp2.reflect.at(f).map(|m| (f, m.max_point_depth_m))).collect();
    let outcome = if w.max_point_depth_m > 0.0 { Outcome::Holds } else { Outcome::Fails };
    let mut statement = match (w.point_depth_frame, w.first_frame_inside) {
        (Some(deepest), Some(first)) => format!(
            "Reflect on paper-moving: points enter the sphere in {} of {} frames (first at frame {first}), \
             as deep as {} at frame {deepest}; at the table's frames: {}.",
            w.frames_with_points_inside,
            w.frames,
            m(w.max_point_depth_m),
            at.iter().map(|(f, d)| format!("{} at frame {f}", m(*d))).collect::<Vec<_>>().join(", ")
        ),
        _ => format!("Reflect on paper-moving: no point enters the sphere in {} frames.", w.frames),
    };
    let checked: Vec<&(u64, f64)> = at.iter().filter(|(f, _)| PAPER_MOVING_PENETRATION_FRAMES.contains(f)).collect();
    let contradicted: Vec<u64> = checked.iter().filter(|(_, d)| *d == 0.0).map(|(f, _)| *f).collect();
    if !contradicted.is_empty() {
        statement.push_str(&format!(
            " This differs from the paper, which shows the sphere penetrating at frame {}: we find no point \
             inside there.",
            frames_list(&contradicted)
        ));
    }
    if checked.is_empty() {
        statement.push_str(" (The paper's frames 1300 and 3100 were not run: --quick.)");
    }
    let agrees = outcome == Outcome::Holds && contradicted.is_empty();
    let at_json: Vec<Value> = at.iter().map(|(f, d)| json!({"frame": f, "max_point_depth_m": d})).collect();
    Verdict {
        id: "reflect_lets_moving_sphere_through",
        claim: "reflect lets the moving sphere through".into(),
        outcome,
        statement,
        figures: json!({
            "max_point_depth_m": w.max_point_depth_m,
            "max_point_depth_frame": w.point_depth_frame,
            "frames_with_points_inside": w.frames_with_points_inside,
            "first_frame_inside": w.first_frame_inside,
            "frames": w.frames,
            "point_depth_at_frames_m": at_json,
        }),
        paper: "Table 4: with method 1 the cloth's edge folds at frame 200 and the sphere penetrates at frames \
                1300 and 3100",
        agrees_with_paper: Some(agrees),
    }
}

fn reflect_static_paper_dt(exp1: &Comparison) -> Verdict {
    let (w, ray) = (exp1.reflect.worst(), exp1.ray_sphere.worst());
    let dt = exp1.reflect.scene.solver.dt_s;
    let outcome = if w.max_point_depth_m > 0.0 { Outcome::Holds } else { Outcome::Fails };
    let mut statement = format!(
        "Reflect on paper-static at the paper's dt = {dt:e} s: max point depth {} over {} frames; faces dip at most {} \
         (ray-sphere: {}).",
        m(w.max_point_depth_m),
        w.frames,
        m(w.max_face_depth_m),
        m(ray.max_face_depth_m)
    );
    if outcome == Outcome::Fails {
        statement.push_str(&format!(
            " This differs from the paper, whose Table 3 shows method 1 penetrating the static sphere at frames 150, \
             500 and 800: at this dt the fastest point near the sphere ({:.3} m/s toward it) moves {} per step, less \
             than the {} radius offset, so reflecting its velocity stops it before it reaches the true sphere \
             (experiment 5 finds the dt where this stops holding).",
            w.max_approach_m_s,
            m(w.max_approach_m_s * dt),
            m(offset_of(&exp1.reflect))
        ));
    }
    Verdict {
        id: "reflect_static_at_paper_dt",
        claim: "reflect lets points into the static sphere at the paper's dt".into(),
        outcome,
        statement,
        figures: json!({
            "dt_s": dt,
            "frames": w.frames,
            "max_point_depth_m": w.max_point_depth_m,
            "max_face_depth_m": w.max_face_depth_m,
            "ray_sphere_max_face_depth_m": ray.max_face_depth_m,
            "approach_speed_m_s": w.max_approach_m_s,
        }),
        paper: "Table 3: with method 1 the cloth is penetrated at frames 150, 500 and 800",
        agrees_with_paper: Some(outcome == Outcome::Holds),
    }
}

/// The radius offset the trace's sphere ran with (0 where the scene switched it off).
pub fn offset_of(t: &Trace) -> f64 {
    let fabric = tela::Fabric::from_scene(&t.scene);
    tela::scene_colliders(&t.scene, fabric.structural_rest_m()).first().map_or(0.0, |c| c.contact.offset)
}

/// The largest swept dt below which reflect never let a point in, and the
/// smallest dt at which it did; `None` where there is no such dt.
pub fn reflect_threshold(points: &[(f64, f64)]) -> (Option<f64>, Option<f64>, bool) {
    let mut sorted = points.to_vec();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
    let first_fail = sorted.iter().position(|&(_, d)| d > 0.0);
    let holds_below = match first_fail {
        Some(0) => None,
        Some(k) => Some(sorted[k - 1].0),
        None => sorted.last().map(|p| p.0),
    };
    let fails_from = first_fail.map(|k| sorted[k].0);
    let monotone = first_fail.is_none_or(|k| sorted[k..].iter().all(|&(_, d)| d > 0.0));
    (holds_below, fails_from, monotone)
}

fn reflect_dt_threshold(sweep: &Sweep) -> Verdict {
    let pts: Vec<(f64, f64)> = sweep.of(Response::Reflect).map(|p| (p.dt_s, p.worst.max_point_depth_m)).collect();
    let (holds_below, fails_from, monotone) = reflect_threshold(&pts);
    let v = sweep.approach_m_s();
    let predicted = if v > 0.0 { sweep.offset_m / v } else { f64::INFINITY };
    let dt_max = pts.iter().map(|p| p.0).fold(0.0, f64::max);
    let (outcome, claim, mut statement) = match (holds_below, fails_from) {
        (Some(x), Some(y)) => (
            if monotone { Outcome::Holds } else { Outcome::Partly },
            format!("reflect holds a static sphere below dt = {x:.3e} s and fails above"),
            format!(
                "Reflect on paper-static keeps every point outside at every swept dt up to {x:.3e} s and lets points \
                 in from dt = {y:.3e} s (max point depth {} there){}.",
                m(pts.iter().find(|p| p.0 == y).map_or(0.0, |p| p.1)),
                if monotone { " and at every larger dt" } else { ", though not at every larger dt" }
            ),
        ),
        (Some(x), None) => (
            Outcome::Fails,
            format!("reflect holds a static sphere at every dt swept, up to {x:.3e} s"),
            format!("Reflect on paper-static keeps every point outside at every swept dt, up to {x:.3e} s."),
        ),
        (None, Some(y)) => (
            Outcome::Fails,
            "reflect fails on a static sphere at every dt swept".to_string(),
            format!("Reflect on paper-static lets points in already at the smallest dt swept, {y:.3e} s."),
        ),
        (None, None) => (Outcome::NotMeasured, "no time step was swept".into(), "No time step was swept.".into()),
    };
    statement.push_str(&format!(
        " Points within {:.0} cm of the sphere approach it at up to {v:.3} m/s (at the smallest dt), so one step \
         carries such a point past the {} radius offset once dt > o / v = {predicted:.3e} s. Swept: {} time steps \
         from {:.3e} s to {dt_max:.3e} s at {:.0e} s per frame; the stable estimate is {:.3e} s.",
        100.0 * super::simulate::NEAR_M,
        m(sweep.offset_m),
        pts.len(),
        pts.iter().map(|p| p.0).fold(f64::INFINITY, f64::min),
        sweep.frame_time_s,
        sweep.stable.dt_max_s
    ));
    if let (Some(x), Some(y)) = (holds_below, fails_from) {
        statement.push_str(&if predicted < x {
            format!(
                " The measured threshold (between {x:.3e} s and {y:.3e} s) is {:.1} to {:.1} times this estimate: \
                 the fastest points near the sphere do not meet it head-on, so |v| dt > o is a conservative bound.",
                x / predicted,
                y / predicted
            )
        } else if predicted > y {
            format!(
                " The measured threshold (between {x:.3e} s and {y:.3e} s) lies below this estimate: points fail \
                 before one step carries them past the offset."
            )
        } else {
            format!(" The measured threshold (between {x:.3e} s and {y:.3e} s) brackets this estimate.")
        });
    }
    Verdict {
        id: "reflect_static_dt_threshold",
        claim,
        outcome,
        statement,
        figures: json!({
            "holds_up_to_dt_s": holds_below,
            "fails_from_dt_s": fails_from,
            "fails_at_every_larger_dt": monotone,
            "approach_speed_m_s": v,
            "radius_offset_m": sweep.offset_m,
            "predicted_dt_s": predicted,
            "stable_dt_s": sweep.stable.dt_max_s,
            "swept_dt_s": pts.iter().map(|p| p.0).collect::<Vec<_>>(),
        }),
        paper: "not measured in the paper; it attributes method 1's penetration to points that move slowly",
        agrees_with_paper: None,
    }
}

fn offset_faces(exp1: &Comparison, off: &Trace) -> Verdict {
    let (with, without) = (exp1.ray_sphere.worst(), off.worst());
    let o = offset_of(&exp1.ray_sphere);
    let outcome = if with.max_face_depth_m == 0.0 {
        Outcome::Holds
    } else if with.max_face_depth_m < without.max_face_depth_m {
        Outcome::Partly
    } else {
        Outcome::Fails
    };
    let mut statement = format!(
        "Ray-sphere on paper-static over {} frames: max face depth {} with the {} radius offset, {} without it \
         (max point depth {} and {}).",
        with.frames,
        m(with.max_face_depth_m),
        m(o),
        m(without.max_face_depth_m),
        m(with.max_point_depth_m),
        m(without.max_point_depth_m)
    );
    if without.max_point_depth_m > 0.0 && without.max_point_depth_m < 1e-9 {
        statement.push_str(&format!(
            " (Without the offset ray-sphere places points exactly on r; {} is the rounding of that placement.)",
            m(without.max_point_depth_m)
        ));
    }
    match outcome {
        Outcome::Partly => statement.push_str(&format!(
            " The offset cuts the face depth {:.3} times but does not remove it: faces still dip {:.0} % of the \
             offset into the true sphere, where stretched cells are wider than the rest length the offset assumes. \
             The paper says no penetration occurs with the offset; judged by eye at this scale that is so, by the \
             numbers it is not zero.",
            without.max_face_depth_m / with.max_face_depth_m,
            100.0 * with.max_face_depth_m / o
        )),
        Outcome::Fails => {
            statement.push_str(" The offset does not reduce the face depth: this differs from the paper.")
        }
        _ => {}
    }
    Verdict {
        id: "radius_offset_keeps_faces_outside",
        claim: "the radius offset keeps faces outside".into(),
        outcome,
        statement,
        figures: json!({
            "radius_offset_m": o,
            "frames": with.frames,
            "max_face_depth_with_offset_m": with.max_face_depth_m,
            "max_face_depth_without_offset_m": without.max_face_depth_m,
            "max_point_depth_with_offset_m": with.max_point_depth_m,
            "max_point_depth_without_offset_m": without.max_point_depth_m,
        }),
        paper: "section 6.2: penetration does not occur in the low-resolution cloth thanks to the radius offset",
        agrees_with_paper: Some(outcome == Outcome::Holds),
    }
}

/// "No face inside", in m: the face tests' tolerance (crates/tela/tests/faces_common).
pub const FACE_TOL_M: f64 = 1e-6;

fn faces_outside(f: &Faces) -> Verdict {
    let mut ok = true;
    let mut points_dip = true;
    let (mut parts, mut figures) = (Vec::new(), serde_json::Map::new());
    for sc in &f.scenes {
        let w = |c| sc.run(c).trace.worst();
        let (pts, off, fc) = (w(Contact::Points), w(Contact::Offset), w(Contact::Faces));
        let above: Vec<u64> = sc
            .run(Contact::Faces)
            .trace
            .metrics
            .iter()
            .filter(|m| m.max_face_depth_m > FACE_TOL_M)
            .map(|m| m.frame)
            .collect();
        ok &= above.is_empty() && fc.max_point_depth_m == 0.0;
        points_dip &= pts.max_face_depth_m > FACE_TOL_M && off.max_face_depth_m > FACE_TOL_M;
        let (t_off, t_fc) = (&sc.run(Contact::Offset).trace, &sc.run(Contact::Faces).trace);
        let cost = super::tables::cost_vs(t_fc, t_off);
        let rates = match (super::tables::steps_per_cpu_s(t_fc), super::tables::steps_per_cpu_s(t_off)) {
            (Some(a), Some(b)) => format!("{a:.0} vs {b:.0} steps per CPU second"),
            _ => format!(
                "{:.0} vs {:.0} steps per wall second",
                super::tables::steps_per_s(t_fc),
                super::tables::steps_per_s(t_off)
            ),
        };
        let part = format!(
            "on {} over {} frames, faces (radius offset off) keep the max face depth at {} and the max point depth \
             at {}{}; point contact lets faces dip {} (offset off) and {} (with the {} offset); a step with faces \
             takes {cost:.2} times as long as with points + offset ({rates})",
            sc.preset,
            fc.frames,
            m(fc.max_face_depth_m),
            m(fc.max_point_depth_m),
            if above.is_empty() {
                String::new()
            } else {
                format!(" (above {} at {} frames, first {})", m(FACE_TOL_M), above.len(), above[0])
            },
            m(pts.max_face_depth_m),
            m(off.max_face_depth_m),
            m(offset_of(t_off)),
        );
        parts.push(part);
        figures.insert(
            sc.preset.to_string(),
            json!({
                "frames": fc.frames,
                "faces_max_face_depth_m": fc.max_face_depth_m,
                "faces_max_point_depth_m": fc.max_point_depth_m,
                "faces_frames_above_tolerance": above.len(),
                "points_max_face_depth_m": pts.max_face_depth_m,
                "offset_max_face_depth_m": off.max_face_depth_m,
                "faces_cost_vs_offset": cost,
                "faces_steps_per_s": super::tables::steps_per_s(t_fc),
                "offset_steps_per_s": super::tables::steps_per_s(t_off),
                "faces_steps_per_cpu_s": super::tables::steps_per_cpu_s(t_fc),
                "offset_steps_per_cpu_s": super::tables::steps_per_cpu_s(t_off),
            }),
        );
    }
    figures.insert("face_tolerance_m".into(), json!(FACE_TOL_M));
    let outcome = if ok { Outcome::Holds } else { Outcome::Fails };
    let mut statement = format!("Ray-sphere response: {}.", parts.join("; "));
    if ok && !points_dip {
        statement.push_str(&format!(
            " (Point contact also kept faces within {} in some run here, so that run does not show the difference.)",
            m(FACE_TOL_M)
        ));
    }
    Verdict {
        id: "faces_keep_faces_outside",
        claim: format!("face contact keeps every face outside the sphere (to {}) at every frame", m(FACE_TOL_M)),
        outcome,
        statement,
        figures: Value::Object(figures),
        paper: "not in the paper: it relies on the radius offset (section 6.2) to keep the faces out",
        agrees_with_paper: None,
    }
}

/// Mean, min, max and sample standard deviation.
pub fn stats(v: &[f64]) -> (f64, f64, f64, f64) {
    let n = v.len().max(1) as f64;
    let mean = v.iter().sum::<f64>() / n;
    let min = v.iter().copied().fold(f64::INFINITY, f64::min);
    let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let var = if v.len() > 1 { v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0) } else { 0.0 };
    (mean, min, max, var.sqrt())
}

/// Mean frames per second of each run (all its windows).
pub fn run_means(t: &Timing) -> Vec<f64> {
    t.window_s.iter().map(|w| t.window_frames as f64 * w.len() as f64 / w.iter().sum::<f64>()).collect()
}

fn ray_sphere_cost(f: &Fps) -> Verdict {
    let (re, ra) = (run_means(&f.reflect), run_means(&f.ray_sphere));
    let (mre, _, _, sre) = stats(&re);
    let (mra, _, _, sra) = stats(&ra);
    let slower = (mre - mra) / mre;
    // Twice the larger run-to-run spread: runs drift (other load, clocks) more than their standard error says.
    let noise = 2.0 * sre.max(sra) / mre;
    let outcome = if slower > noise {
        Outcome::Holds
    } else if slower < -noise {
        Outcome::Fails
    } else {
        Outcome::Inconclusive
    };
    let steps = f.reflect.steps_per_frame as f64;
    let statement = format!(
        "paper-static on the {} solver ({} runs of {} frames): reflect {mre:.2} frames/s ({:.0} steps/s), ray-sphere \
         {mra:.2} frames/s ({:.0} steps/s): ray-sphere is {:.1} % {} (run-to-run noise: +-{:.1} %). A frame here is \
         {} steps of {:e} s; the paper's 350 frames/s were measured on a GTX 1070 with its own frame.",
        f.reflect.solver.backend,
        f.windows.runs,
        f.windows.frames_per_run(),
        mre * steps,
        mra * steps,
        100.0 * slower.abs(),
        if slower >= 0.0 { "slower" } else { "faster" },
        100.0 * noise,
        f.reflect.steps_per_frame,
        f.reflect.dt_s
    );
    Verdict {
        id: "ray_sphere_cost",
        claim: "ray-sphere costs more time per frame than reflect".into(),
        outcome,
        statement,
        figures: json!({
            "reflect_fps_mean": mre,
            "ray_sphere_fps_mean": mra,
            "reflect_steps_per_s": mre * steps,
            "ray_sphere_steps_per_s": mra * steps,
            "ray_sphere_slower_fraction": slower,
            "noise_fraction": noise,
            "runs": f.windows.runs,
        }),
        paper: "Figure 9: the second method is somewhat slower than the first; both over 350 frames/s",
        agrees_with_paper: match outcome {
            Outcome::Holds => Some(true),
            Outcome::Fails => Some(false),
            _ => None,
        },
    }
}

fn gpu_vs_cpu(g: &GpuVsCpu, cpu_device: bool) -> Verdict {
    let paper = "Figure 10: method 2 on the GPU is 60 % faster than on the CPU (1.6 times)";
    match g {
        GpuVsCpu::Skipped(why) => Verdict {
            id: "gpu_vs_cpu",
            claim: "GPU is X times the CPU".into(),
            outcome: Outcome::NotMeasured,
            statement: format!("Not measured: {why}."),
            figures: json!({ "ratio": null, "skipped": why }),
            paper,
            agrees_with_paper: None,
        },
        GpuVsCpu::Ran(r) => {
            let (cpu, gpu) = (run_means(&r.cpu), run_means(&r.gpu));
            let (mc, _, _, _) = stats(&cpu);
            let (mg, _, _, _) = stats(&gpu);
            let ratio = mg / mc;
            let mut statement = format!(
                "Ray-sphere on paper-static, {} runs of {} frames: GPU `{}` {mg:.3} frames/s, CPU {mc:.3} frames/s: \
                 the GPU is {ratio:.3} times the CPU.",
                r.windows.runs,
                r.windows.frames_per_run(),
                r.gpu.solver.device,
            );
            if cpu_device {
                statement.push_str(
                    " The adapter is a CPU device (lavapipe), so this compares two ways of using this machine's CPU, \
                     not a GPU with a CPU; the paper's 1.6 times is not tested here.",
                );
            } else if ratio <= 1.0 {
                statement.push_str(" This differs from the paper, where the GPU was faster.");
            }
            Verdict {
                id: "gpu_vs_cpu",
                claim: format!("GPU is {ratio:.3} times the CPU"),
                outcome: if cpu_device {
                    Outcome::Inconclusive
                } else if ratio > 1.0 {
                    Outcome::Holds
                } else {
                    Outcome::Fails
                },
                statement,
                figures: json!({
                    "ratio": ratio,
                    "gpu_fps_mean": mg,
                    "cpu_fps_mean": mc,
                    "gpu_steps_per_s": mg * r.gpu.steps_per_frame as f64,
                    "cpu_steps_per_s": mc * r.cpu.steps_per_frame as f64,
                    "adapter_is_cpu_device": cpu_device,
                    "gpu_setup_s": r.gpu.setup_s,
                    "runs": r.windows.runs,
                    "window_frames": r.windows.window_frames,
                }),
                paper,
                agrees_with_paper: if cpu_device { None } else { Some(ratio > 1.0) },
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn threshold_is_the_last_holding_dt_before_the_first_failure() {
        let pts = [(5e-6, 0.0), (2e-4, 0.0), (5e-4, 2e-3), (1e-3, 3e-3), (1e-4, 0.0)];
        assert_eq!(reflect_threshold(&pts), (Some(2e-4), Some(5e-4), true));
        let gap = [(1e-5, 0.0), (1e-4, 1e-5), (2e-4, 0.0)];
        assert_eq!(reflect_threshold(&gap), (Some(1e-5), Some(1e-4), false));
        assert_eq!(reflect_threshold(&[(1e-5, 0.0), (1e-4, 0.0)]), (Some(1e-4), None, true));
        assert_eq!(reflect_threshold(&[(1e-5, 1e-3)]), (None, Some(1e-5), true));
    }

    #[test]
    fn stats_of_a_small_sample() {
        let (mean, min, max, sd) = stats(&[1.0, 2.0, 3.0]);
        assert_eq!((mean, min, max), (2.0, 1.0, 3.0));
        assert!((sd - 1.0).abs() < 1e-12);
    }
}
