//! The CPU reference solver: structure-of-arrays state, compensated (two-sum)
//! positions and velocities, rayon row tasks for large cloths.
//!
//! One step (SPEC §3, §4):
//! 1. Keep the step's start positions (the ray-sphere response needs them).
//! 2. Integrate: RK4 evaluates [`accumulate_spring_forces`] four times, each
//!    stage reading `x + h k` with the offset `h k` in the low part; symplectic
//!    Euler and Verlet once each.
//! 3. Add the increments with two-sum into `hi + lo`.
//! 4. `collide_sphere`: points inside `R = r + o` get the scene's response
//!    against the sphere's position at the end of this step.

// SoA kernels index several arrays with one counter.
#![allow(clippy::needless_range_loop)]

mod chunks;
mod forces;
mod soa;

use chunks::{for_chunks, view, Split};
use forces::{accumulate_spring_forces, pad, Body, FamilyT, Grid, StageInput};
use soa::{Compensated, Soa};

use crate::collide::{radius_offset, respond, SphereTrack};
use crate::error::SolverError;
use crate::fabric::Fabric;
use crate::metrics::{self, FrameMetrics, SphereAt};
use crate::real::{two_sum, Real, V3};
use crate::scene::{Integrator, Response, Scene};
use crate::solver::{Precision, Solver, SolverInfo};

/// Cloths with at least this many points run their passes on rayon's threads.
pub const PARALLEL_POINTS: usize = 8192;
/// Points per parallel task at the least.
const GRAIN_POINTS: usize = 512;

view!(UpdateView { pos_hi, pos_lo, vel_hi, vel_lo, sum_x, sum_v, stage_lo, stage_v });
view!(CollideView { pos_hi, pos_lo, vel_hi, vel_lo });

/// Tunables of the CPU backend.
#[derive(Debug, Clone, Copy)]
pub struct CpuOptions {
    /// Use rayon when the cloth has at least this many points (default: [`PARALLEL_POINTS`]).
    pub parallel_points: usize,
}

impl Default for CpuOptions {
    fn default() -> Self {
        let parallel_points =
            std::env::var("TELA_PARALLEL_POINTS").ok().and_then(|s| s.parse().ok()).unwrap_or(PARALLEL_POINTS);
        Self { parallel_points }
    }
}

pub struct CpuSolver<T: Real> {
    scene: Scene,
    fabric: Fabric,
    response: Response,
    grid: Grid,
    families: Vec<FamilyT<T>>,
    inv_mass: Vec<T>,
    free: Vec<T>,
    gravity: [T; 3],
    dt: T,
    pos: Compensated<T>,
    vel: Compensated<T>,
    /// Position at the start of the step.
    prev: Compensated<T>,
    /// Low part of the stage position (`lo + h k_x`) and stage velocity.
    stage_lo: Soa<T>,
    stage_v: Soa<T>,
    /// Weighted RK4 sums of `k_x` and `k_v`.
    sum_x: Soa<T>,
    sum_v: Soa<T>,
    accel: Soa<T>,
    family_force: Vec<Soa<T>>,
    /// Verlet reuses the last step's acceleration (kept across collision
    /// responses, as velocity Verlet in games does: the damping term of a
    /// point just reflected is one step stale).
    verlet_accel_valid: bool,
    sphere: Option<SphereTrack>,
    sphere_start: Option<SphereTrack>,
    frame: u64,
    steps: u64,
    scratch_pos: Vec<[f64; 3]>,
    scratch_vel: Vec<[f64; 3]>,
}

/// Builds the CPU solver for `precision`.
pub fn cpu_solver(scene: &Scene, precision: Precision) -> Box<dyn Solver + Send> {
    match precision {
        Precision::F32 => Box::new(CpuSolver::<f32>::new(scene, CpuOptions::default())),
        Precision::F64 => Box::new(CpuSolver::<f64>::new(scene, CpuOptions::default())),
    }
}

/// The sphere of a scene with its radius offset resolved (SPEC §4).
pub fn sphere_track(scene: &Scene, fabric: &Fabric) -> Option<SphereTrack> {
    scene.sphere.as_ref().map(|s| {
        let o = if scene.collision.radius_offset { radius_offset(s.radius_m, fabric.structural_rest_m()) } else { 0.0 };
        SphereTrack::new(s, o)
    })
}

