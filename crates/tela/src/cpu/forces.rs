//! `accumulate_spring_forces`: eq. (1) with axis damping, per family, then
//! gathered per point into accelerations (no scatter, no atomics).
//!
//! 1. For each family, each first point `a` of a spring writes the force on `a`
//!    into the family's buffer at `a` (slots without a spring stay 0).
//! 2. Each point gathers `+f[p]` (it is the first point) and `-f[p - offset]`
//!    (it is the second) over families, then `a = F / m + g` (0 if pinned).
//!
//! Spring vectors are formed as `(hi_a - hi_b) + (lo_a - lo_b)`, where `lo`
//! carries the compensated low part of the position plus the RK4 stage offset,
//! so that f32 keeps the small stage displacements (SPEC §3).

use super::chunks::{for_chunks, view, Split};
use super::soa::Soa;
use crate::fabric::Family;
use crate::real::Real;

/// Slots before and after each family buffer, so `p - offset` never underflows.
pub const PAD: usize = 2;

/// A family with its constants in the solver's float type.
#[derive(Debug, Clone, Copy)]
pub struct FamilyT<T> {
    pub k: T,
    pub c: T,
    pub rest: T,
    pub offset: isize,
    pub i_lo: usize,
    pub i_hi: usize,
    /// First-point rows are `0..rows`.
    pub rows: usize,
    pub dj: usize,
}

impl<T: Real> FamilyT<T> {
    pub fn new(f: &Family, nx: usize, ny: usize) -> Self {
        let ir = f.i_range(nx);
        Self {
            k: T::of(f.k),
            c: T::of(f.c),
            rest: T::of(f.rest_m),
            offset: f.offset(nx),
            i_lo: ir.start,
            i_hi: ir.end,
            rows: f.j_range(ny).end,
            dj: f.dj as usize,
        }
    }
}

