//! The device tela computes and draws on: one adapter, device and queue,
//! shared by the GPU solver and the renderer (tela-render draws the solver's
//! buffers in place, so both must be on the same device).

use serde::Serialize;

use crate::error::GpuError;

/// An adapter with its device and queue, and what the adapter said about itself.
/// Build one with [`GpuContext::request`] (headless) or [`GpuContext::for_surface`]
/// (a window), or wrap a device you already have with [`GpuContext::from_parts`].
/// Every field is a cheap handle: clone the context to share the device.
#[derive(Debug, Clone)]
pub struct GpuContext {
    /// The instance the adapter came from (a window's surface is made on it).
    pub instance: wgpu::Instance,
    /// The adapter the device was opened on.
    pub adapter: wgpu::Adapter,
    /// The device.
    pub device: wgpu::Device,
    /// The device's queue.
    pub queue: wgpu::Queue,
    /// `adapter.get_info()`, kept for reports.
    pub info: wgpu::AdapterInfo,
}

impl GpuContext {
    /// Picks an adapter (high performance first; `WGPU_BACKEND` and
    /// `WGPU_ADAPTER_NAME` are honoured) and opens a device with the limits
    /// tela needs: WebGPU's defaults, with the adapter's buffer-size and
    /// texture-size limits.
    pub fn request() -> Result<GpuContext, GpuError> {
        pollster::block_on(Self::request_async())
    }

    /// [`GpuContext::request`], awaitable.
    pub async fn request_async() -> Result<GpuContext, GpuError> {
        Self::open(Self::instance(), None).await
    }

    /// For a window: an adapter that can present to `surface`, on `instance`,
    /// the one the surface was made from (see [`GpuContext::instance`]).
    pub fn for_surface(instance: wgpu::Instance, surface: &wgpu::Surface<'_>) -> Result<GpuContext, GpuError> {
        pollster::block_on(Self::open(instance, Some(surface)))
    }

    /// A wgpu instance with the backends `WGPU_BACKEND` names (e.g. `vulkan`,
    /// `gl`), by default Vulkan, Metal and DX12.
    pub fn instance() -> wgpu::Instance {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::PRIMARY);
        wgpu::Instance::new(desc)
    }

    /// Wraps an existing device (as wgpu's examples inject one into tests).
    pub fn from_parts(
        instance: wgpu::Instance,
        adapter: wgpu::Adapter,
        device: wgpu::Device,
        queue: wgpu::Queue,
    ) -> Self {
        let info = adapter.get_info();
        Self { instance, adapter, device, queue, info }
    }

    /// "name (backend, device type)", for reports, e.g.
    /// `"llvmpipe (LLVM 15.0.6, 256 bits) (Vulkan, Cpu)"`.
    pub fn describe(&self) -> String {
        format!("{} ({:?}, {:?})", self.info.name, self.info.backend, self.info.device_type)
    }

    async fn open(instance: wgpu::Instance, surface: Option<&wgpu::Surface<'_>>) -> Result<GpuContext, GpuError> {
        let adapter = pick_adapter(&instance, surface).await?;
        let info = adapter.get_info();
        let desc = wgpu::DeviceDescriptor {
            label: Some("tela"),
            required_features: wgpu::Features::empty(),
            required_limits: limits_for(&adapter),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        };
        let (device, queue) = adapter
            .request_device(&desc)
            .await
            .map_err(|e| GpuError::RequestDevice { adapter: info.name.clone(), message: e.to_string() })?;
        Ok(Self { instance, adapter, device, queue, info })
    }
}

async fn pick_adapter(
    instance: &wgpu::Instance,
    surface: Option<&wgpu::Surface<'_>>,
) -> Result<wgpu::Adapter, GpuError> {
    match std::env::var("WGPU_ADAPTER_NAME") {
        Ok(name) => {
            let want = name.to_lowercase();
            let all = instance.enumerate_adapters(wgpu::Backends::all()).await;
            let found = all.into_iter().find(|a| {
                a.get_info().name.to_lowercase().contains(&want) && surface.is_none_or(|s| a.is_surface_supported(s))
            });
            found.ok_or_else(|| GpuError::NoAdapter {
                message: match surface {
                    None => format!("no adapter's name contains `{name}` (WGPU_ADAPTER_NAME)"),
                    Some(_) => {
                        format!("no adapter whose name contains `{name}` (WGPU_ADAPTER_NAME) can draw into the window")
                    }
                },
            })
        }
        Err(_) => instance
            .request_adapter(&wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::HighPerformance,
                compatible_surface: surface,
                ..Default::default()
            })
            .await
            .map_err(|e| GpuError::NoAdapter { message: e.to_string() }),
    }
}

