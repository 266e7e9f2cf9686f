//! SIGINT and SIGTERM. The first asks the command to stop at the end of the
//! frame it is on: `run` then writes its outputs and a checkpoint, `render`
//! the pictures it has, and each exits with [`EXIT_CODE`]. A second signal
//! stops the process at once, with the same code.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

use signal_hook::consts::{SIGINT, SIGTERM};
use tela::SolverError;

/// The exit code of an interrupted command (128 + SIGINT, as shells report Ctrl-C).
pub const EXIT_CODE: i32 = 130;

/// The message of [`stop`]'s error, by which [`is_stop`] knows it.
const STOPPED: &str = "interrupted by SIGINT or SIGTERM";

static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();

/// Catches SIGINT and SIGTERM from now on (once per process; later calls do nothing).
pub fn install() {
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        for signal in [SIGINT, SIGTERM] {
            // The shutdown is registered first, so it sees the flag as an earlier
            // signal left it: set means this is the second one, and it exits.
            // Failing to register leaves the default action (stop at once).
            let _ = signal_hook::flag::register_conditional_shutdown(signal, EXIT_CODE, flag.clone());
            let _ = signal_hook::flag::register(signal, flag.clone());
        }
        flag
    });
}

/// Whether a signal has asked the command to stop.
pub fn requested() -> bool {
    FLAG.get().is_some_and(|f| f.load(Ordering::SeqCst))
}

/// The error a frame callback returns to end [`tela::Simulation::run_frames`] after this frame.
pub fn stop() -> SolverError {
    SolverError::Backend(STOPPED.to_string())
}

/// Whether `e` is [`stop`]'s.
pub fn is_stop(e: &SolverError) -> bool {
    matches!(e, SolverError::Backend(m) if m == STOPPED)
}

/// Prints `message` and exits with [`EXIT_CODE`]; call once the outputs are written.
pub fn exit(message: &str) -> ! {
    eprintln!("{message}");
    std::process::exit(EXIT_CODE)
}

/// A backend that refuses to start a frame once a signal has asked to stop,
/// for loops that step frames out of reach of a check (tela_render's
/// `render_frames`): the frame under way finishes, the next one returns [`stop`]'s error.
pub struct Checked(pub Box<dyn tela::Backend>);

impl tela::Backend for Checked {
    fn info(&self) -> tela::BackendInfo {
        self.0.info()
    }
    fn step_frame(&mut self, colliders: &[tela::ColliderFrame]) -> Result<(), SolverError> {
        if requested() {
            return Err(stop());
        }
        self.0.step_frame(colliders)
    }
    fn finish(&mut self) -> Result<(), SolverError> {
        self.0.finish()
    }
    fn reset(&mut self) -> Result<(), SolverError> {
        self.0.reset()
    }
    fn read_points(&mut self) -> Result<tela::PointState, SolverError> {
        self.0.read_points()
    }
    fn write_points(&mut self, s: &tela::PointState) -> Result<(), SolverError> {
        self.0.write_points(s)
    }
    fn positions(&mut self) -> Result<Vec<[f64; 3]>, SolverError> {
        self.0.positions()
    }
    fn velocities(&mut self) -> Result<Vec<[f64; 3]>, SolverError> {
        self.0.velocities()
    }
    fn metrics(&mut self, colliders: &[tela::ColliderAt]) -> Result<tela::FrameMetrics, SolverError> {
        self.0.metrics(colliders)
    }
    fn as_any(&self) -> &dyn std::any::Any {
        self.0.as_any()
    }
}
