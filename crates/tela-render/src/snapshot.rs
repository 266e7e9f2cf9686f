//! What a picture shows: the cloth's grid and positions, and the colliders.

use glam::Vec3;
use tela::{Collider, Fabric, Simulation};

use crate::camera::Bounds;
use crate::error::RenderError;
use crate::shapes::{floor_plane, ColliderShape};

/// The cloth's topology as drawn: an `nx x ny` grid of points, row-major
/// (`p = j * nx + i`), and its triangles as indices into it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ClothMesh {
    /// Points along the grid's i axis.
    pub nx: usize,
    /// Points along the grid's j axis.
    pub ny: usize,
    /// Counter-clockwise seen from the front (the cloth's +y side when it starts flat in xz).
    pub triangles: Vec<[u32; 3]>,
}

impl ClothMesh {
    /// The mesh of a fabric: two triangles per grid cell, as `Fabric::triangles` gives them.
    pub fn from_fabric(fabric: &Fabric) -> Self {
        Self::grid(fabric.nx, fabric.ny)
    }

    /// The mesh of an `nx x ny` grid, triangulated like [`Fabric::triangles`]:
    /// cell corners a = (i, j), b = (i + 1, j), c = (i + 1, j + 1), d = (i, j + 1)
    /// give the triangles [a, c, b] and [a, d, c].
    pub fn grid(nx: usize, ny: usize) -> Self {
        let mut triangles = Vec::with_capacity(2 * nx.saturating_sub(1) * ny.saturating_sub(1));
        for j in 0..ny.saturating_sub(1) {
            for i in 0..nx.saturating_sub(1) {
                let a = (j * nx + i) as u32;
                let (b, c, d) = (a + 1, a + nx as u32 + 1, a + nx as u32);
                triangles.push([a, c, b]);
                triangles.push([a, d, c]);
            }
        }
        Self { nx, ny, triangles }
    }

    /// Points in the grid, `nx * ny`.
    pub fn points(&self) -> usize {
        self.nx * self.ny
    }

    /// Checks the grid size and that every index is inside it.
    pub fn validate(&self) -> Result<(), RenderError> {
        if self.nx < 2 || self.ny < 2 {
            return Err(RenderError::BadInput(format!(
                "the cloth grid is {} x {}; it needs at least 2 x 2 points",
                self.nx, self.ny
            )));
        }
        let n = self.points() as u32;
        if let Some(t) = self.triangles.iter().find(|t| t.iter().any(|&i| i >= n)) {
            return Err(RenderError::BadInput(format!("triangle {t:?} indexes past the {n} points of the grid")));
        }
        Ok(())
    }
}

/// One moment of a scene, owned on the CPU: everything [`crate::Renderer::render`] draws.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// The cloth's grid.
    pub mesh: ClothMesh,
    /// Point positions in m, `mesh.nx * mesh.ny` of them, row-major.
    pub positions: Vec<[f32; 3]>,
    /// Every collider where it stands, in scene order.
    pub colliders: Vec<ColliderShape>,
}

impl Snapshot {
    /// The simulation's current state (reads its positions back once).
    pub fn from_simulation(sim: &mut Simulation) -> Result<Self, RenderError> {
        let positions = sim.positions()?;
        Ok(Self::from_fabric(sim.fabric(), &positions, sim.colliders()))
    }

    /// A snapshot of `fabric` at `positions` (f64, as backends report them), with `colliders` where they stand.
    pub fn from_fabric(fabric: &Fabric, positions: &[[f64; 3]], colliders: &[Collider]) -> Self {
        Self {
            mesh: ClothMesh::from_fabric(fabric),
            positions: positions.iter().map(|p| p.map(|x| x as f32)).collect(),
            colliders: ColliderShape::all(colliders),
        }
    }

    /// The box around the cloth and the colliders (planes, unbounded, left out).
    pub fn bounds(&self) -> Bounds {
        let mut b = Bounds::of_points(&self.positions);
        for c in &self.colliders {
            c.include_in(&mut b);
        }
        b
    }
}

/// The ground height for a scene without a plane collider: at y = 0, or just
/// under the lowest point of `bounds` where something reaches below 0.
pub(crate) fn ground_height(bounds: &Bounds) -> f32 {
    if bounds.is_empty() {
        0.0
    } else {
        bounds.min.y.min(0.0)
    }
}

/// The box a whole run of a scene is framed by, so that every frame (and every
/// response method) of a run is seen by the same camera: the cloth at rest, the
/// colliders at their start, and the floor under them: the first plane
/// collider where there is one (the point of it under the box's centre), else
/// the ground (y = 0, or lower if anything reaches below it).
pub fn scene_bounds(fabric: &Fabric, colliders: &[Collider]) -> Bounds {
    let rest = Snapshot::from_fabric(fabric, &fabric.rest_positions, colliders);
    let mut b = rest.bounds();
    let c = b.center();
    match floor_plane(&rest.colliders) {
        Some((point, normal)) => b.include(c - normal * normal.dot(c - point)),
        None => b.include(Vec3::new(c.x, ground_height(&b), c.z)),
    }
    b
}
