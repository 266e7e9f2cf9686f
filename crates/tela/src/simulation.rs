//! [`Simulation`]: one scene stepped on one [`Backend`].
//!
//! The simulation owns everything that is the same on every backend: the
//! scene, the fabric, the clock and the colliders with their motion. A
//! backend owns the cloth's state and does only the physics: it steps a frame
//! given each collider's poses at the frame's start and end, reads and writes
//! the state, and computes the metrics.
//!
//! A frame:
//! 1. each collider gives its poses at the frame's start and end ([`ColliderFrame`]);
//! 2. the backend runs `substeps` steps, each against the colliders' poses at that step;
//! 3. each collider moves to its end pose (the paper's lerp may swap ends);
//! 4. the clock advances.

use std::any::Any;

use serde::{Deserialize, Serialize};

use crate::colliders::{scene_colliders, Collider, ColliderAt, ColliderFrame, ColliderState};
use crate::error::SolverError;
use crate::fabric::Fabric;
use crate::metrics::FrameMetrics;
use crate::scene::{Integrator, Response, Scene};

/// Float type of a backend's state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    /// Two-float `f32` (hi + lo) positions and velocities.
    #[default]
    F32,
    /// `f64` throughout: the reference.
    F64,
}

impl Precision {
    /// `"f32"` or `"f64"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::F32 => "f32",
            Self::F64 => "f64",
        }
    }
}

impl std::str::FromStr for Precision {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "f32" => Ok(Self::F32),
            "f64" => Ok(Self::F64),
            _ => Err(format!("unknown precision `{s}`: use f32 or f64")),
        }
    }
}

/// What a backend is, for reports.
#[derive(Debug, Clone, Serialize)]
pub struct BackendInfo {
    /// `"cpu"` or `"gpu"`.
    pub backend: String,
    /// Float type of the state.
    pub precision: Precision,
    /// Threads (CPU) or invocations per dispatch (GPU).
    pub threads: usize,
    /// Adapter or CPU description.
    pub device: String,
}

/// What a simulation is, for reports.
#[derive(Debug, Clone, Serialize)]
pub struct SolverInfo {
    /// `"cpu"` or `"gpu"`.
    pub backend: String,
    /// Float type of the state.
    pub precision: Precision,
    /// The scene's integrator.
    pub integrator: Integrator,
    /// The first collider's response (the scene's `collision.response` without colliders).
    pub response: Response,
    /// Threads (CPU) or invocations per dispatch (GPU).
    pub threads: usize,
    /// Adapter or CPU description.
    pub device: String,
}

/// Every point's state, exactly: each value is the backend's own float
/// (f32 values are held exactly in f64).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointState {
    /// High parts of the positions, in m.
    pub pos_hi: Vec<[f64; 3]>,
    /// Low parts of the positions (two-float state; 0 in f64).
    pub pos_lo: Vec<[f64; 3]>,
    /// High parts of the velocities, in m/s.
    pub vel_hi: Vec<[f64; 3]>,
    /// Low parts of the velocities.
    pub vel_lo: Vec<[f64; 3]>,
    /// Velocity Verlet's acceleration kept from the last step, if it has one.
    pub verlet_accel: Option<Vec<[f64; 3]>>,
}

impl PointState {
    /// Points held.
    pub fn len(&self) -> usize {
        self.pos_hi.len()
    }
    /// Whether it holds no point.
    pub fn is_empty(&self) -> bool {
        self.pos_hi.is_empty()
    }
}

/// A simulation's whole state as a value: written back with
/// [`Simulation::set_state`] it continues bit for bit as from where it was read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct State {
    /// Frames completed.
    pub frame: u64,
    /// Steps completed (the time is `steps * dt`).
    pub steps: u64,
    /// Every point's state.
    pub points: PointState,
    /// Each collider's pose and motion state, in the scene's order.
    pub colliders: Vec<ColliderState>,
}

/// The physics of one device. See the module docs for what it is given.
pub trait Backend: Send {
    /// What the backend is.
    fn info(&self) -> BackendInfo;
    /// Runs one frame of `substeps` steps against `colliders`. A device
    /// backend may return once the work is submitted: see [`Backend::finish`].
    fn step_frame(&mut self, colliders: &[ColliderFrame]) -> Result<(), SolverError>;
    /// Waits until every submitted frame has run (for timing); a no-op on the CPU.
    fn finish(&mut self) -> Result<(), SolverError> {
        Ok(())
    }
    /// Puts the cloth back at rest (frame 0).
    fn reset(&mut self) -> Result<(), SolverError>;
    /// The exact state of every point.
    fn read_points(&mut self) -> Result<PointState, SolverError>;
    /// Replaces the state of every point (as [`Backend::read_points`] gave it).
    fn write_points(&mut self, s: &PointState) -> Result<(), SolverError>;
    /// Positions (hi + lo) in m.
    fn positions(&mut self) -> Result<Vec<[f64; 3]>, SolverError>;
    /// Velocities (hi + lo) in m/s.
    fn velocities(&mut self) -> Result<Vec<[f64; 3]>, SolverError>;
    /// The figures of the current state against `colliders` (docs/physics.md §6).
    fn metrics(&mut self, colliders: &[ColliderAt]) -> Result<FrameMetrics, SolverError>;
    /// The backend itself, for callers that draw from its device buffers.
    fn as_any(&self) -> &dyn Any;
}

