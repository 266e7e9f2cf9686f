//! XPBD on the CPU (docs/physics.md §10): one substep is
//! 1. predict: `v += h g`, `x += h v` (free points; two-sum into `hi + lo`);
//! 2. position pass: every distance constraint of every spring family, one
//!    Jacobi iteration, `dlambda = -(k h^2 C) / (1 + k h^2 (s_x w_a + s_x w_b))`,
//!    gathered per point: `dx_p = w_p sum(+-dlambda u)`; `x += dx`, `v += dx / h`;
//! 3. damping pass: the same over relative velocities along the constraints,
//!    `dlambda = -(c h (v_a - v_b) . u) / (1 + c h (s_d w_a + s_d w_b))`, `v += dv`;
//! 4. collision: every collider's response on the substep's path, through the
//!    same per-block code as the other integrators (`super::collide_block`).
//!
//! Jacobi rather than Gauss-Seidel so that the CPU computes what the GPU
//! computes: every correction reads the positions of the pass's start, and
//! each point sums its families in one fixed order (the GPU kernel's).
//!
//! Large cloths run each step on the row bands of the RK4 sweeps, on rayon's
//! threads. A pass's band evaluates the constraints of its rows and of the
//! rows above it that hold its points' partners (a halo of the largest
//! `dj`, computed by both bands: the same operations, so the same bits), then
//! sums per point into its own rows of `acc`; the point updates follow once
//! every band has read the pass's start positions. Every point's sum runs in
//! the same order serial or parallel, so both give the same bits.

use std::ops::Range;

use rayon::prelude::*;

use super::chunks::{view, Split};
use super::forces::FamilyT;
use super::soa::{Compensated, Soa};
use super::{collide_block, state_view, CpuBackend};
use crate::fabric::Fabric;
use crate::real::{two_sum, Real};
use crate::xpbd::constants_for;

view!(Moving { pos_hi, pos_lo, vel_hi, vel_lo });
view!(Sums { acc });

/// XPBD's constants and its scratch.
pub struct XpbdCpu<T> {
    k: Consts<T>,
    bands: Vec<XBand<T>>,
    /// Per family: its grid step `(dj, di)` from first point to partner.
    steps: Vec<(usize, isize)>,
    /// Per point: the sum of its constraints' `+-dlambda u`.
    acc: Soa<T>,
    parallel: bool,
}

/// A band of rows and its constraint scratch.
struct XBand<T> {
    rows: Range<usize>,
    /// The first row whose constraints the band evaluates (its halo's first).
    first: usize,
    /// Per family: `dlambda u` of each constraint at its first point's slot,
    /// rows `first..rows.end`.
    g: Vec<Soa<T>>,
}

/// The constants in `T`.
struct Consts<T> {
    h: T,
    inv_h: T,
    /// Per family: `k h^2` and `c h`.
    kh2: Vec<T>,
    ch: Vec<T>,
    /// Per point: `s_x w` and `s_d w` (0 for pinned points).
    swx: Vec<T>,
    swd: Vec<T>,
}

impl<T: Real> XpbdCpu<T> {
    /// Constants for `fabric` at substep `h_s`; `inv_mass` in `T`; the
    /// passes run on `bands` (row ranges covering the grid, in order), on
    /// rayon's threads if `parallel`.
    pub fn new(
        fabric: &Fabric,
        families: &[FamilyT<T>],
        inv_mass: &[T],
        h_s: f64,
        bands: &[Range<usize>],
        parallel: bool,
    ) -> Self {
        let c = constants_for(fabric, h_s);
        let h = T::of(h_s);
        let (n, nx) = (fabric.points(), fabric.nx);
        let (sx, sd) = (T::of(c.position_split), T::of(c.damping_split));
        let k = Consts {
            h,
            inv_h: T::one() / h,
            kh2: families.iter().map(|f| f.k * (h * h)).collect(),
            ch: families.iter().map(|f| f.c * h).collect(),
            swx: inv_mass.iter().map(|&w| sx * w).collect(),
            swd: inv_mass.iter().map(|&w| sd * w).collect(),
        };
        let steps: Vec<(usize, isize)> = fabric.families.iter().map(|f| (f.dj as usize, f.di as isize)).collect();
        let halo = steps.iter().map(|s| s.0).max().unwrap_or(0);
        let parallel = parallel && bands.len() > 1;
        let bands = bands
            .iter()
            .map(|r| {
                let first = r.start.saturating_sub(halo);
                let g = families.iter().map(|_| Soa::zeros((r.end - first) * nx)).collect();
                XBand { rows: r.clone(), first, g }
            })
            .collect();
        Self { k, bands, steps, acc: Soa::zeros(n), parallel }
    }
}

