//! Host mirrors of the WGSL structs in `shaders/cloth.wgsl` and
//! `shaders/metrics.wgsl`: same fields, same order, sizes asserted here and
//! checked against naga's layout of the shaders in `tests/shaders_validate.rs`.

use bytemuck::{Pod, Zeroable};

/// Spring families a cloth can have (structural, shear, bend: two directions each).
pub const MAX_FAMILIES: usize = 6;

/// `Family` in cloth.wgsl: springs `(i, j) -> (i + di, j + dj)`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, Pod, Zeroable)]
pub struct FamilyGpu {
    /// Stiffness in N/m.
    pub k: f32,
    /// Axis damping in N s/m.
    pub c: f32,
    /// Rest length in m.
    pub rest: f32,
    pub _pad0: f32,
    pub di: i32,
    pub dj: i32,
    pub _pad1: [i32; 2],
}

/// `Params` in cloth.wgsl: what a frame needs beyond the per-dispatch substep.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, Pod, Zeroable)]
pub struct Params {
    pub nx: u32,
    pub ny: u32,
    pub n: u32,
    pub families: u32,
    /// Time step in s, and dt / 2, dt / 6.
    pub dt: f32,
    pub half_dt: f32,
    pub sixth_dt: f32,
    pub substeps: u32,
    /// m/s^2.
    pub gravity: [f32; 3],
    /// kg.
    pub point_mass: f32,
    /// Sphere centre at the frame's start (hi + lo), in m.
    pub sphere_start_hi: [f32; 3],
    /// `R = r + o` in m.
    pub collision_radius: f32,
    pub sphere_start_lo: [f32; 3],
    /// True radius `r` in m.
    pub radius: f32,
    /// Frame end minus frame start, in m.
    pub sphere_delta: [f32; 3],
    pub has_sphere: u32,
    /// The sphere where metrics see it (hi + lo), in m.
    pub metrics_center_hi: [f32; 3],
    /// 0: reflect, 1: ray-sphere.
    pub response: u32,
    pub metrics_center_lo: [f32; 3],
    /// Substeps per dispatch of the fused path.
    pub fused_chunk: u32,
    pub family: [FamilyGpu; MAX_FAMILIES],
    /// Always 1.0, opaque to the shader compiler (keeps two-sum exact; see cloth.wgsl).
    pub one: f32,
    pub _pad: [f32; 3],
}

/// `Step` in cloth.wgsl, one per substep at a [`STEP_STRIDE`]-aligned dynamic offset.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, Pod, Zeroable)]
pub struct Step {
    /// 1-based substep.
    pub s: u32,
    pub _pad: [u32; 3],
}

/// `MetricsPartial` in metrics.wgsl: one 16 x 16 workgroup's reduction.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, Pod, Zeroable)]
pub struct MetricsPartial {
    pub max_point_depth: f32,
    pub max_face_depth: f32,
    pub kinetic: f32,
    pub gravitational: f32,
    pub elastic: f32,
    pub max_strain: f32,
    pub points_inside: u32,
    pub non_finite: u32,
}

/// Bytes per point of each `array<vec4<f32>>` region.
pub const POINT_BYTES: u64 = 16;
/// Regions of the `work` buffer (WORK_* in cloth.wgsl).
pub const WORK_REGIONS: u64 = 8;

const _: () = assert!(std::mem::size_of::<FamilyGpu>() == 32);
const _: () = assert!(std::mem::size_of::<Params>() == 128 + 32 * MAX_FAMILIES + 16);
const _: () = assert!(std::mem::size_of::<Step>() == 16);
const _: () = assert!(std::mem::size_of::<MetricsPartial>() == 32);

/// Splits an f64 into the nearest f32 and the f32 of the rest (hi + lo).
pub fn split(x: f64) -> (f32, f32) {
    let hi = x as f32;
    (hi, (x - hi as f64) as f32)
}

/// Splits a 3-vector.
pub fn split3(v: [f64; 3]) -> ([f32; 3], [f32; 3]) {
    let s = v.map(split);
    (s.map(|p| p.0), s.map(|p| p.1))
}
