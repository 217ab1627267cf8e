//! Summaries ([`summarize`]) and exporters, one module per format: the comparison table as
//! aligned text ([`mod@table`]), the JSON document of `selftrig run --format json`
//! ([`mod@json`], derived from `serde` structs), the CSV files ([`mod@csv`], written by the
//! `csv` crate) and Markdown tables ([`mod@markdown`], for `selftrig reproduce`).

pub mod csv;
pub mod describe;
pub mod fault;
pub mod files;
pub mod json;
pub mod lock;
pub mod markdown;
pub mod merge;
pub mod read;
pub mod records;
pub mod table;

pub use self::csv::{runs_csv, samples_csv, summary_csv};
pub use self::describe::describe;
pub use self::json::{json_document, RunDocument};
pub use self::table::table;

use crate::batch::StrategyRuns;
use crate::scenario::StrategyKind;
use crate::sim::RunResult;

/// Summary of one strategy over its runs.
///
/// Means are over the runs that ended `ok` (`ok` of them): a run that stopped early did not
/// run to the horizon, and its cost and updates are not comparable. They are `None` when no
/// run ended `ok`. Extremes (`min_interval`, `max_interval`, `max_deviation`) are over all
/// runs: an interval a sampler produced is an interval, however the run ended.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Strategy name.
    pub name: String,
    /// Kind.
    pub kind: String,
    /// Whether intervals are meaningful (not `continuous`).
    pub sampled: bool,
    /// The swept parameters' names and values in this case (empty without `[sweep]`).
    pub parameters: Vec<(String, f64)>,
    /// Mean cost over the `ok` runs.
    pub cost_mean: Option<f64>,
    /// Mean number of updates over the `ok` runs.
    pub updates_mean: Option<f64>,
    /// Mean of the `ok` runs' mean intervals (`None` for `continuous`).
    pub mean_interval: Option<f64>,
    /// Smallest interval over all runs.
    pub min_interval: Option<f64>,
    /// Largest interval over all runs.
    pub max_interval: Option<f64>,
    /// Largest deviation over all runs.
    pub max_deviation: f64,
    /// Runs that ended `ok`: the runs the means are over.
    pub ok: usize,
    /// Runs.
    pub runs: usize,
    /// For a `region-table` strategy, the updates over all runs whose interval came from the
    /// fallback formula (no box of the table held `x_k`); `None` for every other kind.
    pub fallback_updates: Option<u64>,
    /// On a network (`[network]`), the packet counts over all runs; `None` without one.
    pub packets: Option<Packets>,
}

/// The packets of a strategy's runs over a network: counts summed over all runs, the
/// largest delay over all runs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Packets {
    /// Packets sent.
    pub sent: u64,
    /// Packets lost.
    pub lost: u64,
    /// Packets discarded as stale.
    pub stale: u64,
    /// The largest delay of an arrived packet [s].
    pub max_delay: f64,
}

impl Packets {
    /// The counts of `runs`.
    pub fn of(runs: &[RunResult]) -> Packets {
        runs.iter().fold(Packets::default(), |p, r| Packets {
            sent: p.sent + r.packets_sent,
            lost: p.lost + r.packets_lost,
            stale: p.stale + r.packets_stale,
            max_delay: p.max_delay.max(r.max_delay),
        })
    }
}

impl Summary {
    /// Whether every run ended `ok` (the means are over all runs).
    pub fn all_ok(&self) -> bool {
        self.ok == self.runs
    }
}

/// The mean, `None` of nothing.
fn mean(v: impl Iterator<Item = f64>) -> Option<f64> {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    (n > 0).then(|| s / n as f64)
}

/// Summarise the runs of one strategy: means over the `ok` runs, extremes over all runs.
pub fn summarize(s: &StrategyRuns) -> Summary {
    let opt = |f: fn(f64, f64) -> f64, get: fn(&RunResult) -> Option<f64>| s.runs.iter().filter_map(get).reduce(f);
    let ok = || s.runs.iter().filter(|r| r.status.is_ok());
    Summary {
        name: s.name.clone(),
        kind: s.kind.to_string(),
        sampled: s.sampled,
        parameters: s.case.1.clone(),
        cost_mean: mean(ok().map(|r| r.cost)),
        updates_mean: mean(ok().map(|r| r.updates as f64)),
        mean_interval: if s.sampled { mean(ok().filter_map(|r| r.mean_interval)) } else { None },
        min_interval: opt(f64::min, |r| r.min_interval),
        max_interval: opt(f64::max, |r| r.max_interval),
        max_deviation: s.runs.iter().map(|r| r.max_deviation).fold(0.0, f64::max),
        ok: ok().count(),
        runs: s.runs.len(),
        fallback_updates: (s.kind == StrategyKind::RegionTable).then(|| s.runs.iter().map(|r| r.fallback_updates).sum()),
        packets: s.networked.then(|| Packets::of(&s.runs)),
    }
}

#[cfg(test)]
mod tests {
    use crate::batch::{run_all, BatchOptions};

    /// A short rigid-body batch whose event-triggered strategy is named `event, "tight"`.
    fn batch() -> (crate::scenario::Problem, Vec<crate::batch::StrategyRuns>) {
        let text = crate::examples::example("rigid-body")
            .expect("built-in example")
            .replace("horizon = 15.0", "horizon = 0.3")
            .replace("count = 25", "count = 2")
            .replace("name = \"event-triggered\"", "name = \"event, \\\"tight\\\"\"");
        let p = crate::scenario::from_str(&text, "quoting.toml").expect("valid scenario");
        let opts = BatchOptions { threads: Some(1), ..BatchOptions::default() };
        let r = run_all(&p, &opts, &|_| {}).expect("runs");
        (p, r)
    }

    #[test]
    fn names_with_commas_and_quotes_are_quoted_in_csv_and_escaped_in_json() {
        let (p, r) = batch();
        assert_eq!(r[1].name, "event, \"tight\"");
        let summary = super::summary_csv(&r);
        let lines: Vec<&str> = summary.lines().collect();
        assert_eq!(lines.len(), 4);
        assert!(lines[1].starts_with("continuous,continuous,"), "{summary}");
        assert!(lines[2].starts_with("\"event, \"\"tight\"\"\",event,"), "{summary}");
        let runs = super::runs_csv(&r, &p.model.states);
        assert_eq!(runs.lines().filter(|l| l.starts_with("\"event, \"\"tight\"\"\",")).count(), 2, "{runs}");
        let json = serde_json::to_string(&super::json_document(&p.name, &r)).unwrap();
        assert!(json.contains(r#""name":"event, \"tight\"""#), "{json}");
    }

    #[test]
    fn the_document_is_the_derived_structs() {
        let (p, r) = batch();
        let doc = super::RunDocument::new(&p.name, &r);
        // Serialised directly or through a `Value` (as the CLI prints it): the same text.
        let direct = serde_json::to_string_pretty(&doc).unwrap();
        let value = serde_json::to_string_pretty(&super::json_document(&p.name, &r)).unwrap();
        assert_eq!(direct, value);
        assert_eq!(doc.strategies.len(), 3);
        assert_eq!(doc.strategies[0].mean_interval, None);
    }
}
