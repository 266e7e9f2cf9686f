//! [`GpuBackend`]: the `tela::Backend` on wgpu compute shaders.
//!
//! Set-up (once, in [`GpuBackend::with_context`]): buffers, the bind group
//! layout, one bind group, and the pipelines of the scene's integrator. A frame
//! (in `step_frame`):
//! 1. Writes one [`ColliderRecord`] per collider (its poses at the frame's
//!    start and end; each substep's poses are interpolated in the shader) and
//!    their count in [`Params`].
//! 2. Encodes every substep into one compute pass and submits it once:
//!    per-stage, `substeps x (4 rk4_stage + rk4_finish)` dispatches for RK4;
//!    fused, one `fused_small_cloth` dispatch per chunk of substeps.
//! 3. Reads nothing back. `metrics` writes the colliders where they stand,
//!    runs the reduction (one layer of workgroups for the cloth's figures,
//!    one per collider) and reads one record per workgroup; `positions` /
//!    `velocities` copy the state out on demand.

use std::sync::mpsc;
use std::sync::{Arc, Mutex};

use tela::{
    Backend, BackendInfo, ColliderAt, ColliderFrame, ContactFigures, Fabric, FrameMetrics, Integrator, PointState,
    Precision, Scene, SolverError,
};

use crate::context::{GpuContext, LimitsUsed};
use crate::error::GpuError;
use crate::faces::{
    cells, face_colliders, face_record_bytes, face_step_index, step_records, swept_offset, FacePipelines,
    FACE_ITERATIONS, FACE_SWEPT_BYTES_PER_CELL,
};
use crate::layout::{
    split3, ColliderRecord, FamilyGpu, MetricsPartial, Params, Step, MAX_FAMILIES, POINT_BYTES, WORK_REGIONS,
};
use crate::shaders::shader_source;

mod readback;
pub use readback::Readback;

/// Cloths up to this many points take the fused path when [`KernelPath::Auto`]
/// chooses (16 points per invocation of the single workgroup).
pub const FUSED_MAX_POINTS: usize = 4096;
/// Point-steps per fused dispatch at the most, so one dispatch stays short
/// (GPU watchdogs; lavapipe runs a workgroup on one CPU thread).
pub const FUSED_POINT_STEPS_PER_DISPATCH: usize = 1 << 20;
/// Workgroup edge of every per-point kernel (`@workgroup_size(16, 16, 1)`).
pub const GROUP: u32 = 16;

/// Which kernels step the cloth.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum KernelPath {
    /// Fused when the cloth has at most [`FUSED_MAX_POINTS`] points, the device
    /// allows a 16 x 16 workgroup and is not a CPU device; per-stage otherwise
    /// (default). On lavapipe (a CPU device) per-stage measured faster: 185 vs
    /// 126 RK4 steps/s at 32 x 32, because a fused workgroup runs on one CPU
    /// thread. On GPUs the fused path saves ~2,000 dispatches per paper frame.
    #[default]
    Auto,
    /// One invocation per point, one dispatch per phase of each substep.
    PerStage,
    /// The whole cloth in one workgroup, many substeps per dispatch (falls back
    /// to per-stage where the device's limits do not allow it).
    FusedSmallCloth,
}

impl std::str::FromStr for KernelPath {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "auto" => Ok(Self::Auto),
            "per-stage" => Ok(Self::PerStage),
            "fused" | "fused-small-cloth" => Ok(Self::FusedSmallCloth),
            _ => Err(format!("unknown kernel path `{s}`: use auto, per-stage or fused")),
        }
    }
}

/// Tunables of the GPU backend.
#[derive(Debug, Clone, Copy, Default)]
pub struct GpuOptions {
    /// Kernel path (default: [`KernelPath::Auto`]).
    pub path: KernelPath,
}

struct Pipelines {
    /// RK4 stages 0..3 (override constant STAGE).
    rk4_stage: Vec<wgpu::ComputePipeline>,
    rk4_finish: Option<wgpu::ComputePipeline>,
    accumulate_spring_forces: wgpu::ComputePipeline,
    symplectic_euler: Option<wgpu::ComputePipeline>,
    verlet_drift: Option<wgpu::ComputePipeline>,
    verlet_accumulate_spring_forces: Option<wgpu::ComputePipeline>,
    verlet_kick: Option<wgpu::ComputePipeline>,
    fused: Option<wgpu::ComputePipeline>,
    xpbd: Option<crate::xpbd::XpbdPipelines>,
    metrics: wgpu::ComputePipeline,
    /// Face contact's passes, compiled on the first frame that needs them.
    faces: Option<FacePipelines>,
}

struct Buffers {
    params: wgpu::Buffer,
    steps: wgpu::Buffer,
    pos_hi: wgpu::Buffer,
    pos_lo: wgpu::Buffer,
    vel: wgpu::Buffer,
    work: wgpu::Buffer,
    /// `(1 + collider_capacity)` layers of one [`MetricsPartial`] per workgroup.
    partials: wgpu::Buffer,
    readback: wgpu::Buffer,
    /// `collider_capacity` [`ColliderRecord`]s (at least one: a binding cannot be empty).
    colliders: wgpu::Buffer,
    /// Face contact's per-triangle corrections (faces.wgsl).
    face_records: wgpu::Buffer,
}

