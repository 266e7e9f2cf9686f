//! The live viewer: a winit window that steps a solver one frame per picture.
//!
//! Each picture:
//! 1. unless paused, the solver steps the frames (`substeps` steps each) that
//!    [`ViewOptions::pace`] asks for: in real time, as many as the wall clock
//!    owes, so simulated time keeps up however long a picture takes to draw
//!    (see `pacing`); or one per picture, the paper's frame per drawn frame;
//! 2. the renderer draws the cloth and every collider into the window's
//!    surface: a GPU solver's positions straight from its position buffer (the
//!    solver runs on the viewer's device, see [`SolverFactory`]), nothing read
//!    back; a CPU solver's from `positions()`;
//! 3. every half second the window title shows the integrator, the frame, the
//!    drawn frame rate, the simulation's frame time (ms of `step_frame`) and
//!    rate (frames/s and simulated time per wall-clock second, the real-time
//!    factor) and the selected collider.
//!
//! Keys are listed in [`KEY_HELP`] (printed on `?`). With
//! [`ViewOptions::frames`] and [`ViewOptions::screenshot`] the viewer runs that
//! many frames, saves the window's picture as a PNG and exits: that is how it is tested.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use glam::{Vec2, Vec3, Vec4Swizzles};
use image::RgbaImage;
use tela::{BackendKind, Integrator, Response, ShapeKind, Simulation};
use tela_gpu::{GpuBackend, GpuContext};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{Key, ModifiersState, NamedKey};
use winit::window::{Window, WindowId};

use crate::camera::{Camera, View};
use crate::error::RenderError;
use crate::pacing::{Pace, Pacer, STEP_BUDGET_S};
use crate::renderer::{read_texture_buffer, ClothSource, PositionLayout, RenderOptions, Renderer};
use crate::shapes::ColliderShape;
use crate::snapshot::{scene_bounds, ClothMesh};

/// The viewer's keys and mouse, for `?` and `--help`.
pub const KEY_HELP: &str = "\
tela view: keys and mouse
  left drag           orbit the camera around its target
  wheel               zoom in and out
  tab, shift + tab    select the next, previous collider (the title names it)
  shift + left drag   move the selected collider in the view plane
  m                   cycle the selected collider's response:
                      reflect -> ray-sphere (spheres only) -> project
  space               pause / run
  n or .              single step: pause and advance one frame
  r                   reset the simulation to frame 0
  b                   switch the solver backend (cpu <-> gpu), restarting at frame 0
  i                   switch the integrator live (the scene's <-> xpbd; rk4 <-> xpbd
                      for an xpbd scene), the cloth carried over where it is
  1 2 3 4 5 0         views: front, back, side, top, below, default
  ?  or h             print this help
  q or escape         quit";

/// Makes a solver for a backend, on the viewer's device (`GpuContext`): a GPU
/// solver made on it is drawn from its own buffers. An `Err` is shown to the
/// user and the current solver kept.
pub type SolverFactory = Box<dyn FnMut(BackendKind, &GpuContext) -> Result<Simulation, String>>;

/// Makes a solver for a backend with another integrator (key `i`), on the
/// viewer's device, as [`SolverFactory`] does.
pub type IntegratorFactory = Box<dyn FnMut(BackendKind, Integrator, &GpuContext) -> Result<Simulation, String>>;

/// What the viewer does. Make it with [`ViewOptions::new`], then change fields.
pub struct ViewOptions {
    /// Shown first in the window title, e.g. the scene name (default: `"tela"`).
    pub title: String,
    /// Makes the solver at start and on `b`.
    pub factory: SolverFactory,
    /// Makes the solver on `i` (and on `b` once `i` has switched); `None`:
    /// `i` says that switching is not offered (default: `None`).
    pub integrator_factory: Option<IntegratorFactory>,
    /// Backend asked for at start (default: cpu).
    pub backend: BackendKind,
    /// Window size in pixels (default: 1280 x 720).
    pub size: (u32, u32),
    /// Starting camera, framed on the scene (default: [`View::Default`]).
    pub view: View,
    /// How pictures are drawn (default: [`RenderOptions::default`]).
    pub render: RenderOptions,
    /// Wait for the display's refresh (default: true; false draws as fast as it can, for measuring).
    pub vsync: bool,
    /// Start paused (default: false; ignored with `frames`).
    pub start_paused: bool,
    /// Run this many simulation frames, then exit (default: `None` = until closed).
    pub frames: Option<u64>,
    /// With `frames`: save the window's last picture here as a PNG (default: none).
    pub screenshot: Option<PathBuf>,
    /// Print the frame and simulation rates to stderr once a second (default: false).
    pub print_stats: bool,
    /// Frames stepped per picture (default: [`Pace::RealTime`]).
    pub pace: Pace,
}

