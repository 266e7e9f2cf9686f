//! The face pass on the CPU backend (docs/physics.md §9; the algorithm is in
//! `crate::faces`): after each step's point response, in f64, converted from
//! and back to the backend's two-float state; and the swept face depth of
//! every collider at every step.

use glam::DVec3;

use super::contact::StepCollider;
use super::simd::{dispatch, SimdLevel};
use super::soa::Compensated;
use crate::fabric::Fabric;
use crate::face_sweep::Coords;
use crate::faces::FacePass;
use crate::real::Real;

/// What the face pass keeps between steps: set up once, on the first frame with a collider.
pub struct FaceState {
    pass: FacePass,
    /// Positions at the step's start, after it, and velocities after it, in f64.
    x0: Coords,
    x: Coords,
    v: Vec<DVec3>,
    /// Inverse-mass weights: 1 free, 0 pinned (every free point has the same mass).
    w: Vec<f64>,
    /// Per collider, the deepest face so far in this frame, in m.
    pub swept: Vec<f64>,
    /// Whether to compute `swept`.
    track: bool,
    /// Whether `x` holds the state as the last `after_step` left it; within a
    /// frame the next step starts there, so `before_step` takes it instead of
    /// reading the state again.
    x_is_state: bool,
    /// The vertices the last step's passes wrote to the state (some twice).
    written: Vec<u32>,
    /// The SIMD level of the per vertex loops.
    simd: SimdLevel,
}

#[inline(always)]
fn read_all<T: Real>(c: &Compensated<T>, out: &mut Coords) {
    for ((o, hi), lo) in out.c.iter_mut().zip(&c.hi.c).zip(&c.lo.c) {
        for ((o, &h), &l) in o.iter_mut().zip(hi.iter()).zip(lo.iter()) {
            *o = h.f64() + l.f64();
        }
    }
}

dispatch!(
    /// The state's positions in f64, as wide as the SIMD level allows.
    fn read<T: Real>(c: &Compensated<T>, out: &mut Coords) => read_all
);

fn read_one<T: Real>(c: &Compensated<T>, i: usize) -> DVec3 {
    DVec3::new(
        c.hi.c[0][i].f64() + c.lo.c[0][i].f64(),
        c.hi.c[1][i].f64() + c.lo.c[1][i].f64(),
        c.hi.c[2][i].f64() + c.lo.c[2][i].f64(),
    )
}

fn write<T: Real>(c: &mut Compensated<T>, i: usize, x: DVec3) {
    for d in 0..3 {
        let h = T::of(x[d]);
        c.hi.c[d][i] = h;
        c.lo.c[d][i] = T::of(x[d] - h.f64());
    }
}

impl FaceState {
    /// `track`: compute `swept`; `certificates`: let the pass keep them
    /// (`crate::faces`); `simd`: the level its per vertex sweep runs at.
    pub fn new(fabric: &Fabric, track: bool, certificates: bool, simd: SimdLevel) -> Self {
        let n = fabric.points();
        let mut pass = FacePass::new(fabric);
        pass.set_certificates(certificates);
        pass.set_simd(simd);
        Self {
            simd,
            pass,
            x0: Coords::zeros(n),
            x: Coords::zeros(n),
            v: vec![DVec3::ZERO; n],
            w: fabric.inv_mass.iter().map(|&m| if m > 0.0 { 1.0 } else { 0.0 }).collect(),
            swept: Vec::new(),
            track,
            x_is_state: false,
            written: Vec::new(),
        }
    }

    /// The points the last [`FaceState::after_step`] wrote to the state.
    pub fn written(&self) -> &[u32] {
        &self.written
    }

    /// Before a frame: the state may have been written since the last step.
    pub fn begin_frame(&mut self) {
        self.x_is_state = false;
    }

    /// Before a step: its start positions, if a collider has faces on.
    pub fn before_step<T: Real>(&mut self, pos: &Compensated<T>, colliders: &[StepCollider]) {
        if colliders.iter().any(|c| c.frame.contact.faces) {
            if self.x_is_state {
                std::mem::swap(&mut self.x0, &mut self.x);
            } else {
                read(self.simd, pos, &mut self.x0);
            }
        }
        self.x_is_state = false;
    }

    /// After a step: the face pass of every collider with faces on, in order,
    /// then every collider's face depth. Returns whether a point moved (the
    /// caller then reloads its stage input from the state, for the
    /// [`FaceState::written`] points at least).
    pub fn after_step<T: Real>(
        &mut self,
        pos: &mut Compensated<T>,
        vel: &mut Compensated<T>,
        colliders: &[StepCollider],
    ) -> bool {
        self.written.clear();
        let faces = colliders.iter().any(|c| c.frame.contact.faces);
        if !faces && !self.track {
            return false;
        }
        read(self.simd, pos, &mut self.x);
        self.pass.begin_step(faces.then_some(&self.x0), &self.x);
        let mut changed = false;
        for (slot, c) in colliders.iter().enumerate().filter(|(_, c)| c.frame.contact.faces) {
            let moved = self.pass.find_in_step(slot, &c.frame.shape, &c.start, &c.end, &self.x0, &self.x, &self.w);
            if moved == 0 {
                continue;
            }
            changed = true;
            // Velocities only where step 5 needs them, as the state holds them.
            for &i in self.pass.moved_vertices() {
                self.v[i as usize] = read_one(vel, i as usize);
            }
            self.pass.respond(&c.frame, &c.start, &c.end, c.dt, &mut self.x, &mut self.v);
            for &i in self.pass.moved_vertices() {
                let i = i as usize;
                write(pos, i, self.x.get(i));
                write(vel, i, self.v[i]);
            }
            self.written.extend_from_slice(self.pass.moved_vertices());
        }
        if self.track {
            self.swept.resize(colliders.len(), 0.0);
            for (k, c) in colliders.iter().enumerate() {
                let d = self.pass.max_depth_in_step(&c.frame.shape, &c.end, &self.x);
                self.swept[k] = self.swept[k].max(d);
            }
        }
        // What the state now holds: the two-float rounding of the pass's values.
        for &i in &self.written {
            self.x.set(i as usize, read_one(pos, i as usize));
        }
        self.x_is_state = true;
        changed
    }
}
