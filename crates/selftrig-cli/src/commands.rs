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
use selftrig::scenario::{self, Problem};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// Run one subcommand.
pub fn dispatch(cmd: Command) -> Result<(), CliError> {
    match cmd {
        Command::Run { scenario, format, out, trajectories, threads, quiet } => {
            run(&scenario, format, out.as_deref(), trajectories, threads.map(usize::from), quiet)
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
            print!("{}", describe(&p, &scenario));
            Ok(())
        }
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

fn run(path: &Path, format: Format, out: Option<&Path>, trajectories: bool, threads: Option<usize>, quiet: bool) -> Result<(), CliError> {
    let problem = scenario::load(path)?;
    let total = (problem.strategies.len() * problem.initial_conditions.len()) as u64;
    let pb = progress_bar(total, quiet);
    let opts = BatchOptions { threads, record_samples: trajectories, cancel: None };
    let results = run_all(&problem, &opts, &|| pb.inc(1))?;
    pb.finish_and_clear();

    // Build every output in memory first: nothing is written if anything fails.
    let mut files: Vec<(PathBuf, Vec<u8>)> = Vec::new();
    if let Some(dir) = out {
        files.push((dir.join("summary.csv"), report::summary_csv(&results).into_bytes()));
        files.push((dir.join("runs.csv"), report::runs_csv(&results, &problem.model.states).into_bytes()));
        if trajectories {
            for s in &results {
                for (i, samples) in s.samples.iter().enumerate() {
                    let file = format!("trajectory-{}-{i:03}.csv", slug(&s.name));
                    files.push((dir.join(file), report::samples_csv(samples, &problem.model.states).into_bytes()));
                }
            }
        }
    }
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
        write_all(dir, &files)?;
    }
    print!("{stdout}");
    Ok(())
}

/// Write files into `dir` atomically per file (temporary name, then rename); on failure,
/// remove what was written.
fn write_all(dir: &Path, files: &[(PathBuf, Vec<u8>)]) -> Result<(), CliError> {
    std::fs::create_dir_all(dir).map_err(|source| CliError::CreateDir { dir: dir.to_path_buf(), source })?;
    let mut tmps = Vec::new();
    for (path, text) in files {
        let mut tmp = path.clone().into_os_string();
        tmp.push(".partial");
        let tmp = PathBuf::from(tmp);
        if let Err(e) = std::fs::write(&tmp, text) {
            for t in &tmps {
                let _ = std::fs::remove_file(t);
            }
            let _ = std::fs::remove_file(&tmp);
            return Err(CliError::Write { path: path.clone(), source: e });
        }
        tmps.push(tmp);
    }
    for ((path, _), tmp) in files.iter().zip(&tmps) {
        std::fs::rename(tmp, path).map_err(|source| CliError::Write { path: path.clone(), source })?;
    }
    Ok(())
}

fn reproduce(out: &Path, threads: Option<usize>, quiet: bool) -> Result<(), CliError> {
    let pb = progress_bar(selftrig::reproduce::RUNS, quiet);
    let r = selftrig::reproduce::reproduce(threads, &|| pb.inc(1))?;
    pb.finish_and_clear();
    let mut files: Vec<(PathBuf, Vec<u8>)> = vec![
        (out.join("table1.md"), r.table1.markdown().into_bytes()),
        (out.join("table2.md"), r.table2.markdown().into_bytes()),
        (out.join("table1.csv"), r.table1.csv().into_bytes()),
        (out.join("table2.csv"), r.table2.csv().into_bytes()),
        (out.join("table1.toml"), r.table1.scenario.clone().into_bytes()),
        (out.join("table2.toml"), r.table2.scenario.clone().into_bytes()),
        (out.join("baselines.md"), format!("# Constants of the comparison samplers\n\n{}", r.baselines.describe()).into_bytes()),
    ];
    for (stem, fig) in crate::figures::figures(&r) {
        let png = selftrig_plot::png(&fig, 2.0).map_err(|source| CliError::Figure { stem: stem.clone(), source })?;
        files.push((out.join(format!("{stem}.svg")), selftrig_plot::svg(&fig).into_bytes()));
        files.push((out.join(format!("{stem}.png")), png));
    }
    write_all(out, &files)?;
    println!("{}", r.table1.text());
    println!("{}", r.table2.text());
    println!("Constants of the comparison samplers:\n{}", r.baselines.describe());
    println!("wrote {} files to {}", files.len(), out.display());
    Ok(())
}

/// A file-name-safe form of a strategy name.
fn slug(name: &str) -> String {
    let s: String = name.chars().map(|c| if c.is_ascii_alphanumeric() { c.to_ascii_lowercase() } else { '-' }).collect();
    s.split('-').filter(|p| !p.is_empty()).collect::<Vec<_>>().join("-")
}

/// What `check` prints.
fn describe(p: &Problem, path: &Path) -> String {
    let m = &p.model;
    let mut o = format!("{}: valid scenario `{}`\n", path.display(), p.name);
    o += &format!("  states ({}): {}\n", m.states.len(), m.states.join(", "));
    o += &format!("  inputs ({}): {}\n", m.inputs.len(), m.inputs.join(", "));
    for (s, e) in m.states.iter().zip(&m.dynamics_src) {
        o += &format!("    d{s}/dt = {e}\n");
    }
    for (u, e) in m.inputs.iter().zip(&m.controller_src) {
        o += &format!("    {u} = {e}\n");
    }
    for par in &m.parameters {
        o += &format!(
            "  parameter {}: nominal {}, actual {}, range [{}, {}]{}\n",
            par.name,
            par.nominal,
            par.actual,
            par.range[0],
            par.range[1],
            if par.actual < par.range[0] || par.actual > par.range[1] { "  (warning: actual outside the range)" } else { "" }
        );
    }
    for (name, ch) in m.disturbances.iter().zip(&p.disturbances.channels) {
        o += &format!("  disturbance {name}: bound {}, {} segment(s)\n", ch.bound, ch.segments.len());
    }
    if !m.disturbances.is_empty() {
        o += &format!("  wbar = {}\n", p.disturbances.wbar());
    }
    let s = &p.settings;
    o += &format!(
        "  simulation: horizon {} s, weights q = {}, r = {}, rtol {:e}, atol {:e}\n",
        s.horizon, s.state_weight, s.input_weight, s.tolerances.rtol, s.tolerances.atol
    );
    o += &format!("  initial conditions: {}\n", p.initial_conditions.len());
    o += &format!("  strategies ({}):\n", p.strategies.len());
    for st in &p.strategies {
        let detail = st.strategy.describe();
        o += &format!("    {} [{}]: {detail}\n", st.name, st.kind);
    }
    o
}
