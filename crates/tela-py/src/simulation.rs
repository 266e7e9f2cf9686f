//! `tela.Simulation`: one scene stepped on the CPU or the GPU.

use std::sync::{Mutex, MutexGuard};

use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{indices_out, points_in, points_out};
use crate::colliders::Colliders;
use crate::errors::{from_solver, scene_error};
use crate::scene_arg;
use crate::state::State;
use numpy::PyArray2;

/// One scene on one backend: the cloth, its colliders and the clock.
///
/// `scene` is a preset name (`tela.presets()`), a path to a scene file, TOML
/// text, or a dict with a scene file's keys (every key, with its unit, is
/// documented in crates/tela/src/scene.rs). `backend` is `"cpu"` or `"gpu"`;
/// `precision` is `"f32"` (two-float state) or `"f64"` (CPU only, the
/// reference). A time step above the stability estimate is refused unless
/// `force`; `threads` sets the CPU's worker threads (default: one per core;
/// any count gives the same bits). Units: m, kg, s.
#[pyclass(module = "tela._tela", name = "Simulation", frozen)]
pub struct Simulation {
    sim: Mutex<tela::Simulation>,
}

impl Simulation {
    /// The simulation, locked (a poisoned lock still holds a whole state: steps never panic midway by design).
    pub fn lock(&self) -> MutexGuard<'_, tela::Simulation> {
        self.sim.lock().unwrap_or_else(|e| e.into_inner())
    }
}

#[pymethods]
impl Simulation {
    #[new]
    #[pyo3(signature = (scene, backend = "cpu", precision = "f32", *, force = false, threads = None))]
    fn new(
        scene: &Bound<'_, PyAny>,
        backend: &str,
        precision: &str,
        force: bool,
        threads: Option<usize>,
    ) -> PyResult<Simulation> {
        let scene = scene_arg::load(scene, force)?;
        let kind: tela::BackendKind = backend.parse().map_err(|e: String| scene_error(format!("backend: {e}")))?;
        let precision: tela::Precision =
            precision.parse().map_err(|e: String| scene_error(format!("precision: {e}")))?;
        let sim = match (kind, threads) {
            (_, Some(0)) => return Err(scene_error("threads: 0 workers\n  fix: give a positive count, or None")),
            (tela::BackendKind::Gpu, _) if precision == tela::Precision::F64 => {
                return Err(scene_error(
                    "precision: f64 with backend gpu: WGSL has no f64; the GPU runs f32 with two-float state\n  \
                     fix: precision=\"f32\", or backend=\"cpu\" for the f64 reference",
                ))
            }
            (tela::BackendKind::Gpu, Some(_)) => {
                return Err(scene_error(
                    "threads: sets the CPU backend's worker threads; the GPU backend has none\n  fix: drop threads, \
                     or use backend=\"cpu\"",
                ))
            }
            (tela::BackendKind::Gpu, None) => {
                let gpu = tela_gpu::GpuBackend::new(&scene).map_err(|e| crate::SolverError::new_err(e.to_string()))?;
                tela::Simulation::new(&scene, Box::new(gpu))
            }
            (tela::BackendKind::Cpu, threads) => {
                let options = tela::CpuOptions { threads: threads.unwrap_or(0), ..tela::CpuOptions::default() };
                tela::Simulation::new(&scene, tela::cpu_backend_with(&scene, precision, options))
            }
        };
        Ok(Simulation { sim: Mutex::new(sim) })
    }

    /// Advances `frames` frames (each `solver.substeps` steps of
    /// `solver.dt_s` s). The GIL is released while a frame runs; Ctrl-C
    /// (any pending signal) stops between frames with `KeyboardInterrupt`,
    /// the frames done kept. Raises `SolverError` at the first frame whose
    /// state is not finite or is stretched past any cloth (as `tela run`).
    #[pyo3(signature = (frames = 1))]
    fn step(&self, py: Python<'_>, frames: u64) -> PyResult<()> {
        for _ in 0..frames {
            py.detach(|| self.lock().run_frames(1, |_, _| Ok(()))).map_err(from_solver)?;
            py.check_signals()?;
        }
        Ok(())
    }

    /// Frames completed since frame 0.
    #[getter]
    fn frame(&self) -> u64 {
        self.lock().frame()
    }

