//! `irgail._native`: the Rust core of the `irgail` Python package (PyO3).
//!
//! Thin bindings only: the Gymnasium classes, the autoreset bookkeeping and the NumPy
//! conveniences live in `python/irgail/`; physics, datasets, policies and sampling are the
//! workspace's crates. Every error reaches Python as `ValueError` (or `FileNotFoundError`) with
//! the message the command-line program prints.
use pyo3::prelude::*;

mod data;
mod env;
mod errors;
mod families;
mod policy;
mod vec_env;

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<env::NativeEnv>()?;
    m.add_class::<vec_env::NativeVecEnv>()?;
    m.add_class::<policy::NativePolicy>()?;
    m.add_function(wrap_pyfunction!(families::families, m)?)?;
    m.add_function(wrap_pyfunction!(families::sample_configs, m)?)?;
    m.add_function(wrap_pyfunction!(data::load_dataset, m)?)?;
    m.add("__version__", irgail::expert::code_version())?;
    Ok(())
}
