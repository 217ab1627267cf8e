//! Honest summaries: means (cost, updates, mean interval) are over the runs that ended `ok`,
//! absent when none did, in the table, `summary.csv` and the JSON document alike; a run that
//! stopped early reports the time it ran and its mean interval over that time.

use selftrig::batch::{run_all, BatchOptions, StrategyRuns};
use selftrig::report::{json_document, summarize, summary_csv, table};
use selftrig::scenario::{from_str, Problem};
use serde_json::Value;

fn problem(text: &str) -> Problem {
    from_str(text, "summary.toml").unwrap_or_else(|e| panic!("{e}"))
}

fn batch(p: &Problem) -> Vec<StrategyRuns> {
    run_all(p, &BatchOptions { threads: Some(1), ..BatchOptions::default() }, &|_| {}).expect("runs")
}

/// The rigid body of Table 1 from `points`, with `extra` lines in `[simulation]`.
fn rigid_body(points: &str, extra: &str) -> String {
    selftrig::examples::example("rigid-body")
        .expect("built-in example")
        .replace("sphere = { radius = 1.0, count = 25 }", &format!("points = {points}"))
        .replace("atol = 1e-12\n", &format!("atol = 1e-12\n{extra}\n"))
}

/// Four initial conditions on the unit sphere.
const POINTS: &str = "[[1.0, 0.0, 0.0], [0.0, 0.6, 0.8], [-0.48, 0.6, -0.64], [0.0, 0.0, -1.0]]";

/// The fields of `summary.csv`'s row of `strategy`, by column name.
fn csv_row(csv: &str, strategy: &str) -> std::collections::BTreeMap<String, String> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let row = lines.find(|l| l.starts_with(&format!("{strategy},"))).unwrap_or_else(|| panic!("no row {strategy}:\n{csv}"));
    header.iter().map(|h| h.to_string()).zip(row.split(',').map(String::from)).collect()
}

/// The cells of the table's row of `strategy` after its name (split on runs of spaces).
fn table_row(text: &str, strategy: &str) -> Vec<String> {
    let line = text.lines().find(|l| l.starts_with(strategy)).unwrap_or_else(|| panic!("no row {strategy}:\n{text}"));
    line[strategy.len()..].split_whitespace().map(String::from).collect()
}

fn json_strategy<'a>(doc: &'a Value, name: &str) -> &'a Value {
    doc["strategies"].as_array().unwrap().iter().find(|s| s["name"] == name).unwrap_or_else(|| panic!("no {name}"))
}

/// The case: with `max_updates = 1000` no robust run reaches the horizon (each needs
/// about 3,500 updates). Averaging them in gave `J mean 2.21`, below continuous control's
/// cost (impossible for a sampled loop of the same plant), and `mean h = 15 s / 1001` larger
/// than the largest interval.
#[test]
fn runs_stopped_by_the_update_cap_are_not_averaged() {
    let p = problem(&rigid_body(POINTS, "max_updates = 1000"));
    let r = batch(&p);
    let robust = &r[2];
    assert_eq!(robust.name, "robust self-triggered");
    for run in &robust.runs {
        assert_eq!(run.status.word(), "zeno", "{:?}", run.status);
        assert!(run.t_end < p.settings.horizon, "t_end = {}", run.t_end);
        assert_eq!(run.updates, 1001);
        // It stopped at its 1001st sampling instant: its mean interval is that of the 1000
        // intervals it ran, between the smallest and the largest.
        let mean = run.mean_interval.expect("a sampled run");
        assert!((mean - run.t_end / 1000.0).abs() <= 1e-15 * mean, "{mean} vs t_end = {}", run.t_end);
        assert!(run.min_interval.unwrap() <= mean && mean <= run.max_interval.unwrap(), "{mean} vs {:?}", run);
    }
    // Table: no mean over no ok run, the count, and the note saying what the means are over.
    let sums: Vec<_> = r.iter().map(summarize).collect();
    let text = table(&p.name, &sums);
    let row = table_row(&text, "robust self-triggered");
    assert_eq!(row[0], "robust", "{text}");
    assert_eq!(&row[1..3], ["-", "-"], "J mean and mean h of no ok run:\n{text}");
    assert_eq!(row[5], "-", "updates:\n{text}");
    assert_eq!(row.last().unwrap(), "0/4", "{text}");
    assert!(text.contains("means over the runs that ended ok"), "{text}");
    // Continuous control and the event rule all ended ok: their means are unchanged.
    assert!(table_row(&text, "continuous")[1].parse::<f64>().is_ok(), "{text}");
    // summary.csv: empty means, the counts.
    let csv = summary_csv(&r);
    let row = csv_row(&csv, "robust self-triggered");
    for key in ["cost_mean", "updates_mean", "mean_interval"] {
        assert_eq!(row[key], "", "{key}:\n{csv}");
    }
    assert_eq!((row["ok"].as_str(), row["runs"].as_str()), ("0", "4"), "{csv}");
    assert!(!row["min_interval"].is_empty() && !row["max_interval"].is_empty(), "extremes are over all runs:\n{csv}");
    // JSON: null means; run entries carry t_end.
    let doc = json_document(&p.name, &r);
    let s = json_strategy(&doc, "robust self-triggered");
    for key in ["cost_mean", "updates_mean", "mean_interval"] {
        assert!(s[key].is_null(), "{key}: {}", s[key]);
    }
    assert_eq!(s["ok"], 0);
    let t_end = s["runs"][0]["t_end"].as_f64().unwrap();
    assert!(t_end < 15.0 && (s["runs"][0]["mean_interval"].as_f64().unwrap() - t_end / 1000.0).abs() < 1e-15);
}