/// The cloth on the GPU. See the module docs for what a frame does.
///
/// For a renderer: [`GpuBackend::position_buffers`] are `array<vec4<f32>>` of
/// `nx * ny` points in row-major order (`p = j * nx + i`), `xyz` the high and
/// low parts of the position in m (draw `hi`, or `hi + lo`), `w` of the high
/// buffer the inverse mass (0 = pinned). They carry `STORAGE | VERTEX |
/// COPY_SRC` usage and stay the same buffers for the solver's lifetime; use
/// [`GpuBackend::device`] and [`GpuBackend::queue`] to draw from them without a copy.
pub struct GpuBackend {
    scene: Scene,
    fabric: Fabric,
    ctx: GpuContext,
    limits: LimitsUsed,
    buffers: Buffers,
    layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    bind_group: wgpu::BindGroup,
    /// Records the collider buffer (and the partials) hold.
    collider_capacity: usize,
    pipelines: Pipelines,
    path: KernelPath,
    fused_chunk: u32,
    step_stride: u64,
    groups: (u32, u32),
    params: Params,
    /// Verlet: the acceleration of the current state is in `work`.
    accel_valid: bool,
    /// Frames submitted since the last reset, for error messages.
    submitted: u64,
    /// The colliders whose swept face depth the last frame computed (face
    /// contact on), empty after a reset or a state write.
    swept: Vec<u32>,
    /// The first device loss or uncaptured error, if any.
    failure: Arc<Mutex<Option<String>>>,
}

fn storage_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only: false },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

fn uniform_entry(binding: u32, dynamic: bool, size: u64) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: dynamic,
            min_binding_size: wgpu::BufferSize::new(size),
        },
        count: None,
    }
}

fn storage_read_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only: true },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

fn make_bind_group(device: &wgpu::Device, layout: &wgpu::BindGroupLayout, b: &Buffers) -> wgpu::BindGroup {
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("tela cloth"),
        layout,
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: b.params.as_entire_binding() },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &b.steps,
                    offset: 0,
                    size: wgpu::BufferSize::new(std::mem::size_of::<Step>() as u64),
                }),
            },
            wgpu::BindGroupEntry { binding: 2, resource: b.pos_hi.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 3, resource: b.pos_lo.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 4, resource: b.vel.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 5, resource: b.work.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 6, resource: b.partials.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 7, resource: b.colliders.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 8, resource: b.face_records.as_entire_binding() },
        ],
    })
}

fn buffer(device: &wgpu::Device, label: &str, size: u64, usage: wgpu::BufferUsages) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor { label: Some(label), size, usage, mapped_at_creation: false })
}

/// The buffers whose size grows with the colliders: (collider records,
/// metrics partials, readback).
fn collider_buffers(
    device: &wgpu::Device,
    capacity: usize,
    workgroups: u64,
    point_bytes: u64,
) -> (wgpu::Buffer, wgpu::Buffer, wgpu::Buffer) {
    let records = (capacity.max(1) * std::mem::size_of::<ColliderRecord>()) as u64;
    let partial_bytes = (1 + capacity as u64) * workgroups * std::mem::size_of::<MetricsPartial>() as u64;
    (
        buffer(device, "colliders", records, wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST),
        buffer(device, "metrics partials", partial_bytes, wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC),
        buffer(
            device,
            "readback",
            (2 * point_bytes).max(partial_bytes),
            wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        ),
    )
}

impl GpuBackend {
    /// Opens the default device ([`GpuContext::request`]) and builds the backend.
    pub fn new(scene: &Scene) -> Result<GpuBackend, GpuError> {
        Self::with_context(scene, GpuContext::request()?, GpuOptions::default())
    }

    /// Builds the backend on `ctx`'s device (injected, as in wgpu's examples).
    pub fn with_context(scene: &Scene, ctx: GpuContext, options: GpuOptions) -> Result<GpuBackend, GpuError> {
        pollster::block_on(Self::with_context_async(scene, ctx, options))
    }

