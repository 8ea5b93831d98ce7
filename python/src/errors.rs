//! Rust errors and panics as the Python exceptions of `phorce.errors`.

use std::panic::{AssertUnwindSafe, catch_unwind};

use pyo3::prelude::*;

/// The exception classes of `phorce/errors.py`, by name.
#[derive(Clone, Copy, Debug)]
pub enum Kind {
    /// `BadInputError` (a `ValueError`): what the CLI reports with exit code 2.
    BadInput,
    /// `RunFailedError` (a `RuntimeError`): what the CLI reports with exit code 1.
    Failed,
    /// `InternalError`: a Rust panic caught at the boundary.
    Internal,
}

impl Kind {
    fn class_name(self) -> &'static str {
        match self {
            Kind::BadInput => "BadInputError",
            Kind::Failed => "RunFailedError",
            Kind::Internal => "InternalError",
        }
    }
}

/// A `phorce.errors` exception of `kind` with `message`. Falls back to `ValueError` /
/// `RuntimeError` if the Python module cannot be imported (the native module used alone).
pub fn error(kind: Kind, message: impl Into<String>) -> PyErr {
    let message = message.into();
    Python::attach(|py| {
        let made = py
            .import("phorce.errors")
            .and_then(|m| m.getattr(kind.class_name()))
            .and_then(|cls| cls.call1((message.clone(),)));
        match made {
            Ok(value) => PyErr::from_value(value),
            Err(_) => match kind {
                Kind::BadInput => pyo3::exceptions::PyValueError::new_err(message),
                _ => pyo3::exceptions::PyRuntimeError::new_err(message),
            },
        }
    })
}

/// `BadInputError(message)`.
pub fn bad_input(message: impl std::fmt::Display) -> PyErr {
    error(Kind::BadInput, message.to_string())
}

/// `RunFailedError(message)`.
pub fn failed(message: impl std::fmt::Display) -> PyErr {
    error(Kind::Failed, message.to_string())
}

/// Runs `f`, turning a Rust panic into `InternalError` (with the panic's message) instead of
/// unwinding into the interpreter.
pub fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| (*s).to_owned())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_owned());
            Err(error(
                Kind::Internal,
                format!("internal error in phorce (a Rust panic, please report it): {what}"),
            ))
        }
    }
}
