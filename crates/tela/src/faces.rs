//! Face-aware contact (docs/physics.md §9): after the point response of a
//! step, every cloth triangle that reaches inside a collider with
//! `faces = true`, or passed through it during the step, is pushed back out.
//!
//! The scheme is Jacobi with a per-vertex gather, so that a GPU runs the same
//! steps without atomics and gets the same result in any order: every triangle
//! computes its correction from the same positions, then every vertex combines
//! the corrections of its triangles in a fixed order. All in f64, in the
//! collider's frame, as `project` does for points (docs/physics.md §5).
//!
//! For one collider and one step, with `S`, `E` its poses at the step's start
//! and end, `x0` the positions at the step's start, `x` those after the point
//! response, `w_i` = 1 for a free point and 0 for a pinned one:
//!
//! 1. Local frames: `a_i = S^-1 x0_i` (start), `p_i = E^-1 x_i` (end). The
//!    triangle moves from `T0 = (a_i, a_j, a_k)` to `T1 = (p_i, p_j, p_k)`
//!    relative to the collider. Triangles are the fabric's (two per cell,
//!    [`crate::Fabric::triangles`]), in that order.
//! 2. Each triangle computes a correction, from the current `p` only:
//!    1. Deepest point: [`Shape::triangle_deepest`] gives the depth `d`
//!       (`-sdf`, true surface) of the triangle's deepest point and its
//!       barycentric weights `b`. The contact normal `n` there is
//!       `Shape::normal`; where it is undefined (a point within 1e-12 m of a
//!       sphere's centre or a capsule's axis: [`Shape::core_distance`]) it is
//!       the triangle's normal, turned against the triangle's mean motion
//!       `sum (p - a) / 3` (or toward the triangle's centroid if it did not move).
//!    2. Continuous case, first iteration only: with `D = max |p - a|` over
//!       the triangle's vertices and `h` the collider's thickness
//!       ([`face_thickness`]: 2 r for a sphere or capsule, the smallest half
//!       extent of a box, infinite for a plane), `N = ceil(4 D / h)` samples
//!       ([`face_samples`], at most [`MAX_FACE_SAMPLES`]). If `N >= 2` and
//!       `T0` is outside (`d(T0) <= 0`), test `T(t) = T0 + (T1 - T0) t` at
//!       `t = 1/N, 2/N, ..., 1`: between two samples no point of the triangle
//!       moves more than `h / 4` relative to the collider, so no sample
//!       interval lets the triangle cross the collider unseen. At the first
//!       sample inside, bisect [`FACE_BISECTIONS`] times between it and the
//!       sample before for the entry time `t_e` (its outside end). There the
//!       triangle's deepest point `y_e` (weights `b`, depth `d_e <= 0`) lies
//!       on the surface, with normal `n = normal(y_e)`; the end triangle's
//!       point with the same weights, `y1 = sum b p`, goes out to the
//!       tangent plane there: `d = n . (z_e - y1) + skin(y_e)` with
//!       `z_e = y_e + n d_e` the surface point and `skin` that of 2.3. The
//!       face is carried ahead of the collider, as `project` carries a
//!       point. No sample inside: no correction. `T0` inside, or `N = 1`:
//!       the closest-point push of 2.3.
//!    3. Closest-point push: `d` from 2.1 on `T1`, plus the skin
//!       `skin(y) = 2^-21 |y| + SKIN_M` at the deepest point `y` ([`face_skin`]),
//!       if `d > 0`. The skin is the GPU's (faces.wgsl), and it leaves a face
//!       it pushes out that far outside, so that a resting face does not sink
//!       back in by a rounding's worth at the next step, and its clearance
//!       certificate (below) outlasts the few steps after a push: on
//!       paper-static draped over its sphere (r = 0.3 m: a skin of 1.4e-7 m),
//!       frames 480-500, 59 triangles a step needed a correction with
//!       `SKIN_M` (1e-12 m) alone and 5 with this skin.
//!    4. PBD point-triangle weights: `s = d / sum_j w_j b_j^2` and vertex `i`
//!       of the triangle moves by `w_i b_i s n` (the deepest point moves by
//!       exactly `d n`). A triangle with `d <= 0`, or no free weight, has none.
//! 3. Gather, per vertex: among its triangles' corrections (triangles in
//!    increasing order), the one of largest magnitude (a strictly larger one
//!    replaces the one kept), so every triangle gets at least the push it
//!    asked for; `p_i` moves by it, and the vertex keeps its normal `n`.
//! 4. Repeat 2-3 at most [`FACE_ITERATIONS`] times. An iteration in which no
//!    triangle has a correction changes nothing, so stopping early (the CPU)
//!    and running all of them (a GPU) give the same bits.
//! 5. Every vertex that moved: `x_i = E p_i`, and its velocity gets the point
//!    response's treatment ([`crate::contact_velocity`]: restitution and
//!    friction on the velocity relative to the collider's velocity
//!    `(E p_i - S p_i) / dt` at the contact) with the normal `E n` it kept.
//!
//! Colliders with `faces = true` are handled in the scene's order, after
//! every collider's point response of the step. The CPU does only work that
//! can find a correction, so the result is that of every triangle:
//! - it skips tiles of 4 x 4 cells whose bounding box misses the collider's
//!   swept bound (one box per tile and step, of the start positions and every
//!   position the step's face passes leave, shared by the colliders);
//! - in step 2 it skips a triangle with a vertex whose signed distance, less
//!   its motion, is at least the triangle's longest edge (the sdf is
//!   1-Lipschitz), and, for a capsule, one whose plane has both ends of the
//!   axis on one side, farther than the radius, or for a sphere whose plane
//!   is farther than the radius from its centre ([`Shape::triangle_clearance`]);
//! - in step 2's first iteration it skips a triangle that an earlier step
//!   showed to be clear of the surface by more than its vertices can have
//!   moved relative to the collider since (a clearance certificate, below);
//! - after the first iteration it tests only the triangles around a vertex
//!   that moved in the iteration before (any other has the inputs with which
//!   it had no correction), and step 3 visits only the vertices of triangles
//!   with a correction.
//!
//! Clearance certificates, per collider: when step 2 finds a triangle's end
//! triangle `T1` clear of the surface by `m` (its depth `-m` from 2.1, or the
//! bound `sdf - D - longest edge` that let it skip 2.1), less a rounding
//! margin of 1e-8 of the coordinates' size, the triangle keeps `m` as what is
//! left. Each step then takes from it a bound on how far its vertices can
//! have moved relative to the collider since the test before, each distance
//! bounded by [`reach`](crate::face_sweep::reach) (half the 1-norm plus half the largest component: at
//! least the distance, in any frame, since a rotation keeps distances): per
//! vertex, in world space, `|x0 - y| + |x - x0|` with `y` its position after
//! the last step's point response (so the face corrections made after a
//! test, and any change of the state between steps, count), plus the
//! collider's translation since its last pose, `|E - E'| + |S - E'|` (`E'`
//! the end pose of the step before); while the collider turns, nothing is
//! skipped. A collider seeing
//! positions that earlier colliders of the step corrected adds those
//! corrections at both ends. While what is left stays positive, every point of
//! every position 2.2 or 2.3 would test is closer than `m` to `T1`, so outside
//! (the sdf is 1-Lipschitz): no correction, as the test would find; an
//! iteration after the first likewise skips a triangle certified this step
//! whose vertices the corrections moved less than what it has left. A tile
//! all of whose triangles are certified keeps the least of their clearances
//! as its own, and while that outlasts the largest motion bound of its
//! vertices (plus the collider's translation) the whole tile is skipped
//! without looking at its triangles; its triangles then have at least what
//! the tile has left. A step
//! in which the collider's pass did not see the triangle (its tile culled,
//! the pass not run, another shape) voids its certificate.
//!
//! Where that bound has run out, a kept plane may still hold: a test that
//! finds `T1` clear also keeps a plane that separates it from the (convex)
//! shape, the normal `u` of the triangle's plane where 2.3's plane test
//! decided, or the shape's normal at the triangle's point nearest to it
//! where 2.1 did, with the shape's support `h` along `u` (`max u . z` over
//! its points). While the collider has not turned since, a triangle each of
//! whose vertices lies beyond that plane at the step's start and end
//! (`u . a_i` and `u . p_i` greater than `h` by more than the margin) has
//! every point of every position 2.2 and 2.3 would test beyond it too, so
//! outside: no correction, and its distance beyond the plane is its new
//! clearance. A face sliding along a sphere stays beyond the tangent plane
//! of its test for many steps after its motion bound has used up its
//! clearance. The CPU computes a vertex's step 1 only when a test needs it.
//!
//! The swept figure `max_face_depth_swept_m` (docs/physics.md §6) is the
//! largest [`Shape::triangle_depth`] of each step's end triangles against
//! the step's end pose, over the frame's steps ([`FacePass::max_depth`]).

