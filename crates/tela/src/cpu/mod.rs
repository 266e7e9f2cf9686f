//! The CPU reference solver: structure-of-arrays state, compensated (two-sum)
//! positions and velocities, one cache-friendly sweep per force evaluation,
//! split into row bands on rayon's threads for large cloths.
//!
//! Every step runs on the backend's own rayon pool, whose threads flush
//! subnormals to zero (FTZ/DAZ; see `denormals` for why): serial and parallel
//! runs stay bit for bit equal, and the caller's float environment is untouched.
//!
//! One step (docs/physics.md §2-5):
//! 1. `difference_high_parts`: snapshot the high parts, which every stage's
//!    springs read as `(hi_a - hi_b) + (lo_a - lo_b)` (fixed within a step);
//!    RK4's wavefront leaves the next step's snapshot behind it, so this only
//!    runs after something else has moved points.
//! 2. Integrate: RK4 runs four stages, each reading `x + h k` with the
//!    offset `h k` in the low part (double-buffered), as one wavefront over
//!    the rows, each stage two rows behind the one before (`wave`; four
//!    sweeps for small cloths, or bands too thin for it); symplectic Euler sweeps
//!    once; Verlet drifts, then sweeps once.
//! 3. The last sweep adds the increments with two-sum into `hi + lo` and runs
//!    the collision response on each block against every collider's pose at
//!    this step, while the block is in cache.
//! 4. The face pass of colliders with `faces = true`, in f64 over the whole
//!    cloth, and every collider's face depth for `max_face_depth_swept_m`
//!    (`faces`; docs/physics.md §9).

// SoA kernels index several arrays with one counter.
#![allow(clippy::needless_range_loop)]

mod chunks;
mod contact;
mod denormals;
mod faces;
mod forces;
mod integrate;
mod simd;
mod soa;
mod wave;
mod xpbd;

use std::any::Any;
use std::ops::Range;

pub use denormals::{flush_subnormals_on_this_thread, flushes_subnormals};
pub(crate) use simd::dispatch;
pub use simd::SimdLevel;

use chunks::Split;
use contact::{collide_general, collide_sphere, PointsMut, StepCollider};
use forces::{Band, Body, FamilyT, StageInput};
use integrate::{load_state_as_next, verlet_kick_drift, StateView, Update};
use soa::{Compensated, Soa};

use crate::colliders::{ColliderAt, ColliderFrame};
use crate::error::SolverError;
use crate::fabric::Fabric;
use crate::metrics::{self, FrameMetrics};
use crate::real::Real;
use crate::scene::{Integrator, Scene};
use crate::simulation::{Backend, BackendInfo, PointState, Precision};

/// Cloths with at least this many points run their sweeps on rayon's threads.
/// At 32 x 32 two threads ran RK4 at 30.2k steps/s against 27.9k on one
/// (medians of 8 alternated runs) and XPBD 10-30 % faster (AMD EPYC, 2 cores),
/// when both cores were free: a step joins its threads four times, so one
/// core busy with other work stalls it (`threads = 1` then runs faster).
pub const PARALLEL_POINTS: usize = 1024;
/// While a face pass runs each step (faces on a collider, or the swept face
/// depth), a step whose sweeps have less work than this, counted as points
/// times one plus the colliders (each collider's point contact is in the last
/// sweep), runs its bands one after another on one thread: the pass is serial,
/// the pool's other threads fall asleep during it, and waking them at the next
/// sweep cost more than the bands' split saved. Paper-static with faces (1,024
/// points, one collider), frame 300 on, f32: 18.0k and 12.7k steps/s on two
/// threads against 20.3k and 18.4k on one, alternated; 64 x 64 falling, 5.5k on
/// two, 5.9k on one; but 128 x 128 2.0k on two, 1.8k on one, and sphere-field
/// (2,304 points, 64 spheres) 1.8k on two, 1.2k on one (AMD EPYC, 2 cores).
/// Either way the same bits.
pub const FACE_PARALLEL_POINTS: usize = 16384;
/// Points per block of a sweep (the block's temporaries stay in L2). Each
/// block ends by handing on the forces the next one reads: with 1,024-point
/// blocks (two rows at 512 points a row) the hand-on of two whole rows copied
/// as many forces as the block computed. 4,096 measured 13-20 % faster than 1,024 at
/// 512 x 512 and 7-16 % at 128 x 128, 8,192 slower again at 512 x 512 (one
/// thread, AMD EPYC with 512 KiB of L2 a core); 32 x 32 is one block either way.
const BLOCK_POINTS: usize = 4096;
/// RK4 runs as a wavefront (`wave`) when each state array has at least this
/// many bytes: below it, the three dozen arrays fit in L2 anyway (2 MiB on the
/// Xeon measured), and four sweeps of fewer, larger blocks were 2-4 % faster
/// (32 x 32 and 64 x 64, f32); from 256 x 256 up the wavefront is 15-25 % faster.
const WAVE_BYTES: usize = 64 * 1024;

