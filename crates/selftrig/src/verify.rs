//! `verify`: the paper's robustness claim checked by simulation rather than assumed.
//!
//! For every strategy, every initial condition and a set of parameter values across the
//! range (its corners, seeded interior points, and, for parameters declared
//! `time_varying`, seeded piecewise-constant paths inside the range), the sampled loop is run
//! and checked *at every instant*, on the integrator's dense output between samples:
//! - `lebesgue-stc`: `|x_k - x(t)| <= delta`;
//! - `robust` with `L` and `delta` given: `L |x_k - x(t)| <= delta` (Lemma 1's perturbation
//!   `L g(t)` stays within `delta`);
//! - self-triggered implementations of an event rule (`model-prediction`, `isochronous`,
//!   `homogeneous` with a `rule`, `iss-gronwall`) and `event` itself: the rule holds,
//!   `|x_k - x| <= c |x|` (relative) or `|x_k - x| <= delta` (Lebesgue);
//! - every strategy: the run ends `ok` and, when the strategy gives `b`, `|x(T)| <= b`.
//!
//! A check holds when the measured ratio is at most `1 + RATIO_TOL` (the event-triggered loop
//! sits exactly on its rule at each event, to the precision of the event location).

use crate::batch::BatchError;
use crate::model::Model;
use crate::scenario::{NamedStrategy, Problem, StrategyKind};
use crate::seeded::SplitMix64;
use crate::sim::network::NetworkModel;
use crate::sim::{Monitor, Quiet, RunResult, Simulator};
use crate::strategy::{EventRule, SelfTrigger, Strategy};
use rayon::prelude::*;
use serde::Serialize;

/// Why a verification could not run.
#[derive(Debug, thiserror::Error)]
pub enum VerifyError {
    /// The worker pool could not be started.
    #[error(transparent)]
    Batch(#[from] BatchError),
    /// More seeded interior points than [`MAX_SAMPLES`].
    #[error("{samples} seeded interior parameter points, more than the limit of {limit}")]
    Samples {
        /// Points asked for.
        samples: usize,
        /// [`MAX_SAMPLES`].
        limit: usize,
    },
    /// More seeded parameter paths than [`MAX_PATHS`].
    #[error("{paths} seeded parameter paths, more than the limit of {limit}")]
    Paths {
        /// Paths asked for.
        paths: usize,
        /// [`MAX_PATHS`].
        limit: usize,
    },
    /// More runs per strategy than [`MAX_RUNS`].
    #[error(
        "{cases} parameter cases x {initial} initial conditions = {runs} runs per strategy, more than the limit of {limit}: \
         ask for fewer samples or paths, or fewer initial conditions"
    )]
    Runs {
        /// Parameter cases (corners, samples and paths).
        cases: u128,
        /// Initial conditions of the scenario.
        initial: usize,
        /// `cases * initial`.
        runs: u128,
        /// [`MAX_RUNS`].
        limit: u64,
    },
}

/// The most seeded interior parameter points of a verification.
pub const MAX_SAMPLES: usize = 100_000;

/// The most seeded parameter paths of a verification.
pub const MAX_PATHS: usize = 100_000;

/// The most runs per strategy of a verification (parameter cases times initial conditions):
/// each run's result is kept until the strategy is judged.
pub const MAX_RUNS: u64 = 1_000_000;

/// Checks `o` against [`MAX_SAMPLES`], [`MAX_PATHS`] and [`MAX_RUNS`] before anything is
/// allocated; [`verify`] calls it first.
pub fn check_options(problem: &Problem, o: &VerifyOptions) -> Result<(), VerifyError> {
    if o.samples > MAX_SAMPLES {
        return Err(VerifyError::Samples { samples: o.samples, limit: MAX_SAMPLES });
    }
    if o.paths > MAX_PATHS {
        return Err(VerifyError::Paths { paths: o.paths, limit: MAX_PATHS });
    }
    let model = &problem.model;
    let np = model.parameters.len() as u32;
    let corners = 1u128.checked_shl(np).unwrap_or(u128::MAX);
    let paths = if model.parameters.iter().any(|p| p.time_varying) { o.paths } else { 0 };
    let cases = if np == 0 { corners } else { corners + (o.samples + paths) as u128 };
    let initial = problem.initial_conditions.len();
    let runs = cases.saturating_mul(initial as u128).saturating_mul(networks(problem).len() as u128);
    if runs > u128::from(MAX_RUNS) {
        return Err(VerifyError::Runs { cases, initial, runs, limit: MAX_RUNS });
    }
    Ok(())
}

/// Slack on the ratio `measured / allowed` for a check to hold.
pub const RATIO_TOL: f64 = 1e-9;

