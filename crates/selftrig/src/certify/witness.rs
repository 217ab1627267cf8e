//! Witnesses of a violation, confirmed by the simulator: a sampled state `x_k`, constant
//! parameter values and a constant disturbance inside their sets, and the instant where the
//! claim fails along the hold interval the strategy itself computes from `x_k`.

use std::collections::BTreeMap;

use serde::Serialize;

use super::claim::Claim;
use super::network::ProvedNetwork;
use crate::model::{Channel, Disturbances, Segment};
use crate::scenario::{NamedStrategy, Problem};
use crate::seeded::SplitMix64;
use crate::sim::{self, Monitor, Quiet, Simulator};
use crate::strategy::EventRule;

/// A violation the simulator confirms (ratio measured / allowed above `1 + CONFIRM_TOL`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Witness {
    /// The sampled state.
    pub x_k: Vec<f64>,
    /// The plant's parameter values, by name.
    pub parameters: BTreeMap<String, f64>,
    /// The disturbance, constant over the hold, by channel name.
    pub disturbance: BTreeMap<String, f64>,
    /// The instant after `t_k` of the largest ratio \[s\].
    pub t: f64,
    /// Measured / allowed there (above 1).
    pub ratio: f64,
}

/// How far above 1 a simulated ratio must be to count as a violation (the integrator's
/// tolerances are far tighter).
pub const CONFIRM_TOL: f64 = 1e-6;

/// The candidates of one witness search: states, parameter values, disturbances.
pub(crate) struct Candidates {
    pub(crate) states: Vec<Vec<f64>>,
    pub(crate) parameters: Vec<Vec<f64>>,
    pub(crate) disturbances: Vec<Vec<f64>>,
}

/// The parameter vectors tried: the corners of the box the proof covers (up to 16; the
/// ranges widened to the `[sweep]` values), nominal and actual.
pub(crate) fn parameter_points(problem: &Problem) -> Vec<Vec<f64>> {
    let ranges: Vec<[f64; 2]> = super::parameter_box(problem).iter().map(|p| [p.lo, p.hi]).collect();
    let mut out = corners(&ranges);
    out.push(problem.nominal.clone());
    out.push(problem.actual.clone());
    out
}

/// The disturbances tried: zero and the corners of the box (up to 16).
pub(crate) fn disturbance_points(problem: &Problem) -> Vec<Vec<f64>> {
    let ranges: Vec<[f64; 2]> = problem.disturbances.channels.iter().map(|c| [-c.bound, c.bound]).collect();
    let mut out = vec![vec![0.0; ranges.len()]];
    if ranges.iter().any(|r| r[1] > 0.0) {
        out.extend(corners(&ranges));
    }
    out
}

/// Up to 16 corners of a box (the first 4 coordinates vary, the others at their midpoints).
fn corners(ranges: &[[f64; 2]]) -> Vec<Vec<f64>> {
    let k = ranges.len().min(4);
    (0..1usize << k)
        .map(|bits| {
            ranges
                .iter()
                .enumerate()
                .map(|(i, r)| {
                    if i >= k {
                        0.5 * (r[0] + r[1])
                    } else if bits >> i & 1 == 0 {
                        r[0]
                    } else {
                        r[1]
                    }
                })
                .collect()
        })
        .collect()
}

/// `count` seeded points of a box.
pub(crate) fn box_points(lower: &[f64], upper: &[f64], count: usize, rng: &mut SplitMix64) -> Vec<Vec<f64>> {
    let centre: Vec<f64> = lower.iter().zip(upper).map(|(a, b)| 0.5 * (a + b)).collect();
    let mut out = vec![centre];
    for _ in 1..count {
        out.push(lower.iter().zip(upper).map(|(a, b)| a + (b - a) * rng.uniform()).collect());
    }
    out
}