super::simd::dispatch! {
    /// One band's Jacobi pass at the backend's SIMD level (see `band_pass_body`).
    #[allow(clippy::too_many_arguments)]
    fn band_pass<T: Real>(
        damping: bool,
        x: &Consts<T>,
        families: &[FamilyT<T>],
        steps: &[(usize, isize)],
        nx: usize,
        hi: [&[T]; 3],
        lo: [&[T]; 3],
        v: [[&[T]; 3]; 2],
        band: &mut XBand<T>,
        acc: [&mut [T]; 3]
    ) => band_pass_body
}

/// One band's Jacobi pass: each family's `dlambda u` for rows `first..`, then
/// `acc_p = sum over p's constraints of (+-dlambda u)` for the band's points,
/// the families in order, each first as `p`'s own (`p` first) then as its
/// partner's. `acc` holds the band's points only.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn band_pass_body<T: Real>(
    damping: bool,
    x: &Consts<T>,
    families: &[FamilyT<T>],
    steps: &[(usize, isize)],
    nx: usize,
    hi: [&[T]; 3],
    lo: [&[T]; 3],
    v: [[&[T]; 3]; 2],
    band: &mut XBand<T>,
    mut acc: [&mut [T]; 3],
) {
    let (coefs, sw) = if damping { (&x.ch, &x.swd) } else { (&x.kh2, &x.swx) };
    let (first, rows) = (band.first, band.rows.clone());
    for ((f, &coef), g) in families.iter().zip(coefs).zip(&mut band.g) {
        let off = f.offset as usize;
        let len = f.cols.len();
        for j in f.rows.start.max(first)..f.rows.end.min(rows.end) {
            let a0 = j * nx + f.cols.start;
            let (ra, rb) = (a0..a0 + len, a0 + off..a0 + off + len);
            let pos = [hi, lo].map(|part| part.map(|c| (&c[ra.clone()], &c[rb.clone()])));
            let (swa, swb) = (&sw[ra.clone()], &sw[rb.clone()]);
            let l0 = (j - first) * nx + f.cols.start;
            let out = g.c.each_mut().map(|c| &mut c[l0..l0 + len]);
            if damping {
                let vel = v.map(|part| part.map(|c| (&c[ra.clone()], &c[rb.clone()])));
                constraint_row::<T, true>(coef, f.rest, pos, vel, (swa, swb), out);
            } else {
                constraint_row::<T, false>(coef, f.rest, pos, pos, (swa, swb), out);
            }
        }
    }
    acc.iter_mut().for_each(|c| c.fill(T::zero()));
    for ((f, g), &(dj, di)) in families.iter().zip(&band.g).zip(steps) {
        let (c0, len) = (f.cols.start, f.cols.len());
        for (gd, ad) in g.c.iter().zip(acc.iter_mut()) {
            for j in rows.clone() {
                let at = (j - rows.start) * nx + c0;
                // + where the point is first, then - where it is the partner
                // (of the first point dj rows up and di columns back).
                if f.rows.contains(&j) {
                    let gl = (j - first) * nx + c0;
                    let (a, b) = (&mut ad[at..at + len], &gd[gl..gl + len]);
                    a.iter_mut().zip(b).for_each(|(a, &b)| *a = *a + b);
                }
                if j >= dj && f.rows.contains(&(j - dj)) {
                    let gl = (j - dj - first) * nx + c0;
                    let at = (at as isize + di) as usize;
                    let (a, b) = (&mut ad[at..at + len], &gd[gl..gl + len]);
                    a.iter_mut().zip(b).for_each(|(a, &b)| *a = *a - b);
                }
            }
        }
    }
}

