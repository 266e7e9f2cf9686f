//! numpy arrays in and out: `(n, 3)` float64 points, `(m, 3)` int64 triangles.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::errors::scene_error;

/// Rows of three as an `(n, 3)` float64 array.
pub fn points_out<'py>(py: Python<'py>, rows: Vec<[f64; 3]>) -> Bound<'py, PyArray2<f64>> {
    let n = rows.len();
    let flat: Vec<f64> = rows.into_iter().flatten().collect();
    Array2::from_shape_vec((n, 3), flat).expect("n rows of 3").into_pyarray(py)
}

/// Rows of three indices as an `(m, 3)` int64 array.
pub fn indices_out<'py>(py: Python<'py>, rows: Vec<[usize; 3]>) -> Bound<'py, PyArray2<i64>> {
    let m = rows.len();
    let flat: Vec<i64> = rows.into_iter().flatten().map(|i| i as i64).collect();
    Array2::from_shape_vec((m, 3), flat).expect("m rows of 3").into_pyarray(py)
}

/// `a` (anything `numpy.asarray` takes) as `n` finite rows of three; a
/// `SceneError` naming `what` otherwise.
pub fn points_in(a: &Bound<'_, PyAny>, n: usize, what: &str) -> PyResult<Vec<[f64; 3]>> {
    let np = a.py().import("numpy")?;
    let arr = np.call_method1("asarray", (a, "float64")).map_err(|e| {
        scene_error(format!("{what}: cannot be read as float64 numbers ({e})\n  fix: give an ({n}, 3) array of floats"))
    })?;
    let arr = arr.cast::<PyArrayDyn<f64>>().map_err(|e| scene_error(format!("{what}: {e}")))?;
    let shape = arr.shape().to_vec();
    if shape != [n, 3] {
        let shape = shape.iter().map(|s| s.to_string()).collect::<Vec<_>>().join(", ");
        return Err(scene_error(format!(
            "{what}: the array has shape ({shape}); this scene has {n} points\n  fix: give an ({n}, 3) array, one row \
             [x, y, z] per point"
        )));
    }
    let view = arr.readonly();
    let view = view.as_array();
    let mut rows = Vec::with_capacity(n);
    for (i, r) in view.outer_iter().enumerate() {
        let row = [r[0], r[1], r[2]];
        if let Some(c) = row.iter().position(|x| !x.is_finite()) {
            return Err(scene_error(format!(
                "{what}: row {i}, column {c} is {}: every value must be finite\n  fix: replace the NaN or \
                 infinite entries",
                row[c]
            )));
        }
        rows.push(row);
    }
    Ok(rows)
}
