//! Scenes as data: the TOML scene format, its defaults, and validation.
//!
//! This module is the one place where every parameter is documented with its
//! unit and default. Units are SI throughout: metres, kilograms, seconds; y is up.
//!
//! | key | unit | default | meaning |
//! |---|---|---|---|
//! | `name` | - | file stem | scene name, used in reports |
//! | `cloth.nx`, `cloth.ny` | points | 32, 32 | grid resolution along the cloth's two axes (at least 2 points in all, at most 16,777,216 = 4096 x 4096, and within the machine's memory: see below) |
//! | `cloth.width_m`, `cloth.height_m` | m | 1.0, 1.0 | cloth extent along its first and second axis |
//! | `cloth.mass_kg` | kg | 512.0 | total mass, split evenly over the points |
//! | `cloth.plane` | - | `"xz"` | `"xz"`: horizontal, i along +x, j along +z; `"xy"`: vertical, i along +x, j along -y |
//! | `cloth.origin_m` | m | [-0.5, 1.0, -0.5] | position of grid point (0, 0) |
//! | `cloth.pins` | grid index | [] | pinned points as `[i, j]`; negative counts from the end (`-1` = last); at most one per grid point |
//! | `cloth.rest_length_scale` | - | 1.0 | spring rest lengths as a multiple of the starting spacing (< 1: starts stretched) |
//! | `springs.<type>.enabled` | - | structural, shear: true; bend: false | whether that spring type exists |
//! | `springs.<type>.k_n_per_m` | N/m | 35000.0 | stiffness `k` |
//! | `springs.<type>.c_ns_per_m` | N s/m | 100.0 | damping `c` along the spring axis |
//! | `solver.integrator` | - | `"rk4"` | `"rk4"`, `"symplectic-euler"`, `"verlet"` or `"xpbd"` (position-based, small steps: docs/physics.md §10) |
//! | `solver.dt_s` | s | 5e-6 | time step of `rk4`, `symplectic-euler` and `verlet` (`xpbd` ignores it) |
//! | `solver.substeps` | steps | 400 | steps per frame of `rk4`, `symplectic-euler` and `verlet` (1 to 10,000,000; `xpbd` ignores it) |
//! | `solver.xpbd_frame_s` | s | 1/60 | `xpbd`: a frame's simulated time (in (0, 1]) |
//! | `solver.xpbd_substeps` | steps | 20 | `xpbd`: substeps per frame, one constraint iteration each (1 to 10,000,000); the substep is `xpbd_frame_s / xpbd_substeps` |
//! | `solver.frames` | frames | 800 | frames a run makes unless told otherwise (1 to 1,000,000,000) |
//! | `solver.gravity_m_s2` | m/s^2 | [0, -9.80665, 0] | gravity |
//! | `collision.response` | - | `"ray-sphere"` | the `[sphere]`'s response: `"reflect"` (paper method 1), `"ray-sphere"` (method 2) or `"project"` |
//! | `collision.radius_offset` | - | true | grow the `[sphere]`'s collision radius by `o = sqrt(r^2 + l^2/2) - r` |
//! | `collision.faces` | - | false | the `[sphere]` keeps every cloth triangle outside, not only the points (see `collider.faces`) |
//! | `sphere.center_m` | m | [0, 0.5, 0] | sphere centre at frame 0 |
//! | `sphere.radius_m` | m | 0.3 | true radius `r` |
//! | `sphere.motion` | - | `{ kind = "static" }` | see `collider.motion` |
//! | `collider` | - | [] | `[[collider]]` tables: the colliders besides `[sphere]`; at most 4096 colliders in all |
//! | `collider.shape` | - | required | `"sphere"`, `"capsule"`, `"plane"` or `"box"` |
//! | `collider.name` | - | `collider[k]` | name in reports |
//! | `collider.center_m` | m | required | sphere: centre; box: centre |
//! | `collider.radius_m` | m | required | sphere, capsule: true radius `r` (> 0) |
//! | `collider.a_m`, `collider.b_m` | m | required | capsule: the end points of its axis |
//! | `collider.point_m` | m | required | plane: a point on it |
//! | `collider.normal` | - | required | plane: its normal (any length > 0); the cloth stays on the side it points to |
//! | `collider.half_extents_m` | m | required | box: half its size along its own axes (each > 0) |
//! | `collider.rotation_deg` | deg | [0, 0, 0] | box: Euler angles about x, then y, then z |
//! | `collider.rounding_m` | m | 0 | box: radius of its rounded edges (at most the smallest half extent) |
//! | `collider.response` | - | `"project"` | `"project"` (with friction and restitution), `"reflect"`, or `"ray-sphere"` (spheres only) |
//! | `collider.radius_offset` | - | true | grow the collision surface by the radius offset: `o = sqrt(r^2 + l^2/2) - r` for spheres and capsules, the same with `r = rounding_m` for a rounded box, 0 for planes and sharp boxes |
//! | `collider.restitution` | - | 0 | `e` in [0, 1]: the normal relative speed after contact is `e` times that before (`project`) |
//! | `collider.friction` | - | 0 | Coulomb `mu` >= 0: the tangential relative speed drops by `mu` times the normal speed change (`project`) |
//! | `collider.faces` | - | false | face-aware contact (docs/physics.md §9): after the point response of each step, push every cloth triangle that reaches inside the true surface, or passed through it during the step, back out |
//! | `collider.motion` | - | `{ kind = "static" }` | `{ kind = "lerp", ... }` or `{ kind = "keyframes", ... }` |
//! | `*.motion.target_m` | m | [0, 0.5, -0.5] | lerp: where the reference point (centre, capsule midpoint, plane point) goes |
//! | `*.motion.factor` | 1/frame | 0.003 | lerp: per-frame factor toward the target |
//! | `*.motion.switch_within_m` | m | 0.01 | lerp: the target swaps ends once the reference point is this close |
//! | `*.motion.times_s` | s | required | keyframes: key times, strictly increasing; at most 1,000,000 keys |
//! | `*.motion.positions_m` | m | required | keyframes: translation of the shape as defined, one per key |
//! | `*.motion.rotations_deg` | deg | none | keyframes (capsule, box): Euler XYZ rotation about the reference point, one per key |
//! | `*.motion.loop` | - | false | keyframes: repeat from the first key after the last |
//!
//! Within a frame every collider moves linearly (rotations by slerp) from its
//! pose at the frame's start to its pose at the frame's end, so every step sees
//! its true pose. A scene without `[sphere]` and `[[collider]]` has no
//! collider. Unknown keys are an error, and so is a key that the collider's
//! shape does not use.
//!
//! Memory: before anything is allocated, validation estimates what the scene
//! needs, about 700 B a point (f64 state with its low parts, the integrator's
//! stage buffers and sums, springs, metrics scratch: 1024 x 1024 points with
//! every spring type measured 650 B a point), 1 B per point per collider (the
//! GPU's per-collider metrics partials) and 48 B a key, and refuses a scene
//! that needs more than the machine has (its physical memory, or the cgroup's
//! limit where one is set), saying how much it needs and which count makes it.

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

