// The floors: the ground (a square at y = ground height under the camera's
// target, fading into the background with distance) or the plane colliders
// (finite squares around the scene with a crisp edge), one instance each,
// tiled in squares, with a soft blob shadow under each solid collider that
// sharpens and darkens as it comes down to the floor. (The cloth's own contact
// shadow is drawn over the first floor by shadow.wgsl.)

// A segment swept by a radius (a sphere: both ends at its centre). Mirrored by
// `Caster` in src/uniforms.rs.
struct Caster {
    // xyz: one end in m; w: radius of the shadow's footprint in m.
    a: vec4<f32>,
    // xyz: the other end in m; w: how far the caster reaches below the segment, in m.
    b: vec4<f32>,
};

@group(0) @binding(1) var<storage, read> casters: array<Caster>;

struct FloorIn {
    @builtin(vertex_index) i: u32,
    // xyz: centre on the plane; w: half side in m.
    @location(0) center_extent: vec4<f32>,
    // xyz: unit vector along one side; w: tile size in m.
    @location(1) u_tile: vec4<f32>,
    // xyz: unit normal; w: 1 = fade towards the edge, 0 = crisp edge.
    @location(2) normal_fade: vec4<f32>,
    // rgb: linear colour; w: darkening of the dark tiles.
    @location(3) color_contrast: vec4<f32>,
    // xyz: where the tiles are laid out from.
    @location(4) anchor: vec4<f32>,
};

struct FloorOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) @interpolate(flat) center_extent: vec4<f32>,
    @location(2) @interpolate(flat) u_tile: vec4<f32>,
    @location(3) @interpolate(flat) normal_fade: vec4<f32>,
    @location(4) @interpolate(flat) color_contrast: vec4<f32>,
    @location(5) @interpolate(flat) anchor: vec4<f32>,
};

@vertex
fn vs_ground(f: FloorIn) -> FloorOut {
    // Two triangles: corners (-1,-1) (1,1) (1,-1) / (-1,-1) (-1,1) (1,1) in (u, v),
    // counter-clockwise seen from the normal's side (v = u x n).
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, 1.0), vec2<f32>(1.0, -1.0),
        vec2<f32>(-1.0, -1.0), vec2<f32>(-1.0, 1.0), vec2<f32>(1.0, 1.0),
    );
    let c = corners[f.i];
    let u = f.u_tile.xyz;
    let v = cross(u, f.normal_fade.xyz);
    let world = f.center_extent.xyz + f.center_extent.w * (c.x * u + c.y * v);
    var out: FloorOut;
    out.clip = frame.view_proj * vec4<f32>(world, 1.0);
    out.world = world;
    out.center_extent = f.center_extent;
    out.u_tile = f.u_tile;
    out.normal_fade = f.normal_fade;
    out.color_contrast = f.color_contrast;
    out.anchor = f.anchor;
    return out;
}

fn tiles(p: vec2<f32>) -> f32 {
    let w = max(fwidth(p), vec2<f32>(1e-4));
    let i = 2.0 * (abs(fract((p - 0.5 * w) * 0.5) - 0.5) - abs(fract((p + 0.5 * w) * 0.5) - 0.5)) / w;
    return 0.5 - 0.5 * i.x * i.y;
}

@fragment
fn fs_ground(f: FloorOut) -> @location(0) vec4<f32> {
    let n = f.normal_fade.xyz;
    let u = f.u_tile.xyz;
    let v = cross(u, n);
    let rel = f.world - f.anchor.xyz;
    let t = tiles(vec2<f32>(dot(rel, u), dot(rel, v)) / f.u_tile.w);
    var color = f.color_contrast.rgb * (1.0 - f.color_contrast.w * t);
    color = shade(color, n, f.world);
    let d0 = dot(n, f.center_extent.xyz);
    for (var k = 0u; k < frame.counts.x; k++) {
        let c = casters[k];
        let ha = dot(n, c.a.xyz) - d0;
        let hb = dot(n, c.b.xyz) - d0;
        if (max(ha, hb) < 0.0) {
            continue; // behind this floor
        }
        let r = c.a.w;
        let h = max(min(ha, hb) - c.b.w, 0.0);
        // The segment seen straight down onto the floor, and the distance to it.
        let pa = c.a.xyz - ha * n;
        let ab = (c.b.xyz - hb * n) - pa;
        let s = clamp(dot(f.world - pa, ab) / max(dot(ab, ab), 1e-12), 0.0, 1.0);
        let d = length(f.world - (pa + s * ab));
        let outer = r * (1.0 + 0.6 * h / r) + 0.05;
        let inner = r * 0.1;
        let strength = 0.55 / (1.0 + 1.5 * h / r);
        color = color * (1.0 - strength * (1.0 - smoothstep(inner, outer, d)));
    }
    let fade = f.normal_fade.w * smoothstep(0.55, 1.0, length(f.world - f.center_extent.xyz) / f.center_extent.w);
    return vec4<f32>(mix(color, frame.background.rgb, fade), 1.0);
}
