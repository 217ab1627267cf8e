//! Many runs (strategies times parameter cases times initial conditions) in parallel. Each run
//! is independent and results are collected in input order, so the output is the same
//! whatever the thread count.
//!
//! A batch is a list of jobs ([`Job`], numbered in the order of a full run); [`run_jobs`] runs
//! any subset of them (a shard, [`shard`], or the jobs a resumed run has not done), and
//! [`group`] puts the results of a full batch together by strategy and case.
//!
//! [`run_all`] keeps what each run recorded (samples, grids) in memory; [`run_with`] hands
//! each run to a [`RunSink`] instead, which gives the run's observer and takes it back when
//! the run ends (`selftrig run --out` streams trajectories to files this way, so that memory
//! does not grow with the number of runs).

use crate::scenario::{Problem, StrategyKind};
use crate::sim::{DenseStep, Grid, GridRecorder, Observer, Quiet, RunResult, SampleRecorder};
use rayon::prelude::*;

pub mod shard;
pub use shard::{more_shards_than_jobs, shard_range, Shard, ShardError};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// Sampling instants and sampled states of one run.
pub type Samples = Vec<(f64, Vec<f64>)>;

/// The runs of one strategy in one parameter case (the only case without `[sweep]`).
#[derive(Debug, Clone)]
pub struct StrategyRuns {
    /// Strategy name.
    pub name: String,
    /// The case: its index ([`Problem::cases`]) and the swept parameters' names and values
    /// (empty without `[sweep]`).
    pub case: (usize, Vec<(String, f64)>),
    /// Its kind.
    pub kind: StrategyKind,
    /// Whether intervals are meaningful (not `continuous`).
    pub sampled: bool,
    /// Whether the scenario closes the loop over a network (`[network]`): the reports then
    /// carry the packet counts.
    pub networked: bool,
    /// One result per initial condition, in order.
    pub runs: Vec<RunResult>,
    /// Sampling instants and states per run, when recorded ([`run_all`] only).
    pub samples: Vec<Samples>,
    /// The state and input of each run on the grid of [`BatchOptions::grid`], when asked
    /// ([`run_all`] only).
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
    /// Record the sampling instants and states of every run ([`run_all`]).
    pub record_samples: bool,
    /// Also record `x(t)` and `u(t)` on the grid of this step [s] from the dense output
    /// (the samples are then recorded too; [`run_all`]). Checked against
    /// [`MAX_GRID_POINTS`] by [`check`].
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

/// Why [`run_with`] stopped: the batch, or the sink.
#[derive(Debug, thiserror::Error)]
pub enum StreamError<E> {
    /// The batch could not run.
    #[error(transparent)]
    Batch(#[from] BatchError),
    /// The sink failed on `job` (the remaining runs were skipped).
    #[error("{source}")]
    Sink {
        /// The job whose run the sink could not take (the lowest such job index).
        job: Job,
        /// Why.
        source: E,
    },
}

/// One run of a batch: strategy `strategy` in parameter case `case` from initial condition
/// `run`; `index` is `(strategy * cases + case) * initial conditions + run`, the order of the
/// results (and, without `[sweep]`, `strategy * initial conditions + run`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Job {
    /// Position in the batch.
    pub index: usize,
    /// Index of the strategy in [`Problem::strategies`].
    pub strategy: usize,
    /// Index of the parameter case ([`Problem::actual_of`]).
    pub case: usize,
    /// Index of the initial condition in [`Problem::initial_conditions`].
    pub run: usize,
}

impl Job {
    /// Job `index` of `problem`'s batch (`index < problem.jobs()`).
    pub fn of(problem: &Problem, index: usize) -> Job {
        let per = problem.initial_conditions.len().max(1);
        let group = index / per;
        Job { index, strategy: group / problem.cases(), case: group % problem.cases(), run: index % per }
    }
}

/// What the progress callback of a batch receives, from worker threads: simulated time as
/// it is covered (a few dozen reports a run) and the end of each run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// The job ([`Job::index`]).
    pub job: usize,
    /// Simulated seconds covered by this job since its previous report. On its last report,
    /// the rest of the horizon, also when the run stopped early: the reports of one job add
    /// up to the horizon, those of a batch to runs x horizon.
    pub simulated: f64,
    /// On the job's last report: whether its run ended `ok`.
    pub done: Option<bool>,
}

