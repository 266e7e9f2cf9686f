//! `Simulation.colliders`: views onto the simulation's colliders, whose pose
//! and contact settings can be changed between frames (docs/physics.md §4, §5).

use pyo3::exceptions::PyIndexError;
use pyo3::prelude::*;

use crate::errors::scene_error;
use crate::simulation::Simulation;

/// The simulation's colliders, in the scene's order: `len()`, indexing (negative too) and iteration.
#[pyclass(module = "tela._tela", name = "Colliders", frozen, sequence)]
pub struct Colliders {
    pub sim: Py<Simulation>,
}

#[pymethods]
impl Colliders {
    fn __len__(&self) -> usize {
        self.sim.get().lock().colliders().len()
    }

    fn __getitem__(&self, py: Python<'_>, k: isize) -> PyResult<Collider> {
        let n = self.__len__() as isize;
        let i = if k < 0 { k + n } else { k };
        if !(0..n).contains(&i) {
            return Err(PyIndexError::new_err(format!("collider {k}: the scene has {n} colliders")));
        }
        Ok(Collider { sim: self.sim.clone_ref(py), index: i as usize })
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let items: PyResult<Vec<String>> =
            (0..self.__len__()).map(|k| self.__getitem__(py, k as isize)?.__repr__()).collect();
        Ok(format!("[{}]", items?.join(", ")))
    }
}

/// One collider of a simulation. Reading a property reads the simulation's
/// collider as it stands at the start of the coming frame; setting one
/// applies from the coming frame on.
#[pyclass(module = "tela._tela", name = "Collider", frozen)]
pub struct Collider {
    sim: Py<Simulation>,
    index: usize,
}

impl Collider {
    fn with<R>(&self, f: impl FnOnce(&tela::Collider) -> R) -> R {
        let sim = self.sim.get().lock();
        f(&sim.colliders()[self.index])
    }
    fn key(&self, name: &str) -> String {
        format!("collider[{}].{name}", self.index)
    }
}

#[pymethods]
impl Collider {
    /// Its index in `Simulation.colliders`.
    #[getter]
    fn index(&self) -> usize {
        self.index
    }

    /// Its name in reports (`collider[k]`, `sphere` for the legacy `[sphere]`, or the scene's `name`).
    #[getter]
    fn name(&self) -> String {
        self.with(|c| c.name.clone())
    }

    /// `"sphere"`, `"capsule"`, `"plane"` or `"box"`.
    #[getter]
    fn shape(&self) -> &'static str {
        self.with(|c| c.kind.name())
    }

    /// Where its reference point stands, in m: a sphere's or box's centre, a
    /// capsule's midpoint, a plane's point. Setting it moves the collider
    /// there (as dragging it in the viewer: its motion goes on from there).
    #[getter]
    fn position(&self) -> [f64; 3] {
        self.with(|c| c.pose().translation)
    }

    #[setter]
    fn set_position(&self, p: [f64; 3]) -> PyResult<()> {
        if !p.iter().all(|x| x.is_finite()) {
            return Err(scene_error(format!("{} = {p:?}: every coordinate must be finite", self.key("position"))));
        }
        self.sim.get().lock().set_collider_position(self.index, p);
        Ok(())
    }

    /// Its rotation, a unit quaternion `[x, y, z, w]` (world = rotation * local + position).
    /// Settable unless the collider is keyframed.
    #[getter]
    fn rotation(&self) -> [f64; 4] {
        self.with(|c| c.pose().rotation)
    }

    #[setter]
    fn set_rotation(&self, q: [f64; 4]) -> PyResult<()> {
        self.sim.get().lock().set_collider_rotation(self.index, q).map_err(scene_error)
    }

    /// `"project"`, `"reflect"` or `"ray-sphere"` (spheres only) (docs/physics.md §5).
    #[getter]
    fn response(&self) -> &'static str {
        self.with(|c| c.contact.response.name())
    }

    #[setter]
    fn set_response(&self, r: &str) -> PyResult<()> {
        let key = self.key("response");
        let r: tela::Response = r.parse().map_err(|e: String| scene_error(format!("{key}: {e}")))?;
        self.sim.get().lock().set_response(self.index, r).map_err(|e| scene_error(format!("{key}: {e}")))
    }

    /// Coulomb friction `mu` >= 0 (`project` response).
    #[getter]
    fn friction(&self) -> f64 {
        self.with(|c| c.contact.friction)
    }

    #[setter]
    fn set_friction(&self, mu: f64) -> PyResult<()> {
        let e = self.restitution();
        self.sim.get().lock().set_contact_coefficients(self.index, e, mu).map_err(scene_error)
    }

    /// Restitution `e` in [0, 1] (`project` response).
    #[getter]
    fn restitution(&self) -> f64 {
        self.with(|c| c.contact.restitution)
    }

    #[setter]
    fn set_restitution(&self, e: f64) -> PyResult<()> {
        let mu = self.friction();
        self.sim.get().lock().set_contact_coefficients(self.index, e, mu).map_err(scene_error)
    }

    /// The radius offset `o` in m: the collision surface is `sdf - o` (docs/physics.md §5).
    #[getter]
    fn radius_offset_m(&self) -> f64 {
        self.with(|c| c.contact.offset)
    }

    /// `"static"`, `"lerp"` or `"keyframes"`.
    #[getter]
    fn motion(&self) -> &'static str {
        self.with(|c| match c.motion() {
            tela::Motion::Static => "static",
            tela::Motion::Lerp { .. } => "lerp",
            tela::Motion::Keyframes { .. } => "keyframes",
        })
    }

    fn __repr__(&self) -> PyResult<String> {
        Ok(self.with(|c| {
            let p = c.pose().translation;
            format!(
                "Collider({}, name={:?}, shape={:?}, position=[{}, {}, {}], response={:?}, friction={}, restitution={})",
                self.index,
                c.name,
                c.kind.name(),
                p[0],
                p[1],
                p[2],
                c.contact.response.name(),
                c.contact.friction,
                c.contact.restitution
            )
        }))
    }
}