impl<T: Real> CpuSolver<T> {
    pub fn new(scene: &Scene, options: CpuOptions) -> Self {
        let fabric = Fabric::from_scene(scene);
        let (nx, ny, n) = (fabric.nx, fabric.ny, fabric.points());
        let parallel = n >= options.parallel_points && rayon::current_num_threads() > 1;
        let grid = Grid { nx, ny, parallel, grain_rows: GRAIN_POINTS.div_ceil(nx).max(1) };
        let families = fabric.families.iter().map(|f| FamilyT::new(f, nx, ny)).collect();
        let sphere = sphere_track(scene, &fabric);
        let mut s = Self {
            response: scene.collision.response,
            grid,
            families,
            inv_mass: fabric.inv_mass.iter().map(|&m| T::of(m)).collect(),
            free: fabric.inv_mass.iter().map(|&m| if m > 0.0 { T::one() } else { T::zero() }).collect(),
            gravity: scene.solver.gravity_m_s2.map(T::of),
            dt: T::of(scene.solver.dt_s),
            pos: Compensated::from_f64(&fabric.rest_positions),
            vel: Compensated::from_f64(&vec![[0.0; 3]; n]),
            prev: Compensated::from_f64(&fabric.rest_positions),
            stage_lo: Soa::zeros(n),
            stage_v: Soa::zeros(n),
            sum_x: Soa::zeros(n),
            sum_v: Soa::zeros(n),
            accel: Soa::zeros(n),
            family_force: fabric.families.iter().map(|_| Soa::zeros(n + pad(nx))).collect(),
            verlet_accel_valid: false,
            sphere_start: sphere.clone(),
            sphere,
            frame: 0,
            steps: 0,
            scratch_pos: Vec::with_capacity(n),
            scratch_vel: Vec::with_capacity(n),
            fabric,
            scene: scene.clone(),
        };
        s.reset();
        s
    }

    /// Acceleration at (`pos.hi`, `stage_lo`, `stage_v`) into `accel`;
    /// `fresh_hi` when `pos.hi` changed since the last call.
    fn evaluate(&mut self, fresh_hi: bool) {
        let input = StageInput { hi: self.pos.hi.refs(), lo: self.stage_lo.refs(), v: self.stage_v.refs(), fresh_hi };
        accumulate_spring_forces(
            &self.grid,
            &mut self.families,
            &mut self.family_force,
            input,
            Body { inv_mass: &self.inv_mass, free: &self.free, gravity: self.gravity },
            &mut self.accel,
        );
    }

    /// Runs `f` on each chunk of the per-point state with the matching slice of `accel`.
    fn per_point(&mut self, f: impl Fn(UpdateView<'_, T>, [&[T]; 3]) + Sync) {
        let (nx, grain, parallel) = (self.grid.nx, self.grid.grain_rows * self.grid.nx, self.grid.parallel);
        let view = UpdateView {
            start: 0,
            pos_hi: self.pos.hi.muts(),
            pos_lo: self.pos.lo.muts(),
            vel_hi: self.vel.hi.muts(),
            vel_lo: self.vel.lo.muts(),
            sum_x: self.sum_x.muts(),
            sum_v: self.sum_v.muts(),
            stage_lo: self.stage_lo.muts(),
            stage_v: self.stage_v.muts(),
        };
        let accel = self.accel.refs();
        for_chunks(view, nx, grain, parallel, &|v: UpdateView<'_, T>| {
            let (p0, len) = (v.start, v.len());
            f(v, accel.map(|c| &c[p0..p0 + len]));
        });
    }

    /// Stage 1 input: the state itself.
    fn load_state_stage(&mut self) {
        self.stage_lo.copy_from(&self.pos.lo);
        for d in 0..3 {
            let (vh, vl, sv) = (&self.vel.hi.c[d], &self.vel.lo.c[d], &mut self.stage_v.c[d]);
            sv.iter_mut().zip(vh.iter().zip(vl)).for_each(|(s, (&h, &l))| *s = h + l);
        }
    }