use glam::DVec3;

use crate::colliders::{contact_velocity, ColliderFrame, Pose, SKIN_M};
use crate::cpu::SimdLevel;
use crate::fabric::Fabric;
use crate::face_sweep::{reach_of, sweep_at, Coords, Grid, Scratch, Sweep};
use crate::shapes::Shape;

/// Jacobi iterations at most (step 4).
pub const FACE_ITERATIONS: u32 = 4;
/// Bisection steps for the entry time (step 2.2): the bracket shrinks to
/// 2^-30 of a sample interval.
pub const FACE_BISECTIONS: u32 = 30;
/// Most samples of one triangle's step (step 2.2): a bound on the work of a
/// cloth that has blown up; at 4 samples a thickness it holds up to a
/// relative displacement of 1024 thicknesses in one step.
pub const MAX_FACE_SAMPLES: u32 = 4096;
/// Cells per side of the CPU's culling tiles.
const TILE: usize = 4;
/// Below this distance from a sphere's centre or a capsule's axis the normal
/// is taken from the triangle (step 2.1).
const CORE_M: f64 = 1e-12;
/// Clearance certificates are kept for colliders while `slot x points` stays
/// below this (their memory is about 130 bytes a point per collider, 80 of
/// them the kept planes).
const MAX_CERTIFIED: usize = 1 << 23;
/// Rounding margin of a certified clearance, relative to the coordinates' size.
const CERT_MARGIN: f64 = 1e-8;

/// The skin of step 2.3 relative to the size of the deepest point's
/// coordinates in the collider's frame: 2^-21, the GPU's `SKIN_REL`.
pub const FACE_SKIN_REL: f64 = 4.76837158203125e-7;

/// Step 2.3's skin at the point `y` (collider's frame): `2^-21 |y| + SKIN_M`, in m.
#[inline]
pub fn face_skin(y: DVec3) -> f64 {
    FACE_SKIN_REL * y.length() + SKIN_M
}

/// How thick the collider is for the sampling of step 2.2, in m.
pub fn face_thickness(shape: &Shape) -> f64 {
    match *shape {
        Shape::Sphere { radius } | Shape::Capsule { radius, .. } => 2.0 * radius,
        Shape::Box { half, .. } => half.min_element(),
        Shape::Plane { .. } => f64::INFINITY,
    }
}

/// Samples of step 2.2 for a triangle whose vertices move at most `max_disp`
/// relative to the collider: `ceil(4 max_disp / h)`, at least 1, at most
/// [`MAX_FACE_SAMPLES`]. 1 means the closest-point push alone.
pub fn face_samples(shape: &Shape, max_disp: f64) -> u32 {
    let h = face_thickness(shape);
    let n = (4.0 * max_disp / h).ceil();
    if n > 1.0 {
        n.min(MAX_FACE_SAMPLES as f64) as u32
    } else {
        1
    }
}

/// The cloth's triangles and, per vertex, the triangles around it (in
/// increasing order), built once.
#[derive(Debug, Clone)]
pub struct FaceTopology {
    /// Every triangle, as [`Fabric::triangles`] lists them.
    pub triangles: Vec<[u32; 3]>,
    /// Vertex `i`'s triangles are `vertex_triangles[vertex_start[i]..vertex_start[i + 1]]`.
    pub vertex_start: Vec<u32>,
    /// Triangle indices, grouped by vertex.
    pub vertex_triangles: Vec<u32>,
}

impl FaceTopology {
    /// The topology of `fabric`.
    pub fn new(fabric: &Fabric) -> Self {
        let triangles: Vec<[u32; 3]> = fabric.triangles().map(|t| t.map(|i| i as u32)).collect();
        let n = fabric.points();
        let mut count = vec![0u32; n + 1];
        for t in &triangles {
            for &i in t {
                count[i as usize + 1] += 1;
            }
        }
        for i in 0..n {
            count[i + 1] += count[i];
        }
        let vertex_start = count.clone();
        let mut fill = count;
        let mut vertex_triangles = vec![0u32; triangles.len() * 3];
        for (k, t) in triangles.iter().enumerate() {
            for &i in t {
                vertex_triangles[fill[i as usize] as usize] = k as u32;
                fill[i as usize] += 1;
            }
        }
        Self { triangles, vertex_start, vertex_triangles }
    }

    /// The triangles around vertex `i`.
    pub fn around(&self, i: usize) -> &[u32] {
        &self.vertex_triangles[self.vertex_start[i] as usize..self.vertex_start[i + 1] as usize]
    }
}

/// A block of cells for culling: its triangles and vertices.
#[derive(Debug, Clone)]
struct Tile {
    triangles: Vec<u32>,
    vertices: Vec<u32>,
}

/// One triangle's correction (step 2.4): per corner, the displacement.
#[derive(Debug, Clone, Copy, Default)]
struct Correction {
    on: bool,
    delta: [DVec3; 3],
    normal: DVec3,
}

/// One collider's clearance certificates (see the module doc).
#[derive(Debug, Clone)]
struct Certificates {
    shape: Shape,
    /// The end pose of the step it last ran in, and that step.
    end: Pose,
    step: u64,
    /// Per triangle: the clearance left, and the step it holds at.
    left: Vec<f64>,
    left_step: Vec<u64>,
    /// Per tile: a clearance left that every one of its triangles has (at
    /// most the least of theirs), and the step it holds at.
    tile_left: Vec<f64>,
    tile_step: Vec<u64>,
    /// Per triangle: a plane that a test found to separate it from the
    /// shape, as the world unit normal `u` pointing away from the shape and
    /// the shape's support `h` along it in its own frame (`[u, h]`), valid
    /// while `plane_era` is `era`: the steps since the collider last turned,
    /// or its pass last missed a step.
    plane: Vec<[f64; 4]>,
    plane_era: Vec<u64>,
    era: u64,
}

impl Certificates {
    fn new(shape: Shape, triangles: usize, tiles: usize) -> Self {
        Self {
            shape,
            end: Pose::default(),
            step: 0,
            left: vec![0.0; triangles],
            left_step: vec![0; triangles],
            tile_left: vec![0.0; tiles],
            tile_step: vec![0; tiles],
            plane: vec![[0.0; 4]; triangles],
            plane_era: vec![0; triangles],
            era: 1,
        }
    }

    /// Keeps the plane of local normal `u` (any length, nonzero) and the
    /// shape's support along it that a test of triangle `t` found, the shape
    /// at `end`.
    fn keep_plane(&mut self, t: usize, u: DVec3, end: &Pose) {
        // A plane collider's normal is kept as it is: its support is finite along it alone.
        let u = if u.length_squared() == 1.0 { u } else { u.normalize() };
        let h = self.shape.support(u);
        if h.is_finite() && u.is_finite() {
            let uw = end.rotate(u);
            self.plane[t] = [uw.x, uw.y, uw.z, h];
            self.plane_era[t] = self.era;
        }
    }

    /// How far beyond its kept plane triangle `tri` (number `t`) stays,
    /// every vertex at the step's start and end in the shape's frame, less
    /// `margin`, if positive. Then no point of any position step 2 tests is
    /// within that of the shape, which the plane bounds.
    #[inline(always)]
    fn beyond_plane(&self, t: usize, tri: [u32; 3], src: &Inputs, margin: f64) -> Option<f64> {
        if self.plane_era[t] != self.era {
            return None;
        }
        let [ux, uy, uz, h] = self.plane[t];
        let u = DVec3::new(ux, uy, uz);
        let (hs, he) = (h + u.dot(src.start.t()), h + u.dot(src.end.t()));
        let mut least = f64::INFINITY;
        for i in tri {
            let i = i as usize;
            let (e, s) = (u.dot(src.x.get(i)) - he, u.dot(src.x0.get(i)) - hs);
            // Written so that a NaN fails (`f64::min` would pass over it).
            if !(e > margin && s > margin) {
                return None;
            }
            least = least.min(e).min(s);
        }
        Some(least - margin)
    }

    /// What triangle `t` of tile `k` has left at `step`, if known.
    #[inline]
    fn left_at(&self, t: usize, k: usize, step: u64) -> Option<f64> {
        if self.left_step[t] == step {
            Some(self.left[t])
        } else if self.tile_step[k] == step {
            Some(self.tile_left[k])
        } else {
            None
        }
    }
}

