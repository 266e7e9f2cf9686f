//! The experiments: each runs scenes and returns what it measured; tables,
//! plots and verdicts are made from these results elsewhere.
//!
//! 1. `paper-static`, reflect vs ray-sphere, traced to the last snapshot frame.
//! 2. `paper-moving`, the same.
//! 3. Frames per second of both responses per window of frames, several runs.
//! 4. Ray-sphere on the CPU vs the GPU, the same way (scaled down on a CPU device).
//! 5. `paper-static` at time steps from the paper's up to near the stable
//!    limit, the same simulated time per frame, both responses.
//! 6. `paper-static`, ray-sphere with the radius offset switched off.
//! 7. Face contact (docs/physics.md §9): `paper-static` and `paper-moving`
//!    with points only, points and the radius offset, and faces; `rod-sweep`
//!    with points only and with faces, to the frame after the rod's pass.

use indicatif::ProgressBar;

use tela::estimate_stability as estimate;
use tela::{scene_colliders, Fabric, Motion, Response, Scene, StabilityEstimate};

use super::settings::{Settings, Windows};
use super::simulate::{time_windows, trace, Timing, Trace, Worst};
use crate::backend::Backend;
use crate::Failure;

/// What every experiment shares.
pub struct Ctx<'a> {
    pub settings: &'a Settings,
    /// The solver of experiments 1, 2, 3, 5, 6 and 7.
    pub backend: Backend,
    pub bar: &'a ProgressBar,
}

impl Ctx<'_> {
    fn phase(&self, what: &str) {
        self.bar.set_message(what.to_string());
        self.bar.suspend(|| eprintln!("paper: {what}"));
    }
}

/// A preset with the response and radius offset set, validated again.
pub fn scene_with(preset: &str, response: Response, offset: bool) -> Result<Scene, Failure> {
    let mut s = Scene::load(preset)?;
    s.collision.response = response;
    s.collision.radius_offset = offset;
    Ok(Scene::parse(&s.to_toml(), &format!("{preset} ({}, offset {offset})", response.name()), &s.name)?)
}

/// Experiments 1 and 2: one scene, both responses, traced.
pub struct Comparison {
    pub preset: &'static str,
    pub frames: Vec<u64>,
    pub reflect: Trace,
    pub ray_sphere: Trace,
}

impl Comparison {
    /// The trace of one of the paper's two methods (`project` is not one: it gets ray-sphere's).
    pub fn trace(&self, r: Response) -> &Trace {
        match r {
            Response::Reflect => &self.reflect,
            Response::RaySphere | Response::Project => &self.ray_sphere,
        }
    }
}

pub fn compare(ctx: &Ctx, preset: &'static str, frames: &[u64]) -> Result<Comparison, Failure> {
    let run_to = frames.iter().copied().max().unwrap_or(1);
    let mut traces = Vec::new();
    for r in Response::PAPER {
        ctx.phase(&format!("{preset}, {}, {run_to} frames", r.name()));
        let t = trace(&scene_with(preset, r, true)?, ctx.backend, run_to, frames, ctx.bar)?;
        if let Some(e) = &t.blew_up {
            return Err(Failure::Run(format!("{preset} with {} at the paper's settings: {e}", r.name())));
        }
        traces.push(t);
    }
    let ray_sphere = traces.pop().expect("two traces");
    let reflect = traces.pop().expect("two traces");
    Ok(Comparison { preset, frames: frames.to_vec(), reflect, ray_sphere })
}

/// Experiment 6: ray-sphere on `paper-static` without the radius offset
/// (with snapshots at experiment 1's frames, for experiment 7's pictures).
pub fn no_offset(ctx: &Ctx) -> Result<Trace, Failure> {
    let frames = ctx.settings.static_run_frames();
    ctx.phase(&format!("paper-static, ray-sphere, radius offset off, {frames} frames"));
    let scene = scene_with("paper-static", Response::RaySphere, false)?;
    let t = trace(&scene, ctx.backend, frames, &ctx.settings.static_frames, ctx.bar)?;
    if let Some(e) = &t.blew_up {
        return Err(Failure::Run(format!("paper-static without the radius offset: {e}")));
    }
    Ok(t)
}

/// Experiment 3: frames per second of both responses.
pub struct Fps {
    pub windows: Windows,
    pub reflect: Timing,
    pub ray_sphere: Timing,
}