impl ViewOptions {
    /// The defaults listed on each field, with `factory` making the solvers.
    pub fn new(factory: SolverFactory) -> Self {
        Self {
            title: "tela".into(),
            factory,
            integrator_factory: None,
            backend: BackendKind::Cpu,
            size: (1280, 720),
            view: View::Default,
            render: RenderOptions::default(),
            vsync: true,
            start_paused: false,
            frames: None,
            screenshot: None,
            print_stats: false,
            pace: Pace::RealTime,
        }
    }
}

/// What a viewer session did, returned when its window closes.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewReport {
    /// Adapter the viewer drew with.
    pub adapter: String,
    /// Pictures drawn.
    pub frames_drawn: u64,
    /// Pictures whose cloth was drawn straight from the GPU solver's position
    /// buffer, nothing read back (the others read the positions on the CPU).
    pub pictures_from_gpu_buffer: u64,
    /// Simulation frames stepped.
    pub sim_frames: u64,
    /// Wall-clock time from the first picture to the last, in s.
    pub wall_s: f64,
    /// Pictures per second over the session.
    pub draw_fps: f64,
    /// Simulation frames per second over the session.
    pub sim_frames_per_s: f64,
    /// Mean time of one `step_frame`, in ms.
    pub mean_step_ms: f64,
    /// Mean time to read positions and draw one picture (to presenting it), in ms.
    pub mean_draw_ms: f64,
    /// Where the screenshot went, if one was taken.
    pub screenshot: Option<PathBuf>,
    /// True when the screenshot was copied from the window's own surface; false
    /// when the surface cannot be copied from and the picture was drawn again offscreen.
    pub screenshot_from_window: bool,
}

/// Opens the window and runs until it is closed (or `frames` are done).
///
/// Fails with [`RenderError::NoDisplay`] where there is no window system (run it
/// under `xvfb-run`), [`RenderError::NoAdapter`] without a graphics adapter, and with
/// the factory's message if the first solver cannot be made. Only one viewer can
/// run per process (a winit limit).
pub fn run(options: ViewOptions) -> Result<ViewReport, RenderError> {
    if options.screenshot.is_some() && options.frames.is_none() {
        return Err(RenderError::BadInput("a screenshot needs a frame count: set frames (--frames N) as well".into()));
    }
    let mut builder = EventLoop::builder();
    #[cfg(any(
        target_os = "linux",
        target_os = "freebsd",
        target_os = "netbsd",
        target_os = "openbsd",
        target_os = "dragonfly"
    ))]
    {
        use winit::platform::x11::EventLoopBuilderExtX11;
        // The viewer may run off the main thread (tests do).
        builder.with_any_thread(true);
    }
    let event_loop = builder.build().map_err(|e| RenderError::NoDisplay(e.to_string()))?;
    event_loop.set_control_flow(ControlFlow::Poll);
    let mut app = App::new(options);
    event_loop.run_app(&mut app).map_err(|e| RenderError::NoDisplay(e.to_string()))?;
    if let Some(e) = app.error.take() {
        return Err(e);
    }
    Ok(app.report())
}

/// Orbit camera: a target, a distance and two angles.
#[derive(Debug, Clone, Copy)]
struct Orbit {
    target: Vec3,
    distance: f32,
    /// Around +y from +z towards +x, radians.
    azimuth: f32,
    /// Above the horizon, radians, within +-89 degrees.
    elevation: f32,
}

