//! The checker of a proof, independent of certify's enclosures: the library's simulator
//! (over the scenario's network when it has one) from at least a thousand sampled `x_k` of the
//! region, at the parameter vertices (switching for time-varying parameters), bang-bang
//! disturbances at their bounds and the network's extremes, the claim measured on the dense
//! output of every step of every hold whose sample lies in the region; on a plant affine in
//! the state, also the closed form of the first hold.

use selftrig::scenario::{NamedStrategy, Problem};
use selftrig::sim::ode::Tolerances;
use selftrig::sim::{Monitor, RunResult, Simulator, Status};
use selftrig::strategy::{EventRule, Strategy};

use super::cases::{Cases, Combo, Eta, W};
use super::estimate::{control, field, norm};
use super::points::points;
use super::spec::ClaimSpec;
use super::watch::{Hit, Watch};

/// A violation is a ratio measured / allowed above `1 + TOLERANCE`.
pub const TOLERANCE: f64 = 1e-6;

/// The integrator's tolerances of the checked runs (and of the confirming re-run).
const RUN_TOL: Tolerances = Tolerances { rtol: 1e-12, atol: 1e-15 };
const CONFIRM_TOL: Tolerances = Tolerances { rtol: 1e-14, atol: 1e-17 };

/// The integrator steps of one checked run, and the runs that may hit the cap before a
/// check gives up (a plant chattering at a discontinuity, where the simulator cannot say).
const MAX_STEPS: u64 = 20_000;
const MAX_CAPPED_RUNS: usize = 16;

/// Combinations are visited with this stride (a prime), so that consecutive points get
/// different ones and every combination comes up.
const STRIDE: usize = 7919;

/// A proved claim to check.
pub struct Target<'a> {
    pub problem: &'a Problem,
    pub strategy: &'a NamedStrategy,
    pub claim: ClaimSpec,
    pub radius: f64,
    /// The dynamics are affine in the state (the closed form applies without a network).
    pub linear: bool,
}

/// How much to check.
#[derive(Debug, Clone)]
pub struct Budget {
    /// Sampled `x_k` (at least the structured points).
    pub points: usize,
    /// Combinations per point.
    pub picks: usize,
    /// The first `special` points (corners, faces) get up to `special_combos` combinations.
    pub special: usize,
    pub special_combos: usize,
    /// Closed-form comparisons on a linear plant.
    pub closed_form: usize,
    pub seed: u64,
    /// A state to try first with every combination (a previous witness).
    pub priority: Option<Vec<f64>>,
}

/// What was violated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum What {
    /// The claim, at an instant of a hold.
    Claim,
    /// The plant or the law is NaN or infinite where the run went.
    NonFinite,
    /// The integrator's step size underflowed where the field is undefined or unbounded
    /// nearby (a pole, the edge of a domain).
    StepSize,
    /// `|x|` passed the divergence bound or became non-finite.
    Diverged,
}

/// A confirmed violation and how to replay it.
#[derive(Debug, Clone)]
pub struct Violation {
    pub what: What,
    pub ratio: f64,
    pub x0: Vec<f64>,
    pub combo: String,
    pub job: u64,
    pub hit: Option<Hit>,
    /// The simulator's reason, for a failed run.
    pub reason: Option<String>,
    /// The ratio again at the tightest tolerances.
    pub confirmed: Option<f64>,
    /// The ratio by the closed form (linear plants).
    pub closed_form: Option<f64>,
}

/// What a check did.
#[derive(Debug, Clone, Default)]
pub struct Report {
    pub points: usize,
    pub runs: usize,
    pub holds: usize,
    pub closed_forms: usize,
    /// Disagreements of the simulator with the closed form (the checker's own soundness).
    pub mismatches: Vec<String>,
    pub violation: Option<Violation>,
    /// Runs that hit the step cap; the check stops after [`MAX_CAPPED_RUNS`].
    pub capped: usize,
    pub abandoned: bool,
    /// Runs the simulator could not finish at a jump of a field defined around the state
    /// (chattering at a discontinuity): no evidence either way, listed.
    pub inconclusive: Vec<String>,
}

