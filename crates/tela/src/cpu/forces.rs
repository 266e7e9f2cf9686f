//! `accumulate_spring_forces`: eq. (1) with axis damping, per family, then
//! gathered per point into accelerations (no scatter, no atomics), in one
//! sweep over the rows that keeps its temporaries in cache.
//!
//! The rows are split into bands (one per thread, with their own scratch), and
//! each band is swept in blocks of rows:
//! 1. For each family, every spring whose first point `a` lies in the block
//!    writes the force on `a` into the band's force buffer (slots without a
//!    spring are zeroed). The buffer also holds the two rows before the block,
//!    since a family reaches at most two rows up.
//! 2. Each point of the block gathers `+f[p]` (it is the first point) and
//!    `-f[p - offset]` (it is the second) over families: `F`.
//! 3. The integrator's update runs on the block while its data is hot,
//!    reading `a = F / m + g` as it forms it (no pass of its own).
//!
//! A band's first block needs forces of the two rows above the band: it
//! computes them itself (a halo), so bands share nothing they write.
//!
//! Spring vectors are `(hi_a - hi_b) + (lo_a - lo_b)`, where `lo` carries the
//! compensated low part plus the RK4 stage offset (docs/physics.md §3), and
//! `hi` is a snapshot of the high parts at the step's start (the last stage
//! rewrites the state's own while other bands still read it). A spring reads
//! `hi`, `lo` and `v` at both ends: 9 arrays for all families together, where
//! a per-family cache of `hi_a - hi_b` made it 15 distinct streams per spring
//! and 3 x families arrays to build and stream every step; the same
//! expression in the same order, so the same bits. (A kernel fused per point,
//! 16 points loading their own state once for every family, measured slower:
//! the chunks' edge masks and per-row dispatch cost more than the loads they
//! saved. Splitting the loop in three, so that the square roots and divisions
//! run alone, was no faster either: a C copy of the loop with AVX2 runs nearly
//! as fast with both taken out, so it is bound by its 18 loads and 3 stores a
//! spring, which is why the arrays start at staggered page offsets, `Lane`.
//! Its 18 input streams also need more base registers than x86-64 has, so 9
//! were reloaded from the stack at every vector of springs; the families
//! along a row, whose offset is a constant of the loop, read both ends from
//! one slice and keep every base in a register: 0.8 % fewer instructions a
//! step, about 2 % faster in paired runs on a Zen 2, within the noise.)

use std::ops::Range;

use super::soa::Soa;
use crate::fabric::Family;
use crate::real::Real;

/// A family with its constants in the solver's float type.
#[derive(Debug, Clone)]
pub struct FamilyT<T> {
    pub k: T,
    pub c: T,
    pub rest: T,
    pub offset: isize,
    /// Columns of first points that have a partner.
    pub cols: Range<usize>,
    /// Rows of first points that have a partner.
    pub rows: Range<usize>,
}

impl<T: Real> FamilyT<T> {
    pub fn new(f: &Family, nx: usize, ny: usize) -> Self {
        Self {
            k: T::of(f.k),
            c: T::of(f.c),
            rest: T::of(f.rest_m),
            offset: f.offset(nx),
            cols: f.i_range(nx),
            rows: f.j_range(ny),
        }
    }
}