/// Tunables of the CPU backend.
#[derive(Debug, Clone, Copy)]
pub struct CpuOptions {
    /// Use rayon when the cloth has at least this many points (default:
    /// [`PARALLEL_POINTS`], or the `TELA_PARALLEL_POINTS` environment variable).
    pub parallel_points: usize,
    /// With a face pass each step, use rayon only from this much work on,
    /// points times one plus the colliders (default: [`FACE_PARALLEL_POINTS`],
    /// or `TELA_FACE_PARALLEL_POINTS`).
    pub face_parallel_points: usize,
    /// Worker threads (default: 0, one per core, or the `TELA_THREADS`
    /// environment variable). Any count gives the same results, bit for bit.
    pub threads: usize,
    /// SIMD level of the sweeps (default: the widest this CPU runs, or the
    /// `TELA_SIMD` environment variable: sse2, avx2, avx512, neon).
    pub simd: SimdLevel,
    /// Compute `max_face_depth_swept_m` at every step in the f64 backend
    /// (default: true, or the `TELA_SWEPT_FACES` environment variable: `0`
    /// off, `1` also in f32, where it costs as much as the step itself on the
    /// paper's scene); when off it is reported as NaN. The face pass of
    /// colliders with `faces = true` runs either way.
    pub swept_faces: bool,
    /// Compute it in the f32 backend too (`TELA_SWEPT_FACES=1`).
    pub swept_faces_f32: bool,
    /// Run RK4 as a wavefront on cloths big enough for it to pay (default:
    /// true, or the `TELA_WAVEFRONT` environment variable: `0` off); the same
    /// bits either way.
    pub wavefront: bool,
    /// Let the face pass skip the tests its clearance certificates show
    /// cannot find a correction (default: true, or the
    /// `TELA_FACE_CERTIFICATES` environment variable: `0` off); the same
    /// bits either way (`crate::faces`).
    pub face_certificates: bool,
}

impl Default for CpuOptions {
    fn default() -> Self {
        let env = std::env::var("TELA_PARALLEL_POINTS").ok().and_then(|s| s.parse().ok());
        let face_env = std::env::var("TELA_FACE_PARALLEL_POINTS").ok().and_then(|s| s.parse().ok());
        let threads = std::env::var("TELA_THREADS").ok().and_then(|s| s.parse().ok()).unwrap_or(0);
        let simd = match std::env::var("TELA_SIMD")
            .ok()
            .map(|s| s.parse::<SimdLevel>().and_then(|l| SimdLevel::choose(Some(l))))
        {
            Some(Ok(l)) => l,
            Some(Err(e)) => {
                eprintln!("warning: TELA_SIMD: {e}; using {}", SimdLevel::best());
                SimdLevel::best()
            }
            None => SimdLevel::best(),
        };
        let swept = std::env::var("TELA_SWEPT_FACES").ok();
        let swept_faces = swept.as_deref() != Some("0");
        let swept_faces_f32 = swept.as_deref() == Some("1");
        let wavefront = std::env::var("TELA_WAVEFRONT").ok().as_deref() != Some("0");
        let face_certificates = std::env::var("TELA_FACE_CERTIFICATES").ok().as_deref() != Some("0");
        Self {
            parallel_points: env.unwrap_or(PARALLEL_POINTS),
            face_parallel_points: face_env.unwrap_or(FACE_PARALLEL_POINTS),
            threads,
            simd,
            swept_faces,
            swept_faces_f32,
            wavefront,
            face_certificates,
        }
    }
}

/// A stage's input: low parts with the stage offset, and stage velocities.
struct StageBuffers<T> {
    lo: Soa<T>,
    v: Soa<T>,
}