/// How far ([`reach`](crate::face_sweep::reach)) the corrections of earlier colliders of the step moved
/// the triangle's vertices from `after`, the point response's positions.
fn corrected_by(tri: [u32; 3], x: &Coords, after: &Coords) -> f64 {
    tri.map(|i| reach_of(x.get(i as usize) - after.get(i as usize))).into_iter().fold(0.0, f64::max)
}

/// What step 1 reads, for the vertices a test needs.
#[derive(Clone, Copy)]
struct Inputs<'a> {
    start: &'a Pose,
    end: &'a Pose,
    x0: &'a Coords,
    x: &'a Coords,
}

/// The face pass of one cloth, with its scratch (the hot loop allocates nothing).
#[derive(Debug, Clone)]
pub struct FacePass {
    topo: FaceTopology,
    tiles: Vec<Tile>,
    /// Local start (`a`) and end (`p`) positions, the end's sdf, and |p - a|.
    a: Vec<DVec3>,
    p: Vec<DVec3>,
    sdf: Vec<f64>,
    disp: Vec<f64>,
    corr: Vec<Correction>,
    moved: Vec<bool>,
    normal: Vec<DVec3>,
    /// Per tile, the world box of its vertices' positions this step (see
    /// [`FacePass::begin_step`]); per vertex, the tiles that hold it.
    boxes: Vec<(DVec3, DVec3)>,
    /// Per tile, the largest motion bound of its vertices this step; per
    /// triangle, its tile.
    tile_motion: Vec<f64>,
    tri_tile: Vec<u32>,
    rows: usize,
    nx: usize,
    tile_cols: usize,
    /// Per tile, whether the last gather took it.
    tile_hit: Vec<bool>,
    vertex_tiles: Vec<[u32; 4]>,
    /// The current collider's candidate triangles and their vertices.
    cand: Vec<u32>,
    cand_vertices: Vec<u32>,
    /// The candidates the first iteration tests (the certificates skip the rest).
    to_test: Vec<u32>,
    /// `epoch` marks the current collider's candidate vertices and triangles.
    stamp: Vec<u32>,
    tri_stamp: Vec<u32>,
    epoch: u32,
    /// Per iteration: the triangles with a correction, the vertices that moved
    /// (and those of the iteration before), and `round` marks what was visited.
    hits: Vec<u32>,
    moved_now: Vec<u32>,
    moved_before: Vec<u32>,
    tri_round: Vec<u32>,
    vert_round: Vec<u32>,
    round: u32,
    /// Per collider slot, its certificates; per vertex, this step's world
    /// motion bound, and its positions after the point response (valid at
    /// `after_step`); the step count ([`FacePass::begin_step`] counts from 1);
    /// whether a pass of this step has moved a vertex.
    certs: Vec<Option<Certificates>>,
    motion: Vec<f64>,
    after: Coords,
    after_step: u64,
    corrected: bool,
    /// Scratch of the per vertex sweep, and the SIMD level it runs at.
    scratch: Scratch,
    simd: SimdLevel,
    /// Per vertex, how far ([`reach`](crate::face_sweep::reach)) this pass's corrections moved it so far;
    /// the vertices moved, in the order they first moved.
    nudge: Vec<f64>,
    moved_list: Vec<u32>,
    /// Triangle tests the certificates saved, in all (and how many of them
    /// by a tile's); whether to keep them.
    skipped: u64,
    skipped_by_tiles: u64,
    skipped_by_planes: u64,
    /// The largest coordinate of the step's boxes.
    size: f64,
    certify: bool,
    step: u64,
    /// Per vertex, the pass (one collider's, counted) whose `sdf` and `disp` it holds.
    ready: Vec<u64>,
    pass: u64,
}

impl FacePass {
    /// Set-up for `fabric`: topology, tiles and scratch.
    pub fn new(fabric: &Fabric) -> Self {
        let topo = FaceTopology::new(fabric);
        let (nx, ny, n) = (fabric.nx, fabric.ny, fabric.points());
        let (cx, cy) = (nx.saturating_sub(1), ny.saturating_sub(1));
        let mut tiles = Vec::new();
        let mut vertex_tiles = vec![[u32::MAX; 4]; n];
        for tj in (0..cy).step_by(TILE) {
            for ti in (0..cx).step_by(TILE) {
                let mut t = Tile { triangles: Vec::new(), vertices: Vec::new() };
                for j in tj..(tj + TILE).min(cy) {
                    for i in ti..(ti + TILE).min(cx) {
                        // Fabric::triangles lists two per cell, row by row.
                        let cell = (j * cx + i) as u32;
                        t.triangles.extend([2 * cell, 2 * cell + 1]);
                    }
                }
                for j in tj..=(tj + TILE).min(cy) {
                    for i in ti..=(ti + TILE).min(cx) {
                        let v = j * nx + i;
                        t.vertices.push(v as u32);
                        // A vertex is in at most 2 x 2 tiles (on a corner).
                        if let Some(slot) = vertex_tiles[v].iter_mut().find(|s| **s == u32::MAX) {
                            *slot = tiles.len() as u32;
                        }
                    }
                }
                tiles.push(t);
            }
        }
        let m = topo.triangles.len();
        let boxes = vec![(DVec3::ZERO, DVec3::ZERO); tiles.len()];
        let tile_hit = vec![false; tiles.len()];
        let tile_cols = cx.div_ceil(TILE);
        let mut tri_tile = vec![0; m];
        for (k, t) in tiles.iter().enumerate() {
            for &tr in &t.triangles {
                tri_tile[tr as usize] = k as u32;
            }
        }
        Self {
            tile_motion: vec![f64::INFINITY; tiles.len()],
            tri_tile,
            topo,
            tiles,
            boxes,
            rows: ny,
            tile_hit,
            nx,
            tile_cols,
            vertex_tiles,
            a: vec![DVec3::ZERO; n],
            p: vec![DVec3::ZERO; n],
            sdf: vec![0.0; n],
            disp: vec![0.0; n],
            corr: vec![Correction::default(); m],
            moved: vec![false; n],
            normal: vec![DVec3::ZERO; n],
            cand: Vec::with_capacity(m),
            cand_vertices: Vec::with_capacity(n),
            to_test: Vec::with_capacity(m),
            stamp: vec![0; n],
            tri_stamp: vec![0; m],
            epoch: 0,
            hits: Vec::with_capacity(m),
            moved_now: Vec::with_capacity(n),
            moved_before: Vec::with_capacity(n),
            tri_round: vec![0; m],
            vert_round: vec![0; n],
            round: 0,
            certs: Vec::new(),
            motion: vec![0.0; n],
            scratch: Scratch::default(),
            simd: SimdLevel::Sse2,
            after: Coords::zeros(n),
            after_step: 0,
            corrected: false,
            nudge: vec![0.0; n],
            moved_list: Vec::with_capacity(n),
            skipped: 0,
            skipped_by_tiles: 0,
            skipped_by_planes: 0,
            size: 0.0,
            certify: true,
            step: 0,
            ready: vec![0; n],
            pass: 0,
        }
    }

    /// The topology (triangles and per-vertex lists).
    pub fn topology(&self) -> &FaceTopology {
        &self.topo
    }

    /// The tile boxes of a step (`crate::face_sweep`): of `x`, and if `x0`
    /// is given grown per tile by the most any of its vertices moved from
    /// `x0` (a bound on the distance, `face_sweep::reach`), so that they
    /// hold `x0` too. One step's colliders share them
    /// ([`FacePass::apply_in_step`] grows them by the vertices it moves, so
    /// that they keep holding every position).
    pub fn begin_step(&mut self, x0: Option<&Coords>, x: &Coords) {
        self.step += 1;
        self.corrected = false;
        let grid = Grid { nx: self.nx, rows: self.rows, tile: TILE, cols: self.tile_cols };
        let chain = self.certify && self.after_step + 1 == self.step;
        let sweep = match x0 {
            Some(x0) if chain => Sweep::Chain { x0, after: &mut self.after, motion: &mut self.motion },
            Some(x0) => {
                if self.certify {
                    self.after.copy_from(x);
                    self.motion.fill(f64::INFINITY);
                }
                Sweep::Spread { x0 }
            }
            None => Sweep::Still,
        };
        sweep_at(self.simd, x, grid, &mut self.boxes, &mut self.tile_motion, sweep, &mut self.scratch);
        self.size = self.boxes.iter().fold(0.0, |m, &(lo, hi)| lo.abs().max(hi.abs()).max_element().max(m));
        self.after_step = if x0.is_some() && self.certify { self.step } else { 0 };
    }

