//! tela: real-time mass-spring cloth with robust collision against spheres,
//! capsules, planes and boxes.
//!
//! The nouns: a [`Scene`] (data, from TOML), its [`Fabric`] (immutable
//! topology), its [`Collider`]s, and a [`Simulation`] that steps them on a
//! [`Backend`] (the CPU backend here, [`cpu_backend`]; the GPU backend lives in
//! `tela-gpu`). The physics is written down in `docs/physics.md`.
//!
//! ```
//! let scene = tela::Scene::load("paper-static")?;
//! let mut sim = tela::Simulation::cpu(&scene, tela::Precision::F64);
//! sim.step_frame()?;
//! let m = sim.metrics()?;
//! assert_eq!(m.frame, 1);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![warn(missing_docs)]

mod backend_kind;
mod checkpoint;
mod collide;
mod colliders;
mod cpu;
mod error;
mod export;
mod fabric;
mod face_sweep;
mod faces;
mod metrics;
mod real;
mod scene;
mod shapes;
mod simulation;
mod stability;
mod xpbd;

pub use backend_kind::BackendKind;
pub use checkpoint::{Checkpoint, CheckpointError, CheckpointSettings, CHECKPOINT_FILE, CHECKPOINT_FORMAT};
pub use collide::{radius_offset, ray_sphere_entry, reflect_velocity, respond, Contact};
pub use colliders::{
    collider_offset, contact_velocity, euler_xyz_deg, project, scene_colliders, Collider, ColliderAt, ColliderFrame,
    ColliderState, ContactModel, Pose,
};
pub use cpu::{
    cpu_backend, cpu_backend_with, cpu_name, flush_subnormals_on_this_thread, flushes_subnormals, CpuBackend,
    CpuOptions, Phase, SimdLevel, FACE_PARALLEL_POINTS, PARALLEL_POINTS,
};
pub use error::{SceneError, SolverError};
pub use export::{vertex_normals, write_obj};
pub use fabric::{Fabric, Family, SpringKind};
pub use face_sweep::Coords;
pub use faces::{
    face_samples, face_thickness, FacePass, FaceTopology, FACE_BISECTIONS, FACE_ITERATIONS, MAX_FACE_SAMPLES,
};
pub use metrics::{
    closest_point_on_triangle, compute as compute_metrics, contact_figures, ContactFigures, FrameMetrics,
};
pub use real::{two_sum, Real, V3};
pub use scene::{
    ClothParams, ColliderParams, CollisionParams, Integrator, Invalid, Motion, Plane, Response, Scene, ShapeKind,
    SolverParams, SphereParams, SpringFamilyParams, SpringParams, PRESETS,
};
pub use shapes::{
    closest_on_segment, closest_point_on_triangle_weights, segment_segment_closest, segment_segment_distance,
    segment_triangle_closest, segment_triangle_distance, Shape,
};
pub use simulation::{
    check_blow_up, Backend, BackendInfo, PointState, Precision, Simulation, SolverInfo, State, BLOW_UP_STRAIN,
};
pub use stability::{estimate as estimate_stability, StabilityEstimate};
pub use xpbd::{constants_for as xpbd_constants_for, xpbd_constants, XpbdConstants, DAMPING_TARGET, POSITION_TARGET};

/// Vectors and rotations in f64, as the API takes them.
pub use glam::{DQuat, DVec3};