use crate::error::SceneError;

/// The presets shipped with tela, by name, embedded so they work from any directory.
pub const PRESETS: &[(&str, &str)] = &[
    ("paper-static", include_str!("../../../scenes/paper-static.toml")),
    ("paper-moving", include_str!("../../../scenes/paper-moving.toml")),
    ("drape-bend", include_str!("../../../scenes/drape-bend.toml")),
    ("drape-table", include_str!("../../../scenes/drape-table.toml")),
    ("capsule-arm", include_str!("../../../scenes/capsule-arm.toml")),
    ("slope", include_str!("../../../scenes/slope.toml")),
    ("sphere-field", include_str!("../../../scenes/sphere-field.toml")),
    ("rod-sweep", include_str!("../../../scenes/rod-sweep.toml")),
];

/// A whole scene: cloth, springs, solver settings, collision and collider.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Scene name (default: the file stem or preset name).
    #[serde(default)]
    pub name: String,
    /// The cloth: grid, size, mass, placement, pins.
    #[serde(default)]
    pub cloth: ClothParams,
    /// The spring types and their constants.
    #[serde(default)]
    pub springs: SpringParams,
    /// Integrator, time step, frames, gravity.
    #[serde(default)]
    pub solver: SolverParams,
    /// The `[sphere]`'s response and offset (the original format).
    #[serde(default)]
    pub collision: CollisionParams,
    /// The sphere collider of the original format; none if the table is absent.
    #[serde(default)]
    pub sphere: Option<SphereParams>,
    /// `[[collider]]` tables.
    #[serde(default, rename = "collider", skip_serializing_if = "Vec::is_empty")]
    pub colliders: Vec<ColliderParams>,
}

/// Which plane the cloth grid starts in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Plane {
    /// Horizontal: grid i along +x, j along +z.
    #[default]
    Xz,
    /// Vertical: grid i along +x, j along -y (hanging down from the origin).
    Xy,
}

/// `[cloth]`: the grid and where it starts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ClothParams {
    /// Points along the first axis (default: 32).
    pub nx: i64,
    /// Points along the second axis (default: 32).
    pub ny: i64,
    /// Extent along the first axis in m (default: 1.0).
    pub width_m: f64,
    /// Extent along the second axis in m (default: 1.0).
    pub height_m: f64,
    /// Total mass in kg (default: 512.0).
    pub mass_kg: f64,
    /// Starting plane (default: xz).
    pub plane: Plane,
    /// Position of grid point (0, 0) in m (default: [-0.5, 1.0, -0.5]).
    pub origin_m: [f64; 3],
    /// Pinned grid points `[i, j]`; negative indices count from the end (default: none).
    pub pins: Vec<[i64; 2]>,
    /// Spring rest lengths as a multiple of the starting spacing (default: 1.0;
    /// below 1 the cloth starts stretched).
    pub rest_length_scale: f64,
}

impl Default for ClothParams {
    fn default() -> Self {
        Self {
            nx: 32,
            ny: 32,
            width_m: 1.0,
            height_m: 1.0,
            mass_kg: 512.0,
            plane: Plane::Xz,
            origin_m: [-0.5, 1.0, -0.5],
            pins: Vec::new(),
            rest_length_scale: 1.0,
        }
    }
}

/// One spring type's switch and constants.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpringFamilyParams {
    /// Whether this spring type exists.
    pub enabled: bool,
    /// Stiffness in N/m (default: 35000).
    #[serde(default = "default_k")]
    pub k_n_per_m: f64,
    /// Damping along the spring axis in N s/m (default: 100).
    #[serde(default = "default_c")]
    pub c_ns_per_m: f64,
}

fn default_k() -> f64 {
    35000.0
}
fn default_c() -> f64 {
    100.0
}

impl SpringFamilyParams {
    fn on() -> Self {
        Self { enabled: true, k_n_per_m: default_k(), c_ns_per_m: default_c() }
    }
    fn off() -> Self {
        Self { enabled: false, ..Self::on() }
    }
}

/// `[springs]`: each spring type.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpringParams {
    /// Grid neighbours, rest length = spacing (default: on).
    pub structural: SpringFamilyParams,
    /// Both diagonals of each cell (default: on).
    pub shear: SpringFamilyParams,
    /// Neighbours two apart (default: off).
    pub bend: SpringFamilyParams,
}

impl Default for SpringParams {
    fn default() -> Self {
        Self { structural: SpringFamilyParams::on(), shear: SpringFamilyParams::on(), bend: SpringFamilyParams::off() }
    }
}

/// Time integrator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Integrator {
    /// Classic 4th-order Runge-Kutta, the paper's (4 force evaluations a step).
    #[default]
    Rk4,
    /// Semi-implicit Euler: v += dt a(x, v); x += dt v (1 evaluation).
    SymplecticEuler,
    /// Velocity Verlet; damping sees the predicted end-of-step velocity (1 evaluation).
    Verlet,
    /// Extended position-based dynamics with small substeps (docs/physics.md §10):
    /// one Jacobi iteration of distance constraints per substep.
    Xpbd,
}

