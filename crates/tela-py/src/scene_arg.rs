//! A scene from whatever Python gives: a preset name, a path, TOML text, or a
//! dict with a scene file's keys. Every form goes through [`tela::Scene::parse`]
//! or [`tela::Scene::load`], so errors are the CLI's, key and fix included.

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use crate::errors::{from_scene, scene_error};

/// The scene `obj` names or holds, validated; refused when its time step is
/// above the stability estimate unless `force` (as `tela run` without `--force`).
pub fn load(obj: &Bound<'_, PyAny>, force: bool) -> PyResult<tela::Scene> {
    let (scene, origin) = if let Ok(d) = obj.cast::<PyDict>() {
        let table = to_toml_table(d, "")?;
        let text = toml::to_string(&table).map_err(|e| scene_error(format!("the scene dict: {e}")))?;
        (tela::Scene::parse(&text, "dict", "scene").map_err(from_scene)?, "dict".to_string())
    } else {
        let os = obj.py().import("os")?;
        let s: String = match os.call_method1("fspath", (obj,)) {
            Ok(p) => p.extract()?,
            Err(_) => {
                return Err(PyTypeError::new_err(format!(
                    "scene must be a preset name, a path, TOML text or a dict, not {}",
                    obj.get_type().name()?
                )))
            }
        };
        let is_named = std::path::Path::new(&s).exists() || tela::PRESETS.iter().any(|(n, _)| *n == s);
        // Text with a key or a table is TOML; anything else is a name (and NotFound lists the presets).
        if !is_named && (s.contains('=') || s.contains('[') || s.contains('\n')) {
            (tela::Scene::parse(&s, "<string>", "scene").map_err(from_scene)?, "<string>".to_string())
        } else {
            (tela::Scene::load(&s).map_err(from_scene)?, s)
        }
    };
    if !force {
        check_stable(&scene, &origin)?;
    }
    Ok(scene)
}

/// `tela run`'s refusal of a time step above the stability estimate.
fn check_stable(scene: &tela::Scene, origin: &str) -> PyResult<()> {
    let est = tela::estimate_stability(scene, scene.solver.integrator);
    if scene.solver.dt_s > est.dt_max_s {
        let e = tela::SceneError::Unstable {
            origin: origin.to_string(),
            dt_s: scene.solver.dt_s,
            stable_dt_s: est.dt_max_s,
            integrator: scene.solver.integrator.name().to_string(),
            reason: est.reason(),
        };
        // The CLI's fix names its flag; here it is the keyword.
        return Err(scene_error(e.to_string().replace("--force", "force=True")));
    }
    Ok(())
}

/// The resolved scene as a Python dict (through JSON: every f64 prints in
/// its shortest exact form, which Python parses back to the same bits).
pub fn to_dict<'py>(py: Python<'py>, scene: &tela::Scene) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(scene).map_err(|e| scene_error(e.to_string()))?;
    let value = py.import("json")?.call_method1("loads", (text,))?;
    strip_none(&value)?;
    Ok(value)
}

/// Drops `None` entries (an absent optional key), which TOML cannot hold.
fn strip_none(v: &Bound<'_, PyAny>) -> PyResult<()> {
    if let Ok(d) = v.cast::<PyDict>() {
        let none: Vec<Bound<'_, PyAny>> = d.iter().filter(|(_, x)| x.is_none()).map(|(k, _)| k).collect();
        for k in none {
            d.del_item(k)?;
        }
        for (_, x) in d.iter() {
            strip_none(&x)?;
        }
    } else if let Ok(l) = v.cast::<PyList>() {
        for x in l.iter() {
            strip_none(&x)?;
        }
    }
    Ok(())
}

fn to_toml_table(d: &Bound<'_, PyDict>, path: &str) -> PyResult<toml::Table> {
    let mut t = toml::Table::new();
    for (k, v) in d.iter() {
        let k: String =
            k.extract().map_err(|_| scene_error(format!("scene dict: key {k} at `{path}` is not a string")))?;
        let key = if path.is_empty() { k.clone() } else { format!("{path}.{k}") };
        if v.is_none() {
            continue;
        }
        t.insert(k, to_toml(&v, &key)?);
    }
    Ok(t)
}

/// One value: bools, ints, floats, strings, dicts, sequences, and numpy's
/// scalars and arrays (through `tolist`).
fn to_toml(v: &Bound<'_, PyAny>, key: &str) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        let i: i64 =
            v.extract().map_err(|_| scene_error(format!("scene dict: key `{key}`: {v} does not fit in 64 bits")))?;
        return Ok(toml::Value::Integer(i));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        return Ok(toml::Value::Table(to_toml_table(d, key)?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: PyResult<Vec<toml::Value>> =
            v.try_iter()?.enumerate().map(|(i, x)| to_toml(&x?, &format!("{key}[{i}]"))).collect();
        return Ok(toml::Value::Array(items?));
    }
    if v.hasattr("tolist")? {
        return to_toml(&v.call_method0("tolist")?, key);
    }
    Err(scene_error(format!(
        "scene dict: key `{key}`: a {} is not a scene value\n  fix: use a bool, int, float, str, list or dict",
        v.get_type().name()?
    )))
}