    /// Collects the candidate triangles of the tiles whose box may touch the
    /// collider, and their vertices. A box larger than its tile's positions
    /// only adds candidates, which the exact tests then find out of reach.
    /// The same tiles as the gather before (of any collider, or the swept
    /// metric's, which alternates with a collider's every step) keep its
    /// lists and marks: they depend on the tiles alone.
    fn gather_candidates(&mut self, shape: &Shape, end: &Pose, sweep: f64) {
        let mut same = true;
        for (hit, &(lo, hi)) in self.tile_hit.iter_mut().zip(&self.boxes) {
            let now = box_may_touch(shape, end, sweep, lo, hi);
            same &= now == *hit;
            *hit = now;
        }
        if same {
            return;
        }
        self.cand.clear();
        self.cand_vertices.clear();
        self.epoch = self.epoch.wrapping_add(1);
        if self.epoch == 0 {
            self.stamp.fill(0);
            self.tri_stamp.fill(0);
            self.epoch = 1;
        }
        for (t, _) in self.tiles.iter().zip(&self.tile_hit).filter(|(_, &hit)| hit) {
            self.cand.extend_from_slice(&t.triangles);
            for &k in &t.triangles {
                self.tri_stamp[k as usize] = self.epoch;
            }
            for &i in &t.vertices {
                if self.stamp[i as usize] != self.epoch {
                    self.stamp[i as usize] = self.epoch;
                    self.cand_vertices.push(i);
                }
            }
        }
    }

    /// A new mark for [`FacePass::tri_round`] and [`FacePass::vert_round`].
    fn next_round(&mut self) -> u32 {
        self.round = self.round.wrapping_add(1);
        if self.round == 0 {
            self.tri_round.fill(0);
            self.vert_round.fill(0);
            self.round = 1;
        }
        self.round
    }

    /// Steps 1-5 for one collider with `faces = true`: `x0` the positions at
    /// the step's start, `x` and `v` after the point response (updated in
    /// place), `w` the inverse-mass weights (1 free, 0 pinned). Returns the
    /// vertices moved (they are [`FacePass::moved_vertices`]).
    #[allow(clippy::too_many_arguments)]
    pub fn apply(
        &mut self,
        f: &ColliderFrame,
        start: &Pose,
        end: &Pose,
        dt: f64,
        x0: &Coords,
        x: &mut Coords,
        v: &mut [DVec3],
        w: &[f64],
    ) -> usize {
        self.begin_step(Some(x0), x);
        self.apply_in_step(0, f, start, end, dt, x0, x, v, w)
    }

    /// The certificates of collider `slot` for `shape` (new ones if it had
    /// none or another shape), or none past [`MAX_CERTIFIED`].
    fn take_certificates(&mut self, slot: usize, shape: &Shape) -> Option<Certificates> {
        let n = self.p.len();
        if (slot + 1).saturating_mul(n) > MAX_CERTIFIED {
            return None;
        }
        if self.certs.len() <= slot {
            self.certs.resize(slot + 1, None);
        }
        match self.certs[slot].take() {
            Some(c) if c.shape == *shape => Some(c),
            _ => Some(Certificates::new(*shape, self.corr.len(), self.tiles.len())),
        }
    }

    /// [`FacePass::apply`] with the tile boxes of the last
    /// [`FacePass::begin_step`] (of `x0` and `x`): for a step's colliders in
    /// turn, each given `x` as the ones before left it. `slot` names the
    /// collider (its place in the scene) from step to step, for its certificates.
    #[allow(clippy::too_many_arguments)]
    pub fn apply_in_step(
        &mut self,
        slot: usize,
        f: &ColliderFrame,
        start: &Pose,
        end: &Pose,
        dt: f64,
        x0: &Coords,
        x: &mut Coords,
        v: &mut [DVec3],
        w: &[f64],
    ) -> usize {
        let moved = self.find_in_step(slot, &f.shape, start, end, x0, x, w);
        if moved > 0 {
            self.respond(f, start, end, dt, x, v);
        }
        moved
    }

    /// Steps 1-4 of [`FacePass::apply_in_step`]: the vertices to move
    /// ([`FacePass::moved_vertices`]), and how many; compiled for the pass's
    /// SIMD level ([`FacePass::set_simd`]).
    #[allow(clippy::too_many_arguments)]
    pub fn find_in_step(
        &mut self,
        slot: usize,
        shape: &Shape,
        start: &Pose,
        end: &Pose,
        x0: &Coords,
        x: &Coords,
        w: &[f64],
    ) -> usize {
        let mut moved = 0;
        find_at(self.simd, self, slot, shape, start, end, x0, x, w, &mut moved);
        moved
    }