impl Integrator {
    /// Every integrator.
    pub const ALL: [Integrator; 4] = [Self::Rk4, Self::SymplecticEuler, Self::Verlet, Self::Xpbd];
    /// The name used in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Rk4 => "rk4",
            Self::SymplecticEuler => "symplectic-euler",
            Self::Verlet => "verlet",
            Self::Xpbd => "xpbd",
        }
    }
    /// Force evaluations per step (XPBD: constraint passes per substep).
    pub fn stages(self) -> u32 {
        match self {
            Self::Rk4 => 4,
            Self::SymplecticEuler | Self::Verlet => 1,
            Self::Xpbd => 2,
        }
    }
}

impl std::str::FromStr for Integrator {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|i| i.name() == s)
            .ok_or_else(|| format!("unknown integrator `{s}`: use rk4, symplectic-euler, verlet or xpbd"))
    }
}

/// `[solver]`: time stepping.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolverParams {
    /// Integrator (default: rk4).
    pub integrator: Integrator,
    /// Time step in s (default: 5e-6).
    pub dt_s: f64,
    /// Steps per frame (default: 400).
    pub substeps: i64,
    /// Frames a run makes unless told otherwise (default: 800).
    pub frames: i64,
    /// Gravity in m/s^2 (default: [0, -9.80665, 0]).
    pub gravity_m_s2: [f64; 3],
    /// XPBD: a frame's simulated time in s (default: 1/60).
    pub xpbd_frame_s: f64,
    /// XPBD: substeps per frame (default: 20).
    pub xpbd_substeps: i64,
}

/// `solver.xpbd_frame_s`'s default: a 60 Hz frame.
pub const XPBD_FRAME_S: f64 = 1.0 / 60.0;
/// `solver.xpbd_substeps`'s default.
pub const XPBD_SUBSTEPS: i64 = 20;

impl Default for SolverParams {
    fn default() -> Self {
        Self {
            integrator: Integrator::Rk4,
            dt_s: 5e-6,
            substeps: 400,
            frames: 800,
            gravity_m_s2: [0.0, -9.80665, 0.0],
            xpbd_frame_s: XPBD_FRAME_S,
            xpbd_substeps: XPBD_SUBSTEPS,
        }
    }
}

/// Collision response (docs/physics.md §5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, Hash)]
#[serde(rename_all = "kebab-case")]
pub enum Response {
    /// Method 1: reflect an approaching velocity on the outward normal; position kept.
    Reflect,
    /// Method 2: move the point to where its step's ray meets the sphere, then reflect.
    #[default]
    RaySphere,
    /// Method 2 generalised: the path relative to the collider, then restitution
    /// and Coulomb friction on the relative velocity.
    Project,
}

impl Response {
    /// Every response.
    pub const ALL: [Response; 3] = [Self::Reflect, Self::RaySphere, Self::Project];
    /// The paper's two methods.
    pub const PAPER: [Response; 2] = [Self::Reflect, Self::RaySphere];
    /// The name used in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Reflect => "reflect",
            Self::RaySphere => "ray-sphere",
            Self::Project => "project",
        }
    }
}

impl std::str::FromStr for Response {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|r| r.name() == s)
            .ok_or_else(|| format!("unknown response `{s}`: use reflect, ray-sphere or project"))
    }
}

/// `[collision]`: how the original format's `[sphere]` responds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CollisionParams {
    /// Response method (default: ray-sphere).
    pub response: Response,
    /// Grow the collision radius by the offset of eq. (13) (default: true).
    pub radius_offset: bool,
    /// Keep every cloth triangle outside the sphere, not only the points (default: false).
    #[serde(skip_serializing_if = "is_false")]
    pub faces: bool,
}

impl Default for CollisionParams {
    fn default() -> Self {
        Self { response: Response::RaySphere, radius_offset: true, faces: false }
    }
}

fn is_false(b: &bool) -> bool {
    !*b
}

/// `[sphere]`: the original format's one sphere collider.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereParams {
    /// Centre at frame 0 in m (default: [0, 0.5, 0]).
    #[serde(default = "default_center")]
    pub center_m: [f64; 3],
    /// True radius in m (default: 0.3).
    #[serde(default = "default_radius")]
    pub radius_m: f64,
    /// How the centre moves (default: static).
    #[serde(default)]
    pub motion: Motion,
}

fn default_center() -> [f64; 3] {
    [0.0, 0.5, 0.0]
}
fn default_radius() -> f64 {
    0.3
}

/// How a collider moves from frame to frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Motion {
    /// Never moves (unless dragged).
    #[default]
    Static,
    /// The paper's back-and-forth: each frame `centre = lerp(centre, target, factor)`;
    /// once within `switch_within_m` of the target, the target swaps to the other end.
    Lerp {
        /// The far end in m; the near end is `center_m` (default: [0, 0.5, -0.5]).
        #[serde(default = "default_target")]
        target_m: [f64; 3],
        /// Lerp factor per frame (default: 0.003).
        #[serde(default = "default_factor")]
        factor: f64,
        /// Distance at which the target swaps ends, in m (default: 0.01).
        #[serde(default = "default_switch")]
        switch_within_m: f64,
    },
    /// Piecewise linear between keys (rotations by slerp).
    Keyframes {
        /// Key times in s, strictly increasing.
        times_s: Vec<f64>,
        /// Translation of the shape as defined at each key, in m.
        positions_m: Vec<[f64; 3]>,
        /// Euler XYZ rotation in degrees about the reference point at each key (capsules, boxes).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        rotations_deg: Option<Vec<[f64; 3]>>,
        /// Start again from the first key after the last (default: false).
        #[serde(default, rename = "loop")]
        looping: bool,
    },
}

/// A collider's shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Hash)]
#[serde(rename_all = "kebab-case")]
pub enum ShapeKind {
    /// `center_m`, `radius_m`.
    Sphere,
    /// `a_m`, `b_m`, `radius_m`.
    Capsule,
    /// `point_m`, `normal`: a half-space.
    Plane,
    /// `center_m`, `half_extents_m`, `rotation_deg`, `rounding_m`.
    Box,
}

impl ShapeKind {
    /// The name used in scene files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Sphere => "sphere",
            Self::Capsule => "capsule",
            Self::Plane => "plane",
            Self::Box => "box",
        }
    }
}

