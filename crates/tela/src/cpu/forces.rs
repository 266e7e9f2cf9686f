//! `accumulate_spring_forces`: eq. (1) with axis damping, per family, then
//! gathered per point into accelerations (no scatter, no atomics).
//!
//! 1. For each family, each first point `a` of a spring writes the force on `a`
//!    into the family's buffer at `a` (slots without a spring stay 0).
//! 2. Each point gathers `+f[p]` (it is the first point) and `-f[p - offset]`
//!    (it is the second) over families, then `a = F / m + g` (0 if pinned).
//!    The buffers are padded in front so `p - offset` is always a zero slot
//!    where no spring exists, which keeps the gather one branch-free pass.
//!
//! Within one step the high parts do not change (RK4's stage offsets live in
//! the low parts), so `hi_a - hi_b` is computed at the first stage and reused.
//!
//! Spring vectors are formed as `(hi_a - hi_b) + (lo_a - lo_b)`, where `lo`
//! carries the compensated low part of the position plus the RK4 stage offset,
//! so that f32 keeps the small stage displacements (SPEC §3).

use super::chunks::{for_chunks, view, Split};
use super::soa::Soa;
use crate::fabric::Family;
use crate::real::Real;

/// Zero slots before each family buffer (at least the largest `offset`), so
/// that `p - offset` never underflows.
pub fn pad(nx: usize) -> usize {
    2 * nx + 2
}

/// A family with its constants in the solver's float type.
#[derive(Debug, Clone)]
pub struct FamilyT<T> {
    pub k: T,
    pub c: T,
    pub rest: T,
    pub offset: isize,
    /// First-point slots whose partner is outside the grid, as ranges to zero.
    pub dead: Vec<std::ops::Range<usize>>,
    /// `hi_a - hi_b` of every spring, cached for the later stages of a step.
    pub dhi: Soa<T>,
}

impl<T: Real> FamilyT<T> {
    pub fn new(f: &Family, nx: usize, ny: usize) -> Self {
        let (ir, jr) = (f.i_range(nx), f.j_range(ny));
        let mut dead = Vec::new();
        for j in 0..ny {
            if jr.contains(&j) {
                dead.push(j * nx..j * nx + ir.start);
                dead.push(j * nx + ir.end..(j + 1) * nx);
            } else {
                dead.push(j * nx..(j + 1) * nx);
            }
        }
        dead.retain(|r| !r.is_empty());
        Self {
            k: T::of(f.k),
            c: T::of(f.c),
            rest: T::of(f.rest_m),
            offset: f.offset(nx),
            dead,
            dhi: Soa::zeros(nx * ny),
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
    /// The high parts changed since the last evaluation.
    pub fresh_hi: bool,
}

/// Per-point masses and the external field: `a = F inv_mass + gravity free`.
#[derive(Clone, Copy)]
pub struct Body<'a, T> {
    pub inv_mass: &'a [T],
    /// 1 for free points, 0 for pinned ones.
    pub free: &'a [T],
    pub gravity: [T; 3],
}

view!(ForceView { f, dhi });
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
    families: &mut [FamilyT<T>],
    buffers: &mut [Soa<T>],
    input: StageInput<'_, T>,
    body: Body<'_, T>,
    accel: &mut Soa<T>,
) {
    let (nx, n) = (grid.nx, grid.nx * grid.ny);
    let grain = grid.grain_rows * nx;
    let pad = pad(nx);
    for (fam, buf) in families.iter_mut().zip(buffers.iter_mut()) {
        let f = buf.c.each_mut().map(|c| &mut c[pad..pad + n]);
        let view = ForceView { start: 0, f, dhi: fam.dhi.muts() };
        let (k, c, rest, offset) = (fam.k, fam.c, fam.rest, fam.offset);
        for_chunks(view, nx, grain, grid.parallel, &|v: ForceView<T>| spring_run(k, c, rest, offset, &input, v));
        for r in &fam.dead {
            buf.c.iter_mut().for_each(|c| c[pad + r.start..pad + r.end].fill(T::zero()));
        }
    }
    let families = &*families;
    let buffers = &*buffers;
    let view = AccelView { start: 0, a: accel.c.each_mut().map(|c| &mut c[..]) };
    for_chunks(view, nx, grain, grid.parallel, &|v: AccelView<T>| gather_rows(nx, families, buffers, body, v));
}

