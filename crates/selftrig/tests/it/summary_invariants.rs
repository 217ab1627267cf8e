//! `min <= mean <= max` for the intervals of every summary and every run of a varied batch:
//! every strategy kind, runs that end `ok`, runs stopped by the update cap, runs that diverge
//! and runs that fail at once.

use selftrig::batch::{run_all, BatchOptions, StrategyRuns};
use selftrig::report::summarize;
use selftrig::scenario::from_str;

fn kinds() -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../selftrig-cli/tests/golden/kinds.toml");
    std::fs::read_to_string(path)
        .expect("the golden kinds scenario")
        // A period that is a power of two: `k * period` is exact, so the runs end at the
        // horizon after exactly 64 intervals (see the note at the end of the file).
        .replace("period = 0.05", "period = 0.0625")
}

fn batch(text: &str) -> Vec<StrategyRuns> {
    let p = from_str(text, "varied.toml").unwrap_or_else(|e| panic!("{e}"));
    run_all(&p, &BatchOptions { threads: Some(1), ..BatchOptions::default() }, &|_| {}).expect("runs")
}

/// The scenarios of the batch, named.
fn scenarios() -> Vec<(&'static str, String)> {
    let rigid = selftrig::examples::example("rigid-body").expect("built-in").replace("count = 25", "count = 6");
    vec![
        ("kinds", kinds()),
        ("kinds, at most 60 updates", kinds().replace("atol = 1e-11\n", "atol = 1e-11\nmax_updates = 60\n")),
        ("kinds, a longer horizon", kinds().replace("horizon = 4.0", "horizon = 9.0")),
        // The paper's printed `- 3 x3^2`: diverging runs under sampling.
        ("rigid body, printed law", rigid.replace("+ 3*x3^2", "- 3*x3^2")),
        ("rigid body, at most 500 updates", rigid.replace("atol = 1e-12\n", "atol = 1e-12\nmax_updates = 500\n")),
        ("rigid body, a law of 0/0", rigid.replace("law = [\"-x1*x2 - 2*x2*x3 - x1 - x3\", \"2*x1*x2*x3 + 3*x3^2 - x2\"]", "law = [\"0/0\", \"0/0\"]")),
    ]
}

fn within(what: &str, min: Option<f64>, mean: Option<f64>, max: Option<f64>) -> Result<(), String> {
    let Some(mean) = mean else { return Ok(()) };
    // A NaN anywhere fails too: `m <= mean` is false for it.
    let ordered = |lo: f64, hi: f64| lo <= hi;
    if min.is_some_and(|m| !ordered(m, mean)) || max.is_some_and(|m| !ordered(mean, m)) {
        return Err(format!("{what}: min {min:?}, mean {mean}, max {max:?}"));
    }
    Ok(())
}

#[test]
fn min_mean_max_over_a_varied_batch() {
    let mut failures = Vec::new();
    let (mut stopped, mut ok, mut no_mean) = (0, 0, 0);
    for (name, text) in scenarios() {
        for s in batch(&text) {
            let sum = summarize(&s);
            if s.sampled && sum.mean_interval.is_none() {
                no_mean += 1;
            }
            failures.extend(within(&format!("{name}: {}", s.name), sum.min_interval, sum.mean_interval, sum.max_interval).err());
            for (i, r) in s.runs.iter().enumerate() {
                if r.status.is_ok() {
                    ok += 1;
                } else {
                    stopped += 1;
                }
                let what = format!("{name}: {} run {i} ({}, t_end {})", s.name, r.status.word(), r.t_end);
                failures.extend(within(&what, r.min_interval, r.mean_interval, r.max_interval).err());
            }
        }
    }
    assert!(failures.is_empty(), "{} of them:\n{}", failures.len(), failures.join("\n"));
    // The batch is varied: each kind of end occurs often.
    assert!(ok > 100 && stopped > 50 && no_mean >= 10, "ok {ok}, stopped {stopped}, strategies without a mean {no_mean}");
}

// Note: the golden scenario's `period = 0.05` is not exact in binary; after 80 periods the
// accumulated instant is `4 - 4e-16`, below the horizon, so each run takes an 81st sample and
// its last interval, cut by the horizon, is 4e-16 s long. The mean `horizon / updates` (49.38
// ms) then falls below the smallest complete interval (50 ms): the cut last interval counts in
// the mean and not in the extremes (docs/src/reference/output.md, "Summaries").