    /// [`GpuBackend::with_context`], awaitable: on the web the device answers
    /// its error scopes only once the browser's event loop runs.
    pub async fn with_context_async(
        scene: &Scene,
        ctx: GpuContext,
        options: GpuOptions,
    ) -> Result<GpuBackend, GpuError> {
        let fabric = Fabric::from_scene(scene);
        let n = fabric.points();
        let (nx, ny) = (fabric.nx as u32, fabric.ny as u32);
        let device = &ctx.device;
        let limits = LimitsUsed::of(&device.limits());
        let adapter = ctx.info.name.clone();

        let work_bytes = WORK_REGIONS * n as u64 * POINT_BYTES;
        if work_bytes > limits.max_storage_buffer_binding_size || work_bytes > limits.max_buffer_size {
            return Err(GpuError::TooLarge {
                what: "a scratch storage buffer",
                needed: work_bytes,
                limit: limits.max_storage_buffer_binding_size.min(limits.max_buffer_size),
                adapter,
            });
        }
        let groups = (nx.div_ceil(GROUP), ny.div_ceil(GROUP));
        if groups.0.max(groups.1) > limits.max_compute_workgroups_per_dimension {
            return Err(GpuError::TooLarge {
                what: "workgroups along one axis",
                needed: groups.0.max(groups.1) as u64,
                limit: limits.max_compute_workgroups_per_dimension as u64,
                adapter,
            });
        }
        if fabric.families.len() > MAX_FAMILIES {
            return Err(GpuError::Setup {
                what: "spring families".into(),
                message: format!("{} families, the kernels hold {MAX_FAMILIES}", fabric.families.len()),
            });
        }

        let failure: Arc<Mutex<Option<String>>> = Arc::new(Mutex::new(None));
        {
            let f = failure.clone();
            device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| record(&f, e.to_string())));
            let f = failure.clone();
            device.set_device_lost_callback(move |reason, message| {
                record(&f, format!("device lost ({reason:?}): {message}"))
            });
        }

        // Face contact runs between the substeps, which the fused path does not leave.
        let faces_in_scene = scene.resolved_colliders().iter().any(|(_, c)| c.faces);
        let path = match options.path {
            // XPBD has per-stage kernels only (xpbd.wgsl).
            _ if scene.solver.integrator == Integrator::Xpbd => KernelPath::PerStage,
            KernelPath::PerStage => KernelPath::PerStage,
            _ if faces_in_scene => KernelPath::PerStage,
            KernelPath::FusedSmallCloth if limits.fused_supported() => KernelPath::FusedSmallCloth,
            KernelPath::Auto
                if limits.fused_supported()
                    && n <= FUSED_MAX_POINTS
                    && ctx.info.device_type != wgpu::DeviceType::Cpu =>
            {
                KernelPath::FusedSmallCloth
            }
            _ => KernelPath::PerStage,
        };
        let substeps = scene.substeps();
        let fused_chunk = (FUSED_POINT_STEPS_PER_DISPATCH / n).clamp(1, substeps as usize) as u32;
        let step_stride = (limits.min_uniform_buffer_offset_alignment as u64).max(std::mem::size_of::<Step>() as u64);

        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let oom = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let usage_state = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST;
        let buffer = |label: &str, size: u64, usage: wgpu::BufferUsages| buffer(device, label, size, usage);
        let point_bytes = n as u64 * POINT_BYTES;
        let collider_capacity = scene.resolved_colliders().len();
        let (colliders, partials, readback) =
            collider_buffers(device, collider_capacity, (groups.0 * groups.1) as u64, point_bytes);
        let buffers = Buffers {
            params: buffer(
                "params",
                std::mem::size_of::<Params>() as u64,
                wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            ),
            steps: buffer(
                "steps",
                step_records(substeps, collider_capacity, step_stride).len() as u64,
                wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            ),
            pos_hi: buffer("pos_hi", point_bytes, usage_state | wgpu::BufferUsages::VERTEX),
            pos_lo: buffer("pos_lo", point_bytes, usage_state | wgpu::BufferUsages::VERTEX),
            vel: buffer("vel", 2 * point_bytes, usage_state),
            work: buffer("work", work_bytes, wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST),
            partials,
            readback,
            colliders,
            face_records: buffer("face records", face_record_bytes(nx, ny, collider_capacity), usage_state),
        };
        ctx.queue.write_buffer(&buffers.steps, 0, &step_records(substeps, collider_capacity, step_stride));

        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("tela cloth"),
            entries: &[
                uniform_entry(0, false, std::mem::size_of::<Params>() as u64),
                uniform_entry(1, true, std::mem::size_of::<Step>() as u64),
                storage_entry(2),
                storage_entry(3),
                storage_entry(4),
                storage_entry(5),
                storage_entry(6),
                storage_read_entry(7),
                storage_entry(8),
            ],
        });
        let bind_group = make_bind_group(device, &layout, &buffers);
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("tela cloth"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let module = |name: &str| -> Result<wgpu::ShaderModule, GpuError> {
            let source = shader_source(name).ok_or_else(|| GpuError::Setup {
                what: format!("shader module {name}"),
                message: "unknown module".into(),
            })?;
            Ok(device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(name),
                source: wgpu::ShaderSource::Wgsl(source.into()),
            }))
        };
        let per_stage = module("per_stage")?;
        let metrics_module = module("metrics")?;
        let pipeline = |m: &wgpu::ShaderModule, entry: &str, constants: &[(&str, f64)]| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(&pipeline_layout),
                module: m,
                entry_point: Some(entry),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants,
                    zero_initialize_workgroup_memory: false,
                },
                cache: None,
            })
        };
        let integrator = scene.solver.integrator;
        let fused_code = f64::from(match integrator {
            Integrator::Rk4 => crate::layout::INTEGRATOR_RK4,
            Integrator::SymplecticEuler => crate::layout::INTEGRATOR_SYMPLECTIC_EULER,
            Integrator::Verlet => crate::layout::INTEGRATOR_VERLET,
            // Never fused (see `path`).
            Integrator::Xpbd => crate::layout::INTEGRATOR_RK4,
        });
        let per_stage_needed = path == KernelPath::PerStage;
        let pipelines = Pipelines {
            rk4_stage: if per_stage_needed && integrator == Integrator::Rk4 {
                (0..4).map(|k| pipeline(&per_stage, "rk4_stage", &[("STAGE", k as f64)])).collect()
            } else {
                Vec::new()
            },
            rk4_finish: (per_stage_needed && integrator == Integrator::Rk4)
                .then(|| pipeline(&per_stage, "rk4_finish", &[])),
            accumulate_spring_forces: pipeline(&per_stage, "accumulate_spring_forces", &[]),
            symplectic_euler: (per_stage_needed && integrator == Integrator::SymplecticEuler)
                .then(|| pipeline(&per_stage, "symplectic_euler", &[])),
            verlet_drift: (per_stage_needed && integrator == Integrator::Verlet)
                .then(|| pipeline(&per_stage, "verlet_drift", &[])),
            verlet_accumulate_spring_forces: (per_stage_needed && integrator == Integrator::Verlet)
                .then(|| pipeline(&per_stage, "verlet_accumulate_spring_forces", &[])),
            verlet_kick: (per_stage_needed && integrator == Integrator::Verlet)
                .then(|| pipeline(&per_stage, "verlet_kick", &[])),
            fused: if path == KernelPath::FusedSmallCloth {
                let fused_module = module("fused_small_cloth")?;
                Some(pipeline(&fused_module, "fused_small_cloth", &[("INTEGRATOR", fused_code)]))
            } else {
                None
            },
            xpbd: if integrator == Integrator::Xpbd {
                let m = module("xpbd")?;
                Some(crate::xpbd::XpbdPipelines::new(&tela::xpbd_constants(scene), |e, c| pipeline(&m, e, c)))
            } else {
                None
            },
            metrics: pipeline(&metrics_module, "metrics_reduce", &[]),
            faces: if faces_in_scene {
                Some(FacePipelines::new(device, &module("faces")?, &pipeline_layout))
            } else {
                None
            },
        };
        if let Some(e) = oom.pop().await {
            return Err(GpuError::TooLarge {
                what: "buffers",
                needed: work_bytes + 4 * point_bytes,
                limit: 0,
                adapter: format!("{} (out of memory: {e})", ctx.info.name),
            });
        }
        if let Some(e) = scope.pop().await {
            return Err(GpuError::Setup { what: "buffers, shaders or pipelines".into(), message: e.to_string() });
        }

        let mut params = Params {
            nx,
            ny,
            n: n as u32,
            families: fabric.families.len() as u32,
            dt: scene.step_s() as f32,
            half_dt: (scene.step_s() as f32) * 0.5,
            sixth_dt: (scene.step_s() as f32) / 6.0,
            substeps,
            gravity: scene.solver.gravity_m_s2.map(|g| g as f32),
            point_mass: fabric.point_mass as f32,
            fused_chunk,
            one: 1.0,
            ..Params::default()
        };
        for (slot, f) in params.family.iter_mut().zip(&fabric.families) {
            *slot = FamilyGpu {
                k: f.k as f32,
                c: f.c as f32,
                rest: f.rest_m as f32,
                di: f.di,
                dj: f.dj as i32,
                ..FamilyGpu::default()
            };
        }
        let mut solver = GpuBackend {
            scene: scene.clone(),
            limits,
            buffers,
            layout,
            pipeline_layout,
            bind_group,
            collider_capacity,
            pipelines,
            path,
            fused_chunk,
            step_stride,
            groups,
            params,
            accel_valid: false,
            submitted: 0,
            swept: Vec::new(),
            failure,
            fabric,
            ctx,
        };
        solver.rest();
        Ok(solver)
    }

    /// The path the solver runs (never `Auto`).
    pub fn kernel_path(&self) -> KernelPath {
        self.path
    }

    /// Substeps per dispatch on the fused path.
    pub fn fused_chunk(&self) -> u32 {
        self.fused_chunk
    }

    /// The limits the solver was built against.
    pub fn limits(&self) -> &LimitsUsed {
        &self.limits
    }

    /// The position buffers `(hi, lo)`, for drawing without a copy (see the type's docs).
    pub fn position_buffers(&self) -> (&wgpu::Buffer, &wgpu::Buffer) {
        (&self.buffers.pos_hi, &self.buffers.pos_lo)
    }

    /// The device the cloth lives on.
    pub fn device(&self) -> &wgpu::Device {
        &self.ctx.device
    }

    /// The device's queue.
    pub fn queue(&self) -> &wgpu::Queue {
        &self.ctx.queue
    }

    /// The context the backend was built on.
    pub fn context(&self) -> &GpuContext {
        &self.ctx
    }

    /// Blocks until every submitted frame has run (for timing).
    pub fn wait_idle(&self) -> Result<(), SolverError> {
        self.ctx.device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| self.lost(e.to_string()))?;
        self.check()
    }

    fn lost(&self, message: String) -> SolverError {
        SolverError::DeviceLost { frame: self.submitted, message }
    }

    /// The recorded device loss or GPU error, as an error.
    fn check(&self) -> Result<(), SolverError> {
        let failure = self.failure.lock().map(|f| f.clone()).unwrap_or_else(|p| p.into_inner().clone());
        match failure {
            Some(message) => Err(self.lost(message)),
            None => Ok(()),
        }
    }

    /// Compiles the face passes if no frame needed them before; the fused
    /// path cannot run them (it chooses per-stage when the scene has faces).
    fn prepare_faces(&mut self) -> Result<(), SolverError> {
        if self.pipelines.fused.is_some() {
            return Err(SolverError::Backend(
                "face contact (`faces = true`) needs the per-stage kernels, and this GPU backend was built for the \
                 fused path: build it for a scene with faces, or with KernelPath::PerStage"
                    .into(),
            ));
        }
        if self.pipelines.faces.is_none() {
            let source = shader_source("faces").ok_or_else(|| SolverError::Backend("no faces shader module".into()))?;
            let device = &self.ctx.device;
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("faces"),
                source: wgpu::ShaderSource::Wgsl(source.into()),
            });
            self.pipelines.faces = Some(FacePipelines::new(device, &module, &self.pipeline_layout));
        }
        Ok(())
    }

    /// Collider `k`'s deepest face over the last frame's steps (faces.wgsl
    /// `faces_swept_depth`), or NaN where the GPU did not compute it: a
    /// collider without face contact, or no frame since a reset or a write.
    fn swept_depth(&self, k: u32) -> Result<f64, SolverError> {
        if !self.swept.contains(&k) {
            return Ok(f64::NAN);
        }
        let (nx, ny) = (self.params.nx, self.params.ny);
        let bytes = cells(nx, ny) * FACE_SWEPT_BYTES_PER_CELL;
        if bytes == 0 {
            return Ok(0.0);
        }
        let mut encoder = self.encoder();
        let at = swept_offset(nx, ny, k as usize);
        encoder.copy_buffer_to_buffer(&self.buffers.face_records, at, &self.buffers.readback, 0, bytes);
        let raw = self.submit_and_map(encoder, bytes)?;
        let f: &[f32] = bytemuck::cast_slice(&raw);
        Ok(f.chunks(4).map(|c| c[0] as f64).fold(0.0, f64::max))
    }

    /// Writes `records` to the collider buffer (grown if it is too small)
    /// and their count into [`Params`].
    fn write_colliders(&mut self, records: &[ColliderRecord]) {
        if records.len() > self.collider_capacity {
            let workgroups = (self.groups.0 * self.groups.1) as u64;
            let point_bytes = self.fabric.points() as u64 * POINT_BYTES;
            let (colliders, partials, readback) =
                collider_buffers(&self.ctx.device, records.len(), workgroups, point_bytes);
            (self.buffers.colliders, self.buffers.partials, self.buffers.readback) = (colliders, partials, readback);
            let substeps = self.scene.substeps();
            let steps = step_records(substeps, records.len(), self.step_stride);
            self.buffers.steps = buffer(
                &self.ctx.device,
                "steps",
                steps.len() as u64,
                wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            );
            self.ctx.queue.write_buffer(&self.buffers.steps, 0, &steps);
            let bytes = face_record_bytes(self.params.nx, self.params.ny, records.len());
            self.buffers.face_records = buffer(
                &self.ctx.device,
                "face records",
                bytes,
                wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
            );
            self.bind_group = make_bind_group(&self.ctx.device, &self.layout, &self.buffers);
            self.collider_capacity = records.len();
        }
        if !records.is_empty() {
            self.ctx.queue.write_buffer(&self.buffers.colliders, 0, bytemuck::cast_slice(records));
        }
        self.params.colliders = records.len() as u32;
        self.ctx.queue.write_buffer(&self.buffers.params, 0, bytemuck::bytes_of(&self.params));
    }

    fn dispatch(&self, pass: &mut wgpu::ComputePass<'_>, pipeline: &wgpu::ComputePipeline, s: u32) {
        self.dispatch_at(pass, pipeline, (s.max(1) - 1) as u64);
    }

    /// `pipeline` over the point grid with step record `index`.
    fn dispatch_at(&self, pass: &mut wgpu::ComputePass<'_>, pipeline: &wgpu::ComputePipeline, index: u64) {
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, &self.bind_group, &[(index * self.step_stride) as u32]);
        pass.dispatch_workgroups(self.groups.0, self.groups.1, 1);
    }

    /// Face contact after substep `s`: each collider of `faces` in order,
    /// [`FACE_ITERATIONS`] Jacobi iterations each (docs/physics.md §9).
    fn encode_faces(&self, pass: &mut wgpu::ComputePass<'_>, faces: &[u32], s: u32) {
        let Some(f) = &self.pipelines.faces else { return };
        for &k in faces {
            let index = |it| face_step_index(self.scene.substeps(), self.collider_capacity, s, k, it);
            for it in 0..FACE_ITERATIONS {
                self.dispatch_at(pass, &f.triangles, index(it));
                self.dispatch_at(pass, &f.gather, index(it));
            }
            self.dispatch_at(pass, &f.velocity, index(0));
            self.dispatch_at(pass, &f.swept_depth, index(0));
        }
    }

    fn encode_frame(&self, pass: &mut wgpu::ComputePass<'_>, faces: &[u32]) {
        let substeps = self.scene.substeps();
        let p = &self.pipelines;
        let integrator = self.scene.solver.integrator;
        if integrator == Integrator::Verlet && !self.accel_valid {
            self.dispatch(pass, &p.accumulate_spring_forces, 1);
        }
        if let Some(fused) = &p.fused {
            let mut s = 1;
            while s <= substeps {
                pass.set_pipeline(fused);
                pass.set_bind_group(0, &self.bind_group, &[((s - 1) as u64 * self.step_stride) as u32]);
                pass.dispatch_workgroups(1, 1, 1);
                s += self.fused_chunk;
            }
            return;
        }
        for s in 1..=substeps {
            match integrator {
                Integrator::Rk4 => {
                    for stage in &p.rk4_stage {
                        self.dispatch(pass, stage, s);
                    }
                    if let Some(finish) = &p.rk4_finish {
                        self.dispatch(pass, finish, s);
                    }
                }
                Integrator::SymplecticEuler => {
                    self.dispatch(pass, &p.accumulate_spring_forces, s);
                    if let Some(k) = &p.symplectic_euler {
                        self.dispatch(pass, k, s);
                    }
                }
                Integrator::Verlet => {
                    if let (Some(drift), Some(forces), Some(kick)) =
                        (&p.verlet_drift, &p.verlet_accumulate_spring_forces, &p.verlet_kick)
                    {
                        self.dispatch(pass, drift, s);
                        self.dispatch(pass, forces, s);
                        self.dispatch(pass, kick, s);
                    }
                }
                Integrator::Xpbd => {
                    for k in p.xpbd.iter().flat_map(|x| x.substep()) {
                        self.dispatch(pass, k, s);
                    }
                }
            }
            self.encode_faces(pass, faces, s);
        }
    }

    /// Submits `encoder` (which has filled the first `bytes` of the readback
    /// buffer), waits, and returns those bytes.
    fn submit_and_map(&self, encoder: wgpu::CommandEncoder, bytes: u64) -> Result<Vec<u8>, SolverError> {
        self.check()?;
        self.ctx.queue.submit([encoder.finish()]);
        let slice = self.buffers.readback.slice(0..bytes);
        let (tx, rx) = mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            // The receiver waits below; a send can only fail once it has gone.
            let _ = tx.send(r);
        });
        self.ctx.device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| self.lost(e.to_string()))?;
        let mapped = match rx.recv() {
            Ok(Ok(())) => Ok(()),
            Ok(Err(e)) => Err(self.lost(format!("mapping the readback failed: {e}"))),
            Err(_) => Err(self.lost("the readback was never mapped".into())),
        };
        if let Err(e) = mapped {
            self.check()?;
            return Err(e);
        }
        let out = match slice.get_mapped_range() {
            Ok(view) => view.to_vec(),
            Err(e) => return Err(self.lost(format!("reading the mapped readback failed: {e}"))),
        };
        self.buffers.readback.unmap();
        self.check()?;
        Ok(out)
    }

    fn encoder(&self) -> wgpu::CommandEncoder {
        self.ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("tela") })
    }

    /// Reads region `hi.1` of `hi.0` and region `lo.1` of `lo.0` (n points
    /// each) and sums them in f64.
    fn read_pairs(&self, hi: (&wgpu::Buffer, u64), lo: (&wgpu::Buffer, u64)) -> Result<Vec<[f64; 3]>, SolverError> {
        let (encoder, bytes) = self.encode_pairs(hi, lo);
        let raw = self.submit_and_map(encoder, bytes)?;
        Ok(sum_pairs(&raw, self.fabric.points()))
    }

    /// Copies the two regions of [`GpuBackend::read_pairs`] into the readback
    /// buffer; returns the encoder and the bytes copied.
    fn encode_pairs(&self, hi: (&wgpu::Buffer, u64), lo: (&wgpu::Buffer, u64)) -> (wgpu::CommandEncoder, u64) {
        let bytes = self.fabric.points() as u64 * POINT_BYTES;
        let mut encoder = self.encoder();
        encoder.copy_buffer_to_buffer(hi.0, hi.1 * bytes, &self.buffers.readback, 0, bytes);
        encoder.copy_buffer_to_buffer(lo.0, lo.1 * bytes, &self.buffers.readback, bytes, bytes);
        (encoder, 2 * bytes)
    }

    /// Runs the metrics reduction against `colliders` and copies its partials
    /// into the readback buffer; returns the encoder and the bytes copied.
    fn encode_metrics(&mut self, colliders: &[ColliderAt]) -> (wgpu::CommandEncoder, u64) {
        let records: Vec<ColliderRecord> = colliders.iter().map(ColliderRecord::of_place).collect();
        self.write_colliders(&records);
        let layers = 1 + colliders.len() as u32;
        let mut encoder = self.encoder();
        {
            let mut pass = encoder
                .begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("metrics"), timestamp_writes: None });
            pass.set_pipeline(&self.pipelines.metrics);
            pass.set_bind_group(0, &self.bind_group, &[0]);
            pass.dispatch_workgroups(self.groups.0, self.groups.1, layers);
        }
        let bytes = (layers as usize * self.workgroups() * std::mem::size_of::<MetricsPartial>()) as u64;
        encoder.copy_buffer_to_buffer(&self.buffers.partials, 0, &self.buffers.readback, 0, bytes);
        (encoder, bytes)
    }

    /// Workgroups of one per-point dispatch (one metrics layer).
    fn workgroups(&self) -> usize {
        (self.groups.0 * self.groups.1) as usize
    }
}

