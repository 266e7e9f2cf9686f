//! Host mirrors of the WGSL structs in `shaders/cloth.wgsl`,
//! `shaders/collide.wgsl` and `shaders/metrics.wgsl`: same fields, same
//! order, sizes asserted here and checked against naga's layout of the
//! shaders in `tests/shaders_validate.rs`, as are the values of the
//! `SHAPE_*` and `RESPONSE_*` constants on both sides.

use bytemuck::{Pod, Zeroable};
use tela::{ColliderAt, ColliderFrame, Response, Shape};

/// Spring families a cloth can have (structural, shear, bend: two directions each).
pub const MAX_FAMILIES: usize = 6;

/// The fused kernel's `INTEGRATOR` override for RK4 (`INTEGRATOR_RK4` in fused_small_cloth.wgsl).
pub const INTEGRATOR_RK4: u32 = 0;
/// `INTEGRATOR` for symplectic Euler (`INTEGRATOR_SYMPLECTIC_EULER`).
pub const INTEGRATOR_SYMPLECTIC_EULER: u32 = 1;
/// `INTEGRATOR` for velocity Verlet (`INTEGRATOR_VERLET`).
pub const INTEGRATOR_VERLET: u32 = 2;

/// `ColliderRecord::kind` of a sphere (`SHAPE_SPHERE` in collide.wgsl).
pub const SHAPE_SPHERE: u32 = 0;
/// `ColliderRecord::kind` of a capsule.
pub const SHAPE_CAPSULE: u32 = 1;
/// `ColliderRecord::kind` of a plane (a half-space).
pub const SHAPE_PLANE: u32 = 2;
/// `ColliderRecord::kind` of a box, rounded or not.
pub const SHAPE_BOX: u32 = 3;

/// `ColliderRecord::response` of `reflect`, the paper's method 1 (`RESPONSE_REFLECT` in collide.wgsl).
pub const RESPONSE_REFLECT: u32 = 0;
/// `ColliderRecord::response` of `ray-sphere`, the paper's method 2.
pub const RESPONSE_RAY_SPHERE: u32 = 1;
/// `ColliderRecord::response` of `project`.
pub const RESPONSE_PROJECT: u32 = 2;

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
    /// Padding.
    pub _pad0: f32,
    /// Column offset of the partner point.
    pub di: i32,
    /// Row offset of the partner point.
    pub dj: i32,
    /// Padding.
    pub _pad1: [i32; 2],
}

/// `Params` in cloth.wgsl: what a frame needs beyond the per-dispatch substep.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, Pod, Zeroable)]
pub struct Params {
    /// Points along a row.
    pub nx: u32,
    /// Rows.
    pub ny: u32,
    /// `nx * ny`.
    pub n: u32,
    /// Spring families in `family`.
    pub families: u32,
    /// Time step in s.
    pub dt: f32,
    /// `dt / 2`.
    pub half_dt: f32,
    /// `dt / 6`.
    pub sixth_dt: f32,
    /// Substeps per frame.
    pub substeps: u32,
    /// m/s^2.
    pub gravity: [f32; 3],
    /// kg.
    pub point_mass: f32,
    /// Records in the collider buffer that the kernels read.
    pub colliders: u32,
    /// Substeps per dispatch of the fused path.
    pub fused_chunk: u32,
    /// Always 1.0, opaque to the shader compiler (keeps two-sum exact; see cloth.wgsl).
    pub one: f32,
    /// Colliders with face contact this frame (faces.wgsl); 0 leaves every kernel as without faces.
    pub faces: u32,
    /// The spring families; the first `families` are used.
    pub family: [FamilyGpu; MAX_FAMILIES],
}

/// `Step` in cloth.wgsl, one per substep at a `step_stride`-aligned dynamic
/// offset, then one per substep, collider and iteration for the face passes.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, Pod, Zeroable)]
pub struct Step {
    /// 1-based substep.
    pub s: u32,
    /// The collider the face passes (faces.wgsl) work on.
    pub collider: u32,
    /// The face passes' Jacobi iteration (0-based).
    pub iteration: u32,
    /// Padding.
    pub _pad: u32,
}

