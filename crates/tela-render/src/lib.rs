//! tela-render: pictures of tela's cloth, headless to PNG and live in a window.
//!
//! - [`Renderer`] draws a [`Snapshot`] (or a cloth whose positions are in a GPU
//!   buffer, [`ClothSource::Buffer`]) seen by a [`Camera`] into an `RgbaImage`:
//!   the cloth as a lit, two-sided mesh with smooth normals, front and back in
//!   their own colours, an optional checker so stretching shows; the sphere; a
//!   ground with soft contact shadows; 4x MSAA.
//! - [`render_frames`] simulates a solver up to chosen frames, once, and draws them;
//!   [`compose_side_by_side`] lays pictures out with labels, like the paper's tables.
//! - [`view::run`] opens a window with an orbit camera and live controls
//!   ([`view::KEY_HELP`]); `frames` + `screenshot` make it testable.
//!
//! Shaders live in `src/shaders/*.wgsl`; every uniform struct is mirrored by a
//! `#[repr(C)]` type in [`uniforms`], sizes checked against naga's layout in the tests.
//!
//! ```no_run
//! use tela_render::{Camera, Renderer, Snapshot, View};
//! let scene = tela::Scene::load("paper-static")?;
//! let mut solver = tela::Simulation::cpu(&scene, tela::Precision::F64);
//! let pictures = tela_render::render_frames(&mut solver, &[0, 150], &[View::Front], (640, 360))?;
//! pictures[1].image.save("frame_0150.png")?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod camera;
pub mod compose;
pub mod error;
pub mod frames;
pub mod gpu;
pub mod renderer;
pub mod snapshot;
pub mod uniforms;
pub mod view;

pub use camera::{Bounds, Camera, View};
pub use compose::{compose_side_by_side, draw_text, ComposeStyle};
pub use error::RenderError;
pub use frames::{render_frames, RenderedFrame};
pub use gpu::GpuContext;
pub use renderer::{ClothSource, Palette, PositionLayout, RenderOptions, Renderer};
pub use snapshot::{scene_bounds, ClothMesh, Snapshot, SphereShape};
pub use view::{Backend, SolverFactory, ViewOptions, ViewReport};

/// Writes `image` as a PNG, creating the folder it goes in.
pub fn save_png(image: &image::RgbaImage, path: &std::path::Path) -> Result<(), RenderError> {
    let save_err = |e: &dyn std::fmt::Display| RenderError::Save { path: path.to_path_buf(), reason: e.to_string() };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| save_err(&e))?;
    }
    image.save_with_format(path, image::ImageFormat::Png).map_err(|e| save_err(&e))
}