/// What a force evaluation reads: the high parts at the step's start, the low
/// parts (with stage offset) and the stage velocities, of points `start..`
/// (every point, or the rows one block reads while other rows are written).
#[derive(Clone, Copy)]
pub struct StageInput<'a, T> {
    /// The point the slices start at.
    pub start: usize,
    /// Points in the whole grid.
    pub n: usize,
    pub hi: [&'a [T]; 3],
    pub lo: [&'a [T]; 3],
    pub v: [&'a [T]; 3],
}

/// Per-point masses and the external field: `a = F inv_mass + gravity free`.
#[derive(Clone, Copy)]
pub struct Body<'a, T> {
    pub inv_mass: &'a [T],
    /// 1 for free points, 0 for pinned ones.
    pub free: &'a [T],
    pub gravity: [T; 3],
}

/// One band of rows and the scratch only its sweep touches.
pub struct Band<T> {
    pub rows: Range<usize>,
    /// Per family, forces of first points in two rows plus one block.
    force: Vec<Soa<T>>,
    /// Spring forces of one block, summed per point (the update forms the
    /// accelerations from them).
    pub accel: Soa<T>,
    /// Positions of one block before its update (the ray-sphere response needs them).
    pub prev_hi: Soa<T>,
    pub prev_lo: Soa<T>,
}

impl<T: Real> Band<T> {
    /// Every scratch array of the band.
    pub fn scratch(&self) -> impl Iterator<Item = &Soa<T>> {
        self.force.iter().chain([&self.accel, &self.prev_hi, &self.prev_lo])
    }

    pub fn new(rows: Range<usize>, nx: usize, block_rows: usize, families: usize) -> Self {
        let block = block_rows * nx;
        Self {
            force: (0..families).map(|_| Soa::zeros((block_rows + 2) * nx)).collect(),
            accel: Soa::zeros(block),
            prev_hi: Soa::zeros(block),
            prev_lo: Soa::zeros(block),
            rows,
        }
    }

    /// Step 1 for first-point rows `r0..r1` into force-buffer rows from `buf_row`.
    #[inline(always)]
    pub fn spring_forces(
        &mut self,
        nx: usize,
        families: &[FamilyT<T>],
        s: StageInput<'_, T>,
        rows: Range<usize>,
        buf_row: usize,
    ) {
        let n_all = s.n as isize;
        for (fam, force) in families.iter().zip(&mut self.force) {
            let lo = rows.start * nx;
            let hi = ((rows.end * nx) as isize).min(n_all - fam.offset).max(lo as isize) as usize;
            let out0 = buf_row * nx;
            if hi > lo {
                // Along a row the second point's offset is a constant of the
                // loop, so its loads need no base registers of their own.
                match fam.offset {
                    1 => spring_run::<T, 1>(fam, &s, force, out0, lo, hi - lo),
                    2 => spring_run::<T, 2>(fam, &s, force, out0, lo, hi - lo),
                    _ => spring_run::<T, 0>(fam, &s, force, out0, lo, hi - lo),
                }
            }
            // Slots without a spring: row ends and rows whose partner is off the grid.
            for r in rows.clone() {
                let row = out0 + (r - rows.start) * nx;
                let live = if fam.rows.contains(&r) { fam.cols.clone() } else { 0..0 };
                for c in force.c.iter_mut() {
                    zero_few(&mut c[row..row + live.start]);
                    zero_few(&mut c[row + live.end..row + nx]);
                }
            }
        }
    }

    /// Zeroes force-buffer rows `buf_rows` (rows above the grid).
    pub fn zero_force_rows(&mut self, nx: usize, buf_rows: Range<usize>) {
        for f in &mut self.force {
            f.c.iter_mut().for_each(|c| c[buf_rows.start * nx..buf_rows.end * nx].fill(T::zero()));
        }
    }

    /// Hands a `rows`-row block's forces on to the next block: per family, the
    /// `offset` slots above the block that the gather reads as second points
    /// (the last `offset` slots of this block) go just above the block's rows.
    /// Only those: at most two rows (a family reaches at most two rows up),
    /// one slot for a family along a row.
    pub fn shift_force_rows(&mut self, families: &[FamilyT<T>], nx: usize, rows: usize) {
        let (own0, end) = (2 * nx, (2 + rows) * nx);
        for (fam, f) in families.iter().zip(&mut self.force) {
            let o = fam.offset as usize;
            debug_assert!(fam.offset > 0 && o <= own0, "a family reaches 1 to 2 rows up");
            for c in f.c.iter_mut() {
                c.copy_within(end - o..end, own0 - o);
            }
        }
    }

    /// Step 2 for a block of `len` points into `accel`: per point the force
    /// `((0 + f_0) + f_1) + ...` over families in order, with `f = own - other`,
    /// up to four families a pass so the sum stays in a register (the same
    /// additions in the same order as one pass a family). The update turns it
    /// into `a = F inv_mass + g free` as it reads it ([`BlockAccel`]), which
    /// spares a pass that reads and writes every force again.
    #[inline(always)]
    pub fn gather(&mut self, families: &[FamilyT<T>], nx: usize, len: usize) {
        let own0 = 2 * nx;
        for (d, acc) in self.accel.c.iter_mut().enumerate() {
            let acc = &mut acc[..len];
            let pair = |k: usize| {
                let f = &self.force[k].c[d];
                let o = (own0 as isize - families[k].offset) as usize;
                (&f[own0..own0 + len], &f[o..o + len])
            };
            let mut k = 0;
            while k < families.len() {
                let first = k == 0;
                if families.len() - k >= 4 {
                    add_families(acc, [pair(k), pair(k + 1), pair(k + 2), pair(k + 3)], first);
                    k += 4;
                } else {
                    add_families(acc, [pair(k)], first);
                    k += 1;
                }
            }
            if families.is_empty() {
                acc.fill(T::zero());
            }
        }
    }

    /// The accelerations of the block of `len` points from point `p0`, from
    /// the forces `gather` left.
    #[inline(always)]
    pub fn block_accel<'a>(&'a self, body: Body<'a, T>, p0: usize, len: usize) -> BlockAccel<'a, T> {
        let body = Body { inv_mass: &body.inv_mass[p0..p0 + len], free: &body.free[p0..p0 + len], ..body };
        BlockAccel { force: self.accel.refs().map(|c| &c[..len]), body }
    }
}

/// A block's accelerations `a = F inv_mass + g free`, formed where the update
/// reads them.
#[derive(Clone, Copy)]
pub struct BlockAccel<'a, T> {
    force: [&'a [T]; 3],
    /// The block's points only.
    body: Body<'a, T>,
}

impl<'a, T: Real> BlockAccel<'a, T> {
    /// Points in the block.
    #[inline(always)]
    pub fn len(&self) -> usize {
        self.body.inv_mass.len()
    }

    /// Component `d` of every point's acceleration, as a function of the point.
    #[inline(always)]
    pub fn component(&self, d: usize) -> impl Fn(usize) -> T + 'a {
        let n = self.len();
        let (f, im, fr, g) = (&self.force[d][..n], self.body.inv_mass, &self.body.free[..n], self.body.gravity[d]);
        move |q| f[q] * im[q] + g * fr[q]
    }
}