/// The CPU backend in float type `T` (`f32`: two-float state; `f64`: the reference).
pub struct CpuBackend<T: Real> {
    scene: Scene,
    fabric: Fabric,
    nx: usize,
    parallel: bool,
    threads: usize,
    /// Below how much work (points times one plus the colliders) the bands run
    /// on one thread while a face pass runs each step ([`FACE_PARALLEL_POINTS`]).
    face_parallel_points: usize,
    pool: std::sync::Arc<rayon::ThreadPool>,
    simd: SimdLevel,
    block_rows: usize,
    families: Vec<FamilyT<T>>,
    bands: Vec<Band<T>>,
    /// RK4's scratch per band and stage when it runs as a wavefront (`wave`), else empty.
    wave: Vec<[Band<T>; 4]>,
    /// The largest family offset, in points.
    reach: usize,
    inv_mass: Vec<T>,
    free: Vec<T>,
    gravity: [T; 3],
    dt: T,
    pos: Compensated<T>,
    vel: Compensated<T>,
    /// The high parts of `pos` at the step's start (the last stage rewrites `pos`).
    hi0: Soa<T>,
    /// Whether `hi0` holds `pos.hi` already (after RK4's wavefront, which writes
    /// it, as long as nothing else has moved a point since).
    hi0_fresh: bool,
    /// Stage input, double-buffered: sweeps read `stage[cur]`, write the other.
    stage: [StageBuffers<T>; 2],
    cur: usize,
    /// Weighted RK4 sums of `k_x` and `k_v`.
    sum_x: Soa<T>,
    sum_v: Soa<T>,
    /// Verlet's last acceleration, reused by the next step's first half kick
    /// (kept across collision responses, as velocity Verlet in games does).
    accel: Soa<T>,
    verlet_accel_valid: bool,
    /// Verlet's positions at the step's start (it moves points before its sweep).
    verlet_prev: Compensated<T>,
    /// XPBD's constants and scratch (docs/physics.md §10), under that integrator only.
    xpbd: Option<xpbd::XpbdCpu<T>>,
    /// The colliders of the step being taken.
    step_colliders: Vec<StepCollider>,
    scratch_pos: Vec<[f64; 3]>,
    scratch_vel: Vec<[f64; 3]>,
    /// The face pass and swept face depths, set up on the first frame with a collider.
    faces: Option<Box<faces::FaceState>>,
    /// Whether `faces.swept` holds the last frame's figures (not after a reset or write).
    swept_valid: bool,
    swept_faces: bool,
    face_certificates: bool,
}

/// Builds the CPU backend for `precision` with the default options.
pub fn cpu_backend(scene: &Scene, precision: Precision) -> Box<dyn Backend> {
    cpu_backend_with(scene, precision, CpuOptions::default())
}

/// Builds the CPU backend for `precision` with `options`.
pub fn cpu_backend_with(scene: &Scene, precision: Precision, options: CpuOptions) -> Box<dyn Backend> {
    match precision {
        Precision::F32 => Box::new(CpuBackend::<f32>::new(scene, options)),
        Precision::F64 => Box::new(CpuBackend::<f64>::new(scene, options)),
    }
}

/// The whole cloth's per-point state as one splittable view.
fn state_view<'a, T: Real>(
    pos: &'a mut Compensated<T>,
    vel: &'a mut Compensated<T>,
    sum_x: &'a mut Soa<T>,
    sum_v: &'a mut Soa<T>,
    next: &'a mut StageBuffers<T>,
    cache: &'a mut Soa<T>,
) -> StateView<'a, T> {
    StateView {
        start: 0,
        pos_hi: pos.hi.muts(),
        pos_lo: pos.lo.muts(),
        vel_hi: vel.hi.muts(),
        vel_lo: vel.lo.muts(),
        sum_x: sum_x.muts(),
        sum_v: sum_v.muts(),
        next_lo: next.lo.muts(),
        next_v: next.v.muts(),
        cache: cache.muts(),
    }
}

/// What every sweep shares.
#[derive(Clone, Copy)]
struct SweepCtx<'a, T> {
    nx: usize,
    block_rows: usize,
    families: &'a [FamilyT<T>],
    input: StageInput<'a, T>,
    body: Body<'a, T>,
    update: Update<T>,
    colliders: &'a [StepCollider],
    /// Step-start positions of all points when the sweep's own block copy
    /// would be too late (Verlet).
    prev: Option<[[&'a [T]; 3]; 2]>,
    simd: SimdLevel,
    /// The phases to run: all of them, except when one is timed alone.
    phases: Phases,
}

/// The phases of a sweep, for timing them one at a time (`CpuBackend::time_phase`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Spring forces of every family (eq. 1), into the band's force buffer.
    Forces,
    /// Each point's force, summed over its springs.
    Gather,
    /// The integrator's update of each block (here RK4's last stage), which
    /// forms the accelerations from the gathered forces.
    Update,
    /// Every collider's response on each block.
    Collide,
}

impl Phase {
    /// Every phase, in sweep order.
    pub const ALL: [Phase; 4] = [Self::Forces, Self::Gather, Self::Update, Self::Collide];
    /// The phase's name in reports.
    pub fn name(self) -> &'static str {
        match self {
            Self::Forces => "forces",
            Self::Gather => "gather",
            Self::Update => "update",
            Self::Collide => "collide",
        }
    }
}

/// Which phases a sweep runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Phases(Option<Phase>);

