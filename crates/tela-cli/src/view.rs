//! `tela view`: the live viewer, on either solver.

use tela::Precision;
use tela_render::view::{self, ViewOptions};

use crate::backend::{make_solver, Backend};
use crate::cli::ViewArgs;
use crate::render::parse_size;
use crate::Failure;

pub fn view(args: ViewArgs) -> Result<(), Failure> {
    let scene = args.scene.load()?;
    crate::run::check_stable(&scene, &args.scene.scene)?;
    let precision = args.precision;
    let factory_scene = scene.clone();
    let factory: tela_render::SolverFactory = Box::new(move |b| {
        let (backend, precision) = match b {
            tela_render::Backend::Cpu => (Backend::Cpu, precision),
            tela_render::Backend::Gpu => (Backend::Gpu, Precision::F32),
        };
        make_solver(&factory_scene, backend, precision).map_err(|e| match e {
            Failure::Input(m) | Failure::Run(m) => m,
        })
    });
    let mut opts = ViewOptions::new(factory);
    opts.title = format!("tela: {}", scene.name);
    opts.backend = match args.backend {
        Backend::Cpu => tela_render::Backend::Cpu,
        Backend::Gpu => tela_render::Backend::Gpu,
    };
    opts.size = parse_size(&args.size).map_err(Failure::Input)?;
    opts.view = args.view;
    opts.vsync = !args.no_vsync;
    opts.frames = args.frames;
    opts.screenshot = args.screenshot.clone();
    opts.print_stats = args.stats;
    if args.screenshot.is_some() && args.frames.is_none() {
        return Err(Failure::Input("--screenshot needs --frames N (run N frames, save, exit)".into()));
    }
    let r = view::run(opts).map_err(|e| Failure::Run(e.to_string()))?;
    eprintln!(
        "{}: {} pictures and {} simulation frames in {:.2} s: {:.1} fps drawn, {:.1} simulation frames/s ({:.0} steps/s)",
        r.adapter,
        r.frames_drawn,
        r.sim_frames,
        r.wall_s,
        r.draw_fps,
        r.sim_frames_per_s,
        r.sim_frames_per_s * scene.substeps() as f64
    );
    Ok(())
}