/// One simulated run and what its watch saw.
struct Run {
    result: RunResult,
    worst: Option<Hit>,
    holds: usize,
    all_in_region: bool,
    in_force: bool,
    samples: Vec<(f64, Vec<f64>)>,
    /// Whether the field is finite and bounded around the final state.
    defined_at_end: bool,
}

/// Check `t` within budget `b`; stops at the first confirmed violation.
pub fn check(t: &Target, b: &Budget) -> Report {
    let cases = Cases::new(t.problem);
    let n = t.problem.model.states.len();
    // A relative claim says nothing at the origin itself: it is left out (and one point more
    // drawn).
    let relative = matches!(t.claim, ClaimSpec::Relative(_));
    let mut pts = points(n, t.radius, b.points + usize::from(relative), b.seed);
    if relative {
        pts.retain(|x| norm(x) > 0.0);
    }
    let mut special = b.special;
    if let Some(p) = b.priority.as_ref().filter(|p| p.len() == n && norm(p) <= t.radius) {
        pts.insert(0, p.clone());
        special += 1;
    }
    let mut rep = Report::default();
    let mut job = 0u64;
    for (i, x0) in pts.iter().enumerate() {
        let picks: Vec<usize> = if i < special {
            (0..b.special_combos.min(cases.len())).map(|j| j * STRIDE).collect()
        } else {
            (0..b.picks).map(|j| (i * b.picks + j) * STRIDE).collect()
        };
        for k in picks {
            job += 1;
            let c = cases.combo(k);
            if let Some(v) = one(t, &cases, x0, c, job, &mut rep) {
                rep.violation = Some(v);
                return rep;
            }
            if rep.capped > MAX_CAPPED_RUNS {
                rep.abandoned = true;
                return rep;
            }
        }
        rep.points += 1;
    }
    rep
}

/// One run from `x0` under combination `c`: its violation, if any (confirmed).
fn one(t: &Target, cases: &Cases, x0: &[f64], c: Combo, job: u64, rep: &mut Report) -> Option<Violation> {
    let run = simulate(t, cases, x0, c, job, RUN_TOL)?;
    rep.runs += 1;
    rep.holds += run.holds;
    if matches!(&run.result.status, Status::Failed { reason, .. } if reason.contains("integrator steps")) {
        rep.capped += 1;
    }
    let closed = closed_form(t, cases, x0, c, &run, rep);
    if jammed(&run) {
        rep.inconclusive.push(format!("x0 = {x0:?}, {}: {}", cases.describe(t.problem, c), run.result.status.word()));
    }
    let (what, ratio, hit, reason) = match (judge(t, &run), closed) {
        (Some(j), _) => j,
        (None, Some(r)) if r > 1.0 + TOLERANCE => (What::Claim, r, run.worst.clone(), Some("by the closed form".into())),
        (None, _) => return None,
    };
    let mut v = Violation { what, ratio, x0: x0.to_vec(), combo: cases.describe(t.problem, c), job, hit, reason, confirmed: None, closed_form: closed };
    if what == What::Claim {
        let again = simulate(t, cases, x0, c, job, CONFIRM_TOL).and_then(|r| judge(t, &r));
        v.confirmed = again.as_ref().map(|a| a.1);
        if !again.is_some_and(|a| a.0 == What::Claim && a.1 > 1.0 + TOLERANCE) && !closed.is_some_and(|r| r > 1.0 + TOLERANCE) {
            return None;
        }
    }
    Some(v)
}

/// Whether the run stopped at a step-size underflow where the field is defined around the
/// state, while a sample of the region was in force.
fn jammed(run: &Run) -> bool {
    matches!(&run.result.status, Status::Failed { reason, .. } if reason.contains("step size underflow")) && run.defined_at_end && run.in_force
}

