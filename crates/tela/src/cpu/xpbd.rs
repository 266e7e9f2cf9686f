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

use super::forces::FamilyT;
use super::soa::Soa;
use super::{collide_block, state_view, CpuBackend};
use crate::fabric::Fabric;
use crate::real::{two_sum, Real};
use crate::xpbd::constants_for;

/// XPBD's constants in `T` and its scratch.
pub struct XpbdCpu<T> {
    k: Consts<T>,
    /// Per constraint, at its first point's slot: `dlambda u`.
    g: Soa<T>,
    /// Per point: the sum of its constraints' `+-dlambda u`.
    acc: Soa<T>,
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
    /// Constants for `fabric` at substep `h_s`; `inv_mass` in `T`.
    pub fn new(fabric: &Fabric, families: &[FamilyT<T>], inv_mass: &[T], h_s: f64) -> Self {
        let c = constants_for(fabric, h_s);
        let h = T::of(h_s);
        let n = fabric.points();
        let (sx, sd) = (T::of(c.position_split), T::of(c.damping_split));
        let k = Consts {
            h,
            inv_h: T::one() / h,
            kh2: families.iter().map(|f| f.k * (h * h)).collect(),
            ch: families.iter().map(|f| f.c * h).collect(),
            swx: inv_mass.iter().map(|&w| sx * w).collect(),
            swd: inv_mass.iter().map(|&w| sd * w).collect(),
        };
        Self { k, g: Soa::zeros(n), acc: Soa::zeros(n) }
    }
}

super::simd::dispatch! {
    /// One Jacobi pass at the backend's SIMD level (see `jacobi_pass_body`).
    #[allow(clippy::too_many_arguments)]
    fn jacobi_pass<T: Real>(
        damping: bool,
        x: &Consts<T>,
        families: &[FamilyT<T>],
        nx: usize,
        hi: [&[T]; 3],
        lo: [&[T]; 3],
        v: [[&[T]; 3]; 2],
        g: &mut Soa<T>,
        acc: &mut Soa<T>
    ) => jacobi_pass_body
}

/// One Jacobi pass: `acc_p = sum over p's constraints of (+-dlambda u)`, the
/// families in order, each first as `p`'s own (`p` first) then as its partner's.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn jacobi_pass_body<T: Real>(
    damping: bool,
    x: &Consts<T>,
    families: &[FamilyT<T>],
    nx: usize,
    hi: [&[T]; 3],
    lo: [&[T]; 3],
    v: [[&[T]; 3]; 2],
    g: &mut Soa<T>,
    acc: &mut Soa<T>,
) {
    acc.fill_zero();
    let (coefs, sw) = if damping { (&x.ch, &x.swd) } else { (&x.kh2, &x.swx) };
    for (f, &coef) in families.iter().zip(coefs) {
        let off = f.offset as usize;
        let len = f.cols.len();
        for j in f.rows.clone() {
            let a0 = j * nx + f.cols.start;
            let (ra, rb) = (a0..a0 + len, a0 + off..a0 + off + len);
            let pos = [hi, lo].map(|part| part.map(|c| (&c[ra.clone()], &c[rb.clone()])));
            let (swa, swb) = (&sw[ra.clone()], &sw[rb.clone()]);
            let out = g.c.each_mut().map(|c| &mut c[ra.clone()]);
            if damping {
                let vel = v.map(|part| part.map(|c| (&c[ra.clone()], &c[rb.clone()])));
                constraint_row::<T, true>(coef, f.rest, pos, vel, (swa, swb), out);
            } else {
                constraint_row::<T, false>(coef, f.rest, pos, pos, (swa, swb), out);
            }
        }
        // Gather: + on the first points, then - on the partners (two loops:
        // a partner may be the next point of the same row).
        for d in 0..3 {
            let (gd, ad) = (&g.c[d], &mut acc.c[d]);
            for j in f.rows.clone() {
                let a0 = j * nx + f.cols.start;
                for q in a0..a0 + len {
                    ad[q] = ad[q] + gd[q];
                }
            }
            for j in f.rows.clone() {
                let a0 = j * nx + f.cols.start;
                for q in a0..a0 + len {
                    ad[q + off] = ad[q + off] - gd[q];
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

impl<T: Real> CpuBackend<T> {
    /// One XPBD substep (see the module docs).
    pub(super) fn xpbd_step(&mut self) {
        let Some(x) = self.xpbd.as_mut() else { return };
        let (h, inv_h, n) = (x.k.h, x.k.inv_h, self.inv_mass.len());
        let colliding = !self.step_colliders.is_empty();
        if colliding {
            self.verlet_prev.hi.copy_from(&self.pos.hi);
            self.verlet_prev.lo.copy_from(&self.pos.lo);
        }
        // 1. Predict.
        for d in 0..3 {
            let gd = h * self.gravity[d];
            let (ph, pl) = (&mut self.pos.hi.c[d], &mut self.pos.lo.c[d]);
            let (vh, vl) = (&mut self.vel.hi.c[d], &mut self.vel.lo.c[d]);
            for q in 0..n {
                let (a, b) = two_sum(vh[q], vl[q] + gd * self.free[q]);
                vh[q] = a;
                vl[q] = b;
                let (c, e) = two_sum(ph[q], pl[q] + h * (a + b));
                ph[q] = c;
                pl[q] = e;
            }
        }
        // 2. Positions.
        let v = [self.vel.hi.refs(), self.vel.lo.refs()];
        let (g, acc) = (&mut x.g, &mut x.acc);
        jacobi_pass(self.simd, false, &x.k, &self.families, self.nx, self.pos.hi.refs(), self.pos.lo.refs(), v, g, acc);
        for d in 0..3 {
            let (ph, pl) = (&mut self.pos.hi.c[d], &mut self.pos.lo.c[d]);
            let (vh, vl) = (&mut self.vel.hi.c[d], &mut self.vel.lo.c[d]);
            let ad = &x.acc.c[d];
            for q in 0..n {
                let dx = ad[q] * self.inv_mass[q];
                let (a, b) = two_sum(ph[q], pl[q] + dx);
                ph[q] = a;
                pl[q] = b;
                let (c, e) = two_sum(vh[q], vl[q] + dx * inv_h);
                vh[q] = c;
                vl[q] = e;
            }
        }
        // 3. Damping.
        let v = [self.vel.hi.refs(), self.vel.lo.refs()];
        let (g, acc) = (&mut x.g, &mut x.acc);
        jacobi_pass(self.simd, true, &x.k, &self.families, self.nx, self.pos.hi.refs(), self.pos.lo.refs(), v, g, acc);
        for d in 0..3 {
            let (vh, vl) = (&mut self.vel.hi.c[d], &mut self.vel.lo.c[d]);
            let ad = &x.acc.c[d];
            for q in 0..n {
                let (c, e) = two_sum(vh[q], vl[q] + ad[q] * self.inv_mass[q]);
                vh[q] = c;
                vl[q] = e;
            }
        }
        // 4. Collision, on the path from the substep's start.
        if colliding {
            let next = &mut self.stage[self.cur ^ 1];
            let mut view =
                state_view(&mut self.pos, &mut self.vel, &mut self.sum_x, &mut self.sum_v, next, &mut self.accel);
            let prev = [self.verlet_prev.hi.refs(), self.verlet_prev.lo.refs()];
            collide_block(&mut view, prev, &self.free, &self.step_colliders);
        }
    }
}