/// `acc += (own - other)` for `K` families in order (from 0 if `first`).
#[inline(always)]
fn add_families<T: Real, const K: usize>(acc: &mut [T], f: [(&[T], &[T]); K], first: bool) {
    let n = acc.len();
    let f = f.map(|(own, other)| (&own[..n], &other[..n]));
    for q in 0..n {
        let mut s = if first { T::zero() } else { acc[q] };
        for (own, other) in f {
            s = s + (own[q] - other[q]);
        }
        acc[q] = s;
    }
}

/// Zeroes `c`: a row end's one or two slots by stores, not a call to
/// `memset` (a block of 32 x 32 points has hundreds of them per stage).
#[inline(always)]
fn zero_few<T: Real>(c: &mut [T]) {
    match c {
        [] => {}
        [a] => *a = T::zero(),
        [a, b] => (*a, *b) = (T::zero(), T::zero()),
        _ => c.fill(T::zero()),
    }
}

/// Forces of `n` springs with first points `a0..a0 + n`; `OFF` is the
/// family's offset if it is that constant, or 0.
///
/// With a constant offset each array is one slice read at `q` and `q + OFF`:
/// 9 base pointers where a slice per end takes 18, more than x86-64 has
/// registers besides the outputs and the index, so that 9 of them are
/// reloaded from the stack at every vector of springs.
#[inline(always)]
fn spring_run<T: Real, const OFF: usize>(
    fam: &FamilyT<T>,
    s: &StageInput<'_, T>,
    out: &mut Soa<T>,
    o0: usize,
    a0: usize,
    n: usize,
) {
    let a0 = a0 - s.start;
    let b0 = (a0 as isize + fam.offset) as usize;
    let [ox, oy, oz] = out.muts();
    let (fx, fy, fz) = (&mut ox[o0..o0 + n], &mut oy[o0..o0 + n], &mut oz[o0..o0 + n]);
    let (k, c, rest, tiny) = (fam.k, fam.c, fam.rest, T::min_positive_value());
    let force = |d: [T; 3], dv: [T; 3]| {
        let [dx, dy, dz] = d;
        // Clamped so that a pair without a spring that happens to coincide stays finite.
        let len = (dx * dx + dy * dy + dz * dz).sqrt().max(tiny);
        let inv = T::one() / len;
        let (ux, uy, uz) = (dx * inv, dy * inv, dz * inv);
        let closing = dv[0] * ux + dv[1] * uy + dv[2] * uz;
        let mag = -(k * (len - rest) + c * closing);
        [mag * ux, mag * uy, mag * uz]
    };
    if OFF > 0 {
        debug_assert_eq!(fam.offset, OFF as isize);
        let span = a0..a0 + n + OFF;
        let [hx, hy, hz] = s.hi.map(|c| &c[span.clone()]);
        let [lx, ly, lz] = s.lo.map(|c| &c[span.clone()]);
        let [vx, vy, vz] = s.v.map(|c| &c[span.clone()]);
        for q in 0..n {
            let r = q + OFF;
            // (hi_a - hi_b) + (lo_a - lo_b): the bits the per-step cache of hi_a - hi_b gave.
            let d = [
                (hx[q] - hx[r]) + (lx[q] - lx[r]),
                (hy[q] - hy[r]) + (ly[q] - ly[r]),
                (hz[q] - hz[r]) + (lz[q] - lz[r]),
            ];
            let [f0, f1, f2] = force(d, [vx[q] - vx[r], vy[q] - vy[r], vz[q] - vz[r]]);
            (fx[q], fy[q], fz[q]) = (f0, f1, f2);
        }
        return;
    }
    let (hax, hay, haz) = (&s.hi[0][a0..a0 + n], &s.hi[1][a0..a0 + n], &s.hi[2][a0..a0 + n]);
    let (hbx, hby, hbz) = (&s.hi[0][b0..b0 + n], &s.hi[1][b0..b0 + n], &s.hi[2][b0..b0 + n]);
    let (lax, lay, laz) = (&s.lo[0][a0..a0 + n], &s.lo[1][a0..a0 + n], &s.lo[2][a0..a0 + n]);
    let (lbx, lby, lbz) = (&s.lo[0][b0..b0 + n], &s.lo[1][b0..b0 + n], &s.lo[2][b0..b0 + n]);
    let (vax, vay, vaz) = (&s.v[0][a0..a0 + n], &s.v[1][a0..a0 + n], &s.v[2][a0..a0 + n]);
    let (vbx, vby, vbz) = (&s.v[0][b0..b0 + n], &s.v[1][b0..b0 + n], &s.v[2][b0..b0 + n]);
    for q in 0..n {
        let d = [
            (hax[q] - hbx[q]) + (lax[q] - lbx[q]),
            (hay[q] - hby[q]) + (lay[q] - lby[q]),
            (haz[q] - hbz[q]) + (laz[q] - lbz[q]),
        ];
        let [f0, f1, f2] = force(d, [vax[q] - vbx[q], vay[q] - vby[q], vaz[q] - vbz[q]]);
        (fx[q], fy[q], fz[q]) = (f0, f1, f2);
    }
}