/// Step 1 for the points of `out`, as one run: slots whose partner lies
/// outside the grid (row ends) are computed too and zeroed afterwards, which is
/// faster than stopping at each row end.
#[inline(never)]
fn spring_run<T: Real>(k: T, c: T, rest: T, offset: isize, s: &StageInput<'_, T>, out: ForceView<'_, T>) {
    let n_all = s.hi[0].len() as isize;
    let lo = (out.start as isize).max(-offset) as usize;
    let hi = ((out.start + out.len()) as isize).min(n_all - offset) as usize;
    if hi <= lo {
        return;
    }
    let (a0, b0, n, o0) = (lo, (lo as isize + offset) as usize, hi - lo, lo - out.start);
    let [ox, oy, oz] = out.f;
    let [hx, hy, hz] = out.dhi;
    let (dhx, dhy, dhz) = (&mut hx[o0..o0 + n], &mut hy[o0..o0 + n], &mut hz[o0..o0 + n]);
    if s.fresh_hi {
        let (hax, hay, haz) = (&s.hi[0][a0..a0 + n], &s.hi[1][a0..a0 + n], &s.hi[2][a0..a0 + n]);
        let (hbx, hby, hbz) = (&s.hi[0][b0..b0 + n], &s.hi[1][b0..b0 + n], &s.hi[2][b0..b0 + n]);
        for q in 0..n {
            dhx[q] = hax[q] - hbx[q];
            dhy[q] = hay[q] - hby[q];
            dhz[q] = haz[q] - hbz[q];
        }
    }
    let (lax, lay, laz) = (&s.lo[0][a0..a0 + n], &s.lo[1][a0..a0 + n], &s.lo[2][a0..a0 + n]);
    let (lbx, lby, lbz) = (&s.lo[0][b0..b0 + n], &s.lo[1][b0..b0 + n], &s.lo[2][b0..b0 + n]);
    let (vax, vay, vaz) = (&s.v[0][a0..a0 + n], &s.v[1][a0..a0 + n], &s.v[2][a0..a0 + n]);
    let (vbx, vby, vbz) = (&s.v[0][b0..b0 + n], &s.v[1][b0..b0 + n], &s.v[2][b0..b0 + n]);
    let (fx, fy, fz) = (&mut ox[o0..o0 + n], &mut oy[o0..o0 + n], &mut oz[o0..o0 + n]);
    let tiny = T::min_positive_value();
    for q in 0..n {
        let dx = dhx[q] + (lax[q] - lbx[q]);
        let dy = dhy[q] + (lay[q] - lby[q]);
        let dz = dhz[q] + (laz[q] - lbz[q]);
        // Clamped so that a dead pair that happens to coincide stays finite.
        let len = (dx * dx + dy * dy + dz * dz).sqrt().max(tiny);
        let inv = T::one() / len;
        let (ux, uy, uz) = (dx * inv, dy * inv, dz * inv);
        let closing = (vax[q] - vbx[q]) * ux + (vay[q] - vby[q]) * uy + (vaz[q] - vbz[q]) * uz;
        let mag = -(k * (len - rest) + c * closing);
        fx[q] = mag * ux;
        fy[q] = mag * uy;
        fz[q] = mag * uz;
    }
}

/// Step 2 for the points of `out`.
#[inline(never)]
fn gather_rows<T: Real>(
    nx: usize,
    families: &[FamilyT<T>],
    buffers: &[Soa<T>],
    body: Body<'_, T>,
    out: AccelView<'_, T>,
) {
    let (p0, len, pad) = (out.start, out.len(), pad(nx));
    let (im, fr) = (&body.inv_mass[p0..p0 + len], &body.free[p0..p0 + len]);
    for (d, acc) in out.a.into_iter().enumerate() {
        acc.fill(T::zero());
        for (fam, buf) in families.iter().zip(buffers) {
            let f = &buf.c[d];
            let own = &f[pad + p0..pad + p0 + len];
            let o = (pad + p0) as isize - fam.offset;
            let other = &f[o as usize..o as usize + len];
            for q in 0..len {
                acc[q] = acc[q] + (own[q] - other[q]);
            }
        }
        let g = body.gravity[d];
        for q in 0..len {
            acc[q] = acc[q] * im[q] + g * fr[q];
        }
    }
}
