//! The renderer: pipelines made once, then per picture only uploads, one
//! compute dispatch and one render pass.
//!
//! One picture:
//! 1. positions reach the GPU: uploaded from the CPU ([`ClothSource::Positions`])
//!    or read in place from a buffer on the same device ([`ClothSource::Buffer`]);
//! 2. the `cloth_vertices` compute pass (`shaders/cloth_vertices.wgsl`) makes
//!    drawable vertices with smooth normals, one invocation per point. On the GPU
//!    because a GPU solver's positions never come back to the CPU: one path for both;
//! 3. one MSAA render pass draws the floors with the colliders' blob shadows
//!    (`ground.wgsl`: the ground, or the plane colliders), the cloth's contact
//!    shadow on the first floor (`shadow.wgsl`), the solid colliders
//!    (`solid.wgsl`: spheres, capsules, boxes, one instanced draw per mesh) and
//!    the two-sided cloth (`cloth.wgsl`), and resolves it;
//! 4. headless, the resolved picture is copied to a buffer and read back as an `RgbaImage`.

use std::borrow::Cow;

use glam::Vec3;
use image::RgbaImage;
use tela_gpu::GpuContext;
use wgpu::util::DeviceExt;

use crate::camera::{Bounds, Camera};
use crate::error::RenderError;
use crate::scenery::{self, Colors};
use crate::shapes::{solid_bounds, ColliderShape};
use crate::snapshot::{ground_height, ClothMesh, Snapshot};
use crate::uniforms::{Caster, ClothGridUniforms, ClothVertex, FloorInstance, FrameUniforms, SolidInstance};

/// The WGSL sources, as the pipelines get them (the draw shaders after `common.wgsl`).
pub mod shaders {
    /// The per-frame uniforms and the lighting, shared by the draw shaders.
    pub const COMMON: &str = include_str!("shaders/common.wgsl");
    /// The compute pass that makes the cloth's vertices and normals.
    pub const CLOTH_VERTICES: &str = include_str!("shaders/cloth_vertices.wgsl");
    /// The two-sided cloth.
    pub const CLOTH: &str = concat!(include_str!("shaders/common.wgsl"), include_str!("shaders/cloth.wgsl"));
    /// Spheres, capsules and boxes.
    pub const SOLID: &str = concat!(include_str!("shaders/common.wgsl"), include_str!("shaders/solid.wgsl"));
    /// The floors and the blob shadows on them.
    pub const GROUND: &str = concat!(include_str!("shaders/common.wgsl"), include_str!("shaders/ground.wgsl"));
    /// The cloth's contact shadow.
    pub const SHADOW: &str = concat!(include_str!("shaders/common.wgsl"), include_str!("shaders/shadow.wgsl"));
    /// Every module as compiled: (file, source).
    pub const ALL: &[(&str, &str)] = &[
        ("cloth_vertices.wgsl", CLOTH_VERTICES),
        ("cloth.wgsl", CLOTH),
        ("solid.wgsl", SOLID),
        ("ground.wgsl", GROUND),
        ("shadow.wgsl", SHADOW),
    ];
}

/// Colours of the picture, as sRGB bytes. Each kind of thing has a hue of its
/// own, so that a picture can be checked by its pixels' hues.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Palette {
    /// Front face of the cloth (default: orange, `[230, 120, 40]`).
    pub cloth_front: [u8; 3],
    /// Back face of the cloth (default: blue, `[40, 110, 220]`).
    pub cloth_back: [u8; 3],
    /// Sphere colliders (default: jade green, `[90, 180, 120]`).
    pub sphere: [u8; 3],
    /// Capsule colliders (default: violet, `[150, 100, 210]`).
    pub capsule: [u8; 3],
    /// Box colliders (default: rose, `[190, 60, 130]`).
    pub rounded_box: [u8; 3],
    /// Plane colliders, the floor they make (default: olive, `[165, 170, 100]`).
    pub plane: [u8; 3],
    /// The ground of scenes without a plane collider (default: light grey, `[150, 150, 150]`).
    pub ground: [u8; 3],
    /// Behind everything (default: dark grey, `[40, 40, 44]`).
    pub background: [u8; 3],
}

impl Default for Palette {
    fn default() -> Self {
        Self {
            cloth_front: [230, 120, 40],
            cloth_back: [40, 110, 220],
            sphere: [90, 180, 120],
            capsule: [150, 100, 210],
            rounded_box: [190, 60, 130],
            plane: [165, 170, 100],
            ground: [150, 150, 150],
            background: [40, 40, 44],
        }
    }
}

