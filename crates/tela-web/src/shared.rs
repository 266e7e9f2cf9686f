//! [`SharedGpu`]: one GPU backend that a [`tela::Simulation`] steps while the
//! page keeps a handle to it, to draw from its buffers and to read its results
//! asynchronously ([`tela_gpu::Readback`]). `Simulation` owns its backend as a
//! `Box<dyn Backend>`; the handle is the other owner.

use std::sync::{Arc, Mutex, MutexGuard};

use tela::{Backend, BackendInfo, ColliderAt, ColliderFrame, FrameMetrics, PointState, SolverError};
use tela_gpu::GpuBackend;

/// A [`GpuBackend`] with two owners; clone it for the second.
#[derive(Clone)]
pub struct SharedGpu(Arc<Mutex<GpuBackend>>);

impl SharedGpu {
    /// Wraps `backend`.
    pub fn new(backend: GpuBackend) -> Self {
        SharedGpu(Arc::new(Mutex::new(backend)))
    }

    /// The backend (one thread on the web: a lock is never contended).
    pub fn lock(&self) -> MutexGuard<'_, GpuBackend> {
        self.0.lock().unwrap_or_else(|p| p.into_inner())
    }
}

impl Backend for SharedGpu {
    fn info(&self) -> BackendInfo {
        self.lock().info()
    }
    fn step_frame(&mut self, colliders: &[ColliderFrame]) -> Result<(), SolverError> {
        self.lock().step_frame(colliders)
    }
    fn finish(&mut self) -> Result<(), SolverError> {
        self.lock().finish()
    }
    fn reset(&mut self) -> Result<(), SolverError> {
        self.lock().reset()
    }
    fn read_points(&mut self) -> Result<PointState, SolverError> {
        self.lock().read_points()
    }
    fn write_points(&mut self, s: &PointState) -> Result<(), SolverError> {
        self.lock().write_points(s)
    }
    fn positions(&mut self) -> Result<Vec<[f64; 3]>, SolverError> {
        self.lock().positions()
    }
    fn velocities(&mut self) -> Result<Vec<[f64; 3]>, SolverError> {
        self.lock().velocities()
    }
    fn metrics(&mut self, colliders: &[ColliderAt]) -> Result<FrameMetrics, SolverError> {
        self.lock().metrics(colliders)
    }
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}