impl Phases {
    const ALL: Phases = Phases(None);
    #[inline(always)]
    fn has(self, p: Phase) -> bool {
        self.0.is_none_or(|only| only == p)
    }
}

/// Splits the state at band boundaries and sweeps the bands in parallel.
fn sweep_bands<T: Real>(ctx: &SweepCtx<'_, T>, bands: &mut [Band<T>], state: StateView<'_, T>, parallel: bool) {
    if bands.len() == 1 {
        return sweep_band(ctx.simd, ctx, &mut bands[0], state);
    }
    let mid = bands.len() / 2;
    let at = bands[mid].rows.start * ctx.nx - state.start;
    let (a, b) = state.split_at(at);
    let (ba, bb) = bands.split_at_mut(mid);
    if parallel {
        rayon::join(|| sweep_bands(ctx, ba, a, parallel), || sweep_bands(ctx, bb, b, parallel));
    } else {
        sweep_bands(ctx, ba, a, parallel);
        sweep_bands(ctx, bb, b, parallel);
    }
}

simd::dispatch! {
    /// One band at the backend's SIMD level.
    fn sweep_band<T: Real>(ctx: &SweepCtx<'_, T>, band: &mut Band<T>, state: StateView<'_, T>) => sweep_band_body
}

/// One band, block by block: forces, gather, update, collision.
#[inline(always)]
fn sweep_band_body<T: Real>(ctx: &SweepCtx<'_, T>, band: &mut Band<T>, mut state: StateView<'_, T>) {
    let rows = band.rows.clone();
    begin_rows(ctx, band, rows.start);
    let mut j0 = rows.start;
    while j0 < rows.end {
        let j1 = (j0 + ctx.block_rows).min(rows.end);
        let mut block = state.sub(j0 * ctx.nx - state.start, (j1 - j0) * ctx.nx);
        sweep_block(ctx, band, &mut block, j0..j1);
        j0 = j1;
    }
}

/// Before rows from `start`: the forces of the two rows above, computed here
/// (a halo), or zero above the grid.
#[inline(always)]
fn begin_rows<T: Real>(ctx: &SweepCtx<'_, T>, band: &mut Band<T>, start: usize) {
    let halo = start.saturating_sub(2)..start;
    band.zero_force_rows(ctx.nx, 0..2 - halo.len());
    if !halo.is_empty() && ctx.phases.has(Phase::Forces) {
        band.spring_forces(ctx.nx, ctx.families, ctx.input, halo.clone(), 2 - halo.len());
    }
}

/// One block of rows `j` (after the rows above it): forces, gather, update,
/// collision; `block` holds the block's points of the state.
#[inline(always)]
fn sweep_block<T: Real>(ctx: &SweepCtx<'_, T>, band: &mut Band<T>, block: &mut StateView<'_, T>, j: Range<usize>) {
    let (nx, fams) = (ctx.nx, ctx.families);
    let (j0, j1) = (j.start, j.end);
    if ctx.phases.has(Phase::Forces) {
        band.spring_forces(nx, fams, ctx.input, j0..j1, 2);
    }
    let (p0, len) = (j0 * nx, (j1 - j0) * nx);
    if ctx.phases.has(Phase::Gather) {
        band.gather(fams, nx, len);
    }
    let contact = !ctx.colliders.is_empty() && ctx.update.moves_points() && ctx.phases.has(Phase::Collide);
    if contact && ctx.prev.is_none() {
        for d in 0..3 {
            band.prev_hi.c[d][..len].copy_from_slice(block.pos_hi[d]);
            band.prev_lo.c[d][..len].copy_from_slice(block.pos_lo[d]);
        }
    }
    let q0 = p0 - ctx.input.start;
    let kv = ctx.input.v.map(|c| &c[q0..q0 + len]);
    if ctx.phases.has(Phase::Update) {
        ctx.update.apply(block, band.block_accel(ctx.body, p0, len), kv);
    }
    if contact {
        let prev = match ctx.prev {
            Some([hi, lo]) => [hi.map(|c| &c[p0..p0 + len]), lo.map(|c| &c[p0..p0 + len])],
            None => [band.prev_hi.refs().map(|c| &c[..len]), band.prev_lo.refs().map(|c| &c[..len])],
        };
        collide_block(block, prev, &ctx.body.free[p0..p0 + len], ctx.colliders);
    }
    if matches!(ctx.update, Update::Rk4Finish { .. } | Update::Euler { .. }) {
        load_state_as_next(block);
    }
    band.shift_force_rows(fams, nx, j1 - j0);
}

