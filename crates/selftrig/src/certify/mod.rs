//! `selftrig certify`: proofs, by validated integration, that a sampler keeps its claim over
//! every hold interval it can give.
//!
//! For each strategy with a claim over an interval (see [`Claim::of`]: `robust` with `L` and
//! `delta`, `lebesgue-stc`, and strategies that stand for a Lebesgue or relative rule), over
//! **every** sampled state `|x_k| <= R`, **every** parameter in its range and **every**
//! disturbance signal with values in the declared box: the claim holds on `[0, h(x_k)]`.
//!
//! The region is covered by boxes (the `2^n` orthants of the cube `[-R, R]^n`, bisected along
//! their widest side). For a box `X`, an upper bound `T` of `h(x_k)` over `X` is computed by
//! the sampler's formula in interval arithmetic ([`claim`]), the deviation
//! `e(t) = x(t) - x_k` is enclosed on `[0, T]` ([`enclosure`]), and the box is **proved** when
//! the claim's ratio (measured / allowed) is at most 1 over the enclosure. Boxes that are not
//! are split; when the budget of boxes runs out the rest are undecided. A box is proved only
//! by an enclosure: nothing is sampled to prove.
//!
//! A claim is **refuted** only by a witness the simulator confirms: a state, parameter values
//! and a constant disturbance for which the simulated hold violates the claim (seeded points
//! of the region and of the undecided boxes are tried; [`witness`]).
//!
//! The origin: the boxes of the region have the origin as a corner. A deviation claim is
//! proved near it like anywhere else when the sampler's hold is bounded there (`nu3 > 0`, or a
//! disturbance bound in the formula); when it is not (`h(0) = inf`), the boxes at the origin
//! stay undecided and the report says so. A relative claim `|x_k - x| <= c |x|` vanishes on
//! both sides at the origin: a box containing it is proved in scaled coordinates
//! `x_k = s z` ([`origin`]) when the origin is an equilibrium without disturbance; otherwise
//! those boxes stay undecided and the proved fraction says how much of the region they are.

pub mod bnb;
pub mod claim;
pub mod enclosure;
pub mod field;
pub mod origin;
pub mod timing;
pub mod witness;

use std::time::Instant;

use selftrig_expr::Interval;
use serde::Serialize;

pub use claim::Claim;
pub use witness::Witness;

use crate::batch::BatchError;
use crate::scenario::{NamedStrategy, Problem};
use crate::strategy::Strategy;
use bnb::{Outcome, Search};
use enclosure::{Hold, Step};
use field::{norm, Field};

/// Settings of [`certify`].
#[derive(Debug, Clone, PartialEq)]
pub struct CertifyOptions {
    /// Radius `R` of the region `|x_k| <= R` (positive, finite).
    pub radius: f64,
    /// Only the strategy of this name (all with a claim when `None`).
    pub strategy: Option<String>,
    /// Budget of boxes per strategy (default 200,000).
    pub max_boxes: usize,
    /// Worker threads (`None`: all cores).
    pub threads: Option<usize>,
    /// Seed of the witness search (default 1).
    pub seed: u64,
    /// Order of the Taylor tightening of the enclosures (1: first order only; default 4).
    pub order: usize,
    /// The largest transmission delay `D` \[s\] (default 0): each sample's input is applied
    /// up to `D` after it, the previous sample's input staying until then (see
    /// [`claim::Network`]).
    pub delay: f64,
    /// At most this many consecutive lost packets (default 0): a sample's input may stay for
    /// that many further intervals.
    pub losses: u32,
}

impl CertifyOptions {
    /// Defaults on the ball of radius `radius`.
    pub fn new(radius: f64) -> Self {
        CertifyOptions { radius, strategy: None, max_boxes: 200_000, threads: None, seed: 1, order: 4, delay: 0.0, losses: 0 }
    }
}

/// What became of a claim.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    /// Proved on the whole region.
    Proved,
    /// Violated, with a witness the simulator confirms.
    Refuted,
    /// Neither, within the budget.
    Undecided,
}

