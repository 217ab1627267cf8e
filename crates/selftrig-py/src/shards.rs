//! Shards and their merge, for schedulers other than the command line (Dask, Ray): a shard
//! runs on a worker from the scenario's text and the shard's index and count alone, and
//! returns the text of its `runs.jsonl` (the file `selftrig run --shard I/N --out DIR`
//! writes); `merge_shards` puts such texts back together into the results of the full batch,
//! equal to one run of it to the last bit.

use crate::errors::{guard, selftrig_error};
use crate::runs::{detached, parse_with, results_dict};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use selftrig::batch::{run_jobs, shard_range, BatchError, BatchOptions, Job, Progress, RunSink, Shard, StreamError};
use selftrig::report::merge::merge;
use selftrig::report::records::{journal_text, read_text, Header, Journaled};
use selftrig::sim::{Quiet, RunResult};
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

/// The sink of a shard: nothing is recorded but the results.
struct Results;

impl RunSink for Results {
    type Observer = Quiet;
    type Error = std::convert::Infallible;
    fn start(&self, _: Job) -> Result<Quiet, Self::Error> {
        Ok(Quiet)
    }
    fn finish(&self, _: Job, _: Quiet, _: &RunResult) -> Result<(), Self::Error> {
        Ok(())
    }
}

/// The text of `runs.jsonl` of shard `index` of `count` (1-based, as `selftrig run --shard
/// I/N`): the header, then the shard's runs in job order. With `files` (the `files` of
/// `describe`), the files the scenario names are taken from there, not read from a
/// path. The GIL is released while it runs; Ctrl-C stops it between runs and raises
/// `KeyboardInterrupt`.
#[pyfunction]
#[pyo3(signature = (text, file, index, count, threads=None, files=None))]
fn run_shard(
    py: Python<'_>,
    text: &str,
    file: &str,
    index: i64,
    count: i64,
    threads: Option<usize>,
    files: Option<BTreeMap<String, String>>,
) -> PyResult<String> {
    guard(|| {
        let threads = crate::errors::threads(threads)?;
        // Through the text of `--shard I/N`: a negative number gets the same message.
        let shard: Shard = format!("{index}/{count}").parse().map_err(selftrig_error)?;
        let problem = parse_with(py, text, file, files.as_ref())?;
        let cancel = Arc::new(AtomicBool::new(false));
        let opts = BatchOptions { threads, record_samples: false, grid: None, cancel: Some(cancel.clone()) };
        let done = AtomicUsize::new(0);
        let count_done = |p: Progress| {
            if p.done.is_some() {
                done.fetch_add(1, Ordering::Relaxed);
            }
        };
        let work = || {
            // The pilot runs that balance the shards, on the worker thread too.
            let range = shard_range(&problem, shard);
            let jobs: Vec<usize> = range.clone().collect();
            let results = run_jobs(&problem, &jobs, &opts, &count_done, &Results).map_err(|e| match e {
                StreamError::Batch(b) => b,
                StreamError::Sink { source, .. } => match source {},
            })?;
            let runs: BTreeMap<usize, RunResult> = jobs.into_iter().zip(results).collect();
            Ok::<_, BatchError>(journal_text(&Header::new(&problem, Some(shard), range), &runs))
        };
        detached(py, &cancel, &done, None, work)
    })
}

/// The results of the full batch from the `runs.jsonl` texts of all its shards (any order):
/// the same dict as `run` without trajectories, and `source`, the scenario's text the shards
/// carry, and `files`, the files it reads that they carry. `names` name the texts in errors (default `shard text 1`, `shard text 2`, ...). A
/// text that is not a `runs.jsonl`, a shard of another scenario, a missing, doubled or
/// incomplete shard raise `SelftrigError` with the message of `selftrig merge`.
#[pyfunction]
#[pyo3(signature = (texts, names=None))]
fn merge_shards<'py>(py: Python<'py>, texts: Vec<String>, names: Option<Vec<String>>) -> PyResult<Bound<'py, PyDict>> {
    guard(|| {
        let names = match names {
            Some(n) if n.len() != texts.len() => {
                return Err(selftrig_error(format!("{} names for {} shard texts", n.len(), texts.len())));
            }
            Some(n) => n,
            None => (1..=texts.len()).map(|i| format!("shard text {i}")).collect(),
        };
        let merged = py.detach(|| {
            let journals = texts.iter().zip(&names).map(|(t, n)| read_text(t.as_bytes(), Path::new(n))).collect::<Result<Vec<Journaled>, _>>()?;
            merge(journals)
        });
        let (problem, results) = merged.map_err(selftrig_error)?;
        let d = results_dict(py, &problem, &results)?;
        d.set_item("source", &problem.source)?;
        d.set_item("files", &problem.files)?;
        Ok(d)
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(run_shard, m)?)?;
    m.add_function(wrap_pyfunction!(merge_shards, m)?)?;
    Ok(())
}
