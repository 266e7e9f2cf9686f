// The cloth's contact shadow: the cloth mesh flattened straight down onto the
// ground, each vertex darkening the ground by exp(-height / falloff), so the
// parts touching or nearly touching the ground leave a dark, soft mark and the
// parts high above leave almost none. Blended multiplicatively; the pipeline's
// stencil test lets each pixel be darkened once, where folds overlap.

struct ShadowOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) darkness: f32,
};

@vertex
fn vs_shadow(@location(0) pos_u: vec4<f32>, @location(1) normal_v: vec4<f32>) -> ShadowOut {
    let h = max(pos_u.y - frame.ground.x, 0.0);
    let flattened = vec3<f32>(pos_u.x, frame.ground.x + 0.002, pos_u.z);
    var out: ShadowOut;
    out.clip = frame.view_proj * vec4<f32>(flattened, 1.0);
    // Seen from under the ground there is no ground to shade.
    let above = select(0.0, 1.0, frame.eye.y > frame.ground.x);
    out.darkness = above * 0.6 * exp(-h / max(frame.checker.w, 1e-4));
    return out;
}

@fragment
fn fs_shadow(v: ShadowOut) -> @location(0) vec4<f32> {
    return vec4<f32>(vec3<f32>(1.0 - v.darkness), 1.0);
}
