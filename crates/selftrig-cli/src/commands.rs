//! The subcommands: each loads its input, calls the library, and writes its output only once
//! everything has succeeded.

use crate::args::{Command, Format, RunArgs};
use crate::error::CliError;
use crate::input::{bar, load, progress_bar};
use crate::signals::Interrupt;
use crate::stdout::{note, print, println};
use indicatif::ProgressBar;
use selftrig::batch::{group, run_all, run_jobs, BatchError, BatchOptions, Progress, StrategyRuns};
use selftrig::design::constants::Given;
use selftrig::design::TuneRequest;
use selftrig::examples::{example, EXAMPLES};
use selftrig::report;
use selftrig::report::files::{RunFiles, RunOutput};
use selftrig::report::merge::MergeError;
use selftrig::scenario;
use selftrig::sim::RunResult;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Run one subcommand.
pub fn dispatch(cmd: Command) -> Result<(), CliError> {
    match cmd {
        Command::Run(a) => run(&a),
        Command::Codegen(a) => crate::codegen_cmd::codegen(&a),
        Command::Merge { shards, out, output, force } => merge(&shards, &out, output.format, force),
        Command::Plot { dir, out, figure_runs } => crate::plot_cmd::plot(&dir, out.as_deref(), figure_runs as usize),
        Command::Example { name } => example_cmd(name),
        Command::Design { scenario, radius, output, seed, certificate, global, d_max, network } => match radius {
            _ if global.global => {
                no_network(&network, "--global")?;
                crate::design_cmds::design_global(&scenario, &global, output.format, seed.seed)
            }
            Some(radius) => {
                let delays = selftrig::design::DelayRequest { d_max, delay: network.delay, losses: network.losses };
                crate::design_cmds::design(&scenario, radius, output.format, seed.seed, certificate.as_deref(), &delays)
            }
            None => crate::design_cmds::design_global(&scenario, &global, output.format, seed.seed),
        },
        Command::Tune { scenario, delta, h_max, nu0, strategy, output, global, network, .. } if global.global => {
            no_network(&network, "--global")?;
            crate::design_cmds::tune_global(&scenario, &global, delta, h_max, nu0, strategy.as_deref(), output.format)
        }
        Command::Tune { scenario, delta, h_max, nu0, l, m1, m2, radius, strategy, certificate, output, network, .. } => {
            let req = TuneRequest {
                delta,
                h_max,
                nu0,
                given: Given { l, m1, m2 },
                radius,
                strategy: strategy.as_deref(),
                certificate: certificate.as_deref(),
                delay: network.delay,
                losses: network.losses,
            };
            crate::design_cmds::tune(&scenario, &req, output.format)
        }
        Command::Lyapunov { scenario, radius, degree, format } => crate::lyapunov::lyapunov(&scenario, radius, degree, format),
        Command::Verify { scenario, samples, paths, seed, output, workers } => {
            let o = selftrig::verify::VerifyOptions { samples, paths, seed: seed.seed, threads: workers.threads() };
            crate::design_cmds::verify(&scenario, &o, output.format, workers.quiet)
        }
        Command::Certify { scenario, region, strategy, max_boxes, seed, order, output, workers, timing, rule, bisections, grid, cap, out, network } => {
            let (delay, losses) = (network.delay, network.losses);
            let o = selftrig::certify::CertifyOptions {
                region: region.region().map_err(|e| CliError::Certify(e.into()))?,
                strategy,
                max_boxes,
                threads: workers.threads(),
                seed: seed.seed,
                order: order as usize,
                delay,
                losses,
            };
            if timing {
                no_network(&network, "--timing")?;
                let t = crate::certify_cmd::TimingArgs { rule, depth: bisections, grid, cap, out };
                crate::certify_cmd::timing(&scenario, &o, &t, output.format)
            } else {
                crate::certify_cmd::certify(&scenario, o, output.format)
            }
        }
        Command::Reproduce { out, workers } => reproduce(&out, workers.threads(), workers.quiet),
        Command::Traffic { scenario, strategy, kind, depth, radius, bisections, cap, format, out } => {
            let o = crate::traffic_cmd::options(kind, depth, radius, bisections, cap);
            crate::traffic_cmd::traffic(&scenario, &strategy, &o, format, out.as_deref())
        }
        Command::Check { scenario } => {
            let p = load(&scenario)?;
            print(&report::describe(&p, &scenario))
        }
    }
}

/// `--delay` and `--losses` do not apply with `flag` (a usage error, as clap's conflicts).
fn no_network(n: &crate::args::NetworkArgs, flag: &str) -> Result<(), CliError> {
    match n.given() {
        true => Err(CliError::Usage(format!("--delay and --losses cannot be used with {flag}"))),
        false => Ok(()),
    }
}