const MAX_ELEVATION: f32 = 89.0 * std::f32::consts::PI / 180.0;

impl Orbit {
    fn from_camera(c: &Camera) -> Self {
        let d = c.eye - c.target;
        let distance = d.length().max(1e-3);
        let mut azimuth = d.x.atan2(d.z);
        if d.x.abs() < 1e-6 && d.z.abs() < 1e-6 {
            // Straight above or below: keep +z at the bottom of the picture, as the named views do.
            azimuth = 0.0;
        }
        let elevation = (d.y / distance).clamp(-1.0, 1.0).asin().clamp(-MAX_ELEVATION, MAX_ELEVATION);
        Orbit { target: c.target, distance, azimuth, elevation }
    }

    fn camera(&self) -> Camera {
        let (sa, ca) = self.azimuth.sin_cos();
        let (se, ce) = self.elevation.sin_cos();
        let eye = self.target + self.distance * Vec3::new(sa * ce, se, ca * ce);
        Camera { near: self.distance * 0.02, far: self.distance * 40.0, ..Camera::look_at(eye, self.target) }
    }
}

struct Gfx {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    renderer: Renderer,
}

/// The window and the solver it shows: made together once the window exists,
/// since the solver runs on the window's device.
struct Live {
    gfx: Gfx,
    solver: Simulation,
    backend: BackendKind,
    mesh: ClothMesh,
    /// CPU solvers' positions, as drawn.
    positions: Vec<[f32; 3]>,
}

#[derive(Default)]
struct Stats {
    started: Option<Instant>,
    last: Option<Instant>,
    frames_drawn: u64,
    from_gpu_buffer: u64,
    sim_frames: u64,
    step_time: Duration,
    draw_time: Duration,
    window_start: Option<Instant>,
    window_step_time: Duration,
    step_ms: f64,
    window_drawn: u64,
    window_sim: u64,
    fps: f64,
    sim_fps: f64,
}

struct App {
    opts: ViewOptions,
    live: Option<Live>,
    orbit: Orbit,
    /// The collider that tab selects, shift + drag moves and `m` switches.
    selected: usize,
    paused: bool,
    step_once: bool,
    modifiers: ModifiersState,
    cursor: Vec2,
    dragging: Option<Drag>,
    stats: Stats,
    message: Option<String>,
    error: Option<RenderError>,
    screenshot_saved: Option<PathBuf>,
    screenshot_from_window: bool,
    adapter: String,
    /// The first solver's integrator, which `i` switches back to (rk4 if it is xpbd).
    base_integrator: Option<Integrator>,
    /// The integrator `i` switched to, if it has.
    integrator: Option<Integrator>,
    /// The frames each picture steps.
    pacer: Pacer,
    /// When the viewer's clock started, for the pacer's seconds.
    epoch: Instant,
}

#[derive(Clone, Copy)]
enum Drag {
    Orbit,
    /// Moving collider `k` in the plane through `point` facing the camera;
    /// `grab` is from where the cursor met that plane to the collider's reference point.
    Collider {
        k: usize,
        point: Vec3,
        normal: Vec3,
        grab: Vec3,
    },
}

impl App {
    fn new(opts: ViewOptions) -> Self {
        let opts_pace = opts.pace;
        App {
            // A run of `frames` frames must not wait for a key.
            paused: opts.start_paused && opts.frames.is_none(),
            opts,
            live: None,
            orbit: Orbit { target: Vec3::ZERO, distance: 1.0, azimuth: 0.0, elevation: 0.0 },
            selected: 0,
            step_once: false,
            modifiers: ModifiersState::empty(),
            cursor: Vec2::ZERO,
            dragging: None,
            stats: Stats::default(),
            message: None,
            error: None,
            screenshot_saved: None,
            screenshot_from_window: false,
            adapter: String::new(),
            base_integrator: None,
            integrator: None,
            // The frame is the solver's, set when `init` makes it.
            pacer: Pacer::new(opts_pace, 1.0),
            epoch: Instant::now(),
        }
    }