pub fn fps(ctx: &Ctx) -> Result<Fps, Failure> {
    let w = ctx.settings.fps;
    let mut timings = Vec::new();
    for r in Response::PAPER {
        ctx.phase(&format!("timing {} on paper-static: {} runs x {} frames", r.name(), w.runs, w.frames_per_run()));
        timings.push(time_windows(&scene_with("paper-static", r, true)?, ctx.backend, w, ctx.bar)?);
    }
    let ray_sphere = timings.pop().expect("two timings");
    let reflect = timings.pop().expect("two timings");
    Ok(Fps { windows: w, reflect, ray_sphere })
}

/// The GPU adapter as the report describes it.
#[derive(Debug, Clone)]
pub enum Adapter {
    Found(tela_gpu::AdapterReport),
    Missing(String),
}

impl Adapter {
    pub fn query() -> Adapter {
        match tela_gpu::adapter_report() {
            Ok(r) => Adapter::Found(r),
            Err(e) => Adapter::Missing(e.to_string()),
        }
    }
    /// A CPU device (lavapipe / llvmpipe, SwiftShader): the shaders run on this machine's cores.
    pub fn is_cpu_device(&self) -> bool {
        matches!(self, Adapter::Found(r) if r.device_type.eq_ignore_ascii_case("cpu"))
    }
}

/// Experiment 4: ray-sphere on CPU and GPU, or why it did not run.
pub enum GpuVsCpu {
    Skipped(String),
    Ran(Box<GpuRun>),
}

pub struct GpuRun {
    pub windows: Windows,
    /// Why the windows differ from experiment 3's, if they do.
    pub scaled: Option<String>,
    pub cpu: Timing,
    /// True when the CPU timing is experiment 3's ray-sphere timing (same windows).
    pub cpu_from_fps: bool,
    pub gpu: Timing,
}

/// The windows experiment 4 will use on `adapter`, and why they are scaled, if they are.
pub fn gpu_windows(settings: &Settings, adapter: &Adapter) -> (Windows, Option<String>) {
    if adapter.is_cpu_device() {
        let w = settings.gpu_on_cpu_device;
        let name = match adapter {
            Adapter::Found(r) => r.name.clone(),
            Adapter::Missing(_) => String::new(),
        };
        let why = format!(
            "the adapter `{name}` is a CPU device (its shaders run on this machine's cores), so experiment 4 \
             runs {} runs x {} windows of {} frames instead of experiment 3's \
             {} x {} x {}, on both backends",
            w.runs, w.windows, w.window_frames, settings.fps.runs, settings.fps.windows, settings.fps.window_frames
        );
        (w, Some(why))
    } else {
        (settings.fps, None)
    }
}

pub fn gpu_vs_cpu(ctx: &Ctx, adapter: &Adapter, fps: &Fps) -> Result<GpuVsCpu, Failure> {
    if let Adapter::Missing(why) = adapter {
        return Ok(GpuVsCpu::Skipped(format!("no GPU adapter: {why}")));
    }
    let (w, scaled) = gpu_windows(ctx.settings, adapter);
    let scene = scene_with("paper-static", Response::RaySphere, true)?;
    let reuse = w == fps.windows && fps.ray_sphere.solver.backend == "cpu";
    let cpu = if reuse {
        fps.ray_sphere.clone()
    } else {
        ctx.phase(&format!("timing ray-sphere on the CPU: {} runs x {} frames", w.runs, w.frames_per_run()));
        time_windows(&scene, Backend::Cpu, w, ctx.bar)?
    };
    ctx.phase(&format!("timing ray-sphere on the GPU: {} runs x {} frames", w.runs, w.frames_per_run()));
    let gpu = time_windows(&scene, Backend::Gpu, w, ctx.bar)?;
    Ok(GpuVsCpu::Ran(Box::new(GpuRun { windows: w, scaled, cpu, cpu_from_fps: reuse, gpu })))
}

/// Experiment 5: one response at one time step.
#[derive(Debug, Clone)]
pub struct SweepPoint {
    pub response: Response,
    pub dt_s: f64,
    pub substeps: u32,
    pub worst: Worst,
    pub blew_up: Option<String>,
    /// True when this point is experiment 1's run (the same scene and frames).
    pub from_exp1: bool,
}

