//! `tela view`: the live viewer, on either solver (a GPU solver runs on the
//! viewer's device and is drawn from its own buffers).

use tela::{BackendKind, Precision};
use tela_render::ViewOptions;

use crate::backend::make_solver_on;
use crate::cli::ViewArgs;
use crate::Failure;
use tela_render::parse_size;

pub fn view(args: ViewArgs) -> Result<(), Failure> {
    let scene = args.scene.load()?;
    crate::run::check_stable(&scene, &args.scene.scene)?;
    let precision = args.precision;
    let factory_scene = scene.clone();
    let factory: tela_render::SolverFactory = Box::new(move |kind, device| {
        // `b` switches to the GPU from an f64 CPU run: the GPU runs f32.
        let precision = if kind == BackendKind::Gpu { Precision::F32 } else { precision };
        make_solver_on(&factory_scene, kind, precision, Some(device)).map_err(|e| match e {
            Failure::Input(m) | Failure::Run(m) => m,
        })
    });
    let switch_scene = scene.clone();
    let integrator_factory: tela_render::IntegratorFactory = Box::new(move |kind, integrator, device| {
        let precision = if kind == BackendKind::Gpu { Precision::F32 } else { precision };
        let mut s = switch_scene.clone();
        s.solver.integrator = integrator;
        make_solver_on(&s, kind, precision, Some(device)).map_err(|e| match e {
            Failure::Input(m) | Failure::Run(m) => m,
        })
    });
    let mut opts = ViewOptions::new(factory);
    opts.integrator_factory = Some(integrator_factory);
    opts.title = format!("tela: {}", scene.name);
    opts.backend = args.backend.into();
    opts.size = parse_size(&args.size).map_err(Failure::Input)?;
    opts.view = args.view;
    opts.vsync = !args.no_vsync;
    opts.frames = args.frames;
    opts.screenshot = args.screenshot.clone();
    opts.print_stats = args.stats;
    opts.pace = args.pace.into();
    if args.screenshot.is_some() && args.frames.is_none() {
        return Err(Failure::Input("--screenshot needs --frames N (run N frames, save, exit)".into()));
    }
    let r = tela_render::run_viewer(opts).map_err(|e| Failure::Run(e.to_string()))?;
    eprintln!(
        "{}: {} pictures ({} from the GPU solver's buffer) and {} simulation frames in {:.2} s: {:.1} fps drawn, \
         {:.1} simulation frames/s ({:.0} steps/s, {:.3}x real time), {:.2} ms a step_frame ({:.0} % of the \
         frame's {:.2} ms of simulated time)",
        r.adapter,
        r.frames_drawn,
        r.pictures_from_gpu_buffer,
        r.sim_frames,
        r.wall_s,
        r.draw_fps,
        r.sim_frames_per_s,
        r.sim_frames_per_s * scene.substeps() as f64,
        r.sim_frames_per_s * scene.frame_s(),
        r.mean_step_ms,
        100.0 * r.mean_step_ms / (1e3 * scene.frame_s()),
        1e3 * scene.frame_s()
    );
    Ok(())
}
