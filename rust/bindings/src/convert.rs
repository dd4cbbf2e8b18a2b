//! Array and tuple conversions shared by the classes.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;

use crate::errors::config_error;

pub(crate) fn points_to_py<'py>(py: Python<'py>, pts: &[[f32; 2]]) -> Bound<'py, PyArray2<f32>> {
    let v: Vec<f32> = pts.iter().flat_map(|p| [p[0], p[1]]).collect();
    Array2::from_shape_vec((pts.len(), 2), v)
        .expect("shape")
        .into_pyarray(py)
}

pub(crate) fn finite_pair(field: &str, p: (f32, f32)) -> PyResult<[f32; 2]> {
    if p.0.is_finite() && p.1.is_finite() {
        Ok([p.0, p.1])
    } else {
        Err(config_error(
            field,
            format!("got {p:?}, expected finite numbers"),
        ))
    }
}

pub(crate) fn pairs_to_py<'py>(
    py: Python<'py>,
    v: impl Iterator<Item = [f32; 2]>,
    n: usize,
) -> Bound<'py, PyArray2<f32>> {
    let flat: Vec<f32> = v.flatten().collect();
    Array2::from_shape_vec((n, 2), flat)
        .expect("shape")
        .into_pyarray(py)
}

pub(crate) fn rows2(a: &PyReadonlyArray2<'_, f32>, field: &str) -> PyResult<Vec<[f32; 2]>> {
    let v = a.as_array();
    if v.ncols() != 2 {
        return Err(config_error(
            field,
            format!("shape {:?}, expected (N, 2)", v.shape()),
        ));
    }
    Ok(v.rows().into_iter().map(|r| [r[0], r[1]]).collect())
}
