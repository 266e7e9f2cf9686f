//! Face-aware contact on the GPU (docs/physics.md §9; the steps of
//! `tela`'s faces.rs, in `shaders/faces.wgsl`): per substep and collider with
//! `faces = true`, [`FACE_ITERATIONS`] Jacobi iterations of two dispatches,
//! `faces_triangles` (one record per triangle; after the first iteration only
//! the cells with a corner that moved in the one before) and `faces_gather`
//! (one writer per point), then `faces_velocity`: race-free and deterministic
//! without atomics.
//!
//! The passes are told their substep, collider and iteration by a [`Step`]
//! record at a dynamic offset: the first `substeps` records are the
//! integrators', then one per substep, collider slot and iteration,
//! `substeps + ((s - 1) C + k) FACE_ITERATIONS + it`.

use tela::ColliderFrame;

use crate::layout::Step;

/// Jacobi iterations per collider and substep (the CPU's, which stops early
/// when an iteration has no correction: the same result).
pub const FACE_ITERATIONS: u32 = tela::FACE_ITERATIONS;

/// Bytes of `face_records` per cell: two triangles, two `vec4<f32>` each.
pub const FACE_RECORD_BYTES_PER_CELL: u64 = 64;
/// Bytes of `face_records` per point: the normal it kept (step 3).
pub const FACE_KEPT_BYTES_PER_POINT: u64 = 16;
/// Bytes of `face_records` per cell and collider slot: the frame's deepest face so far (x).
pub const FACE_SWEPT_BYTES_PER_CELL: u64 = 16;

/// The two pipelines of one Jacobi iteration.
pub struct FacePipelines {
    /// Step 2 of faces.wgsl, one invocation per cell.
    pub triangles: wgpu::ComputePipeline,
    /// Step 3, one invocation per point.
    pub gather: wgpu::ComputePipeline,
    /// Step 5, one invocation per point.
    pub velocity: wgpu::ComputePipeline,
    /// The swept face depth's running maximum, one invocation per cell.
    pub swept_depth: wgpu::ComputePipeline,
}

impl FacePipelines {
    /// Compiles the `faces` module's entry points against `layout`.
    pub fn new(device: &wgpu::Device, module: &wgpu::ShaderModule, layout: &wgpu::PipelineLayout) -> FacePipelines {
        let pipeline = |entry: &str| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(layout),
                module,
                entry_point: Some(entry),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants: &[],
                    zero_initialize_workgroup_memory: false,
                },
                cache: None,
            })
        };
        FacePipelines {
            triangles: pipeline("faces_triangles"),
            gather: pipeline("faces_gather"),
            velocity: pipeline("faces_velocity"),
            swept_depth: pipeline("faces_swept_depth"),
        }
    }
}

/// The indices of the colliders with face contact, in scene order.
pub fn face_colliders(colliders: &[ColliderFrame]) -> Vec<u32> {
    (0..colliders.len() as u32).filter(|&k| colliders[k as usize].contact.faces).collect()
}

/// Cells of an `nx x ny` cloth.
pub fn cells(nx: u32, ny: u32) -> u64 {
    (nx.saturating_sub(1) * ny.saturating_sub(1)) as u64
}

/// Where the swept depths of collider slot `k` start in the face-record buffer, in bytes.
pub fn swept_offset(nx: u32, ny: u32, k: usize) -> u64 {
    cells(nx, ny) * FACE_RECORD_BYTES_PER_CELL
        + (nx * ny) as u64 * FACE_KEPT_BYTES_PER_POINT
        + k as u64 * cells(nx, ny) * FACE_SWEPT_BYTES_PER_CELL
}

/// Bytes of the face-record buffer for an `nx x ny` cloth and `capacity`
/// collider slots: the triangles' records, the points' kept normals (zero
/// when created, as step 5 leaves them), then each slot's swept depths.
pub fn face_record_bytes(nx: u32, ny: u32, capacity: usize) -> u64 {
    swept_offset(nx, ny, capacity.max(1))
}

/// Index of the [`Step`] record of the face passes of substep `s` (1-based)
/// on collider slot `k`, iteration `it`.
pub fn face_step_index(substeps: u32, capacity: usize, s: u32, k: u32, it: u32) -> u64 {
    let per_step = capacity as u64 * FACE_ITERATIONS as u64;
    substeps as u64 + (s as u64 - 1) * per_step + k as u64 * FACE_ITERATIONS as u64 + it as u64
}

/// The step records: the integrators' `substeps`, then those of the face passes.
pub fn step_records(substeps: u32, capacity: usize, stride: u64) -> Vec<u8> {
    let records = substeps as u64 * (1 + capacity as u64 * FACE_ITERATIONS as u64);
    let mut data = vec![0u8; (records * stride) as usize];
    let mut put = |index: u64, step: Step| {
        let at = (index * stride) as usize;
        data[at..at + std::mem::size_of::<Step>()].copy_from_slice(bytemuck::bytes_of(&step));
    };
    for s in 1..=substeps {
        put(s as u64 - 1, Step { s, ..Step::default() });
        for k in 0..capacity as u32 {
            for it in 0..FACE_ITERATIONS {
                let step = Step { s, collider: k, iteration: it, _pad: 0 };
                put(face_step_index(substeps, capacity, s, k, it), step);
            }
        }
    }
    data
}
