//! tela-web: tela in the browser, as one static page.
//!
//! The same GPU solver (tela-gpu, the same WGSL files) and renderer
//! (tela-render) as the CLI, built for `wasm32-unknown-unknown` and run on the
//! browser's WebGPU. `bash scripts/web.sh` builds the page into `target/web/`;
//! `bash scripts/web.sh serve` serves it.
//!
//! - `Page` (web only, `src/page.rs`) is the engine the page's JavaScript (`www/main.js`)
//!   drives: it steps a [`tela::Simulation`] and reads the GPU's metrics
//!   without blocking ([`tela_gpu::Readback`]), and draws into the canvas.
//! - [`SharedGpu`] lets the simulation own the GPU backend while the page
//!   draws from it and reads it back.
//! - [`orbit`] holds the camera and mouse geometry (tested natively).

#![warn(missing_docs)]

pub mod orbit;
#[cfg(target_arch = "wasm32")]
mod page;
mod shared;

#[cfg(target_arch = "wasm32")]
pub use page::{integrators, presets, start, Page};
pub use shared::SharedGpu;
