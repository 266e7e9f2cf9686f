//! The WGSL sources and how they compose into modules.
//!
//! Each file is one phase; `cloth.wgsl` is the prelude (layouts, bindings,
//! two-float helpers, spring forces) that every module starts with.

/// Layouts, bindings, two-sum, `acceleration_at` (the spring forces).
pub const CLOTH: &str = include_str!("shaders/cloth.wgsl");
/// `collide_sphere`: detection and both responses.
pub const COLLIDE_SPHERE: &str = include_str!("shaders/collide_sphere.wgsl");
/// One point's share of RK4, symplectic Euler and Verlet.
pub const INTEGRATORS: &str = include_str!("shaders/integrators.wgsl");
/// Entry points of the per-stage path (one invocation per point).
pub const PER_STAGE: &str = include_str!("shaders/per_stage.wgsl");
/// Entry point of the fused small-cloth path (one workgroup).
pub const FUSED_SMALL_CLOTH: &str = include_str!("shaders/fused_small_cloth.wgsl");
/// Entry point of the metrics reduction.
pub const METRICS: &str = include_str!("shaders/metrics.wgsl");

/// Every `.wgsl` file, by name.
pub const FILES: &[(&str, &str)] = &[
    ("cloth.wgsl", CLOTH),
    ("collide_sphere.wgsl", COLLIDE_SPHERE),
    ("integrators.wgsl", INTEGRATORS),
    ("per_stage.wgsl", PER_STAGE),
    ("fused_small_cloth.wgsl", FUSED_SMALL_CLOTH),
    ("metrics.wgsl", METRICS),
];

/// The modules the solver compiles, as lists of files.
pub const MODULES: &[(&str, &[&str])] = &[
    ("per_stage", &["cloth.wgsl", "collide_sphere.wgsl", "integrators.wgsl", "per_stage.wgsl"]),
    ("fused_small_cloth", &["cloth.wgsl", "collide_sphere.wgsl", "integrators.wgsl", "fused_small_cloth.wgsl"]),
    ("metrics", &["cloth.wgsl", "collide_sphere.wgsl", "metrics.wgsl"]),
];

/// The source of module `name` (one of [`MODULES`]).
pub fn module_source(name: &str) -> Option<String> {
    let (_, files) = MODULES.iter().find(|(n, _)| *n == name)?;
    let mut out = String::new();
    for f in *files {
        let (_, text) = FILES.iter().find(|(n, _)| n == f)?;
        out.push_str(text);
        out.push('\n');
    }
    Some(out)
}
