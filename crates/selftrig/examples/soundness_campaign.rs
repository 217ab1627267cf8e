//! A soundness campaign for `selftrig certify`: the generator and checker of
//! `tests/it/soundness_fuzz.rs` for a wall-clock budget.
//!
//! ```sh
//! cargo run --release --example soundness_campaign -p selftrig -- --minutes 60 --seed 7 --out campaign
//! ```
//!
//! Options: `--minutes M` (default 60; the last 15% of it, at least a minute but at most half,
//! shrinks the violations found, or runs more cases when there are none), `--seed S` (default 1), `--out DIR` (a reproducer per violation:
//! `violation-NNN.toml`, its account in comments above the scenario), `--threads N` (default:
//! every core), `--max-boxes B` (certify's budget per strategy, default 5000),
//! `--shrink-per-class K` (default 3), `--verbose` (a line per case), `--case SEED` (only the
//! case of that seed, as a campaign prints it, with its scenario). The last line is the summary: cases, parse-skips,
//! claims certified, proofs checked, violations.

#[path = "../tests/support/soundness/mod.rs"]
mod soundness;

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use soundness::findings::{by_class, findings, Finding};
use soundness::fuzz::{drive, secs, since, Config};
use soundness::tally::Tally;

struct Args {
    minutes: f64,
    seed: u64,
    out: Option<PathBuf>,
    threads: usize,
    max_boxes: usize,
    shrink_per_class: usize,
    verbose: bool,
    case: Option<u64>,
}

fn parse() -> Result<Args, String> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut a = Args { minutes: 60.0, seed: 1, out: None, threads: cores, max_boxes: 5000, shrink_per_class: 3, verbose: false, case: None };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        if flag == "--verbose" {
            a.verbose = true;
            continue;
        }
        let value = it.next().ok_or_else(|| format!("{flag} needs a value"))?;
        let bad = |e: &dyn std::fmt::Display| format!("{flag} {value}: {e}");
        match flag.as_str() {
            "--minutes" => a.minutes = value.parse().map_err(|e| bad(&e))?,
            "--seed" => a.seed = value.parse().map_err(|e| bad(&e))?,
            "--out" => a.out = Some(PathBuf::from(&value)),
            "--threads" => a.threads = value.parse().map_err(|e| bad(&e))?,
            "--max-boxes" => a.max_boxes = value.parse().map_err(|e| bad(&e))?,
            "--shrink-per-class" => a.shrink_per_class = value.parse().map_err(|e| bad(&e))?,
            "--case" => a.case = Some(value.parse().map_err(|e| bad(&e))?),
            _ => return Err(format!("unknown option {flag}")),
        }
    }
    if !(a.minutes.is_finite() && a.minutes > 0.0) {
        return Err("--minutes must be positive".into());
    }
    Ok(a)
}

fn main() {
    let args = match parse() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    };
    if let Some(seed) = args.case {
        return one_case(&args, seed);
    }
    let start = Instant::now();
    let total = args.minutes * 60.0;
    let shrink = (0.15 * total).max(60.0).min(0.5 * total);
    let mut cfg = Config::new(args.max_boxes);
    cfg.shrink_per_class = args.shrink_per_class;
    let tally = run_cases(&args, &cfg, start, total - shrink);
    let found = findings(&tally.raw, &cfg, start + secs(total));
    report(&args, &tally, &found, start);
}

/// One case (`--case SEED`, the seed a campaign prints): its scenario, figures and findings.
fn one_case(args: &Args, seed: u64) {
    let start = Instant::now();
    println!("{}", soundness::generate::generate(seed).toml());
    let mut cfg = Config::new(args.max_boxes);
    cfg.shrink_per_class = args.shrink_per_class;
    let tally = soundness::fuzz::run_case(seed, &cfg);
    let found = findings(&tally.raw, &cfg, start + secs(args.minutes * 60.0));
    report(args, &tally, &found, start);
}

/// The cases, with a progress line every minute and a line per case with a violation.
fn run_cases(args: &Args, cfg: &Config, start: Instant, seconds: f64) -> Tally {
    let done = AtomicUsize::new(0);
    let last = std::sync::Mutex::new(0u64);
    let progress = |t: &Tally, seed: u64| {
        let k = done.fetch_add(1, Ordering::SeqCst) + 1;
        if args.verbose {
            eprintln!(
                "case seed {seed}: {:.2} s (certify {:.2} s, checks {:.2} s), {} claims, {} proved, {} runs",
                t.slowest.0, t.certify_seconds, t.check_seconds, t.claims, t.proved, t.runs
            );
        }
        if !t.raw.is_empty() {
            eprintln!(
                "case seed {seed}: {} violation(s) ({})",
                t.raw.len(),
                t.raw.iter().map(|r| format!("{:?}", r.violation.what)).collect::<Vec<_>>().join(", ")
            );
        }
        let minute = (since(start) / 60.0) as u64;
        let mut l = last.lock().expect("progress");
        if minute > *l {
            *l = minute;
            eprintln!("{:.0} s: {k} cases", since(start));
        }
    };
    let mut tally = drive(args.seed, cfg, args.threads, start + secs(seconds), (0, u64::MAX), &progress);
    // Nothing to shrink: the time kept for it goes to more cases.
    if tally.raw.is_empty() {
        let more = drive(args.seed, cfg, args.threads, start + secs(args.minutes * 60.0), (tally.cases as u64, u64::MAX), &progress);
        tally.add(more);
    }
    tally
}

/// The findings by class, the reproducers written, and the summary line last.
fn report(args: &Args, tally: &Tally, found: &[Finding], start: Instant) {
    for f in found {
        println!("\n{}", f.text);
    }
    for m in &tally.mismatches {
        println!("checker mismatch: {m}");
    }
    for e in tally.errors.iter().take(5) {
        println!("certify refused a case: {e}");
    }
    for m in &tally.inconclusive_examples {
        println!("inconclusive (the simulator stopped at a jump of the field): {m}");
    }
    if let Some(dir) = &args.out {
        if let Err(e) = write(dir, found) {
            eprintln!("error: cannot write the reproducers to {}: {e}", dir.display());
        }
    }
    println!("\nviolations by class:");
    for (class, list) in by_class(found) {
        let known = if list[0].known { "known" } else { "NEW" };
        println!("  {:4} [{known}] {class} (shrunk: {})", list.len(), list.iter().filter(|f| f.shrunk).count());
    }
    println!("campaign seed {}, {:.1} min: {}", args.seed, since(start) / 60.0, tally.line());
}

/// One file per violation: the account as comments, then the scenario.
fn write(dir: &PathBuf, found: &[Finding]) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    for (i, f) in found.iter().enumerate() {
        let head: String = f.text.lines().take_while(|l| !l.starts_with("# selftrig certify")).map(|l| format!("# {l}\n")).collect();
        std::fs::write(dir.join(format!("violation-{i:03}.toml")), format!("{head}{}", f.toml))?;
    }
    Ok(())
}
