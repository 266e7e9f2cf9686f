//! RK4's four stages in one pass over the rows (temporal, or wavefront,
//! blocking): each band is swept block by block with stage `s + 1` trailing
//! stage `s` by two rows, the springs' reach, so that all four stages use a
//! row while it is in cache, where four sweeps each streamed the whole cloth.
//!
//! Stage `s` reads stage buffer `(cur + s) % 2` and writes the other, as the
//! four sweeps do, and each stage has its own force scratch (with its halo):
//! every point sees the same operations in the same order, so the same bits.
//! The lag is enough: stage `s + 1` runs rows `j0..j1` only once stage `s`
//! has written rows `..j1 + 2` (a spring of row `j` reads rows `j..j + 2`),
//! and it writes the buffer that stage `s` reads only at rows below `j1`,
//! which stage `s`, already at `j1 + 2` or below, never reads again (it keeps
//! the forces of the two rows above its next block in its own scratch).
//!
//! Bands run on their threads at the same time; by a seam between two bands,
//! stage `s` needs the other band's stage `s - 1`. So:
//! 1. Each band runs stage `s` on its rows less `2 s` at each seam: that
//!    reads only the band's own stage outputs, and stage 0's input, and it
//!    writes no row that the other band reads (checked in `seam_ranges`).
//! 2. Then, at each seam `m`, one thread runs stages 1, 2, 3 in turn on rows
//!    `m - 2 s..m + 2 s`; seams are at least [`MIN_BAND_ROWS`] apart.
//!
//! The last stage also leaves the next step's snapshot of the high parts
//! (`hi0`) behind it, row by row once its own springs are through with them:
//! in step 1 except the 8 rows each side of a seam, which step 2's springs
//! still read, and those at the end of step 2.
//!
//! Safe Rust cannot lend one thread rows of a buffer whose other rows another
//! thread writes while the slices index the whole grid, so the stage
//! buffers and the state are shared as raw pointers ([`Raw`]) and each block
//! takes slices of exactly the points it reads and writes.

use std::ops::Range;

use super::forces::{Band, StageInput};
use super::integrate::StateView;
use super::integrate::Update;
use super::simd;
use super::soa::Soa;
use super::{begin_rows, sweep_block, SweepCtx};
use crate::real::Real;

/// Bands need this many rows for the wavefront (with at most `2 x 3` rows of
/// each band left to a seam, the seams' rows stay disjoint).
pub const MIN_BAND_ROWS: usize = 16;

/// The three components of an SoA array, shared by the threads of one step.
#[derive(Clone, Copy)]
pub struct Raw<T> {
    p: [*mut T; 3],
    n: usize,
}

// SAFETY: dereferenced only through `get` and `get_mut`, whose callers keep
// the points one thread writes apart from those any other thread touches.
unsafe impl<T: Send> Send for Raw<T> {}
unsafe impl<T: Sync> Sync for Raw<T> {}

impl<T> Raw<T> {
    /// `s`'s arrays, which must not move or be used otherwise while this is in use.
    pub fn of(s: &mut Soa<T>) -> Self {
        Self { n: s.c[0].len(), p: s.c.each_mut().map(|c| c.as_mut_ptr()) }
    }

    /// Points `r`.
    /// # Safety
    /// Nobody writes them while the slices live.
    #[inline(always)]
    unsafe fn get<'a>(self, r: Range<usize>) -> [&'a [T]; 3] {
        assert!(r.start <= r.end && r.end <= self.n);
        // SAFETY: in bounds; the caller rules out writers.
        self.p.map(|p| unsafe { std::slice::from_raw_parts(p.add(r.start), r.len()) })
    }

    /// Points `r`, mutably.
    /// # Safety
    /// Nobody else reads or writes them while the slices live.
    #[inline(always)]
    unsafe fn get_mut<'a>(self, r: Range<usize>) -> [&'a mut [T]; 3] {
        assert!(r.start <= r.end && r.end <= self.n);
        // SAFETY: in bounds; the caller rules out any other access.
        self.p.map(|p| unsafe { std::slice::from_raw_parts_mut(p.add(r.start), r.len()) })
    }
}

/// One RK4 step's shared context.
pub struct WaveCtx<'a, T> {
    /// What every stage shares (its input and update are set per stage).
    pub base: SweepCtx<'a, T>,
    pub ny: usize,
    /// How far a spring reaches, in points (the largest family offset).
    pub reach: usize,
    pub updates: [Update<T>; 4],
    /// The last stage's colliders.
    pub colliders: &'a [super::StepCollider],
    /// The high parts at the step's start; the last stage writes the step's
    /// end into each block once its own springs have read them, so that the
    /// next step starts with them (read only by the springs, which the rows
    /// behind the last stage are through with).
    pub hi0: Raw<T>,
    /// Stage buffers `[lo, v]`; stage `s` reads `stage[(cur + s) % 2]`.
    pub stage: [[Raw<T>; 2]; 2],
    pub cur: usize,
    /// pos_hi, pos_lo, vel_hi, vel_lo, sum_x, sum_v.
    pub state: [Raw<T>; 6],
}

