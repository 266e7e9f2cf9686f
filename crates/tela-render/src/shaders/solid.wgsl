// The solid colliders: spheres, capsules and (rounded) boxes, one instance each.
//
// Each is a box of half size `core` dilated by a rounding radius, rotated and
// placed: a sphere has no core, a capsule's core is its segment (along local y),
// a box's is its outer half size less the rounding. A mesh vertex is a point q
// on the surface of the cube [-1, 1]^3 and a split t (w): the part of q within
// [-t, t] picks the point of the core, the rest its normal (q - clamp(q, -t, t),
// normalised), so the cube's faces map to the flat faces, their borders to the
// rounded edges and corners. The sphere mesh has t = 0: q is its own normal.
// Drawn at the true surface (the cloth rests a radius offset outside it).

struct SolidIn {
    @location(0) q_t: vec4<f32>,
    @location(1) x_axis: vec4<f32>,
    @location(2) y_axis: vec4<f32>,
    @location(3) z_axis: vec4<f32>,
    // xyz: centre in m; w: rounding radius in m.
    @location(4) origin_rounding: vec4<f32>,
    @location(5) core: vec4<f32>,
    @location(6) color: vec4<f32>,
};

struct SolidOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) @interpolate(flat) color: vec3<f32>,
};

@vertex
fn vs_solid(v: SolidIn) -> SolidOut {
    let t = v.q_t.w;
    let q = v.q_t.xyz;
    let c = clamp(q, vec3<f32>(-t), vec3<f32>(t));
    let n = normalize(q - c);
    let local = v.core.xyz * (c / max(t, 1e-6)) + v.origin_rounding.w * n;
    let r = mat3x3<f32>(v.x_axis.xyz, v.y_axis.xyz, v.z_axis.xyz);
    let world = r * local + v.origin_rounding.xyz;
    var out: SolidOut;
    out.clip = frame.view_proj * vec4<f32>(world, 1.0);
    out.world = world;
    out.normal = r * n;
    out.color = v.color.rgb;
    return out;
}

@fragment
fn fs_solid(v: SolidOut) -> @location(0) vec4<f32> {
    return vec4<f32>(shade(v.color, normalize(v.normal), v.world), 1.0);
}
