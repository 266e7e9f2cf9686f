//! Where the picture is taken from: named views, explicit eye/target, and the
//! framing that fits a scene's bounding box into the picture.
//!
//! Framing, for a view direction `d` (unit, from the target towards the eye):
//! 1. take the bounding sphere of the scene's box (centre `c`, radius `rho`);
//! 2. at the distance `rho / sin(fov / 2)` (`fov` the smaller of the vertical
//!    and horizontal field of view) the whole sphere, so the box, is in view;
//! 3. from there the eye moves in along `d` (bisection) as long as all eight
//!    corners of the box stay inside the middle 90 % of the picture;
//! 4. near and far planes bracket the box and the ground around it.

use glam::{Mat4, Vec3};

/// An axis-aligned box in m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// The corner with the smallest coordinates.
    pub min: Vec3,
    /// The corner with the largest coordinates.
    pub max: Vec3,
}

impl Bounds {
    /// The empty box (`include` grows it).
    pub const EMPTY: Bounds = Bounds { min: Vec3::splat(f32::INFINITY), max: Vec3::splat(f32::NEG_INFINITY) };

    /// The box around `points`; [`Bounds::EMPTY`] when there are none.
    pub fn of_points<'a>(points: impl IntoIterator<Item = &'a [f32; 3]>) -> Bounds {
        let mut b = Bounds::EMPTY;
        for p in points {
            b.include(Vec3::from(*p));
        }
        b
    }

    /// Grows the box to hold `p` (non-finite points are ignored).
    pub fn include(&mut self, p: Vec3) {
        if p.is_finite() {
            self.min = self.min.min(p);
            self.max = self.max.max(p);
        }
    }

    /// Grows the box to hold a sphere.
    pub fn include_sphere(&mut self, center: Vec3, radius: f32) {
        self.include(center - Vec3::splat(radius));
        self.include(center + Vec3::splat(radius));
    }

    /// The eight corners.
    pub fn corners(&self) -> [Vec3; 8] {
        std::array::from_fn(|i| {
            Vec3::new(
                if i & 1 == 0 { self.min.x } else { self.max.x },
                if i & 2 == 0 { self.min.y } else { self.max.y },
                if i & 4 == 0 { self.min.z } else { self.max.z },
            )
        })
    }

    /// Whether the box holds no point.
    pub fn is_empty(&self) -> bool {
        !(self.min.x <= self.max.x && self.min.y <= self.max.y && self.min.z <= self.max.z)
    }

    /// The middle of the box (the origin when empty).
    pub fn center(&self) -> Vec3 {
        if self.is_empty() {
            Vec3::ZERO
        } else {
            0.5 * (self.min + self.max)
        }
    }

    /// Radius of the bounding sphere (at least 1 cm, so a point still frames).
    pub fn radius(&self) -> f32 {
        if self.is_empty() {
            1.0
        } else {
            (0.5 * (self.max - self.min).length()).max(0.01)
        }
    }
}

/// A direction to look from, or an explicit eye and target.
///
/// Parsed from text (`"front"`, `"back"`, `"side"`, `"top"`, `"default"`, or
/// `"EX,EY,EZ:TX,TY,TZ"` for an eye and a target in m), as `--view`/`--camera` take it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum View {
    /// Three-quarter view from +x, +y, +z (azimuth 35 deg, elevation 25 deg).
    #[default]
    Default,
    /// From +z looking towards -z, 15 deg above the horizon.
    Front,
    /// From -z looking towards +z, 15 deg above the horizon.
    Back,
    /// From +x looking towards -x, 15 deg above the horizon.
    Side,
    /// From straight above, +z at the bottom of the picture.
    Top,
    /// From below, looking up: the underside of the cloth (+z at the bottom).
    Below,
    /// An explicit eye and target in m.
    LookAt {
        /// Where the camera is.
        eye: [f32; 3],
        /// What it looks at.
        target: [f32; 3],
    },
}

impl View {
    /// The named views, for help texts.
    pub const NAMED: [View; 6] = [View::Default, View::Front, View::Back, View::Side, View::Top, View::Below];

