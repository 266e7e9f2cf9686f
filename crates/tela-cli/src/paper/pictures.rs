//! Snapshots of experiments 1 and 2 like the paper's Tables 3 and 4: at each
//! frame, both responses from the front and from the back, side by side, all
//! seen by the same cameras (framed on the scene at rest). Experiment 7's:
//! close-ups of each contact where point contact lets a face dip deepest,
//! and `rod-sweep` after the rod's pass.

use std::path::Path;

use tela::{scene_colliders, DVec3, Fabric, Response, Shape};
use tela_render::{
    compose_side_by_side, save_png, scene_bounds, Bounds, Camera, ColliderShape, ComposeStyle, Renderer, Snapshot, View,
};

use super::experiments::{Comparison, Contact, FaceScene, Faces};
use super::simulate::Trace;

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
        let name = format!("{prefix}_frame_{frame:04}.png");
        save(renderer, &panels, &dir.join(&name))?;
        files.push((frame, name));
    }
    Ok(files)
}

/// Composes labelled panels side by side into the PNG at `path`.
fn save(renderer: &Renderer, panels: &[(String, image::RgbaImage)], path: &Path) -> Result<(), String> {
    // Labels fit their panel: 8 pixels per character at `scale`.
    let longest = panels.iter().map(|(l, _)| l.len() as u32).max().unwrap_or(1).max(1);
    let (w, h) = renderer.size();
    let scale = (h / 240).max(2).min(w / (8 * longest)).max(1);
    let picture = compose_side_by_side(panels, &ComposeStyle { scale, ..ComposeStyle::default() });
    save_png(&picture, path).map_err(|e| e.to_string())
}

/// Experiment 7's pictures: file name and what it shows.
pub type Captioned = Vec<(String, String)>;

/// Structural cells between the close-up's eye and the face it looks at:
/// about five cells show across the picture (35 deg field of view).
const CLOSE_UP_CELLS: f64 = 8.0;

/// Draws experiment 7's pictures into `dir`: per paper scene, the three
/// contacts at the snapshot frame where points alone let a face dip deepest,
/// seen by one close-up camera; and `rod-sweep` with points only and with
/// faces, one picture each.
pub fn faces(renderer: &mut Renderer, f: &Faces, dir: &Path) -> Result<Captioned, String> {
    let mut files = Vec::new();
    for sc in &f.scenes {
        let (frame, depth) = picture_frame(sc)?;
        let cam = close_up(sc, frame)?;
        let mut panels = Vec::new();
        for c in Contact::ALL {
            let snap = snapshot(&sc.run(c).trace, frame)
                .ok_or_else(|| format!("{} ({}): no snapshot", sc.preset, c.name()))?;
            panels.push((format!("{}, frame {frame}", c.name()), render(renderer, snap, &cam)?));
        }
        let name = format!("exp7_{}_faces.png", sc.preset);
        save(renderer, &panels, &dir.join(&name))?;
        let what = format!(
            "Close-up of {} at frame {frame} (points, points + offset, faces), the snapshot frame where points alone \
             let a face dip deepest ({depth:.3e} m inside r), seen along the sphere's normal at that face: the \
             sphere shows through where faces are inside it",
            sc.preset
        );
        files.push((name, what));
    }
    let rod = &f.rod;
    let cam = rod_camera(&rod.points, renderer.aspect())?;
    let runs = [
        (&rod.points, "points", "points only", "rod-sweep-points.png"),
        (&rod.faces, "faces", "faces", "rod-sweep-faces.png"),
    ];
    for (t, label, with, name) in runs {
        let Some((frame, snap)) = t.snapshots.last() else {
            return Err(format!("rod-sweep ({label}) has no snapshot"));
        };
        let panel = (format!("rod-sweep: {label}, frame {frame}"), render(renderer, snap, &cam)?);
        save(renderer, &[panel], &dir.join(name))?;
        files.push((
            name.to_string(),
            format!("The rod-sweep curtain with {with} at frame {frame}, after the rod's pass"),
        ));
    }
    Ok(files)
}

