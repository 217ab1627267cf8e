//! `selftrig certify`: proofs, by validated integration, that a sampler keeps its claim over
//! every hold interval it can give.
//!
//! For each strategy with a claim over an interval (see [`Claim::of`]: `robust` with `L` and
//! `delta`, `lebesgue-stc`, and strategies that stand for a Lebesgue or relative rule), over
//! **every** sampled state of the region ([`StateRegion`]: the ball `|x_k| <= R` or a box
//! `lower <= x_k <= upper`), **every** parameter in its range and **every** disturbance signal with values in the declared box: the claim holds on `[0, h(x_k)]`.
//!
//! The region is covered by boxes (for the ball the `2^n` orthants of the cube `[-R, R]^n`,
//! for a box the box split at the origin; [`region`]), bisected along their widest side. For a box `X`, an upper bound `T` of `h(x_k)` over `X` is computed by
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
//! The origin: the boxes of the region have the origin as a corner (when it holds it). A deviation claim is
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
mod judge;
pub mod network;
pub mod origin;
pub mod reach;
pub mod region;
mod render;
pub mod rounded;
pub mod timing;
mod tmhold;
pub mod witness;

use std::time::Instant;

use selftrig_expr::Interval;
use serde::Serialize;

pub use claim::Claim;
pub use region::{RegionError, StateRegion};
pub use witness::Witness;

use crate::batch::BatchError;
use crate::scenario::{NamedStrategy, Problem};
use crate::strategy::Strategy;
use bnb::Search;
use field::Field;

/// Settings of [`certify`].
#[derive(Debug, Clone, PartialEq)]
pub struct CertifyOptions {
    /// The region of `x_k`: the ball `|x_k| <= R` or a box (checked by [`StateRegion::check`]).
    pub region: StateRegion,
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
    /// The largest transmission delay `D` \[s\] (`None`: the bound of the scenario's
    /// `[network]`, 0 without one): each sample's input is applied up to `D` after it, the
    /// previous sample's input staying until then (see [`network`]).
    pub delay: Option<f64>,
    /// At most this many consecutive lost packets (`None`: the scenario's
    /// `dropout.max_consecutive`, 0 without losses): a sample's input may stay for that many
    /// further intervals.
    pub losses: Option<u32>,
}

impl CertifyOptions {
    /// Defaults on the ball of radius `radius`.
    pub fn new(radius: f64) -> Self {
        CertifyOptions { region: StateRegion::ball(radius), strategy: None, max_boxes: 200_000, threads: None, seed: 1, order: 4, delay: None, losses: None }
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
    /// Why it could not be proved, when known.
    pub reason: Option<String>,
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
    /// What the proof models: the loop without a network, or the network's delays, losses,
    /// quantizer and sampler site.
    pub model: String,
    /// The verdict.
    pub verdict: Verdict,
    /// A certified lower bound of the proved fraction of the region's volume:
    /// `1 - (volume of the undecided boxes) / (volume of the region)`, at least 0.
    pub proved_fraction: f64,
    /// Total volume of the undecided boxes (an upper bound of the unproved part's volume).
    pub undecided_volume: f64,
    /// Boxes judged.
    pub boxes: usize,
    /// How many boxes were split along each state, in the scenario's order (a split at the
    /// origin counts for every side it cuts).
    pub splits: Vec<usize>,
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
    /// The distinct reasons known for undecided boxes (the plant undefined on a box, a jump
    /// of the field, a hold without bound, ...), at most [`MAX_REPORTED_BOXES`].
    pub reasons: Vec<String>,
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
    /// The region: `radius` for the ball, `lower` and `upper` for a box (keys of the JSON).
    #[serde(flatten)]
    pub region: StateRegion,
    /// The network proved against (absent without delay, losses or quantizer).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub network: Option<network::ProvedNetwork>,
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
    /// A box region or a grid that cannot be used.
    #[error(transparent)]
    Region(#[from] RegionError),
    /// The delay bound is negative or not finite.
    #[error("the delay must be a non-negative finite number of seconds, got {0}")]
    Delay(f64),
    /// More consecutive losses than [`network::MAX_LOSSES`].
    #[error("at most {limit} consecutive losses are accepted, got {losses}")]
    Losses {
        /// The value given.
        losses: u32,
        /// [`network::MAX_LOSSES`].
        limit: u32,
    },
    /// The `[network]`'s losses are random without a cap.
    #[error(
        "the [network]'s losses are random without `max_consecutive`, so no number of losses in a row bounds them: \
         give `dropout.max_consecutive` in the file, or --losses M to certify for at most M"
    )]
    UnboundedLosses,
    /// The controller-side sampler's timeout does not fit the proof's model.
    #[error("{0}")]
    Timeout(String),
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
    /// A radius whose boxes cannot be enclosed: `quantity` ([`check_radius`]) overflows or
    /// underflows the range of floating-point numbers.
    #[error(
        "the radius {radius:?} is out of range for {states} states: {quantity} is {value:e}, not a finite positive normal \
         number, so the boxes of |x_k| <= R cannot be enclosed; give a {advice} radius"
    )]
    RadiusRange {
        /// The radius given.
        radius: f64,
        /// The model's states.
        states: usize,
        /// What is out of range.
        quantity: &'static str,
        /// Its value.
        value: f64,
        /// `smaller` or `larger`.
        advice: &'static str,
    },
}

