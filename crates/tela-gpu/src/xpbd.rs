//! XPBD's pipelines (docs/physics.md §10; kernels in `shaders/xpbd.wgsl`):
//! five dispatches a substep, on the per-stage layout and bindings.

use tela::XpbdConstants;

/// The five kernels of a substep, in order.
pub struct XpbdPipelines {
    stages: [wgpu::ComputePipeline; 5],
}

/// Entry points of `xpbd.wgsl`, in dispatch order.
const ENTRIES: [&str; 5] = ["xpbd_predict", "xpbd_project", "xpbd_correct", "xpbd_damp", "xpbd_finish"];

impl XpbdPipelines {
    /// Builds the pipelines with `pipeline(entry, override constants)`; the
    /// mass splitting enters as override constants, rounded to f32 once as
    /// the CPU's f32 path rounds it.
    pub fn new(constants: &XpbdConstants, pipeline: impl Fn(&str, &[(&str, f64)]) -> wgpu::ComputePipeline) -> Self {
        let split = [
            ("XPBD_POSITION_SPLIT", constants.position_split as f32 as f64),
            ("XPBD_DAMPING_SPLIT", constants.damping_split as f32 as f64),
        ];
        Self { stages: ENTRIES.map(|e| pipeline(e, &split)) }
    }

    /// The kernels of one substep, in dispatch order.
    pub fn substep(&self) -> &[wgpu::ComputePipeline; 5] {
        &self.stages
    }
}
