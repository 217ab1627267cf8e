//! `certify` and `certify --timing`: the documents of the command line's JSON outputs and
//! their text reports (as the command line prints them), computed with the GIL released.

use crate::errors::{guard, selftrig_error};
use crate::runs::parse_with;
use pyo3::prelude::*;
use selftrig::certify::timing::{tabulate, TimingError, TimingOptions};
use selftrig::certify::{certify as run, CertifyOptions};
use std::collections::BTreeMap;

/// The document of `selftrig certify FILE --radius R --format json`, its text, and whether
/// every claim was proved.
#[pyfunction]
#[pyo3(signature = (text, file, radius, strategy=None, max_boxes=200_000, seed=1, order=4, threads=None, delay=None, losses=None, files=None))]
#[allow(clippy::too_many_arguments)]
fn certify(
    py: Python<'_>,
    text: &str,
    file: &str,
    radius: f64,
    strategy: Option<String>,
    max_boxes: usize,
    seed: u64,
    order: usize,
    threads: Option<usize>,
    delay: Option<f64>,
    losses: Option<u32>,
    files: Option<BTreeMap<String, String>>,
) -> PyResult<(String, String, bool)> {
    guard(|| {
        let threads = crate::errors::threads(threads)?;
        let p = parse_with(py, text, file, files.as_ref())?;
        let o = CertifyOptions { radius, strategy, max_boxes, threads, seed, order, delay, losses };
        let r = py.detach(|| run(&p, &o)).map_err(|e| selftrig_error(format!("{file}: {e}")))?;
        Ok((serde_json::to_string(&r).map_err(selftrig_error)?, r.text(), r.all_proved()))
    })
}

/// The document of `selftrig certify FILE --timing --radius R --format json` and its text.
#[pyfunction]
#[pyo3(signature = (text, file, radius, rule=None, strategy=None, bisections=9, cap=1.0, order=4, threads=None, files=None))]
#[allow(clippy::too_many_arguments)]
fn certify_timing(
    py: Python<'_>,
    text: &str,
    file: &str,
    radius: f64,
    rule: Option<String>,
    strategy: Option<String>,
    bisections: u32,
    cap: f64,
    order: usize,
    threads: Option<usize>,
    files: Option<BTreeMap<String, String>>,
) -> PyResult<(String, String)> {
    guard(|| {
        let threads = crate::errors::threads(threads)?;
        let p = parse_with(py, text, file, files.as_ref())?;
        let opts = TimingOptions { radius, depth: bisections, cap, order };
        let (t, seconds) = py.detach(|| tabulate(&p, rule.as_deref(), strategy.as_deref(), &opts, threads)).map_err(|e| match e {
            TimingError::Claim(m) | TimingError::Threads(m) => selftrig_error(m),
            e => selftrig_error(format!("{file}: {e}")),
        })?;
        let doc = serde_json::to_string(&t.document(&p.name, radius, seconds)).map_err(selftrig_error)?;
        Ok((doc, t.text(&p.name, radius, cap, seconds)))
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(certify, m)?)?;
    m.add_function(wrap_pyfunction!(certify_timing, m)?)?;
    Ok(())
}
