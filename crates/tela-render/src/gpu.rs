//! The wgpu device: made once, shared by the renderer, the viewer and (later)
//! a GPU solver whose position buffer the renderer reads in place.

use crate::error::RenderError;

/// An adapter with its device and queue. `Device` and `Queue` are cheap handles:
/// clone them to share the device with a GPU solver.
#[derive(Debug, Clone)]
pub struct GpuContext {
    pub instance: wgpu::Instance,
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
}

impl GpuContext {
    /// Opens the first suitable adapter (a real GPU is preferred; lavapipe, Mesa's
    /// Vulkan on the CPU, does). `WGPU_BACKEND` (e.g. `vulkan`, `gl`) and
    /// `WGPU_ADAPTER_NAME` narrow the choice.
    pub fn new() -> Result<Self, RenderError> {
        let instance = new_instance();
        Self::with_instance(instance, None)
    }

    /// Opens an adapter that can present to `surface`, on the instance the surface was made from.
    pub fn with_instance(instance: wgpu::Instance, surface: Option<&wgpu::Surface<'_>>) -> Result<Self, RenderError> {
        let adapter = pollster::block_on(wgpu::util::initialize_adapter_from_env_or_default(&instance, surface))
            .map_err(|e| RenderError::NoAdapter(e.to_string()))?;
        let limits = adapter.limits();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("tela-render"),
            required_features: wgpu::Features::empty(),
            required_limits: limits,
            ..Default::default()
        }))
        .map_err(|e| RenderError::NoDevice { adapter: adapter.get_info().name, reason: e.to_string() })?;
        Ok(Self { instance, adapter, device, queue })
    }

    /// e.g. `"llvmpipe (LLVM 15.0.6, 256 bits) (Vulkan, Cpu)"`.
    pub fn describe(&self) -> String {
        let i = self.adapter.get_info();
        format!("{} ({:?}, {:?})", i.name, i.backend, i.device_type)
    }
}

/// A wgpu instance with the backends `WGPU_BACKEND` allows (all by default).
pub fn new_instance() -> wgpu::Instance {
    wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env())
}