/// Every collider in order: the paper's sphere methods on their fast path,
/// runs of the others through the general one.
fn collide_block<T: Real>(block: &mut StateView<'_, T>, prev: [[&[T]; 3]; 2], free: &[T], colliders: &[StepCollider]) {
    let mut k = 0;
    while k < colliders.len() {
        let pts = PointsMut {
            pos_hi: block.pos_hi.each_mut().map(|c| &mut **c),
            pos_lo: block.pos_lo.each_mut().map(|c| &mut **c),
            vel_hi: block.vel_hi.each_mut().map(|c| &mut **c),
            vel_lo: block.vel_lo.each_mut().map(|c| &mut **c),
        };
        if let Some(sphere) = colliders[k].as_sphere() {
            collide_sphere(pts, prev, free, sphere);
            k += 1;
        } else {
            let run = colliders[k..].iter().take_while(|c| c.as_sphere().is_none()).count();
            collide_general(pts, prev, free, &colliders[k..k + run]);
            k += run;
        }
    }
}

impl<T: Real> CpuBackend<T> {
    /// The backend for `scene`, its cloth at rest.
    pub fn new(scene: &Scene, options: CpuOptions) -> Self {
        let fabric = Fabric::from_scene(scene);
        let (nx, ny, n) = (fabric.nx, fabric.ny, fabric.points());
        let pool = denormals::pool(options.threads);
        let threads = pool.current_num_threads();
        let parallel = n >= options.parallel_points && threads > 1 && ny >= 2 * threads;
        let block_rows = BLOCK_POINTS.div_ceil(nx).max(2);
        let families: Vec<FamilyT<T>> = fabric.families.iter().map(|f| FamilyT::new(f, nx, ny)).collect();
        let nbands = if parallel { threads } else { 1 };
        let bands: Vec<Band<T>> = (0..nbands)
            .map(|b| Band::new(b * ny / nbands..(b + 1) * ny / nbands, nx, block_rows, families.len()))
            .collect();
        let rk4 = scene.solver.integrator == Integrator::Rk4;
        let big = n * std::mem::size_of::<T>() >= WAVE_BYTES;
        let wave = if rk4 && big && options.wavefront && (nbands == 1 || ny / nbands >= wave::MIN_BAND_ROWS) {
            let rows = bands.iter().map(|b| b.rows.clone());
            rows.map(|r| std::array::from_fn(|_| Band::new(r.clone(), nx, block_rows, families.len()))).collect()
        } else {
            Vec::new()
        };
        let reach = families.iter().map(|f| f.offset.unsigned_abs()).max().unwrap_or(0);
        let zeros = || StageBuffers { lo: Soa::zeros(n), v: Soa::zeros(n) };
        let inv_mass: Vec<T> = fabric.inv_mass.iter().map(|&m| T::of(m)).collect();
        let xpbd = (scene.solver.integrator == Integrator::Xpbd).then(|| {
            let rows: Vec<_> = bands.iter().map(|b| b.rows.clone()).collect();
            xpbd::XpbdCpu::new(&fabric, &families, &inv_mass, scene.step_s(), &rows, parallel)
        });
        let mut s = Self {
            nx,
            parallel,
            face_parallel_points: options.face_parallel_points,
            threads: nbands,
            pool,
            simd: options.simd,
            block_rows,
            families,
            bands,
            wave,
            reach,
            inv_mass,
            free: fabric.inv_mass.iter().map(|&m| if m > 0.0 { T::one() } else { T::zero() }).collect(),
            gravity: scene.solver.gravity_m_s2.map(T::of),
            dt: T::of(scene.solver.dt_s),
            pos: Compensated::from_f64(&fabric.rest_positions),
            vel: Compensated::from_f64(&vec![[0.0; 3]; n]),
            hi0: Soa::zeros(n),
            hi0_fresh: false,
            stage: [zeros(), zeros()],
            cur: 0,
            sum_x: Soa::zeros(n),
            sum_v: Soa::zeros(n),
            accel: Soa::zeros(n),
            verlet_accel_valid: false,
            verlet_prev: Compensated::from_f64(&fabric.rest_positions),
            xpbd,
            step_colliders: Vec::new(),
            scratch_pos: Vec::with_capacity(n),
            scratch_vel: Vec::with_capacity(n),
            faces: None,
            swept_valid: false,
            swept_faces: options.swept_faces && (T::NAME == "f64" || options.swept_faces_f32),
            face_certificates: options.face_certificates,
            fabric,
            scene: scene.clone(),
        };
        s.reset_state();
        s
    }

    /// Step 1: the high parts at the step's start, which every stage's springs read.
    fn difference_high_parts(&mut self) {
        self.hi0.copy_from(&self.pos.hi);
    }

    /// One force evaluation over the whole cloth, `update` applied per block.
    fn sweep(&mut self, update: Update<T>, collide: bool) {
        self.sweep_phases(update, collide, Phases::ALL);
    }