/// `selftrig example [NAME]`.
fn example_cmd(name: Option<String>) -> Result<(), CliError> {
    match name {
        None => {
            let mut text = "built-in scenarios (print one with `selftrig example NAME`):\n".to_string();
            for (n, d, _) in EXAMPLES {
                text += &format!("  {n:<22} {d}\n");
            }
            print(&text)
        }
        Some(n) => match example(&n) {
            Some(text) => print(text),
            None => Err(CliError::NoExample { name: n }),
        },
    }
}

/// The progress bar of `run`. Its length is runs x horizon (in thousandths of a horizon), so
/// that the ETA weighs the work by simulated time, not by runs finished; its message counts
/// the runs done and those that did not end `ok`.
struct RunBar {
    pb: ProgressBar,
    horizon: f64,
    runs: usize,
    /// Simulated seconds so far, runs done, runs not `ok`.
    state: Mutex<(f64, usize, usize)>,
}

/// Bar steps per run.
const STEPS_PER_RUN: f64 = 1000.0;

impl RunBar {
    fn new(pb: ProgressBar, horizon: f64, runs: usize) -> RunBar {
        pb.set_length(runs as u64 * STEPS_PER_RUN as u64);
        let b = RunBar { pb, horizon, runs, state: Mutex::new((0.0, 0, 0)) };
        b.pb.set_message(b.message(0, 0));
        b
    }

    fn message(&self, done: usize, not_ok: usize) -> String {
        let failed = if not_ok > 0 { format!(", {not_ok} not ok") } else { String::new() };
        format!("runs {done}/{}{failed}", self.runs)
    }

    /// A report of the batch.
    fn report(&self, p: Progress) {
        let mut s = self.state.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        s.0 += p.simulated;
        if let Some(ok) = p.done {
            s.1 += 1;
            s.2 += usize::from(!ok);
            self.pb.set_message(self.message(s.1, s.2));
        }
        self.pb.set_position((s.0 / self.horizon * STEPS_PER_RUN).round() as u64);
    }
}

/// The results of `run` on stdout.
fn run_text(problem: &scenario::Problem, results: &[StrategyRuns], format: Format) -> Result<String, CliError> {
    Ok(match format {
        Format::Table => {
            let sums: Vec<_> = results.iter().map(report::summarize).collect();
            report::table(&problem.name, &sums)
        }
        Format::Json => serde_json::to_string_pretty(&report::json_document(&problem.name, results))? + "\n",
    })
}

/// `selftrig run`. With `--out`, the directory is created and probed, the strategies' file
/// names and the results already there are checked, all before the runs; each run is appended
/// to `DIR/runs.jsonl` as it ends; the other files are streamed into a staging directory and
/// moved into place at the end. SIGINT or SIGTERM stops the batch between runs
/// ([`crate::signals`]).
fn run(a: &RunArgs) -> Result<(), CliError> {
    let problem = load(&a.scenario)?;
    let interrupt = Interrupt::install().map_err(CliError::Signals)?;
    let opts = BatchOptions { threads: a.workers.threads(), record_samples: false, grid: a.dt, cancel: Some(interrupt.flag.clone()) };
    selftrig::batch::check(&problem, &opts)?;
    match &a.out {
        Some(dir) => run_to_dir(a, dir, &problem, &opts, &interrupt),
        None => {
            let bar = run_bar(&problem, problem.jobs(), a.workers.quiet);
            let results = run_all(&problem, &opts, &|p| bar.report(p));
            bar.pb.finish_and_clear();
            let results = results.map_err(|e| interrupted(e.into(), &interrupt, None))?;
            print(&run_text(&problem, &results, a.output.format)?)?;
            strict_if(a.strict, results.iter().flat_map(|s| &s.runs))
        }
    }
}

/// The progress bar of `runs` runs of `problem`.
fn run_bar(problem: &scenario::Problem, runs: usize, quiet: bool) -> RunBar {
    let template = "{spinner} {msg} [{bar:30}] {elapsed_precise} (eta {eta})";
    RunBar::new(bar(0, quiet, template), problem.settings.horizon, runs)
}

/// `e`, or [`CliError::Interrupted`] when a signal stopped the batch (`kept`: the runs in
/// `runs.jsonl`, of how many, and the command that goes on).
fn interrupted(e: CliError, interrupt: &Interrupt, kept: Option<(usize, usize, String)>) -> CliError {
    match (&e, interrupt.received()) {
        (CliError::Batch(BatchError::Cancelled), Some((signal, status))) => CliError::Interrupted { signal, status, kept },
        _ => e,
    }
}

/// `p` as one word of a POSIX shell: as it is when plain, else in single quotes.
fn shell_word(p: &Path) -> String {
    let s = p.display().to_string();
    match !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c)) {
        true => s,
        false => format!("'{}'", s.replace('\'', "'\\''")),
    }
}