    /// [`FacePass::find_in_step`]'s work, inlined into each SIMD level's
    /// copy ([`find_at`]), with its result in `out`.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn find_steps(
        &mut self,
        slot: usize,
        shape: &Shape,
        start: &Pose,
        end: &Pose,
        x0: &Coords,
        x: &Coords,
        w: &[f64],
        out: &mut usize,
    ) {
        let shape = *shape;
        self.gather_candidates(&shape, end, pose_sweep(&shape, start, end));
        self.moved_list.clear();
        *out = 0;
        if self.cand.is_empty() {
            return;
        }
        let step = self.step;
        // Certificates need this step's motion bounds (`begin_step` with `x0`).
        let mut certs =
            if self.certify && self.after_step == step { self.take_certificates(slot, &shape) } else { None };
        self.pass += 1;
        // The bound's collider terms for skipping (see the module doc), if it may.
        let skip = certs.as_ref().and_then(|c| {
            let still = c.step + 1 == step && start.rotation == end.rotation && end.rotation == c.end.rotation;
            let slide = reach_of(end.t() - c.end.t()) + reach_of(start.t() - c.end.t());
            still.then_some(slide)
        });
        if let Some(c) = certs.as_mut() {
            if skip.is_none() {
                // The kept planes hold in the frame of the steps before.
                c.era += 1;
            }
        }
        let plane_margin = if skip.is_some() { CERT_MARGIN * self.coordinate_size(&shape, start, end) } else { 0.0 };
        let earlier = self.corrected;
        let src = Inputs { start, end, x0, x };
        let mut moved = 0;
        self.moved_now.clear();
        for it in 0..FACE_ITERATIONS {
            std::mem::swap(&mut self.moved_before, &mut self.moved_now);
            self.moved_now.clear();
            self.hits.clear();
            // Step 2, every candidate from the same positions (each writes only
            // its own record, so the order does not matter). After the first
            // iteration a triangle none of whose vertices moved has the inputs it
            // had, so again no correction (one with a correction moves a free
            // vertex): only the candidates around a moved vertex are tested.
            let round = self.next_round();
            if it == 0 {
                // Certified triangles whose clearance outlasts their motion
                // bound are skipped, a whole tile at once where its
                // certificate does; the rest are tested, in candidate order.
                self.to_test.clear();
                match (certs.as_mut(), skip) {
                    (Some(c), Some(slide)) => {
                        let (tris, motion, after) = (&self.topo.triangles, &self.motion, &self.after);
                        for (k, tile) in self.tiles.iter().enumerate() {
                            if !self.tile_hit[k] {
                                continue;
                            }
                            if !earlier && c.tile_step[k] + 1 == step {
                                let left = c.tile_left[k] - (self.tile_motion[k] + slide);
                                if left > 0.0 {
                                    c.tile_left[k] = left;
                                    c.tile_step[k] = step;
                                    self.skipped += tile.triangles.len() as u64;
                                    self.skipped_by_tiles += tile.triangles.len() as u64;
                                    continue;
                                }
                            }
                            for &t in &tile.triangles {
                                let tu = t as usize;
                                let [i, j, l] = tris[tu].map(|i| i as usize);
                                let before = if earlier { corrected_by(tris[tu], src.x, after) } else { 0.0 };
                                let was = c.left_at(tu, k, step - 1);
                                let left = was.unwrap_or(0.0) - (motion[i].max(motion[j]).max(motion[l]) + slide);
                                if was.is_some() && left - before > 0.0 {
                                    c.left[tu] = left;
                                    c.left_step[tu] = step;
                                    self.skipped += 1;
                                } else if let Some(clear) = c.beyond_plane(tu, tris[tu], &src, plane_margin) {
                                    // As a test's clearance.
                                    if clear - before > 0.0 {
                                        c.left[tu] = clear - before;
                                        c.left_step[tu] = step;
                                    }
                                    self.skipped += 1;
                                    self.skipped_by_planes += 1;
                                } else {
                                    self.to_test.push(t);
                                }
                            }
                        }
                    }
                    _ => self.to_test.extend_from_slice(&self.cand),
                }
                for k in 0..self.to_test.len() {
                    let t = self.to_test[k];
                    let (clear, u) = self.test(&shape, &src, t, true, w);
                    let Some(c) = certs.as_mut() else { continue };
                    let tu = t as usize;
                    if clear > 0.0 && u != DVec3::ZERO {
                        c.keep_plane(tu, u, end);
                    }
                    let before = if earlier { corrected_by(self.topo.triangles[tu], src.x, &self.after) } else { 0.0 };
                    let clear = clear - before;
                    if clear > 0.0 {
                        c.left[tu] = clear;
                        c.left_step[tu] = step;
                    }
                }
                // A tile all of whose triangles are certified now gets the
                // least of their clearances (one skipped whole keeps its own).
                if let Some(c) = certs.as_mut() {
                    for (k, tile) in self.tiles.iter().enumerate() {
                        if !self.tile_hit[k] || c.tile_step[k] == step {
                            continue;
                        }
                        let least = tile.triangles.iter().try_fold(f64::INFINITY, |m, &t| {
                            (c.left_step[t as usize] == step).then(|| m.min(c.left[t as usize]))
                        });
                        if let Some(least) = least {
                            c.tile_left[k] = least;
                            c.tile_step[k] = step;
                        }
                    }
                }
            } else {
                for k in 0..self.moved_before.len() {
                    let i = self.moved_before[k] as usize;
                    for m in self.topo.vertex_start[i]..self.topo.vertex_start[i + 1] {
                        let t = self.topo.vertex_triangles[m as usize];
                        if self.tri_stamp[t as usize] == self.epoch && self.tri_round[t as usize] != round {
                            self.tri_round[t as usize] = round;
                            // Certified this step and nudged less than its clearance: still out.
                            if let Some(c) = certs.as_ref() {
                                let tu = t as usize;
                                if let Some(left) = c.left_at(tu, self.tri_tile[tu] as usize, step) {
                                    let nudge = |i: u32| {
                                        let i = i as usize;
                                        if self.ready[i] == self.pass {
                                            self.nudge[i]
                                        } else {
                                            0.0
                                        }
                                    };
                                    let [a, b, d] = self.topo.triangles[tu].map(nudge);
                                    if left - a.max(b).max(d) > 0.0 {
                                        self.skipped += 1;
                                        continue;
                                    }
                                }
                            }
                            self.test(&shape, &src, t, false, w);
                        }
                    }
                }
            }
            if self.hits.is_empty() {
                break;
            }
            // Step 3, per vertex of a triangle with a correction (any other has
            // none to take). A vertex reads only the records and writes only
            // itself, so the order of vertices does not matter either.
            for k in 0..self.hits.len() {
                for i in self.topo.triangles[self.hits[k] as usize] {
                    let i = i as usize;
                    if self.vert_round[i] == round {
                        continue;
                    }
                    self.vert_round[i] = round;
                    let mut best: Option<(f64, DVec3, DVec3)> = None;
                    for &t in self.topo.around(i) {
                        let c = &self.corr[t as usize];
                        if !c.on {
                            continue;
                        }
                        let corner = self.topo.triangles[t as usize].iter().position(|&k| k as usize == i).unwrap_or(0);
                        let d = c.delta[corner];
                        let len2 = d.length_squared();
                        if len2 > 0.0 && best.is_none_or(|b| len2 > b.0) {
                            best = Some((len2, d, c.normal));
                        }
                    }
                    if let Some((_, d, n)) = best {
                        self.p[i] += d;
                        self.nudge[i] += reach_of(d);
                        self.sdf[i] = shape.sdf(self.p[i]);
                        self.ready[i] = self.pass;
                        self.normal[i] = n;
                        self.moved_now.push(i as u32);
                        if !self.moved[i] {
                            self.moved[i] = true;
                            self.moved_list.push(i as u32);
                            moved += 1;
                        }
                    }
                }
            }
            for &t in &self.hits {
                self.corr[t as usize].on = false;
            }
        }
        if let Some(mut c) = certs {
            c.end = *end;
            c.step = step;
            self.certs[slot] = Some(c);
        }
        *out = moved;
    }

    /// Step 5 for the vertices [`FacePass::find_in_step`] moved (`v` need
    /// hold only theirs); each vertex on its own, so in any order.
    pub fn respond(&mut self, f: &ColliderFrame, start: &Pose, end: &Pose, dt: f64, x: &mut Coords, v: &mut [DVec3]) {
        if !self.moved_list.is_empty() {
            self.corrected = true;
        }
        for &i in &self.moved_list {
            let i = i as usize;
            let xi = end.apply(self.p[i]);
            x.set(i, xi);
            let vc = (xi - start.apply(self.p[i])) / dt;
            v[i] = contact_velocity(&f.contact, end.rotate(self.normal[i]), v[i], vc);
            // The step's boxes hold every position the later colliders see.
            for &k in self.vertex_tiles[i].iter().filter(|&&k| k != u32::MAX) {
                let b = &mut self.boxes[k as usize];
                *b = (b.0.min(xi), b.1.max(xi));
            }
            self.size = self.size.max(xi.abs().max_element());
        }
    }

    /// The SIMD level the per vertex sweep of a step and the triangle tests
    /// run at (default: the baseline build), if this CPU has it
    /// ([`SimdLevel::available`]); every level gives the same bits.
    pub fn set_simd(&mut self, simd: SimdLevel) {
        if simd.available() {
            self.simd = simd;
        }
    }

    /// Whether to keep clearance certificates (default: yes); without, every
    /// candidate is tested, with the same result.
    pub fn set_certificates(&mut self, on: bool) {
        self.certify = on;
        self.certs.clear();
    }

    /// How many triangle tests the clearance certificates saved so far.
    pub fn skipped(&self) -> u64 {
        self.skipped
    }

    /// How many of [`FacePass::skipped`] a tile's certificate saved.
    #[cfg(test)]
    fn skipped_by_tiles(&self) -> u64 {
        self.skipped_by_tiles
    }

    /// How many of [`FacePass::skipped`] a kept plane saved.
    #[cfg(test)]
    fn skipped_by_planes(&self) -> u64 {
        self.skipped_by_planes
    }

    /// A bound on the size of the coordinates the step's tests of `shape`
    /// work with, world and local (for the rounding margin of the planes):
    /// the step's positions, the poses' translations and the shape's extent.
    fn coordinate_size(&self, shape: &Shape, start: &Pose, end: &Pose) -> f64 {
        let size = self.size.max(start.t().abs().max_element()).max(end.t().abs().max_element());
        let extent = shape.bound_radius();
        1.0 + 2.0 * size + if extent.is_finite() { extent } else { 0.0 }
    }

    /// The vertices the last [`FacePass::find_in_step`] moved.
    pub fn moved_vertices(&self) -> &[u32] {
        &self.moved_list
    }

    /// Step 2 for triangle `t`: its record, and `hits` if it has a correction.
    /// Returns the clearance it certifies (0 if none) and the separating
    /// direction [`correction`] found.
    #[inline(always)]
    fn test(&mut self, shape: &Shape, src: &Inputs, t: u32, first: bool, w: &[f64]) -> (f64, DVec3) {
        let tri = self.topo.triangles[t as usize];
        for i in tri {
            let i = i as usize;
            if self.ready[i] != self.pass {
                self.ready[i] = self.pass;
                self.a[i] = src.start.inverse_apply(src.x0.get(i));
                self.p[i] = src.end.inverse_apply(src.x.get(i));
                self.sdf[i] = shape.sdf(self.p[i]);
                self.disp[i] = (self.p[i] - self.a[i]).length();
                self.moved[i] = false;
                self.nudge[i] = 0.0;
            }
        }
        let (c, clear, u) = correction(shape, tri, first, &self.a, &self.p, &self.sdf, &self.disp, w);
        if let Some(c) = c {
            self.corr[t as usize] = c;
            self.hits.push(t);
        }
        (clear, u)
    }

    /// The deepest any triangle of `x` reaches inside `shape` at `pose`, in m (0 if none).
    pub fn max_depth(&mut self, shape: &Shape, pose: &Pose, x: &Coords) -> f64 {
        self.begin_step(None, x);
        self.max_depth_in_step(shape, pose, x)
    }

    /// [`FacePass::max_depth`] with the tile boxes of the step (which hold
    /// `x`), at the pass's SIMD level (as [`FacePass::find_in_step`]).
    pub fn max_depth_in_step(&mut self, shape: &Shape, pose: &Pose, x: &Coords) -> f64 {
        let mut deepest = 0.0;
        depth_at(self.simd, self, shape, pose, x, &mut deepest);
        deepest
    }

    /// [`FacePass::max_depth_in_step`]'s work, inlined into each SIMD
    /// level's copy ([`depth_at`]), with its result in `out`.
    #[inline(always)]
    fn depth_steps(&mut self, shape: &Shape, pose: &Pose, x: &Coords, out: &mut f64) {
        self.gather_candidates(shape, pose, 0.0);
        for &i in &self.cand_vertices {
            let i = i as usize;
            self.p[i] = pose.inverse_apply(x.get(i));
            self.sdf[i] = shape.sdf(self.p[i]);
        }
        let mut deepest: f64 = 0.0;
        for &t in &self.cand {
            let [i, j, k] = self.topo.triangles[t as usize].map(|i| i as usize);
            let (a, b, c) = (self.p[i], self.p[j], self.p[k]);
            if out_of_reach(self.sdf[i].max(self.sdf[j]).max(self.sdf[k]), &[a, b, c], None).is_some()
                || shape.triangle_clearance(a, b, c) > 0.0
            {
                continue;
            }
            deepest = deepest.max(shape.triangle_depth(a, b, c));
        }
        *out = deepest;
    }
}