/// The hold the strategy gives `x` (the simulator's own formula), when finite.
pub fn hold_of(p: &Problem, s: &NamedStrategy, x: &[f64]) -> Option<f64> {
    let h = match &s.strategy {
        Strategy::Periodic { period } => *period,
        Strategy::SelfTriggered(st) => {
            let mut scratch: Vec<f64> = std::iter::once(0.0).chain(p.nominal.iter().copied()).collect();
            let fn_norm = if st.needs_nominal_field() { norm(&field(p, x, &control(p, x), &vec![0.0; p.model.disturbances.len()], &p.nominal)) } else { 0.0 };
            st.interval(x, &mut scratch, fn_norm).ok()?
        }
        _ => return None,
    };
    (h.is_finite() && h > 0.0 && h < 1e4).then_some(h)
}

/// The run's horizon: a few holds (stretched by the losses, the timeout and the delays).
fn horizon(h: f64, net: Option<&selftrig::sim::network::NetworkModel>) -> f64 {
    match net {
        None => 2.5 * h,
        Some(n) => {
            let m = f64::from(n.max_consecutive().unwrap_or(0).min(4));
            (m + 2.5) * h.max(n.timeout.unwrap_or(0.0)) + 2.0 * n.delay_bound()
        }
    }
}

fn simulate(t: &Target, cases: &Cases, x0: &[f64], c: Combo, job: u64, tol: Tolerances) -> Option<Run> {
    let p = t.problem;
    let h = hold_of(p, t.strategy, x0)?;
    let net = c.net.map(|i| &cases.nets[i].net);
    let t_end = horizon(h, net);
    let (actual, path) = cases.eta(c, h, t_end);
    let dist = cases.w(p, c, h, t_end);
    let mut settings = p.settings.clone();
    settings.horizon = t_end;
    settings.tolerances = tol;
    settings.max_updates = 256;
    settings.max_steps = MAX_STEPS;
    let sim = Simulator { system: &p.model, disturbances: &dist, actual: &actual, nominal: &p.nominal, settings: &settings };
    let rule = match t.claim {
        ClaimSpec::Relative(c) => Some(EventRule::Relative { c }),
        ClaimSpec::Deviation(_) => None,
    };
    let monitor = Monitor { rule: rule.as_ref(), parameter_path: &path };
    let mut watch = Watch::new(t.claim, t.radius, x0.len(), net);
    let result = sim.run_on_network(&t.strategy.strategy, x0, &mut watch, &monitor, net.map(|n| (n, job)));
    let in_force = watch.in_force_in_region();
    let held = watch.samples.last().map_or_else(|| x0.to_vec(), |s| s.1.clone());
    let defined_at_end = defined_near(p, &result.final_state, &control(p, &held), &dist, &actual, result.t_end);
    Some(Run { result, worst: watch.worst, holds: watch.holds, all_in_region: watch.all_in_region, in_force, samples: watch.samples, defined_at_end })
}

/// Whether `f` is finite and below `1e10` at `x` and at `x +- d e_i` (`d` a relative
/// `1e-7`), with the input `u` and the disturbance of `dist` at `t`.
fn defined_near(p: &Problem, x: &[f64], u: &[f64], dist: &selftrig::model::Disturbances, eta: &[f64], t: f64) -> bool {
    let w: Vec<f64> = dist.channels.iter().map(|c| c.segments.iter().find(|s| s.from <= t && t < s.to).map_or(0.0, |s| s.value)).collect();
    let d = 1e-7 * (norm(x) + 1e-3);
    let mut probes = vec![x.to_vec()];
    for i in 0..x.len() {
        for sign in [1.0, -1.0] {
            let mut y = x.to_vec();
            y[i] += sign * d;
            probes.push(y);
        }
    }
    probes.iter().all(|y| field(p, y, u, &w, eta).iter().all(|v| v.is_finite() && v.abs() < 1e10))
}

