//! What the colliders become on the GPU: the two solid meshes, one instance
//! per solid collider, the floors, and the blob-shadow casters.

use glam::{Mat3, Quat, Vec3};

use crate::camera::{Bounds, Camera};
use crate::shapes::{floor_index, ColliderShape};
use crate::uniforms::{Caster, FloorInstance, SolidInstance};

/// The split of the rounded-cube mesh: the part of a cube-surface point within
/// [-t, t] picks the point of the core box, the rest the normal (`solid.wgsl`).
pub(crate) const CUBE_SPLIT: f32 = 0.5;

/// A floor made for a plane collider has half a side this many times the stage's radius.
pub(crate) const FLOOR_EXTENT: f32 = 2.5;

/// Linear RGB of each kind of thing drawn (see `Palette`).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Colors {
    pub sphere: [f32; 3],
    pub capsule: [f32; 3],
    pub rounded_box: [f32; 3],
    pub plane: [f32; 3],
    pub ground: [f32; 3],
}

/// The solid colliders as instances: the spheres first (drawn with the UV
/// sphere), then the capsules and boxes (drawn with the rounded cube).
pub(crate) fn solid_instances(colliders: &[ColliderShape], colors: &Colors) -> (Vec<SolidInstance>, usize) {
    let v4 = |v: Vec3, w: f32| [v.x, v.y, v.z, w];
    let make = |m: Mat3, origin: Vec3, rounding: f32, core: Vec3, color: [f32; 3]| SolidInstance {
        x_axis: v4(m.x_axis, 0.0),
        y_axis: v4(m.y_axis, 0.0),
        z_axis: v4(m.z_axis, 0.0),
        origin_rounding: v4(origin, rounding),
        core: v4(core, 0.0),
        color: v4(Vec3::from(color), 1.0),
    };
    let mut spheres = Vec::new();
    let mut others = Vec::new();
    for c in colliders {
        match *c {
            ColliderShape::Sphere { center, radius } => {
                spheres.push(make(Mat3::IDENTITY, Vec3::from(center), radius, Vec3::ZERO, colors.sphere))
            }
            ColliderShape::Capsule { a, b, radius } => {
                let (a, b) = (Vec3::from(a), Vec3::from(b));
                let axis = (b - a).try_normalize().unwrap_or(Vec3::Y);
                let x = axis.any_orthonormal_vector();
                // Right-handed (z = x cross y), so the mesh keeps facing outwards.
                let m = Mat3::from_cols(x, axis, x.cross(axis));
                let core = Vec3::new(0.0, 0.5 * (b - a).length(), 0.0);
                others.push(make(m, 0.5 * (a + b), radius, core, colors.capsule));
            }
            ColliderShape::Box { center, rotation, half, rounding } => {
                let half = Vec3::from(half).max(Vec3::ZERO);
                let rounding = rounding.clamp(0.0, half.min_element());
                let m = Mat3::from_quat(Quat::from_array(rotation).normalize());
                others.push(make(m, Vec3::from(center), rounding, half - Vec3::splat(rounding), colors.rounded_box));
            }
            ColliderShape::Plane { .. } => {}
        }
    }
    let n = spheres.len();
    spheres.extend(others);
    (spheres, n)
}

/// The blob shadow each solid collider casts: spheres and capsules their own
/// segment and radius; a box the capsule inscribed in it along its longest
/// axis (its footprint with the corners rounded off), reaching down as far as the box does.
pub(crate) fn casters(colliders: &[ColliderShape]) -> Vec<Caster> {
    let v4 = |v: Vec3, w: f32| [v.x, v.y, v.z, w];
    colliders
        .iter()
        .filter_map(|c| match *c {
            ColliderShape::Sphere { center, radius } => Some(Caster {
                a: [center[0], center[1], center[2], radius],
                b: [center[0], center[1], center[2], radius],
            }),
            ColliderShape::Capsule { a, b, radius } => {
                Some(Caster { a: v4(Vec3::from(a), radius), b: v4(Vec3::from(b), radius) })
            }
            ColliderShape::Box { center, rotation, half, .. } => {
                let m = Mat3::from_quat(Quat::from_array(rotation).normalize());
                let axes = [m.x_axis, m.y_axis, m.z_axis];
                let mut order = [0, 1, 2];
                order.sort_by(|&i, &j| half[j].total_cmp(&half[i]));
                let (long, r) = (order[0], half[order[1]].max(1e-4));
                let along = axes[long] * (half[long] - r).max(0.0);
                let below = (0..3).map(|k| axes[k].y.abs() * half[k]).sum::<f32>();
                let c = Vec3::from(center);
                Some(Caster { a: v4(c - along, r), b: v4(c + along, below - along.y.abs()) })
            }
            ColliderShape::Plane { .. } => None,
        })
        .collect()
}

