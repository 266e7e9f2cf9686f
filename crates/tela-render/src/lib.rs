//! tela-render: pictures of tela's cloth, headless to PNG and live in a window.
//!
//! - [`Renderer`] draws a [`Snapshot`] (or a cloth whose positions are in a GPU
//!   buffer, [`ClothSource::Buffer`]) seen by a [`Camera`] into an `RgbaImage`:
//!   the cloth as a lit, two-sided mesh with smooth normals, front and back in
//!   their own colours, an optional checker so stretching shows; every
//!   collider ([`ColliderShape`]: spheres, capsules, rounded boxes, and planes
//!   as a finite checkered floor); otherwise a ground; soft contact shadows;
//!   4x MSAA. It runs on a [`GpuContext`], tela-gpu's, so it can share the GPU
//!   solver's device and draw the solver's buffers in place.
//! - [`render_frames`] simulates a solver up to chosen frames, once, and draws them;
//!   [`compose_side_by_side`] lays pictures out with labels, like the paper's tables.
//! - [`run_viewer`] (feature `viewer`, on by default; off for the web) opens a window with an orbit camera and live controls
//!   ([`KEY_HELP`]); `frames` + `screenshot` make it testable.
//!
//! Shaders live in `src/shaders/*.wgsl` ([`shaders`]); every uniform and
//! storage struct is mirrored by a `#[repr(C)]` type, sizes checked against
//! naga's layout in the tests ([`WGSL_SIZES`]).
//!
//! ```no_run
//! use tela_render::View;
//! let scene = tela::Scene::load("paper-static")?;
//! let mut solver = tela::Simulation::cpu(&scene, tela::Precision::F64);
//! let pictures = tela_render::render_frames(&mut solver, &[0, 150], &[View::Front], (640, 360))?;
//! pictures[1].image.save("frame_0150.png")?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![warn(missing_docs)]

mod camera;
mod compose;
mod error;
mod frames;
mod pacing;
mod renderer;
mod scenery;
mod shapes;
mod size;
mod snapshot;
mod uniforms;
#[cfg(feature = "viewer")]
mod view;

pub use camera::{Bounds, Camera, View, DEFAULT_FOV_Y_DEG};
pub use compose::{compose_side_by_side, draw_text, text_height, text_width, ComposeStyle};
pub use error::RenderError;
pub use frames::{render_frames, RenderedFrame};
pub use pacing::{Pace, Pacer, STEP_BUDGET_S};
pub use renderer::{
    shaders, srgb_to_linear, ClothSource, Palette, PositionLayout, RenderOptions, Renderer, HEADLESS_FORMAT,
};
pub use shapes::ColliderShape;
pub use size::{parse_size, MAX_IMAGE_SIDE};
pub use snapshot::{scene_bounds, ClothMesh, Snapshot};
pub use tela_gpu::GpuContext;
pub use uniforms::{ClothVertex, WGSL_SIZES};
#[cfg(feature = "viewer")]
pub use view::{run as run_viewer, IntegratorFactory, SolverFactory, ViewOptions, ViewReport, KEY_HELP};

/// Writes `image` as a PNG, creating the folder it goes in.
pub fn save_png(image: &image::RgbaImage, path: &std::path::Path) -> Result<(), RenderError> {
    let save_err = |e: &dyn std::fmt::Display| RenderError::Save { path: path.to_path_buf(), reason: e.to_string() };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| save_err(&e))?;
    }
    image.save_with_format(path, image::ImageFormat::Png).map_err(|e| save_err(&e))
}