/// Takes the runs of [`run_with`] as they are simulated, from worker threads.
pub trait RunSink: Sync {
    /// What watches one run (what it records, and where to).
    type Observer: Observer;
    /// Why the sink could not take a run.
    type Error: Send;
    /// The observer of `job`, before its run starts.
    fn start(&self, job: Job) -> Result<Self::Observer, Self::Error>;
    /// `job` has ended with `result`; `observer` is the one [`RunSink::start`] gave.
    fn finish(&self, job: Job, observer: Self::Observer, result: &RunResult) -> Result<(), Self::Error>;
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

/// Checks the options against the batch before anything runs: the grid of `opts` (its step,
/// and its size against [`MAX_GRID_POINTS`]). [`run_all`] and [`run_with`] call it too.
pub fn check(problem: &Problem, opts: &BatchOptions) -> Result<(), BatchError> {
    let Some(dt) = opts.grid else { return Ok(()) };
    if !(dt.is_finite() && dt > 0.0) {
        return Err(BatchError::GridStep { dt });
    }
    let horizon = problem.settings.horizon;
    let runs = problem.jobs();
    let points = (horizon / dt + 1.0) * runs as f64;
    if points > MAX_GRID_POINTS as f64 {
        return Err(BatchError::GridTooLarge { dt, horizon, runs, points, limit: MAX_GRID_POINTS });
    }
    Ok(())
}

/// Reports a run's progress every `1/REPORTS` of the horizon, around the observer of the run.
struct Ticking<'a, O> {
    inner: O,
    job: usize,
    reported: f64,
    every: f64,
    progress: &'a (dyn Fn(Progress) + Sync),
}

/// Progress reports per run while it runs (besides the last one).
const REPORTS: f64 = 32.0;

impl<O: Observer> Observer for Ticking<'_, O> {
    fn on_sample(&mut self, t: f64, x: &[f64]) {
        self.inner.on_sample(t, x);
    }
    fn on_eta(&mut self, t: f64, eta: f64) {
        self.inner.on_eta(t, eta);
    }
    fn on_step(&mut self, t: f64, x: &[f64]) {
        self.inner.on_step(t, x);
        if t - self.reported >= self.every {
            (self.progress)(Progress { job: self.job, simulated: t - self.reported, done: None });
            self.reported = t;
        }
    }
    fn on_dense(&mut self, step: &DenseStep<'_>) {
        self.inner.on_dense(step);
    }
    fn on_packet(&mut self, event: &crate::sim::PacketEvent) {
        self.inner.on_packet(event);
    }
}

/// One job: the sink's observer, the run, the sink's finish, the last progress report.
fn one_job<K: RunSink>(problem: &Problem, job: Job, sink: &K, progress: &(dyn Fn(Progress) + Sync)) -> Result<RunResult, K::Error> {
    let actual = problem.actual_of(job.case);
    let sim = problem.simulator_with(&actual);
    let horizon = problem.settings.horizon;
    let inner = sink.start(job)?;
    let mut obs = Ticking { inner, job: job.index, reported: 0.0, every: horizon / REPORTS, progress };
    let (strategy, x0) = (&problem.strategies[job.strategy].strategy, &problem.initial_conditions[job.run]);
    // The network's generator of this run is seeded by the job number: the same delays and
    // losses on any thread count, shard or resume.
    let network = problem.network.as_ref().map(|n| (n, job.index as u64));
    let r = sim.run_on_network(strategy, x0, &mut obs, &crate::sim::Monitor::default(), network);
    let (reported, inner) = (obs.reported, obs.inner);
    let finished = sink.finish(job, inner, &r);
    progress(Progress { job: job.index, simulated: (horizon - reported).max(0.0), done: Some(r.status.is_ok()) });
    finished.map(|()| r)
}

/// Run the jobs `jobs` (indices into `problem`'s batch, [`Job::of`]), handing each run to
/// `sink` (its observer, then its result). `progress` is called from worker threads
/// ([`Progress`]). The results are in the order of `jobs`. Errors when [`check`] fails or the
/// thread pool cannot be built, with [`BatchError::Cancelled`] when [`BatchOptions::cancel`]
/// was set (the runs in flight finish and reach the sink; no other run starts), and with the
/// sink's first error (by job index) when it failed, after which no further run is started.
pub fn run_jobs<K: RunSink>(
    problem: &Problem,
    jobs: &[usize],
    opts: &BatchOptions,
    progress: &(dyn Fn(Progress) + Sync),
    sink: &K,
) -> Result<Vec<RunResult>, StreamError<K::Error>> {
    check(problem, opts)?;
    let pool = thread_pool(opts.threads)?;
    let failed = AtomicBool::new(false);
    let first_error: Mutex<Option<(Job, K::Error)>> = Mutex::new(None);
    let stopped = || failed.load(Ordering::Relaxed) || opts.cancel.as_ref().is_some_and(|c| c.load(Ordering::Relaxed));
    let results: Vec<Option<RunResult>> = pool.install(|| {
        jobs.par_iter()
            .map(|&index| {
                if stopped() {
                    return None;
                }
                let job = Job::of(problem, index);
                one_job(problem, job, sink, progress)
                    .map_err(|e| {
                        failed.store(true, Ordering::Relaxed);
                        let mut first = first_error.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
                        if first.as_ref().is_none_or(|(j, _)| job.index < j.index) {
                            *first = Some((job, e));
                        }
                    })
                    .ok()
            })
            .collect()
    });
    if let Some((job, source)) = first_error.into_inner().unwrap_or_else(std::sync::PoisonError::into_inner) {
        return Err(StreamError::Sink { job, source });
    }
    Ok(results.into_iter().collect::<Option<_>>().ok_or(BatchError::Cancelled)?)
}

