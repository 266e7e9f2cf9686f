// The ground: a square at height frame.ground.x, tiled in 0.25 m squares,
// fading into the background with distance, with a soft blob shadow under the
// sphere that sharpens and darkens as the sphere comes down to the ground.
// (The cloth's own contact shadow is drawn over it by shadow.wgsl.)

struct GroundOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
};

@vertex
fn vs_ground(@builtin(vertex_index) i: u32) -> GroundOut {
    // Two triangles: corners (-1,-1) (1,-1) (1,1) / (-1,-1) (1,1) (-1,1), counter-clockwise from above.
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, 1.0), vec2<f32>(1.0, -1.0),
        vec2<f32>(-1.0, -1.0), vec2<f32>(-1.0, 1.0), vec2<f32>(1.0, 1.0),
    );
    let c = corners[i];
    let e = frame.ground.y;
    let world = vec3<f32>(frame.ground.z + c.x * e, frame.ground.x, frame.ground.w + c.y * e);
    var out: GroundOut;
    out.clip = frame.view_proj * vec4<f32>(world, 1.0);
    out.world = world;
    return out;
}

fn tiles(p: vec2<f32>) -> f32 {
    let w = max(fwidth(p), vec2<f32>(1e-4));
    let i = 2.0 * (abs(fract((p - 0.5 * w) * 0.5) - 0.5) - abs(fract((p + 0.5 * w) * 0.5) - 0.5)) / w;
    return 0.5 - 0.5 * i.x * i.y;
}

@fragment
fn fs_ground(v: GroundOut) -> @location(0) vec4<f32> {
    let t = tiles(v.world.xz * 4.0);
    var color = frame.ground_color.rgb * (1.0 - 0.12 * t);
    color = shade(color, vec3<f32>(0.0, 1.0, 0.0), v.world);
    if (frame.sphere.w > 0.0) {
        let r = frame.sphere.w;
        let h = max(frame.sphere.y - frame.ground.x - r, 0.0);
        let d = length(v.world.xz - frame.sphere.xz);
        let outer = r * (1.0 + 0.6 * h / r) + 0.05;
        let inner = r * 0.1;
        let strength = 0.55 / (1.0 + 1.5 * h / r);
        color = color * (1.0 - strength * (1.0 - smoothstep(inner, outer, d)));
    }
    let fade = smoothstep(0.55, 1.0, length(v.world.xz - frame.ground.zw) / frame.ground.y);
    return vec4<f32>(mix(color, frame.background.rgb, fade), 1.0);
}
