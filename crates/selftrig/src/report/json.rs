//! The JSON document of `selftrig run --format json`, derived from the `serde` structs below:
//! they are its schema.
//!
//! Fields are declared in alphabetical order, the order of the keys in the document (it is
//! printed through a [`serde_json::Value`], whose maps sort their keys), so that serialising
//! the structs directly gives the same text. Numbers that are not finite are written `null`
//! (what `serde_json` does with them); an absent interval (a run without sampling) is `null`
//! as well.

use serde::Serialize;
use serde_json::Value;
use std::collections::BTreeMap;

use super::summarize;
use crate::batch::StrategyRuns;
use crate::sim::{RunResult, Status};

/// The whole document: the scenario's name and one entry per strategy, in input order.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunDocument {
    /// The scenario's name.
    pub scenario: String,
    /// One entry per strategy.
    pub strategies: Vec<StrategyEntry>,
}

/// One strategy (in one parameter case of a `[sweep]`): its summary over the runs and the runs
/// themselves.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StrategyEntry {
    /// Mean cost over the `ok` runs (`null` when none ended `ok`).
    pub cost_mean: Option<f64>,
    /// For a `region-table` strategy, the updates over all runs whose interval came from the
    /// fallback formula (absent for other kinds).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fallback_updates: Option<u64>,
    /// The strategy's kind.
    pub kind: String,
    /// On a network: the largest delay of an arrived packet over all runs, in seconds
    /// (absent without `[network]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_delay: Option<f64>,
    /// Largest deviation `|x_k - x(t)|` over all runs.
    pub max_deviation: f64,
    /// Largest interval over all runs, in seconds.
    pub max_interval: Option<f64>,
    /// Mean of the `ok` runs' mean intervals, in seconds (`null` for continuous control and
    /// when no run ended `ok`).
    pub mean_interval: Option<f64>,
    /// Smallest interval over all runs, in seconds.
    pub min_interval: Option<f64>,
    /// The strategy's name.
    pub name: String,
    /// Runs that ended `ok`: the runs the means are over.
    pub ok: usize,
    /// On a network: packets lost, over all runs (absent without `[network]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub packets_lost: Option<u64>,
    /// On a network: packets sent, over all runs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub packets_sent: Option<u64>,
    /// On a network: stale packets (discarded), over all runs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub packets_stale: Option<u64>,
    /// The swept parameters' values in this entry's case (absent without `[sweep]`).
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub parameters: BTreeMap<String, f64>,
    /// One entry per initial condition, in order.
    pub runs: Vec<RunEntry>,
    /// Mean number of updates over the `ok` runs (`null` when none ended `ok`).
    pub updates_mean: Option<f64>,
}

/// One run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunEntry {
    /// The cost `J`.
    pub cost: f64,
    /// For a `dynamic` strategy, the internal variable `eta` at the end of the run (absent
    /// for other kinds).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub eta: Option<f64>,
    /// For a `region-table` strategy, the updates whose interval came from the fallback
    /// formula (absent for other kinds).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fallback_updates: Option<u64>,
    /// The state at the end of the run.
    pub final_state: Vec<f64>,
    /// On a network: the largest delay of an arrived packet, in seconds (absent without
    /// `[network]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_delay: Option<f64>,
    /// Largest deviation `|x_k - x(t)|` (on a network, from the sample last applied).
    pub max_deviation: f64,
    /// Largest interval, in seconds.
    pub max_interval: Option<f64>,
    /// Mean interval, in seconds: `t_end / updates`, the time the run ran over its updates.
    pub mean_interval: Option<f64>,
    /// Smallest interval, in seconds.
    pub min_interval: Option<f64>,
    /// On a network: packets lost (absent without `[network]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub packets_lost: Option<u64>,
    /// On a network: packets sent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub packets_sent: Option<u64>,
    /// On a network: stale packets (discarded).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub packets_stale: Option<u64>,
    /// `ok`, `diverged`, `zeno` or `failed`.
    pub status: String,
    /// When and why a run did not end `ok` (`null` if it did).
    pub status_detail: Option<StatusDetail>,
    /// Time the run ended, in seconds.
    pub t_end: f64,
    /// Number of control updates.
    pub updates: u64,
    /// The initial condition.
    pub x0: Vec<f64>,
}

/// When (and, for `zeno` and `failed`, why) a run stopped early.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StatusDetail {
    /// What limit was hit or what failed (absent for `diverged` past the bound).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Time, in seconds.
    pub t: f64,
}

impl StatusDetail {
    /// The detail of a status (`None` for `ok`).
    pub fn of(s: &Status) -> Option<StatusDetail> {
        match s {
            Status::Ok => None,
            Status::Diverged { t, reason } => Some(StatusDetail { reason: reason.clone(), t: *t }),
            Status::Zeno { t, reason } | Status::Failed { t, reason } => Some(StatusDetail { reason: Some(reason.to_string()), t: *t }),
        }
    }
}

impl RunEntry {
    /// The entry of one run; `region` when it is a `region-table` strategy's (its fallback
    /// count is then given), `networked` when the scenario has a network (its packets are);
    /// a `dynamic` strategy's run has its final `eta`.
    pub fn of(r: &RunResult, region: bool, networked: bool) -> RunEntry {
        RunEntry {
            cost: r.cost,
            eta: r.eta,
            fallback_updates: region.then_some(r.fallback_updates),
            final_state: r.final_state.clone(),
            max_delay: networked.then_some(r.max_delay),
            max_deviation: r.max_deviation,
            max_interval: r.max_interval,
            mean_interval: r.mean_interval,
            min_interval: r.min_interval,
            packets_lost: networked.then_some(r.packets_lost),
            packets_sent: networked.then_some(r.packets_sent),
            packets_stale: networked.then_some(r.packets_stale),
            status: r.status.word().to_string(),
            status_detail: StatusDetail::of(&r.status),
            t_end: r.t_end,
            updates: r.updates,
            x0: r.x0.clone(),
        }
    }
}

impl StrategyEntry {
    /// The entry of one strategy: its [`summarize`] and its runs.
    pub fn of(s: &StrategyRuns) -> StrategyEntry {
        let sum = summarize(s);
        let region = sum.fallback_updates.is_some();
        StrategyEntry {
            cost_mean: sum.cost_mean,
            fallback_updates: sum.fallback_updates,
            kind: sum.kind,
            max_delay: sum.packets.map(|p| p.max_delay),
            max_deviation: sum.max_deviation,
            max_interval: sum.max_interval,
            mean_interval: sum.mean_interval,
            min_interval: sum.min_interval,
            name: sum.name,
            ok: sum.ok,
            packets_lost: sum.packets.map(|p| p.lost),
            packets_sent: sum.packets.map(|p| p.sent),
            packets_stale: sum.packets.map(|p| p.stale),
            parameters: sum.parameters.into_iter().collect(),
            runs: s.runs.iter().map(|r| RunEntry::of(r, region, s.networked)).collect(),
            updates_mean: sum.updates_mean,
        }
    }
}

impl RunDocument {
    /// The document of a batch of runs of scenario `scenario`.
    pub fn new(scenario: &str, results: &[StrategyRuns]) -> RunDocument {
        RunDocument { scenario: scenario.to_string(), strategies: results.iter().map(StrategyEntry::of).collect() }
    }
}

/// The JSON document of `selftrig run --format json` ([`RunDocument`] as a value).
pub fn json_document(scenario: &str, results: &[StrategyRuns]) -> Value {
    // Serialising these structs into a `Value` cannot fail: every map key is a field name.
    serde_json::to_value(RunDocument::new(scenario, results)).expect("a RunDocument serialises")
}
