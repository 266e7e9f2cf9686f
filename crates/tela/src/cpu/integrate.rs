//! The integrators' per-point updates, applied to one block of points while
//! its accelerations are in cache. All additions into the state use two-sum.

use super::chunks::view;
use super::forces::BlockAccel;
use crate::real::{two_sum, Real};

view!(StateView { pos_hi, pos_lo, vel_hi, vel_lo, sum_x, sum_v, next_lo, next_v, cache });

/// What a sweep does with each block's accelerations `a`.
#[derive(Debug, Clone, Copy)]
pub enum Update<T> {
    /// RK4 stages 1-3: add `w k` to the sums and form the next stage's input
    /// `(lo + h k_x, v + h k_v)`, the offset kept in the low part.
    Rk4Stage { w: T, h: T },
    /// RK4 stage 4: `x += dt/6 (k1 + 2 k2 + 2 k3 + k4)`, the same for `v`.
    Rk4Finish { w: T, sixth: T },
    /// Symplectic Euler: `v += dt a; x += dt v`.
    Euler { dt: T },
    /// Verlet's closing half kick `v += dt/2 a`, keeping `a` for the next step.
    VerletKick { half: T },
    /// Only keep `a` (Verlet's first step).
    StoreAccel,
}

impl<T: Real> Update<T> {
    /// Whether the update moves points (then the collision response follows).
    pub fn moves_points(&self) -> bool {
        matches!(self, Self::Rk4Finish { .. } | Self::Euler { .. } | Self::VerletKick { .. })
    }
    /// Whether the block's next-stage input is written (the stage buffers swap).
    pub fn writes_next(&self) -> bool {
        matches!(self, Self::Rk4Stage { .. } | Self::Rk4Finish { .. } | Self::Euler { .. })
    }

    /// Runs on a block; `kv` is the current stage velocity of the block.
    #[inline(always)]
    pub fn apply(&self, v: &mut StateView<'_, T>, a: BlockAccel<'_, T>, kv: [&[T]; 3]) {
        let n = a.len();
        for d in 0..3 {
            let (ka, kx) = (a.component(d), &kv[d][..n]);
            match *self {
                Self::Rk4Stage { w, h } => {
                    let (pl, vh, vl) = (&v.pos_lo[d][..n], &v.vel_hi[d][..n], &v.vel_lo[d][..n]);
                    let (sx, sv) = (&mut v.sum_x[d][..n], &mut v.sum_v[d][..n]);
                    let (nl, nv) = (&mut v.next_lo[d][..n], &mut v.next_v[d][..n]);
                    for q in 0..n {
                        sx[q] = sx[q] + w * kx[q];
                        let a = ka(q);
                        sv[q] = sv[q] + w * a;
                        nl[q] = pl[q] + h * kx[q];
                        nv[q] = vh[q] + (vl[q] + h * a);
                    }
                }
                Self::Rk4Finish { w, sixth } => {
                    let (ph, pl) = (&mut v.pos_hi[d][..n], &mut v.pos_lo[d][..n]);
                    let (vh, vl) = (&mut v.vel_hi[d][..n], &mut v.vel_lo[d][..n]);
                    let (sx, sv) = (&mut v.sum_x[d][..n], &mut v.sum_v[d][..n]);
                    for q in 0..n {
                        let (h, l) = two_sum(ph[q], pl[q] + sixth * (sx[q] + w * kx[q]));
                        ph[q] = h;
                        pl[q] = l;
                        let (h, l) = two_sum(vh[q], vl[q] + sixth * (sv[q] + w * ka(q)));
                        vh[q] = h;
                        vl[q] = l;
                        sx[q] = T::zero();
                        sv[q] = T::zero();
                    }
                }
                Self::Euler { dt } => {
                    let (ph, pl) = (&mut v.pos_hi[d][..n], &mut v.pos_lo[d][..n]);
                    let (vh, vl) = (&mut v.vel_hi[d][..n], &mut v.vel_lo[d][..n]);
                    for q in 0..n {
                        let (h, l) = two_sum(vh[q], vl[q] + dt * ka(q));
                        vh[q] = h;
                        vl[q] = l;
                        let (h2, l2) = two_sum(ph[q], pl[q] + dt * (h + l));
                        ph[q] = h2;
                        pl[q] = l2;
                    }
                }
                Self::VerletKick { half } => {
                    let (vh, vl) = (&mut v.vel_hi[d][..n], &mut v.vel_lo[d][..n]);
                    let cache = &mut v.cache[d][..n];
                    for q in 0..n {
                        let a = ka(q);
                        let (h, l) = two_sum(vh[q], vl[q] + half * a);
                        vh[q] = h;
                        vl[q] = l;
                        cache[q] = a;
                    }
                }
                Self::StoreAccel => {
                    let cache = &mut v.cache[d][..n];
                    for q in 0..n {
                        cache[q] = ka(q);
                    }
                }
            }
        }
    }
}

/// After a step's last update (and collision): the next step starts from the state.
#[inline(always)]
pub fn load_state_as_next<T: Real>(v: &mut StateView<'_, T>) {
    for d in 0..3 {
        v.next_lo[d].copy_from_slice(v.pos_lo[d]);
        let (vh, vl, nv) = (&*v.vel_hi[d], &*v.vel_lo[d], &mut *v.next_v[d]);
        nv.iter_mut().zip(vh.iter().zip(vl)).for_each(|(s, (&h, &l))| *s = h + l);
    }
}

/// Verlet's half kick and drift from the kept acceleration; the next force
/// evaluation reads `(x1, v_half + dt/2 a)`: with a velocity-dependent force,
/// evaluating at `v_half` alone would be first order.
pub fn verlet_kick_drift<T: Real>(v: StateView<'_, T>, half: T, dt: T) {
    let n = v.cache[0].len();
    for d in 0..3 {
        let ka = &v.cache[d][..n];
        let (ph, pl) = (&mut v.pos_hi[d][..n], &mut v.pos_lo[d][..n]);
        let (vh, vl) = (&mut v.vel_hi[d][..n], &mut v.vel_lo[d][..n]);
        let (nl, nv) = (&mut v.next_lo[d][..n], &mut v.next_v[d][..n]);
        for q in 0..n {
            let (h, l) = two_sum(vh[q], vl[q] + half * ka[q]);
            vh[q] = h;
            vl[q] = l;
            let (h2, l2) = two_sum(ph[q], pl[q] + dt * (h + l));
            ph[q] = h2;
            pl[q] = l2;
            nl[q] = l2;
            nv[q] = (h + l) + half * ka[q];
        }
    }
}