    fn sweep_phases(&mut self, update: Update<T>, collide: bool, phases: Phases) {
        let (cur, next) = {
            let [a, b] = &mut self.stage;
            if self.cur == 0 {
                (&*a, b)
            } else {
                (&*b, a)
            }
        };
        let verlet_prev = [self.verlet_prev.hi.refs(), self.verlet_prev.lo.refs()];
        let ctx = SweepCtx {
            nx: self.nx,
            block_rows: self.block_rows,
            families: &self.families,
            input: StageInput {
                start: 0,
                n: self.hi0.c[0].len(),
                hi: self.hi0.refs(),
                lo: cur.lo.refs(),
                v: cur.v.refs(),
            },
            body: Body { inv_mass: &self.inv_mass, free: &self.free, gravity: self.gravity },
            update,
            colliders: if collide { &self.step_colliders } else { &[] },
            prev: matches!(update, Update::VerletKick { .. }).then_some(verlet_prev),
            simd: self.simd,
            phases,
        };
        let state = state_view(&mut self.pos, &mut self.vel, &mut self.sum_x, &mut self.sum_v, next, &mut self.accel);
        sweep_bands(&ctx, &mut self.bands, state, self.parallel);
        if update.writes_next() {
            self.cur ^= 1;
        }
    }

    fn rk4_step(&mut self) {
        let dt = self.dt;
        let half = dt * T::of(0.5);
        let two = T::of(2.0);
        let updates = [
            Update::Rk4Stage { w: T::one(), h: half },
            Update::Rk4Stage { w: two, h: half },
            Update::Rk4Stage { w: two, h: dt },
            Update::Rk4Finish { w: T::one(), sixth: dt / T::of(6.0) },
        ];
        if !self.wave.is_empty() {
            return self.rk4_wave(updates);
        }
        for (s, u) in updates.into_iter().enumerate() {
            self.sweep(u, s == 3);
        }
    }

    /// The four stages as one wavefront (`wave`): the same bits as four sweeps.
    fn rk4_wave(&mut self, updates: [Update<T>; 4]) {
        let n = self.hi0.c[0].len();
        let base = SweepCtx {
            nx: self.nx,
            block_rows: self.block_rows,
            families: &self.families,
            input: StageInput { start: 0, n, hi: [&[]; 3], lo: [&[]; 3], v: [&[]; 3] },
            body: Body { inv_mass: &self.inv_mass, free: &self.free, gravity: self.gravity },
            update: updates[0],
            colliders: &[],
            prev: None,
            simd: self.simd,
            phases: Phases::ALL,
        };
        let raw = wave::Raw::of;
        let [a, b] = &mut self.stage;
        let w = wave::WaveCtx {
            base,
            ny: n / self.nx,
            reach: self.reach,
            updates,
            colliders: &self.step_colliders,
            hi0: raw(&mut self.hi0),
            stage: [[raw(&mut a.lo), raw(&mut a.v)], [raw(&mut b.lo), raw(&mut b.v)]],
            cur: self.cur,
            state: [
                raw(&mut self.pos.hi),
                raw(&mut self.pos.lo),
                raw(&mut self.vel.hi),
                raw(&mut self.vel.lo),
                raw(&mut self.sum_x),
                raw(&mut self.sum_v),
            ],
        };
        let rows: Vec<_> = self.bands.iter().map(|b| b.rows.clone()).collect();
        wave::wave_step(&w, &mut self.wave, &rows, self.parallel);
        self.hi0_fresh = true;
    }

    fn verlet_step(&mut self) {
        let (dt, half) = (self.dt, self.dt * T::of(0.5));
        if !self.verlet_accel_valid {
            self.difference_high_parts();
            self.sweep(Update::StoreAccel, false);
            self.verlet_accel_valid = true;
        }
        if !self.step_colliders.is_empty() {
            self.verlet_prev.hi.copy_from(&self.pos.hi);
            self.verlet_prev.lo.copy_from(&self.pos.lo);
        }
        let next = &mut self.stage[self.cur ^ 1];
        let view = state_view(&mut self.pos, &mut self.vel, &mut self.sum_x, &mut self.sum_v, next, &mut self.accel);
        verlet_kick_drift(view, half, dt);
        self.cur ^= 1;
        self.difference_high_parts();
        self.sweep(Update::VerletKick { half }, true);
    }

    /// Makes the state itself the current stage input.
    fn load_state_stage(&mut self) {
        // The state was written outside a step: the high parts change.
        self.hi0_fresh = false;
        let cur = &mut self.stage[self.cur];
        cur.lo.copy_from(&self.pos.lo);
        for d in 0..3 {
            let (vh, vl, sv) = (&self.vel.hi.c[d], &self.vel.lo.c[d], &mut cur.v.c[d]);
            sv.iter_mut().zip(vh.iter().zip(vl)).for_each(|(s, (&h, &l))| *s = h + l);
        }
    }