/// `(first points' slice, partners' slice)` of each component of hi and lo (or of a velocity's).
type Pairs<'a, T> = [[(&'a [T], &'a [T]); 3]; 2];

/// `dlambda u` of one row of a family's constraints: from the positions'
/// lengths (`DAMPING = false`) or the relative velocities along them.
#[inline(always)]
fn constraint_row<T: Real, const DAMPING: bool>(
    coef: T,
    rest: T,
    pos: Pairs<'_, T>,
    vel: Pairs<'_, T>,
    sw: (&[T], &[T]),
    out: [&mut [T]; 3],
) {
    let [[hx, hy, hz], [lx, ly, lz]] = pos;
    let [[vhx, vhy, vhz], [vlx, vly, vlz]] = vel;
    let [gx, gy, gz] = out;
    let len = gx.len();
    let (swa, swb) = (&sw.0[..len], &sw.1[..len]);
    for q in 0..len {
        let dx = (hx.0[q] - hx.1[q]) + (lx.0[q] - lx.1[q]);
        let dy = (hy.0[q] - hy.1[q]) + (ly.0[q] - ly.1[q]);
        let dz = (hz.0[q] - hz.1[q]) + (lz.0[q] - lz.1[q]);
        // Clamped so that two coinciding points stay finite (as the spring force is).
        let l = (dx * dx + dy * dy + dz * dz).sqrt().max(T::min_positive_value());
        let inv = T::one() / l;
        let (ux, uy, uz) = (dx * inv, dy * inv, dz * inv);
        let measure = if DAMPING {
            let rx = (vhx.0[q] + vlx.0[q]) - (vhx.1[q] + vlx.1[q]);
            let ry = (vhy.0[q] + vly.0[q]) - (vhy.1[q] + vly.1[q]);
            let rz = (vhz.0[q] + vlz.0[q]) - (vhz.1[q] + vlz.1[q]);
            rx * ux + ry * uy + rz * uz
        } else {
            l - rest
        };
        let dl = -(coef * measure) / (T::one() + coef * (swa[q] + swb[q]));
        gx[q] = ux * dl;
        gy[q] = uy * dl;
        gz[q] = uz * dl;
    }
}

/// `view` cut where each of `bands` (after the first) starts: one piece per band.
fn pieces<V: Split>(view: V, bands: &[Range<usize>], nx: usize) -> Vec<V> {
    let mut out = Vec::with_capacity(bands.len());
    let (mut rest, mut at) = (view, 0);
    for b in &bands[1..] {
        let (a, r) = rest.split_at(b.start * nx - at);
        out.push(a);
        (rest, at) = (r, b.start * nx);
    }
    out.push(rest);
    out
}

fn moving<'a, T: Real>(pos: &'a mut Compensated<T>, vel: &'a mut Compensated<T>) -> Moving<'a, T> {
    Moving { start: 0, pos_hi: pos.hi.muts(), pos_lo: pos.lo.muts(), vel_hi: vel.hi.muts(), vel_lo: vel.lo.muts() }
}

/// Runs `f` on every piece, on rayon's threads if `parallel`.
fn each<V: Send>(parallel: bool, views: Vec<V>, f: impl Fn(V) + Sync + Send) {
    if parallel {
        views.into_par_iter().for_each(f);
    } else {
        views.into_iter().for_each(f);
    }
}

