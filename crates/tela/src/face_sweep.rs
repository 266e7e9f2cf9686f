//! The per-vertex sweep of a face pass step (`crate::faces`): the world box
//! of each culling tile's positions, grown so that it holds where they
//! started the step too, and the motion bounds of the clearance certificates.
//!
//! Positions are kept as three coordinate arrays ([`Coords`]), so that the
//! loops over every vertex run as wide as the SIMD level allows: first per
//! vertex (how far it moved), then per tile row down the columns (min and
//! max of a column's vertices in the row), then per tile across its columns.
//! Min and max are exact, so the boxes do not depend on the order.

use glam::DVec3;

/// Positions as three coordinate arrays (x, y and z).
#[derive(Debug, Clone, Default)]
pub struct Coords {
    /// The x, y and z of every point.
    pub c: [Vec<f64>; 3],
}

impl Coords {
    /// `n` points at the origin.
    pub fn zeros(n: usize) -> Self {
        Self { c: std::array::from_fn(|_| vec![0.0; n]) }
    }

    /// How many points.
    pub fn len(&self) -> usize {
        self.c[0].len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Point `i`.
    #[inline]
    pub fn get(&self, i: usize) -> DVec3 {
        DVec3::new(self.c[0][i], self.c[1][i], self.c[2][i])
    }

    /// Sets point `i`.
    #[inline]
    pub fn set(&mut self, i: usize, p: DVec3) {
        (self.c[0][i], self.c[1][i], self.c[2][i]) = (p.x, p.y, p.z);
    }

    /// Takes `o`'s points (as many).
    pub fn copy_from(&mut self, o: &Coords) {
        self.c.iter_mut().zip(&o.c).for_each(|(a, b)| a.copy_from_slice(b));
    }

    /// The points, one by one.
    pub fn to_vec(&self) -> Vec<DVec3> {
        (0..self.len()).map(|i| self.get(i)).collect()
    }
}

impl From<&[DVec3]> for Coords {
    fn from(p: &[DVec3]) -> Self {
        Self { c: std::array::from_fn(|d| p.iter().map(|v| v[d]).collect()) }
    }
}

/// What a step's sweep works out per vertex besides the boxes: nothing, the
/// spread alone (a bound, [`reach`], on how far a vertex moved from `x0`), or
/// with certificates in a chain of steps also the motion bound
/// (`reach(x0 - after) + spread`, into `motion`), taking `x` as the new `after`.
pub enum Sweep<'a> {
    Still,
    Spread { x0: &'a Coords },
    Chain { x0: &'a Coords, after: &'a mut Coords, motion: &'a mut [f64] },
}

/// The grid and its tiles: vertices per row, rows, cells per tile side, tile columns.
#[derive(Debug, Clone, Copy)]
pub struct Grid {
    pub nx: usize,
    pub rows: usize,
    pub tile: usize,
    pub cols: usize,
}

/// Scratch of the sweep: per vertex its spread, per vertex column of a tile
/// row the extremes of its coordinates, largest spread and motion bound.
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    spread: Vec<f64>,
    lo: [Vec<f64>; 3],
    hi: [Vec<f64>; 3],
    g: Vec<f64>,
    most: Vec<f64>,
}

/// `if a < b { a } else { b }` and the like: one instruction a lane, where
/// `f64::min` also has to pick the non-NaN operand; nothing reads the NaNs
/// of a blown-up cloth's boxes.
#[inline(always)]
fn lt_min(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
    }
}
#[inline(always)]
fn gt_max(a: f64, b: f64) -> f64 {
    if a > b {
        a
    } else {
        b
    }
}

/// Columns of a tile row that [`fold_rows`] keeps in registers at once.
const FOLD_COLUMNS: usize = 8;

/// `out[k] = f(...f(f(row_0[k], row_1[k]), row_2[k])..., row_last[k])` over
/// the vertex rows `rows` of `src`, `nx` to a row: a chunk of
/// columns at a time, folded in registers and stored once. Folding into `out`
/// row by row (`*o = f(*o, r)`) lets the compiler make the select a masked
/// store, which AMD's cores run many times slower than a store.
#[inline(always)]
fn fold_rows(
    out: &mut [f64],
    src: &[f64],
    nx: usize,
    rows: std::ops::RangeInclusive<usize>,
    f: impl Fn(f64, f64) -> f64,
) {
    let (first, last) = (*rows.start(), *rows.end());
    let block = &src[first * nx..(last + 1) * nx];
    let chunks = nx / FOLD_COLUMNS * FOLD_COLUMNS;
    for (j, o) in (0..chunks).step_by(FOLD_COLUMNS).zip(out.chunks_exact_mut(FOLD_COLUMNS)) {
        let columns = |row: &[f64]| -> [f64; FOLD_COLUMNS] {
            let c: &[f64; FOLD_COLUMNS] = row[j..j + FOLD_COLUMNS].try_into().expect("FOLD_COLUMNS wide");
            *c
        };
        let mut acc = columns(block);
        for row in block.chunks_exact(nx).skip(1) {
            for (a, v) in acc.iter_mut().zip(columns(row)) {
                *a = f(*a, v);
            }
        }
        o.copy_from_slice(&acc);
    }
    for (j, o) in (chunks..nx).zip(&mut out[chunks..nx]) {
        *o = (first + 1..=last).fold(src[first * nx + j], |a, r| f(a, src[r * nx + j]));
    }
}

