//! [`Page`]: the engine behind the page, exported to JavaScript.
//!
//! A frame on the web:
//! 1. `step` advances the [`Simulation`] one frame (the GPU backend submits
//!    its substeps and returns), then submits the metrics reduction and maps
//!    its result ([`tela_gpu::Readback`]) and awaits it: the browser maps the
//!    buffer between tasks, so the promise resolves once the GPU is done;
//! 2. `draw` renders the cloth straight from the solver's position buffer into
//!    the canvas's current texture (tela-render's [`Renderer`], the same
//!    pictures as `tela render`), nothing read back.
//!
//! JavaScript (`www/main.js`) owns the DOM, the controls and `window.tela`,
//! and runs one operation at a time: a second `step` while one is reading
//! back is refused (both would map the same buffer).

use std::cell::{Cell, RefCell};
use std::rc::Rc;

use glam::Vec2;
use tela::{FrameMetrics, Integrator, Response, Scene, Simulation};
use tela_gpu::{GpuBackend, GpuContext, GpuOptions, KernelPath};
use tela_render::{
    scene_bounds, Camera, ClothMesh, ClothSource, ColliderShape, PositionLayout, RenderOptions, Renderer, View,
};
use wasm_bindgen::prelude::*;
use wasm_bindgen_futures::future_to_promise;
use web_sys::HtmlCanvasElement;

use crate::orbit::{cursor_ray, pick_collider, ray_on_plane, Orbit};
use crate::shared::SharedGpu;

/// Shows Rust panics in the browser's console (otherwise only "unreachable").
#[wasm_bindgen(start)]
pub fn start() {
    std::panic::set_hook(Box::new(|info| web_sys::console::error_1(&format!("tela: {info}").into())));
}

fn js_err(e: impl std::fmt::Display) -> JsValue {
    JsValue::from_str(&e.to_string())
}

/// A JSON-serialisable value as a JavaScript object.
fn to_js(v: &impl serde::Serialize) -> Result<JsValue, JsValue> {
    let text = serde_json::to_string(v).map_err(js_err)?;
    js_sys::JSON::parse(&text)
}

/// What a left press started.
#[derive(Clone, Copy)]
enum Drag {
    Orbit(Vec2),
    /// Collider `k` moves in the plane through `point` facing the camera; `grab` is
    /// the reference point's offset from where the cursor met it.
    Collider {
        k: usize,
        point: glam::Vec3,
        normal: glam::Vec3,
        grab: glam::Vec3,
    },
}

/// The simulation of one scene and everything drawn from it.
struct Run {
    sim: Simulation,
    gpu: SharedGpu,
    mesh: ClothMesh,
}

struct Live {
    ctx: GpuContext,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    view_format: wgpu::TextureFormat,
    renderer: Renderer,
    run: Run,
    path: KernelPath,
    orbit: Orbit,
    drag: Option<Drag>,
}

/// The engine of the page: one canvas, one device, one scene at a time.
#[wasm_bindgen]
pub struct Page {
    live: Rc<RefCell<Live>>,
    busy: Rc<Cell<bool>>,
}

/// Every preset as `[name, toml]` (the scene files in `scenes/`, embedded).
#[wasm_bindgen]
pub fn presets() -> Result<JsValue, JsValue> {
    to_js(&tela::PRESETS)
}

/// The integrators tela offers, by name.
#[wasm_bindgen]
pub fn integrators() -> Result<JsValue, JsValue> {
    to_js(&Integrator::ALL.iter().map(|i| i.name()).collect::<Vec<_>>())
}

/// Parses and validates scene text as the CLI does; the error names the key and the fix.
fn parse_scene(text: &str) -> Result<Scene, JsValue> {
    Scene::parse(text, "loaded", "scene").map_err(js_err)
}

fn kernel_path(name: &str) -> Result<KernelPath, JsValue> {
    name.parse::<KernelPath>().map_err(js_err)
}

async fn build_run(scene: &Scene, ctx: &GpuContext, path: KernelPath) -> Result<Run, JsValue> {
    let backend = GpuBackend::with_context_async(scene, ctx.clone(), GpuOptions { path }).await.map_err(js_err)?;
    let gpu = SharedGpu::new(backend);
    let sim = Simulation::new(scene, Box::new(gpu.clone()));
    let mesh = ClothMesh::from_fabric(sim.fabric());
    Ok(Run { sim, gpu, mesh })
}