    /// The view's name (`"eye:target"` for an explicit one).
    pub fn name(&self) -> String {
        match self {
            View::Default => "default".into(),
            View::Front => "front".into(),
            View::Back => "back".into(),
            View::Side => "side".into(),
            View::Top => "top".into(),
            View::Below => "below".into(),
            View::LookAt { eye, target } => {
                format!("{},{},{}:{},{},{}", eye[0], eye[1], eye[2], target[0], target[1], target[2])
            }
        }
    }

    /// Unit vector from the target towards the eye, and the up vector, for a named view.
    fn direction(&self) -> Option<(Vec3, Vec3)> {
        let elev = 15f32.to_radians();
        let (s, c) = elev.sin_cos();
        Some(match self {
            View::Default => {
                let (az, el) = (35f32.to_radians(), 25f32.to_radians());
                (Vec3::new(az.sin() * el.cos(), el.sin(), az.cos() * el.cos()), Vec3::Y)
            }
            View::Front => (Vec3::new(0.0, s, c), Vec3::Y),
            View::Back => (Vec3::new(0.0, s, -c), Vec3::Y),
            View::Side => (Vec3::new(c, s, 0.0), Vec3::Y),
            View::Top => (Vec3::Y, Vec3::NEG_Z),
            View::Below => (Vec3::NEG_Y, Vec3::Z),
            View::LookAt { .. } => return None,
        })
    }
}

impl std::fmt::Display for View {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name())
    }
}

impl std::str::FromStr for View {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let s = s.trim();
        for v in View::NAMED {
            if v.name() == s {
                return Ok(v);
            }
        }
        let bad = || {
            format!(
                "unknown view `{s}`: use default, front, back, side, top, below, or an eye and target \
                 in m as `EX,EY,EZ:TX,TY,TZ` (e.g. `1.5,1.2,2:0,0.5,0`)"
            )
        };
        let (eye, target) = s.split_once(':').ok_or_else(bad)?;
        let vec = |t: &str| -> Result<[f32; 3], String> {
            let v: Vec<f32> =
                t.split(',').map(|x| x.trim().parse::<f32>()).collect::<Result<_, _>>().map_err(|_| bad())?;
            match v[..] {
                [x, y, z] if x.is_finite() && y.is_finite() && z.is_finite() => Ok([x, y, z]),
                _ => Err(bad()),
            }
        };
        let (eye, target) = (vec(eye)?, vec(target)?);
        if eye == target {
            return Err(format!("view `{s}`: the eye and the target must differ"));
        }
        Ok(View::LookAt { eye, target })
    }
}

/// A perspective camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Eye position in m.
    pub eye: Vec3,
    /// Point looked at in m.
    pub target: Vec3,
    /// Up direction (need not be orthogonal to the view direction).
    pub up: Vec3,
    /// Vertical field of view in degrees (default: 35).
    pub fov_y_deg: f32,
    /// Near clip distance in m.
    pub near: f32,
    /// Far clip distance in m.
    pub far: f32,
}

/// Vertical field of view of framed cameras, in degrees.
pub const DEFAULT_FOV_Y_DEG: f32 = 35.0;

impl Camera {
    /// A camera at `eye` looking at `target`, clip planes from the distance between them.
    pub fn look_at(eye: Vec3, target: Vec3) -> Camera {
        let d = (eye - target).length().max(1e-3);
        let dir = (eye - target) / d;
        // Looking straight up or down: any horizontal up vector does.
        let up = if dir.cross(Vec3::Y).length() < 1e-3 { Vec3::NEG_Z } else { Vec3::Y };
        Camera { eye, target, up, fov_y_deg: DEFAULT_FOV_Y_DEG, near: d * 0.01, far: d * 20.0 }
    }

