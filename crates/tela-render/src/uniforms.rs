//! Rust mirrors of the WGSL uniform and storage structs, with their sizes checked
//! at compile time here and against naga's layout of the shaders in the tests.

use bytemuck::{Pod, Zeroable};

/// `Frame` in `shaders/common.wgsl`: everything the draw shaders share.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct FrameUniforms {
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
    pub sphere_color: [f32; 4],
    pub ground_color: [f32; 4],
    pub background: [f32; 4],
    /// Sphere centre in m (xyz) and radius in m (w; 0 = no sphere).
    pub sphere: [f32; 4],
    /// Ground height in m, half extent of the ground square in m, its centre x and z in m.
    pub ground: [f32; 4],
    /// Checker cells along u and v, checker darkening 0..1 (0 = off), contact-shadow falloff height in m.
    pub checker: [f32; 4],
}
const _: () = assert!(std::mem::size_of::<FrameUniforms>() == 224);

/// `ClothGrid` in `shaders/cloth_vertices.wgsl`: how to read positions.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq, Eq)]
pub struct ClothGridUniforms {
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

/// The byte sizes the WGSL structs must have, by WGSL name and file, for the layout test.
pub const WGSL_SIZES: &[(&str, &str, usize)] = &[
    ("common.wgsl", "Frame", std::mem::size_of::<FrameUniforms>()),
    ("cloth_vertices.wgsl", "ClothGrid", std::mem::size_of::<ClothGridUniforms>()),
    ("cloth_vertices.wgsl", "ClothVertex", std::mem::size_of::<ClothVertex>()),
];
