//! Per-frame figures (docs/physics.md §6), computed from positions in f64.
//!
//! - `max_point_depth_m`: deepest mass point inside the true radius `r`, 0 if none.
//! - `max_face_depth_m`: `r` minus the distance from the centre to the nearest
//!   point of each cloth triangle, max over triangles, 0 if none reaches inside.
//! - `max_face_depth_swept_m`: the deepest any triangle reached inside during
//!   the frame: each step's triangles (after its contact responses) against
//!   that step's collider pose, the frame's end included, so a face that
//!   passes through a thin collider and out again within a frame shows. The
//!   CPU backend computes it at every step, in f64 (docs/physics.md §9);
//!   a backend that does not compute it reports NaN. [`compute`] alone sees only
//!   the end of the frame and gives `max_face_depth_m`.
//! - `points_inside`: points with `|p - c| < r`.
//! - `kinetic_j`: `sum m |v|^2 / 2`.
//! - `potential_j`: gravitational `-sum m g . p` plus elastic `sum k (|p_i - p_j| - l)^2 / 2`.
//! - `max_strain`: max over springs of `(|p_i - p_j| - l) / l`.
//! - `finite`: every position and velocity is finite.

use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::colliders::ColliderAt;
use crate::fabric::Fabric;
use crate::shapes::Shape;

/// One collider's contact figures in one frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ContactFigures {
    /// Deepest mass point inside the true surface, m (0 if none).
    pub max_point_depth_m: f64,
    /// Deepest point of any cloth triangle inside the true surface, m (0 if none).
    pub max_face_depth_m: f64,
    /// Points inside the true surface.
    pub points_inside: u64,
    /// Deepest point of any cloth triangle inside the true surface at any
    /// step of the frame, m (0 if none; NaN where the backend does not compute it).
    #[serde(default = "not_computed")]
    pub max_face_depth_swept_m: f64,
}

fn not_computed() -> f64 {
    f64::NAN
}

impl ContactFigures {
    /// The worse of two, figure by figure (a NaN swept depth, not computed, stays NaN).
    pub fn worst(self, o: ContactFigures) -> ContactFigures {
        ContactFigures {
            max_point_depth_m: self.max_point_depth_m.max(o.max_point_depth_m),
            max_face_depth_m: self.max_face_depth_m.max(o.max_face_depth_m),
            points_inside: self.points_inside.max(o.points_inside),
            max_face_depth_swept_m: nan_max(self.max_face_depth_swept_m, o.max_face_depth_swept_m),
        }
    }
}

/// The larger of two, NaN if either is NaN (not computed).
fn nan_max(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// One frame's figures (see the module docs); the contact figures are the
/// worst over all colliders, and per collider in `colliders`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct FrameMetrics {
    /// Frames completed.
    pub frame: u64,
    /// Simulated time in s.
    pub time_s: f64,
    /// Deepest mass point inside any collider's true surface, m (0 if none).
    pub max_point_depth_m: f64,
    /// Deepest point of any cloth triangle inside any collider's true surface, m (0 if none).
    pub max_face_depth_m: f64,
    /// Points inside any collider (a point inside two counts twice).
    pub points_inside: u64,
    /// Kinetic energy in J.
    pub kinetic_j: f64,
    /// Gravitational plus elastic energy in J.
    pub potential_j: f64,
    /// Largest spring strain `(|x_ij| - l) / l`.
    pub max_strain: f64,
    /// Every position and velocity is finite.
    pub finite: bool,
    /// Deepest point of any cloth triangle inside any collider's true surface
    /// at any step of the frame, m (NaN where the backend does not compute it).
    #[serde(default = "not_computed")]
    pub max_face_depth_swept_m: f64,
    /// Per collider, in the scene's order.
    #[serde(default)]
    pub colliders: Vec<ContactFigures>,
}

impl FrameMetrics {
    /// The header of `metrics.csv`.
    pub const CSV_HEADER: &'static str =
        "frame,time_s,max_point_depth_m,max_face_depth_m,points_inside,kinetic_j,potential_j,max_strain,\
         max_face_depth_swept_m";

    /// One row of `metrics.csv`.
    pub fn csv_row(&self) -> String {
        format!(
            "{},{:.9},{:.6e},{:.6e},{},{:.9e},{:.9e},{:.6e},{:.6e}",
            self.frame,
            self.time_s,
            self.max_point_depth_m,
            self.max_face_depth_m,
            self.points_inside,
            self.kinetic_j,
            self.potential_j,
            self.max_strain,
            self.max_face_depth_swept_m
        )
    }

    /// Sets the per-collider figures and the worst over them.
    pub fn set_contacts(&mut self, per: Vec<ContactFigures>) {
        self.max_point_depth_m = per.iter().map(|c| c.max_point_depth_m).fold(0.0, f64::max);
        self.max_face_depth_m = per.iter().map(|c| c.max_face_depth_m).fold(0.0, f64::max);
        self.points_inside = per.iter().map(|c| c.points_inside).sum();
        self.max_face_depth_swept_m = per.iter().map(|c| c.max_face_depth_swept_m).fold(0.0, nan_max);
        self.colliders = per;
    }
}

/// Grids at least this large compute metrics in parallel.
const PARALLEL_POINTS: usize = 16_384;