/// The command that resumes `a` in `dir` (paths quoted for a shell, to be pasted).
fn resume_command(a: &RunArgs, dir: &Path) -> String {
    let shard = a.shard.map_or(String::new(), |s| format!(" --shard {s}"));
    format!("selftrig run {} --out {}{shard} --resume", shell_word(&a.scenario), shell_word(dir))
}

/// `selftrig run --out DIR` (with `--shard`, `--resume`). A failure once `runs.jsonl` is
/// open keeps the runs it holds, and says how to go on; but with `--trajectories`, which
/// cannot be resumed, a `runs.jsonl` this run made is removed (the directory is left as it
/// was).
fn run_to_dir(a: &RunArgs, dir: &Path, problem: &scenario::Problem, opts: &BatchOptions, interrupt: &Interrupt) -> Result<(), CliError> {
    if a.shard.is_some() && a.figures {
        let what = "--shard with --figures: a shard writes only runs.jsonl; draw the figures with a run without --shard";
        return Err(CliError::Write(selftrig::report::files::WriteError::Unsupported { what }));
    }
    if let Some(w) = a.shard.and_then(|s| selftrig::batch::more_shards_than_jobs(problem.jobs(), s)) {
        note(&format!("warning: {w}"));
    }
    let files = RunFiles { trajectories: a.trajectories, grid: a.dt, replace: a.force, resume: a.resume, shard: a.shard };
    interrupt.watch_dir(dir);
    let (o, torn) = RunOutput::prepare(dir, problem, files).map_err(|e| CliError::output(&a.scenario, e))?;
    interrupt.guard_journal(o.journal().write_lock(), o.staging_dir(), &dir.join(selftrig::report::lock::FILE));
    let journal = o.journal().path().to_path_buf();
    let made_here = o.resumed() == 0 && !torn;
    run_in_dir(a, dir, problem, opts, interrupt, o, torn).inspect_err(|e| {
        if matches!(e, CliError::Interrupted { .. }) {
            return;
        }
        let kept = selftrig::report::records::read_file(&journal).map_or(0, |j| j.runs.len());
        match a.trajectories && made_here {
            true => drop(std::fs::remove_file(&journal)),
            false if kept > 0 => {
                note(&format!("the {kept} finished runs are kept in {}: once the cause is fixed, go on with `{}`", journal.display(), resume_command(a, dir)))
            }
            false => {}
        }
    })
}

/// [`run_to_dir`] once its output is prepared.
fn run_in_dir(
    a: &RunArgs,
    dir: &Path,
    problem: &scenario::Problem,
    opts: &BatchOptions,
    interrupt: &Interrupt,
    mut o: RunOutput<'_>,
    torn: bool,
) -> Result<(), CliError> {
    if torn {
        note("--resume: dropped the incomplete last line of runs.jsonl (a run cut off while it was written; it runs again)");
    }
    let to_do = o.to_do();
    if o.resumed() > 0 {
        note(&format!("--resume: {} of {} runs already in runs.jsonl, {} to run", o.resumed(), o.range().len(), to_do.len()));
    }
    let bar = run_bar(problem, to_do.len(), a.workers.quiet);
    let new = run_jobs(problem, &to_do, opts, &|p| bar.report(p), &o);
    bar.pb.finish_and_clear();
    let new = new.map_err(|e| interrupted(e.into(), interrupt, Some((o.kept(), o.range().len(), resume_command(a, dir)))))?;
    let all = o.all_runs(new);
    if let Some(shard) = a.shard {
        let ok = all.values().filter(|r| r.status.is_ok()).count();
        let range = o.range();
        o.finish_shard()?;
        println(&format!(
            "shard {shard}: jobs {}..{} of {}, {} runs ({ok} ok) in {}",
            range.start,
            range.end,
            problem.jobs(),
            all.len(),
            dir.join(selftrig::report::records::FILE).display()
        ))?;
        return strict_if(a.strict, all.values());
    }
    let results = group(problem, all.into_values().collect());
    let text = run_text(problem, &results, a.output.format)?;
    let figures = match a.figures {
        true => crate::plot_cmd::run_figure_files(problem, &results, a.figure_runs as usize, (a.dt, opts.threads, a.workers.quiet))?,
        false => Vec::new(),
    };
    let earlier = o.earlier().to_vec();
    o.finish(&results, &figures)?;
    if !earlier.is_empty() {
        note(&format!("--force: removed the {} files of an earlier run from {}: {}", earlier.len(), dir.display(), names(&earlier)));
    }
    print(&text)?;
    strict_if(a.strict, results.iter().flat_map(|s| &s.runs))
}

