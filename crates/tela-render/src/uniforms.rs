//! Rust mirrors of the WGSL uniform, storage and per-instance data, with their
//! sizes checked at compile time here and against naga's layout of the shaders
//! in the tests.

use bytemuck::{Pod, Zeroable};

/// `Frame` in `shaders/common.wgsl`: everything the draw shaders share.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub(crate) struct FrameUniforms {
    /// Clip-from-world matrix, column-major.
    pub view_proj: [[f32; 4]; 4],
    /// Eye position in m (w unused).
    pub eye: [f32; 4],
    /// Unit vector towards the light (xyz) and the ambient share 0..1 (w).
    pub light_dir: [f32; 4],
    /// Linear RGB of the cloth's front face (the side its triangles wind counter-clockwise).
    pub cloth_front: [f32; 4],
    /// Linear RGB of the cloth's back face.
    pub cloth_back: [f32; 4],
    /// Linear RGB behind everything.
    pub background: [f32; 4],
    /// The floor the cloth's contact shadow falls on: unit normal `n` (xyz) and
    /// offset `d` (w) of its plane `n . p = d`.
    pub shadow_floor: [f32; 4],
    /// Checker cells along u and v, checker darkening 0..1 (0 = off), contact-shadow falloff height in m.
    pub checker: [f32; 4],
    /// Shadow casters in the caster buffer (x); y, z, w unused.
    pub counts: [u32; 4],
}
const _: () = assert!(std::mem::size_of::<FrameUniforms>() == 192);

/// `ClothGrid` in `shaders/cloth_vertices.wgsl`: how to read positions.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq, Eq)]
pub(crate) struct ClothGridUniforms {
    pub nx: u32,
    pub ny: u32,
    /// f32s from one point to the next in the position buffer.
    pub stride: u32,
    /// f32s before the first point's x.
    pub offset: u32,
}
const _: () = assert!(std::mem::size_of::<ClothGridUniforms>() == 16);

/// `ClothVertex` in `shaders/cloth_vertices.wgsl`: one drawable cloth vertex,
/// written by the `cloth_vertices` compute pass.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct ClothVertex {
    /// Position in m.
    pub position: [f32; 3],
    /// Texture coordinate along the grid's i axis, 0..1.
    pub u: f32,
    /// Unit smooth normal (front side).
    pub normal: [f32; 3],
    /// Texture coordinate along the grid's j axis, 0..1.
    pub v: f32,
}
const _: () = assert!(std::mem::size_of::<ClothVertex>() == 32);

/// `Caster` in `shaders/ground.wgsl`: what casts a soft blob shadow on the
/// floors, a segment swept by a radius (a sphere is a segment of length 0).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub(crate) struct Caster {
    /// One end in m (xyz); the radius of the shadow's footprint in m (w).
    pub a: [f32; 4],
    /// The other end in m (xyz); how far the caster reaches below the segment, in m (w).
    pub b: [f32; 4],
}
const _: () = assert!(std::mem::size_of::<Caster>() == 32);

/// One floor (the ground, or a plane collider), per instance of `vs_ground`
/// (`shaders/ground.wgsl`, attributes 0..4): a square on its plane.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub(crate) struct FloorInstance {
    /// Centre of the square in m, on the plane (xyz); half its side in m (w).
    pub center_extent: [f32; 4],
    /// Unit vector along the plane, one side of the square (xyz); tile size in m (w).
    pub u_tile: [f32; 4],
    /// Unit normal, the side it is seen from (xyz); 1 = fade into the background
    /// towards the edge, 0 = a crisp edge (w).
    pub normal_fade: [f32; 4],
    /// Linear RGB (xyz); how much the dark tiles darken, 0..1 (w).
    pub color_contrast: [f32; 4],
    /// A point the tiles are laid out from, in m (xyz; w unused): they move with it.
    pub anchor: [f32; 4],
}
const _: () = assert!(std::mem::size_of::<FloorInstance>() == 80);

/// One solid collider, per instance of `vs_solid` (`shaders/solid.wgsl`,
/// attributes 1..6): a box of half size `core` dilated by `rounding`, rotated
/// and placed. A sphere has no core; a capsule's core is its segment along y.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub(crate) struct SolidInstance {
    /// The rotation's columns: where the local x, y and z axes point (xyz; w unused).
    pub x_axis: [f32; 4],
    pub y_axis: [f32; 4],
    pub z_axis: [f32; 4],
    /// Centre in m (xyz); rounding radius in m (w).
    pub origin_rounding: [f32; 4],
    /// Half size of the core box in m (xyz; w unused).
    pub core: [f32; 4],
    /// Linear RGB (xyz; w unused).
    pub color: [f32; 4],
}
const _: () = assert!(std::mem::size_of::<SolidInstance>() == 96);

/// The byte sizes the WGSL structs must have, by WGSL file and struct name, for the layout test.
pub const WGSL_SIZES: &[(&str, &str, usize)] = &[
    ("common.wgsl", "Frame", std::mem::size_of::<FrameUniforms>()),
    ("cloth_vertices.wgsl", "ClothGrid", std::mem::size_of::<ClothGridUniforms>()),
    ("cloth_vertices.wgsl", "ClothVertex", std::mem::size_of::<ClothVertex>()),
    ("ground.wgsl", "Caster", std::mem::size_of::<Caster>()),
];