/// How pictures are drawn. `RenderOptions::default()` is what the CLI uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderOptions {
    /// Samples per pixel (default: 4; falls back to 1 where the adapter cannot).
    pub msaa: u32,
    /// Checker squares along each side of the cloth, 0 = plain (default: 8).
    pub checker_cells: u32,
    /// How much the dark checker squares darken, 0..1 (default: 0.3).
    pub checker_darkening: f32,
    /// Ground height in m, for scenes without a plane collider (default: `None`
    /// = y = 0, or under the lowest point drawn).
    pub ground_y: Option<f32>,
    /// Height in m over which the cloth's contact shadow fades (default: 0.15).
    pub shadow_falloff_m: f32,
    /// Direction towards the light, need not be unit (default: `[0.4, 1.0, 0.6]`).
    pub light_dir: [f32; 3],
    /// Share of ambient light 0..1 (default: 0.35).
    pub ambient: f32,
    /// Colours (default: [`Palette::default`]).
    pub palette: Palette,
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self {
            msaa: 4,
            checker_cells: 8,
            checker_darkening: 0.3,
            ground_y: None,
            shadow_falloff_m: 0.15,
            light_dir: [0.4, 1.0, 0.6],
            ambient: 0.35,
            palette: Palette::default(),
        }
    }
}

/// Where point `p` of a position buffer is: its x at f32 index `offset + p * stride`, then y and z.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PositionLayout {
    /// f32s from one point to the next (3 for packed xyz, 4 for vec4 xyz + w).
    pub stride: u32,
    /// f32s before point 0's x.
    pub offset: u32,
}

impl PositionLayout {
    /// `[x, y, z]` per point, packed: what CPU uploads use.
    pub const PACKED_XYZ: PositionLayout = PositionLayout { stride: 3, offset: 0 };
    /// `vec4<f32>` per point, xyz + anything in w (e.g. inverse mass): a GPU solver's positions.
    pub const VEC4: PositionLayout = PositionLayout { stride: 4, offset: 0 };
}

/// Where the cloth's positions come from for one picture.
#[derive(Debug, Clone, Copy)]
pub enum ClothSource<'a> {
    /// Positions in m on the CPU, one per grid point, row-major; uploaded for this picture.
    Positions(&'a [[f32; 3]]),
    /// A buffer on the renderer's device (made with `BufferUsages::STORAGE`),
    /// e.g. a GPU solver's positions, read in place: nothing is copied back.
    Buffer {
        /// The buffer.
        buffer: &'a wgpu::Buffer,
        /// Where each point is in it.
        layout: PositionLayout,
    },
}

/// The device-side state of one cloth mesh.
struct ClothGpu {
    mesh: ClothMesh,
    index: wgpu::Buffer,
    index_count: u32,
    vertices: wgpu::Buffer,
    grid: wgpu::Buffer,
    grid_now: Option<ClothGridUniforms>,
    /// Where CPU positions are uploaded to.
    upload: wgpu::Buffer,
    bind: Option<(Bound, wgpu::BindGroup)>,
}

#[derive(Clone, PartialEq)]
enum Bound {
    Upload,
    External(wgpu::Buffer),
}

/// Colour (multisampled), depth-stencil and, headless, the resolved picture and its readback buffer.
struct Targets {
    width: u32,
    height: u32,
    msaa: Option<wgpu::TextureView>,
    depth: wgpu::TextureView,
    headless: Option<Headless>,
}

struct Headless {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    readback: wgpu::Buffer,
    padded_row: u32,
}

struct Pipelines {
    cloth_vertices: wgpu::ComputePipeline,
    compute_layout: wgpu::BindGroupLayout,
    ground: wgpu::RenderPipeline,
    shadow: wgpu::RenderPipeline,
    solid: wgpu::RenderPipeline,
    cloth: wgpu::RenderPipeline,
}

/// A mesh on the device.
struct Mesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
}

/// A vertex or storage buffer rewritten every picture, grown as needed.
struct Growable {
    label: &'static str,
    usage: wgpu::BufferUsages,
    buffer: wgpu::Buffer,
}

impl Growable {
    fn new(device: &wgpu::Device, label: &'static str, usage: wgpu::BufferUsages, size: u64) -> Self {
        let usage = usage | wgpu::BufferUsages::COPY_DST;
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size,
            usage,
            mapped_at_creation: false,
        });
        Growable { label, usage, buffer }
    }

    /// Writes `data`; true when the buffer had to be made anew (bind groups naming it are stale).
    fn write(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, data: &[u8]) -> bool {
        let grew = data.len() as u64 > self.buffer.size();
        if grew {
            let size = (data.len() as u64).next_power_of_two();
            self.buffer = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(self.label),
                size,
                usage: self.usage,
                mapped_at_creation: false,
            });
        }
        if !data.is_empty() {
            queue.write_buffer(&self.buffer, 0, data);
        }
        grew
    }
}

const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth24PlusStencil8;
/// The headless picture's format: shading is linear, stored as sRGB.
pub const HEADLESS_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// The stencil value the first floor leaves, where the cloth's contact shadow may fall.
const SHADOW_FLOOR_STENCIL: u32 = 1;