/// The violation of a run: a failure while a sample of the region was in force, or the
/// claim's ratio above `1 + TOLERANCE`.
fn judge(t: &Target, run: &Run) -> Option<(What, f64, Option<Hit>, Option<String>)> {
    match &run.result.status {
        Status::Failed { reason, .. } if run.in_force => {
            let what = if reason.contains("step size underflow") && !run.defined_at_end {
                What::StepSize
            } else if reason.contains(" is NaN") || reason.contains(" is inf") || reason.contains(" is -inf") {
                What::NonFinite
            } else {
                return claim_part(t, run);
            };
            return Some((what, f64::INFINITY, run.worst.clone(), Some(reason.clone())));
        }
        Status::Diverged { reason: None, t: at } if run.in_force && diverging_breaks(t.claim) => {
            return Some((What::Diverged, f64::INFINITY, run.worst.clone(), Some(format!("diverged at t = {at:e} s"))));
        }
        _ => {}
    }
    claim_part(t, run)
}

fn claim_part(t: &Target, run: &Run) -> Option<(What, f64, Option<Hit>, Option<String>)> {
    let mut worst = run.worst.clone()?;
    // The simulator's own maximum (Bernstein bounds on the dense output), when every hold it
    // measured had its sample in the region.
    if run.all_in_region && run.holds > 0 {
        let r = &run.result;
        let (ratio, at) = match t.claim {
            ClaimSpec::Deviation(limit) => (r.max_deviation / limit, r.max_deviation_t),
            ClaimSpec::Relative(_) => r.rule_check.map_or((0.0, 0.0), |k| (k.ratio, k.t)),
        };
        if ratio > worst.ratio {
            worst.ratio = ratio;
            worst.t = at;
        }
    }
    let ratio = worst.ratio;
    (ratio > 1.0 + TOLERANCE).then_some((What::Claim, ratio, Some(worst), None))
}

/// Whether `|x| -> bound` from a sample of the region breaks the claim.
fn diverging_breaks(claim: ClaimSpec) -> bool {
    match claim {
        ClaimSpec::Deviation(limit) => limit < 1e5,
        ClaimSpec::Relative(c) => c < 1.0,
    }
}

/// On a linear plant without network and with constant parameters and disturbance: the first
/// hold by the closed form, compared with the simulated sample at its end; its ratio.
fn closed_form(t: &Target, cases: &Cases, x0: &[f64], c: Combo, run: &Run, rep: &mut Report) -> Option<f64> {
    if !t.linear || c.net.is_some() || run.samples.len() < 2 || rep.closed_forms >= 64 {
        return None;
    }
    let (Eta::Constant(eta), W::Constant(w)) = (&cases.etas[c.eta], &cases.ws[c.w]) else { return None };
    let h = run.samples[1].0 - run.samples[0].0;
    let exact = super::linear::hold(t.problem, t.claim, x0, eta, w, h, 400);
    rep.closed_forms += 1;
    let sim_e: Vec<f64> = run.samples[1].1.iter().zip(x0).map(|(a, b)| a - b).collect();
    let diff = norm(&sim_e.iter().zip(&exact.end).map(|(a, b)| a - b).collect::<Vec<_>>());
    let scale = match t.claim {
        ClaimSpec::Deviation(limit) => limit,
        ClaimSpec::Relative(c) => c * norm(x0),
    };
    let allowed = 1e-6 * norm(&exact.end).max(scale) + 1e-12 * norm(x0);
    // NaN counts as a disagreement.
    if diff.is_nan() || diff > allowed {
        rep.mismatches.push(format!("x_k = {x0:?}: the simulated e(h) = {sim_e:?} differs from the closed form {:?} by {diff:e} (h = {h:e} s)", exact.end));
    }
    Some(exact.ratio)
}
