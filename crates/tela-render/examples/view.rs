//! The live viewer on the CPU solver (the `tela view` CLI command wires the GPU solver too).
//!
//! `cargo run --release -p tela-render --example view -- [SCENE] [--frames N] [--screenshot FILE] [--size WxH] [--view V] [--no-vsync] [--f32]`
//! Under Xvfb: `xvfb-run -a -s "-screen 0 1920x1080x24" cargo run ... -- paper-static --frames 300 --no-vsync`.

use tela::BackendKind;
use tela_render::{ViewOptions, KEY_HELP};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let mut scene_name = "paper-static".to_string();
    let (mut frames, mut shot, mut size, mut v, mut vsync, mut precision) =
        (None, None, (1280, 720), tela_render::View::Default, true, tela::Precision::F64);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--frames" => frames = Some(args.next().ok_or("--frames N")?.parse()?),
            "--screenshot" => shot = Some(args.next().ok_or("--screenshot FILE")?.into()),
            "--size" => {
                let s = args.next().ok_or("--size WxH")?;
                let (w, h) = s.split_once('x').ok_or("--size WxH")?;
                size = (w.parse()?, h.parse()?);
            }
            "--view" => v = args.next().ok_or("--view NAME")?.parse()?,
            "--no-vsync" => vsync = false,
            "--f32" => precision = tela::Precision::F32,
            "--help" => {
                println!("{KEY_HELP}");
                return Ok(());
            }
            s => scene_name = s.to_string(),
        }
    }
    let scene = tela::Scene::load(&scene_name)?;
    let factory: tela_render::SolverFactory = Box::new(move |b, _| match b {
        BackendKind::Cpu => Ok(tela::Simulation::cpu(&scene, precision)),
        BackendKind::Gpu => Err("this example has the CPU solver only".into()),
    });
    let mut opts = ViewOptions::new(factory);
    opts.title = scene_name;
    opts.size = size;
    opts.view = v;
    opts.vsync = vsync;
    opts.frames = frames;
    opts.screenshot = shot;
    opts.print_stats = true;
    let r = tela_render::run_viewer(opts)?;
    println!(
        "{}: {} pictures, {} simulation frames in {:.2} s: {:.1} fps drawn, {:.1} simulation frames/s; mean step_frame {:.2} ms, mean draw {:.2} ms",
        r.adapter, r.frames_drawn, r.sim_frames, r.wall_s, r.draw_fps, r.sim_frames_per_s, r.mean_step_ms, r.mean_draw_ms
    );
    Ok(())
}