/// Draws cloth, colliders and floor; headless into images or into a window's surface.
pub struct Renderer {
    gpu: GpuContext,
    format: wgpu::TextureFormat,
    samples: u32,
    options: RenderOptions,
    stage: Option<Bounds>,
    pipelines: Pipelines,
    frame: wgpu::Buffer,
    frame_layout: wgpu::BindGroupLayout,
    frame_bind: wgpu::BindGroup,
    sphere_mesh: Mesh,
    cube_mesh: Mesh,
    solids: Growable,
    floors: Growable,
    casters: Growable,
    targets: Targets,
    cloth: Option<ClothGpu>,
}

impl Renderer {
    /// A renderer for `width x height` pictures on the first suitable adapter
    /// (lavapipe where there is no GPU), with [`RenderOptions::default`].
    pub fn headless(width: u32, height: u32) -> Result<Renderer, RenderError> {
        let gpu = GpuContext::request().map_err(RenderError::from_gpu)?;
        Self::headless_with(gpu, width, height, RenderOptions::default())
    }

    /// A headless renderer on a given device, e.g. the one a GPU solver runs on,
    /// so that [`ClothSource::Buffer`] can read the solver's buffer in place.
    pub fn headless_with(
        gpu: GpuContext,
        width: u32,
        height: u32,
        options: RenderOptions,
    ) -> Result<Renderer, RenderError> {
        Self::new(gpu, HEADLESS_FORMAT, width, height, options, true)
    }

    /// A renderer that draws into texture views of `format` (a window's surface), see [`Renderer::draw`].
    pub fn for_target(
        gpu: GpuContext,
        format: wgpu::TextureFormat,
        width: u32,
        height: u32,
        options: RenderOptions,
    ) -> Result<Renderer, RenderError> {
        Self::new(gpu, format, width, height, options, false)
    }