/// Checks that the boxes of `|x_k| <= radius` in `states` dimensions can be enclosed: the
/// radius is positive and finite, and `2R`, the squared norm `n R^2` of the cube's corners and
/// the volumes of the cube `[-R, R]^n` and of the ball are finite positive normal numbers (a
/// volume that overflows or underflows makes the proved fraction NaN).
pub fn check_radius(radius: f64, states: usize) -> Result<(), CertifyError> {
    if !(radius.is_finite() && radius > 0.0) {
        return Err(CertifyError::Radius(radius));
    }
    let n = states as f64;
    let quantities = [
        ("2R", 2.0 * radius),
        ("n R^2 (the squared norm of the cube's corners)", n * radius * radius),
        ("(2R)^n (the volume of the cube [-R, R]^n)", (2.0 * radius).powi(states as i32)),
        ("the volume of the ball |x| <= R", bnb::ball_volume(states, radius)),
    ];
    match quantities.into_iter().find(|(_, v)| !(v.is_finite() && *v >= f64::MIN_POSITIVE)) {
        None => Ok(()),
        Some((quantity, value)) => {
            let advice = if value.is_finite() { "larger" } else { "smaller" };
            Err(CertifyError::RadiusRange { radius, states, quantity, value, advice })
        }
    }
}