/// A bound on the length of a vector from the absolute values of its
/// components: half their sum plus half the largest. It is at least the
/// length (for `a >= b, c`: `a (b + c) >= b^2 + c^2`) and at most 1.225 of
/// it, where the 1-norm reaches sqrt 3 of it; it needs no square root, and a
/// rotation does not change the length it bounds. A NaN stays NaN (the sum).
#[inline(always)]
pub fn reach(a: f64, b: f64, c: f64) -> f64 {
    (a + b + c + gt_max(gt_max(a, b), c)) * 0.5
}

/// [`reach`] of a vector.
#[inline(always)]
pub fn reach_of(v: DVec3) -> f64 {
    let a = v.abs();
    reach(a.x, a.y, a.z)
}

/// `out[i] = reach(x_i - y_i)`.
#[inline(always)]
fn reach_apart(x: &Coords, y: &Coords, out: &mut [f64]) {
    let ([px, py, pz], [qx, qy, qz]) = (&x.c, &y.c);
    for (((((o, &a), &b), &c), &d), (&e, &f)) in out.iter_mut().zip(px).zip(py).zip(pz).zip(qx).zip(qy.iter().zip(qz)) {
        *o = reach((a - d).abs(), (b - e).abs(), (c - f).abs());
    }
}

/// The tile boxes of `x` (and, with [`Sweep`] other than `Still`, of where
/// its vertices started) into `boxes`, and each tile's largest motion bound
/// into `motion` (infinite without a chain). Tile `(tr, c)` holds vertex rows
/// `tile tr..=tile (tr + 1)` and columns `tile c..=tile (c + 1)` (the last
/// ones end at the cloth's edge).
#[inline(always)]
fn sweep(x: &Coords, g: Grid, boxes: &mut [(DVec3, DVec3)], motion: &mut [f64], sw: Sweep, s: &mut Scratch) {
    let n = x.len();
    s.spread.resize(n, 0.0);
    // Per vertex.
    let vertex_motion: Option<&[f64]> = match sw {
        Sweep::Still => {
            s.spread.fill(0.0);
            None
        }
        Sweep::Spread { x0 } => {
            reach_apart(x, x0, &mut s.spread);
            None
        }
        Sweep::Chain { x0, after, motion: m } => {
            reach_apart(x, x0, &mut s.spread);
            let [qx, qy, qz] = &x0.c;
            let [ax, ay, az] = &after.c;
            for (((((m, &sp), &d), &e), &f), ((&a, &b), &c)) in
                m.iter_mut().zip(&s.spread).zip(qx).zip(qy).zip(qz).zip(ax.iter().zip(ay).zip(az))
            {
                *m = reach((d - a).abs(), (e - b).abs(), (f - c).abs()) + sp;
            }
            after.copy_from(x);
            Some(&m[..])
        }
    };
    if g.cols == 0 {
        return;
    }
    let nx = g.nx;
    for v in s.lo.iter_mut().chain(s.hi.iter_mut()) {
        v.resize(nx, 0.0);
    }
    s.g.resize(nx, 0.0);
    s.most.resize(nx, 0.0);
    let tile_rows = boxes.chunks_mut(g.cols).zip(motion.chunks_mut(g.cols));
    for (tr, (boxes, motion)) in tile_rows.enumerate() {
        // Down the columns, over the tile row's vertex rows (at least two:
        // a tile holds a cell).
        let first = tr * g.tile;
        let last = ((tr + 1) * g.tile).min(g.rows - 1);
        for d in 0..3 {
            fold_rows(&mut s.lo[d], &x.c[d], nx, first..=last, lt_min);
            fold_rows(&mut s.hi[d], &x.c[d], nx, first..=last, gt_max);
        }
        fold_rows(&mut s.g, &s.spread, nx, first..=last, gt_max);
        match vertex_motion {
            Some(m) => fold_rows(&mut s.most, m, nx, first..=last, gt_max),
            None => s.most.fill(f64::INFINITY),
        }
        // Across the tile's columns.
        for (c, (b, m)) in boxes.iter_mut().zip(motion).enumerate() {
            let (a, e) = (c * g.tile, ((c + 1) * g.tile).min(nx - 1));
            let at = |v: &[f64; 3]| DVec3::from_array(*v);
            let (mut lo, mut hi) = ([s.lo[0][a], s.lo[1][a], s.lo[2][a]], [s.hi[0][a], s.hi[1][a], s.hi[2][a]]);
            let (mut grow, mut most) = (s.g[a], s.most[a]);
            for j in a + 1..=e {
                for d in 0..3 {
                    lo[d] = lt_min(lo[d], s.lo[d][j]);
                    hi[d] = gt_max(hi[d], s.hi[d][j]);
                }
                grow = gt_max(grow, s.g[j]);
                most = gt_max(most, s.most[j]);
            }
            let (lo, hi) = (at(&lo), at(&hi));
            // Padded by the rounding of the spread (relative, a few ulps) and
            // of the subtraction (of the coordinates' size), so that the box
            // holds the true start positions, not only rounded ones.
            let pad = DVec3::splat(grow * (1.0 + 8.0 * f64::EPSILON)) + lo.abs().max(hi.abs()) * (4.0 * f64::EPSILON);
            *b = (lo - pad, hi + pad);
            *m = most;
        }
    }
}

