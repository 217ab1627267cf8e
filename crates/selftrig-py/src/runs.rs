//! Scenarios and runs: parsing (with `ScenarioError`), and `run` with the GIL released, a
//! progress callback and Ctrl-C checked between runs.

use crate::errors::{guard, scenario_error, selftrig_error};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};
use selftrig::batch::{run_all, BatchError, BatchOptions, Progress, StrategyRuns};
use selftrig::report;
use selftrig::scenario::{from_str, from_str_with_files, Problem};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;

pub(crate) fn parse(py: Python<'_>, text: &str, file: &str) -> PyResult<Problem> {
    from_str(text, file).map_err(|e| scenario_error(py, &e))
}

/// `parse`, with the files the scenario reads taken from `files` (by the name the scenario
/// gives them) when given, not read from a path: a scenario merged from shards, or sent to a
/// worker that cannot see them.
pub(crate) fn parse_with(py: Python<'_>, text: &str, file: &str, files: Option<&BTreeMap<String, String>>) -> PyResult<Problem> {
    match files {
        Some(f) => from_str_with_files(text, file, f).map_err(|e| scenario_error(py, &e)),
        None => parse(py, text, file),
    }
}

/// Validates a scenario and describes it: name, states, inputs, disturbances, parameters
/// `(name, nominal, actual, lo, hi)`, strategies `(name, kind)`, the initial conditions, the
/// horizon, the number of parameter cases and of jobs, the fingerprint of the scenario, and
/// `files`, the files it reads (from `files` when given, see `parse_with`).
#[pyfunction]
#[pyo3(signature = (text, file, files=None))]
fn describe<'py>(py: Python<'py>, text: &str, file: &str, files: Option<BTreeMap<String, String>>) -> PyResult<Bound<'py, PyDict>> {
    guard(|| {
        let p = parse_with(py, text, file, files.as_ref())?;
        let d = PyDict::new(py);
        let m = &p.model;
        d.set_item("name", &p.name)?;
        d.set_item("states", &m.states)?;
        d.set_item("inputs", &m.inputs)?;
        d.set_item("disturbances", &m.disturbances)?;
        let params: Vec<(String, f64, f64, f64, f64)> = m.parameters.iter().map(|q| (q.name.clone(), q.nominal, q.actual, q.range[0], q.range[1])).collect();
        d.set_item("parameters", params)?;
        let strategies: Vec<(String, String)> = p.strategies.iter().map(|s| (s.name.clone(), s.kind.to_string())).collect();
        d.set_item("strategies", strategies)?;
        d.set_item("initial_conditions", p.initial_conditions.clone())?;
        d.set_item("horizon", p.settings.horizon)?;
        d.set_item("cases", p.cases())?;
        d.set_item("jobs", p.jobs())?;
        d.set_item("fingerprint", p.fingerprint())?;
        d.set_item("files", &p.files)?;
        Ok(d)
    })
}

/// Runs `work` on a worker thread with the GIL released; this thread wakes every 50 ms to
/// report progress (`progress(done)`, under the GIL, `done` the runs `work` counted) and to
/// check for Ctrl-C, which sets `cancel` (the batch then stops between runs) and raises
/// `KeyboardInterrupt`.
pub(crate) fn detached<T: Send>(
    py: Python<'_>,
    cancel: &AtomicBool,
    done: &AtomicUsize,
    progress: Option<&Bound<'_, PyAny>>,
    work: impl FnOnce() -> Result<T, BatchError> + Send,
) -> PyResult<T> {
    let progress = progress.map(|p| p.clone().unbind());
    let mut interrupt: Option<PyErr> = None;
    let result = py.detach(|| {
        std::thread::scope(|scope| {
            let worker = scope.spawn(work);
            let mut reported = 0;
            while !worker.is_finished() {
                std::thread::sleep(Duration::from_millis(50));
                Python::attach(|py| {
                    if interrupt.is_none() {
                        if let Err(e) = py.check_signals() {
                            cancel.store(true, Ordering::Relaxed);
                            interrupt = Some(e);
                        }
                    }
                    let now = done.load(Ordering::Relaxed);
                    if let (Some(p), true) = (&progress, now > reported) {
                        reported = now;
                        // A failing progress callback must not stop the runs.
                        let _ = p.call1(py, (now,));
                    }
                });
            }
            worker.join()
        })
    });
    if let Some(e) = interrupt {
        return Err(e);
    }
    match result {
        Ok(Ok(v)) => {
            if let Some(p) = &progress {
                let _ = p.call1(py, (done.load(Ordering::Relaxed),));
            }
            Ok(v)
        }
        Ok(Err(BatchError::Cancelled)) => Err(pyo3::exceptions::PyKeyboardInterrupt::new_err("interrupted")),
        Ok(Err(e)) => Err(selftrig_error(e)),
        Err(panic) => std::panic::resume_unwind(panic),
    }
}