// SAFETY: the raw arrays are `Sync` (see `Raw`); everything else is shared references.
unsafe impl<T: Sync> Sync for WaveCtx<'_, T> {}

impl<'a, T: Real> WaveCtx<'a, T> {
    /// The points that springs of first-point rows `rows` read.
    #[inline(always)]
    fn input_points(&self, rows: Range<usize>) -> Range<usize> {
        let nx = self.base.nx;
        rows.start * nx..(rows.end * nx + self.reach).min(self.ny * nx)
    }

    /// Stage `s`'s context, its input points `pts`.
    /// # Safety
    /// Nobody writes stage `s`'s input at `pts` meanwhile.
    #[inline(always)]
    unsafe fn stage_ctx(&self, s: usize, pts: Range<usize>) -> SweepCtx<'a, T> {
        let [lo, v] = self.stage[(self.cur + s) % 2];
        SweepCtx {
            input: StageInput {
                start: pts.start,
                n: self.ny * self.base.nx,
                // SAFETY: the caller's.
                hi: unsafe { self.hi0.get(pts.clone()) },
                lo: unsafe { lo.get(pts.clone()) },
                v: unsafe { v.get(pts) },
            },
            update: self.updates[s],
            colliders: if s == 3 { self.colliders } else { &[] },
            ..self.base
        }
    }

    /// Stage `s` on rows `rows`, with its halo first when `begin`; the last
    /// stage then stores the rows' high parts that lie in `hi0_rows`.
    /// # Safety
    /// Stage `s - 1` has written rows `..rows.end + 2` (all of them at the
    /// grid's end), and no other thread touches the rows' state or stage `s`'s
    /// output there, or its input at `input_points(rows)` (and two rows above
    /// when `begin`); nobody else touches `hi0` at the rows stored, nor reads
    /// them later in this step.
    #[inline(always)]
    unsafe fn run(&self, s: usize, band: &mut Band<T>, rows: Range<usize>, begin: bool, hi0_rows: &Range<usize>) {
        let nx = self.base.nx;
        if begin {
            let halo = rows.start.saturating_sub(2)..rows.start;
            // SAFETY: the caller's.
            let ctx = unsafe { self.stage_ctx(s, self.input_points(halo)) };
            begin_rows(&ctx, band, rows.start);
        }
        let pts = rows.start * nx..rows.end * nx;
        let [lo, v] = self.stage[(self.cur + s + 1) % 2];
        let [ph, pl, vh, vl, sx, sv] = self.state;
        // SAFETY: the caller's; the arrays are distinct, so are the slices.
        let mut block = unsafe {
            StateView {
                start: pts.start,
                pos_hi: ph.get_mut(pts.clone()),
                pos_lo: pl.get_mut(pts.clone()),
                vel_hi: vh.get_mut(pts.clone()),
                vel_lo: vl.get_mut(pts.clone()),
                sum_x: sx.get_mut(pts.clone()),
                sum_v: sv.get_mut(pts.clone()),
                next_lo: lo.get_mut(pts.clone()),
                next_v: v.get_mut(pts.clone()),
                cache: [&mut [], &mut [], &mut []],
            }
        };
        {
            // SAFETY: the caller's.
            let ctx = unsafe { self.stage_ctx(s, self.input_points(rows.clone())) };
            sweep_block(&ctx, band, &mut block, rows.clone());
        }
        if s == 3 {
            let keep = rows.start.max(hi0_rows.start)..rows.end.min(hi0_rows.end);
            // SAFETY: the caller's; the block's own springs are done with
            // these rows (`ctx` is gone).
            unsafe { self.store_hi0(keep) };
        }
    }

    /// The state's high parts at rows `rows` into `hi0`, for the next step.
    /// # Safety
    /// Nobody reads or writes the rows' `hi0` or writes their `pos_hi` meanwhile.
    #[inline(always)]
    unsafe fn store_hi0(&self, rows: Range<usize>) {
        if rows.start >= rows.end {
            return;
        }
        let pts = rows.start * self.base.nx..rows.end * self.base.nx;
        // SAFETY: the caller's.
        let (hi0, hi) = unsafe { (self.hi0.get_mut(pts.clone()), self.state[0].get(pts)) };
        for d in 0..3 {
            hi0[d].copy_from_slice(hi[d]);
        }
    }
}

/// Stage `s`'s rows in band `rows` in step 1: all of them at the grid's edges,
/// `2 s` fewer at each seam.
///
/// Band `b` writes stage `s`'s output at rows `..e - 2 s` and reads stage
/// `s`'s input at rows `..e - 2 s + 2`; band `b + 1` reads stage `s`'s input
/// from `e + 2 s - 2` and writes stage `s`'s output from `e + 2 s`. A buffer
/// is the output of stages `s` and `s + 2` and the input of `s + 1` and
/// `s + 3`: the rows one band writes stop at or before those the other reads,
/// on both sides of the seam (`e - 2 s <= e + 2 (s + 1) - 2`, and
/// `e - 2 (s + 1) + 2 <= e + 2 s`). The rows of the state and the sums that a
/// band touches are its own.
///
/// The fifth range: the rows whose high parts the band stores into `hi0` in
/// step 1, all but the 8 by a seam, which step 2's springs read there.
pub fn seam_ranges(rows: &Range<usize>, ny: usize) -> [Range<usize>; 5] {
    std::array::from_fn(|s| {
        let start = if rows.start == 0 { 0 } else { rows.start + 2 * s };
        let end = if rows.end == ny { ny } else { rows.end - 2 * s };
        start..end
    })
}