/// One `[[collider]]` table. Which geometry keys apply depends on `shape`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ColliderParams {
    /// The shape (required).
    pub shape: ShapeKind,
    /// Name in reports (default: `collider[k]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Sphere, box: centre in m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center_m: Option<[f64; 3]>,
    /// Sphere, capsule: true radius in m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius_m: Option<f64>,
    /// Capsule: first end of the axis, in m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub a_m: Option<[f64; 3]>,
    /// Capsule: second end of the axis, in m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub b_m: Option<[f64; 3]>,
    /// Plane: a point on it, in m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub point_m: Option<[f64; 3]>,
    /// Plane: the normal of its outside.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal: Option<[f64; 3]>,
    /// Box: half size along its axes, in m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub half_extents_m: Option<[f64; 3]>,
    /// Box: Euler XYZ rotation in degrees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation_deg: Option<[f64; 3]>,
    /// Box: edge rounding radius in m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rounding_m: Option<f64>,
    /// Response (default: project).
    #[serde(default = "default_collider_response")]
    pub response: Response,
    /// Grow the collision surface by the radius offset (default: true).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius_offset: Option<bool>,
    /// Restitution `e` in [0, 1] (default: 0).
    #[serde(default)]
    pub restitution: f64,
    /// Coulomb friction `mu` >= 0 (default: 0).
    #[serde(default)]
    pub friction: f64,
    /// Face-aware contact: keep every cloth triangle outside (default: false).
    #[serde(default, skip_serializing_if = "is_false")]
    pub faces: bool,
    /// Motion (default: static).
    #[serde(default)]
    pub motion: Motion,
}

fn default_collider_response() -> Response {
    Response::Project
}

impl ColliderParams {
    /// A sphere collider with default settings.
    pub fn sphere(center_m: [f64; 3], radius_m: f64) -> Self {
        Self {
            shape: ShapeKind::Sphere,
            name: None,
            center_m: Some(center_m),
            radius_m: Some(radius_m),
            a_m: None,
            b_m: None,
            point_m: None,
            normal: None,
            half_extents_m: None,
            rotation_deg: None,
            rounding_m: None,
            response: Response::Project,
            radius_offset: None,
            restitution: 0.0,
            friction: 0.0,
            faces: false,
            motion: Motion::Static,
        }
    }

    /// The geometry keys given, by name.
    fn given(&self) -> [(&'static str, bool); 9] {
        [
            ("center_m", self.center_m.is_some()),
            ("radius_m", self.radius_m.is_some()),
            ("a_m", self.a_m.is_some()),
            ("b_m", self.b_m.is_some()),
            ("point_m", self.point_m.is_some()),
            ("normal", self.normal.is_some()),
            ("half_extents_m", self.half_extents_m.is_some()),
            ("rotation_deg", self.rotation_deg.is_some()),
            ("rounding_m", self.rounding_m.is_some()),
        ]
    }
}

fn default_target() -> [f64; 3] {
    [0.0, 0.5, -0.5]
}
fn default_factor() -> f64 {
    0.003
}
fn default_switch() -> f64 {
    0.01
}

impl Scene {
    /// Loads a preset by name or a scene file by path, then validates it.
    pub fn load(name_or_path: &str) -> Result<Scene, SceneError> {
        let path = Path::new(name_or_path);
        if path.exists() {
            return Self::from_file(path);
        }
        if let Some((name, text)) = PRESETS.iter().find(|(n, _)| *n == name_or_path) {
            return Self::parse(text, &format!("preset {name}"), name);
        }
        Err(SceneError::NotFound {
            what: name_or_path.to_string(),
            presets: PRESETS.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", "),
        })
    }