pub struct Sweep {
    /// Simulated time per frame, in s (the paper's 400 x 5e-6 s).
    pub frame_time_s: f64,
    pub frames: u64,
    pub stable: StabilityEstimate,
    pub offset_m: f64,
    pub points: Vec<SweepPoint>,
    /// Time steps of the settings left out because they exceed the stable estimate.
    pub above_stable: Vec<f64>,
}

impl Sweep {
    pub fn of(&self, r: Response) -> impl Iterator<Item = &SweepPoint> {
        self.points.iter().filter(move |p| p.response == r)
    }

    /// Fastest approach toward the sphere in reflect's run at the smallest dt
    /// (the most accurate), in m/s: what sets the step `|v| dt` at contact.
    pub fn approach_m_s(&self) -> f64 {
        self.of(Response::Reflect).min_by(|a, b| a.dt_s.total_cmp(&b.dt_s)).map_or(0.0, |p| p.worst.max_approach_m_s)
    }
}

pub fn dt_sweep(ctx: &Ctx, exp1: &Comparison) -> Result<Sweep, Failure> {
    let base = Scene::load("paper-static")?;
    let frame_time_s = base.solver.dt_s * base.solver.substeps as f64;
    let stable = estimate(&base, base.solver.integrator);
    let fabric = Fabric::from_scene(&base);
    let offset_m = scene_colliders(&base, fabric.structural_rest_m()).first().map_or(0.0, |c| c.contact.offset);
    let frames = ctx.settings.static_run_frames();
    let mut substeps: Vec<u32> = ctx.settings.sweep_substeps.clone();
    substeps.sort_unstable_by(|a, b| b.cmp(a));
    substeps.dedup();
    let (mut points, mut above_stable) = (Vec::new(), Vec::new());
    for &n in &substeps {
        let dt = frame_time_s / n as f64;
        if dt > stable.dt_max_s {
            above_stable.push(dt);
            continue;
        }
        for r in Response::PAPER {
            let exp1_trace = exp1.trace(r);
            let same = n as i64 == base.solver.substeps && exp1_trace.metrics.len() as u64 == frames;
            let (worst, blew_up) = if same {
                (exp1_trace.worst(), None)
            } else {
                ctx.phase(&format!("paper-static, {}, dt = {dt:.3e} s ({n} steps per frame)", r.name()));
                let mut s = scene_with("paper-static", r, true)?;
                s.solver.dt_s = dt;
                s.solver.substeps = n as i64;
                let s = Scene::parse(&s.to_toml(), &format!("paper-static at dt = {dt:e}"), "paper-static")?;
                let t = trace(&s, ctx.backend, frames, &[], ctx.bar)?;
                (t.worst(), t.blew_up)
            };
            points.push(SweepPoint { response: r, dt_s: dt, substeps: n, worst, blew_up, from_exp1: same });
        }
    }
    Ok(Sweep { frame_time_s, frames, stable, offset_m, points, above_stable })
}

/// Frames experiment 5 will simulate (the dt = 5e-6 points come from experiment 1).
pub fn sweep_frames(settings: &Settings) -> u64 {
    let base_substeps = 400;
    let runs = settings.sweep_substeps.iter().filter(|&&n| n != base_substeps).count() as u64;
    2 * runs * settings.static_run_frames()
}

/// Experiment 7: how the cloth meets the sphere (ray-sphere response throughout).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Contact {
    /// Points only, the radius offset off.
    Points,
    /// Points only with the radius offset (the paper's method, experiments 1 and 2).
    Offset,
    /// Face contact with the radius offset off: the faces alone keep the cloth out,
    /// and the cloth rests on the true radius rather than on r + o.
    Faces,
}

impl Contact {
    pub const ALL: [Contact; 3] = [Contact::Points, Contact::Offset, Contact::Faces];

    pub fn name(self) -> &'static str {
        match self {
            Contact::Points => "points",
            Contact::Offset => "points + offset",
            Contact::Faces => "faces",
        }
    }
}

/// `preset` with ray-sphere and `contact`, validated again.
pub fn contact_scene(preset: &str, contact: Contact) -> Result<Scene, Failure> {
    let mut s = scene_with(preset, Response::RaySphere, contact == Contact::Offset)?;
    s.set_faces_all(contact == Contact::Faces);
    Ok(Scene::parse(&s.to_toml(), &format!("{preset} ({})", contact.name()), &s.name)?)
}