/// `n` points of `hi` then `n` of `lo` (vec4 each), summed in f64.
fn sum_pairs(raw: &[u8], n: usize) -> Vec<[f64; 3]> {
    let f: &[f32] = bytemuck::cast_slice(raw);
    (0..n).map(|p| std::array::from_fn(|d| f[4 * p + d] as f64 + f[4 * (n + p) + d] as f64)).collect()
}

/// The frame's figures from the reduction's partials: one layer of
/// `workgroups` records for the cloth, then one per collider.
/// `swept[k]`: collider `k`'s `max_face_depth_swept_m` (NaN past its end: not computed).
fn metrics_from_partials(raw: &[u8], workgroups: usize, swept: &[f64]) -> FrameMetrics {
    let parts: &[MetricsPartial] = bytemuck::cast_slice(raw);
    let mut m = FrameMetrics { max_strain: f64::NEG_INFINITY, ..Default::default() };
    let mut non_finite = 0u64;
    let mut elastic = 0.0;
    let mut gravitational = 0.0;
    for q in &parts[..workgroups] {
        m.kinetic_j += q.kinetic as f64;
        gravitational += q.gravitational as f64;
        elastic += q.elastic as f64;
        m.max_strain = m.max_strain.max(q.max_strain as f64);
        non_finite += q.non_finite as u64;
    }
    let per_collider = parts[workgroups..]
        .chunks(workgroups)
        .zip(swept.iter().copied().chain(std::iter::repeat(f64::NAN)))
        .map(|(layer, swept)| {
            layer.iter().fold(ContactFigures::default(), |c, q| ContactFigures {
                max_point_depth_m: c.max_point_depth_m.max(q.max_point_depth as f64),
                max_face_depth_m: c.max_face_depth_m.max(q.max_face_depth as f64),
                points_inside: c.points_inside + q.points_inside as u64,
                max_face_depth_swept_m: swept,
            })
        })
        .collect();
    m.set_contacts(per_collider);
    m.potential_j = gravitational + elastic;
    m.finite = non_finite == 0;
    m
}

