//! Snapshots of experiments 1 and 2 like the paper's Tables 3 and 4: at each
//! frame, both responses from the front and from the back, side by side, all
//! seen by the same cameras (framed on the scene at rest).

use std::path::Path;

use tela::{scene_colliders, Fabric, Response};
use tela_render::{compose_side_by_side, save_png, scene_bounds, Camera, ComposeStyle, Renderer, Snapshot, View};

use super::experiments::Comparison;

/// Draws one PNG per snapshot frame of `exp` into `dir`, named
/// `{prefix}_frame_NNNN.png`; returns `(frame, file name)` of each.
pub fn draw(renderer: &mut Renderer, exp: &Comparison, prefix: &str, dir: &Path) -> Result<Vec<(u64, String)>, String> {
    let scene = &exp.reflect.scene;
    let fabric = Fabric::from_scene(scene);
    let bounds = scene_bounds(&fabric, &scene_colliders(scene, fabric.structural_rest_m()));
    let views = [View::Front, View::Back];
    let cams: Vec<Camera> = views.iter().map(|&v| Camera::framing(v, &bounds, renderer.aspect())).collect();
    let mut files = Vec::new();
    for &frame in &exp.frames {
        let mut panels = Vec::new();
        for r in Response::PAPER {
            let Some((_, snap)) = exp.trace(r).snapshots.iter().find(|(f, _)| *f == frame) else {
                return Err(format!("{} has no snapshot at frame {frame}", r.name()));
            };
            for (view, cam) in views.iter().zip(&cams) {
                let img = render(renderer, snap, cam)?;
                panels.push((format!("{}, frame {frame}, {}", r.name(), view.name()), img));
            }
        }
        // Labels fit their panel: 8 pixels per character at `scale`.
        let longest = panels.iter().map(|(l, _)| l.len() as u32).max().unwrap_or(1).max(1);
        let (w, h) = renderer.size();
        let scale = (h / 240).max(2).min(w / (8 * longest)).max(1);
        let picture = compose_side_by_side(&panels, &ComposeStyle { scale, ..ComposeStyle::default() });
        let name = format!("{prefix}_frame_{frame:04}.png");
        save_png(&picture, &dir.join(&name)).map_err(|e| e.to_string())?;
        files.push((frame, name));
    }
    Ok(files)
}

fn render(renderer: &mut Renderer, snap: &Snapshot, cam: &Camera) -> Result<image::RgbaImage, String> {
    renderer.render(snap, cam).map_err(|e| e.to_string())
}