    fn report(&self) -> ViewReport {
        let s = &self.stats;
        let wall_s = match (s.started, s.last) {
            (Some(a), Some(b)) => (b - a).as_secs_f64(),
            _ => 0.0,
        };
        let per = |n: u64| if wall_s > 0.0 { n as f64 / wall_s } else { 0.0 };
        let mean = |d: Duration, n: u64| if n > 0 { d.as_secs_f64() * 1e3 / n as f64 } else { 0.0 };
        ViewReport {
            adapter: self.adapter.clone(),
            frames_drawn: s.frames_drawn,
            pictures_from_gpu_buffer: s.from_gpu_buffer,
            sim_frames: s.sim_frames,
            wall_s,
            draw_fps: per(s.frames_drawn.saturating_sub(1)),
            sim_frames_per_s: per(s.sim_frames),
            mean_step_ms: mean(s.step_time, s.sim_frames),
            mean_draw_ms: mean(s.draw_time, s.frames_drawn),
            screenshot: self.screenshot_saved.clone(),
            screenshot_from_window: self.screenshot_from_window,
        }
    }

    fn fail(&mut self, event_loop: &ActiveEventLoop, e: RenderError) {
        self.error = Some(e);
        event_loop.exit();
    }

    /// The window, its device, the renderer, then the first solver on that device.
    fn init(&mut self, event_loop: &ActiveEventLoop) -> Result<(), RenderError> {
        let (w, h) = self.opts.size;
        let attrs = Window::default_attributes().with_title(&self.opts.title).with_inner_size(PhysicalSize::new(w, h));
        let window = Arc::new(event_loop.create_window(attrs).map_err(|e| RenderError::NoDisplay(e.to_string()))?);
        let instance = GpuContext::instance();
        let surface = instance.create_surface(window.clone()).map_err(|e| RenderError::Surface(e.to_string()))?;
        let gpu = GpuContext::for_surface(instance, &surface).map_err(RenderError::from_gpu)?;
        self.adapter = gpu.describe();
        let size = window.inner_size();
        let (w, h) = (size.width.max(1), size.height.max(1));
        let mut config = surface.get_default_config(&gpu.adapter, w, h).ok_or_else(|| {
            RenderError::Surface(format!("the adapter {} cannot present to this window", self.adapter))
        })?;
        let caps = surface.get_capabilities(&gpu.adapter);
        if let Some(f) = caps.formats.iter().find(|f| f.is_srgb()) {
            config.format = *f;
        }
        if caps.usages.contains(wgpu::TextureUsages::COPY_SRC) {
            config.usage |= wgpu::TextureUsages::COPY_SRC;
        }
        config.present_mode =
            if self.opts.vsync { wgpu::PresentMode::AutoVsync } else { wgpu::PresentMode::AutoNoVsync };
        surface.configure(&gpu.device, &config);
        let backend = self.opts.backend;
        let solver = (self.opts.factory)(backend, &gpu)
            .map_err(|e| RenderError::BadInput(format!("cannot make the {backend} solver: {e}")))?;
        let mut renderer = Renderer::for_target(gpu, config.format, w, h, self.opts.render)?;
        let bounds = scene_bounds(solver.fabric(), solver.colliders());
        renderer.set_stage(Some(bounds));
        self.orbit = Orbit::from_camera(&Camera::framing(self.opts.view, &bounds, w as f32 / h as f32));
        let mesh = ClothMesh::from_fabric(solver.fabric());
        self.pacer.restart(solver.scene().frame_s());
        let gfx = Gfx { window, surface, config, renderer };
        self.live = Some(Live { gfx, solver, backend, mesh, positions: Vec::new() });
        Ok(())
    }

    fn camera(&self) -> Camera {
        self.orbit.camera()
    }

    /// `"table (box, project), 1 of 2"`, or `"no colliders"`.
    fn selected_label(&self) -> String {
        let Some(live) = &self.live else { return String::new() };
        let colliders = live.solver.colliders();
        match colliders.get(self.selected) {
            Some(c) => format!(
                "{} ({}, {}), {} of {}",
                c.name,
                c.kind.name(),
                c.contact.response.name(),
                self.selected + 1,
                colliders.len()
            ),
            None => "no colliders".into(),
        }
    }

