//! Shards of a batch with a `[sweep]`, written as `runs.jsonl` text and merged, give the same
//! bytes as one run of the whole batch (summary.csv, runs.csv, the JSON document), for
//! several shard counts; the shards tile the batch; a missing, doubled or foreign shard is
//! refused.

use selftrig::batch::{run_all, run_jobs, shard_range, BatchOptions, RunSink, Shard};
use selftrig::report::files::result_files;
use selftrig::report::merge::{merge, MergeError};
use selftrig::report::records::{journal_text, read_text, Header, Journaled};
use selftrig::scenario::{from_str, Problem};
use selftrig::sim::{Quiet, RunResult};
use std::path::Path;

/// Four kinds of strategy, one that diverges for the larger `a`, over a swept parameter.
fn problem(extra: &str) -> Problem {
    let text = format!(
        r#"
name = "sweep-shards"
[model]
states = ["x"]
inputs = ["u"]
dynamics = ["a*x + u"]
[model.parameters.a]
nominal = 1.0
range = [0.5, 4.0]
[controller]
law = ["-2*x"]
[simulation]
horizon = 2.0
divergence_bound = 50.0
[initial_conditions]
points = [[1.0], [-0.5], [2.0]]
[sweep]
a = [0.5, 1.0, 4.0{extra}]
[[strategy]]
name = "continuous"
kind = "continuous"
[[strategy]]
name = "periodic"
kind = "periodic"
period = 0.3
[[strategy]]
name = "event"
kind = "event"
rule = "relative"
c = 0.2
"#
    );
    from_str(&text, "sweep-shards.toml").expect("valid scenario")
}

struct NoFiles;
impl RunSink for NoFiles {
    type Observer = Quiet;
    type Error = std::convert::Infallible;
    fn start(&self, _: selftrig::batch::Job) -> Result<Quiet, Self::Error> {
        Ok(Quiet)
    }
    fn finish(&self, _: selftrig::batch::Job, _: Quiet, _: &RunResult) -> Result<(), Self::Error> {
        Ok(())
    }
}

/// The runs.jsonl text of shard `s` (runs in job order).
fn shard_text(p: &Problem, s: Shard, threads: usize) -> String {
    let range = shard_range(p, s);
    let jobs: Vec<usize> = range.clone().collect();
    let opts = BatchOptions { threads: Some(threads), ..BatchOptions::default() };
    let runs = run_jobs(p, &jobs, &opts, &|_| {}, &NoFiles).unwrap_or_else(|e| panic!("{e}"));
    journal_text(&Header::new(p, Some(s), range), &jobs.into_iter().zip(runs).collect())
}

fn read(text: &str, name: &str) -> Journaled {
    read_text(text.as_bytes(), Path::new(name)).expect("a runs.jsonl")
}

#[test]
fn merged_shards_equal_one_run_byte_for_byte() {
    let p = problem("");
    assert_eq!(p.jobs(), 3 * 3 * 3);
    let full = run_all(&p, &BatchOptions { threads: Some(2), ..BatchOptions::default() }, &|_| {}).unwrap();
    assert_eq!(full.len(), 9, "a group per strategy and case");
    let statuses: Vec<&str> = full.iter().flat_map(|g| &g.runs).map(|r| r.status.word()).collect();
    assert!(statuses.contains(&"ok") && statuses.iter().any(|s| *s != "ok"), "{statuses:?}");
    let want = result_files(&p, &full);
    for n in [1, 2, 3, 7] {
        // Shards in reverse order, run on one thread: order and threads do not matter.
        let shards: Vec<Journaled> = (1..=n).rev().map(|i| read(&shard_text(&p, Shard::new(i, n).unwrap(), 1), &format!("shard{i}/runs.jsonl"))).collect();
        let ranges: Vec<_> = (1..=n).map(|i| shard_range(&p, Shard::new(i, n).unwrap())).collect();
        assert!(ranges.windows(2).all(|w| w[0].end == w[1].start) && ranges[n - 1].end == p.jobs(), "{ranges:?}");
        let (q, merged) = merge(shards).unwrap_or_else(|e| panic!("n = {n}: {e}"));
        let got = result_files(&q, &merged);
        for ((name, a), (_, b)) in want.iter().zip(&got) {
            assert!(a == b, "n = {n}: {name} differs:\n{}\n---\n{}", String::from_utf8_lossy(a), String::from_utf8_lossy(b));
        }
    }
    // The summary has the swept parameter's column, one row per strategy and case.
    let summary = String::from_utf8(want[0].1.clone()).unwrap();
    assert!(summary.starts_with("strategy,kind,a,cost_mean,"), "{summary}");
    assert_eq!(summary.lines().nth(4).unwrap().split(',').take(3).collect::<Vec<_>>(), ["periodic", "periodic", "5e-1"]);
}

#[test]
fn missing_doubled_and_foreign_shards_are_refused() {
    let p = problem("");
    let s = |i, n| read(&shard_text(&p, Shard::new(i, n).unwrap(), 1), &format!("s{i}of{n}"));
    let err = |v: Vec<Journaled>| merge(v).map(|_| ()).unwrap_err();
    assert!(matches!(err(vec![s(1, 3), s(3, 3)]), MergeError::Missing { ref missing, count: 3 } if missing == &[2]));
    let e = err(vec![s(1, 2), s(2, 2), s(2, 2)]);
    assert!(matches!(e, MergeError::Duplicate { .. }), "{e}");
    assert!(err(vec![s(1, 2), s(2, 3)]).to_string().contains("cut into 3 shards, not 2"));
    let other = problem(", 3.0");
    let foreign = read(&shard_text(&other, Shard::new(2, 2).unwrap(), 1), "other");
    let e = err(vec![s(1, 2), foreign]);
    assert!(matches!(e, MergeError::Foreign { .. }), "{e}");
    // A record removed: the shard is incomplete.
    let text = shard_text(&p, Shard::new(2, 2).unwrap(), 1);
    let cut: String = text.lines().take(text.lines().count() - 1).map(|l| l.to_string() + "\n").collect();
    let e = err(vec![s(1, 2), read(&cut, "cut")]);
    assert!(matches!(e, MergeError::Incomplete { .. }), "{e}");
    assert!(e.to_string().contains("--shard 2/2") && e.to_string().contains("--resume"), "{e}");
}