    fn step(&mut self) {
        match self.scene.solver.integrator {
            Integrator::Rk4 => {
                if !self.hi0_fresh {
                    self.difference_high_parts();
                }
                self.hi0_fresh = false;
                self.rk4_step();
            }
            Integrator::SymplecticEuler => {
                self.difference_high_parts();
                self.sweep(Update::Euler { dt: self.dt }, true);
            }
            Integrator::Verlet => self.verlet_step(),
            Integrator::Xpbd => self.xpbd_step(),
        }
    }

    /// The SIMD level the sweeps run at.
    pub fn simd(&self) -> SimdLevel {
        self.simd
    }

    /// Runs `phase` alone over the whole cloth on the calling thread (its bands
    /// one after another), as the last sweep of an RK4 step does it, against
    /// the colliders of the last step: for timing the phases one by one
    /// (`cargo bench`; call [`flush_subnormals_on_this_thread`] first, as the
    /// pool's threads do). It leaves the state meaningless:
    /// [`Backend::reset`] or [`Backend::write_points`] after it.
    pub fn time_phase(&mut self, phase: Phase) {
        let update = Update::Rk4Finish { w: T::one(), sixth: self.dt / T::of(6.0) };
        let parallel = std::mem::replace(&mut self.parallel, false);
        self.hi0_fresh = false;
        self.sweep_phases(update, true, Phases(Some(phase)));
        self.parallel = parallel;
    }

    /// Subnormal values anywhere in the backend's arrays: state, stage
    /// inputs, sums and every band's scratch (0 when subnormals are flushed).
    pub fn subnormals(&self) -> usize {
        let state = [&self.pos.hi, &self.pos.lo, &self.vel.hi, &self.vel.lo, &self.sum_x, &self.sum_v, &self.accel];
        let stages = self.stage.iter().flat_map(|s| [&s.lo, &s.v]);
        let bands = self.bands.iter().chain(self.wave.iter().flatten()).flat_map(|b| b.scratch());
        state
            .into_iter()
            .chain(stages)
            .chain(bands)
            .flat_map(|s| s.c.iter().flatten())
            .filter(|x| x.is_subnormal())
            .count()
    }

    /// Rest positions, zero velocity, no integrator memory.
    fn reset_state(&mut self) {
        self.swept_valid = false;
        self.pos = Compensated::from_f64(&self.fabric.rest_positions);
        self.vel = Compensated::from_f64(&vec![[0.0; 3]; self.fabric.points()]);
        self.after_state_write();
        self.verlet_accel_valid = false;
    }

    /// Clears the sums and makes the state the next stage's input.
    fn after_state_write(&mut self) {
        for s in [&mut self.sum_x, &mut self.sum_v] {
            s.fill_zero();
        }
        self.load_state_stage();
    }
}

/// [`CpuBackend::load_state_stage`] for the points in `written` alone, and
/// `hi0` for them if it is fresh. After an RK4 step the stage input (and a
/// fresh `hi0`) already hold the state everywhere: a run resumed from a
/// checkpoint, which reloads all of it, is the same run bit for bit.
fn reload_points<T: Real>(
    stage: &mut StageBuffers<T>,
    mut hi0: Option<&mut Soa<T>>,
    pos: &Compensated<T>,
    vel: &Compensated<T>,
    written: &[u32],
) {
    for &i in written {
        let i = i as usize;
        for d in 0..3 {
            stage.lo.c[d][i] = pos.lo.c[d][i];
            stage.v.c[d][i] = vel.hi.c[d][i] + vel.lo.c[d][i];
            if let Some(h) = hi0.as_deref_mut() {
                h.c[d][i] = pos.hi.c[d][i];
            }
        }
    }
}

fn soa_rows<T: Real>(s: &Soa<T>) -> Vec<[f64; 3]> {
    (0..s.c[0].len()).map(|p| std::array::from_fn(|d| s.c[d][p].f64())).collect()
}

fn soa_of<T: Real>(rows: &[[f64; 3]]) -> Soa<T> {
    Soa { c: std::array::from_fn(|d| rows.iter().map(|r| T::of(r[d])).collect()) }
}

impl<T: Real> Backend for CpuBackend<T> {
    fn info(&self) -> BackendInfo {
        BackendInfo {
            backend: "cpu".into(),
            precision: if T::NAME == "f64" { Precision::F64 } else { Precision::F32 },
            threads: self.threads,
            device: format!("{} [simd {}]", cpu_name(), self.simd),
        }
    }