/// The figures of `pos`, `vel` against `colliders`, in f64.
pub fn compute(
    fabric: &Fabric,
    gravity: [f64; 3],
    pos: &[[f64; 3]],
    vel: &[[f64; 3]],
    colliders: &[ColliderAt],
) -> FrameMetrics {
    let m = fabric.point_mass;
    let finite = pos.iter().chain(vel).all(|p| p.iter().all(|x| x.is_finite()));
    let kinetic_j = 0.5 * m * vel.iter().map(|v| dot(*v, *v)).sum::<f64>();
    let gravitational: f64 = -m * pos.iter().map(|p| dot(*p, gravity)).sum::<f64>();
    let (mut elastic, mut max_strain) = (0.0, f64::NEG_INFINITY);
    for (a, b, fi) in fabric.springs() {
        let f = &fabric.families[fi];
        let ext = norm(sub(pos[a], pos[b])) - f.rest_m;
        elastic += 0.5 * f.k * ext * ext;
        max_strain = max_strain.max(ext / f.rest_m);
    }
    let mut out =
        FrameMetrics { kinetic_j, potential_j: gravitational + elastic, max_strain, finite, ..Default::default() };
    out.set_contacts(colliders.iter().map(|c| contact_figures(fabric, pos, c)).collect());
    out
}

/// One collider's figures against the positions.
pub fn contact_figures(fabric: &Fabric, pos: &[[f64; 3]], c: &ColliderAt) -> ContactFigures {
    let (mut max_point_depth_m, mut points_inside) = (0.0, 0);
    let sphere = match c.shape {
        Shape::Sphere { radius } if c.pose.is_unrotated() => Some((c.pose.translation, radius)),
        _ => None,
    };
    // Spheres in world coordinates, as the paper's figures always were; other shapes in their own frame.
    let depth_of = |p: [f64; 3]| match sphere {
        Some((center, radius)) => radius - norm(sub(p, center)),
        None => -c.shape.sdf(c.pose.inverse_apply(DVec3::from_array(p))),
    };
    for p in pos {
        let depth = depth_of(*p);
        if depth > 0.0 {
            points_inside += 1;
            max_point_depth_m = f64::max(max_point_depth_m, depth);
        }
    }
    let local = |p: [f64; 3]| c.pose.inverse_apply(DVec3::from_array(p));
    let face_depth = |t: [usize; 3]| match sphere {
        Some((center, radius)) => {
            let q = closest_point_on_triangle(center, pos[t[0]], pos[t[1]], pos[t[2]]);
            radius - norm(sub(q, center))
        }
        None => {
            let (a, b, cc) = (local(pos[t[0]]), local(pos[t[1]]), local(pos[t[2]]));
            // Most triangles are provably outside from their vertices alone.
            if c.shape.triangle_lower_bound(a, b, cc) >= 0.0 {
                return f64::NEG_INFINITY;
            }
            c.shape.triangle_depth(a, b, cc)
        }
    };
    let tris: Vec<[usize; 3]>;
    let deepest = if fabric.points() >= PARALLEL_POINTS {
        tris = fabric.triangles().collect();
        tris.par_iter().map(|t| face_depth(*t)).reduce(|| f64::NEG_INFINITY, f64::max)
    } else {
        fabric.triangles().map(face_depth).fold(f64::NEG_INFINITY, f64::max)
    };
    // The end of the frame only: a backend that steps sets the swept depth (NaN: not computed).
    ContactFigures {
        max_point_depth_m,
        max_face_depth_m: deepest.max(0.0),
        points_inside,
        max_face_depth_swept_m: f64::NAN,
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// Nearest point of triangle `abc` to `p` (Ericson, Real-Time Collision Detection, 5.1.5).
pub fn closest_point_on_triangle(p: [f64; 3], a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> [f64; 3] {
    let v = DVec3::from_array;
    crate::shapes::closest_point_on_triangle(v(p), v(a), v(b), v(c)).to_array()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closest_point_regions() {
        let (a, b, c) = ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]);
        // Above the interior: straight down.
        let q = closest_point_on_triangle([0.2, 0.7, 0.3], a, b, c);
        assert!((q[0] - 0.2).abs() < 1e-12 && q[1] == 0.0 && (q[2] - 0.3).abs() < 1e-12, "{q:?}");
        // Beyond a vertex.
        assert_eq!(closest_point_on_triangle([-1.0, 0.5, -1.0], a, b, c), a);
        // Beyond the hypotenuse.
        let q = closest_point_on_triangle([1.0, 0.0, 1.0], a, b, c);
        assert!((q[0] - 0.5).abs() < 1e-12 && (q[2] - 0.5).abs() < 1e-12);
        // Beyond edge ab.
        assert_eq!(closest_point_on_triangle([0.5, 1.0, -2.0], a, b, c), [0.5, 0.0, 0.0]);
    }

    #[test]
    fn face_depth_sees_a_sphere_between_points() {
        // A flat 2 x 2 cloth whose single cell straddles a sphere poking up between its corners.
        let mut s = crate::Scene::load("paper-static").unwrap();
        s.cloth.nx = 2;
        s.cloth.ny = 2;
        s.cloth.origin_m = [-0.5, 0.0, -0.5];
        let f = Fabric::from_scene(&s);
        let pos = f.rest_positions.clone();
        let vel = vec![[0.0; 3]; 4];
        let sphere = ColliderAt {
            shape: Shape::Sphere { radius: 0.3 },
            pose: crate::colliders::Pose { translation: [0.0, -0.25, 0.0], ..Default::default() },
        };
        let m = compute(&f, [0.0, -9.8, 0.0], &pos, &vel, &[sphere]);
        assert_eq!(m.points_inside, 0);
        assert_eq!(m.max_point_depth_m, 0.0);
        assert!((m.max_face_depth_m - 0.05).abs() < 1e-12, "{}", m.max_face_depth_m);
        assert!(m.finite);
        assert!(m.max_strain.abs() < 1e-12);
    }
}
