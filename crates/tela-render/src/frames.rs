//! Pictures of chosen frames of a run, simulated once in order.

use image::RgbaImage;
use tela::Simulation;

use crate::camera::{Camera, View};
use crate::error::RenderError;
use crate::renderer::Renderer;
use crate::snapshot::{scene_bounds, Snapshot};

/// One picture of [`render_frames`].
#[derive(Debug, Clone)]
pub struct RenderedFrame {
    /// Frames completed when the picture was taken (0 = the starting state).
    pub frame: u64,
    /// The view it was taken from.
    pub view: View,
    /// The picture.
    pub image: RgbaImage,
}

/// Simulates `solver` up to each of `frames` and draws each from each of `views`
/// on a new headless renderer of `size` (width, height) pixels.
/// See [`Renderer::render_frames`].
pub fn render_frames(
    solver: &mut Simulation,
    frames: &[u64],
    views: &[View],
    size: (u32, u32),
) -> Result<Vec<RenderedFrame>, RenderError> {
    Renderer::headless(size.0, size.1)?.render_frames(solver, frames, views)
}

impl Renderer {
    /// Simulates `solver` up to each of `frames` and draws each from each of `views`.
    ///
    /// 1. The frames are sorted and de-duplicated; if the first is behind the
    ///    solver's current frame, the solver is reset once, otherwise it goes on from where it is.
    /// 2. The solver steps forward frame by frame, once in all: never from
    ///    scratch per picture. Each wanted frame is drawn as it is reached.
    /// 3. Every picture of the run uses the same cameras, framed on the scene's
    ///    rest box, colliders and floor ([`scene_bounds`]), so frames and runs with
    ///    different responses compare side by side; a plane collider's floor is
    ///    laid out around the same box ([`Renderer::set_stage`]) in every picture.
    ///
    /// Pictures come back in frame order, and within a frame in `views` order.
    pub fn render_frames(
        &mut self,
        solver: &mut Simulation,
        frames: &[u64],
        views: &[View],
    ) -> Result<Vec<RenderedFrame>, RenderError> {
        let mut wanted = frames.to_vec();
        wanted.sort_unstable();
        wanted.dedup();
        if wanted.first().is_some_and(|&f| f < solver.frame()) {
            solver.reset()?;
        }
        let bounds = scene_bounds(solver.fabric(), solver.colliders());
        let cameras: Vec<Camera> = views.iter().map(|&v| Camera::framing(v, &bounds, self.aspect())).collect();
        let stage = self.stage();
        self.set_stage(Some(bounds));
        let out = self.render_frames_on(solver, &wanted, views, &cameras);
        self.set_stage(stage);
        out
    }

    fn render_frames_on(
        &mut self,
        solver: &mut Simulation,
        wanted: &[u64],
        views: &[View],
        cameras: &[Camera],
    ) -> Result<Vec<RenderedFrame>, RenderError> {
        let mut out = Vec::with_capacity(wanted.len() * views.len());
        for &f in wanted {
            while solver.frame() < f {
                solver.step_frame()?;
            }
            let snap = Snapshot::from_simulation(solver)?;
            for (view, cam) in views.iter().zip(cameras) {
                out.push(RenderedFrame { frame: f, view: *view, image: self.render(&snap, cam)? });
            }
        }
        Ok(out)
    }
}
