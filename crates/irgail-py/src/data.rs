//! Transition datasets (`irgail collect`) as NumPy arrays.
use crate::errors::{not_found, value};
use irgail_core::dataset;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

fn matrix<'py, T: numpy::Element>(
    py: Python<'py>,
    v: Vec<T>,
    cols: usize,
) -> PyResult<Bound<'py, PyAny>> {
    let rows = v.len().checked_div(cols).unwrap_or(0);
    Ok(PyArray1::from_vec(py, v).reshape([rows, cols])?.into_any())
}

/// Reads and validates a dataset file; returns `{name: array}` and the JSON header text under
/// `header`.
#[pyfunction]
pub fn load_dataset(py: Python<'_>, path: PathBuf) -> PyResult<Bound<'_, PyDict>> {
    if !path.exists() {
        return Err(not_found("dataset", &path));
    }
    let (t, header) = dataset::load(&path).map_err(value)?;
    let d = PyDict::new(py);
    d.set_item("observations", matrix(py, t.s, t.obs_dim)?)?;
    d.set_item("actions", matrix(py, t.a, t.act_dim)?)?;
    d.set_item("next_observations", matrix(py, t.s_next, t.obs_dim)?)?;
    d.set_item("configs", matrix(py, t.c, t.cfg_dim)?)?;
    d.set_item("rewards", PyArray1::from_vec(py, t.reward))?;
    d.set_item("terminated", PyArray1::from_vec(py, t.terminated))?;
    d.set_item("truncated", PyArray1::from_vec(py, t.truncated))?;
    d.set_item("episode", PyArray1::from_vec(py, t.episode))?;
    d.set_item("robot", PyArray1::from_vec(py, t.robot))?;
    d.set_item("header", serde_json::to_string(&header).map_err(value)?)?;
    Ok(d)
}