/// The floors, the one the cloth's contact shadow falls on first: each plane
/// collider a square around `stage`'s centre, the floor ([`floor_index`]) first;
/// without a plane, the ground at height `ground_y`, a square under the
/// camera's target wide enough to reach the horizon, fading into the background.
pub(crate) fn floors(
    colliders: &[ColliderShape],
    stage: &Bounds,
    ground_y: f32,
    camera: &Camera,
    colors: &Colors,
) -> Vec<FloorInstance> {
    let v4 = |v: Vec3, w: f32| [v.x, v.y, v.z, w];
    let plane_floor = |point: [f32; 3], normal: [f32; 3]| {
        let (p, n) = (Vec3::from(point), Vec3::from(normal).try_normalize().unwrap_or(Vec3::Y));
        let c = stage.center();
        let center = c - n * n.dot(c - p);
        // Tiles along the world's x (and z) where the plane allows.
        let u = (Vec3::X - n * n.x).try_normalize().unwrap_or(Vec3::Z);
        FloorInstance {
            center_extent: v4(center, FLOOR_EXTENT * stage.radius()),
            u_tile: v4(u, nice_tile(stage.radius() / 4.0)),
            normal_fade: v4(n, 0.0),
            color_contrast: v4(Vec3::from(colors.plane), 0.2),
            anchor: v4(p, 0.0),
        }
    };
    let Some(first) = floor_index(colliders) else {
        let span = (camera.eye - camera.target).length();
        return vec![FloorInstance {
            center_extent: [camera.target.x, ground_y, camera.target.z, 3.0 * span + 2.0],
            u_tile: [1.0, 0.0, 0.0, 0.25],
            normal_fade: [0.0, 1.0, 0.0, 1.0],
            color_contrast: v4(Vec3::from(colors.ground), 0.12),
            anchor: [0.0, ground_y, 0.0, 0.0],
        }];
    };
    let order = std::iter::once(first).chain((0..colliders.len()).filter(|&k| k != first));
    order
        .filter_map(|k| match colliders[k] {
            ColliderShape::Plane { point, normal } => Some(plane_floor(point, normal)),
            _ => None,
        })
        .collect()
}

/// The tile size nearest `x` among 1, 2, 2.5 and 5 times a power of ten.
fn nice_tile(x: f32) -> f32 {
    if !(x.is_finite() && x > 0.0) {
        return 0.25;
    }
    let p = 10f32.powf(x.log10().floor());
    [1.0, 2.0, 2.5, 5.0, 10.0]
        .into_iter()
        .map(|m| m * p)
        .min_by(|a, b| (a / x).ln().abs().total_cmp(&(b / x).ln().abs()))
        .unwrap_or(x)
}

/// A unit sphere: `lon x lat` quads, triangles counter-clockwise seen from
/// outside, each vertex its own normal, split 0 (`solid.wgsl`).
pub(crate) fn uv_sphere(lon: u32, lat: u32) -> (Vec<[f32; 4]>, Vec<u32>) {
    let mut v = Vec::new();
    for j in 0..=lat {
        let theta = std::f32::consts::PI * j as f32 / lat as f32;
        // Exactly on the axis at the poles, so their sliver triangles are dropped.
        let (st, ct) = if j == 0 || j == lat { (0.0, if j == 0 { 1.0 } else { -1.0 }) } else { theta.sin_cos() };
        for i in 0..=lon {
            let phi = std::f32::consts::TAU * i as f32 / lon as f32;
            v.push([st * phi.cos(), ct, st * phi.sin(), 0.0]);
        }
    }
    let mut idx = Vec::new();
    let row = lon + 1;
    for j in 0..lat {
        for i in 0..lon {
            let (a, b, c, d) = (j * row + i, j * row + i + 1, (j + 1) * row + i + 1, (j + 1) * row + i);
            push_outward(&v, &mut idx, [a, b, c]);
            push_outward(&v, &mut idx, [a, c, d]);
        }
    }
    (v, idx)
}