fn record(failure: &Mutex<Option<String>>, message: String) {
    let mut f = failure.lock().unwrap_or_else(|p| p.into_inner());
    if f.is_none() {
        *f = Some(message);
    }
}

impl GpuBackend {
    /// The cloth at rest, zero velocity, scratch cleared.
    fn rest(&mut self) {
        let zero = vec![[0.0; 3]; self.fabric.points()];
        let rest = PointState {
            pos_hi: self.fabric.rest_positions.iter().map(|p| split3(*p).0.map(f64::from)).collect(),
            pos_lo: self.fabric.rest_positions.iter().map(|p| split3(*p).1.map(f64::from)).collect(),
            vel_hi: zero.clone(),
            vel_lo: zero,
            verlet_accel: None,
        };
        self.upload(&rest);
        self.submitted = 0;
    }

    /// Writes every point's state; the inverse mass rides in `pos_hi.w`.
    fn upload(&mut self, s: &PointState) {
        let v4 = |v: &[f64; 3], w: f32| [v[0] as f32, v[1] as f32, v[2] as f32, w];
        let hi: Vec<[f32; 4]> = s.pos_hi.iter().zip(&self.fabric.inv_mass).map(|(p, &w)| v4(p, w as f32)).collect();
        let lo: Vec<[f32; 4]> = s.pos_lo.iter().map(|p| v4(p, 0.0)).collect();
        let vel: Vec<[f32; 4]> = s.vel_hi.iter().chain(&s.vel_lo).map(|v| v4(v, 0.0)).collect();
        let q = &self.ctx.queue;
        q.write_buffer(&self.buffers.pos_hi, 0, bytemuck::cast_slice(&hi));
        q.write_buffer(&self.buffers.pos_lo, 0, bytemuck::cast_slice(&lo));
        q.write_buffer(&self.buffers.vel, 0, bytemuck::cast_slice(&vel));
        let mut encoder = self.encoder();
        encoder.clear_buffer(&self.buffers.work, 0, None);
        q.submit([encoder.finish()]);
        self.accel_valid = false;
        if let Some(a) = &s.verlet_accel {
            let acc: Vec<[f32; 4]> = a.iter().map(|v| v4(v, 0.0)).collect();
            let at = WORK_SUM_V * self.fabric.points() as u64 * POINT_BYTES;
            q.write_buffer(&self.buffers.work, at, bytemuck::cast_slice(&acc));
            self.accel_valid = true;
        }
    }

