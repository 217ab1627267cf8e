//! `selftrig tune`: `nu` for Theorem 1 from `delta`, `h_max` and constants whose sources
//! [`super::constants`] decides.

use super::{certificate_m1, constants, largest_x0, Constant, DesignError};
use crate::scenario::{NamedStrategy, Problem, StrategyKind};
use selftrig_sampler::TuningRule;
use serde::Serialize;
use std::path::Path;

/// A request of `selftrig tune`: choose `nu` of Theorem 1 for `delta` and `h_max`.
#[derive(Debug, Clone, Default)]
pub struct TuneRequest<'a> {
    /// `delta` of the tuning rule.
    pub delta: f64,
    /// The largest interval `h_max` \[s\].
    pub h_max: f64,
    /// `nu0` (default `0.15 delta`).
    pub nu0: Option<f64>,
    /// Constants given directly (the command line).
    pub given: constants::Given,
    /// The region `|x| <= radius` over which missing constants are computed.
    pub radius: Option<f64>,
    /// The robust strategy whose constants, name and `b` are used (default: the first).
    pub strategy: Option<&'a str>,
    /// A Lyapunov certificate whose `M1` is used when neither given nor in the strategy.
    pub certificate: Option<&'a Path>,
    /// The largest transmission delay `D` [s] to tune for (`tune --delay`): the
    /// delay-aware rule of `selftrig_sampler::delay` on `|x| <= radius` (`None`: the
    /// scenario's `[network]` delay bound, none without one).
    pub delay: Option<f64>,
    /// At most this many consecutive packet losses (`tune --losses`; `None`: the scenario's
    /// `dropout.max_consecutive`, 0 without a `[network]`).
    pub losses: Option<u32>,
}

/// The result of `selftrig tune`.
#[derive(Debug, Clone)]
pub struct TuneReport {
    /// `L`, `M1`, `M2` with their sources, and `wbar`.
    pub constants: constants::TuneConstants,
    /// `delta`.
    pub delta: f64,
    /// `nu0` used.
    pub nu0: f64,
    /// The tuned sampler and its tuning-rule check.
    pub tuned: selftrig_sampler::Tuned,
    /// `h_min` for the largest `|x0|` of the file (10).
    pub h_min: f64,
    /// `h_mid` for the strategy's ultimate bound `b`, when given (11).
    pub h_mid: Option<f64>,
    /// The `[[strategy]]` table of the tuned sampler.
    pub strategy_block: String,
    /// The network bounds tuned for (`None`: the plain rule (8)).
    pub network: Option<TuneNetwork>,
}

/// The network bounds of a delay-aware tuning (alphabetical, as in the JSON).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TuneNetwork {
    /// `D` [s].
    pub delay: f64,
    /// `h(R)` of the tuned sampler: at least `D`.
    pub h_at_radius: f64,
    /// `sigma0`: the forcing of the input before the first packet (the rule's stale forcing
    /// is `max(delta, sigma0)`, [`super::network`]).
    pub initial_forcing: f64,
    /// At most this many consecutive losses.
    pub losses: u32,
    /// `R`: the rule holds on `|x| <= R`.
    pub radius: f64,
}
/// The JSON of `selftrig tune` (fields in the order written: alphabetical).
#[derive(Debug, Serialize)]
pub struct TuneJson {
    #[serde(rename = "L")]
    l: f64,
    #[serde(rename = "M1")]
    m1: f64,
    #[serde(rename = "M2")]
    m2: f64,
    delta: f64,
    h_max: f64,
    h_mid: Option<f64>,
    h_min: f64,
    /// The network bounds tuned for (only with `tune --delay` or `--losses`).
    #[serde(skip_serializing_if = "Option::is_none")]
    network: Option<TuneNetwork>,
    nu: [f64; 4],
    nu0: f64,
    satisfied: bool,
    /// Where `L`, `M1`, `M2` came from, in words.
    sources: Vec<String>,
    strategy_block: String,
    tuning_upper: f64,
    tuning_value: f64,
    wbar: f64,
}

impl TuneReport {
    /// `L`, `M1`, `M2` with their sources, in words.
    pub fn sources(&self) -> Vec<String> {
        let c = &self.constants;
        [c.l, c.m1, c.m2].iter().map(Constant::describe).collect()
    }

    /// The JSON of `selftrig tune`.
    pub fn json(&self) -> TuneJson {
        let c = &self.constants;
        let check = &self.tuned.check;
        TuneJson {
            l: c.l.value,
            m1: c.m1.value,
            m2: c.m2.value,
            delta: self.delta,
            h_max: self.tuned.sampler.h_max(),
            h_mid: self.h_mid,
            h_min: self.h_min,
            network: self.network,
            nu: self.tuned.sampler.nu(),
            nu0: self.nu0,
            satisfied: check.satisfied,
            sources: self.sources(),
            strategy_block: self.strategy_block.clone(),
            tuning_upper: check.upper,
            tuning_value: check.value,
            wbar: c.wbar,
        }
    }
}

/// The robust strategy a tuning is for: the one named, or the first.
fn tuned_strategy<'a>(problem: &'a Problem, name: Option<&str>) -> Result<Option<&'a NamedStrategy>, DesignError> {
    let mut robust = problem.strategies.iter().filter(|s| s.kind == StrategyKind::Robust);
    match name {
        Some(n) => robust.find(|s| s.name == n).map(Some).ok_or_else(|| DesignError::NoRobustStrategy { name: n.to_string() }),
        None => Ok(robust.next()),
    }
}