fn v64(p: &[f32; 3]) -> DVec3 {
    DVec3::from_array(p.map(f64::from))
}

/// The sphere in a snapshot: centre and true radius.
fn sphere_of(snap: &Snapshot) -> Option<(DVec3, f64)> {
    snap.colliders.iter().find_map(|c| match c {
        ColliderShape::Sphere { center, radius } => Some((v64(center), *radius as f64)),
        _ => None,
    })
}

fn snapshot(t: &Trace, frame: u64) -> Option<&Snapshot> {
    t.snapshots.iter().find(|s| s.0 == frame).map(|s| &s.1)
}

/// Of the frames every contact has a snapshot of, the one where the points-only
/// run's deepest face is deepest, and that depth.
fn picture_frame(sc: &FaceScene) -> Result<(u64, f64), String> {
    let points = &sc.run(Contact::Points).trace;
    points
        .snapshots
        .iter()
        .map(|s| s.0)
        .filter(|&f| sc.runs.iter().all(|r| snapshot(&r.trace, f).is_some()))
        .filter_map(|f| points.at(f).map(|m| (f, m.max_face_depth_m)))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .ok_or_else(|| format!("{}: no frame with a snapshot of every contact", sc.preset))
}

/// A camera looking along the sphere's normal at the deepest face of the
/// points-only run at `frame`, from [`CLOSE_UP_CELLS`] cells out.
fn close_up(sc: &FaceScene, frame: u64) -> Result<Camera, String> {
    let t = &sc.run(Contact::Points).trace;
    let snap = snapshot(t, frame).ok_or_else(|| format!("{}: no snapshot at frame {frame}", sc.preset))?;
    let (c, r) = sphere_of(snap).ok_or_else(|| format!("{}: no sphere", sc.preset))?;
    let pos: Vec<DVec3> = snap.positions.iter().map(|p| v64(p) - c).collect();
    let sphere = Shape::Sphere { radius: r };
    let at = snap
        .mesh
        .triangles
        .iter()
        .map(|t| {
            let [a, b, q] = t.map(|i| pos[i as usize]);
            let (d, w) = sphere.triangle_deepest(a, b, q);
            (d, a * w[0] + b * w[1] + q * w[2])
        })
        .max_by(|x, y| x.0.total_cmp(&y.0))
        .ok_or_else(|| format!("{}: no triangle", sc.preset))?
        .1;
    let n = at.try_normalize().unwrap_or(DVec3::Y);
    let target = c + n * r;
    let spacing = Fabric::from_scene(&t.scene).structural_rest_m();
    let eye = target + n * (CLOSE_UP_CELLS * spacing);
    Ok(Camera::look_at(eye.as_vec3(), target.as_vec3()))
}

/// The three-quarter view framed on the rod at its start and at `t`'s last
/// snapshot, with a quarter of the rod's length around it: the curtain's
/// bulge fills the picture.
fn rod_camera(t: &Trace, aspect: f32) -> Result<Camera, String> {
    let snap = t.snapshots.last().map(|s| &s.1).ok_or("rod-sweep: no snapshot")?;
    let fabric = Fabric::from_scene(&t.scene);
    let start =
        Snapshot::from_fabric(&fabric, &fabric.rest_positions, &scene_colliders(&t.scene, fabric.structural_rest_m()));
    let mut b = Bounds::EMPTY;
    for s in [&start, snap] {
        for c in &s.colliders {
            if let ColliderShape::Capsule { a, b: e, .. } = c {
                let (a, e) = (v64(a).as_vec3(), v64(e).as_vec3());
                let margin = 0.25 * (e - a).length();
                b.include_sphere(a, margin);
                b.include_sphere(e, margin);
            }
        }
    }
    if b.is_empty() {
        return Err("rod-sweep: no capsule".into());
    }
    Ok(Camera::framing(View::Default, &b, aspect))
}

fn render(renderer: &mut Renderer, snap: &Snapshot, cam: &Camera) -> Result<image::RgbaImage, String> {
    renderer.render(snap, cam).map_err(|e| e.to_string())
}