    fn new(
        gpu: GpuContext,
        format: wgpu::TextureFormat,
        width: u32,
        height: u32,
        options: RenderOptions,
        headless: bool,
    ) -> Result<Renderer, RenderError> {
        if width == 0 || height == 0 {
            return Err(RenderError::BadInput(format!(
                "picture size {width}x{height}: both sides must be at least 1 pixel"
            )));
        }
        let max = gpu.device.limits().max_texture_dimension_2d;
        if width > max || height > max {
            return Err(RenderError::BadInput(format!(
                "picture size {width}x{height}: this adapter draws at most {max}x{max}"
            )));
        }
        let want = options.msaa.max(1);
        let supports =
            |f: wgpu::TextureFormat| gpu.adapter.get_texture_format_features(f).flags.sample_count_supported(want);
        let samples = if want > 1 && supports(format) && supports(DEPTH_FORMAT) { want } else { 1 };
        let device = &gpu.device;

        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("frame"),
            entries: &[
                layout_entry(0, wgpu::ShaderStages::VERTEX_FRAGMENT, wgpu::BufferBindingType::Uniform),
                layout_entry(1, wgpu::ShaderStages::FRAGMENT, wgpu::BufferBindingType::Storage { read_only: true }),
            ],
        });
        let compute_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("cloth_vertices"),
            entries: &[
                layout_entry(0, wgpu::ShaderStages::COMPUTE, wgpu::BufferBindingType::Uniform),
                layout_entry(1, wgpu::ShaderStages::COMPUTE, wgpu::BufferBindingType::Storage { read_only: true }),
                layout_entry(2, wgpu::ShaderStages::COMPUTE, wgpu::BufferBindingType::Storage { read_only: false }),
            ],
        });
        let pipelines = Pipelines::new(device, format, samples, &frame_layout, compute_layout);
        let frame = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("frame"),
            size: std::mem::size_of::<FrameUniforms>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let casters = Growable::new(
            device,
            "shadow casters",
            wgpu::BufferUsages::STORAGE,
            16 * std::mem::size_of::<Caster>() as u64,
        );
        let frame_bind = frame_bind_group(device, &frame_layout, &frame, &casters.buffer);
        let mesh = |label: &str, (v, i): (Vec<[f32; 4]>, Vec<u32>)| Mesh {
            vertices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytemuck::cast_slice(&v),
                usage: wgpu::BufferUsages::VERTEX,
            }),
            indices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytemuck::cast_slice(&i),
                usage: wgpu::BufferUsages::INDEX,
            }),
            index_count: i.len() as u32,
        };
        let sphere_mesh = mesh("sphere mesh", scenery::uv_sphere(48, 24));
        let cube_mesh = mesh("rounded cube mesh", scenery::rounded_cube(6));
        let solids = Growable::new(
            device,
            "solid instances",
            wgpu::BufferUsages::VERTEX,
            16 * std::mem::size_of::<SolidInstance>() as u64,
        );
        let floors = Growable::new(
            device,
            "floor instances",
            wgpu::BufferUsages::VERTEX,
            4 * std::mem::size_of::<FloorInstance>() as u64,
        );
        let targets = Targets::new(device, format, samples, width, height, headless);
        Ok(Renderer {
            gpu,
            format,
            samples,
            options,
            stage: None,
            pipelines,
            frame,
            frame_layout,
            frame_bind,
            sphere_mesh,
            cube_mesh,
            solids,
            floors,
            casters,
            targets,
            cloth: None,
        })
    }

    /// The device and adapter this renderer draws with.
    pub fn gpu(&self) -> &GpuContext {
        &self.gpu
    }

    /// Picture size in pixels.
    pub fn size(&self) -> (u32, u32) {
        (self.targets.width, self.targets.height)
    }

    /// Width / height of the picture.
    pub fn aspect(&self) -> f32 {
        self.targets.width as f32 / self.targets.height as f32
    }

    /// Samples per pixel actually used (4, or 1 where the adapter cannot multisample).
    pub fn msaa_samples(&self) -> u32 {
        self.samples
    }

    /// How pictures are drawn.
    pub fn options(&self) -> &RenderOptions {
        &self.options
    }

    /// Changes colours, checker, ground or light from the next picture on
    /// (`msaa` is fixed when the renderer is made).
    pub fn set_options(&mut self, options: RenderOptions) {
        self.options = RenderOptions { msaa: self.options.msaa, ..options };
    }

    /// Sets the box a plane collider's floor is laid out around: a square
    /// centred under the box's centre, reaching 2.5 times the box's radius to
    /// each side, tiles about a quarter of the radius wide. Set it to a run's
    /// [`crate::scene_bounds`] so the floor stays put from picture to picture
    /// ([`Renderer::render_frames`] and the viewer do). `None` (the default):
    /// each picture's own box, its cloth (if on the CPU) and solid colliders.
    pub fn set_stage(&mut self, stage: Option<Bounds>) {
        self.stage = stage;
    }

    /// The box set by [`Renderer::set_stage`].
    pub fn stage(&self) -> Option<Bounds> {
        self.stage
    }

    /// Changes the picture size (e.g. when a window is resized).
    pub fn resize(&mut self, width: u32, height: u32) {
        if (width, height) != self.size() && width > 0 && height > 0 {
            let headless = self.targets.headless.is_some();
            self.targets = Targets::new(&self.gpu.device, self.format, self.samples, width, height, headless);
        }
    }

    /// Draws `snapshot` seen by `camera` and reads the picture back.
    pub fn render(&mut self, snapshot: &Snapshot, camera: &Camera) -> Result<RgbaImage, RenderError> {
        self.render_source(&snapshot.mesh, ClothSource::Positions(&snapshot.positions), &snapshot.colliders, camera)
    }

    /// Draws the cloth `mesh` with positions from `source`, and `colliders`, and reads the picture back.
    /// Only for headless renderers (see [`Renderer::headless`]).
    pub fn render_source(
        &mut self,
        mesh: &ClothMesh,
        source: ClothSource<'_>,
        colliders: &[ColliderShape],
        camera: &Camera,
    ) -> Result<RgbaImage, RenderError> {
        let Some(h) = &self.targets.headless else {
            return Err(RenderError::BadInput(
                "render_source needs a headless renderer; a window's renderer draws with Renderer::draw".into(),
            ));
        };
        let view = h.view.clone();
        let mut encoder = self.draw(mesh, source, colliders, camera, &view)?;
        let h = self.targets.headless.as_ref().expect("checked above");
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &h.texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &h.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(h.padded_row),
                    rows_per_image: Some(self.targets.height),
                },
            },
            wgpu::Extent3d { width: self.targets.width, height: self.targets.height, depth_or_array_layers: 1 },
        );
        self.gpu.queue.submit([encoder.finish()]);
        read_texture_buffer(
            &self.gpu.device,
            &h.readback,
            h.padded_row,
            self.targets.width,
            self.targets.height,
            self.format,
        )
    }

    /// Records one picture into `target` (a view of a texture of the renderer's format
    /// and size, e.g. a window's surface texture) and returns the encoder, not yet
    /// submitted, so the caller can add copies (screenshots) before submitting.
    /// CPU positions and the colliders are queued for upload at once.
    pub fn draw(
        &mut self,
        mesh: &ClothMesh,
        source: ClothSource<'_>,
        colliders: &[ColliderShape],
        camera: &Camera,
        target: &wgpu::TextureView,
    ) -> Result<wgpu::CommandEncoder, RenderError> {
        mesh.validate()?;
        self.prepare_cloth(mesh, source)?;
        // What the picture holds, for the ground's height and a floor without a stage.
        let mut content = solid_bounds(colliders);
        if let ClothSource::Positions(p) = source {
            for q in p {
                content.include(Vec3::from(*q));
            }
        }
        let ground_y = self.options.ground_y.unwrap_or_else(|| ground_height(&content));
        let colors = self.colors();
        let floors = scenery::floors(colliders, &self.stage.unwrap_or(content), ground_y, camera, &colors);
        let (solids, spheres) = scenery::solid_instances(colliders, &colors);
        let mut casters = scenery::casters(colliders);
        let caster_count = casters.len() as u32;
        if casters.is_empty() {
            casters.push(Caster { a: [0.0; 4], b: [0.0; 4] }); // a binding is never empty
        }
        let (device, queue) = (&self.gpu.device, &self.gpu.queue);
        self.floors.write(device, queue, bytemuck::cast_slice(&floors));
        self.solids.write(device, queue, bytemuck::cast_slice(&solids));
        if self.casters.write(device, queue, bytemuck::cast_slice(&casters)) {
            self.frame_bind = frame_bind_group(device, &self.frame_layout, &self.frame, &self.casters.buffer);
        }
        let uniforms = self.frame_uniforms(camera, &floors[0], caster_count);
        queue.write_buffer(&self.frame, 0, bytemuck::bytes_of(&uniforms));

        let cloth = self.cloth.as_ref().expect("prepared above");
        let (_, cloth_bind) = cloth.bind.as_ref().expect("prepared above");
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("picture") });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("cloth_vertices"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.pipelines.cloth_vertices);
            pass.set_bind_group(0, cloth_bind, &[]);
            pass.dispatch_workgroups((mesh.nx as u32).div_ceil(16), (mesh.ny as u32).div_ceil(16), 1);
        }
        let bg = self.options.palette.background.map(srgb_to_linear);
        let (view, resolve) = match &self.targets.msaa {
            Some(m) => (m, Some(target)),
            None => (target, None),
        };
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("scene"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target: resolve,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color {
                            r: bg[0] as f64,
                            g: bg[1] as f64,
                            b: bg[2] as f64,
                            a: 1.0,
                        }),
                        store: if resolve.is_some() { wgpu::StoreOp::Discard } else { wgpu::StoreOp::Store },
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.targets.depth,
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Discard }),
                    stencil_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(0), store: wgpu::StoreOp::Discard }),
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_bind_group(0, &self.frame_bind, &[]);
            // The first floor marks where the cloth's shadow may fall; any other
            // floor drawn over it takes that away again.
            pass.set_pipeline(&self.pipelines.ground);
            pass.set_vertex_buffer(0, self.floors.buffer.slice(..));
            pass.set_stencil_reference(SHADOW_FLOOR_STENCIL);
            pass.draw(0..6, 0..1);
            if floors.len() > 1 {
                pass.set_stencil_reference(0);
                pass.draw(0..6, 1..floors.len() as u32);
            }

            pass.set_pipeline(&self.pipelines.shadow);
            pass.set_stencil_reference(SHADOW_FLOOR_STENCIL);
            pass.set_vertex_buffer(0, cloth.vertices.slice(..));
            pass.set_index_buffer(cloth.index.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..cloth.index_count, 0, 0..1);

            if !solids.is_empty() {
                pass.set_pipeline(&self.pipelines.solid);
                pass.set_vertex_buffer(1, self.solids.buffer.slice(..));
                for (mesh, range) in
                    [(&self.sphere_mesh, 0..spheres as u32), (&self.cube_mesh, spheres as u32..solids.len() as u32)]
                {
                    if !range.is_empty() {
                        pass.set_vertex_buffer(0, mesh.vertices.slice(..));
                        pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
                        pass.draw_indexed(0..mesh.index_count, 0, range);
                    }
                }
            }

            pass.set_pipeline(&self.pipelines.cloth);
            pass.set_vertex_buffer(0, cloth.vertices.slice(..));
            pass.set_index_buffer(cloth.index.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..cloth.index_count, 0, 0..1);
        }
        Ok(encoder)
    }

    /// Runs only the `cloth_vertices` pass for `snapshot` and reads its output back:
    /// the positions, texture coordinates and smooth normals the cloth is drawn with.
    pub fn cloth_vertices(&mut self, snapshot: &Snapshot) -> Result<Vec<ClothVertex>, RenderError> {
        snapshot.mesh.validate()?;
        self.prepare_cloth(&snapshot.mesh, ClothSource::Positions(&snapshot.positions))?;
        let cloth = self.cloth.as_ref().expect("prepared above");
        let size = cloth.vertices.size();
        let readback = self.gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("cloth vertices readback"),
            size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut encoder =
            self.gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("cloth vertices") });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("cloth_vertices"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.pipelines.cloth_vertices);
            pass.set_bind_group(0, &cloth.bind.as_ref().expect("prepared above").1, &[]);
            pass.dispatch_workgroups((snapshot.mesh.nx as u32).div_ceil(16), (snapshot.mesh.ny as u32).div_ceil(16), 1);
        }
        encoder.copy_buffer_to_buffer(&cloth.vertices, 0, &readback, 0, size);
        self.gpu.queue.submit([encoder.finish()]);
        let bytes = map_read(&self.gpu.device, &readback)?;
        Ok(bytemuck::pod_collect_to_vec(&bytes[..snapshot.mesh.points() * std::mem::size_of::<ClothVertex>()]))
    }

    /// Makes (or keeps) the buffers of `mesh` and binds `source`'s positions.
    fn prepare_cloth(&mut self, mesh: &ClothMesh, source: ClothSource<'_>) -> Result<(), RenderError> {
        let n = mesh.points();
        let device = &self.gpu.device;
        if self.cloth.as_ref().is_none_or(|c| c.mesh != *mesh) {
            let index = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("cloth indices"),
                contents: bytemuck::cast_slice(&mesh.triangles),
                usage: wgpu::BufferUsages::INDEX,
            });
            let vertices = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("cloth vertices"),
                size: (n * std::mem::size_of::<ClothVertex>()) as u64,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            });
            let grid = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("cloth grid"),
                size: std::mem::size_of::<ClothGridUniforms>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let upload = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("cloth positions upload"),
                size: (n * 12) as u64,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            self.cloth = Some(ClothGpu {
                mesh: mesh.clone(),
                index_count: 3 * mesh.triangles.len() as u32,
                index,
                vertices,
                grid,
                grid_now: None,
                upload,
                bind: None,
            });
        }
        let cloth = self.cloth.as_mut().expect("made above");
        let (bound, layout) = match source {
            ClothSource::Positions(p) => {
                if p.len() != n {
                    return Err(RenderError::BadInput(format!(
                        "{} positions for a {} x {} grid of {n} points",
                        p.len(),
                        mesh.nx,
                        mesh.ny
                    )));
                }
                self.gpu.queue.write_buffer(&cloth.upload, 0, bytemuck::cast_slice(p));
                (Bound::Upload, PositionLayout::PACKED_XYZ)
            }
            ClothSource::Buffer { buffer, layout } => {
                let need = 4 * (layout.offset as u64 + (n as u64 - 1) * layout.stride as u64 + 3);
                if layout.stride < 3 || buffer.size() < need {
                    return Err(RenderError::BadInput(format!(
                        "position buffer of {} bytes with stride {} and offset {} cannot hold {n} points ({need} bytes needed)",
                        buffer.size(),
                        layout.stride,
                        layout.offset
                    )));
                }
                if !buffer.usage().contains(wgpu::BufferUsages::STORAGE) {
                    return Err(RenderError::BadInput(
                        "the position buffer needs BufferUsages::STORAGE to be read by the renderer".into(),
                    ));
                }
                (Bound::External(buffer.clone()), layout)
            }
        };
        let grid =
            ClothGridUniforms { nx: mesh.nx as u32, ny: mesh.ny as u32, stride: layout.stride, offset: layout.offset };
        if cloth.grid_now != Some(grid) {
            self.gpu.queue.write_buffer(&cloth.grid, 0, bytemuck::bytes_of(&grid));
            cloth.grid_now = Some(grid);
        }
        if cloth.bind.as_ref().is_none_or(|(b, _)| *b != bound) {
            let positions = match &bound {
                Bound::Upload => cloth.upload.as_entire_binding(),
                Bound::External(b) => b.as_entire_binding(),
            };
            let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("cloth_vertices"),
                layout: &self.pipelines.compute_layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: cloth.grid.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 1, resource: positions },
                    wgpu::BindGroupEntry { binding: 2, resource: cloth.vertices.as_entire_binding() },
                ],
            });
            cloth.bind = Some((bound, group));
        }
        Ok(())
    }

    fn colors(&self) -> Colors {
        let p = &self.options.palette;
        let lin = |c: [u8; 3]| c.map(srgb_to_linear);
        Colors {
            sphere: lin(p.sphere),
            capsule: lin(p.capsule),
            rounded_box: lin(p.rounded_box),
            plane: lin(p.plane),
            ground: lin(p.ground),
        }
    }

    fn frame_uniforms(&self, camera: &Camera, shadow_floor: &FloorInstance, casters: u32) -> FrameUniforms {
        let o = &self.options;
        let p = &o.palette;
        let color = |c: [u8; 3]| {
            let l = c.map(srgb_to_linear);
            [l[0], l[1], l[2], 1.0]
        };
        let light = Vec3::from(o.light_dir).try_normalize().unwrap_or(Vec3::Y);
        let n = Vec3::from_slice(&shadow_floor.normal_fade);
        let d = n.dot(Vec3::from_slice(&shadow_floor.center_extent));
        let cells = o.checker_cells as f32;
        FrameUniforms {
            view_proj: camera.view_proj(self.aspect()).to_cols_array_2d(),
            eye: camera.eye.extend(1.0).to_array(),
            light_dir: [light.x, light.y, light.z, o.ambient.clamp(0.0, 1.0)],
            cloth_front: color(p.cloth_front),
            cloth_back: color(p.cloth_back),
            background: color(p.background),
            shadow_floor: [n.x, n.y, n.z, d],
            checker: [
                cells,
                cells,
                if o.checker_cells > 0 { o.checker_darkening.clamp(0.0, 1.0) } else { 0.0 },
                o.shadow_falloff_m,
            ],
            counts: [casters, 0, 0, 0],
        }
    }
}