impl Live {
    /// Frames the scene: the floor's stage and the camera.
    fn frame_scene(&mut self) {
        let bounds = scene_bounds(self.run.sim.fabric(), self.run.sim.colliders());
        self.renderer.set_stage(Some(bounds));
        self.orbit = Orbit::from_camera(&Camera::framing(View::Default, &bounds, self.renderer.aspect()));
    }

    fn size(&self) -> (u32, u32) {
        (self.config.width, self.config.height)
    }
}

#[wasm_bindgen]
impl Page {
    /// Opens the WebGPU device, the canvas's surface and the scene `toml` on
    /// kernel path `path` (`auto`, `per-stage` or `fused`).
    pub async fn create(canvas: HtmlCanvasElement, toml: String, path: String) -> Result<Page, JsValue> {
        let scene = parse_scene(&toml)?;
        let path = kernel_path(&path)?;
        let (w, h) = (canvas.width().max(1), canvas.height().max(1));
        let ctx = GpuContext::request_async().await.map_err(js_err)?;
        let surface = ctx.instance.create_surface(wgpu::SurfaceTarget::Canvas(canvas)).map_err(js_err)?;
        let caps = surface.get_capabilities(&ctx.adapter);
        let format = *caps.formats.first().ok_or_else(|| js_err("the canvas offers no texture format"))?;
        // Shading is linear: draw through an sRGB view of the canvas's texture.
        let view_format = format.add_srgb_suffix();
        let config = wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            format,
            width: w,
            height: h,
            present_mode: wgpu::PresentMode::Fifo,
            desired_maximum_frame_latency: 2,
            alpha_mode: caps.alpha_modes.first().copied().unwrap_or(wgpu::CompositeAlphaMode::Auto),
            view_formats: if view_format == format { vec![] } else { vec![view_format] },
            color_space: wgpu::SurfaceColorSpace::Auto,
        };
        surface.configure(&ctx.device, &config);
        let renderer =
            Renderer::for_target(ctx.clone(), view_format, w, h, RenderOptions::default()).map_err(js_err)?;
        let run = build_run(&scene, &ctx, path).await?;
        let orbit = Orbit { target: glam::Vec3::ZERO, distance: 1.0, azimuth: 0.0, elevation: 0.0 };
        let mut live = Live { ctx, surface, config, view_format, renderer, run, path, orbit, drag: None };
        live.frame_scene();
        Ok(Page { live: Rc::new(RefCell::new(live)), busy: Rc::new(Cell::new(false)) })
    }

    /// Replaces the scene with `toml` (validated first: the promise rejects
    /// with the key and the fix) and starts it at frame 0.
    #[wasm_bindgen(js_name = loadScene)]
    pub fn load_scene(&self, toml: String) -> js_sys::Promise {
        let scene = parse_scene(&toml);
        self.rebuild(scene)
    }

    /// Restarts the scene with integrator `name` (one of [`integrators`]).
    #[wasm_bindgen(js_name = setIntegrator)]
    pub fn set_integrator(&self, name: String) -> js_sys::Promise {
        let scene = name.parse::<Integrator>().map_err(js_err).and_then(|i| {
            let mut s = self.live.borrow().run.sim.scene().clone();
            s.solver.integrator = i;
            s.validate().map_err(|i| js_err(format!("key `{}`: {}\n  fix: {}", i.key, i.problem, i.fix)))?;
            Ok(s)
        });
        self.rebuild(scene)
    }

    fn rebuild(&self, scene: Result<Scene, JsValue>) -> js_sys::Promise {
        let (live, busy) = (self.live.clone(), self.busy.clone());
        future_to_promise(async move {
            let scene = scene?;
            let _guard = Busy::take(&busy)?;
            let (ctx, path) = {
                let l = live.borrow();
                (l.ctx.clone(), l.path)
            };
            let run = build_run(&scene, &ctx, path).await?;
            let mut l = live.borrow_mut();
            l.run = run;
            l.drag = None;
            l.frame_scene();
            Ok(JsValue::UNDEFINED)
        })
    }

    /// Steps `frames` frames, reading the GPU's metrics after each (a blow-up
    /// stops the run, as `Simulation::run_frames` does); resolves with the
    /// last frame's metrics (`tela::FrameMetrics` as an object).
    pub fn step(&self, frames: u32) -> js_sys::Promise {
        let (live, busy) = (self.live.clone(), self.busy.clone());
        future_to_promise(async move {
            let _guard = Busy::take(&busy)?;
            let mut last = FrameMetrics::default();
            for _ in 0..frames {
                let (readback, frame, time_s) = {
                    let mut l = live.borrow_mut();
                    let run = &mut l.run;
                    run.sim.step_frame().map_err(js_err)?;
                    let at: Vec<_> = run.sim.colliders().iter().map(|c| c.at()).collect();
                    let rb = run.gpu.lock().metrics_readback(&at).map_err(js_err)?;
                    (rb, run.sim.frame(), run.sim.time_s())
                };
                let mut m = readback.read().await.map_err(js_err)?;
                m.frame = frame;
                m.time_s = time_s;
                tela::check_blow_up(&m).map_err(js_err)?;
                last = m;
            }
            if frames == 0 {
                let readback = {
                    let l = live.borrow();
                    let at: Vec<_> = l.run.sim.colliders().iter().map(|c| c.at()).collect();
                    let rb = l.run.gpu.lock().metrics_readback(&at).map_err(js_err)?;
                    rb
                };
                last = readback.read().await.map_err(js_err)?;
                let l = live.borrow();
                (last.frame, last.time_s) = (l.run.sim.frame(), l.run.sim.time_s());
            }
            to_js(&last)
        })
    }

    /// The positions (hi + lo, rounded to f32), `[x0, y0, z0, x1, ...]` in m, row-major.
    pub fn positions(&self) -> js_sys::Promise {
        let (live, busy) = (self.live.clone(), self.busy.clone());
        future_to_promise(async move {
            let _guard = Busy::take(&busy)?;
            let readback = live.borrow().run.gpu.lock().positions_readback().map_err(js_err)?;
            let p = readback.read().await.map_err(js_err)?;
            let flat: Vec<f32> = p.iter().flat_map(|q| q.map(|x| x as f32)).collect();
            Ok(js_sys::Float32Array::from(flat.as_slice()).into())
        })
    }

    /// Draws the current state into the canvas.
    pub fn draw(&self) -> Result<(), JsValue> {
        let mut guard = self.live.borrow_mut();
        let l = &mut *guard;
        let frame = match l.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t) | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => return Ok(()),
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                l.surface.configure(&l.ctx.device, &l.config);
                return Ok(());
            }
            wgpu::CurrentSurfaceTexture::Validation => return Err(js_err("the canvas texture failed validation")),
        };
        let view = frame
            .texture
            .create_view(&wgpu::TextureViewDescriptor { format: Some(l.view_format), ..Default::default() });
        let camera = l.orbit.camera();
        let colliders = ColliderShape::all(l.run.sim.colliders());
        let buffer = l.run.gpu.lock().position_buffers().0.clone();
        let source = ClothSource::Buffer { buffer: &buffer, layout: PositionLayout::VEC4 };
        let encoder = l.renderer.draw(&l.run.mesh, source, &colliders, &camera, &view).map_err(js_err)?;
        l.ctx.queue.submit([encoder.finish()]);
        l.ctx.queue.present(frame);
        Ok(())
    }

    /// The canvas is now `width x height` pixels.
    pub fn resize(&self, width: u32, height: u32) {
        let mut guard = self.live.borrow_mut();
        let l = &mut *guard;
        if width > 0 && height > 0 && (width, height) != l.size() {
            l.config.width = width;
            l.config.height = height;
            l.surface.configure(&l.ctx.device, &l.config);
            l.renderer.resize(width, height);
        }
    }

    /// Back to frame 0.
    pub fn reset(&self) -> Result<(), JsValue> {
        self.live.borrow_mut().run.sim.reset().map_err(js_err)
    }

    /// Sets collider `k`'s response, or every collider's with `k < 0`
    /// (`ray-sphere` applies to spheres only, the others keep theirs).
    #[wasm_bindgen(js_name = setResponse)]
    pub fn set_response(&self, k: i32, name: String) -> Result<(), JsValue> {
        let r: Response = name.parse().map_err(js_err)?;
        let sim = &mut self.live.borrow_mut().run.sim;
        if k < 0 {
            sim.set_response_all(r);
            Ok(())
        } else {
            sim.set_response(k as usize, r).map_err(js_err)
        }
    }

    /// The scene, the device and the colliders, for the page's controls.
    pub fn info(&self) -> Result<JsValue, JsValue> {
        let l = self.live.borrow();
        let sim = &l.run.sim;
        let s = sim.scene();
        let colliders: Vec<_> = sim
            .colliders()
            .iter()
            .map(|c| {
                let responses: Vec<&str> = Response::ALL
                    .iter()
                    .filter(|r| **r != Response::RaySphere || c.kind == tela::ShapeKind::Sphere)
                    .map(|r| r.name())
                    .collect();
                let radius_m = match c.shape {
                    tela::Shape::Sphere { radius } => Some(radius),
                    _ => None,
                };
                serde_json::json!({
                    "name": c.name, "kind": c.kind.name(), "response": c.contact.response.name(),
                    "responses": responses, "draggable": c.kind != tela::ShapeKind::Plane,
                    "position_m": c.pose().t().to_array(), "offset_m": c.contact.offset, "radius_m": radius_m,
                })
            })
            .collect();
        let info = sim.info();
        to_js(&serde_json::json!({
            "scene": s.name,
            "points": sim.fabric().points(),
            "nx": sim.fabric().nx, "ny": sim.fabric().ny,
            "substeps": s.substeps(),
            "dt_s": s.solver.dt_s,
            "integrator": s.solver.integrator.name(),
            "backend": info.backend,
            "device": info.device,
            "adapter": l.ctx.info.name,
            "kernel_path": l.run.gpu.lock().kernel_path(),
            "colliders": colliders,
        }))
    }

    /// A left press at pixel `(x, y)`: on a collider (not a plane) it starts
    /// dragging that collider, anywhere else orbiting. Returns the collider's
    /// name, or `""` for orbiting.
    #[wasm_bindgen(js_name = pointerDown)]
    pub fn pointer_down(&self, x: f32, y: f32) -> String {
        let mut l = self.live.borrow_mut();
        let cursor = Vec2::new(x, y);
        let camera = l.orbit.camera();
        let ray = cursor_ray(&camera, cursor, l.size());
        let hit = pick_collider(l.run.sim.colliders(), ray, (camera.far - camera.near) as f64);
        match hit {
            Some((k, _)) => {
                let c = &l.run.sim.colliders()[k];
                let name = c.name.clone();
                let point = c.pose().t().as_vec3();
                let normal = (camera.target - camera.eye).normalize();
                let grab = ray_on_plane(ray, point, normal).map_or(glam::Vec3::ZERO, |p| point - p);
                l.drag = Some(Drag::Collider { k, point, normal, grab });
                name
            }
            None => {
                l.drag = Some(Drag::Orbit(cursor));
                String::new()
            }
        }
    }

    /// The cursor moved to `(x, y)`.
    #[wasm_bindgen(js_name = pointerMove)]
    pub fn pointer_move(&self, x: f32, y: f32) {
        let mut guard = self.live.borrow_mut();
        let l = &mut *guard;
        let cursor = Vec2::new(x, y);
        match l.drag {
            Some(Drag::Orbit(last)) => {
                let d = cursor - last;
                l.orbit.rotate(d.x, d.y);
                l.drag = Some(Drag::Orbit(cursor));
            }
            Some(Drag::Collider { k, point, normal, grab }) => {
                let ray = cursor_ray(&l.orbit.camera(), cursor, l.size());
                if let Some(hit) = ray_on_plane(ray, point, normal) {
                    l.run.sim.set_collider_position(k, (hit + grab).as_dvec3().to_array());
                }
            }
            None => {}
        }
    }

    /// The press ended.
    #[wasm_bindgen(js_name = pointerUp)]
    pub fn pointer_up(&self) {
        self.live.borrow_mut().drag = None;
    }

    /// Wheel: `steps > 0` zooms in, 10% a step.
    pub fn zoom(&self, steps: f32) {
        self.live.borrow_mut().orbit.zoom(steps);
    }

    /// Back to the framed view of the scene.
    #[wasm_bindgen(js_name = resetView)]
    pub fn reset_view(&self) {
        self.live.borrow_mut().frame_scene();
    }
}

/// Marks the page busy while an asynchronous operation runs.
struct Busy(Rc<Cell<bool>>);

impl Busy {
    fn take(flag: &Rc<Cell<bool>>) -> Result<Busy, JsValue> {
        if flag.replace(true) {
            return Err(js_err("tela: another step, read or load is still running; await it first"));
        }
        Ok(Busy(flag.clone()))
    }
}

impl Drop for Busy {
    fn drop(&mut self) {
        self.0.set(false);
    }
}
