// Compute pass `cloth_vertices`: one invocation per mass point (16 x 16 x 1
// workgroups) turns the solver's positions into drawable vertices with smooth
// normals. Each point *gathers* the normals of the (up to) four grid cells
// around it, so no atomics are needed: cell (ci, cj) with corners
// a = (ci, cj), b = (ci + 1, cj), c = (ci + 1, cj + 1), d = (ci, cj + 1) has the
// area-weighted normal (c - a) x (b - d), the side its triangles
// [a, c, b], [a, d, c] wind counter-clockwise around (the front).
//
// Positions are read as a flat f32 array with a stride and an offset, so the
// same pass reads a CPU upload (stride 3) or a GPU solver's own buffer
// (e.g. vec4 xyz + inverse mass: stride 4) in place.

struct ClothGrid {
    nx: u32,
    ny: u32,
    // f32s from one point to the next.
    stride: u32,
    // f32s before the first point's x.
    offset: u32,
};

struct ClothVertex {
    // xyz: position in m; w: u texture coordinate.
    pos_u: vec4<f32>,
    // xyz: unit normal; w: v texture coordinate.
    normal_v: vec4<f32>,
};

@group(0) @binding(0) var<uniform> grid: ClothGrid;
@group(0) @binding(1) var<storage, read> positions: array<f32>;
@group(0) @binding(2) var<storage, read_write> vertices: array<ClothVertex>;

fn point(i: i32, j: i32) -> vec3<f32> {
    let b = grid.offset + (u32(j) * grid.nx + u32(i)) * grid.stride;
    return vec3<f32>(positions[b], positions[b + 1u], positions[b + 2u]);
}

@compute @workgroup_size(16, 16, 1)
fn cloth_vertices(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= grid.nx || id.y >= grid.ny) {
        return;
    }
    let i = i32(id.x);
    let j = i32(id.y);
    let nx = i32(grid.nx);
    let ny = i32(grid.ny);
    var n = vec3<f32>(0.0);
    for (var cj = j - 1; cj <= j; cj++) {
        for (var ci = i - 1; ci <= i; ci++) {
            if (ci >= 0 && cj >= 0 && ci < nx - 1 && cj < ny - 1) {
                let a = point(ci, cj);
                let b = point(ci + 1, cj);
                let c = point(ci + 1, cj + 1);
                let d = point(ci, cj + 1);
                n += cross(c - a, b - d);
            }
        }
    }
    let len = length(n);
    if (len > 0.0) {
        n = n / len;
    } else {
        n = vec3<f32>(0.0, 1.0, 0.0);
    }
    let u = f32(i) / f32(max(nx - 1, 1));
    let v = f32(j) / f32(max(ny - 1, 1));
    vertices[id.y * grid.nx + id.x] = ClothVertex(vec4<f32>(point(i, j), u), vec4<f32>(n, v));
}
