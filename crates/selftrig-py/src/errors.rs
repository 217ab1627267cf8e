//! Python exceptions and the panic guard.

use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};

// Their module is `selftrig`, where the package exports them: an exception raised on a Dask
// or Ray worker is pickled by that name and arrives as the same class.
pyo3::create_exception!(
    selftrig,
    ScenarioError,
    PyValueError,
    "A scenario that cannot be read or is not valid. Attributes: `file`, `key` (a dotted path \
     such as `strategy[2].nu[1]`, empty for file-level errors), `line` and `column` (1-based, \
     `None` where unknown), `message` (what is wrong); `str(err)` is the message the command \
     line prints."
);
pyo3::create_exception!(selftrig, SelftrigError, PyException, "Any other failure of selftrig (a computation that cannot be done, an internal error).");

/// `selftrig.ScenarioError` with its attributes set.
pub fn scenario_error(py: Python<'_>, e: &selftrig::scenario::ScenarioError) -> PyErr {
    let err = ScenarioError::new_err(e.to_string());
    let value = err.value(py);
    let (line, column) = match e.position {
        Some((l, c)) => (Some(l), Some(c)),
        None => (None, None),
    };
    // Setting attributes on a fresh exception instance cannot fail but for memory.
    let _ = value.setattr("file", e.file.as_str());
    let _ = value.setattr("key", e.key.as_str());
    let _ = value.setattr("line", line);
    let _ = value.setattr("column", column);
    let _ = value.setattr("message", e.message.as_str());
    err
}

/// `selftrig.SelftrigError` with `message`.
pub fn selftrig_error(message: impl std::fmt::Display) -> PyErr {
    SelftrigError::new_err(message.to_string())
}

/// Runs `f`, turning a panic into `SelftrigError` (the kernel survives; the message asks for
/// a bug report, since a panic is a bug).
pub fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_string());
            Err(selftrig_error(format!("internal error (please report it): {what}")))
        }
    }
}