    /// Region `region` of `buffer`, n points of vec4, each as its three f32s.
    fn read_region(&self, buffer: &wgpu::Buffer, region: u64) -> Result<Vec<[f64; 3]>, SolverError> {
        let n = self.fabric.points();
        let bytes = n as u64 * POINT_BYTES;
        let mut encoder = self.encoder();
        encoder.copy_buffer_to_buffer(buffer, region * bytes, &self.buffers.readback, 0, bytes);
        let raw = self.submit_and_map(encoder, bytes)?;
        let f: &[f32] = bytemuck::cast_slice(&raw);
        Ok((0..n).map(|p| std::array::from_fn(|d| f[4 * p + d] as f64)).collect())
    }
}

/// Where the per-stage and fused kernels keep Verlet's acceleration (WORK_SUM_V in cloth.wgsl).
const WORK_SUM_V: u64 = 5;

impl Backend for GpuBackend {
    fn info(&self) -> BackendInfo {
        BackendInfo {
            backend: "gpu".into(),
            precision: Precision::F32,
            threads: match self.path {
                KernelPath::FusedSmallCloth => 256,
                _ => self.fabric.points(),
            },
            device: format!(
                "{} [{}]",
                self.ctx.describe(),
                match self.path {
                    KernelPath::FusedSmallCloth => "fused-small-cloth",
                    _ => "per-stage",
                }
            ),
        }
    }