/// A law of `0/0` fails every run at `t = 0` with cost 0: that was printed `J mean 0.0`.
#[test]
fn no_ok_run_gives_no_mean() {
    let text = rigid_body(POINTS, "").replace("law = [\"-x1*x2 - 2*x2*x3 - x1 - x3\", \"2*x1*x2*x3 + 3*x3^2 - x2\"]", "law = [\"0/0\", \"0/0\"]");
    let p = problem(&text);
    let r = batch(&p);
    assert!(r.iter().all(|s| s.runs.iter().all(|run| !run.status.is_ok())), "every run fails");
    let sums: Vec<_> = r.iter().map(summarize).collect();
    let t = table(&p.name, &sums);
    for s in &p.strategies {
        let row = table_row(&t, &s.name);
        assert_eq!(row[1], "-", "J mean of {}:\n{t}", s.name);
        assert_eq!(row[2], "-", "mean h of {}:\n{t}", s.name);
        assert_eq!(row.last().unwrap(), "0/4", "{t}");
    }
    let csv = summary_csv(&r);
    let doc = json_document(&p.name, &r);
    for s in &p.strategies {
        assert_eq!(csv_row(&csv, &s.name)["cost_mean"], "", "{csv}");
        assert!(json_strategy(&doc, &s.name)["cost_mean"].is_null());
        assert!(json_strategy(&doc, &s.name)["updates_mean"].is_null());
    }
}

/// With a cap between the runs' numbers of updates some robust runs end `ok` and some do
/// not. The means are those of the `ok` runs alone: equal to the means of a batch of only
/// their initial conditions (where every run ends `ok`), to rounding.
#[test]
fn means_are_those_of_the_ok_runs() {
    let wide = "[[1.0, 0.0, 0.0], [0.0, 0.6, 0.8], [-0.48, 0.6, -0.64], [0.0, 0.0, -1.0], [0.6, -0.8, 0.0], [0.36, 0.48, 0.8]]";
    let all = batch(&problem(&rigid_body(wide, "")));
    let mut updates: Vec<u64> = all[2].runs.iter().map(|r| r.updates).collect();
    updates.sort_unstable();
    assert!(updates[0] < updates[5], "the runs need different numbers of updates: {updates:?}");
    let cap = updates[2];
    let capped = batch(&problem(&rigid_body(wide, &format!("max_updates = {cap}"))));
    let robust = &capped[2];
    let ok: Vec<usize> = (0..robust.runs.len()).filter(|&i| robust.runs[i].status.is_ok()).collect();
    assert!(!ok.is_empty() && ok.len() < robust.runs.len(), "mixed statuses: {ok:?}");
    let points: Vec<String> = ok.iter().map(|&i| format!("{:?}", robust.runs[i].x0)).collect();
    let only_ok = batch(&problem(&rigid_body(&format!("[{}]", points.join(", ")), "")));
    assert!(only_ok[2].runs.iter().all(|r| r.status.is_ok()));
    let doc = json_document("capped", &capped);
    let reference = json_document("ok", &only_ok);
    let (got, want) = (json_strategy(&doc, "robust self-triggered"), json_strategy(&reference, "robust self-triggered"));
    for key in ["cost_mean", "updates_mean", "mean_interval"] {
        let (g, w) = (got[key].as_f64().unwrap(), want[key].as_f64().unwrap());
        assert!((g - w).abs() <= 1e-12 * w.abs(), "{key}: {g} over the ok runs vs {w}");
    }
    assert_eq!(got["ok"].as_u64(), Some(ok.len() as u64));
    let csv = summary_csv(&capped);
    let row = csv_row(&csv, "robust self-triggered");
    let g: f64 = row["cost_mean"].parse().unwrap();
    assert!((g - want["cost_mean"].as_f64().unwrap()).abs() <= 1e-12 * g, "{csv}");
    assert_eq!(row["ok"], ok.len().to_string());
    let sums: Vec<_> = capped.iter().map(summarize).collect();
    let t = table("capped", &sums);
    let cell = &table_row(&t, "robust self-triggered")[1];
    assert_eq!(cell, &format!("{:.6}", want["cost_mean"].as_f64().unwrap()), "{t}");
}