/// The surface of the cube [-1, 1]^3, each face a grid whose lines fall on the
/// split (so flat faces stay flat) and, outside it, `band` steps whose normals
/// turn by equal angles (45 degrees in all to the cube's edge, where the next
/// face's band goes on to 90): vertices `[x, y, z, CUBE_SPLIT]`.
pub(crate) fn rounded_cube(band: u32) -> (Vec<[f32; 4]>, Vec<u32>) {
    let t = CUBE_SPLIT;
    let outer: Vec<f32> =
        (0..=band).map(|k| t + (1.0 - t) * (std::f32::consts::FRAC_PI_4 * k as f32 / band as f32).tan()).collect();
    let mut grid: Vec<f32> = outer.iter().rev().map(|g| -g).collect();
    grid.extend(&outer);
    grid[0] = -1.0;
    *grid.last_mut().expect("grid has points") = 1.0;
    let m = grid.len() as u32;
    let mut v = Vec::new();
    let mut idx = Vec::new();
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let base = v.len() as u32;
            let (ua, va) = ((axis + 1) % 3, (axis + 2) % 3);
            for &gv in &grid {
                for &gu in &grid {
                    let mut q = [0.0f32; 4];
                    q[axis] = sign;
                    q[ua] = gu;
                    q[va] = gv;
                    q[3] = t;
                    v.push(q);
                }
            }
            for j in 0..m - 1 {
                for i in 0..m - 1 {
                    let a = base + j * m + i;
                    let (b, c, d) = (a + 1, a + m + 1, a + m);
                    push_outward(&v, &mut idx, [a, b, c]);
                    push_outward(&v, &mut idx, [a, c, d]);
                }
            }
        }
    }
    (v, idx)
}

/// Appends triangle `t` wound counter-clockwise seen from outside (the meshes
/// are convex about the origin), dropping degenerate ones.
fn push_outward(v: &[[f32; 4]], idx: &mut Vec<u32>, mut t: [u32; 3]) {
    let [p, q, r] = t.map(|k| Vec3::from_slice(&v[k as usize]));
    let n = (q - p).cross(r - p);
    if n.length() < 1e-9 {
        return; // degenerate at a pole
    }
    if n.dot(p + q + r) < 0.0 {
        t.swap(1, 2);
    }
    idx.extend(t);
}

