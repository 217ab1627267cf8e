//! The subcommands: each loads its input, calls the library, and writes its output only once
//! everything has succeeded.

use crate::args::{Command, Format};
use crate::error::CliError;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use selftrig::batch::{run_all, BatchOptions};
use selftrig::design::constants::Given;
use selftrig::design::TuneRequest;
use selftrig::examples::{example, EXAMPLES};
use selftrig::report;
use selftrig::scenario;
use std::io::IsTerminal;
use std::path::Path;

/// Run one subcommand.
pub fn dispatch(cmd: Command) -> Result<(), CliError> {
    match cmd {
        Command::Run { scenario, format, out, trajectories, dt, threads, quiet } => {
            run(&scenario, format, out.as_deref(), (trajectories, dt), threads.map(usize::from), quiet)
        }
        Command::Example { name } => example_cmd(name),
        Command::Design { scenario, radius, format, seed, certificate } => {
            crate::design_cmds::design(&scenario, radius, format, seed, certificate.as_deref())
        }
        Command::Tune { scenario, delta, h_max, nu0, l, m1, m2, radius, strategy, certificate, format } => {
            let req = TuneRequest {
                delta,
                h_max,
                nu0,
                given: Given { l, m1, m2 },
                radius,
                strategy: strategy.as_deref(),
                certificate: certificate.as_deref(),
            };
            crate::design_cmds::tune(&scenario, &req, format)
        }
        Command::Lyapunov { scenario, radius, degree, format } => crate::lyapunov::lyapunov(&scenario, radius, degree, format),
        Command::Verify { scenario, samples, paths, seed, format, threads, quiet } => {
            let o = selftrig::verify::VerifyOptions { samples, paths, seed, threads: threads.map(usize::from) };
            crate::design_cmds::verify(&scenario, &o, format, quiet)
        }
        Command::Reproduce { out, threads, quiet } => reproduce(&out, threads.map(usize::from), quiet),
        Command::Check { scenario } => {
            let p = scenario::load(&scenario)?;
            print_warnings(&p);
            print!("{}", report::describe(&p, &scenario));
            Ok(())
        }
    }
}

/// The scenario's warnings on stderr, `warning: ...` each.
pub fn print_warnings(problem: &scenario::Problem) {
    for w in &problem.warnings {
        eprintln!("warning: {w}");
    }
}

/// `selftrig example [NAME]`.
fn example_cmd(name: Option<String>) -> Result<(), CliError> {
    match name {
        None => {
            println!("built-in scenarios (print one with `selftrig example NAME`):");
            for (n, d, _) in EXAMPLES {
                println!("  {n:<22} {d}");
            }
        }
        Some(n) => match example(&n) {
            Some(text) => print!("{text}"),
            None => return Err(CliError::NoExample { name: n }),
        },
    }
    Ok(())
}

/// A progress bar on stderr, hidden when stderr is not a terminal or when asked to be quiet.
pub fn progress_bar(len: u64, quiet: bool) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr_with_hz(10));
    pb.set_style(
        ProgressStyle::with_template("{spinner} runs {pos}/{len} [{bar:30}] {elapsed_precise} (eta {eta})")
            .expect("valid template")
            .progress_chars("=> "),
    );
    pb
}

/// `selftrig run`; `(trajectories, dt)`: what is recorded besides the results.
fn run(path: &Path, format: Format, out: Option<&Path>, (trajectories, dt): (bool, Option<f64>), threads: Option<usize>, quiet: bool) -> Result<(), CliError> {
    let problem = scenario::load(path)?;
    print_warnings(&problem);
    let total = (problem.strategies.len() * problem.initial_conditions.len()) as u64;
    let pb = progress_bar(total, quiet);
    let opts = BatchOptions { threads, record_samples: trajectories, grid: dt, cancel: None };
    let results = run_all(&problem, &opts, &|| pb.inc(1))?;
    pb.finish_and_clear();

    // Build every output in memory first: nothing is written if anything fails.
    let files = if out.is_some() { report::files::run_files(&results, &problem.model.states, &problem.model.inputs, trajectories) } else { Vec::new() };
    let stdout = match format {
        Format::Table => {
            let sums: Vec<_> = results.iter().map(report::summarize).collect();
            report::table(&problem.name, &sums)
        }
        Format::Json => {
            let doc = report::json_document(&problem.name, &results);
            serde_json::to_string_pretty(&doc)? + "\n"
        }
    };
    if let Some(dir) = out {
        report::files::write_all(dir, &files)?;
    }
    print!("{stdout}");
    Ok(())
}

fn reproduce(out: &Path, threads: Option<usize>, quiet: bool) -> Result<(), CliError> {
    let pb = progress_bar(selftrig::reproduce::RUNS, quiet);
    let r = selftrig::reproduce::reproduce(threads, &|| pb.inc(1))?;
    pb.finish_and_clear();
    let mut files = r.files();
    files.extend(selftrig_plot::figures::files(&selftrig_plot::figures::reproduction(&r))?);
    report::files::write_all(out, &files)?;
    println!("{}", r.table1.text());
    println!("{}", r.table2.text());
    println!("Constants of the comparison samplers:\n{}", r.baselines.describe());
    println!("wrote {} files to {}", files.len(), out.display());
    Ok(())
}

