//! Headless pictures of a scene, and the cost of one picture.
//!
//! `cargo run --release -p tela-render --example render -- SCENE FRAMES VIEWS WxH OUT_DIR [REPEATS]`
//! e.g. `... -- paper-static 0,150 front,below 1280x720 /tmp/pics 10`: writes
//! `OUT_DIR/frame_0150_front.png`, ... and, with REPEATS, times that many
//! renders of the last frame and prints the median.

use std::time::Instant;

use tela_render::{save_png, scene_bounds, Camera, Renderer, Snapshot, View};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize, d: &str| a.get(i).cloned().unwrap_or_else(|| d.to_string());
    let scene = tela::Scene::load(&arg(0, "paper-static"))?;
    let frames: Vec<u64> = arg(1, "0,150").split(',').map(str::parse).collect::<Result<_, _>>()?;
    let views: Vec<View> = arg(2, "default").split(',').map(str::parse).collect::<Result<_, _>>()?;
    let size = arg(3, "1280x720");
    let (w, h) = size.split_once('x').ok_or("size is WxH")?;
    let (w, h): (u32, u32) = (w.parse()?, h.parse()?);
    let out = std::path::PathBuf::from(arg(4, "/tmp/tela-render"));
    let repeats: usize = arg(5, "0").parse()?;

    let mut solver = tela::Simulation::cpu(&scene, tela::Precision::F64);
    let t = Instant::now();
    let mut renderer = Renderer::headless(w, h)?;
    eprintln!(
        "renderer on {} ({}x MSAA) in {:.2} s",
        renderer.gpu().describe(),
        renderer.msaa_samples(),
        t.elapsed().as_secs_f64()
    );
    let t = Instant::now();
    let pics = renderer.render_frames(&mut solver, &frames, &views)?;
    eprintln!(
        "simulated to frame {} and drew {} pictures in {:.2} s",
        solver.frame(),
        pics.len(),
        t.elapsed().as_secs_f64()
    );
    for p in &pics {
        let path = out.join(format!("frame_{:04}_{}.png", p.frame, p.view.name()));
        save_png(&p.image, &path)?;
        println!("{}", path.display());
    }
    if repeats > 0 {
        let snap = Snapshot::from_simulation(&mut solver)?;
        let bounds = scene_bounds(solver.fabric(), solver.colliders());
        let cam = Camera::framing(views[0], &bounds, w as f32 / h as f32);
        renderer.render(&snap, &cam)?; // warm-up
        let mut ms: Vec<f64> = (0..repeats)
            .map(|_| {
                let t = Instant::now();
                renderer.render(&snap, &cam).map(|_| t.elapsed().as_secs_f64() * 1e3)
            })
            .collect::<Result<_, _>>()?;
        ms.sort_by(f64::total_cmp);
        println!(
            "{w}x{h} headless picture (render + readback): median {:.1} ms, min {:.1} ms, max {:.1} ms over {repeats}",
            ms[ms.len() / 2],
            ms[0],
            ms[ms.len() - 1]
        );
    }
    Ok(())
}
