//! The WGSL sources and how they compose into modules.
//!
//! Each file is one phase; `cloth.wgsl` is the prelude (layouts, bindings,
//! two-float helpers, spring forces) that every module starts with.

/// Layouts, bindings, two-sum, `acceleration_at` (the spring forces).
pub const CLOTH: &str = include_str!("shaders/cloth.wgsl");
/// `collide`: every collider's poses, shapes and responses (docs/physics.md §4-5).
pub const COLLIDE: &str = include_str!("shaders/collide.wgsl");
/// One point's share of RK4, symplectic Euler and Verlet.
pub const INTEGRATORS: &str = include_str!("shaders/integrators.wgsl");
/// Entry points of the per-stage path (one invocation per point).
pub const PER_STAGE: &str = include_str!("shaders/per_stage.wgsl");
/// Entry point of the fused small-cloth path (one workgroup).
pub const FUSED_SMALL_CLOTH: &str = include_str!("shaders/fused_small_cloth.wgsl");
/// Segment-segment and segment-triangle queries shared by the metrics and the face contact.
pub const TRIANGLES: &str = include_str!("shaders/triangles.wgsl");
/// Entry point of the metrics reduction (docs/physics.md §6).
pub const METRICS: &str = include_str!("shaders/metrics.wgsl");
/// Entry points of XPBD's substep (docs/physics.md §10).
pub const XPBD: &str = include_str!("shaders/xpbd.wgsl");

/// Face-aware contact: per-triangle corrections and the per-point gather (docs/physics.md §9).
pub const FACES: &str = include_str!("shaders/faces.wgsl");

/// Every `.wgsl` file, by name.
pub const SHADER_FILES: &[(&str, &str)] = &[
    ("cloth.wgsl", CLOTH),
    ("collide.wgsl", COLLIDE),
    ("integrators.wgsl", INTEGRATORS),
    ("per_stage.wgsl", PER_STAGE),
    ("fused_small_cloth.wgsl", FUSED_SMALL_CLOTH),
    ("triangles.wgsl", TRIANGLES),
    ("metrics.wgsl", METRICS),
    ("faces.wgsl", FACES),
    ("xpbd.wgsl", XPBD),
];

/// The modules the solver compiles, as lists of files.
pub const SHADER_MODULES: &[(&str, &[&str])] = &[
    ("per_stage", &["cloth.wgsl", "collide.wgsl", "integrators.wgsl", "per_stage.wgsl"]),
    ("fused_small_cloth", &["cloth.wgsl", "collide.wgsl", "integrators.wgsl", "fused_small_cloth.wgsl"]),
    ("metrics", &["cloth.wgsl", "collide.wgsl", "triangles.wgsl", "metrics.wgsl"]),
    ("faces", &["cloth.wgsl", "collide.wgsl", "triangles.wgsl", "faces.wgsl"]),
    ("xpbd", &["cloth.wgsl", "collide.wgsl", "xpbd.wgsl"]),
];

/// The source of module `name` (one of [`SHADER_MODULES`]).
pub fn shader_source(name: &str) -> Option<String> {
    let (_, files) = SHADER_MODULES.iter().find(|(n, _)| *n == name)?;
    let mut out = String::new();
    for f in *files {
        let (_, text) = SHADER_FILES.iter().find(|(n, _)| n == f)?;
        out.push_str(text);
        out.push('\n');
    }
    Some(out)
}
