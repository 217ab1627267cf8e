//! Figures of a user's own run: `selftrig run FILE --out DIR --figures` and
//! `selftrig plot DIR` (from the files of `run --out DIR --trajectories --dt DT`). Both build
//! a `RunData` and draw it with `selftrig_plot::figures::runs`, so they draw the same figures.

use crate::error::CliError;
use selftrig::batch::{run_all, BatchOptions, Progress, StrategyRuns};
use selftrig::report::read::{read_run_dir, RunData};
use selftrig::scenario::Problem;
use selftrig_plot::figures::{files, runs::run_figures};
use std::path::Path;

/// Grid points over the horizon of the figures' runs when no `--dt` is given.
pub const DEFAULT_GRID_STEPS: f64 = 2000.0;

/// The grid step of the figures: `dt`, or the horizon over [`DEFAULT_GRID_STEPS`].
pub fn figure_dt(horizon: f64, dt: Option<f64>) -> f64 {
    dt.unwrap_or(horizon / DEFAULT_GRID_STEPS)
}

/// The figure files of `run --figures`, for the batch `results` of `problem` just run. The
/// first `runs` initial conditions are simulated again with a grid recorder (so that the
/// batch keeps no grid and no sample in memory for the other runs); the simulation is
/// deterministic, so these are the same runs, bit for bit, as those of `results`. With a
/// `[sweep]`, the figures are those of its first case.
pub fn run_figure_files(
    problem: &Problem,
    results: &[StrategyRuns],
    runs: usize,
    (dt, threads, quiet): (Option<f64>, Option<usize>, bool),
) -> Result<Vec<(String, Vec<u8>)>, CliError> {
    let mut first = problem.clone();
    first.initial_conditions.truncate(runs);
    first.sweep.cases.truncate(1);
    let results: Vec<StrategyRuns> = results.iter().filter(|g| g.case.0 == 0).cloned().collect();
    let total = (first.strategies.len() * first.initial_conditions.len()) as u64;
    let pb = crate::input::progress_bar(total, quiet);
    let grid = Some(figure_dt(problem.settings.horizon, dt));
    let opts = BatchOptions { threads, record_samples: true, grid, ..BatchOptions::default() };
    let recorded = run_all(&first, &opts, &|p: Progress| {
        if p.done.is_some() {
            pb.inc(1)
        }
    })?;
    pb.finish_and_clear();
    let data = RunData::from_runs(&problem.model.states, &results, recorded)?;
    Ok(files(&run_figures(&data))?)
}

/// `selftrig plot DIR [--out OUT]`: the figures of the first `runs` runs found in `dir`,
/// written into `out` (default: `dir`).
pub fn plot(dir: &Path, out: Option<&Path>, runs: usize) -> Result<(), CliError> {
    let data = read_run_dir(dir, runs)?;
    let figures = files(&run_figures(&data))?;
    let out = out.unwrap_or(dir);
    selftrig::report::files::write_all(out, &figures)?;
    crate::stdout::println(&format!("wrote {} files to {}", figures.len(), out.display()))
}
