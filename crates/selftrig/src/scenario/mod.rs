//! Scenario files (TOML): plain serde structs (`raw`), converted once (`convert`) into a
//! validated [`Problem`].
//!
//! Every error is a [`ScenarioError`] that names the file, the key (a dotted path such as
//! `strategy[2].nu[1]`) and, where it can, the line and column; for expressions the column
//! points into the expression itself.

mod convert;
mod error;
mod files;
mod kinds;
mod network;
mod raw;
mod sweep;
mod warning;

pub use error::ScenarioError;
pub use kinds::{StrategyKind, UnknownKind};
pub use warning::{Warning, LOOSE_TOLERANCE};

use crate::model::{Disturbances, Model};
use crate::sim::Settings;
use crate::strategy::{EventRule, Strategy};
use error::Ctx;

/// Initial conditions a file may ask for (`points`, `sphere` and `ball` together) unless
/// `initial_conditions.max_count` says otherwise.
pub const DEFAULT_MAX_INITIAL_CONDITIONS: u64 = 1_000_000;

/// The largest `initial_conditions.max_count`.
pub const MAX_INITIAL_CONDITIONS: u64 = 10_000_000;

/// The most numbers the initial conditions may hold (their count times the number of
/// states): 800 MB.
pub const MAX_INITIAL_NUMBERS: u64 = 100_000_000;

/// The most parameters of a model: `design` and `verify` simulate every corner of the
/// parameter range, `2^n` of them.
pub const MAX_PARAMETERS: usize = 16;

/// The most `[[strategy]]` tables of a file.
pub const MAX_STRATEGIES: usize = 1000;

/// The most parameter cases of a `[sweep]` (the product of its axes' counts, or its
/// `samples`); the cases times the initial conditions must also stay within the
/// initial-condition limit in force.
pub const MAX_SWEEP_CASES: usize = 1_000_000;

/// The design constants a strategy's table gives (each `None` when absent): the constants of
/// Lemma 1 and of the tuning rule.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StrategyConstants {
    /// `L`, the Lipschitz-type constant of Lemma 1.
    pub l: Option<f64>,
    /// `M1`, the overshoot constant of Lemma 1.
    pub m1: Option<f64>,
    /// `M2`, the disturbance gain of Lemma 1.
    pub m2: Option<f64>,
    /// `delta`, the bound on the perturbation of Lemma 1.
    pub delta: Option<f64>,
}

/// A named strategy of a scenario.
#[derive(Debug, Clone)]
pub struct NamedStrategy {
    /// Its `name`.
    pub name: String,
    /// Its `kind`.
    pub kind: StrategyKind,
    /// The strategy.
    pub strategy: Strategy,
    /// The design constants the file gives (`L`, `M1`, `M2`, `delta` of `robust`, optional;
    /// all four of `lebesgue-stc`), kept for design and verification tools.
    pub constants: StrategyConstants,
    /// The event rule a self-triggered implementation stands for, checked by `verify`:
    /// the rule of `model-prediction` and `isochronous`, the relative rule with the `c` of
    /// `iss-gronwall`, the optional `rule` of `homogeneous`, the rule of `event` itself, the
    /// rule a `region-table`'s table was certified for ([`crate::strategy::region::parse_rule`]).
    pub implements: Option<EventRule>,
    /// An ultimate bound `b` the trajectory should end inside (optional key `b`).
    pub ultimate_bound: Option<f64>,
}

/// The parameter cases of a scenario's `[sweep]`: the plant is simulated with each case's
/// actual values (the controller keeps the nominal ones). Without `[sweep]` there is one case,
/// the file's `actual` values, and no swept parameter.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Sweep {
    /// The swept parameters, as indices into the model's parameters, in the model's order.
    pub parameters: Vec<usize>,
    /// One entry per case, in order: the values of [`Sweep::parameters`], in that order.
    /// Empty without `[sweep]`.
    pub cases: Vec<Vec<f64>>,
}