    /// Simulated time in s.
    #[getter]
    fn time_s(&self) -> f64 {
        self.lock().time_s()
    }

    /// Mass points in the cloth.
    #[getter]
    fn points(&self) -> usize {
        self.lock().fabric().points()
    }

    /// The scene's name.
    #[getter]
    fn name(&self) -> String {
        self.lock().scene().name.clone()
    }

    /// The resolved scene, as a dict (`tela.validate`'s form).
    #[getter]
    fn scene<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let scene = self.lock().scene().clone();
        scene_arg::to_dict(py, &scene)
    }

    /// What it runs on: backend, precision, integrator, threads, device.
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = serde_json::to_string(&self.lock().info()).expect("plain data");
        py.import("json")?.call_method1("loads", (text,))
    }

    /// Positions in m, an `(n, 3)` float64 array (point `i + nx * j` is grid point `(i, j)`).
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows = self.lock().positions().map_err(from_solver)?;
        Ok(points_out(py, rows))
    }

    /// Velocities in m/s, an `(n, 3)` float64 array.
    fn velocities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows = self.lock().velocities().map_err(from_solver)?;
        Ok(points_out(py, rows))
    }

    /// Sets every position (m) from an `(n, 3)` array of finite numbers;
    /// `SceneError` naming the problem otherwise. In f32 each value is kept
    /// as two floats (hi + lo).
    fn set_positions(&self, positions: &Bound<'_, PyAny>) -> PyResult<()> {
        self.write(positions, "positions", false)
    }

    /// Sets every velocity (m/s) from an `(n, 3)` array of finite numbers.
    fn set_velocities(&self, velocities: &Bound<'_, PyAny>) -> PyResult<()> {
        self.write(velocities, "velocities", true)
    }

    /// The whole state, exactly (a `tela.State`, picklable).
    fn state(&self) -> PyResult<State> {
        let mut sim = self.lock();
        let state = sim.state().map_err(from_solver)?;
        let info = sim.info();
        let settings = tela::CheckpointSettings {
            backend: info.backend.parse().expect("a backend's own name"),
            precision: info.precision,
            integrator: info.integrator,
            threads: 0,
        };
        let checkpoint =
            tela::Checkpoint { scene: sim.scene().clone(), settings, state, record: serde_json::Value::Null };
        Ok(State { checkpoint })
    }

    /// Puts back a state from `state()` of a simulation of the same scene; on
    /// the same backend and precision the run then continues bit for bit.
    fn set_state(&self, state: &State) -> PyResult<()> {
        self.lock().set_state(&state.checkpoint.state).map_err(|e| scene_error(format!("state: {e}")))
    }

    /// Back to frame 0.
    fn reset(&self) -> PyResult<()> {
        self.lock().reset().map_err(from_solver)
    }

    /// The figures of the current state, a dict with metrics.csv's columns
    /// (`tela.METRICS`): frame, time_s (s), max_point_depth_m (m),
    /// max_face_depth_m (m), points_inside, kinetic_j (J), potential_j (J),
    /// max_strain (docs/physics.md §6).
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let m = self.lock().metrics().map_err(from_solver)?;
        let fields = serde_json::to_value(&m).expect("plain data");
        let d = PyDict::new(py);
        for key in tela::FrameMetrics::CSV_HEADER.split(',') {
            let v = &fields[key];
            match v.as_u64() {
                Some(i) if !v.is_f64() => d.set_item(key, i)?,
                _ => d.set_item(key, v.as_f64().unwrap_or(f64::NAN))?,
            }
        }
        Ok(d)
    }

    /// The cloth's triangles, an `(m, 3)` int64 array of point indices (two per grid cell).
    fn triangles<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<i64>> {
        let tris: Vec<[usize; 3]> = self.lock().fabric().triangles().collect();
        indices_out(py, tris)
    }

    /// Records `frames` frames into `path`, an animation for Blender, Houdini
    /// or Omniverse: `.usda` (USD: a `Mesh` with time-sampled points, collider
    /// prims with animated transforms) or `.glb` (glTF: morph targets with
    /// step weights, collider nodes). The current state is written first, then
    /// every `every`-th frame; the file streams to disk. Steps as `step` does
    /// (GIL released, Ctrl-C between frames: the file is still finished with
    /// the frames so far); returns a dict: path, format, frames (recorded),
    /// first_frame, last_frame, bytes.
    #[pyo3(signature = (path, frames, every = 1))]
    fn record<'py>(
        &self,
        py: Python<'py>,
        path: std::path::PathBuf,
        frames: u64,
        every: u64,
    ) -> PyResult<Bound<'py, PyDict>> {
        use tela_export::{Format, Recorder};
        let format = Format::from_path(&path).map_err(export_error)?;
        let mut rec = Recorder::create(&path, format, &self.lock(), every).map_err(export_error)?;
        rec.frame(&mut self.lock()).map_err(export_error)?;
        for _ in 0..frames {
            let step = py.detach(|| {
                let mut sim = self.lock();
                let mut failed = None;
                let run = sim.run_frames(1, |s, _| {
                    rec.frame(s).map(|_| ()).map_err(|e| {
                        let message = e.to_string();
                        failed = Some(e);
                        tela::SolverError::Backend(message)
                    })
                });
                match (failed, run) {
                    (Some(e), _) => Err(export_error(e)),
                    (None, r) => r.map_err(from_solver),
                }
            });
            // A blow-up or Ctrl-C still leaves the file of the frames before it.
            if let Err(e) = step.and_then(|_| py.check_signals()) {
                rec.finish().map_err(export_error)?;
                return Err(e);
            }
        }
        let s = rec.finish().map_err(export_error)?;
        let d = PyDict::new(py);
        d.set_item("path", s.path)?;
        d.set_item("format", s.format.name())?;
        d.set_item("frames", s.frames)?;
        d.set_item("first_frame", s.frame_range.0)?;
        d.set_item("last_frame", s.frame_range.1)?;
        d.set_item("bytes", s.bytes)?;
        Ok(d)
    }

    /// The colliders, in the scene's order (the legacy `[sphere]` first): a
    /// list-like of `Collider`, whose pose and contact settings can be changed between frames.
    #[getter]
    fn colliders(slf: Py<Self>) -> Colliders {
        Colliders { sim: slf }
    }

    fn __repr__(&self) -> String {
        let sim = self.lock();
        let info = sim.info();
        format!(
            "Simulation(scene={:?}, backend={:?}, precision={:?}, frame={})",
            sim.scene().name,
            info.backend,
            info.precision.name(),
            sim.frame()
        )
    }
}