/// Certify the claims of `problem`'s strategies on the region `o.region`.
pub fn certify(problem: &Problem, o: &CertifyOptions) -> Result<CertifyReport, CertifyError> {
    o.region.check(&problem.model.states)?;
    let network = network::ProvedNetwork::of(problem, o)?;
    let chosen = chosen(problem, o)?;
    let field = Field::new(&problem.model);
    let pool = crate::batch::thread_pool(o.threads).map_err(|e: BatchError| CertifyError::Pool(e.to_string()))?;
    let mut report = CertifyReport { scenario: problem.name.clone(), region: o.region.clone(), network, strategies: Vec::new(), skipped: Vec::new() };
    for s in chosen {
        let claim = Claim::of(s).and_then(|(c, text)| hold_upper_at_origin(s, &field).map(|_| (c, text)));
        match claim {
            Ok((claim, text)) => {
                let cert = pool.install(|| certify_one(problem, s, &field, (claim, text), report.network.as_ref(), o));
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

/// The longest hold over the whole region (for losses), by the sampler's formula, at the
/// samples the quantizer may make of it.
fn hold_sup(s: &NamedStrategy, field: &Field, net: Option<&network::ProvedNetwork>, region: &StateRegion) -> f64 {
    let Some(net) = net.filter(|n| n.losses > 0) else { return 0.0 };
    let region = region.hull(field.n);
    let sample: Vec<Interval> = match net.cell(&region) {
        Some(c) => region.iter().zip(&c).map(|(x, q)| *x + *q).collect(),
        None => region,
    };
    claim::hold_upper(&s.strategy, field, &sample).unwrap_or(f64::INFINITY)
}

/// The search and the witness search for one strategy.
fn certify_one(
    problem: &Problem,
    s: &NamedStrategy,
    field: &Field,
    (claim, text): (Claim, String),
    net: Option<&network::ProvedNetwork>,
    o: &CertifyOptions,
) -> StrategyCertificate {
    let start = Instant::now();
    let n = field.n;
    let w = disturbance_box(problem);
    let p = parameter_box(problem);
    let h_sup = hold_sup(s, field, net, &o.region);
    let judge = judge::Judge { strategy: s, field, claim, region: &o.region, order: o.order, w: &w, p: &p, net, h_sup, models: judge::ModelUse::new() };
    let found = bnb::search(start_boxes(claim, &o.region, n), o.region.side(), o.max_boxes, |b| judge.judge(b), || judge.models.update());
    let witness = if found.open.is_empty() { None } else { find_witness(problem, s, claim, &found, net, o) };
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
        model: net.map_or_else(|| "the loop without a network: the sample and its input held from t_k".into(), network::ProvedNetwork::describe),
        verdict,
        proved_fraction: (1.0 - open_volume / o.region.volume(n)).clamp(0.0, 1.0),
        undecided_volume: open_volume,
        boxes: found.boxes,
        splits: found.splits.clone(),
        seconds: start.elapsed().as_secs_f64(),
        worst_ratio: (found.proved_volume > 0.0).then_some(found.worst_ratio),
        witness,
        origin: origin_note(s, field, claim, &o.region),
        undecided: largest_open(&found),
        reasons: reasons(&found),
    }
}

/// The boxes the search starts from: the region's bounding box for a deviation claim (the
/// cube `[-R, R]^n` of the ball), the region's start boxes, with the origin a corner, for a
/// relative one (whose boxes at the origin need it there: [`origin`]).
fn start_boxes(claim: Claim, region: &StateRegion, n: usize) -> Vec<Vec<Interval>> {
    match claim {
        Claim::Deviation { .. } => vec![region.hull(n)],
        Claim::Relative { .. } => region.start(n),
    }
}

/// The box of the disturbances a proof covers: `[-bound, bound]` for each channel (any
/// measurable signal with values in it).
pub(crate) fn disturbance_box(problem: &Problem) -> Vec<Interval> {
    problem.disturbances.channels.iter().map(|c| Interval::new(-c.bound, c.bound)).collect()
}

/// The box of the plant's parameters a proof covers: each parameter's range, widened to the
/// values `[sweep]` gives it (the simulator runs every case, inside the range or not).
pub(crate) fn parameter_box(problem: &Problem) -> Vec<Interval> {
    let mut p: Vec<Interval> = problem.model.parameters.iter().map(|q| Interval::new(q.range[0], q.range[1])).collect();
    // Every case the simulator runs (one without a [sweep]: the scenario's `actual`, which
    // may lie outside `range`).
    for case in 0..problem.cases() {
        for (b, v) in p.iter_mut().zip(problem.actual_of(case)) {
            *b = b.hull(Interval::point(v));
        }
    }
    p
}

/// The distinct reasons of the undecided boxes, in order of first appearance.
fn reasons(found: &Search) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for why in found.open.iter().filter_map(|b| b.why.as_ref()) {
        if out.len() < MAX_REPORTED_BOXES && !out.contains(why) {
            out.push(why.clone());
        }
    }
    out
}

/// Witness candidates: seeded points of the region and of the undecided boxes with the
/// largest bounds, every parameter corner and disturbance corner; simulated on the network
/// of the proof (its delay bound on every packet, no loss) when there is one.
fn find_witness(
    problem: &Problem,
    s: &NamedStrategy,
    claim: Claim,
    found: &Search,
    net: Option<&network::ProvedNetwork>,
    o: &CertifyOptions,
) -> Option<Witness> {
    let mut rng = crate::seeded::SplitMix64(o.seed);
    let n = problem.model.states.len();
    let mut states: Vec<Vec<f64>> = o.region.points(n, 32, o.seed);
    let mut open: Vec<&bnb::OpenBox> = found.open.iter().collect();
    open.sort_by(|a, b| b.ratio.total_cmp(&a.ratio));
    for b in open.iter().take(16) {
        let lower: Vec<f64> = b.bounds.iter().map(|v| v.lo).collect();
        let upper: Vec<f64> = b.bounds.iter().map(|v| v.hi).collect();
        states.extend(witness::box_points(&lower, &upper, 4, &mut rng).into_iter().filter(|x| o.region.contains(x)));
    }
    let c = witness::Candidates { states, parameters: witness::parameter_points(problem), disturbances: witness::disturbance_points(problem) };
    witness::search(problem, s, claim, &c, net)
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
            reason: b.why.clone(),
        })
        .collect()
}

/// How the boxes at the origin are handled, for the report.
fn origin_note(s: &NamedStrategy, field: &Field, claim: Claim, region: &StateRegion) -> String {
    if !region.contains(&vec![0.0; field.n]) {
        return format!("the {} does not hold x_k = 0: no box is at the origin", region.noun());
    }
    let tiny = vec![Interval::new(-1e-9, 1e-9); field.n];
    let bounded = claim::hold_upper(&s.strategy, field, &tiny).is_ok_and(f64::is_finite);
    match (claim, bounded) {
        (Claim::Relative { .. }, _) => "the relative claim vanishes at x_k = 0: boxes containing the origin are enclosed in \
             scaled coordinates x_k = s z, e = s e~ (mean-value form of the field along the segment from the origin; \
             needs f(0, kappa(0), 0, eta) = 0 and no disturbance)"
            .into(),
        (Claim::Deviation { .. }, true) => "the hold is bounded at x_k = 0: boxes at the origin are enclosed like any other".into(),
        (Claim::Deviation { .. }, false) => "the hold is unbounded at x_k = 0 (h(0) = inf): boxes containing the origin are not proved".into(),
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