    /// Loads and validates a scene file.
    pub fn from_file(path: &Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| SceneError::Io { path: PathBuf::from(path), message: e.to_string() })?;
        let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("scene");
        Self::parse(&text, &path.display().to_string(), stem)
    }

    /// Parses and validates scene text; `origin` names the source in errors.
    pub fn parse(text: &str, origin: &str, default_name: &str) -> Result<Scene, SceneError> {
        let mut scene: Scene = toml::from_str(text)
            .map_err(|e| SceneError::Syntax { origin: origin.to_string(), message: e.to_string() })?;
        if scene.name.is_empty() {
            scene.name = default_name.to_string();
        }
        scene.validate().map_err(|invalid| SceneError::Invalid {
            origin: origin.to_string(),
            key: invalid.key,
            problem: invalid.problem,
            fix: invalid.fix,
        })?;
        Ok(scene)
    }

    /// The scene as TOML (it parses back to the same scene).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a validated scene always serializes")
    }

    /// Points along the first axis.
    pub fn nx(&self) -> usize {
        self.cloth.nx as usize
    }
    /// Points along the second axis.
    pub fn ny(&self) -> usize {
        self.cloth.ny as usize
    }
    /// Mass points.
    pub fn points(&self) -> usize {
        self.nx() * self.ny()
    }
    /// Steps per frame: `solver.substeps`, or `solver.xpbd_substeps` under XPBD.
    pub fn substeps(&self) -> u32 {
        match self.solver.integrator {
            Integrator::Xpbd => self.solver.xpbd_substeps as u32,
            _ => self.solver.substeps as u32,
        }
    }

    /// One step in s: `solver.dt_s`, or `xpbd_frame_s / xpbd_substeps` under XPBD.
    pub fn step_s(&self) -> f64 {
        match self.solver.integrator {
            Integrator::Xpbd => self.solver.xpbd_frame_s / self.solver.xpbd_substeps as f64,
            _ => self.solver.dt_s,
        }
    }

    /// One frame's simulated time in s.
    pub fn frame_s(&self) -> f64 {
        self.step_s() * self.substeps() as f64
    }

    /// Pinned points as resolved grid coordinates `(i, j)`.
    pub fn resolved_pins(&self) -> Vec<(usize, usize)> {
        let mut pins: Vec<(usize, usize)> = self
            .cloth
            .pins
            .iter()
            .map(|&[i, j]| (resolve_index(i, self.cloth.nx).unwrap_or(0), resolve_index(j, self.cloth.ny).unwrap_or(0)))
            .collect();
        pins.sort_unstable();
        pins.dedup();
        pins
    }

    /// Checks every value a solver relies on; the first problem found is returned.
    pub fn validate(&self) -> Result<(), Invalid> {
        let c = &self.cloth;
        check(
            c.nx >= 1,
            "cloth.nx",
            c.nx,
            "must be at least 1",
            "set cloth.nx to the number of points along the first axis, e.g. 32",
        )?;
        check(
            c.ny >= 1,
            "cloth.ny",
            c.ny,
            "must be at least 1",
            "set cloth.ny to the number of points along the second axis, e.g. 32",
        )?;
        // In i128: a product of two i64 cannot overflow it.
        let points = c.nx as i128 * c.ny as i128;
        if points > MAX_POINTS as i128 {
            return Err(Invalid {
                key: "cloth.nx * cloth.ny".into(),
                problem: format!(
                    "cloth.nx = {} and cloth.ny = {} make {points} points, more than the most a cloth may have \
                     ({MAX_POINTS} = 4096 x 4096); they would need about {} of memory ({BYTES_PER_POINT} B a point){}",
                    c.nx,
                    c.ny,
                    bytes_text(points as f64 * BYTES_PER_POINT as f64),
                    machine_memory()
                        .map_or(String::new(), |m| format!(" and this machine has {}", bytes_text(m as f64)))
                ),
                fix: "use a smaller grid, e.g. cloth.nx = cloth.ny = 256".into(),
            });
        }
        check(
            points >= 2,
            "cloth.nx * cloth.ny",
            points,
            "is fewer than 2 points",
            "give the cloth at least two points",
        )?;
        check(
            c.pins.len() as i128 <= points,
            "cloth.pins",
            format!("{} pins", c.pins.len()),
            &format!("are more than the cloth's {points} points"),
            "list each pinned point once",
        )?;
        positive("cloth.width_m", c.width_m, "give the cloth's extent in metres, e.g. 1.0")?;
        positive("cloth.height_m", c.height_m, "give the cloth's extent in metres, e.g. 1.0")?;
        positive("cloth.mass_kg", c.mass_kg, "give the cloth's total mass in kg, e.g. 512.0")?;
        check(
            c.rest_length_scale.is_finite() && c.rest_length_scale > 0.0,
            "cloth.rest_length_scale",
            c.rest_length_scale,
            "must be a finite number > 0",
            "use 1.0 for a cloth that starts at rest, below 1 for one that starts stretched",
        )?;
        finite3("cloth.origin_m", c.origin_m)?;
        for (n, &[i, j]) in c.pins.iter().enumerate() {
            let key = format!("cloth.pins[{n}]");
            check(
                resolve_index(i, c.nx).is_some() && resolve_index(j, c.ny).is_some(),
                &key,
                format!("[{i}, {j}]"),
                &format!("is outside the {} x {} grid", c.nx, c.ny),
                &format!("use i in 0..{} and j in 0..{} (or -1 for the last)", c.nx, c.ny),
            )?;
        }
        for (name, f) in
            [("structural", &self.springs.structural), ("shear", &self.springs.shear), ("bend", &self.springs.bend)]
        {
            if f.enabled {
                positive(&format!("springs.{name}.k_n_per_m"), f.k_n_per_m, "give a stiffness in N/m, e.g. 35000.0")?;
                non_negative(
                    &format!("springs.{name}.c_ns_per_m"),
                    f.c_ns_per_m,
                    "give a damping in N s/m (0 for none), e.g. 100.0",
                )?;
            }
        }
        check(
            self.springs.structural.enabled || self.springs.shear.enabled || self.springs.bend.enabled,
            "springs",
            "all disabled",
            "leaves the cloth without springs",
            "enable at least springs.structural",
        )?;
        let s = &self.solver;
        positive("solver.dt_s", s.dt_s, "give the time step in seconds, e.g. 5e-6")?;
        check(
            s.dt_s <= 0.1,
            "solver.dt_s",
            s.dt_s,
            "is more than 0.1 s",
            "use a time step well below the stable estimate `tela info` prints",
        )?;
        check(
            (1..=MAX_SUBSTEPS).contains(&s.substeps),
            "solver.substeps",
            s.substeps,
            &format!("must lie in 1..={MAX_SUBSTEPS}"),
            "set the steps per frame, e.g. 400",
        )?;
        check(
            (1..=MAX_FRAMES).contains(&s.frames),
            "solver.frames",
            s.frames,
            &format!("must lie in 1..={MAX_FRAMES}"),
            "set the default frame count, e.g. 800",
        )?;
        finite3("solver.gravity_m_s2", s.gravity_m_s2)?;
        check(
            s.xpbd_frame_s.is_finite() && s.xpbd_frame_s > 0.0 && s.xpbd_frame_s <= 1.0,
            "solver.xpbd_frame_s",
            s.xpbd_frame_s,
            "must lie in (0, 1]",
            "give an XPBD frame's simulated time in seconds, e.g. 0.016666666666666666 (60 Hz)",
        )?;
        check(
            (1..=MAX_SUBSTEPS).contains(&s.xpbd_substeps),
            "solver.xpbd_substeps",
            s.xpbd_substeps,
            &format!("must lie in 1..={MAX_SUBSTEPS}"),
            "set the XPBD substeps per frame, e.g. 20",
        )?;
        if let Some(sp) = &self.sphere {
            finite3("sphere.center_m", sp.center_m)?;
            positive("sphere.radius_m", sp.radius_m, "give the sphere's radius in metres, e.g. 0.3")?;
            validate_motion("sphere.motion", &sp.motion, ShapeKind::Sphere)?;
        }
        let colliders = self.colliders.len() + usize::from(self.sphere.is_some());
        check(
            colliders <= MAX_COLLIDERS,
            "collider",
            format!("{colliders} colliders"),
            &format!("are more than the most a scene may have ({MAX_COLLIDERS})"),
            "merge or drop colliders",
        )?;
        for (k, c) in self.colliders.iter().enumerate() {
            validate_collider(&format!("collider[{k}]"), c)?;
        }
        match machine_memory() {
            Some(have) => self.check_memory(have),
            None => Ok(()),
        }
    }

    /// Refuses the scene if it needs more than `have` bytes (see the module
    /// docs), naming the count that makes most of it.
    fn check_memory(&self, have: u64) -> Result<(), Invalid> {
        let points = self.cloth.nx as f64 * self.cloth.ny as f64;
        let motions = self.sphere.iter().map(|s| &s.motion).chain(self.colliders.iter().map(|c| &c.motion));
        let keys: f64 = motions
            .map(|m| match m {
                Motion::Keyframes { times_s, .. } => times_s.len() as f64,
                _ => 0.0,
            })
            .sum();
        let colliders = (self.colliders.len() + usize::from(self.sphere.is_some())) as f64;
        let parts = [
            ("cloth.nx * cloth.ny", points * BYTES_PER_POINT as f64, format!("{points} points x {BYTES_PER_POINT} B")),
            ("collider", colliders * points, format!("{colliders} colliders x {points} points x 1 B")),
            ("collider[k].motion.times_s", keys * BYTES_PER_KEY as f64, format!("{keys} keys x {BYTES_PER_KEY} B")),
        ];
        let need: f64 = parts.iter().map(|p| p.1).sum();
        if need <= have as f64 {
            return Ok(());
        }
        let (key, _, _) = parts.iter().max_by(|a, b| a.1.total_cmp(&b.1)).expect("three parts");
        Err(Invalid {
            key: key.to_string(),
            problem: format!(
                "the scene would need about {} of memory ({}) and this machine has {}",
                bytes_text(need),
                parts.iter().filter(|p| p.1 > 0.0).map(|p| p.2.as_str()).collect::<Vec<_>>().join(" + "),
                bytes_text(have as f64)
            ),
            fix: format!("make `{key}` smaller"),
        })
    }

    /// Every collider with its name: the original format's `[sphere]` (with
    /// `[collision]`'s response and offset) first, then each `[[collider]]`.
    pub fn resolved_colliders(&self) -> Vec<(String, ColliderParams)> {
        let legacy = self.sphere.as_ref().map(|s| {
            let mut p = ColliderParams::sphere(s.center_m, s.radius_m);
            p.response = self.collision.response;
            p.radius_offset = Some(self.collision.radius_offset);
            p.faces = self.collision.faces;
            p.motion = s.motion.clone();
            ("sphere".to_string(), p)
        });
        let listed = self
            .colliders
            .iter()
            .enumerate()
            .map(|(k, c)| (c.name.clone().unwrap_or_else(|| format!("collider[{k}]")), c.clone()));
        legacy.into_iter().chain(listed).collect()
    }

    /// Gives every collider `response` (the command line's `--method`).
    /// `ray-sphere` is given to spheres only; other shapes keep theirs.
    pub fn set_response_all(&mut self, response: Response) {
        self.collision.response = response;
        for c in &mut self.colliders {
            if response != Response::RaySphere || c.shape == ShapeKind::Sphere {
                c.response = response;
            }
        }
    }

    /// Switches face-aware contact (docs/physics.md §9) of every collider on or off.
    pub fn set_faces_all(&mut self, on: bool) {
        self.collision.faces = on;
        for c in &mut self.colliders {
            c.faces = on;
        }
    }

    /// Switches the radius offset of every collider on or off.
    pub fn set_radius_offset_all(&mut self, on: bool) {
        self.collision.radius_offset = on;
        for c in &mut self.colliders {
            c.radius_offset = Some(on);
        }
    }
}