/// WebGPU's default limits (or the downlevel ones where the adapter falls
/// short), raised to the adapter's own for what grows with the cloth (buffer
/// sizes, workgroup counts) and with the picture (texture size).
fn limits_for(adapter: &wgpu::Adapter) -> wgpu::Limits {
    let supported = adapter.limits();
    let base = if wgpu::Limits::default().check_limits(&supported) {
        wgpu::Limits::default()
    } else {
        wgpu::Limits::downlevel_defaults()
    };
    wgpu::Limits {
        max_storage_buffer_binding_size: supported.max_storage_buffer_binding_size,
        max_buffer_size: supported.max_buffer_size,
        max_compute_workgroups_per_dimension: supported.max_compute_workgroups_per_dimension,
        max_texture_dimension_2d: supported.max_texture_dimension_2d,
        ..base
    }
}

/// The limits tela's kernels depend on, as `wgpu::Limits` names them.
#[derive(Debug, Clone, Serialize)]
#[allow(missing_docs)] // each field is the `wgpu::Limits` field of the same name
pub struct LimitsUsed {
    pub max_storage_buffer_binding_size: u64,
    pub max_buffer_size: u64,
    pub max_storage_buffers_per_shader_stage: u32,
    pub max_uniform_buffer_binding_size: u64,
    pub min_uniform_buffer_offset_alignment: u32,
    pub max_compute_invocations_per_workgroup: u32,
    pub max_compute_workgroup_size_x: u32,
    pub max_compute_workgroup_size_y: u32,
    pub max_compute_workgroups_per_dimension: u32,
    pub max_compute_workgroup_storage_size: u32,
}

impl LimitsUsed {
    /// The ones of `l`.
    pub fn of(l: &wgpu::Limits) -> Self {
        Self {
            max_storage_buffer_binding_size: l.max_storage_buffer_binding_size,
            max_buffer_size: l.max_buffer_size,
            max_storage_buffers_per_shader_stage: l.max_storage_buffers_per_shader_stage,
            max_uniform_buffer_binding_size: l.max_uniform_buffer_binding_size,
            min_uniform_buffer_offset_alignment: l.min_uniform_buffer_offset_alignment,
            max_compute_invocations_per_workgroup: l.max_compute_invocations_per_workgroup,
            max_compute_workgroup_size_x: l.max_compute_workgroup_size_x,
            max_compute_workgroup_size_y: l.max_compute_workgroup_size_y,
            max_compute_workgroups_per_dimension: l.max_compute_workgroups_per_dimension,
            max_compute_workgroup_storage_size: l.max_compute_workgroup_storage_size,
        }
    }

    /// Whether the fused small-cloth kernel (one 16 x 16 workgroup) can run.
    pub fn fused_supported(&self) -> bool {
        self.max_compute_invocations_per_workgroup >= 256
            && self.max_compute_workgroup_size_x >= 16
            && self.max_compute_workgroup_size_y >= 16
    }
}

/// What `tela gpu-info` prints: the adapter and the limits the solver uses.
#[derive(Debug, Clone, Serialize)]
pub struct AdapterReport {
    /// The adapter's name, e.g. `llvmpipe (LLVM 15.0.6, 256 bits)`.
    pub name: String,
    /// The graphics API, lower case (`vulkan`, `metal`, `dx12`, `gl`).
    pub backend: String,
    /// The driver's name.
    pub driver: String,
    /// The driver's version and other details.
    pub driver_info: String,
    /// `DiscreteGpu`, `IntegratedGpu`, `Cpu` (software, e.g. lavapipe), ...
    pub device_type: String,
    /// PCI vendor id.
    pub vendor: u32,
    /// PCI device id.
    pub device: u32,
    /// The device's limits that tela depends on.
    pub limits: LimitsUsed,
    /// Whether the fused small-cloth kernel can run ([`LimitsUsed::fused_supported`]).
    pub fused_small_cloth: bool,
}

impl AdapterReport {
    /// The report of the device `ctx` opened.
    pub fn of(ctx: &GpuContext) -> Self {
        let limits = LimitsUsed::of(&ctx.device.limits());
        let i = &ctx.info;
        Self {
            name: i.name.clone(),
            backend: format!("{:?}", i.backend).to_lowercase(),
            driver: i.driver.clone(),
            driver_info: i.driver_info.clone(),
            device_type: format!("{:?}", i.device_type),
            vendor: i.vendor,
            device: i.device,
            fused_small_cloth: limits.fused_supported(),
            limits,
        }
    }
}

/// Opens the device a [`crate::GpuBackend::new`] would use and describes it.
pub fn adapter_report() -> Result<AdapterReport, GpuError> {
    Ok(AdapterReport::of(&GpuContext::request()?))
}