fn frame_bind_group(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    frame: &wgpu::Buffer,
    casters: &wgpu::Buffer,
) -> wgpu::BindGroup {
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("frame"),
        layout,
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: frame.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 1, resource: casters.as_entire_binding() },
        ],
    })
}

impl Targets {
    fn new(
        device: &wgpu::Device,
        format: wgpu::TextureFormat,
        samples: u32,
        width: u32,
        height: u32,
        headless: bool,
    ) -> Self {
        let size = wgpu::Extent3d { width, height, depth_or_array_layers: 1 };
        let texture = |label, format, samples, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size,
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let msaa = (samples > 1).then(|| {
            texture("msaa colour", format, samples, wgpu::TextureUsages::RENDER_ATTACHMENT)
                .create_view(&Default::default())
        });
        let depth = texture("depth", DEPTH_FORMAT, samples, wgpu::TextureUsages::RENDER_ATTACHMENT)
            .create_view(&Default::default());
        let headless = headless.then(|| {
            let t =
                texture("picture", format, 1, wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC);
            let padded_row = (4 * width).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
            let readback = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("picture readback"),
                size: padded_row as u64 * height as u64,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            Headless { view: t.create_view(&Default::default()), texture: t, readback, padded_row }
        });
        Targets { width, height, msaa, depth, headless }
    }
}