/// The results of a full batch (`results[i]` the run of job `i`, all `problem.jobs()` of
/// them) by strategy and case, in job order, with empty [`StrategyRuns::samples`] and
/// `grids`.
///
/// # Panics
///
/// If `results` does not hold one run per job (a bug of the caller).
pub fn group(problem: &Problem, results: Vec<RunResult>) -> Vec<StrategyRuns> {
    assert_eq!(results.len(), problem.jobs(), "one result per job");
    let per = problem.initial_conditions.len();
    let mut it = results.into_iter();
    let mut groups = Vec::with_capacity(problem.strategies.len() * problem.cases());
    for s in &problem.strategies {
        for case in 0..problem.cases() {
            groups.push(StrategyRuns {
                name: s.name.clone(),
                case: (case, problem.case_values(case)),
                kind: s.kind,
                sampled: s.strategy.is_sampled(),
                networked: problem.network.is_some(),
                runs: it.by_ref().take(per).collect(),
                samples: Vec::new(),
                grids: Vec::new(),
            });
        }
    }
    groups
}

/// Run every job of the batch (every strategy in every case from every initial condition),
/// handing each run to `sink`: [`run_jobs`] over all jobs, then [`group`].
pub fn run_with<K: RunSink>(
    problem: &Problem,
    opts: &BatchOptions,
    progress: &(dyn Fn(Progress) + Sync),
    sink: &K,
) -> Result<Vec<StrategyRuns>, StreamError<K::Error>> {
    let all: Vec<usize> = (0..problem.jobs()).collect();
    Ok(group(problem, run_jobs(problem, &all, opts, progress, sink)?))
}

/// The recorder [`run_all`] gives a run.
enum Recorder {
    Nothing(Quiet),
    Samples(SampleRecorder),
    Grid(GridRecorder),
}

impl Observer for Recorder {
    fn on_sample(&mut self, t: f64, x: &[f64]) {
        match self {
            Recorder::Nothing(q) => q.on_sample(t, x),
            Recorder::Samples(r) => r.on_sample(t, x),
            Recorder::Grid(r) => r.on_sample(t, x),
        }
    }
    fn on_dense(&mut self, step: &DenseStep<'_>) {
        if let Recorder::Grid(r) = self {
            r.on_dense(step);
        }
    }
}

/// The sink of [`run_all`]: what each run recorded, kept by job index.
struct Collect<'a> {
    opts: &'a BatchOptions,
    horizon: f64,
    dims: (usize, usize),
    slots: Mutex<Vec<(Samples, Grid)>>,
}

impl RunSink for Collect<'_> {
    type Observer = Recorder;
    type Error = std::convert::Infallible;
    fn start(&self, _: Job) -> Result<Recorder, Self::Error> {
        Ok(match (self.opts.grid, self.opts.record_samples) {
            (Some(dt), _) => Recorder::Grid(GridRecorder::new(dt, self.horizon, self.dims.0, self.dims.1)),
            (None, true) => Recorder::Samples(SampleRecorder::default()),
            (None, false) => Recorder::Nothing(Quiet),
        })
    }
    fn finish(&self, job: Job, observer: Recorder, _: &RunResult) -> Result<(), Self::Error> {
        let recorded = match observer {
            Recorder::Nothing(_) => (Vec::new(), Grid::default()),
            Recorder::Samples(r) => (r.samples, Grid::default()),
            Recorder::Grid(r) => (r.samples, r.grid),
        };
        self.slots.lock().unwrap_or_else(std::sync::PoisonError::into_inner)[job.index] = recorded;
        Ok(())
    }
}

/// Run every strategy from every initial condition, keeping what [`BatchOptions`] asks to
/// record in memory. `progress` is called from worker threads ([`Progress`]). Errors when
/// [`check`] fails or the thread pool cannot be built, and with [`BatchError::Cancelled`] when
/// [`BatchOptions::cancel`] was set.
pub fn run_all(problem: &Problem, opts: &BatchOptions, progress: &(dyn Fn(Progress) + Sync)) -> Result<Vec<StrategyRuns>, BatchError> {
    let d = crate::model::System::dims(&problem.model);
    let jobs = problem.jobs();
    let sink =
        Collect { opts, horizon: problem.settings.horizon, dims: (d.n, d.m), slots: Mutex::new((0..jobs).map(|_| (Vec::new(), Grid::default())).collect()) };
    let mut results = run_with(problem, opts, progress, &sink).map_err(|e| match e {
        StreamError::Batch(b) => b,
        StreamError::Sink { source, .. } => match source {},
    })?;
    let mut slots = sink.slots.into_inner().unwrap_or_else(std::sync::PoisonError::into_inner).into_iter();
    for s in &mut results {
        for _ in 0..s.runs.len() {
            let (samples, grid) = slots.next().unwrap_or_default();
            s.samples.push(samples);
            if opts.grid.is_some() {
                s.grids.push(grid);
            }
        }
    }
    Ok(results)
}