/// An undecided box, for the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BoxReport {
    /// Lower corner.
    pub lower: Vec<f64>,
    /// Upper corner.
    pub upper: Vec<f64>,
    /// The best ratio bound found on it (`null` when none).
    pub ratio: Option<f64>,
}

/// The certificate of one strategy (fields in the order of its JSON).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StrategyCertificate {
    /// Strategy name.
    pub name: String,
    /// Its kind.
    pub kind: &'static str,
    /// The claim, as text.
    pub claim: String,
    /// The verdict.
    pub verdict: Verdict,
    /// A certified lower bound of the proved fraction of the region's volume:
    /// `1 - (volume of the undecided boxes) / (volume of the ball)`, at least 0.
    pub proved_fraction: f64,
    /// Total volume of the undecided boxes (an upper bound of the unproved part's volume).
    pub undecided_volume: f64,
    /// Boxes judged.
    pub boxes: usize,
    /// Wall time \[s\].
    pub seconds: f64,
    /// A certified upper bound of measured / allowed over the proved boxes (`null` when no box
    /// was proved).
    pub worst_ratio: Option<f64>,
    /// A confirmed violation, for a refuted claim.
    pub witness: Option<Witness>,
    /// How the boxes at the origin were handled.
    pub origin: String,
    /// The largest undecided boxes (at most [`MAX_REPORTED_BOXES`]).
    pub undecided: Vec<BoxReport>,
}

/// Undecided boxes listed in a report.
pub const MAX_REPORTED_BOXES: usize = 10;

/// A strategy certify leaves alone, and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Skipped {
    /// Strategy name.
    pub name: String,
    /// Why.
    pub reason: String,
}

/// The result of [`certify`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CertifyReport {
    /// Scenario name.
    pub scenario: String,
    /// `R`.
    pub radius: f64,
    /// The delay bound `D` and losses `M` proved against (absent when both are 0).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub network: Option<claim::Network>,
    /// One per strategy with a claim.
    pub strategies: Vec<StrategyCertificate>,
    /// The others.
    pub skipped: Vec<Skipped>,
}

impl CertifyReport {
    /// Whether every claim was proved (and there was at least one).
    pub fn all_proved(&self) -> bool {
        !self.strategies.is_empty() && self.strategies.iter().all(|s| s.verdict == Verdict::Proved)
    }
}

/// Why certify could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CertifyError {
    /// The radius is not positive and finite.
    #[error("the radius must be positive and finite, got {0}")]
    Radius(f64),
    /// The delay bound is negative or not finite.
    #[error("the delay must be a non-negative finite number of seconds, got {0}")]
    Delay(f64),
    /// More consecutive losses than [`claim::MAX_LOSSES`].
    #[error("at most {limit} consecutive losses are accepted, got {losses}")]
    Losses {
        /// The value given.
        losses: u32,
        /// [`claim::MAX_LOSSES`].
        limit: u32,
    },
    /// `--strategy` names no strategy of the scenario.
    #[error("no strategy named `{name}`; the scenario has: {known}")]
    UnknownStrategy {
        /// The name asked for.
        name: String,
        /// The names there are.
        known: String,
    },
    /// The worker pool could not start.
    #[error("{0}")]
    Pool(String),
}

/// Certify the claims of `problem`'s strategies on `|x_k| <= o.radius`.
pub fn certify(problem: &Problem, o: &CertifyOptions) -> Result<CertifyReport, CertifyError> {
    if !(o.radius.is_finite() && o.radius > 0.0) {
        return Err(CertifyError::Radius(o.radius));
    }
    let network = claim::Network::of(o)?;
    let chosen = chosen(problem, o)?;
    let field = Field::new(&problem.model);
    let pool = crate::batch::thread_pool(o.threads).map_err(|e: BatchError| CertifyError::Pool(e.to_string()))?;
    let mut report = CertifyReport { scenario: problem.name.clone(), radius: o.radius, network, strategies: Vec::new(), skipped: Vec::new() };
    for s in chosen {
        let claim = Claim::of(s).and_then(|(c, text)| {
            hold_upper_at_origin(s, &field).map(|_| (c, text))
        });
        match claim {
            Ok((claim, text)) => {
                let cert = pool.install(|| certify_one(problem, s, &field, claim, text, o));
                report.strategies.push(cert);
            }
            Err(reason) => report.skipped.push(Skipped { name: s.name.clone(), reason }),
        }
    }
    Ok(report)
}

