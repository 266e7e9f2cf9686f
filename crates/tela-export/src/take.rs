//! What an export holds besides the per-frame data: the cloth's topology, the
//! frame rate and the colliders' shapes, read once from a [`Simulation`].

use tela::{DVec3, Fabric, Shape, ShapeKind, Simulation};

/// A plane is drawn as a square this many times the cloth's larger side.
const PLANE_SIDE_PER_CLOTH_SIDE: f64 = 8.0;

/// One collider as exported.
#[derive(Debug, Clone)]
pub(crate) struct ColliderTake {
    /// A name valid as a USD prim name and unique in the export.
    pub prim: String,
    /// The scene's name for it.
    pub name: String,
    pub kind: ShapeKind,
    pub shape: Shape,
    /// For a plane: the drawn square's centre in the collider's frame (the
    /// cloth's starting centre projected onto the plane) and its side in m.
    pub plane_square: Option<(DVec3, f64)>,
}

/// The constant part of an export.
#[derive(Debug, Clone)]
pub(crate) struct Take {
    pub scene: String,
    pub fabric: Fabric,
    pub triangles: Vec<[u32; 3]>,
    /// Simulated time per frame in s (substeps x dt).
    pub frame_s: f64,
    pub colliders: Vec<ColliderTake>,
}

impl Take {
    pub(crate) fn of(sim: &Simulation) -> Take {
        let fabric = sim.fabric().clone();
        let triangles = fabric.triangles().map(|t| t.map(|i| i as u32)).collect();
        let scene = sim.scene();
        let frame_s = scene.substeps() as f64 * scene.solver.dt_s;
        let n = fabric.rest_positions.len().max(1) as f64;
        let centre = fabric.rest_positions.iter().fold(DVec3::ZERO, |s, p| s + DVec3::from_array(*p)) / n;
        let side = PLANE_SIDE_PER_CLOTH_SIDE * scene.cloth.width_m.max(scene.cloth.height_m).max(0.1);
        let mut used = std::collections::HashSet::new();
        let colliders = sim
            .colliders()
            .iter()
            .map(|c| {
                let plane_square = match c.shape {
                    Shape::Plane { normal } => {
                        let local = c.pose().inverse_apply(centre);
                        Some((local - normal * normal.dot(local), side))
                    }
                    _ => None,
                };
                ColliderTake {
                    prim: unique(prim_name(&c.name), &mut used),
                    name: c.name.clone(),
                    kind: c.kind,
                    shape: c.shape,
                    plane_square,
                }
            })
            .collect();
        Take { scene: scene.name.clone(), fabric, triangles, frame_s, colliders }
    }

    /// Frames per simulated second.
    pub(crate) fn fps(&self) -> f64 {
        1.0 / self.frame_s
    }

    pub(crate) fn points(&self) -> usize {
        self.fabric.points()
    }
}

/// `name` as an identifier (letters, digits, `_`; not starting with a digit).
fn prim_name(name: &str) -> String {
    let mut s: String = name.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '_' }).collect();
    let s_trim = s.trim_end_matches('_').to_string();
    if !s_trim.is_empty() {
        s = s_trim;
    }
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert(0, '_');
    }
    s
}

fn unique(name: String, used: &mut std::collections::HashSet<String>) -> String {
    let mut candidate = name.clone();
    let mut k = 1;
    while !used.insert(candidate.clone()) {
        candidate = format!("{name}_{k}");
        k += 1;
    }
    candidate
}

/// Two unit vectors that make `(t1, t2, n)` a right-handed orthonormal basis.
pub(crate) fn tangents(n: DVec3) -> (DVec3, DVec3) {
    let t1 = n.any_orthonormal_vector();
    (t1, n.cross(t1))
}

/// A plane's square in its collider's frame: 4 corners, counter-clockwise seen
/// from the outside (the normal's side).
pub(crate) fn plane_corners(normal: DVec3, centre: DVec3, side: f64) -> [DVec3; 4] {
    let (t1, t2) = tangents(normal);
    let h = side / 2.0;
    [centre + (-t1 - t2) * h, centre + (t1 - t2) * h, centre + (t1 + t2) * h, centre + (-t1 + t2) * h]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prim_names_are_identifiers_and_unique() {
        let mut used = std::collections::HashSet::new();
        assert_eq!(unique(prim_name("collider[0]"), &mut used), "collider_0");
        assert_eq!(unique(prim_name("collider(0)"), &mut used), "collider_0_1");
        assert_eq!(unique(prim_name("3 balls"), &mut used), "_3_balls");
        assert_eq!(unique(prim_name(""), &mut used), "_");
    }

    #[test]
    fn plane_square_winds_about_the_normal() {
        for n in [DVec3::Y, DVec3::new(0.3, 0.8, -0.5).normalize(), -DVec3::Z] {
            let c = plane_corners(n, DVec3::new(1.0, 2.0, 3.0), 2.0);
            let area = (c[1] - c[0]).cross(c[2] - c[0]);
            assert!(area.dot(n) > 0.0, "corners wind clockwise about {n}");
            for p in c {
                assert!((p - DVec3::new(1.0, 2.0, 3.0)).dot(n).abs() < 1e-12, "corner off the plane");
            }
        }
    }
}
