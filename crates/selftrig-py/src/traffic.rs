//! `traffic`: the document of `selftrig traffic FILE --strategy NAME --format json`, as JSON
//! text, computed with the GIL released.

use crate::errors::{guard, selftrig_error};
use crate::runs::parse_with;
use pyo3::prelude::*;
use selftrig::traffic::{traffic as build, TrafficOptions};
use std::collections::BTreeMap;

/// The traffic model of the `petc` strategy `strategy` at `depth` (the JSON document of the
/// command line). A refusal (not a `petc` strategy, a loop or rule that is not linear or
/// quadratic, a depth out of range) raises `SelftrigError` with the command line's message.
#[pyfunction]
#[pyo3(signature = (text, file, strategy, depth=1, files=None))]
fn traffic(py: Python<'_>, text: &str, file: &str, strategy: &str, depth: usize, files: Option<BTreeMap<String, String>>) -> PyResult<String> {
    guard(|| {
        let p = parse_with(py, text, file, files.as_ref())?;
        let o = TrafficOptions { depth, ..TrafficOptions::default() };
        let t = py.detach(|| build(&p, strategy, &o)).map_err(|e| selftrig_error(format!("{file}: {e}")))?;
        serde_json::to_string(&t).map_err(selftrig_error)
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(traffic, m)?)?;
    Ok(())
}
