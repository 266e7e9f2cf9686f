//! The cloth's immutable topology: grid, spring families, masses, pins.
//!
//! A regular grid's springs come in *families*: every spring of a family joins
//! point `(i, j)` to `(i + di, j + dj)` and has the same rest length and
//! constants. In the row-major index `p = j * nx + i` the partner is `p + offset`
//! with one constant offset, so a family is a set of contiguous runs that a
//! kernel can stream through (SIMD on the CPU, one invocation per point on the GPU).

use crate::scene::{Plane, Scene, SpringFamilyParams};

/// Spring type (docs/physics.md §1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SpringKind {
    /// Grid neighbours, rest length = spacing.
    Structural,
    /// Both diagonals of each cell.
    Shear,
    /// Neighbours two apart.
    Bend,
}

impl SpringKind {
    /// The name used in scene files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Structural => "structural",
            Self::Shear => "shear",
            Self::Bend => "bend",
        }
    }
}

/// All springs `(i, j) -> (i + di, j + dj)` of one direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Family {
    /// Which type of spring.
    pub kind: SpringKind,
    /// Grid step from the first point to the second along i.
    pub di: i32,
    /// Always >= 0.
    pub dj: u32,
    /// Rest length in m.
    pub rest_m: f64,
    /// Stiffness in N/m.
    pub k: f64,
    /// Axis damping in N s/m.
    pub c: f64,
}

impl Family {
    /// Index offset from a spring's first point to its second.
    pub fn offset(&self, nx: usize) -> isize {
        self.dj as isize * nx as isize + self.di as isize
    }
    /// The i range of first points that have a partner inside the grid.
    pub fn i_range(&self, nx: usize) -> std::ops::Range<usize> {
        let lo = (-self.di).max(0) as usize;
        let hi = (nx as i64 - self.di.max(0) as i64).max(0) as usize;
        lo..hi.max(lo)
    }
    /// The j range of first points that have a partner inside the grid.
    pub fn j_range(&self, ny: usize) -> std::ops::Range<usize> {
        0..ny.saturating_sub(self.dj as usize)
    }
    /// Springs of this family on an `nx x ny` grid.
    pub fn count(&self, nx: usize, ny: usize) -> usize {
        self.i_range(nx).len() * self.j_range(ny).len()
    }
}

/// Topology, rest state and masses of one cloth.
#[derive(Debug, Clone)]
pub struct Fabric {
    /// Points along the first axis.
    pub nx: usize,
    /// Points along the second axis.
    pub ny: usize,
    /// Grid spacing along i and j in m.
    pub dx: f64,
    /// Grid spacing along the second axis in m.
    pub dy: f64,
    /// The spring families, each a direction of one type.
    pub families: Vec<Family>,
    /// Mass of every point in kg (pinned points too: it matters for energy only).
    pub point_mass: f64,
    /// 0 for pinned points, `1 / point_mass` otherwise.
    pub inv_mass: Vec<f64>,
    /// Indices of the pinned points.
    pub pins: Vec<usize>,
    /// Starting positions in m.
    pub rest_positions: Vec<[f64; 3]>,
}

impl Fabric {
    /// The fabric of a (validated) scene.
    pub fn from_scene(scene: &Scene) -> Self {
        let (nx, ny) = (scene.nx(), scene.ny());
        let c = &scene.cloth;
        let spacing = |extent: f64, n: usize| if n > 1 { extent / (n - 1) as f64 } else { 0.0 };
        let (dx, dy) = (spacing(c.width_m, nx), spacing(c.height_m, ny));
        let scale = c.rest_length_scale;
        let (lx, ly, diag) = (dx * scale, dy * scale, dx.hypot(dy) * scale);
        let s = &scene.springs;
        let mut families = Vec::new();
        let mut add = |kind, p: &SpringFamilyParams, dirs: &[(i32, u32, f64)]| {
            if p.enabled {
                for &(di, dj, rest_m) in dirs {
                    families.push(Family { kind, di, dj, rest_m, k: p.k_n_per_m, c: p.c_ns_per_m });
                }
            }
        };
        add(SpringKind::Structural, &s.structural, &[(1, 0, lx), (0, 1, ly)]);
        add(SpringKind::Shear, &s.shear, &[(1, 1, diag), (-1, 1, diag)]);
        add(SpringKind::Bend, &s.bend, &[(2, 0, 2.0 * lx), (0, 2, 2.0 * ly)]);
        // A 1-wide grid has no families along its missing axis.
        families.retain(|f| f.count(nx, ny) > 0);

        let n = nx * ny;
        let point_mass = c.mass_kg / n as f64;
        let pins: Vec<usize> = scene.resolved_pins().iter().map(|&(i, j)| j * nx + i).collect();
        let mut inv_mass = vec![1.0 / point_mass; n];
        for &p in &pins {
            inv_mass[p] = 0.0;
        }
        let o = c.origin_m;
        let rest_positions = (0..n)
            .map(|p| {
                let (i, j) = ((p % nx) as f64, (p / nx) as f64);
                match c.plane {
                    Plane::Xz => [o[0] + i * dx, o[1], o[2] + j * dy],
                    Plane::Xy => [o[0] + i * dx, o[1] - j * dy, o[2]],
                }
            })
            .collect();
        Self { nx, ny, dx, dy, families, point_mass, inv_mass, pins, rest_positions }
    }