/// The strategies `o` asks for.
fn chosen<'p>(problem: &'p Problem, o: &CertifyOptions) -> Result<Vec<&'p NamedStrategy>, CertifyError> {
    match &o.strategy {
        None => Ok(problem.strategies.iter().collect()),
        Some(name) => match problem.strategies.iter().find(|s| &s.name == name) {
            Some(s) => Ok(vec![s]),
            None => Err(CertifyError::UnknownStrategy {
                name: name.clone(),
                known: problem.strategies.iter().map(|s| format!("`{}`", s.name)).collect::<Vec<_>>().join(", "),
            }),
        },
    }
}

/// Whether the strategy's holds can be bounded at all (on the unit box at the origin).
fn hold_upper_at_origin(s: &NamedStrategy, field: &Field) -> Result<f64, String> {
    claim::hold_upper(&s.strategy, field, &vec![Interval::new(-1.0, 1.0); field.n])
}

/// The search and the witness search for one strategy.
fn certify_one(problem: &Problem, s: &NamedStrategy, field: &Field, claim: Claim, text: String, o: &CertifyOptions) -> StrategyCertificate {
    let start = Instant::now();
    let n = field.n;
    let w: Vec<Interval> = problem.disturbances.channels.iter().map(|c| Interval::new(-c.bound, c.bound)).collect();
    let p: Vec<Interval> = problem.model.parameters.iter().map(|q| Interval::new(q.range[0], q.range[1])).collect();
    // The longest hold over the whole region (for losses), by the sampler's formula.
    let h_sup = match o.losses {
        0 => 0.0,
        _ => claim::hold_upper(&s.strategy, field, &vec![Interval::new(-o.radius, o.radius); n]).unwrap_or(f64::INFINITY),
    };
    let judge = |b: &[Interval]| judge_box(s, field, claim, b, o, &w, &p, h_sup);
    let found = bnb::search(bnb::orthants(n, o.radius), 2.0 * o.radius, o.max_boxes, judge);
    let witness = if found.open.is_empty() { None } else { find_witness(problem, s, claim, &found, o) };
    let open_volume: f64 = found.open.iter().map(|b| bnb::volume(&b.bounds)).sum();
    let verdict = match (&witness, found.open.is_empty()) {
        (Some(_), _) => Verdict::Refuted,
        (None, true) => Verdict::Proved,
        (None, false) => Verdict::Undecided,
    };
    StrategyCertificate {
        name: s.name.clone(),
        kind: s.kind.name(),
        claim: text,
        verdict,
        proved_fraction: (1.0 - open_volume / bnb::ball_volume(n, o.radius)).clamp(0.0, 1.0),
        undecided_volume: open_volume,
        boxes: found.boxes,
        seconds: start.elapsed().as_secs_f64(),
        worst_ratio: (found.proved_volume > 0.0).then_some(found.worst_ratio),
        witness,
        origin: origin_note(s, field, claim),
        undecided: largest_open(&found),
    }
}