fn validate_collider(key: &str, c: &ColliderParams) -> Result<(), Invalid> {
    let shape = c.shape.name();
    let (needs, allows): (&[&str], &[&str]) = match c.shape {
        ShapeKind::Sphere => (&["center_m", "radius_m"], &[]),
        ShapeKind::Capsule => (&["a_m", "b_m", "radius_m"], &[]),
        ShapeKind::Plane => (&["point_m", "normal"], &[]),
        ShapeKind::Box => (&["center_m", "half_extents_m"], &["rotation_deg", "rounding_m"]),
    };
    for (name, given) in c.given() {
        let k = format!("{key}.{name}");
        if needs.contains(&name) {
            check(
                given,
                &k,
                "missing",
                &format!("is required for a {shape}"),
                &format!("add `{name} = ...` to {key}"),
            )?;
        } else {
            check(
                !given || allows.contains(&name),
                &k,
                "given",
                &format!("is not a key of a {shape}"),
                &format!("remove it, or use the keys of a {shape}: {}", [needs, allows].concat().join(", ")),
            )?;
        }
    }
    let v3 = |k: &str, v: Option<[f64; 3]>| finite3(&format!("{key}.{k}"), v.unwrap_or_default());
    for (k, v) in [("center_m", c.center_m), ("a_m", c.a_m), ("b_m", c.b_m), ("point_m", c.point_m)] {
        v3(k, v)?;
    }
    if let Some(r) = c.radius_m {
        positive(&format!("{key}.radius_m"), r, &format!("give the {shape}'s radius in metres, e.g. 0.1"))?;
    }
    if let Some(n) = c.normal {
        v3("normal", Some(n))?;
        let len = n.iter().map(|x| x * x).sum::<f64>().sqrt();
        check(
            len > 1e-12,
            &format!("{key}.normal"),
            format!("{n:?}"),
            "is a zero vector: a plane needs a direction",
            "give the direction the cloth stays on, e.g. [0, 1, 0] for a floor",
        )?;
    }
    if let Some(h) = c.half_extents_m {
        v3("half_extents_m", Some(h))?;
        check(
            h.iter().all(|&x| x > 0.0),
            &format!("{key}.half_extents_m"),
            format!("{h:?}"),
            "must all be > 0",
            "give half the box's size along each of its axes in metres, e.g. [0.4, 0.05, 0.3]",
        )?;
        if let Some(r) = c.rounding_m {
            let min = h.iter().cloned().fold(f64::INFINITY, f64::min);
            check(
                r.is_finite() && r >= 0.0 && r <= min,
                &format!("{key}.rounding_m"),
                r,
                &format!("must lie in [0, {min}] (the smallest half extent)"),
                "give the edge radius in metres, or leave it out for sharp edges",
            )?;
        }
    }
    if let Some(r) = c.rotation_deg {
        v3("rotation_deg", Some(r))?;
    }
    check(
        c.response != Response::RaySphere || c.shape == ShapeKind::Sphere,
        &format!("{key}.response"),
        "\"ray-sphere\"",
        &format!("applies to spheres only, and this collider is a {shape}"),
        "use \"project\" (method 2 generalised to every shape) or \"reflect\"",
    )?;
    check(
        c.restitution.is_finite() && (0.0..=1.0).contains(&c.restitution),
        &format!("{key}.restitution"),
        c.restitution,
        "must lie in [0, 1]",
        "give e: 0 for no bounce, 1 for a perfectly elastic one",
    )?;
    check(
        c.friction.is_finite() && c.friction >= 0.0,
        &format!("{key}.friction"),
        c.friction,
        "must be a finite number >= 0",
        "give the Coulomb coefficient mu, e.g. 0.4 (0 for none)",
    )?;
    validate_motion(&format!("{key}.motion"), &c.motion, c.shape)
}