impl<T: Real> CpuBackend<T> {
    /// One XPBD substep (see the module docs).
    pub(super) fn xpbd_step(&mut self) {
        let Some(x) = self.xpbd.as_mut() else { return };
        let (h, inv_h, nx, parallel) = (x.k.h, x.k.inv_h, self.nx, x.parallel);
        let rows: Vec<Range<usize>> = x.bands.iter().map(|b| b.rows.clone()).collect();
        let colliding = !self.step_colliders.is_empty();
        if colliding {
            self.verlet_prev.hi.copy_from(&self.pos.hi);
            self.verlet_prev.lo.copy_from(&self.pos.lo);
        }
        let (free, inv_mass, gravity) = (&self.free[..], &self.inv_mass[..], self.gravity);
        // 1. Predict.
        each(parallel, pieces(moving(&mut self.pos, &mut self.vel), &rows, nx), |m| {
            let Moving { start, pos_hi, pos_lo, vel_hi, vel_lo } = m;
            for d in 0..3 {
                let gd = h * gravity[d];
                let (ph, pl, vh, vl) = (&mut *pos_hi[d], &mut *pos_lo[d], &mut *vel_hi[d], &mut *vel_lo[d]);
                for q in 0..ph.len() {
                    let (a, b) = two_sum(vh[q], vl[q] + gd * free[start + q]);
                    vh[q] = a;
                    vl[q] = b;
                    let (c, e) = two_sum(ph[q], pl[q] + h * (a + b));
                    ph[q] = c;
                    pl[q] = e;
                }
            }
        });
        for damping in [false, true] {
            // 2. and 3.: the pass, band by band, then the point updates.
            let (pos, vel) = (&self.pos, &self.vel);
            let v = [vel.hi.refs(), vel.lo.refs()];
            let (hi, lo) = (pos.hi.refs(), pos.lo.refs());
            let (simd, k, families, steps) = (self.simd, &x.k, &self.families[..], &x.steps[..]);
            let sums = pieces(Sums { start: 0, acc: x.acc.muts() }, &rows, nx);
            let jobs: Vec<_> = x.bands.iter_mut().zip(sums).collect();
            each(parallel, jobs, |(band, s)| band_pass(simd, damping, k, families, steps, nx, hi, lo, v, band, s.acc));
            let acc = &x.acc;
            each(parallel, pieces(moving(&mut self.pos, &mut self.vel), &rows, nx), |m| {
                let Moving { start, pos_hi, pos_lo, vel_hi, vel_lo } = m;
                for d in 0..3 {
                    let ad = &acc.c[d][start..];
                    let (ph, pl, vh, vl) = (&mut *pos_hi[d], &mut *pos_lo[d], &mut *vel_hi[d], &mut *vel_lo[d]);
                    for q in 0..ph.len() {
                        let dx = ad[q] * inv_mass[start + q];
                        if damping {
                            let (c, e) = two_sum(vh[q], vl[q] + dx);
                            vh[q] = c;
                            vl[q] = e;
                        } else {
                            let (a, b) = two_sum(ph[q], pl[q] + dx);
                            ph[q] = a;
                            pl[q] = b;
                            let (c, e) = two_sum(vh[q], vl[q] + dx * inv_h);
                            vh[q] = c;
                            vl[q] = e;
                        }
                    }
                }
            });
        }
        // 4. Collision, on the path from the substep's start.
        if colliding {
            let next = &mut self.stage[self.cur ^ 1];
            let view =
                state_view(&mut self.pos, &mut self.vel, &mut self.sum_x, &mut self.sum_v, next, &mut self.accel);
            let prev = [self.verlet_prev.hi.refs(), self.verlet_prev.lo.refs()];
            let colliders = &self.step_colliders[..];
            each(parallel, pieces(view, &rows, nx), |mut block| {
                let r = block.start..block.start + block.pos_hi[0].len();
                let prev = prev.map(|part| part.map(|c| &c[r.clone()]));
                collide_block(&mut block, prev, &free[r], colliders);
            });
        }
    }
}
