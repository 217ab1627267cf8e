//! Figures of a user's own run: `selftrig run FILE --out DIR --figures` and
//! `selftrig plot DIR` (from the files of `run --out DIR --trajectories --dt DT`). Both build
//! a `RunData` and draw it with `selftrig_plot::figures::runs`, so they draw the same figures.

use crate::error::CliError;
use selftrig::batch::{Progress, StrategyRuns};
use selftrig::report::read::{read_run_dir, record_figure_runs, RunData};
use selftrig::scenario::Problem;
use selftrig_plot::figures::{files, runs::run_figures};
use std::path::Path;

/// The figure files of `run --figures`, for the batch `results` of `problem` just run: the
/// first `runs` initial conditions simulated again with a grid recorder
/// ([`record_figure_runs`]); with a `[sweep]`, the figures are those of its first case.
pub fn run_figure_files(
    problem: &Problem,
    results: &[StrategyRuns],
    runs: usize,
    (dt, threads, quiet): (Option<f64>, Option<usize>, bool),
) -> Result<Vec<(String, Vec<u8>)>, CliError> {
    let results: Vec<StrategyRuns> = results.iter().filter(|g| g.case.0 == 0).cloned().collect();
    let total = (problem.strategies.len() * runs.min(problem.initial_conditions.len())) as u64;
    let pb = crate::input::progress_bar(total, quiet);
    let recorded = record_figure_runs(problem, runs, dt, threads, &|p: Progress| {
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