/// Most points a cloth may have (4096 x 4096).
const MAX_POINTS: i64 = 16_777_216;
/// Most colliders, `[sphere]` included.
const MAX_COLLIDERS: usize = 4096;
/// Most keys of one keyframed motion.
const MAX_KEYS: usize = 1_000_000;
/// Most steps per frame.
const MAX_SUBSTEPS: i64 = 10_000_000;
/// Most frames a run makes by default.
const MAX_FRAMES: i64 = 1_000_000_000;
/// Memory a point needs, rounded up from 650 B measured (see the module docs).
const BYTES_PER_POINT: u64 = 700;
/// Memory a key needs: its time, translation and rotation, as parsed and as poses.
const BYTES_PER_KEY: u64 = 48;

/// The machine's memory in bytes: physical memory, or the cgroup's limit if lower.
fn machine_memory() -> Option<u64> {
    static MEMORY: std::sync::OnceLock<Option<u64>> = std::sync::OnceLock::new();
    *MEMORY.get_or_init(|| {
        let total = std::fs::read_to_string("/proc/meminfo").ok().and_then(|s| {
            let line = s.lines().find(|l| l.starts_with("MemTotal:"))?;
            line.split_whitespace().nth(1)?.parse::<u64>().ok().map(|kib| kib * 1024)
        });
        let limit =
            std::fs::read_to_string("/sys/fs/cgroup/memory.max").ok().and_then(|s| s.trim().parse::<u64>().ok());
        match (total, limit) {
            (Some(t), Some(l)) => Some(t.min(l)),
            (t, l) => t.or(l),
        }
    })
}

/// Bytes in words, e.g. `7.0 TB`.
fn bytes_text(b: f64) -> String {
    let units = ["B", "kB", "MB", "GB", "TB", "PB", "EB", "ZB", "YB"];
    let k = ((b.max(1.0).log10() / 3.0).floor() as usize).min(units.len() - 1);
    format!("{:.1} {}", b / 1000f64.powi(k as i32), units[k])
}

fn validate_motion(key: &str, m: &Motion, shape: ShapeKind) -> Result<(), Invalid> {
    match m {
        Motion::Static => Ok(()),
        Motion::Lerp { target_m, factor, switch_within_m } => {
            finite3(&format!("{key}.target_m"), *target_m)?;
            check(
                factor.is_finite() && *factor > 0.0 && *factor <= 1.0,
                &format!("{key}.factor"),
                factor,
                "must lie in (0, 1]",
                "give the per-frame lerp factor, e.g. 0.003",
            )?;
            positive(
                &format!("{key}.switch_within_m"),
                *switch_within_m,
                "give the switch distance in metres, e.g. 0.01",
            )
        }
        Motion::Keyframes { times_s, positions_m, rotations_deg, .. } => {
            check(
                !times_s.is_empty(),
                &format!("{key}.times_s"),
                "[]",
                "is empty",
                "give at least one key time in seconds, e.g. [0.0, 1.0]",
            )?;
            check(
                times_s.len() <= MAX_KEYS,
                &format!("{key}.times_s"),
                format!("{} keys", times_s.len()),
                &format!("are more than the most a motion may have ({MAX_KEYS})"),
                "sample the motion more coarsely",
            )?;
            for (k, t) in times_s.iter().enumerate() {
                check(t.is_finite(), &format!("{key}.times_s[{k}]"), t, "is not finite", "give times in seconds")?;
                if k > 0 {
                    check(
                        *t > times_s[k - 1],
                        &format!("{key}.times_s[{k}]"),
                        t,
                        &format!("does not increase (the key before is at {} s)", times_s[k - 1]),
                        "list key times in strictly increasing order",
                    )?;
                }
            }
            check(
                positions_m.len() == times_s.len(),
                &format!("{key}.positions_m"),
                format!("{} keys", positions_m.len()),
                &format!("must have one entry per key time ({})", times_s.len()),
                "give one translation [x, y, z] per entry of times_s",
            )?;
            for (k, p) in positions_m.iter().enumerate() {
                finite3(&format!("{key}.positions_m[{k}]"), *p)?;
            }
            if let Some(r) = rotations_deg {
                check(
                    matches!(shape, ShapeKind::Capsule | ShapeKind::Box),
                    &format!("{key}.rotations_deg"),
                    "given",
                    &format!("applies to capsules and boxes, not a {}", shape.name()),
                    "remove rotations_deg",
                )?;
                check(
                    r.len() == times_s.len(),
                    &format!("{key}.rotations_deg"),
                    format!("{} keys", r.len()),
                    &format!("must have one entry per key time ({})", times_s.len()),
                    "give one rotation [x, y, z] in degrees per entry of times_s",
                )?;
                for (k, p) in r.iter().enumerate() {
                    finite3(&format!("{key}.rotations_deg[{k}]"), *p)?;
                }
            }
            Ok(())
        }
    }
}