    fn rk4_step(&mut self) {
        let dt = self.dt;
        let half = dt * T::of(0.5);
        let weights = [T::one(), T::of(2.0), T::of(2.0), T::one()];
        let next_h = [half, half, dt, T::zero()];
        self.load_state_stage();
        for stage in 0..4 {
            self.evaluate(stage == 0);
            let (w, h, last) = (weights[stage], next_h[stage], stage == 3);
            let sixth = dt / T::of(6.0);
            self.per_point(|v, a| if last { rk4_finish(v, a, w, sixth) } else { rk4_next_stage(v, a, w, h) });
        }
    }

    fn symplectic_euler_step(&mut self) {
        let dt = self.dt;
        self.load_state_stage();
        self.evaluate(true);
        self.per_point(|v, a| kick_drift(v, a, dt, dt, false));
    }

    fn verlet_step(&mut self) {
        let dt = self.dt;
        let half = dt * T::of(0.5);
        if !self.verlet_accel_valid {
            self.load_state_stage();
            self.evaluate(true);
        }
        // Half kick and drift; the stage input becomes (x1, v_half + dt/2 a): with
        // a velocity-dependent force, evaluating at v_half alone is first order.
        self.per_point(|v, a| kick_drift(v, a, half, dt, true));
        self.evaluate(true);
        self.per_point(|v, a| kick(v, a, half));
        self.verlet_accel_valid = true;
    }

    /// Applies the response to every free point inside `R` of the sphere at `center`.
    fn collide_sphere(&mut self, center: [f64; 3], big_r: f64) {
        let (c, big_r) = (center, big_r);
        let response = self.response;
        let (prev_hi, prev_lo, free) = (self.prev.hi.refs(), self.prev.lo.refs(), &self.free[..]);
        let view = CollideView {
            start: 0,
            pos_hi: self.pos.hi.muts(),
            pos_lo: self.pos.lo.muts(),
            vel_hi: self.vel.hi.muts(),
            vel_lo: self.vel.lo.muts(),
        };
        let (nx, grain, parallel) = (self.grid.nx, self.grid.grain_rows * self.grid.nx, self.grid.parallel);
        let prev = [prev_hi, prev_lo];
        for_chunks(view, nx, grain, parallel, &|v: CollideView<'_, T>| {
            collide_chunk(v, prev, free, c, big_r, response)
        });
    }

    fn step(&mut self, center: Option<([f64; 3], f64)>) {
        if center.is_some() && self.response == Response::RaySphere {
            self.prev.hi.copy_from(&self.pos.hi);
            self.prev.lo.copy_from(&self.pos.lo);
        }
        match self.scene.solver.integrator {
            Integrator::Rk4 => self.rk4_step(),
            Integrator::SymplecticEuler => self.symplectic_euler_step(),
            Integrator::Verlet => self.verlet_step(),
        }
        if let Some((c, big_r)) = center {
            self.collide_sphere(c, big_r);
        }
        self.steps += 1;
    }
}

/// RK4 stages 1-3: add `w k` to the sums and form the next stage's input
/// `(lo + h k_x, v + h k_v)`, the offset kept in the low part.
#[inline(never)]
fn rk4_next_stage<T: Real>(v: UpdateView<'_, T>, a: [&[T]; 3], w: T, h: T) {
    let n = a[0].len();
    for d in 0..3 {
        let (ka, pl, vh, vl) = (&a[d][..n], &v.pos_lo[d][..n], &v.vel_hi[d][..n], &v.vel_lo[d][..n]);
        let (sx, sv, sl, kx) =
            (&mut v.sum_x[d][..n], &mut v.sum_v[d][..n], &mut v.stage_lo[d][..n], &mut v.stage_v[d][..n]);
        for q in 0..n {
            sx[q] = sx[q] + w * kx[q];
            sv[q] = sv[q] + w * ka[q];
            sl[q] = pl[q] + h * kx[q];
            kx[q] = vh[q] + (vl[q] + h * ka[q]);
        }
    }
}

