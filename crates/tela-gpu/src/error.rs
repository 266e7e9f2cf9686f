//! Set-up errors: each says what went wrong and what would fix it.

/// A GPU solver that could not be built.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    /// No adapter at all (or none matching `WGPU_ADAPTER_NAME`).
    #[error("no GPU adapter found: {message}\n  fix: install a GPU driver, or `apt-get install mesa-vulkan-drivers` for lavapipe, a CPU Vulkan device (`vulkaninfo --summary` lists what Vulkan sees)")]
    NoAdapter {
        /// What wgpu said.
        message: String,
    },
    /// The adapter would not open a device with the limits tela needs.
    #[error("the GPU adapter `{adapter}` refused a device: {message}\n  fix: update the GPU driver, or try lavapipe (`apt-get install mesa-vulkan-drivers`, then WGPU_ADAPTER_NAME=llvmpipe)")]
    RequestDevice {
        /// The adapter's name.
        adapter: String,
        /// What wgpu said.
        message: String,
    },
    /// The cloth needs more than the device allows.
    #[error("the cloth needs {what} of {needed} bytes but `{adapter}` allows {limit}\n  fix: use a smaller grid (cloth.nx, cloth.ny) or a GPU with more memory")]
    TooLarge {
        /// Which resource.
        what: &'static str,
        /// How much of it the cloth needs.
        needed: u64,
        /// How much the device allows.
        limit: u64,
        /// The adapter's name.
        adapter: String,
    },
    /// The device rejected a buffer, shader or pipeline.
    #[error("the GPU rejected tela's {what}: {message}\n  fix: this is a bug in tela-gpu or the driver; report it with the output of `tela gpu-info`")]
    Setup {
        /// What was being built.
        what: String,
        /// What wgpu said.
        message: String,
    },
}