/// A validated scenario, ready to simulate.
#[derive(Debug, Clone)]
pub struct Problem {
    /// `name`.
    pub name: String,
    /// Plant and controller.
    pub model: Model,
    /// Disturbance profiles, one per declared disturbance.
    pub disturbances: Disturbances,
    /// Simulation settings.
    pub settings: Settings,
    /// Initial conditions.
    pub initial_conditions: Vec<Vec<f64>>,
    /// Strategies, in file order.
    pub strategies: Vec<NamedStrategy>,
    /// Nominal parameter values, in parameter order.
    pub nominal: Vec<f64>,
    /// Actual parameter values, in parameter order.
    pub actual: Vec<f64>,
    /// What the file may get wrong without being refused (printed before running).
    pub warnings: Vec<Warning>,
    /// The parameter cases of `[sweep]` (none: one case, [`Problem::actual`]).
    pub sweep: Sweep,
    /// The text of the file, as read: what a shard's `runs.jsonl` carries, so that `merge`
    /// needs no other input ([`Problem::fingerprint`]).
    pub source: String,
    /// The files the scenario reads (a region table's `table`), by the name it gives them:
    /// carried with the text, in the fingerprint, never read from a path again by `merge`
    /// or `--resume`.
    pub files: std::collections::BTreeMap<String, String>,
    /// The network the loop is closed over (`[network]`; `None`: none, the input switches
    /// at the sampling instants). It applies to every sampled strategy.
    pub network: Option<crate::sim::network::NetworkModel>,
}

impl Problem {
    /// The simulator of this problem: its model, disturbances and settings, the plant with
    /// the actual parameters and the controller with the nominal ones.
    pub fn simulator(&self) -> crate::sim::Simulator<'_, Model> {
        self.simulator_with(&self.actual)
    }

    /// The simulator of this problem with the plant's parameters `actual` (a case of the
    /// sweep, [`Problem::actual_of`]).
    pub fn simulator_with<'a>(&'a self, actual: &'a [f64]) -> crate::sim::Simulator<'a, Model> {
        crate::sim::Simulator { system: &self.model, disturbances: &self.disturbances, actual, nominal: &self.nominal, settings: &self.settings }
    }

    /// Parameter cases: those of `[sweep]`, or 1 without it.
    pub fn cases(&self) -> usize {
        self.sweep.cases.len().max(1)
    }

    /// Runs of a full batch: strategies x cases x initial conditions.
    pub fn jobs(&self) -> usize {
        self.strategies.len() * self.cases() * self.initial_conditions.len()
    }

    /// The plant's parameter values in case `case` ([`Problem::actual`] with the swept ones
    /// replaced; [`Problem::actual`] itself without `[sweep]`).
    pub fn actual_of(&self, case: usize) -> Vec<f64> {
        let mut a = self.actual.clone();
        if let Some(values) = self.sweep.cases.get(case) {
            for (&j, &v) in self.sweep.parameters.iter().zip(values) {
                a[j] = v;
            }
        }
        a
    }

    /// The swept parameters' names and values in case `case` (empty without `[sweep]`).
    pub fn case_values(&self, case: usize) -> Vec<(String, f64)> {
        let Some(values) = self.sweep.cases.get(case) else { return Vec::new() };
        self.sweep.parameters.iter().zip(values).map(|(&j, &v)| (self.model.parameters[j].name.clone(), v)).collect()
    }
}

/// Parse and validate a scenario from its text; `file` names it in errors, and files the
/// scenario names by relative paths (a region table's `table`) are read relative to the
/// directory part of `file` (the current directory when it has none).
pub fn from_str(src: &str, file: &str) -> Result<Problem, ScenarioError> {
    let dir = std::path::Path::new(file).parent().unwrap_or(std::path::Path::new(""));
    parse(src, file, files::Source::Disk(dir))
}

