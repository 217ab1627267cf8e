//! `certify` and `certify --timing`: the documents of the command line's JSON outputs and
//! their text reports (as the command line prints them), computed with the GIL released.

use crate::errors::{guard, selftrig_error};
use crate::runs::parse_with;
use pyo3::prelude::*;
use selftrig::certify::timing::{default_depth, tabulate, TimingError, TimingOptions};
use selftrig::certify::{certify as run, CertifyOptions, StateRegion};
use std::collections::BTreeMap;

/// The region of `radius`, or `lower` and `upper`, as the command line takes them.
fn region(radius: Option<f64>, lower: Option<Vec<f64>>, upper: Option<Vec<f64>>) -> PyResult<StateRegion> {
    StateRegion::from_options(radius, lower, upper).map_err(selftrig_error)
}

/// The grid's counts as `usize`, a negative one refused naming its state (the library
/// refuses 0 the same way).
fn counts(grid: &[i64], states: &[String]) -> PyResult<Vec<usize>> {
    grid.iter()
        .enumerate()
        .map(|(i, &n)| {
            usize::try_from(n).map_err(|_| {
                let state = states.get(i).map_or(String::new(), |s| format!("state `{s}` "));
                selftrig_error(format!("grid: the count for {state}(coordinate {}) is {n}; each count must be at least 1", i + 1))
            })
        })
        .collect()
}

/// The document of `selftrig certify FILE --radius R --format json` (or `--lower L --upper
/// U`), its text, and whether every claim was proved.
#[pyfunction]
#[pyo3(signature = (text, file, radius=None, strategy=None, max_boxes=200_000, seed=1, order=4, threads=None, delay=None, losses=None, files=None, lower=None, upper=None))]
#[allow(clippy::too_many_arguments)]
fn certify(
    py: Python<'_>,
    text: &str,
    file: &str,
    radius: Option<f64>,
    strategy: Option<String>,
    max_boxes: usize,
    seed: u64,
    order: usize,
    threads: Option<usize>,
    delay: Option<f64>,
    losses: Option<u32>,
    files: Option<BTreeMap<String, String>>,
    lower: Option<Vec<f64>>,
    upper: Option<Vec<f64>>,
) -> PyResult<(String, String, bool)> {
    guard(|| {
        let threads = crate::errors::threads(threads)?;
        let region = region(radius, lower, upper)?;
        let p = parse_with(py, text, file, files.as_ref())?;
        let o = CertifyOptions { region, strategy, max_boxes, threads, seed, order, delay, losses };
        let r = py.detach(|| run(&p, &o)).map_err(|e| selftrig_error(format!("{file}: {e}")))?;
        Ok((serde_json::to_string(&r).map_err(selftrig_error)?, r.text(), r.all_proved()))
    })
}

/// The document of `selftrig certify FILE --timing --radius R --format json` (or `--lower L
/// --upper U`, with `--grid N`) and its text.
#[pyfunction]
#[pyo3(signature = (text, file, radius=None, rule=None, strategy=None, bisections=None, cap=1.0, order=4, threads=None, files=None, lower=None, upper=None, grid=None))]
#[allow(clippy::too_many_arguments)]
fn certify_timing(
    py: Python<'_>,
    text: &str,
    file: &str,
    radius: Option<f64>,
    rule: Option<String>,
    strategy: Option<String>,
    bisections: Option<u32>,
    cap: f64,
    order: usize,
    threads: Option<usize>,
    files: Option<BTreeMap<String, String>>,
    lower: Option<Vec<f64>>,
    upper: Option<Vec<f64>>,
    grid: Option<Vec<i64>>,
) -> PyResult<(String, String)> {
    guard(|| {
        let threads = crate::errors::threads(threads)?;
        let region = region(radius, lower, upper)?;
        let p = parse_with(py, text, file, files.as_ref())?;
        let grid = grid.map(|g| counts(&g, &p.model.states)).transpose()?;
        let depth = bisections.unwrap_or(default_depth(grid.is_some()));
        let opts = TimingOptions { region, grid, depth, cap, order };
        let (t, seconds) = py.detach(|| tabulate(&p, rule.as_deref(), strategy.as_deref(), &opts, threads)).map_err(|e| match e {
            TimingError::Claim(m) | TimingError::Threads(m) => selftrig_error(m),
            e => selftrig_error(format!("{file}: {e}")),
        })?;
        let doc = serde_json::to_string(&t.document(&p.name, &opts, seconds)).map_err(selftrig_error)?;
        Ok((doc, t.text(&p.name, &opts, seconds)))
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(certify, m)?)?;
    m.add_function(wrap_pyfunction!(certify_timing, m)?)?;
    Ok(())
}