/// A spring stretched to this many times its rest length (strain 10) means the
/// integration has diverged: no cloth stretches like that.
pub const BLOW_UP_STRAIN: f64 = 10.0;

/// One scene on one backend. See the module docs.
pub struct Simulation {
    scene: Scene,
    fabric: Fabric,
    colliders: Vec<Collider>,
    backend: Box<dyn Backend>,
    frame: u64,
    steps: u64,
}

impl Simulation {
    /// The scene on `backend` (built for the same scene), at frame 0.
    pub fn new(scene: &Scene, backend: Box<dyn Backend>) -> Simulation {
        let fabric = Fabric::from_scene(scene);
        let colliders = scene_colliders(scene, fabric.structural_rest_m());
        Simulation { scene: scene.clone(), fabric, colliders, backend, frame: 0, steps: 0 }
    }

    /// The scene on the CPU backend in `precision`.
    pub fn cpu(scene: &Scene, precision: Precision) -> Simulation {
        Self::new(scene, crate::cpu::cpu_backend(scene, precision))
    }

    /// What the simulation runs on.
    pub fn info(&self) -> SolverInfo {
        let b = self.backend.info();
        SolverInfo {
            backend: b.backend,
            precision: b.precision,
            integrator: self.scene.solver.integrator,
            response: self.colliders.first().map_or(self.scene.collision.response, |c| c.contact.response),
            threads: b.threads,
            device: b.device,
        }
    }
    /// The scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }
    /// The scene's fabric.
    pub fn fabric(&self) -> &Fabric {
        &self.fabric
    }
    /// Frames completed since frame 0.
    pub fn frame(&self) -> u64 {
        self.frame
    }
    /// Simulated time in s.
    pub fn time_s(&self) -> f64 {
        self.steps as f64 * self.scene.step_s()
    }
    /// The colliders, each at the start of the coming frame.
    pub fn colliders(&self) -> &[Collider] {
        &self.colliders
    }
    /// The backend (e.g. to downcast to a GPU backend for drawing).
    pub fn backend(&self) -> &dyn Backend {
        self.backend.as_ref()
    }
    /// The backend, mutably.
    pub fn backend_mut(&mut self) -> &mut dyn Backend {
        self.backend.as_mut()
    }

    /// Advances one frame (see the module docs).
    pub fn step_frame(&mut self) -> Result<(), SolverError> {
        let end_s = (self.steps + self.scene.substeps() as u64) as f64 * self.scene.step_s();
        let frames: Vec<ColliderFrame> = self.colliders.iter().map(|c| c.frame(end_s)).collect();
        self.backend.step_frame(&frames)?;
        for c in &mut self.colliders {
            c.finish_frame(end_s);
        }
        self.frame += 1;
        self.steps += self.scene.substeps() as u64;
        Ok(())
    }

    /// Waits for submitted work (for timing).
    pub fn finish(&mut self) -> Result<(), SolverError> {
        self.backend.finish()
    }

    /// The figures of the current state, against every collider where it stands.
    pub fn metrics(&mut self) -> Result<FrameMetrics, SolverError> {
        let at: Vec<ColliderAt> = self.colliders.iter().map(|c| c.at()).collect();
        let mut m = self.backend.metrics(&at)?;
        m.frame = self.frame;
        m.time_s = self.time_s();
        Ok(m)
    }

    /// Positions (hi + lo) in m.
    pub fn positions(&mut self) -> Result<Vec<[f64; 3]>, SolverError> {
        self.backend.positions()
    }
    /// Velocities (hi + lo) in m/s.
    pub fn velocities(&mut self) -> Result<Vec<[f64; 3]>, SolverError> {
        self.backend.velocities()
    }

    /// The whole state, exactly.
    pub fn state(&mut self) -> Result<State, SolverError> {
        Ok(State {
            frame: self.frame,
            steps: self.steps,
            points: self.backend.read_points()?,
            colliders: self.colliders.iter().map(|c| c.state()).collect(),
        })
    }

    /// Puts back a state read from a simulation of the same scene.
    pub fn set_state(&mut self, s: &State) -> Result<(), SolverError> {
        if s.points.len() != self.fabric.points() || s.colliders.len() != self.colliders.len() {
            return Err(SolverError::Backend(format!(
                "the state holds {} points and {} colliders; this scene has {} and {}",
                s.points.len(),
                s.colliders.len(),
                self.fabric.points(),
                self.colliders.len()
            )));
        }
        self.backend.write_points(&s.points)?;
        for (c, cs) in self.colliders.iter_mut().zip(&s.colliders) {
            c.set_state(*cs);
        }
        self.frame = s.frame;
        self.steps = s.steps;
        Ok(())
    }

