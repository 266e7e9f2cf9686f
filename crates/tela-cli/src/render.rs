//! `tela render`: headless PNG snapshots of chosen frames, and the paper's
//! side-by-side comparison of the two responses (Tables 3 and 4).

use image::RgbaImage;
use std::path::Path;

use tela::{BackendKind, Response, Scene};
use tela_gpu::GpuBackend;
use tela_render::{
    compose_side_by_side, save_png, scene_bounds, Camera, ClothMesh, ClothSource, ColliderShape, ComposeStyle,
    GpuContext, PositionLayout, RenderOptions, Renderer, View,
};

use crate::backend::make_solver_on;
use crate::cli::RenderArgs;
use crate::run::check_stable;
use crate::Failure;

fn render_failure(e: tela_render::RenderError) -> Failure {
    Failure::Run(e.to_string())
}

/// One picture: frame, index into `--view`, image.
type Picture = (u64, usize, RgbaImage);

/// Pictures of one run of `scene`, simulated once in frame order.
fn pictures(renderer: &mut Renderer, scene: &Scene, args: &RenderArgs) -> Result<Vec<Picture>, Failure> {
    let views = &args.view;
    match BackendKind::from(args.backend) {
        BackendKind::Cpu => {
            // Checked: render_frames steps in a loop of its own; a signal stops it at a frame's end.
            let cpu = Box::new(crate::interrupt::Checked(tela::cpu_backend(scene, args.precision)));
            let mut solver = tela::Simulation::new(scene, cpu);
            let shots = renderer.render_frames(&mut solver, &args.frames, views).map_err(render_failure)?;
            let per_frame = views.len();
            Ok(shots.into_iter().enumerate().map(|(k, s)| (s.frame, k % per_frame, s.image)).collect())
        }
        BackendKind::Gpu => {
            // The solver shares the renderer's device: pictures read its position buffer in place.
            let mut solver = make_solver_on(scene, BackendKind::Gpu, args.precision, Some(renderer.gpu()))?;
            let mesh = ClothMesh::from_fabric(solver.fabric());
            let bounds = scene_bounds(solver.fabric(), solver.colliders());
            renderer.set_stage(Some(bounds));
            let cams: Vec<Camera> = views.iter().map(|&v| Camera::framing(v, &bounds, renderer.aspect())).collect();
            let mut frames = args.frames.clone();
            frames.sort_unstable();
            frames.dedup();
            let mut out = Vec::new();
            for f in frames {
                while solver.frame() < f {
                    solver.step_frame()?;
                    if crate::interrupt::requested() {
                        return Err(crate::interrupt::stop().into());
                    }
                }
                let colliders = ColliderShape::all(solver.colliders());
                let Some(gpu) = solver.backend().as_any().downcast_ref::<GpuBackend>() else {
                    return Err(Failure::Run("the GPU simulation has no GPU backend".into()));
                };
                for (vi, cam) in cams.iter().enumerate() {
                    let source = ClothSource::Buffer { buffer: gpu.position_buffers().0, layout: PositionLayout::VEC4 };
                    let img = renderer.render_source(&mesh, source, &colliders, cam).map_err(render_failure)?;
                    out.push((f, vi, img));
                }
            }
            Ok(out)
        }
    }
}

fn file_name(prefix: &str, frame: u64, view: &View, many_views: bool) -> String {
    if many_views {
        format!("{prefix}_{frame:04}_{}.png", view.name())
    } else {
        format!("{prefix}_{frame:04}.png")
    }
}

fn save(img: &RgbaImage, path: &Path) -> Result<(), Failure> {
    save_png(img, path).map_err(render_failure)?;
    println!("{}", path.display());
    Ok(())
}

/// Exits with the interrupt's code if a signal is why `e` happened.
fn unless_interrupted(e: Failure) -> Failure {
    if crate::interrupt::requested() {
        crate::interrupt::exit(
            "render: interrupted at the end of a frame, before any picture of this run was written\n  resume: \
             render keeps no checkpoint; run the command again",
        );
    }
    e
}

pub fn render(args: RenderArgs) -> Result<(), Failure> {
    crate::interrupt::install();
    let scene = args.scene.load()?;
    check_stable(&scene, &args.scene.scene)?;
    if args.frames.is_empty() || args.view.is_empty() {
        return Err(Failure::Input("--frames and --view need at least one value, e.g. --frames 150,500,800".into()));
    }
    let (w, h) = args.size;
    std::fs::create_dir_all(&args.out).map_err(|e| crate::io_failure(&args.out, e))?;
    let gpu = GpuContext::request().map_err(|e| render_failure(tela_render::RenderError::from_gpu(e)))?;
    let mut renderer = Renderer::headless_with(gpu, w, h, RenderOptions::default()).map_err(render_failure)?;
    let many_views = args.view.len() > 1;
    let Some(methods) = &args.compare else {
        for (frame, vi, img) in pictures(&mut renderer, &scene, &args).map_err(unless_interrupted)? {
            save(&img, &args.out.join(file_name("frame", frame, &args.view[vi], many_views)))?;
        }
        return Ok(());
    };
    let mut columns: Vec<(Response, Vec<Picture>)> = Vec::new();
    for &method in methods {
        let mut s = scene.clone();
        s.set_response_all(method);
        columns.push((method, pictures(&mut renderer, &s, &args).map_err(unless_interrupted)?));
    }
    let count = columns[0].1.len();
    for k in 0..count {
        let (frame, vi, _) = &columns[0].1[k];
        let panels: Vec<(String, RgbaImage)> = columns
            .iter()
            .map(|(m, pics)| (format!("{}, frame {frame}, {}", m.name(), args.view[*vi].name()), pics[k].2.clone()))
            .collect();
        let img = compose_side_by_side(&panels, &ComposeStyle::default());
        save(&img, &args.out.join(file_name("compare", *frame, &args.view[*vi], many_views)))?;
    }
    Ok(())
}
