//! The paper's Table 3 layout: the same frames for each response, side by side.
//!
//! `cargo run --release -p tela-render --example compare -- [SCENE] [FRAMES] [VIEW] [WxH] [OUT_DIR]`
//! writes `OUT_DIR/compare_0150.png`, ... (reflect | ray-sphere, labelled).

use tela_render::{compose_side_by_side, save_png, ComposeStyle, Renderer, View};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize, d: &str| a.get(i).cloned().unwrap_or_else(|| d.to_string());
    let scene = tela::Scene::load(&arg(0, "paper-static"))?;
    let frames: Vec<u64> = arg(1, "150,500,800").split(',').map(str::parse).collect::<Result<_, _>>()?;
    let view: View = arg(2, "default").parse()?;
    let (w, h) = arg(3, "640x360").split_once('x').map(|(w, h)| (w.parse(), h.parse())).ok_or("size is WxH")?;
    let out = std::path::PathBuf::from(arg(4, "/tmp/tela-compare"));
    let mut renderer = Renderer::headless(w?, h?)?;
    let mut columns = Vec::new();
    for response in tela::Response::ALL {
        let mut s = scene.clone();
        s.collision.response = response;
        let mut solver = tela::Simulation::cpu(&s, tela::Precision::F64);
        columns.push((response, renderer.render_frames(&mut solver, &frames, &[view])?));
    }
    for (k, f) in frames.iter().enumerate() {
        let panels: Vec<(String, image::RgbaImage)> =
            columns.iter().map(|(r, pics)| (format!("{}, frame {f}", r.name()), pics[k].image.clone())).collect();
        let path = out.join(format!("compare_{f:04}.png"));
        save_png(&compose_side_by_side(&panels, &ComposeStyle::default()), &path)?;
        println!("{}", path.display());
    }
    Ok(())
}