/// One variant's run, and the experiment whose run it is, if it is reused.
pub struct ContactRun {
    pub contact: Contact,
    pub trace: Trace,
    pub from: Option<u32>,
}

/// Experiment 7 on one paper scene: every contact, in [`Contact::ALL`]'s order.
pub struct FaceScene {
    pub preset: &'static str,
    pub runs: Vec<ContactRun>,
}

impl FaceScene {
    pub fn run(&self, c: Contact) -> &ContactRun {
        self.runs.iter().find(|r| r.contact == c).expect("every contact ran")
    }
}

/// `rod-sweep` at the frame after the rod's pass, points only and with faces.
pub struct RodSweep {
    pub frame: u64,
    pub points: Trace,
    pub faces: Trace,
}

pub struct Faces {
    pub scenes: Vec<FaceScene>,
    pub rod: RodSweep,
}

/// The first frame that ends after `rod-sweep`'s rod stopped: its last key
/// time over the frame time, rounded up, plus one.
pub fn rod_sweep_frame() -> Result<u64, Failure> {
    let s = Scene::load("rod-sweep")?;
    let frame_s = s.solver.dt_s * s.solver.substeps as f64;
    let last = s.resolved_colliders().iter().find_map(|(_, c)| match &c.motion {
        Motion::Keyframes { times_s, .. } => times_s.last().copied(),
        _ => None,
    });
    let last = last.ok_or_else(|| Failure::Run("rod-sweep: its rod has no keyframes".into()))?;
    // A key time on a frame's end is reached at that frame (up to rounding of the quotient).
    Ok((last / frame_s - 1e-9).ceil().max(0.0) as u64 + 1)
}

/// Frames experiment 7 will simulate (the rest are experiments 1, 2 and 6's runs).
pub fn faces_frames(settings: &Settings) -> Result<u64, Failure> {
    Ok(settings.static_run_frames() + 2 * settings.moving_run_frames() + 2 * rod_sweep_frame()?)
}

fn traced(ctx: &Ctx, scene: &Scene, what: &str, frames: u64, snapshot_at: &[u64]) -> Result<Trace, Failure> {
    ctx.phase(&format!("{what}, {frames} frames"));
    let t = trace(scene, ctx.backend, frames, snapshot_at, ctx.bar)?;
    if let Some(e) = &t.blew_up {
        return Err(Failure::Run(format!("{what}: {e}")));
    }
    Ok(t)
}

/// Experiment 7: reuses experiment 6's run (`paper-static`, points) and
/// experiments 1 and 2's ray-sphere runs (points + offset): the same scenes
/// and frames, with snapshots at the same frames as theirs.
pub fn faces(ctx: &Ctx, exp1: &Comparison, no_offset: &Trace, exp2: &Comparison) -> Result<Faces, Failure> {
    let mut scenes = Vec::new();
    for (exp, k, points) in [(exp1, 1, Some(no_offset)), (exp2, 2, None)] {
        let frames = exp.ray_sphere.metrics.len() as u64;
        let mut runs = Vec::new();
        for c in Contact::ALL {
            let reused = match c {
                Contact::Points => points.map(|t| (t.clone(), 6)),
                Contact::Offset => Some((exp.ray_sphere.clone(), k)),
                Contact::Faces => None,
            };
            let (trace, from) = match reused {
                Some((t, k)) => (t, Some(k)),
                None => {
                    let what = format!("{}, {}", exp.preset, c.name());
                    (traced(ctx, &contact_scene(exp.preset, c)?, &what, frames, &exp.frames)?, None)
                }
            };
            runs.push(ContactRun { contact: c, trace, from });
        }
        scenes.push(FaceScene { preset: exp.preset, runs });
    }
    let frame = rod_sweep_frame()?;
    let rod = |faces: bool| {
        let mut s = Scene::load("rod-sweep")?;
        s.set_faces_all(faces);
        let what = if faces { "rod-sweep, faces" } else { "rod-sweep, points" };
        traced(ctx, &Scene::parse(&s.to_toml(), what, &s.name)?, what, frame, &[frame])
    };
    let rod = RodSweep { frame, points: rod(false)?, faces: rod(true)? };
    Ok(Faces { scenes, rod })
}
