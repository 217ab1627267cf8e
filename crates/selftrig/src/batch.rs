//! Many runs (initial conditions times strategies) in parallel. Each run is independent and
//! results are collected in input order, so the output is the same whatever the thread count.

use crate::scenario::{Problem, StrategyKind};
use crate::sim::{Grid, GridRecorder, Quiet, RunResult, SampleRecorder};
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
    /// The state and input of each run on the grid of [`BatchOptions::grid`], when asked.
    pub grids: Vec<Grid>,
}

/// The most grid points a batch may record ([`BatchOptions::grid`]) over all its runs: about
/// 1 GB for a plant of six states and inputs.
pub const MAX_GRID_POINTS: usize = 20_000_000;

/// Options of a batch.
#[derive(Debug, Clone, Default)]
pub struct BatchOptions {
    /// Worker threads (`None`: all cores).
    pub threads: Option<usize>,
    /// Record the sampling instants and states of every run.
    pub record_samples: bool,
    /// Also record `x(t)` and `u(t)` on the grid of this step [s] from the dense output
    /// (the samples are then recorded too).
    pub grid: Option<f64>,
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
    /// More worker threads than [`max_threads`].
    #[error("{threads} threads, more than the limit of {limit} (4 per core, at least 64, at most 1024)")]
    TooManyThreads {
        /// Threads asked for.
        threads: usize,
        /// [`max_threads`].
        limit: usize,
    },
    /// The grid step is not a positive finite number.
    #[error("the grid step dt must be a positive finite number of seconds, got {dt}")]
    GridStep {
        /// The step asked for [s].
        dt: f64,
    },
    /// The grid would hold more points than [`MAX_GRID_POINTS`].
    #[error("a grid of step dt = {dt} s over {runs} runs of {horizon} s has {points} points, more than the limit of {limit}: use a larger dt")]
    GridTooLarge {
        /// The step [s].
        dt: f64,
        /// The horizon [s].
        horizon: f64,
        /// Runs of the batch.
        runs: usize,
        /// Points asked for.
        points: f64,
        /// [`MAX_GRID_POINTS`].
        limit: usize,
    },
    /// [`BatchOptions::cancel`] was set: the batch stopped between runs.
    #[error("interrupted")]
    Cancelled,
}

/// A worker pool of `threads` threads (`None`: all cores).
pub fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool, BatchError> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(t) = threads {
        if t > max_threads() {
            return Err(BatchError::TooManyThreads { threads: t, limit: max_threads() });
        }
        builder = builder.num_threads(t);
    }
    builder.build().map_err(|source| BatchError::ThreadPool { threads: threads.unwrap_or(0), source })
}

/// The most worker threads a batch or a verification may ask for: 4 per core of this
/// machine, at least 64 and at most 1024 (more only spend time starting threads).
pub fn max_threads() -> usize {
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    (4 * cores).clamp(64, 1024)
}

/// One run's records: its result, samples (when recorded) and grid (when asked).
type Recorded = (RunResult, Samples, Grid);

/// Checks the grid of `opts` against the batch's size.
fn check_grid(problem: &Problem, opts: &BatchOptions) -> Result<(), BatchError> {
    let Some(dt) = opts.grid else { return Ok(()) };
    if !(dt.is_finite() && dt > 0.0) {
        return Err(BatchError::GridStep { dt });
    }
    let horizon = problem.settings.horizon;
    let runs = problem.strategies.len() * problem.initial_conditions.len();
    let points = (horizon / dt + 1.0) * runs as f64;
    if points > MAX_GRID_POINTS as f64 {
        return Err(BatchError::GridTooLarge { dt, horizon, runs, points, limit: MAX_GRID_POINTS });
    }
    Ok(())
}

/// One run with the recorders `opts` asks for.
fn record<S: crate::model::System>(sim: &crate::sim::Simulator<'_, S>, strat: &crate::strategy::Strategy, x0: &[f64], opts: &BatchOptions) -> Recorded {
    if let Some(dt) = opts.grid {
        let d = sim.system.dims();
        let mut rec = GridRecorder::new(dt, sim.settings.horizon, d.n, d.m);
        let r = sim.run(strat, x0, &mut rec);
        (r, rec.samples, rec.grid)
    } else if opts.record_samples {
        let mut rec = SampleRecorder::default();
        let r = sim.run(strat, x0, &mut rec);
        (r, rec.samples, Grid::default())
    } else {
        (sim.run(strat, x0, &mut Quiet), Vec::new(), Grid::default())
    }
}

/// Run every strategy from every initial condition. `progress` is called once per finished
/// run (from worker threads). Errors when the thread pool cannot be built, and with
/// [`BatchError::Cancelled`] when [`BatchOptions::cancel`] was set.
pub fn run_all(
    problem: &Problem,
    opts: &BatchOptions,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<StrategyRuns>, BatchError> {
    check_grid(problem, opts)?;
    let pool = thread_pool(opts.threads)?;
    let sim = problem.simulator();
    let jobs: Vec<(usize, usize)> = (0..problem.strategies.len())
        .flat_map(|s| (0..problem.initial_conditions.len()).map(move |i| (s, i)))
        .collect();
    let cancelled = || opts.cancel.as_ref().is_some_and(|c| c.load(Ordering::Relaxed));
    let results: Option<Vec<Recorded>> = pool.install(|| {
        jobs.par_iter()
            .map(|&(s, i)| {
                if cancelled() {
                    return None;
                }
                let strat = &problem.strategies[s].strategy;
                let x0 = &problem.initial_conditions[i];
                let out = record(&sim, strat, x0, opts);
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
            let (mut runs, mut samples, mut grids) = (Vec::new(), Vec::new(), Vec::new());
            for (r, sa, g) in it.by_ref().take(per) {
                runs.push(r);
                samples.push(sa);
                if opts.grid.is_some() {
                    grids.push(g);
                }
            }
            StrategyRuns { name: s.name.clone(), kind: s.kind, sampled: s.strategy.is_sampled(), runs, samples, grids }
        })
        .collect())
}
