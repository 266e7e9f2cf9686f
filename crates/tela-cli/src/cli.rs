//! Command-line arguments.

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

use tela::{Integrator, Precision, Response, Scene, SimdLevel};
use tela_render::View;

use crate::backend::Backend;
use crate::Failure;

#[derive(Parser)]
#[command(name = "tela", version, about = "Real-time mass-spring cloth with robust sphere collision")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Print a scene's size, spring counts, radius offset and stable time step as JSON.
    Info(InfoArgs),
    /// Simulate a scene, writing per-frame metrics, the final mesh and a run record.
    Run(RunArgs),
    /// Time the solver on paper-static at several resolutions.
    Bench(BenchArgs),
    /// Render chosen frames to PNG, headless; `--compare` puts the responses side by side.
    Render(RenderArgs),
    /// Open a window: orbit and zoom, pause, step, switch response and solver, drag the sphere.
    #[command(after_help = tela_render::KEY_HELP)]
    View(ViewArgs),
    /// Describe the GPU adapter the GPU backend would use, as JSON.
    GpuInfo,
    /// Rerun the paper's experiments and write a report with tables, plots, pictures and verdicts.
    Paper(crate::paper::PaperArgs),
}

/// A scene and the overrides every command accepts.
#[derive(Args, Clone)]
pub struct SceneArgs {
    /// A preset name (paper-static, paper-moving, drape-bend, drape-table, capsule-arm, slope,
    /// sphere-field, rod-sweep) or a path to a scene .toml.
    pub scene: String,
    /// Collision response of every collider (ray-sphere: of every sphere), overriding the scene's.
    #[arg(long, value_name = "reflect|ray-sphere|project")]
    pub method: Option<Response>,
    /// Integrator, overriding the scene's `solver.integrator`.
    #[arg(long, value_name = "rk4|symplectic-euler|verlet|xpbd")]
    pub integrator: Option<Integrator>,
    /// Time step in s, overriding `solver.dt_s`.
    #[arg(long, value_name = "SECONDS")]
    pub dt: Option<f64>,
    /// Steps per frame, overriding `solver.substeps`.
    #[arg(long)]
    pub substeps: Option<i64>,
    /// Switch the radius offset of every collider off (`radius_offset = false`).
    #[arg(long)]
    pub no_offset: bool,
}

impl SceneArgs {
    /// Loads the scene and applies the overrides, validating the result.
    pub fn load(&self) -> Result<Scene, Failure> {
        let mut scene = Scene::load(&self.scene)?;
        if let Some(m) = self.method {
            scene.set_response_all(m);
        }
        if let Some(i) = self.integrator {
            scene.solver.integrator = i;
        }
        if let Some(dt) = self.dt {
            scene.solver.dt_s = dt;
        }
        if let Some(s) = self.substeps {
            scene.solver.substeps = s;
        }
        if self.no_offset {
            scene.set_radius_offset_all(false);
        }
        let text = scene.to_toml();
        Ok(Scene::parse(&text, &format!("{} (with command-line overrides)", self.scene), &scene.name)?)
    }
}

#[derive(Args)]
pub struct InfoArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
}

/// `tela run SCENE --out DIR`, or `tela run --resume DIR`: the scene and its
/// overrides are the checkpoint's then, and only --frames, --checkpoint-every,
/// --threads, --simd, --backend and --precision may be given.
#[derive(Args)]
#[command(mut_arg("scene", |a| a.required(false).required_unless_present("resume").default_value("").hide_default_value(true)))]
#[command(mut_arg("method", |a| a.conflicts_with("resume")))]
#[command(mut_arg("integrator", |a| a.conflicts_with("resume")))]
#[command(mut_arg("dt", |a| a.conflicts_with("resume")))]
#[command(mut_arg("substeps", |a| a.conflicts_with("resume")))]
#[command(mut_arg("no_offset", |a| a.conflicts_with("resume")))]
pub struct RunArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Frames to simulate (default: the scene's `solver.frames`); with --resume, the run's
    /// total length (default: the length it was started with).
    #[arg(long)]
    pub frames: Option<u64>,
    /// Float type of the solver state (default: f32; with --resume, the checkpoint's).
    #[arg(long, value_name = "f32|f64")]
    pub precision: Option<Precision>,
    /// Solver: the CPU reference or the GPU compute shaders (default: cpu; with --resume, the checkpoint's).
    #[arg(long, value_enum)]
    pub backend: Option<Backend>,
    /// Output directory for metrics.csv, final.obj, run.json and checkpoint.tela.
    #[arg(long, required_unless_present = "resume", conflicts_with = "resume")]
    pub out: Option<PathBuf>,
    /// Also write one OBJ per exported frame into this directory.
    #[arg(long, value_name = "DIR", conflicts_with = "resume")]
    pub export_obj: Option<PathBuf>,
    /// Also record the run as an animation: `--export usd FILE.usda` (USD) or `--export gltf
    /// FILE.glb` (glTF), the cloth and every collider, from frame 0; repeatable.
    #[arg(long, num_args = 2, value_names = ["usd|gltf", "FILE"], action = clap::ArgAction::Append, conflicts_with = "resume")]
    pub export: Vec<String>,
    /// With --export-obj and --export: write every k-th frame.
    #[arg(long, default_value_t = 1, value_name = "K", conflicts_with = "resume")]
    pub every: u64,
    /// Run even if dt exceeds the stable estimate.
    #[arg(long, conflicts_with = "resume")]
    pub force: bool,
    /// Write checkpoint.tela into --out every K frames and at the end (atomically: a kill leaves
    /// the previous one whole). An interrupted run (SIGINT, SIGTERM) writes one in any case.
    #[arg(long, value_name = "K")]
    pub checkpoint_every: Option<u64>,
    /// Continue the run whose checkpoint.tela is in DIR, appending to its metrics.csv; on the same
    /// backend and precision the outputs are those of one uninterrupted run, bit for bit.
    #[arg(long, value_name = "DIR", conflicts_with = "scene")]
    pub resume: Option<PathBuf>,
    /// CPU worker threads (default: one per core, or TELA_THREADS); any count gives the same bits.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// SIMD level of the CPU sweeps (default: the widest this CPU runs, or TELA_SIMD); every level
    /// gives the same bits.
    #[arg(long, value_name = "sse2|avx2|avx512|neon")]
    pub simd: Option<SimdLevel>,
}