/// `ColliderRecord` in collide.wgsl: one collider through one frame (or,
/// for metrics, where it stands: start = end). Translations are two-float
/// (`hi + lo`, the f64 split once), rotations unit quaternions `[x, y, z, w]`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, Pod, Zeroable)]
pub struct ColliderRecord {
    /// Translation at the frame's start, high part, in m.
    pub start_hi: [f32; 3],
    /// `SHAPE_*`.
    pub kind: u32,
    /// Translation at the frame's start, low part.
    pub start_lo: [f32; 3],
    /// `RESPONSE_*`.
    pub response: u32,
    /// Translation at the frame's end, high part, in m.
    pub end_hi: [f32; 3],
    /// Radius offset `o` in m (docs/physics.md §4.3).
    pub offset: f32,
    /// Translation at the frame's end, low part.
    pub end_lo: [f32; 3],
    /// Restitution `e`.
    pub restitution: f32,
    /// Rotation at the frame's start.
    pub rot_start: [f32; 4],
    /// Rotation at the frame's end.
    pub rot_end: [f32; 4],
    /// The frame's turn, `rot_end = turn * rot_start`, computed in f64: unit
    /// axis (xyz, world frame) and angle in rad (w); 0 without rotation.
    pub turn: [f32; 4],
    /// Sphere: unused; capsule: `a`; plane: the unit normal; box: the core
    /// half size `half - rounding`; local, in m.
    pub p0: [f32; 3],
    /// Sphere and capsule: the radius; box: the rounding; in m.
    pub radius: f32,
    /// Capsule: `b`, local, in m.
    pub p1: [f32; 3],
    /// Friction `mu`.
    pub friction: f32,
    /// `end - start` of the translation, in f64 rounded once, in m.
    pub motion: [f32; 3],
    /// Bounding radius plus offset, with a margin for f32: a point farther
    /// than this from the translation is outside; negative: unbounded (a plane).
    pub reach: f32,
    /// How far the collision surface lies outside the core (a point, segment,
    /// plane or box): sphere and capsule `r + o`, box `rounding + o`, plane
    /// `o`; the f64 value's high part, in m (for a sphere, the paper's `R`).
    pub collision_radius: f32,
    /// Its low part.
    pub collision_radius_lo: f32,
    /// `R^2` as the CPU rounds it (f64), high and low part, in m^2 (spheres).
    pub radius2: [f32; 2],
    /// The low part of `motion` (`end - start - motion` in f64).
    pub motion_lo: [f32; 3],
    /// Padding.
    pub _pad: f32,
    /// The low part of `p0` (its f64 value minus `p0`).
    pub p0_lo: [f32; 3],
    /// Padding.
    pub _pad1: f32,
    /// The low part of `p1`.
    pub p1_lo: [f32; 3],
    /// Padding.
    pub _pad2: f32,
}

/// `MetricsPartial` in metrics.wgsl: one 16 x 16 workgroup's reduction.
/// Record `z * groups + g` of workgroup `g`: `z = 0` holds the cloth's
/// energies, strain and finiteness; `z = 1 + k` collider `k`'s contact figures.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, Pod, Zeroable)]
pub struct MetricsPartial {
    /// Deepest point inside the true surface, m.
    pub max_point_depth: f32,
    /// Deepest point of a triangle inside the true surface, m.
    pub max_face_depth: f32,
    /// Kinetic energy, J.
    pub kinetic: f32,
    /// Gravitational energy, J.
    pub gravitational: f32,
    /// Elastic energy, J.
    pub elastic: f32,
    /// Largest strain.
    pub max_strain: f32,
    /// Points inside the true surface.
    pub points_inside: u32,
    /// Non-finite position or velocity parts.
    pub non_finite: u32,
}

/// Bytes per point of each `array<vec4<f32>>` region.
pub const POINT_BYTES: u64 = 16;
/// Regions of the `work` buffer (WORK_* in cloth.wgsl).
pub const WORK_REGIONS: u64 = 8;

const _: () = assert!(std::mem::size_of::<FamilyGpu>() == 32);
const _: () = assert!(std::mem::size_of::<Params>() == 64 + 32 * MAX_FAMILIES);
const _: () = assert!(std::mem::size_of::<Step>() == 16);
const _: () = assert!(std::mem::size_of::<ColliderRecord>() == 224);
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