/// Options of a verification.
#[derive(Debug, Clone)]
pub struct VerifyOptions {
    /// Seeded interior parameter points, besides the corners.
    pub samples: usize,
    /// Seeded piecewise-constant parameter paths (when a parameter is time-varying).
    pub paths: usize,
    /// Seed.
    pub seed: u64,
    /// Worker threads.
    pub threads: Option<usize>,
}

impl Default for VerifyOptions {
    fn default() -> Self {
        VerifyOptions { samples: 8, paths: 4, seed: 1, threads: None }
    }
}

/// Where a parameter case comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CaseKind {
    /// A corner of the parameter range.
    Corner,
    /// A seeded interior point.
    Interior,
    /// A seeded piecewise-constant path.
    Path,
}

/// One parameter case: constant values or a piecewise-constant path.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterCase {
    /// `(from, eta)` pieces; one piece at `t = 0` for constant parameters.
    pub path: Vec<(f64, Vec<f64>)>,
    /// Where the case comes from.
    pub label: CaseKind,
}

impl ParameterCase {
    /// A readable description, e.g. `eta = 8.2` or `eta: path of 7 pieces`.
    pub fn describe(&self, model: &Model) -> String {
        let names: Vec<&str> = model.parameters.iter().map(|p| p.name.as_str()).collect();
        if self.path.len() == 1 {
            names.iter().zip(&self.path[0].1).map(|(n, v)| format!("{n} = {v:.6}")).collect::<Vec<_>>().join(", ")
        } else {
            let pieces: Vec<String> =
                self.path.iter().map(|(t, eta)| format!("t >= {t:.3}: [{}]", eta.iter().map(|v| format!("{v:.4}")).collect::<Vec<_>>().join(", "))).collect();
            format!("time-varying ({}): {}", names.join(", "), pieces.join("; "))
        }
    }
}

/// What is checked for a strategy.
#[derive(Debug, Clone)]
pub enum Check {
    /// `|x_k - x| <= limit` at every instant (`lebesgue-stc`: `delta`; `robust`: `delta / L`).
    Deviation {
        /// The limit.
        limit: f64,
        /// How it reads.
        text: String,
    },
    /// The event rule holds at every instant.
    Rule(EventRule),
    /// Only the status and the ultimate bound.
    None,
}

/// The worst case of a strategy (fields in alphabetical order: the order of its JSON).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Worst {
    /// Measured minus allowed (state units).
    pub excess: f64,
    /// What failed, when something did.
    pub failure: Option<String>,
    /// Parameter case (description).
    pub parameters: String,
    /// Measured value over allowed value.
    pub ratio: f64,
    /// Time of the worst instant \[s\].
    pub t: f64,
    /// Initial condition.
    pub x0: Vec<f64>,
}

/// The outcome of verifying one strategy: its runs, how many held, the worst.
#[derive(Debug, Clone)]
pub struct StrategyOutcome {
    /// Strategy name.
    pub name: String,
    /// Kind.
    pub kind: StrategyKind,
    /// What was checked, in words.
    pub check: String,
    /// Runs.
    pub runs: usize,
    /// Runs that held every check.
    pub held: usize,
    /// The worst run (largest ratio; a failed run first).
    pub worst: Option<Worst>,
    /// Why a check was skipped, when it was.
    pub note: Option<String>,
}

impl StrategyOutcome {
    /// Whether every run held.
    pub fn ok(&self) -> bool {
        self.held == self.runs
    }

    /// Its entry in the JSON of `selftrig verify`.
    pub fn json(&self) -> StrategyOutcomeJson<'_> {
        StrategyOutcomeJson {
            check: &self.check,
            held: self.held,
            kind: self.kind,
            name: &self.name,
            note: self.note.as_deref(),
            ok: self.ok(),
            runs: self.runs,
            worst: self.worst.as_ref(),
        }
    }
}

/// One strategy in the JSON of `selftrig verify` (alphabetical).
#[derive(Debug, Serialize)]
pub struct StrategyOutcomeJson<'a> {
    check: &'a str,
    held: usize,
    kind: StrategyKind,
    name: &'a str,
    note: Option<&'a str>,
    ok: bool,
    runs: usize,
    worst: Option<&'a Worst>,
}

/// The JSON of `selftrig verify`.
#[derive(Debug, Serialize)]
pub struct VerifyJson<'a> {
    /// Whether every check of every strategy held.
    ok: bool,
    scenario: &'a str,
    strategies: Vec<StrategyOutcomeJson<'a>>,
}

/// The JSON of `selftrig verify` for the verdicts on `problem`.
pub fn json<'a>(problem: &'a Problem, verdicts: &'a [StrategyOutcome]) -> VerifyJson<'a> {
    VerifyJson { ok: verdicts.iter().all(StrategyOutcome::ok), scenario: &problem.name, strategies: verdicts.iter().map(StrategyOutcome::json).collect() }
}

