//! Reading results back without blocking.
//!
//! [`tela::Backend`]'s reads wait with `device.poll`, which on the web does
//! nothing: there a buffer is mapped only once the browser's event loop runs,
//! so a page must submit, return to the browser and read later. A
//! [`Readback`] is that submitted read: the same copies and the same
//! decoding as the blocking reads ([`GpuBackend::metrics`] and
//! [`GpuBackend::positions`] go through the same encoders), awaited with
//! [`Readback::read`]. Natively `read` polls the device first, so it also
//! works under `pollster::block_on`.
//!
//! One readback at a time: each maps the backend's one readback buffer, so
//! read (or drop) one before submitting the next or stepping on.

use std::future::Future;
use std::pin::Pin;
use std::sync::{Arc, Mutex};
use std::task::{Context, Poll, Waker};

use tela::{ColliderAt, FrameMetrics, SolverError};

use super::{metrics_from_partials, sum_pairs, GpuBackend};

/// Turns the mapped bytes into the result.
type Decode<T> = Box<dyn FnOnce(&[u8]) -> T>;

/// A submitted read of `T`; see the module docs.
#[must_use = "a readback holds its result until it is read"]
pub struct Readback<T> {
    device: wgpu::Device,
    buffer: wgpu::Buffer,
    bytes: u64,
    mapped: Arc<Mutex<MapState>>,
    decode: Option<Decode<T>>,
    failure: Arc<Mutex<Option<String>>>,
    frame: u64,
    /// The buffer is no longer mapped nor waiting to be (read, or the mapping failed).
    released: bool,
}

#[derive(Default)]
struct MapState {
    result: Option<Result<(), wgpu::BufferAsyncError>>,
    waker: Option<Waker>,
}

/// Ready once `map_async`'s callback has run.
struct Mapped(Arc<Mutex<MapState>>);

impl Future for Mapped {
    type Output = Result<(), wgpu::BufferAsyncError>;
    fn poll(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<Self::Output> {
        let mut s = self.0.lock().unwrap_or_else(|p| p.into_inner());
        match s.result.take() {
            Some(r) => Poll::Ready(r),
            None => {
                s.waker = Some(cx.waker().clone());
                Poll::Pending
            }
        }
    }
}

impl GpuBackend {
    /// Submits the metrics reduction of the current state against
    /// `colliders` ([`tela::Backend::metrics`] without waiting); `frame` and
    /// `time_s` are left 0 for the caller, as the backend's own metrics are;
    /// `max_face_depth_swept_m` is NaN (not read back here).
    pub fn metrics_readback(&mut self, colliders: &[ColliderAt]) -> Result<Readback<FrameMetrics>, SolverError> {
        let (encoder, bytes) = self.encode_metrics(colliders);
        let workgroups = self.workgroups();
        self.submit_readback(encoder, bytes, Box::new(move |raw| metrics_from_partials(raw, workgroups, &[])))
    }

    /// Submits a copy of the positions (hi + lo, in m; [`tela::Backend::positions`] without waiting).
    pub fn positions_readback(&mut self) -> Result<Readback<Vec<[f64; 3]>>, SolverError> {
        let (hi, lo) = (&self.buffers.pos_hi, &self.buffers.pos_lo);
        let (encoder, bytes) = self.encode_pairs((hi, 0), (lo, 0));
        let n = self.fabric.points();
        self.submit_readback(encoder, bytes, Box::new(move |raw| sum_pairs(raw, n)))
    }

    fn submit_readback<T>(
        &self,
        encoder: wgpu::CommandEncoder,
        bytes: u64,
        decode: Decode<T>,
    ) -> Result<Readback<T>, SolverError> {
        self.check()?;
        self.ctx.queue.submit([encoder.finish()]);
        let mapped = Arc::new(Mutex::new(MapState::default()));
        let m = mapped.clone();
        self.buffers.readback.slice(0..bytes).map_async(wgpu::MapMode::Read, move |r| {
            let mut s = m.lock().unwrap_or_else(|p| p.into_inner());
            s.result = Some(r);
            if let Some(w) = s.waker.take() {
                w.wake();
            }
        });
        Ok(Readback {
            device: self.ctx.device.clone(),
            buffer: self.buffers.readback.clone(),
            bytes,
            mapped,
            decode: Some(decode),
            failure: self.failure.clone(),
            frame: self.submitted,
            released: false,
        })
    }
}

impl<T> Readback<T> {
    /// Waits for the mapping (natively by polling the device; on the web by
    /// yielding to the browser) and decodes the bytes.
    pub async fn read(mut self) -> Result<T, SolverError> {
        let frame = self.frame;
        let lost = |message: String| SolverError::DeviceLost { frame, message };
        // A no-op on the web, where the browser maps the buffer while this future waits.
        self.device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| lost(e.to_string()))?;
        let mapped = Mapped(self.mapped.clone()).await;
        if mapped.is_err() {
            self.released = true;
        }
        let failure = self.failure.lock().map(|f| f.clone()).unwrap_or_else(|p| p.into_inner().clone());
        if let Some(message) = failure {
            return Err(lost(message));
        }
        mapped.map_err(|e| lost(format!("mapping the readback failed: {e}")))?;
        let decode = self.decode.take().ok_or_else(|| lost("the readback was read twice".into()))?;
        let out = match self.buffer.slice(0..self.bytes).get_mapped_range() {
            Ok(view) => decode(&view),
            Err(e) => return Err(lost(format!("reading the mapped readback failed: {e}"))),
        };
        self.buffer.unmap();
        self.released = true;
        Ok(out)
    }
}

impl<T> Drop for Readback<T> {
    /// Unread, the buffer is unmapped (a pending mapping is cancelled) so the
    /// backend can read again.
    fn drop(&mut self) {
        let failed = self.mapped.lock().map(|s| matches!(s.result, Some(Err(_)))).unwrap_or(true);
        if !self.released && !failed {
            self.buffer.unmap();
        }
    }
}
