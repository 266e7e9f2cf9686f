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

mod chunks;
mod forces;
mod soa;

use chunks::{for_chunks, view, Split};
use forces::{accumulate_spring_forces, FamilyT, Grid, StageInput, PAD};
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
const GRAIN_POINTS: usize = 4096;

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
        Self { parallel_points: PARALLEL_POINTS }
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
            family_force: fabric.families.iter().map(|_| Soa::zeros(n + 2 * PAD)).collect(),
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

    /// Acceleration at (`pos.hi`, `stage_lo`, `stage_v`) into `accel`.
    fn evaluate(&mut self) {
        let input = StageInput { hi: self.pos.hi.refs(), lo: self.stage_lo.refs(), v: self.stage_v.refs() };
        accumulate_spring_forces(
            &self.grid,
            &self.families,
            &mut self.family_force,
            input,
            &self.inv_mass,
            self.gravity,
            &self.free,
            &mut self.accel,
        );
    }

    /// Runs `f(view, d, q)` for every point `q` of every chunk and component `d`.
    fn per_point(&mut self, f: impl Fn(&mut UpdateView<'_, T>, &[&[T]; 3], usize, usize) + Sync) {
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
        for_chunks(view, nx, grain, parallel, &|mut v: UpdateView<'_, T>| {
            let (p0, len) = (v.start, v.len());
            let a: [&[T]; 3] = accel.map(|c| &c[p0..p0 + len]);
            for d in 0..3 {
                for q in 0..len {
                    f(&mut v, &a, d, q);
                }
            }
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
            self.evaluate();
            let (w, h, last) = (weights[stage], next_h[stage], stage == 3);
            let sixth = dt / T::of(6.0);
            self.per_point(|v, a, d, q| {
                let kx = v.stage_v[d][q];
                let ka = a[d][q];
                let sx = v.sum_x[d][q] + w * kx;
                let sv = v.sum_v[d][q] + w * ka;
                if last {
                    let (ph, pl) = two_sum(v.pos_hi[d][q], v.pos_lo[d][q] + sixth * sx);
                    v.pos_hi[d][q] = ph;
                    v.pos_lo[d][q] = pl;
                    let (vh, vl) = two_sum(v.vel_hi[d][q], v.vel_lo[d][q] + sixth * sv);
                    v.vel_hi[d][q] = vh;
                    v.vel_lo[d][q] = vl;
                    v.sum_x[d][q] = T::zero();
                    v.sum_v[d][q] = T::zero();
                } else {
                    v.sum_x[d][q] = sx;
                    v.sum_v[d][q] = sv;
                    v.stage_lo[d][q] = v.pos_lo[d][q] + h * kx;
                    v.stage_v[d][q] = v.vel_hi[d][q] + (v.vel_lo[d][q] + h * ka);
                }
            });
        }
    }

    fn symplectic_euler_step(&mut self) {
        let dt = self.dt;
        self.load_state_stage();
        self.evaluate();
        self.per_point(|v, a, d, q| {
            let (vh, vl) = two_sum(v.vel_hi[d][q], v.vel_lo[d][q] + dt * a[d][q]);
            v.vel_hi[d][q] = vh;
            v.vel_lo[d][q] = vl;
            let (ph, pl) = two_sum(v.pos_hi[d][q], v.pos_lo[d][q] + dt * (vh + vl));
            v.pos_hi[d][q] = ph;
            v.pos_lo[d][q] = pl;
        });
    }

    fn verlet_step(&mut self) {
        let dt = self.dt;
        let half = dt * T::of(0.5);
        if !self.verlet_accel_valid {
            self.load_state_stage();
            self.evaluate();
        }
        // Half kick and drift; the stage input becomes (x1, v_half).
        self.per_point(|v, a, d, q| {
            let (vh, vl) = two_sum(v.vel_hi[d][q], v.vel_lo[d][q] + half * a[d][q]);
            v.vel_hi[d][q] = vh;
            v.vel_lo[d][q] = vl;
            let (ph, pl) = two_sum(v.pos_hi[d][q], v.pos_lo[d][q] + dt * (vh + vl));
            v.pos_hi[d][q] = ph;
            v.pos_lo[d][q] = pl;
            v.stage_lo[d][q] = pl;
            v.stage_v[d][q] = vh + vl;
        });
        self.evaluate();
        self.per_point(|v, a, d, q| {
            let (vh, vl) = two_sum(v.vel_hi[d][q], v.vel_lo[d][q] + half * a[d][q]);
            v.vel_hi[d][q] = vh;
            v.vel_lo[d][q] = vl;
        });
        self.verlet_accel_valid = true;
    }

    /// Applies the response to every free point inside `R` of the sphere at `center`.
    fn collide_sphere(&mut self, center: [f64; 3], big_r: f64) {
        let c = V3::<T>::of(center);
        let big_r = T::of(big_r);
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
        for_chunks(view, nx, grain, parallel, &|v: CollideView<'_, T>| {
            let (p0, len) = (v.start, v.len());
            let CollideView { pos_hi, pos_lo, vel_hi, vel_lo, .. } = v;
            for q in 0..len {
                let g = p0 + q;
                let rel = |hi: [&[T]; 3], lo: [&[T]; 3], i: usize| {
                    V3::new((hi[0][i] - c.x) + lo[0][i], (hi[1][i] - c.y) + lo[1][i], (hi[2][i] - c.z) + lo[2][i])
                };
                let p = V3::new(
                    (pos_hi[0][q] - c.x) + pos_lo[0][q],
                    (pos_hi[1][q] - c.y) + pos_lo[1][q],
                    (pos_hi[2][q] - c.z) + pos_lo[2][q],
                );
                if !(p.dot(p) < big_r * big_r) || free[g] == T::zero() {
                    continue;
                }
                let vel = V3::new(vel_hi[0][q] + vel_lo[0][q], vel_hi[1][q] + vel_lo[1][q], vel_hi[2][q] + vel_lo[2][q]);
                let p_start = rel(prev_hi, prev_lo, g);
                if let Some(contact) = respond(response, p_start, p, vel, big_r) {
                    if let Some(m) = contact.moved_to {
                        for (d, (cd, md)) in [(c.x, m.x), (c.y, m.y), (c.z, m.z)].into_iter().enumerate() {
                            let (h, l) = two_sum(cd, md);
                            pos_hi[d][q] = h;
                            pos_lo[d][q] = l;
                        }
                    }
                    for (d, vd) in [contact.velocity.x, contact.velocity.y, contact.velocity.z].into_iter().enumerate() {
                        vel_hi[d][q] = vd;
                        vel_lo[d][q] = T::zero();
                    }
                }
            }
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
        let mut m = metrics::compute(&self.fabric, self.scene.solver.gravity_m_s2, &self.scratch_pos, &self.scratch_vel, sphere);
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
        .and_then(|s| s.lines().find(|l| l.starts_with("model name")).map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string()))
        .unwrap_or_else(|| std::env::consts::ARCH.to_string())
}
