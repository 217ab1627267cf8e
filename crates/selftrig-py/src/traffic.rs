//! `traffic`: the document of `selftrig traffic FILE --strategy NAME --format json`, as JSON
//! text, computed with the GIL released.

use crate::errors::{guard, selftrig_error};
use crate::runs::parse_with;
use pyo3::prelude::*;
use selftrig::traffic::{build, Kind, TrafficOptions};
use std::collections::BTreeMap;

/// The traffic model of the strategy `strategy` (the JSON document of the command line):
/// `kind` `"petc"` (regions of a `petc` strategy on a linear loop, `depth`) or `"timing"`
/// (cells of `|x_k| <= radius` with certified timing, `bisections`, `cap`); `None` chooses by
/// the strategy's kind; `format` `"json"` (the document), `"text"`, `"dot"` or `"uppaal"`
/// (the command line's outputs). A refusal raises `SelftrigError` with the command line's
/// message.
#[pyfunction]
#[pyo3(signature = (text, file, strategy, depth=1, kind=None, radius=None, bisections=4, cap=1.0, files=None, format="json"))]
#[allow(clippy::too_many_arguments)]
fn traffic(
    py: Python<'_>,
    text: &str,
    file: &str,
    strategy: &str,
    depth: usize,
    kind: Option<&str>,
    radius: Option<f64>,
    bisections: u32,
    cap: f64,
    files: Option<BTreeMap<String, String>>,
    format: &str,
) -> PyResult<String> {
    guard(|| {
        let kind = match kind {
            None => None,
            Some("petc") => Some(Kind::Petc),
            Some("timing") => Some(Kind::Timing),
            Some(other) => return Err(pyo3::exceptions::PyValueError::new_err(format!("kind must be \"petc\" or \"timing\", got {other:?}"))),
        };
        if !["json", "text", "dot", "uppaal"].contains(&format) {
            return Err(pyo3::exceptions::PyValueError::new_err(format!("format must be \"json\", \"text\", \"dot\" or \"uppaal\", got {format:?}")));
        }
        let p = parse_with(py, text, file, files.as_ref())?;
        let o = TrafficOptions { kind, depth, radius, bisections, cap, ..TrafficOptions::default() };
        let t = py.detach(|| build(&p, strategy, &o)).map_err(|e| selftrig_error(format!("{file}: {e}")))?;
        match format {
            "json" => serde_json::to_string(&t).map_err(selftrig_error),
            "text" => Ok(t.text()),
            "dot" => Ok(t.dot()),
            _ => Ok(t.uppaal()),
        }
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(traffic, m)?)?;
    Ok(())
}