fn f32s<const N: usize>(v: [f64; N]) -> [f32; N] {
    v.map(|x| x as f32)
}

impl ColliderRecord {
    /// The record of a collider through a frame.
    pub fn of_frame(f: &ColliderFrame) -> ColliderRecord {
        let mut r = Self::of_shape(&f.shape);
        r.response = match f.contact.response {
            Response::Reflect => RESPONSE_REFLECT,
            Response::RaySphere => RESPONSE_RAY_SPHERE,
            Response::Project => RESPONSE_PROJECT,
        };
        r.offset = f.contact.offset as f32;
        let o = f.contact.offset;
        let surface = match f.shape {
            Shape::Sphere { radius } | Shape::Capsule { radius, .. } => radius + o,
            Shape::Box { rounding, .. } => rounding + o,
            Shape::Plane { .. } => o,
        };
        (r.collision_radius, r.collision_radius_lo) = split(surface);
        let (r2_hi, r2_lo) = split(surface * surface);
        r.radius2 = [r2_hi, r2_lo];
        r.restitution = f.contact.restitution as f32;
        r.friction = f.contact.friction as f32;
        (r.start_hi, r.start_lo) = split3(f.start.translation);
        (r.end_hi, r.end_lo) = split3(f.end.translation);
        (r.motion, r.motion_lo) = split3(std::array::from_fn(|k| f.end.translation[k] - f.start.translation[k]));
        r.rot_start = f32s(f.start.rotation);
        r.rot_end = f32s(f.end.rotation);
        // The turn as the CPU's slerp takes it: the short way round.
        let (qs, mut qe) = (f.start.q(), f.end.q());
        if qs.dot(qe) < 0.0 {
            qe = -qe;
        }
        let turn = (qe * qs.inverse()).normalize();
        let turn = if turn.w < 0.0 { -turn } else { turn };
        let sin_half = tela::DVec3::new(turn.x, turn.y, turn.z);
        // atan2, not acos(w): a small turn keeps its relative precision.
        let (axis, angle) = match sin_half.try_normalize() {
            Some(axis) if f.start.rotation != f.end.rotation => (axis, 2.0 * sin_half.length().atan2(turn.w)),
            _ => (tela::DVec3::X, 0.0),
        };
        r.turn = [axis.x as f32, axis.y as f32, axis.z as f32, angle as f32];
        let bound = f.shape.bound_radius();
        r.reach = if bound.is_finite() { ((bound + f.contact.offset) * (1.0 + 1e-5) + 1e-6) as f32 } else { -1.0 };
        r
    }

    /// The record of a collider where metrics see it: start = end = its pose.
    pub fn of_place(c: &ColliderAt) -> ColliderRecord {
        let frame = ColliderFrame {
            kind: match c.shape {
                Shape::Sphere { .. } => tela::ShapeKind::Sphere,
                Shape::Capsule { .. } => tela::ShapeKind::Capsule,
                Shape::Plane { .. } => tela::ShapeKind::Plane,
                Shape::Box { .. } => tela::ShapeKind::Box,
            },
            shape: c.shape,
            contact: tela::ContactModel {
                response: Response::Project,
                offset: 0.0,
                restitution: 0.0,
                friction: 0.0,
                faces: false,
            },
            start: c.pose,
            end: c.pose,
        };
        Self::of_frame(&frame)
    }

    /// Kind and shape parameters.
    fn of_shape(shape: &Shape) -> ColliderRecord {
        let mut r = ColliderRecord::default();
        match *shape {
            Shape::Sphere { radius } => {
                r.kind = SHAPE_SPHERE;
                r.radius = radius as f32;
            }
            Shape::Capsule { a, b, radius } => {
                r.kind = SHAPE_CAPSULE;
                (r.p0, r.p0_lo) = split3(a.to_array());
                (r.p1, r.p1_lo) = split3(b.to_array());
                r.radius = radius as f32;
            }
            Shape::Plane { normal } => {
                r.kind = SHAPE_PLANE;
                (r.p0, r.p0_lo) = split3(normal.to_array());
            }
            Shape::Box { half, rounding } => {
                r.kind = SHAPE_BOX;
                (r.p0, r.p0_lo) = split3((half - tela::DVec3::splat(rounding)).to_array());
                r.radius = rounding as f32;
            }
        }
        r
    }
}