/// Runs the whole batch ([`detached`]).
fn run_batch(py: Python<'_>, problem: &Problem, opts: BatchOptions, progress: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<StrategyRuns>> {
    let cancel = Arc::new(AtomicBool::new(false));
    let opts = BatchOptions { cancel: Some(cancel.clone()), ..opts };
    let done = AtomicUsize::new(0);
    let count = |p: Progress| {
        if p.done.is_some() {
            done.fetch_add(1, Ordering::Relaxed);
        }
    };
    detached(py, &cancel, &done, progress, || run_all(problem, &opts, &count))
}

fn f64_bytes<'py>(py: Python<'py>, v: impl Iterator<Item = f64>) -> Bound<'py, PyBytes> {
    let out: Vec<u8> = v.flat_map(f64::to_ne_bytes).collect();
    PyBytes::new(py, &out)
}

/// `[[(t bytes, x bytes, u bytes) per run] per strategy]` of the grids, row-major.
fn grids_list<'py>(py: Python<'py>, results: &[StrategyRuns]) -> PyResult<Bound<'py, PyList>> {
    let outer = PyList::empty(py);
    for s in results {
        let runs = PyList::empty(py);
        for g in &s.grids {
            let (t, x, u) = (g.t.iter().copied(), g.x.iter().copied(), g.u.iter().copied());
            runs.append((f64_bytes(py, t), f64_bytes(py, x), f64_bytes(py, u)))?;
        }
        outer.append(runs)?;
    }
    Ok(outer)
}

/// `[[(t_k bytes, x_k bytes) per run] per strategy]`, `x_k` row-major `(samples, n)`.
fn samples_list<'py>(py: Python<'py>, results: &[StrategyRuns]) -> PyResult<Bound<'py, PyList>> {
    let outer = PyList::empty(py);
    for s in results {
        let runs = PyList::empty(py);
        for samples in &s.samples {
            let t = f64_bytes(py, samples.iter().map(|(t, _)| *t));
            let x = f64_bytes(py, samples.iter().flat_map(|(_, x)| x.iter().copied()));
            runs.append((t, x))?;
        }
        outer.append(runs)?;
    }
    Ok(outer)
}

/// The dict of a batch's results: `document` (the JSON text of `selftrig run --format
/// json`), `summary_csv`, `runs_csv`, `states` and `inputs`.
pub(crate) fn results_dict<'py>(py: Python<'py>, problem: &Problem, results: &[StrategyRuns]) -> PyResult<Bound<'py, PyDict>> {
    let doc = report::json_document(&problem.name, results);
    let d = PyDict::new(py);
    d.set_item("document", serde_json::to_string(&doc).map_err(selftrig_error)?)?;
    d.set_item("summary_csv", report::summary_csv(results))?;
    d.set_item("runs_csv", report::runs_csv(results, &problem.model.states))?;
    d.set_item("states", &problem.model.states)?;
    d.set_item("inputs", &problem.model.inputs)?;
    Ok(d)
}

/// Runs every strategy from every initial condition (the same batch as `selftrig run`).
/// Returns a dict: `document` (the JSON text of `selftrig run --format json`), `summary_csv`,
/// `runs_csv` (the files of `--out`), `states`, `inputs`, `samples` when `trajectories` (or
/// `dt`), and `grids` (the state and input on the grid of step `dt`) when `dt` is given.
#[pyfunction]
#[pyo3(signature = (text, file, threads=None, trajectories=false, dt=None, progress=None, files=None))]
#[allow(clippy::too_many_arguments)]
fn run<'py>(
    py: Python<'py>,
    text: &str,
    file: &str,
    threads: Option<usize>,
    trajectories: bool,
    dt: Option<f64>,
    progress: Option<Bound<'py, PyAny>>,
    files: Option<BTreeMap<String, String>>,
) -> PyResult<Bound<'py, PyDict>> {
    guard(|| {
        let threads = crate::errors::threads(threads)?;
        let problem = parse_with(py, text, file, files.as_ref())?;
        let opts = BatchOptions { threads, record_samples: trajectories || dt.is_some(), grid: dt, cancel: None };
        let results = run_batch(py, &problem, opts, progress.as_ref())?;
        let d = results_dict(py, &problem, &results)?;
        if trajectories || dt.is_some() {
            d.set_item("samples", samples_list(py, &results)?)?;
        }
        if dt.is_some() {
            d.set_item("grids", grids_list(py, &results)?)?;
        }
        Ok(d)
    })
}

/// The text of a built-in scenario, or `None`.
#[pyfunction]
fn example(name: &str) -> Option<&'static str> {
    selftrig::examples::example(name)
}

/// The names of the built-in scenarios with their descriptions.
#[pyfunction]
fn examples() -> Vec<(&'static str, &'static str)> {
    selftrig::examples::EXAMPLES.iter().map(|(n, d, _)| (*n, *d)).collect()
}

/// Panics inside the guard: the tests check that a panic arrives as `SelftrigError`.
#[pyfunction]
fn _panic_for_test() -> PyResult<()> {
    guard(|| -> PyResult<()> { panic!("a deliberate panic for the tests") })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(_panic_for_test, m)?)?;
    m.add_function(wrap_pyfunction!(describe, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(example, m)?)?;
    m.add_function(wrap_pyfunction!(examples, m)?)?;
    Ok(())
}
