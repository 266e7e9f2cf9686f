//! What can go wrong when drawing, each with how to fix it.

use std::path::PathBuf;

/// A run-time failure of the renderer or viewer.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// No wgpu adapter: no GPU driver and no software Vulkan.
    #[error(
        "no graphics adapter found ({0}). Install a GPU driver, or for software rendering on the CPU \
         install lavapipe: `apt-get install mesa-vulkan-drivers` (WGPU_BACKEND=vulkan selects it)"
    )]
    NoAdapter(String),
    /// The adapter refused to open a device.
    #[error("the graphics adapter `{adapter}` refused to open a device: {reason}. Update the GPU driver, or install `mesa-vulkan-drivers` for lavapipe")]
    NoDevice {
        /// The adapter's name.
        adapter: String,
        /// What it said.
        reason: String,
    },
    /// No window system to open a window on.
    #[error(
        "cannot open a window: {0}. The viewer needs a display: run it on a desktop, set DISPLAY \
         (or WAYLAND_DISPLAY), or run it under a virtual X server: `xvfb-run -a tela view ...` \
         (`apt-get install xvfb`)"
    )]
    NoDisplay(String),
    /// The window could not be drawn into.
    #[error("cannot draw into the window: {0}. Try another backend with WGPU_BACKEND=vulkan or WGPU_BACKEND=gl")]
    Surface(String),
    /// Reading a rendered image back from the GPU failed.
    #[error("reading the rendered image back failed: {0}")]
    Readback(String),
    /// The cloth data does not fit the grid it claims.
    #[error("bad cloth data: {0}")]
    BadInput(String),
    /// The solver failed while simulating frames for a picture.
    #[error(transparent)]
    Solver(#[from] tela::SolverError),
    /// Writing a PNG failed.
    #[error("cannot write {path}: {reason}")]
    Save {
        /// The file.
        path: PathBuf,
        /// Why not.
        reason: String,
    },
    /// Another failure of the GPU set-up.
    #[error(transparent)]
    Gpu(tela_gpu::GpuError),
}

impl RenderError {
    /// The renderer's error for a failure to open the device ([`tela_gpu::GpuContext::request`]).
    pub fn from_gpu(e: tela_gpu::GpuError) -> RenderError {
        match e {
            tela_gpu::GpuError::NoAdapter { message } => RenderError::NoAdapter(message),
            tela_gpu::GpuError::RequestDevice { adapter, message } => {
                RenderError::NoDevice { adapter, reason: message }
            }
            e => RenderError::Gpu(e),
        }
    }
}