crate::cpu::dispatch! {
    /// Steps 1-4 compiled for a SIMD level: the triangle tests stay scalar
    /// f64, but with the level's instructions (three-operand forms, rounding
    /// without a library call) they take about 11 % fewer instructions at
    /// AVX2 (paper-static in contact). The same operations in the same
    /// order, so the same bits at every level (Rust contracts nothing into
    /// an FMA).
    #[allow(clippy::too_many_arguments)]
    fn find_at(
        pass: &mut FacePass,
        slot: usize,
        shape: &Shape,
        start: &Pose,
        end: &Pose,
        x0: &Coords,
        x: &Coords,
        w: &[f64],
        out: &mut usize
    ) => FacePass::find_steps
}

crate::cpu::dispatch! {
    /// The swept metric's triangles compiled for a SIMD level, as [`find_at`].
    fn depth_at(pass: &mut FacePass, shape: &Shape, pose: &Pose, x: &Coords, out: &mut f64) => FacePass::depth_steps
}

/// Whether a triangle with a vertex whose signed distance (less its motion)
/// is `lo` cannot reach the surface: every point of it is within its longest
/// edge of that vertex, and the sdf is 1-Lipschitz (so the largest of its
/// vertices' `lo` is the one to give). If so, that edge's length (of the
/// end or the start triangle, the longer).
fn out_of_reach(lo: f64, end: &[DVec3; 3], start: Option<&[DVec3; 3]>) -> Option<f64> {
    if lo <= 0.0 {
        return None;
    }
    let edges = |t: &[DVec3; 3]| {
        (t[1] - t[0]).length_squared().max((t[2] - t[1]).length_squared()).max((t[0] - t[2]).length_squared())
    };
    let e2 = start.map_or(edges(end), |s| edges(end).max(edges(s)));
    (lo * lo >= e2).then(|| e2.sqrt())
}

/// Step 2 for one triangle: its correction, if any, the clearance of `T1`
/// it certifies (0 if none: see the module doc), and with a clearance the
/// normal of a plane that separates `T1` from the shape, pointing away from
/// it (of any length; zero if the test found none).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn correction(
    shape: &Shape,
    tri: [u32; 3],
    first: bool,
    a: &[DVec3],
    p: &[DVec3],
    sdf: &[f64],
    disp: &[f64],
    w: &[f64],
) -> (Option<Correction>, f64, DVec3) {
    let none = (None, 0.0, DVec3::ZERO);
    let [i, j, k] = tri.map(|i| i as usize);
    let wt = [w[i], w[j], w[k]];
    if wt[0] == 0.0 && wt[1] == 0.0 && wt[2] == 0.0 {
        return none;
    }
    let t1 = [p[i], p[j], p[k]];
    let (lo, max_disp) = if first {
        let m = [disp[i], disp[j], disp[k]];
        ((sdf[i] - m[0]).max(sdf[j] - m[1]).max(sdf[k] - m[2]), m[0].max(m[1]).max(m[2]))
    } else {
        (sdf[i].max(sdf[j]).max(sdf[k]), 0.0)
    };
    let margin = || CERT_MARGIN * (1.0 + t1.iter().map(|v| v.abs().max_element()).fold(0.0, f64::max));
    let n_samples = if first { face_samples(shape, max_disp) } else { 1 };
    // With one sample step 2.3 decides, and its plane test rules out most of
    // the triangles beside a contact: first (the cheaper one rules out only a
    // triangle whose depth is <= 0).
    let plane = |t1: &[DVec3; 3]| {
        let (clear, u) = shape.triangle_separation(t1[0], t1[1], t1[2]);
        (clear > 0.0).then(|| (None, (clear - margin()).max(0.0), u))
    };
    if n_samples < 2 {
        if let Some(out) = plane(&t1) {
            return out;
        }
    }
    let t0 = [a[i], a[j], a[k]];
    if let Some(reach) = out_of_reach(lo, &t1, first.then_some(&t0)) {
        return (None, (lo - reach - margin()).max(0.0), DVec3::ZERO);
    }
    let motion = (t1[0] - t0[0] + t1[1] - t0[1] + t1[2] - t0[2]) / 3.0;
    let at = |t: f64| [0, 1, 2].map(|c| t0[c] + (t1[c] - t0[c]) * t);
    let deepest = |tri: &[DVec3; 3]| shape.triangle_deepest(tri[0], tri[1], tri[2]);
    if n_samples >= 2 && deepest(&t0).0 <= 0.0 {
        // Step 2.2: the first sample inside, then the entry time by bisection.
        let step = 1.0 / n_samples as f64;
        for s in 1..=n_samples {
            let t_in = if s == n_samples { 1.0 } else { s as f64 * step };
            if deepest(&at(t_in)).0 <= 0.0 {
                continue;
            }
            let (mut out, mut inside) = ((s - 1) as f64 * step, t_in);
            for _ in 0..FACE_BISECTIONS {
                let mid = 0.5 * (out + inside);
                if deepest(&at(mid)).0 > 0.0 {
                    inside = mid;
                } else {
                    out = mid;
                }
            }
            let te = at(out);
            let (de, b) = deepest(&te);
            let ye = te[0] * b[0] + te[1] * b[1] + te[2] * b[2];
            let n = contact_normal(shape, ye, &te, motion);
            let y1 = t1[0] * b[0] + t1[1] * b[1] + t1[2] * b[2];
            let ze = ye + n * de;
            let d = n.dot(ze - y1) + face_skin(ye);
            return (push(d, b, wt, n), 0.0, DVec3::ZERO);
        }
        return none;
    }
    // Step 2.3 (its plane test done above with one sample).
    if n_samples >= 2 {
        if let Some(out) = plane(&t1) {
            return out;
        }
    }
    let (d, b) = deepest(&t1);
    let y = t1[0] * b[0] + t1[1] * b[1] + t1[2] * b[2];
    if d <= 0.0 {
        // The normal at the triangle's point nearest to the (convex) shape
        // separates them, where it is defined.
        let u = if shape.core_distance(y) > CORE_M { shape.normal(y) } else { DVec3::ZERO };
        return (None, (-d - margin()).max(0.0), u);
    }
    (push(d + face_skin(y), b, wt, contact_normal(shape, y, &t1, motion)), 0.0, DVec3::ZERO)
}

/// Step 2.4: PBD point-triangle weights.
fn push(d: f64, b: [f64; 3], w: [f64; 3], n: DVec3) -> Option<Correction> {
    let denom = w[0] * b[0] * b[0] + w[1] * b[1] * b[1] + w[2] * b[2] * b[2];
    if d <= 0.0 || denom <= 0.0 {
        return None;
    }
    let s = d / denom;
    Some(Correction { on: true, delta: [0, 1, 2].map(|c| n * (w[c] * b[c] * s)), normal: n })
}

/// Step 2.1's normal at `y`, with the triangle's own where the shape's is undefined.
fn contact_normal(shape: &Shape, y: DVec3, tri: &[DVec3; 3], motion: DVec3) -> DVec3 {
    if shape.core_distance(y) > CORE_M {
        return shape.normal(y);
    }
    let n = (tri[1] - tri[0]).cross(tri[2] - tri[0]).try_normalize().unwrap_or(DVec3::Y);
    let along = n.dot(motion);
    let facing = if along != 0.0 { -along } else { n.dot(tri[0] + tri[1] + tri[2]) };
    if facing < 0.0 {
        -n
    } else {
        n
    }
}

/// How far any point of the shape moves between the two poses, in m.
fn pose_sweep(shape: &Shape, start: &Pose, end: &Pose) -> f64 {
    let moved = (end.t() - start.t()).length();
    let turn = start.q().angle_between(end.q());
    let bound = shape.bound_radius();
    moved + if turn > 0.0 && bound.is_finite() { turn * bound } else { 0.0 }
}