/// The worst simulated case over the candidates, when it violates the claim.
pub(crate) fn search(problem: &Problem, s: &NamedStrategy, claim: Claim, c: &Candidates, net: Option<&ProvedNetwork>) -> Option<Witness> {
    let link = net.map(|n| link_of(problem, n));
    let mut worst: Option<Witness> = None;
    for x in &c.states {
        for p in &c.parameters {
            for w in &c.disturbances {
                if let Some(found) = simulate(problem, s, claim, (x, p, w), link.as_ref()) {
                    match &worst {
                        Some(b) if b.ratio >= found.ratio => {}
                        _ => worst = Some(found),
                    }
                }
            }
        }
    }
    worst.filter(|w| w.ratio > 1.0 + CONFIRM_TOL)
}

/// The simulator's network for a witness of the model `n`: every packet delayed by the bound,
/// none lost (a behaviour the model allows), the quantizer, sampler site, timeout and
/// initial input of the scenario.
fn link_of(problem: &Problem, n: &ProvedNetwork) -> sim::network::NetworkModel {
    let base = problem.network.clone();
    sim::network::NetworkModel {
        delay: sim::network::Delay::Constant(n.delay),
        dropout: sim::network::Dropout::default(),
        quantizer: base.as_ref().and_then(|b| b.quantizer),
        sampler: base.as_ref().map_or_else(Default::default, |b| b.sampler),
        timeout: n.timeout,
        initial_input: n.initial_input.clone(),
        seed: 0,
    }
}

/// One hold interval from `x_k` on the plant with parameters `p` and constant disturbance `w`
/// (`(x, p, w)`): the run's horizon is the strategy's own `h(x_k)` (of `q(x_k)` on a network,
/// then until that sample's input is replaced), so the run is that interval.
pub(crate) fn simulate(
    problem: &Problem,
    s: &NamedStrategy,
    claim: Claim,
    (x, p, w): (&[f64], &[f64], &[f64]),
    link: Option<&sim::network::NetworkModel>,
) -> Option<Witness> {
    let h = match link {
        Some(l) => {
            let mut q = x.to_vec();
            l.quantize(x, &mut q);
            let h = super::hold_of(problem, s, &q)?;
            let d = l.delay_bound();
            if l.sampler == sim::network::SamplerSite::Controller {
                h.max(2.0 * d) + d
            } else {
                h + d
            }
        }
        None => super::hold_of(problem, s, x)?,
    };
    let mut settings = problem.settings.clone();
    settings.horizon = h;
    let channels = w
        .iter()
        .zip(&problem.disturbances.channels)
        .map(|(v, ch)| Channel { bound: ch.bound, segments: vec![Segment { from: 0.0, to: f64::MAX, value: *v }] })
        .collect();
    let disturbances = Disturbances { channels };
    let sim = Simulator { system: &problem.model, disturbances: &disturbances, actual: p, nominal: &problem.nominal, settings: &settings };
    let rule = match claim {
        Claim::Relative { c } => Some(EventRule::Relative { c }),
        Claim::Deviation { .. } => None,
    };
    let monitor = Monitor { rule: rule.as_ref(), parameter_path: &[] };
    let r = sim.run_on_network(&s.strategy, x, &mut Quiet, &monitor, link.map(|l| (l, 0)));
    let (ratio, t) = match (claim, r.rule_check) {
        (Claim::Deviation { limit }, _) => (r.max_deviation / limit, r.max_deviation_t),
        (Claim::Relative { .. }, Some(k)) => (k.ratio, k.t),
        (Claim::Relative { .. }, None) => return None,
    };
    let names = |v: &[String], x: &[f64]| v.iter().cloned().zip(x.iter().copied()).collect();
    let pnames: Vec<String> = problem.model.parameters.iter().map(|q| q.name.clone()).collect();
    Some(Witness { x_k: x.to_vec(), parameters: names(&pnames, p), disturbance: names(&problem.model.disturbances, w), t, ratio })
}