/// The constants given directly: `L`, `M1` and `nu0` positive and finite, `M2` non-negative
/// and finite (named as the command line's flags).
fn check_given(req: &TuneRequest<'_>) -> Result<(), DesignError> {
    let g = &req.given;
    let positive = [("L", g.l), ("M1", g.m1), ("nu0", req.nu0)];
    for (name, v) in positive {
        if let Some(value) = v.filter(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(DesignError::Given { name, value, need: "a positive finite number" });
        }
    }
    if let Some(value) = g.m2.filter(|v| !(v.is_finite() && *v >= 0.0)) {
        return Err(DesignError::Given { name: "M2", value, need: "a non-negative finite number" });
    }
    Ok(())
}

/// Choose `nu` of Theorem 1 for `delta` and `h_max` (`selftrig_sampler::tune`), with the
/// constants decided by [`constants::tune_constants`].
pub fn tune(problem: &Problem, req: &TuneRequest<'_>) -> Result<TuneReport, DesignError> {
    if !(req.delta.is_finite() && req.delta > 0.0) {
        return Err(DesignError::Delta { delta: req.delta });
    }
    if !(req.h_max.is_finite() && req.h_max > 0.0) {
        return Err(DesignError::HMax { h_max: req.h_max });
    }
    if req.h_max < problem.settings.zeno_floor {
        return Err(DesignError::HMaxBelowFloor { h_max: req.h_max, floor: problem.settings.zeno_floor });
    }
    check_given(req)?;
    let chosen = tuned_strategy(problem, req.strategy)?;
    let proven = req.certificate.map(|c| certificate_m1(problem, c, req.radius.unwrap_or(0.0))).transpose()?;
    let constants = constants::tune_constants(problem, chosen, &req.given, req.radius, proven)?;
    let (l, m1, m2, wbar) = (constants.l.value, constants.m1.value, constants.m2.value, constants.wbar);
    let nu0 = req.nu0.unwrap_or(0.15 * req.delta);
    let overflow = DesignError::Overflow { l, m1, m2, h_max: req.h_max };
    // The rule's terms (8): M1 r L [..] and M2 wbar L (e^(L h_max) - 1) must be finite.
    if !((l * req.h_max).exp() * l * m1.max(m2 * wbar).max(1.0) * req.delta.max(1.0)).is_finite() {
        return Err(overflow);
    }
    let rule = TuningRule::new(l, m1, m2, req.delta, wbar)?;
    let network = network(problem, req)?;
    let tuned = match network {
        Some(net) => selftrig_sampler::tune_delayed(&rule, nu0, req.h_max, &net)?,
        None => match selftrig_sampler::tune(&rule, nu0, req.h_max) {
            Err(selftrig_sampler::TuneError::Infeasible { h_max_limit, .. }) if !h_max_limit.is_finite() => return Err(overflow),
            r => r?,
        },
    };
    if !(tuned.sampler.nu().iter().all(|v| v.is_finite()) && tuned.check.value.is_finite() && tuned.check.upper.is_finite()) {
        return Err(overflow);
    }
    let nu = tuned.sampler.nu();
    let h_min = tuned.sampler.h_min(m1, m2, wbar, largest_x0(problem));
    let h_mid = chosen.and_then(|s| s.ultimate_bound).map(|b| tuned.sampler.h_mid(b));
    let name = chosen.map_or("robust self-triggered (tuned)".to_string(), |s| s.name.clone());
    let strategy_block = format!(
        "[[strategy]]\nname = \"{name}\"\nkind = \"robust\"\nnu = [{:?}, {:?}, {:?}, {:?}]\nL = {l:?}\nM1 = {m1:?}\nM2 = {m2:?}\ndelta = {:?}\n",
        nu[0], nu[1], nu[2], nu[3], req.delta
    );
    let network = network.map(|n| TuneNetwork {
        delay: n.delay(),
        h_at_radius: tuned.sampler.interval(n.radius()),
        initial_forcing: n.initial_forcing(),
        losses: n.losses(),
        radius: n.radius(),
    });
    Ok(TuneReport { constants, delta: req.delta, nu0, tuned, h_min, h_mid, strategy_block, network })
}

/// The network of a tuning (`None`: the plain rule (8)): the bounds asked for, else those
/// of the scenario's `[network]` ([`super::delays_of`]), with the forcing of the input before
/// the first packet; the plain rule without `--delay` when nothing is delayed or lost. The
/// features the delay-aware rule does not model are refused, and it needs the radius.
fn network(problem: &Problem, req: &TuneRequest<'_>) -> Result<Option<selftrig_sampler::NetworkBounds>, DesignError> {
    super::check_network(req.delay, req.losses.unwrap_or(0))?;
    let asked = req.delay.is_some() || req.losses.is_some();
    let Some((at, losses)) = super::delays_of(problem, asked, req.delay, req.losses)? else { return Ok(None) };
    let delay = at.unwrap_or(0.0);
    let plain = req.delay.is_none() && delay == 0.0 && losses == 0;
    super::network::check_modelled(problem, Some(delay), losses)?;
    if plain {
        return Ok(None);
    }
    let radius = match req.radius {
        Some(r) if r.is_finite() && r > 0.0 => r,
        Some(radius) => return Err(DesignError::Radius { radius }),
        None if asked => return Err(DesignError::DelayRadius),
        None => return Err(DesignError::NetworkRadius { delay, losses }),
    };
    let sigma0 = super::network::initial_forcing(problem, &super::lipschitz_of(problem, radius)?, losses, radius)?;
    Ok(Some(selftrig_sampler::NetworkBounds::new(delay, losses, radius)?.with_initial_forcing(sigma0)?))
}
