//! Triangle meshes of the collider shapes in their own frames, for formats
//! without analytic shapes (glTF). Outward normals, counter-clockwise faces.

use tela::{DVec3, Shape};

use crate::take::{plane_corners, tangents, ColliderTake};

/// Rings from pole to pole of a sphere or capsule (even: a capsule splits at the equator).
const RINGS: usize = 16;
/// Segments around.
const SEGMENTS: usize = 32;

/// An indexed triangle mesh in f32, as glTF stores it.
#[derive(Debug, Clone, Default)]
pub(crate) struct TriMesh {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub indices: Vec<u32>,
}

impl TriMesh {
    fn push(&mut self, p: DVec3, n: DVec3) -> u32 {
        self.positions.push(p.as_vec3().to_array());
        self.normals.push(n.as_vec3().to_array());
        (self.positions.len() - 1) as u32
    }
}

/// The collider's surface (a box without its rounding; a plane as its square).
pub(crate) fn collider_mesh(c: &ColliderTake) -> TriMesh {
    match c.shape {
        Shape::Sphere { radius } => lathe(DVec3::Y, DVec3::ZERO, DVec3::ZERO, radius),
        Shape::Capsule { a, b, radius } => {
            let axis = (b - a).try_normalize().unwrap_or(DVec3::Y);
            lathe(axis, b, a, radius)
        }
        Shape::Box { half, .. } => cuboid(half),
        Shape::Plane { normal } => {
            let (centre, side) = c.plane_square.unwrap_or((DVec3::ZERO, 1.0));
            let mut m = TriMesh::default();
            for p in plane_corners(normal, centre, side) {
                m.push(p, normal);
            }
            m.indices = vec![0, 1, 2, 0, 2, 3];
            m
        }
    }
}

/// A sphere (`top == bottom`) or capsule of radius `r` about the axis `u`: the
/// half towards `u` about `top`, the other half about `bottom`.
fn lathe(u: DVec3, top: DVec3, bottom: DVec3, r: f64) -> TriMesh {
    let (e1, e2) = tangents(u);
    let mut m = TriMesh::default();
    // The equator is doubled for a capsule: once about each centre, with the cylinder between.
    let rings: Vec<(f64, DVec3)> = (0..=RINGS)
        .flat_map(|i| {
            let theta = std::f64::consts::PI * i as f64 / RINGS as f64;
            match i.cmp(&(RINGS / 2)) {
                std::cmp::Ordering::Less => vec![(theta, top)],
                std::cmp::Ordering::Equal if top != bottom => vec![(theta, top), (theta, bottom)],
                std::cmp::Ordering::Equal => vec![(theta, top)],
                std::cmp::Ordering::Greater => vec![(theta, bottom)],
            }
        })
        .collect();
    for &(theta, centre) in &rings {
        for j in 0..=SEGMENTS {
            let phi = std::f64::consts::TAU * j as f64 / SEGMENTS as f64;
            let d = u * theta.cos() + (e1 * phi.cos() + e2 * phi.sin()) * theta.sin();
            m.push(centre + d * r, d);
        }
    }
    let row = SEGMENTS as u32 + 1;
    for i in 0..rings.len() as u32 - 1 {
        for j in 0..SEGMENTS as u32 {
            let (a, b) = (i * row + j, (i + 1) * row + j);
            // The poles' rows are single points: skip the triangles they flatten.
            if i != 0 {
                m.indices.extend([a, b, a + 1]);
            }
            if i + 2 != rings.len() as u32 {
                m.indices.extend([a + 1, b, b + 1]);
            }
        }
    }
    m
}

/// A box of half size `h` about the origin, four vertices per face (flat normals).
fn cuboid(h: DVec3) -> TriMesh {
    let mut m = TriMesh::default();
    for n in [DVec3::X, -DVec3::X, DVec3::Y, -DVec3::Y, DVec3::Z, -DVec3::Z] {
        let (t1, t2) = tangents(n);
        let base = m.positions.len() as u32;
        for (s1, s2) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            m.push((n + t1 * s1 + t2 * s2) * h, n);
        }
        m.indices.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use tela::ShapeKind;

    fn take(shape: Shape, kind: ShapeKind) -> ColliderTake {
        ColliderTake { prim: "c".into(), name: "c".into(), kind, shape, plane_square: Some((DVec3::ZERO, 3.0)) }
    }

    fn v(a: [f32; 3]) -> DVec3 {
        DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64)
    }

    /// Every face winds outward (its normal agrees with its vertices'), none is
    /// degenerate, and every vertex lies on the shape's surface.
    fn check(shape: Shape, kind: ShapeKind) {
        let m = collider_mesh(&take(shape, kind));
        assert_eq!(m.indices.len() % 3, 0);
        for t in m.indices.chunks(3) {
            let [a, b, c] = [0, 1, 2].map(|k| v(m.positions[t[k] as usize]));
            let face = (b - a).cross(c - a);
            assert!(face.length() > 1e-9, "{kind:?}: degenerate triangle {t:?}");
            let n: DVec3 = t.iter().map(|&i| v(m.normals[i as usize])).sum();
            assert!(face.dot(n) > 0.0, "{kind:?}: triangle {t:?} winds inward");
        }
        for p in &m.positions {
            let d = match shape {
                // The mesh is of the outer box, without rounding: on its faces the sdf of a sharp box is 0.
                Shape::Box { half, .. } => Shape::Box { half, rounding: 0.0 }.sdf(v(*p)),
                s => s.sdf(v(*p)),
            };
            assert!(d.abs() < 1e-6, "{kind:?}: vertex {p:?} is {d} m off the surface");
        }
    }

    #[test]
    fn collider_meshes_lie_on_their_shapes_and_wind_outward() {
        check(Shape::Sphere { radius: 0.3 }, ShapeKind::Sphere);
        let (a, b) = (DVec3::new(-0.5, 0.1, 0.2), DVec3::new(0.5, -0.1, -0.2));
        check(Shape::Capsule { a, b, radius: 0.05 }, ShapeKind::Capsule);
        check(Shape::Box { half: DVec3::new(0.5, 0.3, 0.2), rounding: 0.05 }, ShapeKind::Box);
        check(Shape::Plane { normal: DVec3::new(0.0, 0.6, 0.8) }, ShapeKind::Plane);
    }
}
