//! Set-up errors: each says what went wrong and what would fix it.

/// A GPU solver that could not be built.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error("no GPU adapter found: {message}\n  fix: install a GPU driver, or `apt-get install mesa-vulkan-drivers` for lavapipe, a CPU Vulkan device (`vulkaninfo --summary` lists what Vulkan sees)")]
    NoAdapter { message: String },
    #[error("the GPU adapter `{adapter}` refused a device: {message}\n  fix: update the GPU driver, or try lavapipe (`apt-get install mesa-vulkan-drivers`, then WGPU_ADAPTER_NAME=llvmpipe)")]
    RequestDevice { adapter: String, message: String },
    #[error("the cloth needs {what} of {needed} bytes but `{adapter}` allows {limit}\n  fix: use a smaller grid (cloth.nx, cloth.ny) or a GPU with more memory")]
    TooLarge { what: &'static str, needed: u64, limit: u64, adapter: String },
    #[error("the GPU backend does not run {what} yet\n  fix: {fix}")]
    Unsupported { what: String, fix: String },
    #[error("the GPU rejected tela's {what}: {message}\n  fix: this is a bug in tela-gpu or the driver; report it with the output of `tela gpu-info`")]
    Setup { what: String, message: String },
}
