//! The device a solver runs on: requesting it, and describing it.

use serde::Serialize;

use crate::error::GpuError;

/// A device and its queue, with what the adapter said about itself. Build one
/// with [`GpuContext::request`], or wrap a device you already have (a renderer's,
/// a test harness's) with [`GpuContext::from_parts`].
#[derive(Debug, Clone)]
pub struct GpuContext {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
}

impl GpuContext {
    /// Picks an adapter (high performance first; `WGPU_BACKEND` and
    /// `WGPU_ADAPTER_NAME` are honoured) and opens a device with the limits
    /// tela needs: WebGPU's defaults, with the adapter's buffer-size limits.
    pub fn request() -> Result<GpuContext, GpuError> {
        pollster::block_on(Self::request_async())
    }

    pub async fn request_async() -> Result<GpuContext, GpuError> {
        let (adapter, limits) = pick_adapter().await?;
        let info = adapter.get_info();
        let desc = wgpu::DeviceDescriptor {
            label: Some("tela-gpu"),
            required_features: wgpu::Features::empty(),
            required_limits: limits,
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        };
        let (device, queue) = adapter
            .request_device(&desc)
            .await
            .map_err(|e| GpuError::RequestDevice { adapter: info.name.clone(), message: e.to_string() })?;
        Ok(Self { device, queue, info })
    }

    /// Wraps an existing device (as wgpu's examples inject one into tests).
    pub fn from_parts(device: wgpu::Device, queue: wgpu::Queue, info: wgpu::AdapterInfo) -> Self {
        Self { device, queue, info }
    }

    /// "name (backend)", for reports.
    pub fn describe(&self) -> String {
        format!("{} ({:?})", self.info.name, self.info.backend)
    }
}

async fn pick_adapter() -> Result<(wgpu::Adapter, wgpu::Limits), GpuError> {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::PRIMARY);
    let instance = wgpu::Instance::new(desc);
    let adapter = match std::env::var("WGPU_ADAPTER_NAME") {
        Ok(name) => {
            let want = name.to_lowercase();
            let all = instance.enumerate_adapters(wgpu::Backends::all()).await;
            let found = all.into_iter().find(|a| a.get_info().name.to_lowercase().contains(&want));
            found.ok_or_else(|| GpuError::NoAdapter {
                message: format!("no adapter's name contains `{name}` (WGPU_ADAPTER_NAME)"),
            })?
        }
        Err(_) => instance
            .request_adapter(&wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::HighPerformance,
                ..Default::default()
            })
            .await
            .map_err(|e| GpuError::NoAdapter { message: e.to_string() })?,
    };
    let supported = adapter.limits();
    let base = if wgpu::Limits::default().check_limits(&supported) {
        wgpu::Limits::default()
    } else {
        wgpu::Limits::downlevel_defaults()
    };
    let limits = wgpu::Limits {
        max_storage_buffer_binding_size: supported.max_storage_buffer_binding_size,
        max_buffer_size: supported.max_buffer_size,
        max_compute_workgroups_per_dimension: supported.max_compute_workgroups_per_dimension,
        ..base
    };
    Ok((adapter, limits))
}

/// The limits tela's kernels depend on.
#[derive(Debug, Clone, Serialize)]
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
    pub name: String,
    pub backend: String,
    pub driver: String,
    pub driver_info: String,
    pub device_type: String,
    pub vendor: u32,
    pub device: u32,
    pub limits: LimitsUsed,
    pub fused_small_cloth: bool,
}

impl AdapterReport {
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
