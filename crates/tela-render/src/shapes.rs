//! The colliders as drawn: each collider's true surface where it stands, in
//! world coordinates (the cloth rests a radius offset outside it).

use glam::{Mat3, Quat, Vec3};
use tela::{Collider, Pose, Shape};

use crate::camera::Bounds;

/// One collider as a picture shows it, in m, world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ColliderShape {
    /// A ball.
    Sphere {
        /// Centre.
        center: [f32; 3],
        /// True radius `r`.
        radius: f32,
    },
    /// The segment `a..b` swept by `radius`.
    Capsule {
        /// One end of the segment.
        a: [f32; 3],
        /// The other end.
        b: [f32; 3],
        /// True radius.
        radius: f32,
    },
    /// The half-space behind the plane through `point` facing `normal`: drawn
    /// as a finite checkered floor around the scene (see [`crate::Renderer::set_stage`]).
    Plane {
        /// A point of the plane: the collider's reference point (the floor's tiles move with it).
        point: [f32; 3],
        /// Unit normal, pointing out of the solid side.
        normal: [f32; 3],
    },
    /// A box of outer half size `half` about `center`, turned by `rotation`,
    /// its edges and corners rounded by `rounding`.
    Box {
        /// Centre.
        center: [f32; 3],
        /// Unit quaternion `[x, y, z, w]`: world = rotation * local + center.
        rotation: [f32; 4],
        /// Outer half size along the box's own axes.
        half: [f32; 3],
        /// Radius of the rounded edges (0 = sharp).
        rounding: f32,
    },
}

impl ColliderShape {
    /// `collider` where it stands now (its pose at the start of the coming frame).
    pub fn from_collider(collider: &Collider) -> ColliderShape {
        Self::from_shape(&collider.shape, &collider.pose())
    }

    /// Every one of `colliders`, in scene order.
    pub fn all(colliders: &[Collider]) -> Vec<ColliderShape> {
        colliders.iter().map(Self::from_collider).collect()
    }

    /// `shape` (in its own frame) placed by `pose`.
    pub fn from_shape(shape: &Shape, pose: &Pose) -> ColliderShape {
        let f = |v: glam::DVec3| v.as_vec3().to_array();
        match *shape {
            Shape::Sphere { radius } => ColliderShape::Sphere { center: f(pose.t()), radius: radius as f32 },
            Shape::Capsule { a, b, radius } => {
                ColliderShape::Capsule { a: f(pose.apply(a)), b: f(pose.apply(b)), radius: radius as f32 }
            }
            Shape::Plane { normal } => ColliderShape::Plane {
                point: f(pose.t()),
                normal: f(pose.rotate(normal).try_normalize().unwrap_or(glam::DVec3::Y)),
            },
            Shape::Box { half, rounding } => ColliderShape::Box {
                center: f(pose.t()),
                rotation: pose.q().normalize().as_quat().to_array(),
                half: f(half),
                rounding: rounding as f32,
            },
        }
    }

    /// `"sphere"`, `"capsule"`, `"plane"` or `"box"`, as scene files name the shapes.
    pub fn kind(&self) -> &'static str {
        match self {
            ColliderShape::Sphere { .. } => "sphere",
            ColliderShape::Capsule { .. } => "capsule",
            ColliderShape::Plane { .. } => "plane",
            ColliderShape::Box { .. } => "box",
        }
    }

    /// Grows `bounds` to hold the shape; a plane, unbounded, adds nothing.
    pub fn include_in(&self, bounds: &mut Bounds) {
        match *self {
            ColliderShape::Sphere { center, radius } => bounds.include_sphere(Vec3::from(center), radius),
            ColliderShape::Capsule { a, b, radius } => {
                bounds.include_sphere(Vec3::from(a), radius);
                bounds.include_sphere(Vec3::from(b), radius);
            }
            ColliderShape::Plane { .. } => {}
            ColliderShape::Box { center, rotation, half, .. } => {
                let m = Mat3::from_quat(Quat::from_array(rotation));
                let reach = m.x_axis.abs() * half[0] + m.y_axis.abs() * half[1] + m.z_axis.abs() * half[2];
                bounds.include(Vec3::from(center) - reach);
                bounds.include(Vec3::from(center) + reach);
            }
        }
    }
}

/// The plane collider that is the floor, as (point, unit normal): the one
/// facing up the most (the first of those that face up alike), so that a
/// wall or a ceiling listed first does not take the cloth's contact shadow.
pub(crate) fn floor_plane(colliders: &[ColliderShape]) -> Option<(Vec3, Vec3)> {
    floor_index(colliders).map(|k| match colliders[k] {
        ColliderShape::Plane { point, normal } => (Vec3::from(point), Vec3::from(normal)),
        _ => unreachable!("floor_index finds planes"),
    })
}

/// Which of `colliders` is the floor (see [`floor_plane`]).
pub(crate) fn floor_index(colliders: &[ColliderShape]) -> Option<usize> {
    let mut best: Option<(usize, f32)> = None;
    for (k, c) in colliders.iter().enumerate() {
        if let ColliderShape::Plane { normal, .. } = c {
            if best.is_none_or(|(_, up)| normal[1] > up) {
                best = Some((k, normal[1]));
            }
        }
    }
    best.map(|(k, _)| k)
}

/// The box around the solid (non-plane) colliders.
pub(crate) fn solid_bounds(colliders: &[ColliderShape]) -> Bounds {
    let mut b = Bounds::EMPTY;
    for c in colliders {
        c.include_in(&mut b);
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DQuat, DVec3};

    #[test]
    fn shapes_are_placed_by_their_pose() {
        let pose = Pose::new(DVec3::new(1.0, 2.0, 3.0), DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2));
        let cap = Shape::Capsule { a: DVec3::new(-0.5, 0.0, 0.0), b: DVec3::new(0.5, 0.0, 0.0), radius: 0.1 };
        let ColliderShape::Capsule { a, b, radius } = ColliderShape::from_shape(&cap, &pose) else { panic!() };
        // Local x turned onto world y.
        assert!(Vec3::from(a).distance(Vec3::new(1.0, 1.5, 3.0)) < 1e-6, "{a:?}");
        assert!(Vec3::from(b).distance(Vec3::new(1.0, 2.5, 3.0)) < 1e-6, "{b:?}");
        assert_eq!(radius, 0.1);
        let plane = ColliderShape::from_shape(&Shape::Plane { normal: DVec3::Y }, &pose);
        let ColliderShape::Plane { normal, .. } = plane else { panic!() };
        assert!(Vec3::from(normal).distance(Vec3::NEG_X) < 1e-6, "{normal:?}");
    }

    #[test]
    fn a_turned_box_is_bounded_by_its_turned_corners() {
        let pose = Pose::new(DVec3::ZERO, DQuat::from_rotation_y(std::f64::consts::FRAC_PI_4));
        let shape = ColliderShape::from_shape(&Shape::Box { half: DVec3::new(1.0, 0.5, 1.0), rounding: 0.1 }, &pose);
        let mut b = Bounds::EMPTY;
        shape.include_in(&mut b);
        let s = std::f32::consts::SQRT_2;
        assert!((b.max - Vec3::new(s, 0.5, s)).abs().max_element() < 1e-5, "{b:?}");
        assert!((b.min + Vec3::new(s, 0.5, s)).abs().max_element() < 1e-5, "{b:?}");
    }
}