#[derive(Args)]
pub struct BenchArgs {
    /// Grid resolutions n (an n x n paper-static cloth each).
    #[arg(long, value_delimiter = ',', default_value = "32,64,128,256,512")]
    pub sizes: Vec<usize>,
    /// Benchmark this scene (a preset name or a .toml path) as it is, instead of paper-static at --sizes;
    /// with colliders, also without them, and report the cost per collider per point.
    #[arg(long, value_name = "NAME_OR_PATH")]
    pub scene: Option<String>,
    /// Frames to simulate before timing (e.g. into contact).
    #[arg(long, default_value_t = 0)]
    pub after_frames: u64,
    /// Time the scene (or each size) with face-aware contact off and on for every collider,
    /// a run of each in turn, and report the step time with faces over that without, per
    /// round (median, min, max): the rounds see the same load on a shared machine
    #[arg(long)]
    pub faces_cost: bool,
    /// Collision response of every collider (default: ray-sphere for paper-static, the scene's own with --scene).
    #[arg(long, value_name = "reflect|ray-sphere|project")]
    pub method: Option<Response>,
    #[arg(long, default_value = "rk4", value_name = "rk4|symplectic-euler|verlet|xpbd")]
    pub integrator: Integrator,
    #[arg(long, default_value = "f32", value_name = "f32|f64")]
    pub precision: Precision,
    /// Solver: the CPU reference or the GPU compute shaders.
    #[arg(long, value_enum, default_value = "cpu")]
    pub backend: Backend,
    /// CPU worker threads (default: one per core, or TELA_THREADS); any count gives the same bits.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// SIMD level of the CPU sweeps (default: the widest this CPU runs, or TELA_SIMD); every level
    /// gives the same bits.
    #[arg(long, value_name = "sse2|avx2|avx512|neon")]
    pub simd: Option<SimdLevel>,
    /// Timed runs per size (the median is reported).
    #[arg(long, default_value_t = 7)]
    pub runs: usize,
    /// Wall time of each timed run in s.
    #[arg(long, default_value_t = 0.3, value_name = "SECONDS")]
    pub seconds: f64,
    /// Write the figures as JSON to this file.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
}

#[derive(Args)]
pub struct RenderArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Frames to draw (0 is the starting state); each run is simulated once, in order.
    #[arg(long, value_delimiter = ',', default_value = "150,500,800")]
    pub frames: Vec<u64>,
    /// Camera: default, front, back, side, top, below, or EX,EY,EZ:TX,TY,TZ (eye:target in m); repeatable.
    #[arg(long, default_value = "default")]
    pub view: Vec<View>,
    /// Picture size in pixels.
    #[arg(long, default_value = "1280x720", value_parser = tela_render::parse_size)]
    pub size: (u32, u32),
    #[arg(long, value_enum, default_value = "cpu")]
    pub backend: Backend,
    #[arg(long, default_value = "f32", value_name = "f32|f64")]
    pub precision: Precision,
    /// Render each listed response and write labelled side-by-side pictures, e.g. reflect,ray-sphere.
    #[arg(long, value_delimiter = ',', value_name = "METHODS")]
    pub compare: Option<Vec<Response>>,
    /// Output directory for frame_NNNN.png (or compare_NNNN.png).
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(Args)]
pub struct ViewArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Solver at start (switch live with `b`).
    #[arg(long, value_enum, default_value = "cpu")]
    pub backend: Backend,
    #[arg(long, default_value = "f32", value_name = "f32|f64")]
    pub precision: Precision,
    /// Window size in pixels.
    #[arg(long, default_value = "1280x720")]
    pub size: String,
    /// Starting camera: default, front, back, side, top, below, or EX,EY,EZ:TX,TY,TZ.
    #[arg(long, default_value = "default")]
    pub view: View,
    /// Run this many frames, then exit (for tests and measurements).
    #[arg(long)]
    pub frames: Option<u64>,
    /// With --frames: save the window's last picture as a PNG.
    #[arg(long, value_name = "FILE")]
    pub screenshot: Option<PathBuf>,
    /// Draw as fast as possible instead of waiting for the display's refresh.
    #[arg(long)]
    pub no_vsync: bool,
    /// Print frame and simulation rates once a second.
    #[arg(long)]
    pub stats: bool,
    /// Frames per picture: real-time steps what the wall clock owes (simulated time keeps up with
    /// wall time however slow drawing is), picture steps one frame per picture.
    #[arg(long, value_enum, default_value = "real-time")]
    pub pace: Pace,
}

/// `tela view --pace`.
#[derive(Clone, Copy, ValueEnum)]
pub enum Pace {
    RealTime,
    Picture,
}

impl From<Pace> for tela_render::Pace {
    fn from(p: Pace) -> Self {
        match p {
            Pace::RealTime => tela_render::Pace::RealTime,
            Pace::Picture => tela_render::Pace::EveryPicture,
        }
    }
}