/// A validation failure: which key, what is wrong, what would fix it.
#[derive(Debug, Clone, PartialEq)]
pub struct Invalid {
    /// The key, e.g. `cloth.nx` or `collider[2].normal`.
    pub key: String,
    /// What is wrong with its value.
    pub problem: String,
    /// What would fix it.
    pub fix: String,
}

fn check(ok: bool, key: &str, value: impl std::fmt::Display, problem: &str, fix: &str) -> Result<(), Invalid> {
    if ok {
        Ok(())
    } else {
        Err(Invalid { key: key.to_string(), problem: format!("{value} {problem}"), fix: fix.to_string() })
    }
}

fn positive(key: &str, v: f64, fix: &str) -> Result<(), Invalid> {
    check(v.is_finite() && v > 0.0, key, v, "must be a finite number > 0", fix)
}

fn non_negative(key: &str, v: f64, fix: &str) -> Result<(), Invalid> {
    check(v.is_finite() && v >= 0.0, key, v, "must be a finite number >= 0", fix)
}

fn finite3(key: &str, v: [f64; 3]) -> Result<(), Invalid> {
    check(
        v.iter().all(|x| x.is_finite()),
        key,
        format!("{v:?}"),
        "must be three finite numbers",
        "give [x, y, z] in metres",
    )
}

/// Python-style index: negative counts from the end.
fn resolve_index(i: i64, n: i64) -> Option<usize> {
    let r = if i < 0 { n + i } else { i };
    (0..n).contains(&r).then_some(r as usize)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_parse_and_match_spec() {
        let s = Scene::load("paper-static").unwrap();
        assert_eq!((s.nx(), s.ny()), (32, 32));
        assert_eq!(s.resolved_pins(), vec![(0, 0), (31, 0)]);
        assert_eq!(s.solver.dt_s, 5e-6);
        assert_eq!(s.solver.substeps, 400);
        assert!(!s.springs.bend.enabled);
        let m = Scene::load("paper-moving").unwrap();
        assert!(matches!(m.sphere.unwrap().motion, Motion::Lerp { .. }));
    }

    #[test]
    fn unknown_key_is_an_error() {
        let e = Scene::parse("[cloth]\nnx = 4\nwidht_m = 1.0\n", "t.toml", "t").unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("t.toml") && msg.contains("widht_m"), "{msg}");
    }

    #[test]
    fn bad_values_name_key_and_fix() {
        for (text, key) in [
            ("[cloth]\nnx = 0\n", "cloth.nx"),
            ("[cloth]\nmass_kg = -1.0\n", "cloth.mass_kg"),
            ("[cloth]\npins = [[40, 0]]\n", "cloth.pins[0]"),
            ("[sphere]\nradius_m = 0.0\n", "sphere.radius_m"),
            ("[solver]\ndt_s = nan\n", "solver.dt_s"),
        ] {
            let e = Scene::parse(text, "bad.toml", "bad").unwrap_err();
            let msg = e.to_string();
            assert!(msg.contains(key) && msg.contains("bad.toml") && msg.contains("fix"), "{msg}");
        }
    }

    #[test]
    fn counts_past_their_maximum_are_refused_before_any_allocation() {
        for (text, key, words) in [
            ("[cloth]\nnx = 100000\nny = 100000\n", "cloth.nx * cloth.ny", "cloth.nx = 100000 and cloth.ny = 100000"),
            // 2^32 x 2^32 wraps to 0 in i64: refused as too many, not too few.
            ("[cloth]\nnx = 4294967296\nny = 4294967296\n", "cloth.nx * cloth.ny", "4096 x 4096"),
            ("[solver]\nsubsteps = 4294967297\n", "solver.substeps", "10000000"),
            ("[solver]\nframes = 10000000000\n", "solver.frames", "1000000000"),
            ("[cloth]\nnx = 2\nny = 1\npins = [[0, 0], [1, 0], [0, 0]]\n", "cloth.pins", "3 pins"),
        ] {
            let msg = Scene::parse(text, "big.toml", "big").unwrap_err().to_string();
            assert!(msg.contains(key) && msg.contains(words) && msg.contains("fix"), "{msg}");
        }
        let msg = Scene::parse("[cloth]\nnx = 100000\nny = 100000\n", "big.toml", "big").unwrap_err().to_string();
        assert!(msg.contains("7.0 TB") && msg.contains("700 B a point"), "{msg}");
        let planes = "[[collider]]\nshape = \"plane\"\npoint_m = [0, 0, 0]\nnormal = [0, 1, 0]\n".repeat(4096);
        let msg = Scene::parse(&format!("[sphere]\n{planes}"), "many.toml", "many").unwrap_err().to_string();
        assert!(msg.contains("`collider`") && msg.contains("4097 colliders"), "{msg}");
        assert!(Scene::parse(&planes, "many.toml", "many").is_ok(), "4096 colliders are allowed");
    }

    #[test]
    fn a_scene_needing_more_memory_than_the_machine_has_says_how_much_and_why() {
        let s = Scene::load("paper-static").unwrap();
        // 1024 points x 700 B + 1 collider x 1024 points x 1 B = 717,824 B.
        assert!(s.check_memory(717_824).is_ok());
        let e = s.check_memory(717_823).unwrap_err();
        assert_eq!(e.key, "cloth.nx * cloth.ny");
        assert!(e.problem.contains("717.8 kB") && e.problem.contains("1024 points x 700 B"), "{}", e.problem);
        // Keys can be what makes most of it.
        let mut k = s.clone();
        let times: Vec<f64> = (0..20_000).map(|t| t as f64).collect();
        k.sphere.as_mut().unwrap().motion = Motion::Keyframes {
            positions_m: vec![[0.0; 3]; times.len()],
            times_s: times,
            rotations_deg: None,
            looping: false,
        };
        assert_eq!(k.check_memory(1_000_000).unwrap_err().key, "collider[k].motion.times_s");
    }

    #[test]
    fn round_trips_through_toml() {
        let s = Scene::load("paper-moving").unwrap();
        let back = Scene::parse(&s.to_toml(), "round-trip", "x").unwrap();
        assert_eq!(s, back);
    }
}