/// The outcome of one box. With a delay or losses (`h_sup` the longest hold over the region)
/// the hold is stretched to `h + M h_sup + D` and, under a delay, enclosed in two phases
/// (the hull of `kappa(X)` and the stale input on `[0, D]`, then `kappa(X)`).
#[allow(clippy::too_many_arguments)]
fn judge_box(s: &NamedStrategy, field: &Field, claim: Claim, b: &[Interval], o: &CertifyOptions, w: &[Interval], p: &[Interval], h_sup: f64) -> Outcome {
    if norm(b).lo > o.radius {
        return Outcome::Outside;
    }
    let t = match claim::hold_upper(&s.strategy, field, b) {
        Ok(t) if t.is_finite() => claim::stretched_hold(t, h_sup, o),
        _ => return Outcome::Open(f64::INFINITY),
    };
    // Under a delay, each packet must arrive before the next sample (see claim::Network).
    if !t.is_finite() || (o.delay > 0.0 && claim::hold_lower(&s.strategy, field, b) < o.delay) {
        return Outcome::Open(f64::INFINITY);
    }
    let at_origin = b.iter().all(|v| v.contains(0.0));
    if let (Claim::Relative { .. }, true) = (claim, at_origin) {
        if o.delay > 0.0 {
            // The scaled enclosure at the origin holds the input kappa(x_k) fixed.
            return Outcome::Open(f64::INFINITY);
        }
        let still = w.iter().all(|v| v.lo == 0.0 && v.hi == 0.0);
        return match origin::ratio_at_origin(field, claim, b, t, p).filter(|_| still) {
            Some(r) if r <= 1.0 => Outcome::Proved(r),
            Some(r) => Outcome::Open(r),
            None => Outcome::Open(f64::INFINITY),
        };
    }
    let hold = Hold::new(field, b.to_vec(), w, p, o.order);
    // Under a delay, the first D seconds in two phases: the hull of the stale and the new
    // input (first order: the input switches inside), then kappa(X) from e(D).
    let stale = (o.delay > 0.0).then(|| {
        let mut first = Hold::new(field, b.to_vec(), w, p, 1);
        first.u = claim::delayed_input(field, claim, b, &hold.u);
        first
    });
    // One step over the hold; when that is too wide to prove the claim, steps of a quarter
    // (the enclosure is then split in time: each step's range is taken from its own start).
    let mut best = f64::INFINITY;
    for pieces in TIME_SPLITS {
        let r = match &stale {
            Some(first) => two_phase_ratio(first, &hold, claim, b, (o.delay, t), t / pieces),
            None => worst_ratio(&hold, claim, b, t, t / pieces),
        };
        if r <= 1.0 {
            return Outcome::Proved(r);
        }
        best = best.min(r);
    }
    Outcome::Open(best)
}

/// The time splits `judge_box` tries, in order.
const TIME_SPLITS: [f64; 2] = [1.0, 4.0];

/// The largest ratio bound over the steps of an enclosure on `[0, t]` (NaN or `inf` when
/// there is none), stopping at the first step above 1.
fn worst_ratio(hold: &Hold<'_>, claim: Claim, b: &[Interval], t: f64, max_step: f64) -> f64 {
    let mut worst: f64 = 0.0;
    let steps = hold.steps(t, max_step, |step| {
        let r = claim.ratio(b, &step.range);
        worst = if r.is_nan() { f64::NAN } else { worst.max(r) };
        worst <= 1.0
    });
    if steps.is_some() { worst } else { f64::INFINITY }
}

/// [`worst_ratio`] over a hold in two phases: `first` on `[0, d]`, then `then` from the
/// enclosure of `e(d)` to `t` (`times = (d, t)`).
fn two_phase_ratio(first: &Hold<'_>, then: &Hold<'_>, claim: Claim, b: &[Interval], times: (f64, f64), max_step: f64) -> f64 {
    let (d, t) = times;
    let worst = std::cell::Cell::new(0.0f64);
    let judge = |step: &Step| {
        let r = claim.ratio(b, &step.range);
        worst.set(if r.is_nan() { f64::NAN } else { worst.get().max(r) });
        worst.get() <= 1.0
    };
    let Some(phase1) = first.steps(d, max_step, judge) else { return f64::INFINITY };
    match phase1.last() {
        // Every step of the first phase is within the claim, up to d.
        Some(last) if worst.get() <= 1.0 && last.t1 >= d => match then.steps_from(last.end.clone(), d, t, max_step, judge) {
            Some(_) => worst.get(),
            None => f64::INFINITY,
        },
        _ if worst.get().is_nan() => f64::NAN,
        _ => worst.get().max(1.0 + f64::EPSILON),
    }
}