/// The parameter cases: corners of the range, `samples` seeded interior points, and
/// `paths` seeded piecewise-constant paths when some parameter is time-varying (pieces of
/// seeded length in `[T/20, T/5]`, time-varying parameters drawn uniformly in their range at
/// each piece, the others constant).
pub fn parameter_cases(model: &Model, horizon: f64, o: &VerifyOptions) -> Vec<ParameterCase> {
    let np = model.parameters.len();
    let mut cases: Vec<ParameterCase> =
        crate::design::range_corners(model).into_iter().map(|eta| ParameterCase { path: vec![(0.0, eta)], label: CaseKind::Corner }).collect();
    cases.dedup();
    if np == 0 {
        return cases;
    }
    let mut rng = SplitMix64(o.seed);
    let draw = |rng: &mut SplitMix64, j: usize| {
        let r = model.parameters[j].range;
        r[0] + rng.uniform() * (r[1] - r[0])
    };
    for _ in 0..o.samples {
        let eta: Vec<f64> = (0..np).map(|j| draw(&mut rng, j)).collect();
        cases.push(ParameterCase { path: vec![(0.0, eta)], label: CaseKind::Interior });
    }
    if model.parameters.iter().any(|p| p.time_varying) {
        for _ in 0..o.paths {
            let base: Vec<f64> = (0..np).map(|j| draw(&mut rng, j)).collect();
            let mut path = Vec::new();
            let mut t = 0.0;
            while t < horizon {
                let eta: Vec<f64> = (0..np).map(|j| if model.parameters[j].time_varying { draw(&mut rng, j) } else { base[j] }).collect();
                path.push((t, eta));
                t += horizon * (0.05 + 0.15 * rng.uniform());
            }
            cases.push(ParameterCase { path, label: CaseKind::Path });
        }
    }
    cases
}

/// What `verify` checks for a strategy, and a note when a check cannot be made.
pub fn check_of(s: &NamedStrategy) -> (Check, Option<String>) {
    match &s.strategy {
        Strategy::SelfTriggered(SelfTrigger::Lebesgue(l)) => (Check::Deviation { limit: l.delta(), text: format!("|x_k - x| <= delta = {}", l.delta()) }, None),
        Strategy::SelfTriggered(SelfTrigger::Universal(_)) | Strategy::SelfTriggered(SelfTrigger::Functional { .. }) => {
            match (s.constants.l, s.constants.delta) {
                (Some(l), Some(d)) => (Check::Deviation { limit: d / l, text: format!("L |x_k - x| <= delta (L = {l}, delta = {d})") }, None),
                _ => (Check::None, Some("no `L` and `delta` keys: the deviation bound is not checked".into())),
            }
        }
        // Its rule holds only at the checks t_k + i h: between them nothing is claimed.
        Strategy::Petc { .. } => {
            (Check::None, Some("kind `petc` checks its rule only at t_k + i h, so the rule is not claimed (nor monitored) between checks".into()))
        }
        // Its static margin g may fall to -eta / theta between updates: no rule holds there.
        Strategy::Dynamic(_) => {
            (Check::None, Some("kind `dynamic` lets its margin g fall below 0 (to -eta/theta) between updates, so no rule is claimed (nor monitored)".into()))
        }
        _ => match &s.implements {
            Some(rule @ (EventRule::Relative { .. } | EventRule::Lebesgue { .. })) => (Check::Rule(rule.clone()), None),
            Some(EventRule::Custom { .. }) => (Check::None, Some("custom rules are not monitored".into())),
            Some(EventRule::Quadratic(_)) => (Check::None, Some("quadratic rules (`rule = \"quadratic\"`) are not monitored".into())),
            None => (Check::None, None),
        },
    }
}

/// Verify every strategy of `problem`. `progress` is called once per finished run.
pub fn verify(problem: &Problem, o: &VerifyOptions, progress: &(dyn Fn() + Sync)) -> Result<Vec<StrategyOutcome>, VerifyError> {
    check_options(problem, o)?;
    let cases = parameter_cases(&problem.model, problem.settings.horizon, o);
    let pool = crate::batch::thread_pool(o.threads)?;
    let networks = networks(problem);
    // One job per (network, parameter case, initial condition), initial conditions fastest.
    let per_net = cases.len() * problem.initial_conditions.len();
    let jobs: Vec<Job> = (0..networks.len() * per_net)
        .map(|j| Job { net: j / per_net, case: (j % per_net) / problem.initial_conditions.len(), x0: j % problem.initial_conditions.len() })
        .collect();
    let mut out = Vec::new();
    for s in &problem.strategies {
        let (check, note) = check_of(s);
        let results = pool.install(|| run_jobs(problem, s, &check, &cases, &networks, &jobs, progress));
        out.push(judge(problem, s, &check, note, &cases, &jobs, &results));
    }
    Ok(out)
}