/// [`strict`] over `runs` when `--strict` was given.
fn strict_if<'a>(on: bool, runs: impl IntoIterator<Item = &'a RunResult>) -> Result<(), CliError> {
    if on {
        strict(runs)?;
    }
    Ok(())
}

/// `selftrig merge SHARD... --out DIR`.
fn merge(shards: &[PathBuf], out: &Path, format: Format, force: bool) -> Result<(), CliError> {
    let mut journals = Vec::with_capacity(shards.len());
    // Held while the shards are read: a shard still being written is refused.
    let mut locks = Vec::with_capacity(shards.len());
    for p in shards {
        let dir = if p.is_dir() { p.clone() } else { p.parent().map(Path::to_path_buf).unwrap_or_default() };
        locks.push(selftrig::report::lock::DirLock::shared(if dir.as_os_str().is_empty() { Path::new(".") } else { &dir }).map_err(MergeError::from)?);
        let file = if p.is_dir() { p.join(selftrig::report::records::FILE) } else { p.clone() };
        journals.push(selftrig::report::records::read_file(&file).map_err(MergeError::from)?);
    }
    let (problem, results) = selftrig::report::merge::merge(journals)?;
    let text = run_text(&problem, &results, format)?;
    let replaced = report::files::write_results(out, &problem, &results, force)?;
    if !replaced.is_empty() {
        note(&format!("--force: replaced {} in {}", names(&replaced), out.display()));
    }
    print(&text)
}

/// Up to ten names, and how many more.
fn names(v: &[String]) -> String {
    let mut s = v.iter().take(10).cloned().collect::<Vec<_>>().join(", ");
    if v.len() > 10 {
        s += &format!(" and {} more", v.len() - 10);
    }
    s
}

/// `--strict`: an error when a run did not end `ok`, with the count of each status.
fn strict<'a>(runs: impl IntoIterator<Item = &'a RunResult>) -> Result<(), CliError> {
    let mut by_status: Vec<(String, usize)> = Vec::new();
    let mut total = 0;
    for r in runs {
        total += 1;
        if r.status.is_ok() {
            continue;
        }
        let word = r.status.word();
        match by_status.iter_mut().find(|(w, _)| w == word) {
            Some((_, n)) => *n += 1,
            None => by_status.push((word.to_string(), 1)),
        }
    }
    let not_ok = by_status.iter().map(|(_, n)| n).sum();
    if not_ok == 0 {
        return Ok(());
    }
    Err(CliError::NotAllOk { not_ok, runs: total, by_status })
}

fn reproduce(out: &Path, threads: Option<usize>, quiet: bool) -> Result<(), CliError> {
    let pb = progress_bar(selftrig::reproduce::RUNS, quiet);
    let r = selftrig::reproduce::reproduce(threads, &|| pb.inc(1))?;
    pb.finish_and_clear();
    let mut files = r.files();
    files.extend(selftrig_plot::figures::files(&selftrig_plot::figures::reproduction(&r))?);
    report::files::write_all(out, &files)?;
    println(&r.table1.text())?;
    println(&r.table2.text())?;
    println(&format!("Constants of the comparison samplers:\n{}{}", r.baselines.describe(), r.certified.describe()))?;
    println(&format!("wrote {} files to {}", files.len(), out.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Paths in the resume command are pasted into a shell as one word each.
    #[test]
    fn shell_words_are_quoted_when_needed() {
        assert_eq!(shell_word(Path::new("shards/3")), "shards/3");
        assert_eq!(shell_word(Path::new("my runs/a.toml")), "'my runs/a.toml'");
        assert_eq!(shell_word(Path::new("it's")), "'it'\\''s'");
        assert_eq!(shell_word(Path::new("")), "''");
    }

    /// The bar advances by simulated time (runs x horizon in all) and counts runs done and
    /// not `ok`.
    #[test]
    fn run_bar_weighs_simulated_time() {
        let b = RunBar::new(ProgressBar::hidden(), 2.0, 3);
        assert_eq!(b.pb.length(), Some(3000));
        assert_eq!(b.pb.message(), "runs 0/3");
        b.report(Progress { job: 0, simulated: 0.5, done: None });
        assert_eq!((b.pb.position(), b.pb.message()), (250, "runs 0/3".to_string()));
        b.report(Progress { job: 0, simulated: 1.5, done: Some(true) });
        b.report(Progress { job: 2, simulated: 2.0, done: Some(false) });
        assert_eq!((b.pb.position(), b.pb.message()), (2000, "runs 2/3, 1 not ok".to_string()));
        b.report(Progress { job: 1, simulated: 2.0, done: Some(true) });
        assert_eq!((b.pb.position(), b.pb.message()), (3000, "runs 3/3, 1 not ok".to_string()));
    }
}