/// [`from_str`] with the files the scenario names taken from `files` (by the names it gives
/// them, as in [`Problem::files`]), never from the disk: the batch a shard carries.
pub fn from_str_with_files(src: &str, file: &str, files: &std::collections::BTreeMap<String, String>) -> Result<Problem, ScenarioError> {
    parse(src, file, files::Source::Given(files))
}

/// [`from_str`] with the named files read from `source`.
fn parse(src: &str, file: &str, source: files::Source) -> Result<Problem, ScenarioError> {
    let ctx = Ctx { file, src };
    let raw: raw::RawScenario = toml::from_str(src).map_err(|e| ctx.toml_err(&e))?;
    convert::convert(&ctx, raw, files::Files::new(source))
}

/// Read, parse and validate a scenario file (relative file names it gives are read relative
/// to its directory).
pub fn load(path: &std::path::Path) -> Result<Problem, ScenarioError> {
    let file = path.display().to_string();
    let src = std::fs::read_to_string(path).map_err(|e| ScenarioError::unreadable(&file, &e))?;
    parse(&src, &file, files::Source::Disk(path.parent().unwrap_or(std::path::Path::new(""))))
}

/// The fingerprint of a scenario's text and of this program's version: the SHA-256 (hex) of
/// the version and of the text's canonical TOML (parsed and written again: comments, blank
/// lines, quoting and the order of keys do not change it; a value does). Shards and
/// `runs.jsonl` carry it, so that runs of another scenario or of another version of the
/// program are never mixed. Text that is not TOML is hashed as it is.
pub fn fingerprint(src: &str) -> String {
    fingerprint_with(src, &std::collections::BTreeMap::new())
}

/// [`fingerprint`] of a scenario's text and of the files it reads ([`Problem::files`]):
/// after the text, each file's name and bytes, length-prefixed (none: [`fingerprint`]'s).
pub fn fingerprint_with(src: &str, files: &std::collections::BTreeMap<String, String>) -> String {
    use sha2::{Digest, Sha256};
    let canonical = match toml::from_str::<toml::Table>(src) {
        Ok(t) => toml::to_string(&t).unwrap_or_else(|_| src.to_string()),
        Err(_) => src.to_string(),
    };
    let mut h = Sha256::new();
    h.update(concat!("selftrig ", env!("CARGO_PKG_VERSION"), "\n").as_bytes());
    h.update(canonical.as_bytes());
    for (name, text) in files {
        for part in [name.as_bytes(), text.as_bytes()] {
            h.update((part.len() as u64).to_le_bytes());
            h.update(part);
        }
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

impl Problem {
    /// The fingerprint of the batch: its text and the files it reads ([`fingerprint_with`]).
    pub fn fingerprint(&self) -> String {
        fingerprint_with(&self.source, &self.files)
    }
}

#[cfg(test)]
mod fingerprint_tests {
    use super::fingerprint;

    #[test]
    fn comments_and_layout_do_not_change_it_values_do() {
        let a = "name = \"a\"\n[simulation]\nhorizon = 1.0\nrtol = 1e-6\n";
        let b = "# a comment\nname = 'a'\n\n[simulation]\nrtol = 0.000001 # same value\nhorizon = 1.0\n";
        let c = "name = \"a\"\n[simulation]\nhorizon = 1.5\nrtol = 1e-6\n";
        assert_eq!(fingerprint(a), fingerprint(b));
        assert_ne!(fingerprint(a), fingerprint(c));
        assert_eq!(fingerprint(a).len(), 64);
        assert_ne!(fingerprint("not = [toml"), fingerprint("not = [toml "));
        let files = |t: &str| [("tab.json".to_string(), t.to_string())].into_iter().collect();
        assert_ne!(super::fingerprint_with(a, &files("{}")), fingerprint(a));
        assert_ne!(super::fingerprint_with(a, &files("{}")), super::fingerprint_with(a, &files("{ }")));
    }
}