impl Pipelines {
    fn new(
        device: &wgpu::Device,
        format: wgpu::TextureFormat,
        samples: u32,
        frame_layout: &wgpu::BindGroupLayout,
        compute_layout: wgpu::BindGroupLayout,
    ) -> Self {
        let module = |label: &str, src: &'static str| {
            device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(label),
                source: wgpu::ShaderSource::Wgsl(Cow::Borrowed(src)),
            })
        };
        let compute_pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("cloth_vertices"),
            bind_group_layouts: &[Some(&compute_layout)],
            immediate_size: 0,
        });
        let cv = module("cloth_vertices.wgsl", shaders::CLOTH_VERTICES);
        let cloth_vertices = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("cloth_vertices"),
            layout: Some(&compute_pl),
            module: &cv,
            entry_point: Some("cloth_vertices"),
            compilation_options: Default::default(),
            cache: None,
        });
        let draw_pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("draw"),
            bind_group_layouts: &[Some(frame_layout)],
            immediate_size: 0,
        });
        const CLOTH_ATTRS: [wgpu::VertexAttribute; 2] = wgpu::vertex_attr_array![0 => Float32x4, 1 => Float32x4];
        const SOLID_MESH_ATTRS: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![0 => Float32x4];
        const SOLID_INSTANCE_ATTRS: [wgpu::VertexAttribute; 6] = wgpu::vertex_attr_array![
            1 => Float32x4, 2 => Float32x4, 3 => Float32x4, 4 => Float32x4, 5 => Float32x4, 6 => Float32x4
        ];
        const FLOOR_ATTRS: [wgpu::VertexAttribute; 5] =
            wgpu::vertex_attr_array![0 => Float32x4, 1 => Float32x4, 2 => Float32x4, 3 => Float32x4, 4 => Float32x4];
        let cloth_layout = wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<ClothVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &CLOTH_ATTRS,
        };
        let solid_mesh_layout = wgpu::VertexBufferLayout {
            array_stride: 16,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &SOLID_MESH_ATTRS,
        };
        let solid_instance_layout = wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<SolidInstance>() as u64,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &SOLID_INSTANCE_ATTRS,
        };
        let floor_layout = wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<FloorInstance>() as u64,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &FLOOR_ATTRS,
        };
        let opaque = wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: wgpu::StencilState::default(),
            bias: wgpu::DepthBiasState::default(),
        };
        // The floors leave the stencil reference where they are drawn, and
        // stand back a little in depth, so a cloth lying on a floor (exactly on
        // its plane) is drawn over it rather than fighting it.
        let mark = wgpu::StencilFaceState {
            compare: wgpu::CompareFunction::Always,
            fail_op: wgpu::StencilOperation::Keep,
            depth_fail_op: wgpu::StencilOperation::Keep,
            pass_op: wgpu::StencilOperation::Replace,
        };
        let floor_depth = wgpu::DepthStencilState {
            stencil: wgpu::StencilState { front: mark, back: mark, read_mask: 0xff, write_mask: 0xff },
            bias: wgpu::DepthBiasState { constant: 4, slope_scale: 1.5, clamp: 0.0 },
            ..opaque.clone()
        };
        let once = wgpu::StencilFaceState {
            compare: wgpu::CompareFunction::Equal,
            fail_op: wgpu::StencilOperation::Keep,
            depth_fail_op: wgpu::StencilOperation::Keep,
            pass_op: wgpu::StencilOperation::IncrementClamp,
        };
        let shadow_depth = wgpu::DepthStencilState {
            depth_write_enabled: Some(false),
            depth_compare: Some(wgpu::CompareFunction::LessEqual),
            stencil: wgpu::StencilState { front: once, back: once, read_mask: 0xff, write_mask: 0xff },
            ..opaque.clone()
        };
        let multiply = wgpu::BlendState {
            color: wgpu::BlendComponent {
                src_factor: wgpu::BlendFactor::Dst,
                dst_factor: wgpu::BlendFactor::Zero,
                operation: wgpu::BlendOperation::Add,
            },
            alpha: wgpu::BlendComponent::REPLACE,
        };
        let make = |label: &str,
                    src: &'static str,
                    vs: &str,
                    fs: &str,
                    buffers: &[Option<wgpu::VertexBufferLayout<'_>>],
                    cull: Option<wgpu::Face>,
                    depth: wgpu::DepthStencilState,
                    blend: Option<wgpu::BlendState>| {
            let m = module(label, src);
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&draw_pl),
                vertex: wgpu::VertexState {
                    module: &m,
                    entry_point: Some(vs),
                    compilation_options: Default::default(),
                    buffers,
                },
                primitive: wgpu::PrimitiveState {
                    cull_mode: cull,
                    front_face: wgpu::FrontFace::Ccw,
                    ..Default::default()
                },
                depth_stencil: Some(depth),
                multisample: wgpu::MultisampleState { count: samples, ..Default::default() },
                fragment: Some(wgpu::FragmentState {
                    module: &m,
                    entry_point: Some(fs),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState { format, blend, write_mask: wgpu::ColorWrites::ALL })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        Pipelines {
            cloth_vertices,
            compute_layout,
            // Culled from below, so a camera under the floor sees the cloth's underside.
            ground: make(
                "ground.wgsl",
                shaders::GROUND,
                "vs_ground",
                "fs_ground",
                &[Some(floor_layout)],
                Some(wgpu::Face::Back),
                floor_depth,
                None,
            ),
            shadow: make(
                "shadow.wgsl",
                shaders::SHADOW,
                "vs_shadow",
                "fs_shadow",
                &[Some(cloth_layout.clone())],
                None,
                shadow_depth,
                Some(multiply),
            ),
            solid: make(
                "solid.wgsl",
                shaders::SOLID,
                "vs_solid",
                "fs_solid",
                &[Some(solid_mesh_layout), Some(solid_instance_layout)],
                Some(wgpu::Face::Back),
                opaque.clone(),
                None,
            ),
            // Both faces: the back face has its own colour.
            cloth: make(
                "cloth.wgsl",
                shaders::CLOTH,
                "vs_cloth",
                "fs_cloth",
                &[Some(cloth_layout)],
                None,
                opaque,
                None,
            ),
        }
    }
}