/// RK4 stage 4: `x += dt/6 (k1 + 2 k2 + 2 k3 + k4)` and the same for `v`, by two-sum.
#[inline(never)]
fn rk4_finish<T: Real>(v: UpdateView<'_, T>, a: [&[T]; 3], w: T, sixth: T) {
    let n = a[0].len();
    for d in 0..3 {
        let (ka, kx) = (&a[d][..n], &v.stage_v[d][..n]);
        let (ph, pl, vh, vl) =
            (&mut v.pos_hi[d][..n], &mut v.pos_lo[d][..n], &mut v.vel_hi[d][..n], &mut v.vel_lo[d][..n]);
        let (sx, sv) = (&mut v.sum_x[d][..n], &mut v.sum_v[d][..n]);
        for q in 0..n {
            let (h, l) = two_sum(ph[q], pl[q] + sixth * (sx[q] + w * kx[q]));
            ph[q] = h;
            pl[q] = l;
            let (h, l) = two_sum(vh[q], vl[q] + sixth * (sv[q] + w * ka[q]));
            vh[q] = h;
            vl[q] = l;
            sx[q] = T::zero();
            sv[q] = T::zero();
        }
    }
}

/// `v += kick a; x += drift v`, by two-sum; with `stage`, the next force
/// evaluation's input becomes `(x, v + kick a)`.
#[inline(never)]
fn kick_drift<T: Real>(v: UpdateView<'_, T>, a: [&[T]; 3], kick: T, drift: T, stage: bool) {
    let n = a[0].len();
    for d in 0..3 {
        let ka = &a[d][..n];
        let (ph, pl, vh, vl) =
            (&mut v.pos_hi[d][..n], &mut v.pos_lo[d][..n], &mut v.vel_hi[d][..n], &mut v.vel_lo[d][..n]);
        let (sl, sv) = (&mut v.stage_lo[d][..n], &mut v.stage_v[d][..n]);
        for q in 0..n {
            let (h, l) = two_sum(vh[q], vl[q] + kick * ka[q]);
            vh[q] = h;
            vl[q] = l;
            let (h2, l2) = two_sum(ph[q], pl[q] + drift * (h + l));
            ph[q] = h2;
            pl[q] = l2;
            if stage {
                sl[q] = l2;
                // Predicted end-of-step velocity, so damping stays second order.
                sv[q] = (h + l) + kick * ka[q];
            }
        }
    }
}

/// `v += kick a`, by two-sum.
#[inline(never)]
fn kick<T: Real>(v: UpdateView<'_, T>, a: [&[T]; 3], kick: T) {
    let n = a[0].len();
    for d in 0..3 {
        let ka = &a[d][..n];
        let (vh, vl) = (&mut v.vel_hi[d][..n], &mut v.vel_lo[d][..n]);
        for q in 0..n {
            let (h, l) = two_sum(vh[q], vl[q] + kick * ka[q]);
            vh[q] = h;
            vl[q] = l;
        }
    }
}

/// Points per block of the collision pre-test.
const BLOCK: usize = 16;

/// `collide_sphere` for one chunk: a branch-free pre-test per block of points
/// in `T` (with a margin), then detection and response in f64 for the few
/// points near the surface. The contact decides, point by point, whether a
/// trajectory is bent: doing it in f64 keeps an f32 run's contacts those of
/// the f64 reference, where f32 rounding (1.5e-8 m at r = 0.3) would flip them.
#[inline(never)]
fn collide_chunk<T: Real>(
    v: CollideView<'_, T>,
    prev: [[&[T]; 3]; 2],
    free: &[T],
    c: [f64; 3],
    big_r: f64,
    response: Response,
) {
    let (p0, len) = (v.start, v.len());
    let CollideView { pos_hi, pos_lo, vel_hi, vel_lo, .. } = v;
    let ct = c.map(T::of);
    let margin = T::of(big_r * big_r * (1.0 + 1e-5));
    let rel64 = |hi: [&[T]; 3], lo: [&[T]; 3], i: usize| {
        V3::new(
            (hi[0][i].f64() - c[0]) + lo[0][i].f64(),
            (hi[1][i].f64() - c[1]) + lo[1][i].f64(),
            (hi[2][i].f64() - c[2]) + lo[2][i].f64(),
        )
    };
    let split = |x: f64| {
        let h = T::of(x);
        (h, T::of(x - h.f64()))
    };
    for b0 in (0..len).step_by(BLOCK) {
        let b1 = (b0 + BLOCK).min(len);
        let (hx, hy, hz) = (&pos_hi[0][b0..b1], &pos_hi[1][b0..b1], &pos_hi[2][b0..b1]);
        let (lx, ly, lz) = (&pos_lo[0][b0..b1], &pos_lo[1][b0..b1], &pos_lo[2][b0..b1]);
        let mut near = 0u32;
        for q in 0..b1 - b0 {
            let (x, y, z) = ((hx[q] - ct[0]) + lx[q], (hy[q] - ct[1]) + ly[q], (hz[q] - ct[2]) + lz[q]);
            near += u32::from(x * x + y * y + z * z < margin);
        }
        if near == 0 {
            continue;
        }
        for q in b0..b1 {
            let g = p0 + q;
            if free[g] == T::zero() {
                continue;
            }
            let p = rel64([&*pos_hi[0], &*pos_hi[1], &*pos_hi[2]], [&*pos_lo[0], &*pos_lo[1], &*pos_lo[2]], q);
            let vel = V3::new(
                vel_hi[0][q].f64() + vel_lo[0][q].f64(),
                vel_hi[1][q].f64() + vel_lo[1][q].f64(),
                vel_hi[2][q].f64() + vel_lo[2][q].f64(),
            );
            let Some(contact) = respond(response, rel64(prev[0], prev[1], g), p, vel, big_r) else {
                continue;
            };
            if let Some(m) = contact.moved_to {
                for (d, md) in [m.x, m.y, m.z].into_iter().enumerate() {
                    (pos_hi[d][q], pos_lo[d][q]) = split(c[d] + md);
                }
            }
            for (d, vd) in [contact.velocity.x, contact.velocity.y, contact.velocity.z].into_iter().enumerate() {
                (vel_hi[d][q], vel_lo[d][q]) = split(vd);
            }
        }
    }
}