    fn step_frame(&mut self, colliders: &[ColliderFrame]) -> Result<(), SolverError> {
        self.check()?;
        let records: Vec<ColliderRecord> = colliders.iter().map(ColliderRecord::of_frame).collect();
        let faces = face_colliders(colliders);
        if !faces.is_empty() {
            self.prepare_faces()?;
        }
        self.params.faces = faces.len() as u32;
        self.write_colliders(&records);
        let mut encoder = self.encoder();
        if !faces.is_empty() {
            // The swept depths are this frame's running maxima.
            let (nx, ny) = (self.params.nx, self.params.ny);
            let at = swept_offset(nx, ny, 0);
            encoder.clear_buffer(&self.buffers.face_records, at, Some(swept_offset(nx, ny, records.len()) - at));
        }
        {
            let mut pass = encoder
                .begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("frame"), timestamp_writes: None });
            self.encode_frame(&mut pass, &faces);
        }
        self.swept = faces;
        self.ctx.queue.submit([encoder.finish()]);
        // Frees finished work without waiting for this frame.
        self.ctx.device.poll(wgpu::PollType::Poll).map_err(|e| self.lost(e.to_string()))?;
        self.accel_valid = true;
        self.submitted += 1;
        self.check()
    }

    fn finish(&mut self) -> Result<(), SolverError> {
        self.wait_idle()
    }

    fn reset(&mut self) -> Result<(), SolverError> {
        self.swept.clear();
        self.rest();
        self.check()
    }

    fn read_points(&mut self) -> Result<PointState, SolverError> {
        Ok(PointState {
            pos_hi: self.read_region(&self.buffers.pos_hi, 0)?,
            pos_lo: self.read_region(&self.buffers.pos_lo, 0)?,
            vel_hi: self.read_region(&self.buffers.vel, 0)?,
            vel_lo: self.read_region(&self.buffers.vel, 1)?,
            verlet_accel: if self.accel_valid && self.scene.solver.integrator == Integrator::Verlet {
                Some(self.read_region(&self.buffers.work, WORK_SUM_V)?)
            } else {
                None
            },
        })
    }

    fn write_points(&mut self, s: &PointState) -> Result<(), SolverError> {
        self.swept.clear();
        self.upload(s);
        self.check()
    }

    fn metrics(&mut self, colliders: &[ColliderAt]) -> Result<FrameMetrics, SolverError> {
        let (encoder, bytes) = self.encode_metrics(colliders);
        let raw = self.submit_and_map(encoder, bytes)?;
        let swept = (0..colliders.len() as u32).map(|k| self.swept_depth(k)).collect::<Result<Vec<f64>, _>>()?;
        Ok(metrics_from_partials(&raw, self.workgroups(), &swept))
    }

    fn positions(&mut self) -> Result<Vec<[f64; 3]>, SolverError> {
        let (hi, lo) = (&self.buffers.pos_hi, &self.buffers.pos_lo);
        self.read_pairs((hi, 0), (lo, 0))
    }

    fn velocities(&mut self) -> Result<Vec<[f64; 3]>, SolverError> {
        let v = &self.buffers.vel;
        self.read_pairs((v, 0), (v, 1))
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}