    fn step_frame(&mut self, colliders: &[ColliderFrame]) -> Result<(), SolverError> {
        let substeps = self.scene.substeps();
        let dt = self.scene.step_s();
        // On the pool's threads, which flush subnormals (see `denormals`).
        let pool = self.pool.clone();
        let need = self.swept_faces || colliders.iter().any(|c| c.contact.faces);
        if need && !colliders.is_empty() && self.faces.is_none() {
            let state = faces::FaceState::new(&self.fabric, self.swept_faces, self.face_certificates, self.simd);
            self.faces = Some(Box::new(state));
        }
        if let Some(f) = &mut self.faces {
            f.swept.clear();
            f.swept.resize(colliders.len(), 0.0);
            f.begin_frame();
        }
        let parallel = self.parallel;
        let work = self.fabric.points().saturating_mul(1 + colliders.len());
        self.parallel &= !(need && !colliders.is_empty() && work < self.face_parallel_points);
        pool.install(|| {
            for s in 1..=substeps {
                self.step_colliders.clear();
                self.step_colliders.extend(colliders.iter().map(|c| StepCollider::new(c, s, substeps, dt)));
                if let (Some(f), false) = (&mut self.faces, colliders.is_empty()) {
                    f.before_step(&self.pos, &self.step_colliders);
                }
                self.step();
                if let (Some(f), false) = (&mut self.faces, colliders.is_empty()) {
                    if f.after_step(&mut self.pos, &mut self.vel, &self.step_colliders) {
                        if self.scene.solver.integrator == Integrator::Rk4 {
                            let hi0 = self.hi0_fresh.then_some(&mut self.hi0);
                            reload_points(&mut self.stage[self.cur], hi0, &self.pos, &self.vel, f.written());
                        } else {
                            self.load_state_stage();
                        }
                    }
                }
            }
        });
        self.parallel = parallel;
        self.swept_valid = true;
        Ok(())
    }

    fn reset(&mut self) -> Result<(), SolverError> {
        self.reset_state();
        Ok(())
    }

    fn read_points(&mut self) -> Result<PointState, SolverError> {
        Ok(PointState {
            pos_hi: soa_rows(&self.pos.hi),
            pos_lo: soa_rows(&self.pos.lo),
            vel_hi: soa_rows(&self.vel.hi),
            vel_lo: soa_rows(&self.vel.lo),
            verlet_accel: self.verlet_accel_valid.then(|| soa_rows(&self.accel)),
        })
    }

    fn write_points(&mut self, s: &PointState) -> Result<(), SolverError> {
        self.swept_valid = false;
        self.pos = Compensated { hi: soa_of(&s.pos_hi), lo: soa_of(&s.pos_lo) };
        self.vel = Compensated { hi: soa_of(&s.vel_hi), lo: soa_of(&s.vel_lo) };
        match &s.verlet_accel {
            Some(a) => {
                self.accel = soa_of(a);
                self.verlet_accel_valid = true;
            }
            None => {
                self.accel.fill_zero();
                self.verlet_accel_valid = false;
            }
        }
        self.after_state_write();
        Ok(())
    }

    fn metrics(&mut self, colliders: &[ColliderAt]) -> Result<FrameMetrics, SolverError> {
        self.pos.to_f64(&mut self.scratch_pos);
        self.vel.to_f64(&mut self.scratch_vel);
        let mut m = metrics::compute(
            &self.fabric,
            self.scene.solver.gravity_m_s2,
            &self.scratch_pos,
            &self.scratch_vel,
            colliders,
        );
        // The swept depth of the frame just run; before any frame (or after a
        // write), the state itself is the only step there is.
        let swept = self.faces.as_ref().filter(|_| self.swept_valid).map(|f| &f.swept[..]).unwrap_or(&[]);
        let per: Vec<_> = m
            .colliders
            .iter()
            .enumerate()
            .map(|(k, c)| {
                let s = if self.swept_faces {
                    swept.get(k).copied().unwrap_or(0.0).max(c.max_face_depth_m)
                } else {
                    f64::NAN
                };
                metrics::ContactFigures { max_face_depth_swept_m: s, ..*c }
            })
            .collect();
        m.set_contacts(per);
        Ok(m)
    }

    fn positions(&mut self) -> Result<Vec<[f64; 3]>, SolverError> {
        let mut out = Vec::new();
        self.pos.to_f64(&mut out);
        Ok(out)
    }

    fn velocities(&mut self) -> Result<Vec<[f64; 3]>, SolverError> {
        let mut out = Vec::new();
        self.vel.to_f64(&mut out);
        Ok(out)
    }

    fn as_any(&self) -> &dyn Any {
        self
    }
}

/// The CPU's model name, for reports.
pub fn cpu_name() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string())
}