/// One monitored run of `verify`: indices into its networks, parameter cases and initial
/// conditions.
#[derive(Clone, Copy)]
struct Job {
    net: usize,
    case: usize,
    x0: usize,
}

/// The networks `verify` runs over: none; or the scenario's `[network]` as written (seeded)
/// and, when it has random delays or capped random losses, the same network at its bounds
/// ([`NetworkModel::at_bounds`]: every delay at its bound, the most losses in a row).
pub fn networks(problem: &Problem) -> Vec<Option<NetworkModel>> {
    match &problem.network {
        None => vec![None],
        Some(n) => std::iter::once(Some(n.clone())).chain(n.at_bounds().map(Some)).collect(),
    }
}

/// The monitored runs of one strategy, one per job, in job order.
fn run_jobs(
    problem: &Problem,
    s: &NamedStrategy,
    check: &Check,
    cases: &[ParameterCase],
    networks: &[Option<NetworkModel>],
    jobs: &[Job],
    progress: &(dyn Fn() + Sync),
) -> Vec<RunResult> {
    let nominal = problem.model.nominal();
    let rule = match check {
        Check::Rule(r) => Some(r),
        _ => None,
    };
    jobs.par_iter()
        .enumerate()
        .map(|(number, job)| {
            let case = &cases[job.case];
            let sim = Simulator {
                system: &problem.model,
                disturbances: &problem.disturbances,
                actual: &case.path[0].1,
                nominal: &nominal,
                settings: &problem.settings,
            };
            let monitor = Monitor { rule, parameter_path: if case.path.len() > 1 { &case.path } else { &[] } };
            let network = networks[job.net].as_ref().map(|n| (n, number as u64));
            let r = sim.run_on_network(&s.strategy, &problem.initial_conditions[job.x0], &mut Quiet, &monitor, network);
            progress();
            r
        })
        .collect()
}

/// What failed in a run, if anything: its status, the ultimate bound, then the check.
fn failure(s: &NamedStrategy, r: &RunResult, ratio: f64) -> Option<String> {
    let fnorm = r.final_state.iter().map(|v| v * v).sum::<f64>().sqrt();
    if !r.status.is_ok() {
        Some(format!("the run ended `{}` at t = {:.6} s", r.status.word(), r.t_end))
    } else if let Some(b) = s.ultimate_bound.filter(|b| fnorm > *b) {
        Some(format!("|x(T)| = {fnorm:.6} is outside the ultimate bound b = {b}"))
    } else if ratio > 1.0 + RATIO_TOL {
        Some("the check is violated".to_string())
    } else {
        None
    }
}

/// The outcome of one strategy from its runs (in job order).
fn judge(
    problem: &Problem,
    s: &NamedStrategy,
    check: &Check,
    note: Option<String>,
    cases: &[ParameterCase],
    jobs: &[Job],
    results: &[RunResult],
) -> StrategyOutcome {
    let mut held = 0;
    let mut worst: Option<Worst> = None;
    for (job, r) in jobs.iter().zip(results) {
        let (ratio, excess, t) = match check {
            Check::Deviation { limit, .. } => (r.max_deviation / limit, r.max_deviation - limit, r.max_deviation_t),
            Check::Rule(_) => r.rule_check.map_or((0.0, 0.0, 0.0), |k| (k.ratio, k.excess, k.t)),
            Check::None => (0.0, 0.0, 0.0),
        };
        let failure = failure(s, r, ratio);
        if failure.is_none() {
            held += 1;
        }
        let worse = match &worst {
            None => true,
            Some(w) => (failure.is_some() && w.failure.is_none()) || (failure.is_some() == w.failure.is_some() && ratio > w.ratio),
        };
        if worse {
            let mut parameters = cases[job.case].describe(&problem.model);
            if job.net == 1 {
                parameters += "; the network at its bounds";
            }
            worst = Some(Worst { x0: r.x0.clone(), parameters, t, ratio, excess, failure });
        }
    }
    let mut text = match check {
        Check::Deviation { text, .. } => text.clone(),
        Check::Rule(rule) => format!("the rule {} at every instant", rule.describe().replace(" = ", " <= ")),
        Check::None => "the run ends ok".to_string(),
    };
    if let Some(b) = s.ultimate_bound {
        text += &format!("; |x(T)| <= b = {b}");
    }
    StrategyOutcome { name: s.name.clone(), kind: s.kind, check: text, runs: results.len(), held, worst, note }
}
