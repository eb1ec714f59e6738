//! Rust errors as Python exceptions, with the command-line program's messages.
use pyo3::exceptions::{PyFileNotFoundError, PyValueError};
use pyo3::PyErr;
use std::fmt::Display;

/// `ValueError(message)`.
pub fn value(e: impl Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// `ValueError` with the whole context chain of an `anyhow` error (as the CLI prints it).
pub fn chain(e: anyhow::Error) -> PyErr {
    PyValueError::new_err(format!("{e:#}"))
}

/// `FileNotFoundError(message)`.
pub fn not_found(what: &str, path: &std::path::Path) -> PyErr {
    PyFileNotFoundError::new_err(format!("{what} {} does not exist", path.display()))
}