    /// Continues from `from`, a simulation of the same scene on another
    /// integrator or backend: its cloth (positions and velocities, without
    /// Verlet's kept acceleration), colliders and frame count; the simulated
    /// time is kept to within half of this simulation's step.
    pub fn take_over(&mut self, from: &mut Simulation) -> Result<(), SolverError> {
        let mut s = from.state()?;
        s.points.verlet_accel = None;
        s.steps = (from.time_s() / self.scene.step_s()).round() as u64;
        self.set_state(&s)
    }

    /// Back to frame 0.
    pub fn reset(&mut self) -> Result<(), SolverError> {
        self.backend.reset()?;
        self.colliders.iter_mut().for_each(Collider::reset);
        self.frame = 0;
        self.steps = 0;
        Ok(())
    }

    /// Sets collider `k`'s response; `ray-sphere` is refused on other shapes.
    pub fn set_response(&mut self, k: usize, r: Response) -> Result<(), String> {
        let c = self.colliders.get_mut(k).ok_or_else(|| format!("there is no collider {k}"))?;
        if r == Response::RaySphere && c.kind != crate::scene::ShapeKind::Sphere {
            return Err(format!("ray-sphere applies to spheres only; {} is a {}", c.name, c.kind.name()));
        }
        c.set_response(r);
        Ok(())
    }

    /// Sets every collider's response (`ray-sphere` on spheres only).
    pub fn set_response_all(&mut self, r: Response) {
        for k in 0..self.colliders.len() {
            let _ = self.set_response(k, r);
        }
    }

    /// Places collider `k`'s reference point (dragging); its motion continues from there.
    pub fn set_collider_position(&mut self, k: usize, p: [f64; 3]) {
        let t = self.time_s();
        if let Some(c) = self.colliders.get_mut(k) {
            c.set_position(p, t);
        }
    }

    /// Sets collider `k`'s restitution `e` in [0, 1] and Coulomb friction
    /// `mu` >= 0 (docs/physics.md §5), from the coming frame on.
    pub fn set_contact_coefficients(&mut self, k: usize, restitution: f64, friction: f64) -> Result<(), String> {
        let c = self.colliders.get_mut(k).ok_or_else(|| format!("there is no collider {k}"))?;
        if !(0.0..=1.0).contains(&restitution) {
            return Err(format!("collider[{k}].restitution = {restitution} must be a number in [0, 1]"));
        }
        if !(friction.is_finite() && friction >= 0.0) {
            return Err(format!("collider[{k}].friction = {friction} must be a finite number >= 0"));
        }
        c.contact.restitution = restitution;
        c.contact.friction = friction;
        Ok(())
    }

    /// Turns collider `k` to `rotation` (a quaternion `[x, y, z, w]`, normalised
    /// here) from the coming frame on; a keyframed collider takes its rotation
    /// from its keys and is refused.
    pub fn set_collider_rotation(&mut self, k: usize, rotation: [f64; 4]) -> Result<(), String> {
        let c = self.colliders.get_mut(k).ok_or_else(|| format!("there is no collider {k}"))?;
        if matches!(c.motion(), crate::scene::Motion::Keyframes { .. }) {
            return Err(format!("collider[{k}] ({}) is keyframed: its rotation comes from its keys", c.name));
        }
        let q = glam::DQuat::from_array(rotation);
        if !(q.is_finite() && q.length() > 0.0) {
            return Err(format!(
                "collider[{k}].rotation = {rotation:?} must be a finite, non-zero quaternion [x, y, z, w]"
            ));
        }
        let mut s = c.state();
        s.pose.rotation = q.normalize().to_array();
        c.set_state(s);
        Ok(())
    }

    /// Steps `frames` frames, calling `on_frame` with each frame's metrics;
    /// stops with [`SolverError::BlowUp`] at the first frame whose state is not
    /// finite or whose strain exceeds [`BLOW_UP_STRAIN`], before it is reported.
    pub fn run_frames(
        &mut self,
        frames: u64,
        mut on_frame: impl FnMut(&mut Simulation, &FrameMetrics) -> Result<(), SolverError>,
    ) -> Result<(), SolverError> {
        for _ in 0..frames {
            self.step_frame()?;
            let m = self.metrics()?;
            check_blow_up(&m)?;
            on_frame(self, &m)?;
        }
        Ok(())
    }
}

/// The blow-up test of [`Simulation::run_frames`] on one frame's metrics.
pub fn check_blow_up(m: &FrameMetrics) -> Result<(), SolverError> {
    if !m.finite {
        return Err(SolverError::BlowUp {
            frame: m.frame,
            time_s: m.time_s,
            what: "a position or velocity is no longer finite".into(),
        });
    }
    if m.max_strain > BLOW_UP_STRAIN {
        return Err(SolverError::BlowUp {
            frame: m.frame,
            time_s: m.time_s,
            what: format!("a spring is stretched to {:.3e} times its rest length", 1.0 + m.max_strain),
        });
    }
    Ok(())
}
