// Shared by every draw shader: the per-frame uniforms and the lighting model.
// Mirrored by `FrameUniforms` in src/uniforms.rs (192 bytes).

struct Frame {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    // xyz: unit vector towards the light; w: ambient share 0..1.
    light_dir: vec4<f32>,
    cloth_front: vec4<f32>,
    cloth_back: vec4<f32>,
    background: vec4<f32>,
    // The floor the cloth's contact shadow falls on: xyz its unit normal n, w its offset d (n . p = d).
    shadow_floor: vec4<f32>,
    // xy: checker cells along u, v; z: darkening 0..1 (0 = off); w: shadow falloff height in m.
    checker: vec4<f32>,
    // x: shadow casters in `casters` (ground.wgsl).
    counts: vec4<u32>,
};

@group(0) @binding(0) var<uniform> frame: Frame;

// Lambert diffuse from one directional light, a sky/ground hemisphere ambient
// and a faint Blinn-Phong highlight.
fn shade(base: vec3<f32>, n: vec3<f32>, world: vec3<f32>) -> vec3<f32> {
    let l = normalize(frame.light_dir.xyz);
    let v = normalize(frame.eye.xyz - world);
    let ambient = frame.light_dir.w * mix(0.6, 1.0, 0.5 + 0.5 * n.y);
    let diffuse = (1.0 - frame.light_dir.w) * max(dot(n, l), 0.0);
    let h = normalize(l + v);
    let highlight = 0.08 * pow(max(dot(n, h), 0.0), 48.0);
    return base * (ambient + diffuse) + vec3<f32>(highlight);
}