    /// The camera for `view` that fits `bounds` into a picture of `aspect` (width / height).
    pub fn framing(view: View, bounds: &Bounds, aspect: f32) -> Camera {
        let center = bounds.center();
        let rho = bounds.radius();
        let Some((dir, up)) = view.direction() else {
            let View::LookAt { eye, target } = view else { unreachable!("named views have a direction") };
            let mut cam = Camera::look_at(Vec3::from(eye), Vec3::from(target));
            let d = (cam.eye - cam.target).length();
            cam.near = (d - 4.0 * rho).max(d * 0.01);
            cam.far = d + 20.0 * rho;
            return cam;
        };
        let fov_y = DEFAULT_FOV_Y_DEG.to_radians();
        let fov_x = 2.0 * ((fov_y / 2.0).tan() * aspect.max(1e-3)).atan();
        let half = 0.5 * fov_y.min(fov_x);
        // The bounding sphere always fits at this distance; then move in as far
        // as every corner of the box still lands inside the picture's inner 90 %.
        let far_enough = rho / half.sin() * 1.05;
        let at = |dist: f32| Camera {
            eye: center + dir * dist,
            target: center,
            up,
            fov_y_deg: DEFAULT_FOV_Y_DEG,
            near: (dist - 4.0 * rho).max(dist * 0.02),
            far: dist + 20.0 * rho,
        };
        let fits = |cam: &Camera| {
            let vp = cam.view_proj(aspect);
            bounds.corners().iter().all(|&c| {
                let clip = vp * c.extend(1.0);
                clip.w > cam.near && (clip.x / clip.w).abs() <= 0.9 && (clip.y / clip.w).abs() <= 0.9
            })
        };
        let (mut lo, mut hi) = (0.0f32, far_enough);
        if bounds.is_empty() || !fits(&at(hi)) {
            return at(hi);
        }
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if fits(&at(mid)) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        at(hi)
    }

    /// View-from-world matrix (right-handed, looking down -z).
    pub fn view_matrix(&self) -> Mat4 {
        glam::camera::rh::view::look_at_mat4(self.eye, self.target, self.up)
    }

    /// Projection with wgpu's depth range 0..1.
    pub fn projection(&self, aspect: f32) -> Mat4 {
        // wgpu: depth 0..1, y up in NDC, as Direct3D.
        glam::camera::rh::proj::directx::perspective(self.fov_y_deg.to_radians(), aspect.max(1e-3), self.near, self.far)
    }

    /// Clip-from-world matrix for a picture of `aspect` (width / height).
    pub fn view_proj(&self, aspect: f32) -> Mat4 {
        self.projection(aspect) * self.view_matrix()
    }

    /// Where a world point lands in a picture of `width x height` pixels (x right,
    /// y down), or `None` behind the eye.
    pub fn project(&self, p: Vec3, width: u32, height: u32) -> Option<(f32, f32)> {
        let clip = self.view_proj(width as f32 / height as f32) * p.extend(1.0);
        if clip.w <= 0.0 {
            return None;
        }
        let ndc = clip.truncate() / clip.w;
        Some(((ndc.x * 0.5 + 0.5) * width as f32, (0.5 - ndc.y * 0.5) * height as f32))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn views_parse_by_name_and_as_eye_target() {
        for v in View::NAMED {
            assert_eq!(v.name().parse::<View>().unwrap(), v);
        }
        let v: View = "1.5,1.2,2:0,0.5,0".parse().unwrap();
        assert_eq!(v, View::LookAt { eye: [1.5, 1.2, 2.0], target: [0.0, 0.5, 0.0] });
        assert!("sideways".parse::<View>().is_err());
        assert!("1,2:3,4,5".parse::<View>().is_err());
    }

    #[test]
    fn framing_keeps_every_corner_in_the_picture() {
        let b = Bounds { min: Vec3::new(-0.5, 0.0, -0.5), max: Vec3::new(0.5, 1.0, 0.5) };
        for v in View::NAMED {
            let cam = Camera::framing(v, &b, 16.0 / 9.0);
            for i in 0..8 {
                let c = Vec3::new(
                    if i & 1 == 0 { b.min.x } else { b.max.x },
                    if i & 2 == 0 { b.min.y } else { b.max.y },
                    if i & 4 == 0 { b.min.z } else { b.max.z },
                );
                let (x, y) = cam.project(c, 160, 90).unwrap();
                assert!((0.0..=160.0).contains(&x) && (0.0..=90.0).contains(&y), "{v}: corner {c} at {x}, {y}");
            }
        }
    }
}
