//! Summaries and exporters: the comparison table, the JSON document and the CSV files.

use crate::batch::StrategyRuns;
use crate::sim::Status;
use serde_json::{json, Value};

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
    let opt = |f: fn(f64, f64) -> f64, get: fn(&crate::sim::RunResult) -> Option<f64>| {
        s.runs.iter().filter_map(get).reduce(f)
    };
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

fn fmt_opt_ms(v: Option<f64>) -> String {
    v.map_or_else(|| "-".to_string(), |x| format!("{:.4}", x * 1e3))
}

/// The comparison table as aligned text.
pub fn table(scenario: &str, summaries: &[Summary]) -> String {
    let header = ["strategy", "kind", "J mean", "mean h [ms]", "min h [ms]", "max h [ms]", "updates", "max |x_k-x|", "ok"];
    let rows: Vec<Vec<String>> = summaries
        .iter()
        .map(|s| {
            vec![
                s.name.clone(),
                s.kind.clone(),
                format!("{:.6}", s.cost_mean),
                fmt_opt_ms(s.mean_interval),
                fmt_opt_ms(s.min_interval),
                fmt_opt_ms(s.max_interval),
                if s.mean_interval.is_some() { format!("{:.1}", s.updates_mean) } else { "-".into() },
                if s.mean_interval.is_some() { format!("{:.3e}", s.max_deviation) } else { "-".into() },
                format!("{}/{}", s.ok, s.runs),
            ]
        })
        .collect();
    let mut w: Vec<usize> = header.iter().map(|h| h.chars().count()).collect();
    for r in &rows {
        for (i, c) in r.iter().enumerate() {
            w[i] = w[i].max(c.chars().count());
        }
    }
    let line = |cells: Vec<String>| -> String {
        cells
            .iter()
            .enumerate()
            .map(|(i, c)| if i < 2 { format!("{c:<w$}", w = w[i]) } else { format!("{c:>w$}", w = w[i]) })
            .collect::<Vec<_>>()
            .join("  ")
            .trim_end()
            .to_string()
    };
    let mut out = format!("scenario: {scenario}\n");
    out += &line(header.iter().map(|s| s.to_string()).collect());
    out.push('\n');
    out += &"-".repeat(w.iter().sum::<usize>() + 2 * (w.len() - 1));
    out.push('\n');
    for r in rows {
        out += &line(r);
        out.push('\n');
    }
    out
}

fn num(v: f64) -> Value {
    if v.is_finite() {
        json!(v)
    } else {
        Value::Null
    }
}

fn status_json(s: &Status) -> (Value, Value) {
    match s {
        Status::Ok => (json!("ok"), Value::Null),
        Status::Diverged { t } => (json!("diverged"), json!({ "t": t })),
        Status::Zeno { t, reason } | Status::Failed { t, reason } => (json!(s.word()), json!({ "t": t, "reason": reason })),
    }
}

/// The JSON document of `selftrig run --format json`.
pub fn json_document(scenario: &str, results: &[StrategyRuns]) -> Value {
    let strategies: Vec<Value> = results
        .iter()
        .map(|s| {
            let sum = summarize(s);
            let runs: Vec<Value> = s
                .runs
                .iter()
                .map(|r| {
                    let (status, detail) = status_json(&r.status);
                    json!({
                        "x0": r.x0, "cost": num(r.cost), "updates": r.updates,
                        "mean_interval": r.mean_interval.map(num), "min_interval": r.min_interval.map(num),
                        "max_interval": r.max_interval.map(num), "max_deviation": num(r.max_deviation),
                        "final_state": r.final_state.iter().map(|v| num(*v)).collect::<Vec<_>>(),
                        "status": status, "status_detail": detail, "t_end": r.t_end,
                    })
                })
                .collect();
            json!({
                "name": s.name, "kind": s.kind, "cost_mean": num(sum.cost_mean), "updates_mean": num(sum.updates_mean),
                "mean_interval": sum.mean_interval.map(num), "min_interval": sum.min_interval.map(num),
                "max_interval": sum.max_interval.map(num), "max_deviation": num(sum.max_deviation),
                "ok": sum.ok, "runs": runs,
            })
        })
        .collect();
    json!({ "scenario": scenario, "strategies": strategies })
}

fn csv_opt(v: Option<f64>) -> String {
    v.map_or_else(String::new, |x| format!("{x:e}"))
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// `summary.csv`: one row per strategy.
pub fn summary_csv(results: &[StrategyRuns]) -> String {
    let mut out = String::from("strategy,kind,cost_mean,updates_mean,mean_interval,min_interval,max_interval,max_deviation,ok,runs\n");
    for s in results {
        let m = summarize(s);
        out += &format!(
            "{},{},{:e},{:e},{},{},{},{:e},{},{}\n",
            csv_field(&m.name),
            csv_field(&m.kind),
            m.cost_mean,
            m.updates_mean,
            csv_opt(m.mean_interval),
            csv_opt(m.min_interval),
            csv_opt(m.max_interval),
            m.max_deviation,
            m.ok,
            m.runs
        );
    }
    out
}

/// `runs.csv`: one row per run; state columns named after the states.
pub fn runs_csv(results: &[StrategyRuns], states: &[String]) -> String {
    let mut out = String::from("strategy,run");
    for s in states {
        out += &format!(",{}_0", s);
    }
    out += ",cost,updates,mean_interval,min_interval,max_interval,max_deviation";
    for s in states {
        out += &format!(",{}_final", s);
    }
    out += ",status,t_end\n";
    for s in results {
        for (i, r) in s.runs.iter().enumerate() {
            out += &format!("{},{}", csv_field(&s.name), i);
            for v in &r.x0 {
                out += &format!(",{v:e}");
            }
            out += &format!(
                ",{:e},{},{},{},{},{:e}",
                r.cost,
                r.updates,
                csv_opt(r.mean_interval),
                csv_opt(r.min_interval),
                csv_opt(r.max_interval),
                r.max_deviation
            );
            for v in &r.final_state {
                out += &format!(",{v:e}");
            }
            out += &format!(",{},{:e}\n", r.status.word(), r.t_end);
        }
    }
    out
}

/// One trajectory CSV: `t` and the sampled states at every sampling instant.
pub fn samples_csv(samples: &[(f64, Vec<f64>)], states: &[String]) -> String {
    let mut out = String::from("t");
    for s in states {
        out += &format!(",{s}");
    }
    out.push('\n');
    for (t, x) in samples {
        out += &format!("{t:e}");
        for v in x {
            out += &format!(",{v:e}");
        }
        out.push('\n');
    }
    out
}