crate::cpu::dispatch! {
    /// [`sweep`] compiled for a SIMD level (its loops over vertices run as
    /// wide as the level allows): the same operations in the same order, so
    /// the same bits at every level.
    pub fn sweep_at(
        x: &Coords,
        g: Grid,
        boxes: &mut [(DVec3, DVec3)],
        motion: &mut [f64],
        sw: Sweep,
        s: &mut Scratch
    ) => sweep
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cpu::SimdLevel;

    /// Scattered positions of an `nx x ny` grid.
    fn grid(nx: usize, ny: usize, k: f64) -> Coords {
        let p: Vec<DVec3> = (0..nx * ny)
            .map(|i| {
                let t = (i as f64 * 0.37 + k).sin();
                DVec3::new((i % nx) as f64 * 0.1 + t * 0.02, (t * 2.3).cos() * 0.05, (i / nx) as f64 * 0.1 - t * 0.01)
            })
            .collect();
        Coords::from(&p[..])
    }

    #[test]
    fn reach_bounds_the_length_from_above_within_sqrt_three_halves() {
        let mut worst: f64 = 1.0;
        for i in 0..20_000 {
            let t = i as f64;
            let v = DVec3::new((t * 0.61).sin(), (t * 1.37).cos(), (t * 2.11).sin() * (t * 0.05).cos());
            let (r, l) = (reach_of(v), v.length());
            assert!(r >= l, "{v}: reach {r} < length {l}");
            worst = worst.max(r / l);
        }
        assert!(worst <= 1.5f64.sqrt() + 1e-12, "reach reached {worst} of the length");
        // The worst direction, (1, 1/2, 1/2), and an axis, exact.
        assert!((reach_of(DVec3::new(1.0, 0.5, -0.5)) / 1.5f64.sqrt() - 1.5f64.sqrt()).abs() < 1e-15);
        assert_eq!(reach_of(DVec3::new(0.0, -3.0, 0.0)), 3.0);
        assert!(reach(f64::NAN, 1.0, 2.0).is_nan());
    }

    #[test]
    fn motion_bounds_are_each_tiles_largest_and_at_every_level_the_same() {
        for (nx, ny) in [(2, 2), (5, 3), (9, 9), (33, 6)] {
            let (tile, cols) = (4, (nx - 1usize).div_ceil(4));
            let tiles = (ny - 1usize).div_ceil(4) * cols;
            let g = Grid { nx, rows: ny, tile, cols };
            let (x0, x, before) = (grid(nx, ny, 1.0), grid(nx, ny, 2.0), grid(nx, ny, 0.5));
            let mut results = Vec::new();
            for simd in SimdLevel::ALL.into_iter().filter(|l| l.available()) {
                let (mut boxes, mut motion) = (vec![(DVec3::ZERO, DVec3::ZERO); tiles], vec![0.0; tiles]);
                let (mut after, mut vertex) = (before.clone(), vec![0.0; nx * ny]);
                let sw = Sweep::Chain { x0: &x0, after: &mut after, motion: &mut vertex };
                sweep_at(simd, &x, g, &mut boxes, &mut motion, sw, &mut Scratch::default());
                assert_eq!(after.to_vec(), x.to_vec(), "the new `after` is `x`");
                for (i, &m) in vertex.iter().enumerate() {
                    let want = reach_of(x0.get(i) - before.get(i)) + reach_of(x.get(i) - x0.get(i));
                    assert_eq!(m, want, "vertex {i}");
                }
                for (k, &m) in motion.iter().enumerate() {
                    let (tr, c) = (k / cols, k % cols);
                    let rows = tr * tile..=((tr + 1) * tile).min(ny - 1);
                    let most = rows
                        .flat_map(|r| (c * tile..=((c + 1) * tile).min(nx - 1)).map(move |j| r * nx + j))
                        .map(|i| vertex[i])
                        .fold(0.0, f64::max);
                    assert_eq!(m, most, "{nx} x {ny}, tile {k}");
                }
                let mut still = vec![0.0; tiles];
                sweep_at(simd, &x, g, &mut boxes, &mut still, Sweep::Spread { x0: &x0 }, &mut Scratch::default());
                assert!(still.iter().all(|m| m.is_infinite()), "no bound without a chain");
                results.push((boxes, motion));
            }
            assert!(results.windows(2).all(|w| w[0] == w[1]), "every SIMD level gives the same boxes and bounds");
        }
    }
}