fn layout_entry(
    binding: u32,
    visibility: wgpu::ShaderStages,
    ty: wgpu::BufferBindingType,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer { ty, has_dynamic_offset: false, min_binding_size: None },
        count: None,
    }
}

/// sRGB byte to linear intensity.
pub fn srgb_to_linear(c: u8) -> f32 {
    let c = c as f32 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Waits for `buffer` to map and copies its bytes out.
fn map_read(device: &wgpu::Device, buffer: &wgpu::Buffer) -> Result<Vec<u8>, RenderError> {
    let (tx, rx) = std::sync::mpsc::channel();
    buffer.slice(..).map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| RenderError::Readback(e.to_string()))?;
    rx.recv().map_err(|e| RenderError::Readback(e.to_string()))?.map_err(|e| RenderError::Readback(e.to_string()))?;
    let bytes = buffer.slice(..).get_mapped_range().map_err(|e| RenderError::Readback(e.to_string()))?.to_vec();
    buffer.unmap();
    Ok(bytes)
}

/// Reads a copied texture (rows padded to `padded_row` bytes) into an RGBA image.
pub(crate) fn read_texture_buffer(
    device: &wgpu::Device,
    buffer: &wgpu::Buffer,
    padded_row: u32,
    width: u32,
    height: u32,
    format: wgpu::TextureFormat,
) -> Result<RgbaImage, RenderError> {
    let bytes = map_read(device, buffer)?;
    let mut out = Vec::with_capacity((4 * width * height) as usize);
    for row in bytes.chunks(padded_row as usize).take(height as usize) {
        out.extend_from_slice(&row[..(4 * width) as usize]);
    }
    if matches!(format, wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb) {
        for px in out.chunks_exact_mut(4) {
            px.swap(0, 2);
        }
    }
    RgbaImage::from_raw(width, height, out).ok_or_else(|| RenderError::Readback("picture buffer too small".into()))
}