/// What `vs_solid` makes of mesh vertex `q_t` for a core box of half size
/// `core` dilated by `rounding`, in the shape's own frame: (point, unit normal).
/// The shader's arithmetic, on the CPU, for the tests.
#[cfg(test)]
fn solid_point(q_t: [f32; 4], core: Vec3, rounding: f32) -> (Vec3, Vec3) {
    let (q, t) = (Vec3::from_slice(&q_t), q_t[3]);
    let c = q.clamp(Vec3::splat(-t), Vec3::splat(t));
    let n = (q - c).normalize();
    (core * (c / t.max(1e-6)) + rounding * n, n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;
    use tela::Shape;

    /// Every vertex of the mesh as `shape` draws it lies on `shape`'s surface
    /// (its sdf, tela's, is 0 there) with the sdf's gradient as its normal
    /// where the surface is smooth, and every triangle faces outwards.
    fn check_on_surface(mesh: &(Vec<[f32; 4]>, Vec<u32>), core: Vec3, rounding: f32, shape: &Shape) {
        let (v, idx) = mesh;
        let pts: Vec<(Vec3, Vec3)> = v.iter().map(|&q| solid_point(q, core, rounding)).collect();
        for (p, n) in &pts {
            let d = shape.sdf(p.as_dvec3());
            assert!(d.abs() < 1e-5, "{shape:?}: vertex {p} is {d} m off the surface");
            // A sharp box's edges have no one normal.
            if rounding > 0.0 {
                let g = shape.normal(p.as_dvec3()).as_vec3();
                assert!(n.dot(g) > 0.9999, "{shape:?}: normal {n} at {p}, the sdf's gradient {g}");
            }
        }
        let mut faces = 0;
        for t in idx.chunks(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|k| pts[k as usize].0);
            let n = (b - a).cross(c - a);
            if n.length() > 1e-7 {
                faces += 1;
                assert!(n.dot(a + b + c) > 0.0, "{shape:?}: triangle {a} {b} {c} faces inwards");
            }
        }
        // At least the two triangles of each flat face of a sharp box.
        assert!(faces >= 12, "{shape:?}: only {faces} triangles with an area");
    }

    #[test]
    fn rounded_cube_draws_boxes_and_capsules_on_their_surface() {
        let mesh = rounded_cube(6);
        let half = Vec3::new(0.5, 0.3, 0.2);
        let r = 0.05;
        check_on_surface(&mesh, half - r, r, &Shape::Box { half: half.as_dvec3(), rounding: r as f64 });
        check_on_surface(&mesh, half, 0.0, &Shape::Box { half: half.as_dvec3(), rounding: 0.0 });
        let cap = Shape::Capsule { a: DVec3::new(0.0, -0.4, 0.0), b: DVec3::new(0.0, 0.4, 0.0), radius: 0.1 };
        check_on_surface(&mesh, Vec3::new(0.0, 0.4, 0.0), 0.1, &cap);
        check_on_surface(&uv_sphere(16, 8), Vec3::ZERO, 0.3, &Shape::Sphere { radius: 0.3 });
    }

    #[test]
    fn uv_sphere_is_closed() {
        let (_, idx) = uv_sphere(16, 8);
        // 16 x 8 quads less the 2 x 16 degenerate pole triangles.
        assert_eq!(idx.len() / 3, 2 * 16 * 8 - 2 * 16);
    }

    #[test]
    fn a_box_casts_the_capsule_inscribed_along_its_longest_axis() {
        let table = ColliderShape::Box {
            center: [0.0, 0.3, 0.0],
            rotation: [0.0, 0.0, 0.0, 1.0],
            half: [0.5, 0.3, 0.2],
            rounding: 0.05,
        };
        let [c] = casters(&[table])[..] else { panic!() };
        assert_eq!(c.a[3], 0.3, "footprint radius: the second longest half side");
        assert!((Vec3::from_slice(&c.a) - Vec3::new(-0.2, 0.3, 0.0)).length() < 1e-6, "{:?}", c.a);
        assert!((Vec3::from_slice(&c.b) - Vec3::new(0.2, 0.3, 0.0)).length() < 1e-6, "{:?}", c.b);
        assert!((c.b[3] - 0.3).abs() < 1e-6, "it reaches 0.3 m below its segment, to the floor");
    }

    #[test]
    fn the_plane_facing_up_is_the_floor_and_without_one_the_ground_is() {
        let colors =
            Colors { sphere: [0.0; 3], capsule: [0.0; 3], rounded_box: [0.0; 3], plane: [1.0; 3], ground: [0.5; 3] };
        let cam = Camera::look_at(Vec3::new(0.0, 2.0, 5.0), Vec3::ZERO);
        let stage = Bounds { min: Vec3::new(-1.0, 0.0, -1.0), max: Vec3::new(1.0, 1.0, 1.0) };
        let wall = ColliderShape::Plane { point: [-2.0, 0.0, 0.0], normal: [1.0, 0.0, 0.0] };
        let floor = ColliderShape::Plane { point: [5.0, -0.5, 3.0], normal: [0.0, 1.0, 0.0] };
        let ball = ColliderShape::Sphere { center: [0.0, 0.5, 0.0], radius: 0.2 };
        let f = floors(&[wall, ball, floor], &stage, 0.0, &cam, &colors);
        assert_eq!(f.len(), 2);
        // Under the stage's centre, on the floor's plane, with crisp edges.
        assert_eq!(f[0].center_extent[..3], [0.0, -0.5, 0.0]);
        assert_eq!(f[0].normal_fade, [0.0, 1.0, 0.0, 0.0]);
        assert_eq!(f[0].anchor[..3], [5.0, -0.5, 3.0]);
        assert_eq!(f[1].center_extent[..3], [-2.0, 0.5, 0.0]);
        let g = floors(&[ball], &stage, -0.25, &cam, &colors);
        assert_eq!(g.len(), 1);
        assert_eq!(g[0].center_extent[1], -0.25);
        assert_eq!(g[0].normal_fade, [0.0, 1.0, 0.0, 1.0], "the ground fades into the background");
    }

    #[test]
    fn nice_tiles() {
        assert_eq!(nice_tile(0.28), 0.25);
        assert!((nice_tile(0.053) - 0.05).abs() < 1e-6);
        assert_eq!(nice_tile(0.9), 1.0);
    }
}
