//! The sweep benchmark of issue #11: 100,000 runs of the rigid body under the robust sampler
//! (the `rigid-body-robustness` scenario's robust strategy, horizon 15 s, rtol 1e-10), from a
//! seeded ball of 10,000 initial conditions, in each of 10 values of `eta` swept over its range
//! `[1, 8.2]` (`[sweep]`). Prints runs per second per core, on one thread and on every core,
//! and the hold intervals per second.
//!
//! `cargo bench -p selftrig --bench sweep`; `SELFTRIG_SWEEP_RUNS=N` runs N runs instead
//! (rounded to a multiple of the 10 cases). A plain timed run, not criterion: one sweep takes
//! minutes, and what is measured is the batch runner over many runs, not one run's noise.

use selftrig::batch::{run_all, BatchOptions};
use selftrig::examples::example;
use selftrig::scenario::{from_str, Problem};
use std::time::Instant;

/// The sweep's scenario with `ics` initial conditions.
fn scenario(ics: usize) -> Problem {
    let base = example("rigid-body-robustness").expect("built-in");
    let head = &base[..base.find("[[strategy]]").expect("strategies")];
    let robust = &base[base.find("[[strategy]]\nname = \"robust self-triggered\"").expect("the robust strategy")..];
    let text = head.replace("sphere = { radius = 1.0, count = 25 }", &format!("ball = {{ radius = 1.0, count = {ics}, seed = 11 }}"))
        + "[sweep]\neta = { from = 1.0, to = 8.2, count = 10 }\n\n"
        + robust;
    from_str(&text, "sweep-bench.toml").expect("valid scenario")
}

fn timed(p: &Problem, threads: usize) -> (f64, u64, usize) {
    let opts = BatchOptions { threads: Some(threads), ..BatchOptions::default() };
    let start = Instant::now();
    let r = run_all(p, &opts, &|_| {}).expect("runs");
    let secs = start.elapsed().as_secs_f64();
    let updates = r.iter().flat_map(|s| &s.runs).map(|x| x.updates).sum();
    let ok = r.iter().flat_map(|s| &s.runs).filter(|x| x.status.is_ok()).count();
    (secs, updates, ok)
}

fn main() {
    if std::env::args().any(|a| a == "--list" || a == "--test") {
        return;
    }
    let runs: usize = std::env::var("SELFTRIG_SWEEP_RUNS").ok().and_then(|v| v.parse().ok()).unwrap_or(100_000);
    let p = scenario((runs / 10).max(1));
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    println!("sweep: {} runs (10 cases of eta x {} initial conditions), robust sampler, 15 s each", p.jobs(), p.initial_conditions.len());
    for threads in [1, cores] {
        let (secs, updates, ok) = timed(&p, threads);
        println!(
            "  {threads} thread(s): {secs:.1} s, {:.0} runs/s, {:.0} runs/s per core, {:.2e} hold intervals/s per core ({ok} ok)",
            p.jobs() as f64 / secs,
            p.jobs() as f64 / secs / threads as f64,
            updates as f64 / secs / threads as f64
        );
        if cores == 1 {
            break;
        }
    }
}