/// Witness candidates: seeded points of the region and of the undecided boxes with the
/// largest bounds, every parameter corner and disturbance corner.
fn find_witness(problem: &Problem, s: &NamedStrategy, claim: Claim, found: &Search, o: &CertifyOptions) -> Option<Witness> {
    let mut rng = crate::sampling::SplitMix64(o.seed);
    let n = problem.model.states.len();
    let mut states: Vec<Vec<f64>> = crate::sampling::ball_points(n, 32, o.radius, o.seed);
    let mut open: Vec<&bnb::OpenBox> = found.open.iter().collect();
    open.sort_by(|a, b| b.ratio.total_cmp(&a.ratio));
    for b in open.iter().take(16) {
        let lower: Vec<f64> = b.bounds.iter().map(|v| v.lo).collect();
        let upper: Vec<f64> = b.bounds.iter().map(|v| v.hi).collect();
        states.extend(witness::box_points(&lower, &upper, 4, &mut rng).into_iter().filter(|x| l2(x) <= o.radius));
    }
    let c = witness::Candidates {
        states,
        parameters: witness::parameter_points(problem),
        disturbances: witness::disturbance_points(problem),
    };
    witness::search(problem, s, claim, &c)
}

fn l2(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// The largest undecided boxes, by volume.
fn largest_open(found: &Search) -> Vec<BoxReport> {
    let mut open: Vec<&bnb::OpenBox> = found.open.iter().collect();
    open.sort_by(|a, b| bnb::volume(&b.bounds).total_cmp(&bnb::volume(&a.bounds)));
    open.iter()
        .take(MAX_REPORTED_BOXES)
        .map(|b| BoxReport {
            lower: b.bounds.iter().map(|v| v.lo).collect(),
            upper: b.bounds.iter().map(|v| v.hi).collect(),
            ratio: b.ratio.is_finite().then_some(b.ratio),
        })
        .collect()
}

/// How the boxes at the origin are handled, for the report.
fn origin_note(s: &NamedStrategy, field: &Field, claim: Claim) -> String {
    let tiny = vec![Interval::new(-1e-9, 1e-9); field.n];
    let bounded = claim::hold_upper(&s.strategy, field, &tiny).is_ok_and(f64::is_finite);
    match (claim, bounded) {
        (Claim::Relative { .. }, _) => "the relative claim vanishes at x_k = 0: boxes containing the origin are enclosed in \
             scaled coordinates x_k = s z, e = s e~ (mean-value form of the field along the segment from the origin; \
             needs f(0, kappa(0), 0, eta) = 0 and no disturbance)"
            .into(),
        (Claim::Deviation { .. }, true) => "the hold is bounded at x_k = 0: boxes at the origin are enclosed like any other".into(),
        (Claim::Deviation { .. }, false) => {
            "the hold is unbounded at x_k = 0 (h(0) = inf): boxes containing the origin are not proved".into()
        }
    }
}

/// The hold the strategy gives `x` (its own floating-point formula), `None` when it gives
/// none.
pub(crate) fn hold_of(problem: &Problem, s: &NamedStrategy, x: &[f64]) -> Option<f64> {
    match &s.strategy {
        Strategy::Periodic { period } => Some(*period),
        Strategy::SelfTriggered(t) => {
            let mut scratch = vec![0.0; 1 + problem.nominal.len()];
            scratch[1..].copy_from_slice(&problem.nominal);
            let fn_norm = if t.needs_nominal_field() { nominal_field_norm(problem, x) } else { 0.0 };
            t.interval(x, &mut scratch, fn_norm).ok().filter(|h| h.is_finite() && *h > 0.0)
        }
        _ => None,
    }
}

/// `|f(x, kappa(x), 0, eta_nominal)|`, as the simulator computes it for `iss-gronwall`.
fn nominal_field_norm(problem: &Problem, x: &[f64]) -> f64 {
    use crate::model::System;
    let m = &problem.model;
    let mut zc = x.to_vec();
    zc.extend_from_slice(&problem.nominal);
    let mut u = vec![0.0; m.inputs.len()];
    m.control(&zc, &mut u);
    let mut z = x.to_vec();
    z.extend_from_slice(&u);
    z.resize(z.len() + m.disturbances.len(), 0.0);
    z.extend_from_slice(&problem.nominal);
    let mut dx = vec![0.0; x.len()];
    m.field(&z, &mut dx);
    l2(&dx)
}