    fn update_title(&mut self, now: Instant) {
        let s = &mut self.stats;
        let start = *s.window_start.get_or_insert(now);
        let dt = (now - start).as_secs_f64();
        if dt < 0.5 {
            return;
        }
        s.fps = (s.frames_drawn - s.window_drawn) as f64 / dt;
        s.sim_fps = (s.sim_frames - s.window_sim) as f64 / dt;
        let stepped = s.sim_frames - s.window_sim;
        if stepped > 0 {
            s.step_ms = (s.step_time - s.window_step_time).as_secs_f64() * 1e3 / stepped as f64;
        }
        s.window_start = Some(now);
        s.window_drawn = s.frames_drawn;
        s.window_sim = s.sim_frames;
        s.window_step_time = s.step_time;
        let (fps, sim_fps, step_ms) = (s.fps, s.sim_fps, s.step_ms);
        let Some(live) = &self.live else { return };
        let info = live.solver.info();
        let scene = live.solver.scene();
        let title = format!(
            "{} | {} {} | {} {} x {:.3} ms | frame {} | {:.1} fps | sim {:.1} frames/s of {:.2} ms each, {:.2} ms to step ({:.3}x real time) | {}{}{}",
            self.opts.title,
            info.backend,
            info.precision.name(),
            info.integrator.name(),
            scene.substeps(),
            scene.step_s() * 1e3,
            live.solver.frame(),
            fps,
            sim_fps,
            scene.frame_s() * 1e3,
            step_ms,
            sim_fps * scene.frame_s(),
            self.selected_label(),
            if self.paused { " | paused" } else { "" },
            self.message.as_deref().map(|m| format!(" | {m}")).unwrap_or_default(),
        );
        if self.opts.print_stats {
            eprintln!("{title}");
        }
        live.gfx.window.set_title(&title);
    }