impl<T: Real> Solver for CpuSolver<T> {
    fn info(&self) -> SolverInfo {
        SolverInfo {
            backend: "cpu".into(),
            precision: if T::NAME == "f64" { Precision::F64 } else { Precision::F32 },
            integrator: self.scene.solver.integrator,
            response: self.response,
            threads: if self.grid.parallel { rayon::current_num_threads() } else { 1 },
            device: cpu_name(),
        }
    }
    fn scene(&self) -> &Scene {
        &self.scene
    }
    fn fabric(&self) -> &Fabric {
        &self.fabric
    }
    fn frame(&self) -> u64 {
        self.frame
    }
    fn time_s(&self) -> f64 {
        self.steps as f64 * self.scene.solver.dt_s
    }

    fn step_frame(&mut self) -> Result<(), SolverError> {
        let substeps = self.scene.substeps();
        let track = self.sphere.clone();
        let end = track.as_ref().map(|t| t.frame_end());
        for s in 1..=substeps {
            let at = track.as_ref().zip(end).map(|(t, e)| (t.center_at(e, s, substeps), t.collision_radius()));
            self.step(at);
        }
        if let Some(t) = &mut self.sphere {
            t.finish_frame();
        }
        self.frame += 1;
        Ok(())
    }

    fn metrics(&mut self) -> Result<FrameMetrics, SolverError> {
        self.pos.to_f64(&mut self.scratch_pos);
        self.vel.to_f64(&mut self.scratch_vel);
        // Metrics are of the frame just finished: the sphere where it stood at its end.
        let sphere = self.sphere.as_ref().map(|t| SphereAt { center: t.center, radius: t.radius });
        let mut m = metrics::compute(
            &self.fabric,
            self.scene.solver.gravity_m_s2,
            &self.scratch_pos,
            &self.scratch_vel,
            sphere,
        );
        m.frame = self.frame;
        m.time_s = self.time_s();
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

    fn sphere(&self) -> Option<SphereTrack> {
        self.sphere.clone()
    }

    fn set_response(&mut self, response: Response) {
        self.response = response;
    }

    fn set_sphere_center(&mut self, center: [f64; 3]) {
        if let Some(t) = &mut self.sphere {
            t.set_center(center);
        }
    }

    fn reset(&mut self) {
        self.pos = Compensated::from_f64(&self.fabric.rest_positions);
        self.vel = Compensated::from_f64(&vec![[0.0; 3]; self.fabric.points()]);
        for s in [&mut self.sum_x, &mut self.sum_v, &mut self.accel, &mut self.stage_lo, &mut self.stage_v] {
            s.fill_zero();
        }
        self.family_force.iter_mut().for_each(Soa::fill_zero);
        self.sphere = self.sphere_start.clone();
        self.verlet_accel_valid = false;
        self.frame = 0;
        self.steps = 0;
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
