// The cloth: two-sided, lit with its smooth normals, front and back in their
// own colours (the back face makes penetration visible, as in the paper), with
// an optional procedural checker so stretching shows as non-square cells.

struct ClothIn {
    @location(0) pos_u: vec4<f32>,
    @location(1) normal_v: vec4<f32>,
};

struct ClothOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
};

@vertex
fn vs_cloth(v: ClothIn) -> ClothOut {
    var out: ClothOut;
    out.clip = frame.view_proj * vec4<f32>(v.pos_u.xyz, 1.0);
    out.world = v.pos_u.xyz;
    out.normal = v.normal_v.xyz;
    out.uv = vec2<f32>(v.pos_u.w, v.normal_v.w);
    return out;
}

// Box-filtered checker (1 on one colour, 0 on the other), anti-aliased by its
// screen-space footprint, so it does not shimmer where MSAA cannot help.
fn checker(p: vec2<f32>) -> f32 {
    let w = max(fwidth(p), vec2<f32>(1e-4));
    let i = 2.0 * (abs(fract((p - 0.5 * w) * 0.5) - 0.5) - abs(fract((p + 0.5 * w) * 0.5) - 0.5)) / w;
    return 0.5 - 0.5 * i.x * i.y;
}

@fragment
fn fs_cloth(v: ClothOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let c = checker(v.uv * frame.checker.xy);
    var n = normalize(v.normal);
    var base = frame.cloth_front.rgb;
    if (!front) {
        n = -n;
        base = frame.cloth_back.rgb;
    }
    base = base * (1.0 - frame.checker.z * c);
    return vec4<f32>(shade(base, n, v.world), 1.0);
}