    /// Steps (unless paused) and draws one picture; saves it when a screenshot is due.
    fn redraw(&mut self, event_loop: &ActiveEventLoop) -> Result<(), RenderError> {
        let camera = self.camera();
        let Some(live) = self.live.as_mut() else { return Ok(()) };
        let now = Instant::now();
        self.stats.started.get_or_insert(now);
        let left = self.opts.frames.map_or(u64::MAX, |n| n.saturating_sub(live.solver.frame()));
        let frame_s = live.solver.scene().frame_s();
        if self.paused && !self.step_once {
            self.pacer.restart(frame_s);
        } else if left > 0 {
            let secs = |t: Instant| (t - self.epoch).as_secs_f64();
            let owed = if std::mem::take(&mut self.step_once) { 1 } else { self.pacer.owed(secs(now)) };
            let (mut stepped, mut spent) = (0, Duration::ZERO);
            while stepped < owed.min(left) && (stepped == 0 || spent.as_secs_f64() < STEP_BUDGET_S) {
                let t = Instant::now();
                let result = live.solver.step_frame();
                spent += t.elapsed();
                if let Err(e) = result {
                    if self.opts.frames.is_some() {
                        return Err(e.into());
                    }
                    eprintln!("tela view: {e}");
                    self.message = Some("solver failed: paused (r resets)".into());
                    self.paused = true;
                    break;
                }
                stepped += 1;
            }
            self.stats.sim_frames += stepped;
            self.stats.step_time += spent;
            self.pacer.record(secs(Instant::now()), owed, stepped);
        }
        let t = Instant::now();
        // A GPU solver on this device is drawn from its buffer; any other solver's positions are read.
        let device = &live.gfx.renderer.gpu().device;
        let gpu_positions = (live.solver.backend().as_any().downcast_ref::<GpuBackend>())
            .filter(|g| g.device() == device)
            .map(|g| g.position_buffers().0.clone());
        if gpu_positions.is_none() {
            let pos = live.solver.positions()?;
            live.positions.clear();
            live.positions.extend(pos.iter().map(|p| p.map(|x| x as f32)));
        }
        let source = match &gpu_positions {
            Some(buffer) => ClothSource::Buffer { buffer, layout: PositionLayout::VEC4 },
            None => ClothSource::Positions(&live.positions),
        };
        let colliders = ColliderShape::all(live.solver.colliders());
        let last = self.opts.frames.is_some_and(|n| live.solver.frame() >= n);
        let want_shot = last && self.opts.screenshot.is_some();
        let g = &mut live.gfx;
        let frame = match g.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t) | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => return Ok(()),
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                g.surface.configure(&g.renderer.gpu().device, &g.config);
                return Ok(());
            }
            wgpu::CurrentSurfaceTexture::Validation => {
                return Err(RenderError::Surface("the surface texture failed validation".into()))
            }
        };
        let view = frame.texture.create_view(&Default::default());
        let mut encoder = g.renderer.draw(&live.mesh, source, &colliders, &camera, &view)?;
        let mut shot: Option<RgbaImage> = None;
        let copy = want_shot && g.config.usage.contains(wgpu::TextureUsages::COPY_SRC);
        let (w, h) = (g.config.width, g.config.height);
        let padded_row = (4 * w).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
        let device = g.renderer.gpu().device.clone();
        let readback = copy.then(|| {
            let b = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("screenshot"),
                size: padded_row as u64 * h as u64,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            encoder.copy_texture_to_buffer(
                wgpu::TexelCopyTextureInfo {
                    texture: &frame.texture,
                    mip_level: 0,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                wgpu::TexelCopyBufferInfo {
                    buffer: &b,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(padded_row),
                        rows_per_image: Some(h),
                    },
                },
                wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
            );
            b
        });
        g.renderer.gpu().queue.submit([encoder.finish()]);
        g.window.pre_present_notify();
        g.renderer.gpu().queue.present(frame);
        if let Some(b) = readback {
            shot = Some(read_texture_buffer(&device, &b, padded_row, w, h, g.config.format)?);
            self.screenshot_from_window = true;
        } else if want_shot {
            // The surface cannot be copied from: draw the same picture offscreen.
            let mut off = Renderer::headless_with(g.renderer.gpu().clone(), w, h, *g.renderer.options())?;
            off.set_stage(g.renderer.stage());
            shot = Some(off.render_source(&live.mesh, source, &colliders, &camera)?);
        }
        self.stats.draw_time += t.elapsed();
        self.stats.frames_drawn += 1;
        self.stats.from_gpu_buffer += u64::from(gpu_positions.is_some());
        self.stats.last = Some(Instant::now());
        self.update_title(Instant::now());
        if let (Some(img), Some(path)) = (shot, self.opts.screenshot.clone()) {
            crate::save_png(&img, &path)?;
            self.screenshot_saved = Some(path);
        }
        if last {
            event_loop.exit();
        }
        Ok(())
    }

    fn key(&mut self, key: &Key) {
        let Some(live) = self.live.as_mut() else { return };
        let count = live.solver.colliders().len();
        match key {
            Key::Named(NamedKey::Space) => self.paused = !self.paused,
            Key::Named(NamedKey::Tab) => {
                if count == 0 {
                    self.message = Some("no colliders to select".into());
                } else {
                    let back = self.modifiers.shift_key();
                    self.selected =
                        if back { (self.selected + count - 1) % count } else { (self.selected + 1) % count };
                    self.message = Some(format!("selected {}", self.selected_label()));
                }
            }
            Key::Character(c) => match c.as_str() {
                "n" | "." => {
                    self.paused = true;
                    self.step_once = true;
                }
                "r" => {
                    self.pacer.restart(live.solver.scene().frame_s());
                    self.message = Some(match live.solver.reset() {
                        Ok(()) => "reset".into(),
                        Err(e) => format!("reset failed: {e}"),
                    });
                }
                "m" => self.cycle_response(),
                "b" => self.switch_backend(),
                "i" => self.switch_integrator(),
                "?" | "h" => println!("{KEY_HELP}"),
                "1" | "2" | "3" | "4" | "5" | "0" => {
                    let view = match c.as_str() {
                        "1" => View::Front,
                        "2" => View::Back,
                        "3" => View::Side,
                        "4" => View::Top,
                        "5" => View::Below,
                        _ => View::Default,
                    };
                    let bounds = scene_bounds(live.solver.fabric(), live.solver.colliders());
                    let aspect = live.gfx.renderer.aspect();
                    self.orbit = Orbit::from_camera(&Camera::framing(view, &bounds, aspect));
                }
                _ => {}
            },
            _ => {}
        }
    }

    /// The selected collider's next response: reflect -> ray-sphere (spheres only) -> project -> reflect.
    fn cycle_response(&mut self) {
        let Some(live) = self.live.as_mut() else { return };
        let k = self.selected;
        let Some(c) = live.solver.colliders().get(k) else {
            self.message = Some("no colliders".into());
            return;
        };
        let next = next_response(c.kind, c.contact.response);
        let name = c.name.clone();
        self.message = Some(match live.solver.set_response(k, next) {
            Ok(()) => format!("{name}: response {}", next.name()),
            Err(e) => e,
        });
    }

    /// `i`: the same cloth, colliders and clock on the other integrator.
    fn switch_integrator(&mut self) {
        let Some(live) = self.live.as_mut() else { return };
        let Some(factory) = self.opts.integrator_factory.as_mut() else {
            self.message = Some("switching the integrator is not offered here".into());
            return;
        };
        let current = live.solver.info().integrator;
        let base = *self.base_integrator.get_or_insert(current);
        let next = match (current, base) {
            (Integrator::Xpbd, Integrator::Xpbd) => Integrator::Rk4,
            (Integrator::Xpbd, b) => b,
            _ => Integrator::Xpbd,
        };
        let responses: Vec<Response> = live.solver.colliders().iter().map(|c| c.contact.response).collect();
        let made = factory(live.backend, next, live.gfx.renderer.gpu()).and_then(|mut s| {
            for (k, r) in responses.into_iter().enumerate() {
                let _ = s.set_response(k, r);
            }
            s.take_over(&mut live.solver).map_err(|e| e.to_string())?;
            Ok(s)
        });
        match made {
            Ok(s) => {
                self.pacer.restart(s.scene().frame_s());
                live.solver = s;
                self.integrator = Some(next);
                self.message = Some(format!("integrator: {} (the cloth carried over)", next.name()));
            }
            Err(e) => {
                eprintln!("tela view: cannot switch to {}: {e}", next.name());
                self.message = Some(format!("no {} solver: {e}", next.name()));
            }
        }
    }

    fn switch_backend(&mut self) {
        let Some(live) = self.live.as_mut() else { return };
        let next = live.backend.other();
        let responses: Vec<Response> = live.solver.colliders().iter().map(|c| c.contact.response).collect();
        let gpu = live.gfx.renderer.gpu();
        let made = match (self.integrator, self.opts.integrator_factory.as_mut()) {
            (Some(i), Some(f)) => f(next, i, gpu),
            _ => (self.opts.factory)(next, gpu),
        };
        match made {
            Ok(mut s) => {
                for (k, r) in responses.into_iter().enumerate() {
                    let _ = s.set_response(k, r);
                }
                live.mesh = ClothMesh::from_fabric(s.fabric());
                self.pacer.restart(s.scene().frame_s());
                live.solver = s;
                live.backend = next;
                self.message = Some(format!("backend: {next} (restarted at frame 0)"));
            }
            Err(e) => {
                eprintln!("tela view: cannot switch to the {next} solver: {e}");
                self.message = Some(format!("no {next} solver: {e}"));
            }
        }
    }

    /// The point where the cursor's ray meets the plane through `point` with `normal`.
    fn cursor_on_plane(&self, point: Vec3, normal: Vec3) -> Option<Vec3> {
        let g = &self.live.as_ref()?.gfx;
        let (w, h) = g.renderer.size();
        let ndc = Vec2::new(2.0 * self.cursor.x / w as f32 - 1.0, 1.0 - 2.0 * self.cursor.y / h as f32);
        let inv = self.camera().view_proj(g.renderer.aspect()).inverse();
        let near = inv * ndc.extend(0.0).extend(1.0);
        let far = inv * ndc.extend(1.0).extend(1.0);
        let (a, b) = (near.xyz() / near.w, far.xyz() / far.w);
        let d = b - a;
        let den = d.dot(normal);
        if den.abs() < 1e-9 {
            return None;
        }
        let t = (point - a).dot(normal) / den;
        (t > 0.0).then(|| a + t * d)
    }

    /// What a left press starts: moving the selected collider with shift, else orbiting.
    fn press(&mut self) -> Drag {
        let reference = self.live.as_ref().and_then(|l| l.solver.colliders().get(self.selected)).map(|c| c.pose().t());
        match reference {
            Some(p) if self.modifiers.shift_key() => {
                let c = self.camera();
                let (point, normal) = (p.as_vec3(), (c.target - c.eye).normalize());
                let grab = self.cursor_on_plane(point, normal).map_or(Vec3::ZERO, |hit| point - hit);
                Drag::Collider { k: self.selected, point, normal, grab }
            }
            _ => Drag::Orbit,
        }
    }
}