/// What a force evaluation reads: position high parts, low parts (with stage
/// offset) and stage velocities.
#[derive(Clone, Copy)]
pub struct StageInput<'a, T> {
    pub hi: [&'a [T]; 3],
    pub lo: [&'a [T]; 3],
    pub v: [&'a [T]; 3],
}

view!(ForceView { f });
view!(AccelView { a });

pub struct Grid {
    pub nx: usize,
    pub ny: usize,
    pub parallel: bool,
    /// Rows per parallel task at the least.
    pub grain_rows: usize,
}

/// Computes every point's acceleration into `accel` from `input`.
pub fn accumulate_spring_forces<T: Real>(
    grid: &Grid,
    families: &[FamilyT<T>],
    buffers: &mut [Soa<T>],
    input: StageInput<'_, T>,
    inv_mass: &[T],
    gravity: [T; 3],
    free: &[T],
    accel: &mut Soa<T>,
) {
    let (nx, n) = (grid.nx, grid.nx * grid.ny);
    let grain = grid.grain_rows * nx;
    for (fam, buf) in families.iter().zip(buffers.iter_mut()) {
        let [x, y, z] = buf.c.each_mut().map(|c| &mut c[PAD..PAD + n]);
        let view = ForceView { start: 0, f: [x, y, z] };
        for_chunks(view, nx, grain, grid.parallel, &|v: ForceView<T>| spring_rows(nx, fam, &input, v));
    }
    let buffers = &*buffers;
    let view = AccelView { start: 0, a: accel.c.each_mut().map(|c| &mut c[..]) };
    for_chunks(view, nx, grain, grid.parallel, &|v: AccelView<T>| {
        gather_rows(nx, families, buffers, inv_mass, gravity, free, v)
    });
}

/// Step 1 for the rows of `out`: the force on each spring's first point.
fn spring_rows<T: Real>(nx: usize, fam: &FamilyT<T>, s: &StageInput<'_, T>, out: ForceView<'_, T>) {
    let j0 = out.start / nx;
    let rows = out.len() / nx;
    let [ox, oy, oz] = out.f;
    let n = fam.i_hi - fam.i_lo;
    for j in j0..(j0 + rows).min(fam.rows) {
        let a0 = j * nx + fam.i_lo;
        let b0 = (a0 as isize + fam.offset) as usize;
        let o0 = a0 - out.start;
        let (hax, hay, haz) = (&s.hi[0][a0..a0 + n], &s.hi[1][a0..a0 + n], &s.hi[2][a0..a0 + n]);
        let (hbx, hby, hbz) = (&s.hi[0][b0..b0 + n], &s.hi[1][b0..b0 + n], &s.hi[2][b0..b0 + n]);
        let (lax, lay, laz) = (&s.lo[0][a0..a0 + n], &s.lo[1][a0..a0 + n], &s.lo[2][a0..a0 + n]);
        let (lbx, lby, lbz) = (&s.lo[0][b0..b0 + n], &s.lo[1][b0..b0 + n], &s.lo[2][b0..b0 + n]);
        let (vax, vay, vaz) = (&s.v[0][a0..a0 + n], &s.v[1][a0..a0 + n], &s.v[2][a0..a0 + n]);
        let (vbx, vby, vbz) = (&s.v[0][b0..b0 + n], &s.v[1][b0..b0 + n], &s.v[2][b0..b0 + n]);
        let (fx, fy, fz) = (&mut ox[o0..o0 + n], &mut oy[o0..o0 + n], &mut oz[o0..o0 + n]);
        let (k, c, rest) = (fam.k, fam.c, fam.rest);
        for q in 0..n {
            let dx = (hax[q] - hbx[q]) + (lax[q] - lbx[q]);
            let dy = (hay[q] - hby[q]) + (lay[q] - lby[q]);
            let dz = (haz[q] - hbz[q]) + (laz[q] - lbz[q]);
            let len = (dx * dx + dy * dy + dz * dz).sqrt();
            let inv = T::one() / len;
            let (ux, uy, uz) = (dx * inv, dy * inv, dz * inv);
            let closing = (vax[q] - vbx[q]) * ux + (vay[q] - vby[q]) * uy + (vaz[q] - vbz[q]) * uz;
            let mag = -(k * (len - rest) + c * closing);
            fx[q] = mag * ux;
            fy[q] = mag * uy;
            fz[q] = mag * uz;
        }
    }
}

/// Step 2 for the rows of `out`.
fn gather_rows<T: Real>(
    nx: usize,
    families: &[FamilyT<T>],
    buffers: &[Soa<T>],
    inv_mass: &[T],
    gravity: [T; 3],
    free: &[T],
    out: AccelView<'_, T>,
) {
    let (p0, len) = (out.start, out.len());
    let j0 = p0 / nx;
    let [ax, ay, az] = out.a;
    ax.fill(T::zero());
    ay.fill(T::zero());
    az.fill(T::zero());
    for (fam, buf) in families.iter().zip(buffers) {
        for (d, acc) in [&mut *ax, &mut *ay, &mut *az].into_iter().enumerate() {
            let f = &buf.c[d];
            let own = &f[PAD + p0..PAD + p0 + len];
            acc.iter_mut().zip(own).for_each(|(a, &g)| *a = *a + g);
            // Rows below `dj` are nobody's second point.
            let first_row = fam.dj.saturating_sub(j0);
            if first_row * nx >= len {
                continue;
            }
            let s = first_row * nx;
            let lo = (PAD + p0 + s) as isize - fam.offset;
            let other = &f[lo as usize..lo as usize + (len - s)];
            acc[s..].iter_mut().zip(other).for_each(|(a, &g)| *a = *a - g);
        }
    }
    let (im, fr) = (&inv_mass[p0..p0 + len], &free[p0..p0 + len]);
    for (d, acc) in [ax, ay, az].into_iter().enumerate() {
        let g = gravity[d];
        for q in 0..len {
            acc[q] = acc[q] * im[q] + g * fr[q];
        }
    }
}