/// Whether the world box `lo..hi` may touch the shape at `end`, grown by `sweep`.
fn box_may_touch(shape: &Shape, end: &Pose, sweep: f64, lo: DVec3, hi: DVec3) -> bool {
    let margin = sweep + 1e-9;
    let c = end.t();
    match *shape {
        Shape::Plane { normal } => {
            let n = end.rotate(normal);
            let corner = DVec3::new(
                if n.x > 0.0 { lo.x } else { hi.x },
                if n.y > 0.0 { lo.y } else { hi.y },
                if n.z > 0.0 { lo.z } else { hi.z },
            );
            n.dot(corner - c) < margin
        }
        _ => (c.clamp(lo, hi) - c).length() < shape.bound_radius() + margin,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::colliders::ContactModel;
    use crate::scene::{Response, Scene, ShapeKind};

    fn frame(shape: Shape, kind: ShapeKind, start: DVec3, end: DVec3) -> ColliderFrame {
        ColliderFrame {
            kind,
            shape,
            contact: ContactModel {
                response: Response::Project,
                offset: 0.0,
                restitution: 0.0,
                friction: 0.0,
                faces: true,
            },
            start: Pose { translation: start.to_array(), ..Default::default() },
            end: Pose { translation: end.to_array(), ..Default::default() },
        }
    }

    /// A flat 2 x 2 cloth (one cell) in the xz plane at y = 0, corners at +-0.5.
    fn cell() -> Fabric {
        let mut s = Scene::load("paper-static").unwrap();
        s.cloth.nx = 2;
        s.cloth.ny = 2;
        s.cloth.origin_m = [-0.5, 0.0, -0.5];
        Fabric::from_scene(&s)
    }

    #[test]
    fn tile_boxes_hold_every_start_and_end_position() {
        // Row lengths with and without a short last stretch (nx - 1 a
        // multiple of TILE or not), a single cell, scattered motion.
        for (nx, ny) in [(2, 2), (5, 3), (9, 9), (10, 7), (32, 32), (33, 6)] {
            let mut s = Scene::load("paper-static").unwrap();
            (s.cloth.nx, s.cloth.ny) = (nx, ny);
            let f = Fabric::from_scene(&s);
            let mut pass = FacePass::new(&f);
            let wobble = |i: usize, k: f64| {
                let t = (i as f64 * 0.7 + k).sin();
                DVec3::new(t * 0.03, (t * 3.1).cos() * 0.02, (i % 7) as f64 * 1e-3 * k)
            };
            let x0: Vec<DVec3> =
                f.rest_positions.iter().enumerate().map(|(i, p)| DVec3::from(*p) + wobble(i, 1.0)).collect();
            for step in 0..3 {
                let x: Vec<DVec3> = x0.iter().enumerate().map(|(i, p)| *p + wobble(i, 2.0 + step as f64)).collect();
                pass.begin_step(Some(&Coords::from(&x0[..])), &Coords::from(&x[..]));
                for (t, &(lo, hi)) in pass.tiles.iter().zip(&pass.boxes) {
                    for &v in &t.vertices {
                        for p in [x[v as usize], x0[v as usize]] {
                            assert!(
                                p.cmpge(lo).all() && p.cmple(hi).all(),
                                "{nx} x {ny}: vertex {v} at {p} outside its tile's box"
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn topology_lists_each_triangle_at_its_three_vertices() {
        let f = Fabric::from_scene(&Scene::load("paper-static").unwrap());
        let t = FaceTopology::new(&f);
        assert_eq!(t.triangles.len(), 2 * 31 * 31);
        for i in 0..f.points() {
            let around = t.around(i);
            assert!(around.windows(2).all(|w| w[0] < w[1]), "increasing");
            for &k in around {
                assert!(t.triangles[k as usize].contains(&(i as u32)));
            }
        }
        assert_eq!(t.vertex_triangles.len(), 3 * t.triangles.len());
    }

    #[test]
    fn a_sphere_between_the_points_is_pushed_out_of_the_face() {
        let f = cell();
        let mut pass = FacePass::new(&f);
        // A sphere of radius 0.3 centred 0.25 below the cell: 0.05 m through its middle, no point inside.
        let c = DVec3::new(0.0, -0.25, 0.0);
        let fr = frame(Shape::Sphere { radius: 0.3 }, ShapeKind::Sphere, c, c);
        let x0: Vec<DVec3> = f.rest_positions.iter().map(|&p| DVec3::from_array(p)).collect();
        let (x0, mut x, mut v) = (Coords::from(&x0[..]), Coords::from(&x0[..]), vec![DVec3::ZERO; 4]);
        let w = vec![1.0; 4];
        assert!((pass.max_depth(&fr.shape, &fr.end, &x) - 0.05).abs() < 1e-12);
        let moved = pass.apply(&fr, &fr.start, &fr.end, 1e-3, &x0, &mut x, &mut v, &w);
        assert_eq!(moved, 4);
        let after = pass.max_depth(&fr.shape, &fr.end, &x);
        let x = x.to_vec();
        assert!(after <= 1e-9, "face depth after the pass {after}");
        // The deepest point, the cell's middle on the diagonal 0-3, rises by the depth; no corner sinks.
        assert!((x[0].y + x[3].y) / 2.0 >= 0.05, "{x:?}");
        assert!(x.iter().all(|p| p.y >= 0.0), "{x:?}");
    }

    #[test]
    fn a_thin_rod_crossing_a_cell_in_one_step_carries_the_face() {
        // A vertical capsule of radius 1 cm moves along z from -2 cm to +3 cm
        // through the middle of a 1 m cell in the xy plane: the corners never
        // come near it, the start and end triangles are both outside.
        let mut s = Scene::load("paper-static").unwrap();
        s.cloth.nx = 2;
        s.cloth.ny = 2;
        s.cloth.plane = crate::scene::Plane::Xy;
        s.cloth.origin_m = [-0.5, 0.5, 0.0];
        let f = Fabric::from_scene(&s);
        let rod = Shape::Capsule { a: DVec3::new(0.0, -0.1, 0.0), b: DVec3::new(0.0, 0.1, 0.0), radius: 0.01 };
        let fr = frame(rod, ShapeKind::Capsule, DVec3::new(0.0, 0.0, -0.02), DVec3::new(0.0, 0.0, 0.03));
        let x0: Vec<DVec3> = f.rest_positions.iter().map(|&p| DVec3::from_array(p)).collect();
        let (x0, mut x, mut v) = (Coords::from(&x0[..]), Coords::from(&x0[..]), vec![DVec3::ZERO; 4]);
        assert_eq!(pass_depth(&f, &fr, &x), 0.0, "the end triangles are outside: only the sweep shows the crossing");
        let mut pass = FacePass::new(&f);
        let moved = pass.apply(&fr, &fr.start, &fr.end, 1e-3, &x0, &mut x, &mut v, &[1.0; 4]);
        assert!(moved > 0);
        assert!(pass.max_depth(&fr.shape, &fr.end, &x) <= 1e-9);
        let x = x.to_vec();
        // Carried ahead of the rod: where the rod's axis meets the face (the
        // middle of the diagonal 0-3), the face is a radius in front of it.
        let mid = (x[0] + x[3]) / 2.0;
        assert!(mid.z >= 0.03 + 0.01 - 1e-9, "the face lies ahead of the rod: {mid}");
        assert!(v.iter().all(|v| v.z > 0.0), "and moves with it: {v:?}");
    }

    #[test]
    fn certificates_change_no_bit() {
        // A 16 x 16 cloth falls 1 mm a step onto a sphere rising and sliding, a
        // box turned 30 degrees sliding along z and a capsule that turns,
        // through 260 steps:
        // one pass kept from step to step (certificates) against a new pass
        // every step (none, and each SIMD level in turn), the same bits at every step; and every clearance
        // the first collider's triangles and tiles claim is at most the exact
        // one (leaving out either motion term of the bounds fails by step 14).
        let mut s = Scene::load("paper-static").unwrap();
        (s.cloth.nx, s.cloth.ny) = (16, 16);
        s.cloth.origin_m = [-0.5, 0.82, -0.5];
        let f = Fabric::from_scene(&s);
        let turned = |deg: f64| Pose::new(DVec3::ZERO, glam::DQuat::from_rotation_y(deg.to_radians()));
        let at = |p: Pose, t: DVec3| Pose { translation: t.to_array(), ..p };
        let colliders = |step: u32| {
            let (t0, t1) = (step as f64, step as f64 + 1.0);
            let sphere = frame(
                Shape::Sphere { radius: 0.3 },
                ShapeKind::Sphere,
                DVec3::new(2e-4 * t0, 0.5 + 5e-4 * t0, 0.0),
                DVec3::new(2e-4 * t1, 0.5 + 5e-4 * t1, 0.0),
            );
            let mut boxed = frame(
                Shape::Box { half: DVec3::new(0.15, 0.1, 0.1), rounding: 0.01 },
                ShapeKind::Box,
                DVec3::ZERO,
                DVec3::ZERO,
            );
            let b = |t: f64| DVec3::new(0.3, 0.62, 0.3 - 1e-4 * t);
            (boxed.start, boxed.end) = (at(turned(30.0), b(t0)), at(turned(30.0), b(t1)));
            let rod = Shape::Capsule { a: DVec3::new(-0.2, 0.0, 0.0), b: DVec3::new(0.2, 0.0, 0.0), radius: 0.03 };
            let mut capsule = frame(rod, ShapeKind::Capsule, DVec3::ZERO, DVec3::ZERO);
            let c = DVec3::new(-0.25, 0.7, -0.25);
            (capsule.start, capsule.end) = (at(turned(0.1 * t0), c), at(turned(0.1 * t1), c));
            [sphere, boxed, capsule]
        };
        let w: Vec<f64> = f.inv_mass.iter().map(|&m| if m > 0.0 { 1.0 } else { 0.0 }).collect();
        let mut kept = FacePass::new(&f);
        kept.set_simd(SimdLevel::best());
        let levels: Vec<SimdLevel> = SimdLevel::ALL.into_iter().filter(|l| l.available()).collect();
        let mut x: Vec<DVec3> = f.rest_positions.iter().map(|&p| DVec3::from_array(p)).collect();
        let mut v = vec![DVec3::ZERO; x.len()];
        let (mut moved, mut claims, mut tile_claims) = (0, 0, 0);
        for step in 0..260 {
            let x0 = Coords::from(&x[..]);
            for (p, &wi) in x.iter_mut().zip(&w) {
                p.y -= 1e-3 * wi;
            }
            let before = x.clone();
            let mut xc = Coords::from(&x[..]);
            let (mut xb, mut vb) = (xc.clone(), v.clone());
            let mut fresh = FacePass::new(&f);
            fresh.set_certificates(false);
            // ... at every SIMD level in turn (the kept pass at the best).
            fresh.set_simd(levels[step as usize % levels.len()]);
            kept.begin_step(Some(&x0), &xc);
            fresh.begin_step(Some(&x0), &xb);
            for (k, c) in colliders(step).iter().enumerate() {
                moved += kept.apply_in_step(k, c, &c.start, &c.end, 1e-3, &x0, &mut xc, &mut v, &w);
                fresh.apply_in_step(k, c, &c.start, &c.end, 1e-3, &x0, &mut xb, &mut vb, &w);
            }
            assert_eq!(fresh.skipped(), 0);
            x = xc.to_vec();
            assert!(x == xb.to_vec() && v == vb, "step {step}: the certificates changed the result");
            // What a certificate claims for the first collider (whose pass
            // sees the positions before any correction) is at most the exact
            // clearance of the triangle there.
            let sphere = colliders(step)[0];
            let Some(Some(c)) = kept.certs.first() else { continue };
            for (k, tile) in kept.tiles.iter().enumerate() {
                for &t in &tile.triangles {
                    let Some(claim) = c.left_at(t as usize, k, kept.step) else { continue };
                    let [a, b, d] =
                        kept.topo.triangles[t as usize].map(|i| sphere.end.inverse_apply(before[i as usize]));
                    let clear = -sphere.shape.triangle_deepest(a, b, d).0;
                    assert!(claim <= clear, "step {step}, triangle {t}: claims {claim} m clear, is {clear} m");
                    claims += 1;
                    tile_claims += usize::from(c.left_step[t as usize] != kept.step);
                }
            }
        }
        assert!(moved > 1000, "the cloth reached the colliders: {moved} corrections");
        assert!(kept.skipped() > 10_000, "the certificates skipped {} tests", kept.skipped());
        assert!(kept.skipped_by_tiles() > 2_000, "the tiles' certificates skipped {} tests", kept.skipped_by_tiles());
        assert!(tile_claims > 1_000 && claims > 20_000, "{claims} claims checked, {tile_claims} of them a tile's");
        assert!(kept.skipped_by_planes() > 5_000, "the kept planes skipped {} tests", kept.skipped_by_planes());
    }

    #[test]
    fn a_face_sliding_over_a_sphere_keeps_its_plane_until_it_comes_down() {
        // A 1 m cell, tilted 30 degrees (so that its box meets the sphere),
        // touches a sphere but for 0.1 mm at its middle and slides in its
        // plane, 10 um a step: its motion bound uses up its clearance within
        // 10 steps, but it stays beyond the plane its first test found, which
        // renews the clearance each time, so no test follows the first step's
        // (2 triangles a step, 200 steps). Then it also comes
        // down 10 um a step, past that plane and into contact: a pass kept
        // from step to step gives a new pass's bits at every step.
        let f = cell();
        let tilt = glam::DQuat::from_rotation_z(30f64.to_radians());
        let (along, up) = (tilt * DVec3::X, tilt * DVec3::Y);
        let c = -up * (0.3 + 1e-4);
        let fr = frame(Shape::Sphere { radius: 0.3 }, ShapeKind::Sphere, c, c);
        let w = vec![1.0; 4];
        let mut x: Vec<DVec3> = f.rest_positions.iter().map(|&p| tilt * DVec3::from_array(p)).collect();
        let mut v = vec![DVec3::ZERO; 4];
        let mut kept = FacePass::new(&f);
        let (mut moved, mut planes_sliding, mut skipped_sliding) = (0, 0, 0);
        for step in 0..240 {
            let x0 = Coords::from(&x[..]);
            for p in x.iter_mut() {
                *p += along * 1e-5 - up * if step >= 200 { 1e-5 } else { 0.0 };
            }
            let mut xc = Coords::from(&x[..]);
            let (mut xb, mut vb) = (xc.clone(), v.clone());
            let mut fresh = FacePass::new(&f);
            fresh.set_certificates(false);
            kept.begin_step(Some(&x0), &xc);
            fresh.begin_step(Some(&x0), &xb);
            moved += kept.apply_in_step(0, &fr, &fr.start, &fr.end, 1e-3, &x0, &mut xc, &mut v, &w);
            fresh.apply_in_step(0, &fr, &fr.start, &fr.end, 1e-3, &x0, &mut xb, &mut vb, &w);
            x = xc.to_vec();
            assert!(x == xb.to_vec() && v == vb, "step {step}: the kept planes changed the result");
            if step == 199 {
                (planes_sliding, skipped_sliding) = (kept.skipped_by_planes(), kept.skipped());
                assert_eq!(moved, 0, "no contact while sliding");
            }
        }
        assert_eq!(skipped_sliding, 2 * 199, "tests skipped while sliding, all but the first step's");
        assert!(planes_sliding >= 2 * 18, "the planes renewed the clearance {planes_sliding} times");
        assert!(moved > 0, "the cell came down into contact");
    }

    fn pass_depth(f: &Fabric, fr: &ColliderFrame, x: &Coords) -> f64 {
        FacePass::new(f).max_depth(&fr.shape, &fr.end, x)
    }

    #[test]
    fn pinned_vertices_stay_and_samples_follow_the_thickness() {
        let f = cell();
        let c = DVec3::new(0.0, -0.25, 0.0);
        let fr = frame(Shape::Sphere { radius: 0.3 }, ShapeKind::Sphere, c, c);
        let x0: Vec<DVec3> = f.rest_positions.iter().map(|&p| DVec3::from_array(p)).collect();
        let (x0, mut x, mut v) = (Coords::from(&x0[..]), Coords::from(&x0[..]), vec![DVec3::ZERO; 4]);
        let w = [0.0, 1.0, 1.0, 1.0];
        FacePass::new(&f).apply(&fr, &fr.start, &fr.end, 1e-3, &x0, &mut x, &mut v, &w);
        assert_eq!(x.get(0), x0.get(0));
        assert!(pass_depth(&f, &fr, &x) <= 1e-9);
        let rod = Shape::Capsule { a: DVec3::ZERO, b: DVec3::Y, radius: 0.01 };
        assert_eq!(face_samples(&rod, 0.005), 1);
        assert_eq!(face_samples(&rod, 0.032), 7);
        assert_eq!(face_samples(&Shape::Plane { normal: DVec3::Y }, 10.0), 1);
    }
}