    /// Mass points.
    pub fn points(&self) -> usize {
        self.nx * self.ny
    }

    /// Springs of one type.
    pub fn spring_count(&self, kind: SpringKind) -> usize {
        self.families.iter().filter(|f| f.kind == kind).map(|f| f.count(self.nx, self.ny)).sum()
    }

    /// Springs of every type.
    pub fn total_springs(&self) -> usize {
        self.families.iter().map(|f| f.count(self.nx, self.ny)).sum()
    }

    /// Length used for the radius offset: the longer grid spacing, so that no
    /// cell's centre dips inside the true radius.
    pub fn structural_rest_m(&self) -> f64 {
        self.dx.max(self.dy)
    }

    /// Every spring as `(first point, second point, family index)`, for set-up and metrics.
    pub fn springs(&self) -> impl Iterator<Item = (usize, usize, usize)> + '_ {
        self.families.iter().enumerate().flat_map(move |(fi, f)| {
            let off = f.offset(self.nx);
            f.j_range(self.ny).flat_map(move |j| {
                f.i_range(self.nx).map(move |i| {
                    let a = j * self.nx + i;
                    (a, (a as isize + off) as usize, fi)
                })
            })
        })
    }

    /// The two triangles of each cell, as used for meshes and face depth.
    pub fn triangles(&self) -> impl Iterator<Item = [usize; 3]> + '_ {
        let nx = self.nx;
        (0..self.ny - 1).flat_map(move |j| {
            (0..nx - 1).flat_map(move |i| {
                let a = j * nx + i;
                let (b, c, d) = (a + 1, a + nx + 1, a + nx);
                [[a, c, b], [a, d, c]]
            })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_preset_has_3906_springs() {
        let f = Fabric::from_scene(&Scene::load("paper-static").unwrap());
        assert_eq!(f.spring_count(SpringKind::Structural), 1984);
        assert_eq!(f.spring_count(SpringKind::Shear), 1922);
        assert_eq!(f.spring_count(SpringKind::Bend), 0);
        assert_eq!(f.total_springs(), 3906);
        assert_eq!(f.springs().count(), 3906);
        assert_eq!(f.pins, vec![0, 31]);
    }

    #[test]
    fn non_square_counts_and_partners() {
        let mut s = Scene::load("paper-static").unwrap();
        s.cloth.nx = 7;
        s.cloth.ny = 4;
        s.springs.bend.enabled = true;
        let f = Fabric::from_scene(&s);
        assert_eq!(f.spring_count(SpringKind::Structural), 6 * 4 + 7 * 3);
        assert_eq!(f.spring_count(SpringKind::Shear), 2 * 6 * 3);
        assert_eq!(f.spring_count(SpringKind::Bend), 5 * 4 + 7 * 2);
        for (a, b, fi) in f.springs() {
            let fam = f.families[fi];
            let (ia, ja) = ((a % 7) as i32, (a / 7) as u32);
            let (ib, jb) = ((b % 7) as i32, (b / 7) as u32);
            assert_eq!((ib - ia, jb - ja), (fam.di, fam.dj));
            let pa = f.rest_positions[a];
            let pb = f.rest_positions[b];
            let len = ((pa[0] - pb[0]).powi(2) + (pa[1] - pb[1]).powi(2) + (pa[2] - pb[2]).powi(2)).sqrt();
            assert!((len - fam.rest_m).abs() < 1e-12);
        }
        assert_eq!(f.triangles().count(), 2 * 6 * 3);
    }
}