impl Simulation {
    /// Replaces the positions or the velocities with `a`'s rows.
    fn write(&self, a: &Bound<'_, PyAny>, what: &str, velocities: bool) -> PyResult<()> {
        let mut sim = self.lock();
        let rows = points_in(a, sim.fabric().points(), what)?;
        let f32 = sim.info().precision == tela::Precision::F32;
        let mut p = sim.backend_mut().read_points().map_err(from_solver)?;
        let (hi, lo) = if velocities { (&mut p.vel_hi, &mut p.vel_lo) } else { (&mut p.pos_hi, &mut p.pos_lo) };
        for ((h, l), v) in hi.iter_mut().zip(lo.iter_mut()).zip(&rows) {
            (*h, *l) = if f32 { two_float(*v) } else { (*v, [0.0; 3]) };
        }
        // Velocity Verlet's kept acceleration belonged to the old state: the backend recomputes it.
        p.verlet_accel = None;
        sim.backend_mut().write_points(&p).map_err(from_solver)
    }
}

/// An export failure: a bad argument is a `SceneError`, a failed write an
/// `OSError`, a failing simulation a `SolverError`, each with the CLI's message.
fn export_error(e: tela_export::ExportError) -> PyErr {
    match e {
        tela_export::ExportError::Input(m) => scene_error(m),
        tela_export::ExportError::Solver(e) => from_solver(e),
        e @ tela_export::ExportError::Io { .. } => pyo3::exceptions::PyOSError::new_err(e.to_string()),
    }
}

/// `v` as the two f32s of the two-float state: `hi = f32(v)`, `lo = f32(v - hi)`.
fn two_float(v: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let hi = v.map(|x| x as f32 as f64);
    (hi, std::array::from_fn(|d| (v[d] - hi[d]) as f32 as f64))
}