simd::dispatch! {
    /// Step 1 on one band at the backend's SIMD level.
    fn wave_band<T: Real>(w: &WaveCtx<'_, T>, bands: &mut [Band<T>; 4], ranges: &[Range<usize>; 5]) => wave_band_body
}

simd::dispatch! {
    /// Step 2 on the seam at row `m`.
    fn wave_seam<T: Real>(w: &WaveCtx<'_, T>, bands: &mut [Band<T>; 4], m: usize) => wave_seam_body
}

/// The four stages on `ranges`, each as far as the stage before it allows.
#[inline(always)]
fn wave_band_body<T: Real>(w: &WaveCtx<'_, T>, bands: &mut [Band<T>; 4], ranges: &[Range<usize>; 5]) {
    let block = w.base.block_rows;
    let hi0_rows = &ranges[4];
    let mut done: [usize; 4] = std::array::from_fn(|s| ranges[s].start);
    loop {
        let mut moved = false;
        for s in 0..4 {
            let r = &ranges[s];
            let ready = match s {
                0 => r.end,
                _ if done[s - 1] == w.ny => w.ny,
                _ => done[s - 1].saturating_sub(2),
            }
            .min(r.end);
            if ready > done[s] {
                let j1 = (done[s] + block).min(ready);
                // SAFETY: stage `s - 1` is at `j1 + 2` (or done at the grid's
                // end), stage `s + 1` behind `done[s] - 2`, which keeps their
                // writes from the rows stage `s` reads (module doc); other
                // bands keep off these rows (`seam_ranges`).
                unsafe { w.run(s, &mut bands[s], done[s]..j1, done[s] == r.start, hi0_rows) };
                done[s] = j1;
                moved = true;
            }
        }
        if (0..4).all(|s| done[s] >= ranges[s].end) {
            break;
        }
        assert!(moved, "wavefront stalled");
    }
}

/// Stages 1, 2, 3 in turn on rows `m - 2 s..m + 2 s` around the seam at row `m`.
#[inline(always)]
fn wave_seam_body<T: Real>(w: &WaveCtx<'_, T>, bands: &mut [Band<T>; 4], m: usize) {
    for s in 1..4 {
        let r = m - 2 * s..m + 2 * s;
        let mut j0 = r.start;
        while j0 < r.end {
            let j1 = (j0 + w.base.block_rows).min(r.end);
            // SAFETY: step 1 is done on every band; stage `s - 1` has run on
            // rows `m - 2 s + 2..m + 2 s - 2` here and on the rest in step 1;
            // another seam `m'` touches only rows `m' - 8..m' + 8`, disjoint
            // from `m - 8..m + 8` (`MIN_BAND_ROWS`).
            unsafe { w.run(s, &mut bands[s], j0..j1, j0 == r.start, &r) };
            j0 = j1;
        }
    }
    // SAFETY: the strips are done; these rows are this seam's (`seam_ranges`).
    unsafe {
        w.store_hi0(m - 8..m - 6);
        w.store_hi0(m + 6..m + 8);
    }
}

/// One RK4 step: step 1 on every band, then step 2 on every seam.
pub fn wave_step<T: Real>(w: &WaveCtx<'_, T>, scratch: &mut [[Band<T>; 4]], rows: &[Range<usize>], parallel: bool) {
    let simd = w.base.simd;
    each_band(scratch, rows, parallel, &|b, r| wave_band(simd, w, b, &seam_ranges(r, w.ny)));
    if rows.len() > 1 {
        each_band(&mut scratch[1..], &rows[1..], parallel, &|b, r| wave_seam(simd, w, b, r.start));
    }
}

/// `f` on every band's scratch and rows, on rayon's threads when `parallel`.
fn each_band<T: Real, F>(scratch: &mut [[Band<T>; 4]], rows: &[Range<usize>], parallel: bool, f: &F)
where
    F: Fn(&mut [Band<T>; 4], &Range<usize>) + Sync,
{
    if scratch.len() == 1 {
        return f(&mut scratch[0], &rows[0]);
    }
    let mid = scratch.len() / 2;
    let (sa, sb) = scratch.split_at_mut(mid);
    let (ra, rb) = rows.split_at(mid);
    if parallel {
        rayon::join(|| each_band(sa, ra, parallel, f), || each_band(sb, rb, parallel, f));
    } else {
        each_band(sa, ra, parallel, f);
        each_band(sb, rb, parallel, f);
    }
}
