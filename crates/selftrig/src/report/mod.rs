//! Summaries ([`summarize`]) and exporters, one module per format: the comparison table as
//! aligned text ([`mod@table`]), the JSON document of `selftrig run --format json`
//! ([`mod@json`], derived from `serde` structs), the CSV files ([`mod@csv`], written by the
//! `csv` crate) and Markdown tables ([`mod@markdown`], for `selftrig reproduce`).

pub mod csv;
pub mod describe;
pub mod files;
pub mod json;
pub mod markdown;
pub mod read;
pub mod table;

pub use self::csv::{runs_csv, samples_csv, summary_csv};
pub use self::describe::describe;
pub use self::json::{json_document, RunDocument};
pub use self::table::table;

use crate::batch::StrategyRuns;
use crate::sim::{RunResult, Status};

/// Summary of one strategy over its runs.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Strategy name.
    pub name: String,
    /// Kind.
    pub kind: String,
    /// Mean cost over runs.
    pub cost_mean: f64,
    /// Mean number of updates.
    pub updates_mean: f64,
    /// Mean of the runs' mean intervals.
    pub mean_interval: Option<f64>,
    /// Smallest interval over runs.
    pub min_interval: Option<f64>,
    /// Largest interval over runs.
    pub max_interval: Option<f64>,
    /// Largest deviation over runs.
    pub max_deviation: f64,
    /// Runs that ended `ok`.
    pub ok: usize,
    /// Runs.
    pub runs: usize,
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 {
        f64::NAN
    } else {
        s / n as f64
    }
}

/// Summarise the runs of one strategy.
pub fn summarize(s: &StrategyRuns) -> Summary {
    let opt = |f: fn(f64, f64) -> f64, get: fn(&RunResult) -> Option<f64>| s.runs.iter().filter_map(get).reduce(f);
    Summary {
        name: s.name.clone(),
        kind: s.kind.to_string(),
        cost_mean: mean(s.runs.iter().map(|r| r.cost)),
        updates_mean: mean(s.runs.iter().map(|r| r.updates as f64)),
        mean_interval: if s.sampled { Some(mean(s.runs.iter().filter_map(|r| r.mean_interval))) } else { None },
        min_interval: opt(f64::min, |r| r.min_interval),
        max_interval: opt(f64::max, |r| r.max_interval),
        max_deviation: s.runs.iter().map(|r| r.max_deviation).fold(0.0, f64::max),
        ok: s.runs.iter().filter(|r| r.status == Status::Ok).count(),
        runs: s.runs.len(),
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
