// The cloth's contact shadow: the cloth mesh flattened straight onto the first
// floor (along its normal), each vertex darkening the floor by
// exp(-height / falloff), so the parts touching or nearly touching the floor
// leave a dark, soft mark and the parts high above leave almost none. Blended
// multiplicatively; the pipeline's stencil test lets each pixel of that floor
// be darkened once, where folds overlap, and nothing outside it.

struct ShadowOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) darkness: f32,
};

@vertex
fn vs_shadow(@location(0) pos_u: vec4<f32>, @location(1) normal_v: vec4<f32>) -> ShadowOut {
    let n = frame.shadow_floor.xyz;
    let above_floor = dot(n, pos_u.xyz) - frame.shadow_floor.w;
    let h = max(above_floor, 0.0);
    let flattened = pos_u.xyz - above_floor * n + 0.002 * n;
    var out: ShadowOut;
    out.clip = frame.view_proj * vec4<f32>(flattened, 1.0);
    // Seen from behind the floor there is no floor to shade.
    let seen = select(0.0, 1.0, dot(n, frame.eye.xyz) > frame.shadow_floor.w);
    out.darkness = seen * 0.6 * exp(-h / max(frame.checker.w, 1e-4));
    return out;
}

@fragment
fn fs_shadow(v: ShadowOut) -> @location(0) vec4<f32> {
    return vec4<f32>(vec3<f32>(1.0 - v.darkness), 1.0);
}
