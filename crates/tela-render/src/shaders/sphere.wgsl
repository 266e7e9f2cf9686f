// The sphere collider: a unit UV sphere moved to the centre and scaled to the
// true radius r (the cloth rests on r + o, o = the radius offset, a hair outside).

struct SphereOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
};

@vertex
fn vs_sphere(@location(0) unit: vec3<f32>) -> SphereOut {
    var out: SphereOut;
    let world = frame.sphere.xyz + frame.sphere.w * unit;
    out.clip = frame.view_proj * vec4<f32>(world, 1.0);
    out.world = world;
    out.normal = unit;
    return out;
}

@fragment
fn fs_sphere(v: SphereOut) -> @location(0) vec4<f32> {
    return vec4<f32>(shade(frame.sphere_color.rgb, normalize(v.normal), v.world), 1.0);
}
