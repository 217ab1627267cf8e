//! Python exceptions and the panic guard.

use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};
use std::panic::{catch_unwind, AssertUnwindSafe};

// Their module is `selftrig`, where the package exports them: an exception raised on a Dask
// or Ray worker is pickled by that name and arrives as the same class.
pyo3::create_exception!(
    selftrig,
    SelftrigError,
    PyException,
    "Every failure of selftrig: an invalid scenario (`ScenarioError`), a computation that cannot be done, an internal error.\n\n\
     Examples\n\
     --------\n\
     >>> import selftrig\n\
     >>> try:\n\
     ...     selftrig.Scenario.example(\"rigid-body\").certify(radius=-1.0)\n\
     ... except selftrig.SelftrigError as e:\n\
     ...     print(\"radius\" in str(e))\n\
     True\n"
);

const SCENARIO_ERROR_DOC: &str = "A scenario that cannot be read or is not valid: a `SelftrigError` and a `ValueError`; \
     `str(err)` is the message the command line prints.

Attributes
----------
file : str
    The file (or the name given to the text).
key : str
    A dotted path such as `strategy[2].nu[1]`, empty for file-level errors.
line, column : int or None
    1-based, `None` where unknown.
message : str
    What is wrong.

Examples
--------
>>> import selftrig
>>> try:
...     selftrig.Scenario.from_toml('name = 1', 'bad.toml')
... except selftrig.ScenarioError as e:
...     print(e.file, e.line, isinstance(e, ValueError))
bad.toml 1 True
";

static SCENARIO_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();

/// `selftrig.ScenarioError`, a subclass of both `SelftrigError` and `ValueError` (made by
/// `type(name, bases, namespace)`: a class of two bases is not one `create_exception!` makes).
pub fn scenario_error_type(py: Python<'_>) -> PyResult<&Bound<'_, PyType>> {
    let t = SCENARIO_ERROR.get_or_try_init(py, || -> PyResult<Py<PyType>> {
        let bases = PyTuple::new(py, [py.get_type::<SelftrigError>(), py.get_type::<PyValueError>()])?;
        let namespace = PyDict::new(py);
        namespace.set_item("__module__", "selftrig")?;
        namespace.set_item("__doc__", SCENARIO_ERROR_DOC)?;
        let made = py.get_type::<PyType>().call1(("ScenarioError", bases, namespace))?;
        Ok(made.cast_into::<PyType>()?.unbind())
    })?;
    Ok(t.bind(py))
}

/// `selftrig.ScenarioError` with its attributes set.
pub fn scenario_error(py: Python<'_>, e: &selftrig::scenario::ScenarioError) -> PyErr {
    let value = match scenario_error_type(py).and_then(|t| t.call1((e.to_string(),))) {
        Ok(v) => v,
        Err(err) => return err,
    };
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
    PyErr::from_value(value)
}

/// `threads` of a Python call: `None` or at least 1 (a `ValueError` otherwise, as everywhere
/// in the package).
pub fn threads(threads: Option<usize>) -> PyResult<Option<usize>> {
    match threads {
        Some(0) => Err(PyValueError::new_err("threads must be a positive integer or None, got 0")),
        t => Ok(t),
    }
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
