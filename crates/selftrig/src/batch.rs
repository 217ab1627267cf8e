//! Many runs (initial conditions times strategies) in parallel. Each run is independent and
//! results are collected in input order, so the output is the same whatever the thread count.

use crate::scenario::{Problem, StrategyKind};
use crate::sim::{Quiet, RunResult, SampleRecorder};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Sampling instants and sampled states of one run.
pub type Samples = Vec<(f64, Vec<f64>)>;

/// The runs of one strategy.
#[derive(Debug, Clone)]
pub struct StrategyRuns {
    /// Strategy name.
    pub name: String,
    /// Its kind.
    pub kind: StrategyKind,
    /// Whether intervals are meaningful (not `continuous`).
    pub sampled: bool,
    /// One result per initial condition, in order.
    pub runs: Vec<RunResult>,
    /// Sampling instants and states per run, when recorded.
    pub samples: Vec<Samples>,
}

/// Options of a batch.
#[derive(Debug, Clone, Default)]
pub struct BatchOptions {
    /// Worker threads (`None`: all cores).
    pub threads: Option<usize>,
    /// Record the sampling instants and states of every run.
    pub record_samples: bool,
    /// Set from another thread to stop the batch: runs not yet started are skipped and
    /// [`run_all`] returns `Err` (an interrupt from the user, checked between runs).
    pub cancel: Option<Arc<AtomicBool>>,
}

/// Why a batch could not run.
#[derive(Debug, thiserror::Error)]
pub enum BatchError {
    /// The worker pool could not be started.
    #[error("cannot start {threads} threads: {source}")]
    ThreadPool {
        /// Threads asked for (0: all cores).
        threads: usize,
        /// Why.
        source: rayon::ThreadPoolBuildError,
    },
    /// [`BatchOptions::cancel`] was set: the batch stopped between runs.
    #[error("interrupted")]
    Cancelled,
}

/// A worker pool of `threads` threads (`None`: all cores).
pub fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool, BatchError> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(t) = threads {
        builder = builder.num_threads(t);
    }
    builder.build().map_err(|source| BatchError::ThreadPool { threads: threads.unwrap_or(0), source })
}

/// Run every strategy from every initial condition. `progress` is called once per finished
/// run (from worker threads). Errors when the thread pool cannot be built, and with
/// [`BatchError::Cancelled`] when [`BatchOptions::cancel`] was set.
pub fn run_all(
    problem: &Problem,
    opts: &BatchOptions,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<StrategyRuns>, BatchError> {
    let pool = thread_pool(opts.threads)?;
    let sim = problem.simulator();
    let jobs: Vec<(usize, usize)> = (0..problem.strategies.len())
        .flat_map(|s| (0..problem.initial_conditions.len()).map(move |i| (s, i)))
        .collect();
    let cancelled = || opts.cancel.as_ref().is_some_and(|c| c.load(Ordering::Relaxed));
    let results: Option<Vec<(RunResult, Samples)>> = pool.install(|| {
        jobs.par_iter()
            .map(|&(s, i)| {
                if cancelled() {
                    return None;
                }
                let strat = &problem.strategies[s].strategy;
                let x0 = &problem.initial_conditions[i];
                let out = if opts.record_samples {
                    let mut rec = SampleRecorder::default();
                    let r = sim.run(strat, x0, &mut rec);
                    (r, rec.samples)
                } else {
                    (sim.run(strat, x0, &mut Quiet), Vec::new())
                };
                progress();
                Some(out)
            })
            .collect()
    });
    let results = results.ok_or(BatchError::Cancelled)?;
    let per = problem.initial_conditions.len();
    let mut it = results.into_iter();
    Ok(problem
        .strategies
        .iter()
        .map(|s| {
            let (runs, samples): (Vec<_>, Vec<_>) = it.by_ref().take(per).unzip();
            StrategyRuns { name: s.name.clone(), kind: s.kind, sampled: s.strategy.is_sampled(), runs, samples }
        })
        .collect())
}