/// What `m` switches a collider of `kind` to from `r`: reflect -> ray-sphere
/// (spheres only: it is the paper's sphere method) -> project -> reflect.
fn next_response(kind: ShapeKind, r: Response) -> Response {
    match r {
        Response::Reflect if kind == ShapeKind::Sphere => Response::RaySphere,
        Response::Reflect | Response::RaySphere => Response::Project,
        Response::Project => Response::Reflect,
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.live.is_none() {
            if let Err(e) = self.init(event_loop) {
                self.fail(event_loop, e);
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                if let Some(g) = self.live.as_mut().map(|l| &mut l.gfx) {
                    if size.width > 0 && size.height > 0 {
                        g.config.width = size.width;
                        g.config.height = size.height;
                        g.surface.configure(&g.renderer.gpu().device, &g.config);
                        g.renderer.resize(size.width, size.height);
                    }
                }
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.redraw(event_loop) {
                    self.fail(event_loop, e);
                }
            }
            WindowEvent::ModifiersChanged(m) => self.modifiers = m.state(),
            WindowEvent::KeyboardInput { event, .. } if event.state == ElementState::Pressed => {
                match &event.logical_key {
                    Key::Named(NamedKey::Escape) => event_loop.exit(),
                    Key::Character(c) if c.as_str() == "q" => event_loop.exit(),
                    k => self.key(k),
                }
            }
            WindowEvent::CursorMoved { position, .. } => {
                let p = Vec2::new(position.x as f32, position.y as f32);
                let delta = p - self.cursor;
                self.cursor = p;
                match self.dragging {
                    Some(Drag::Orbit) => {
                        self.orbit.azimuth -= delta.x * 0.008;
                        self.orbit.elevation =
                            (self.orbit.elevation + delta.y * 0.008).clamp(-MAX_ELEVATION, MAX_ELEVATION);
                    }
                    Some(Drag::Collider { k, point, normal, grab }) => {
                        if let Some(hit) = self.cursor_on_plane(point, normal) {
                            if let Some(live) = self.live.as_mut() {
                                live.solver.set_collider_position(k, (hit + grab).as_dvec3().to_array());
                            }
                        }
                    }
                    None => {}
                }
            }
            WindowEvent::MouseInput { state, button: MouseButton::Left, .. } => {
                self.dragging = match state {
                    ElementState::Released => None,
                    ElementState::Pressed => Some(self.press()),
                };
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let steps = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                self.orbit.distance = (self.orbit.distance * 0.9f32.powf(steps)).clamp(0.05, 1e4);
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, _event_loop: &ActiveEventLoop) {
        if let Some(live) = &self.live {
            live.gfx.window.request_redraw();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn m_cycles_every_response_a_shape_takes() {
        let cycle = |kind| {
            let mut r = Response::Reflect;
            let mut seen = vec![r];
            for _ in 0..3 {
                r = next_response(kind, r);
                seen.push(r);
            }
            seen
        };
        use Response::*;
        assert_eq!(cycle(ShapeKind::Sphere), [Reflect, RaySphere, Project, Reflect]);
        for kind in [ShapeKind::Capsule, ShapeKind::Plane, ShapeKind::Box] {
            assert_eq!(cycle(kind), [Reflect, Project, Reflect, Project], "{kind:?}");
        }
    }
}
