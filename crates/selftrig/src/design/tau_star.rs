//! `tau_star` of the homogeneous sampler (Anta & Tabuada 2010): the largest value for which
//! `tau_star (1 + |x_k|^2)^(-alpha/2)` never exceeds the nominal event time of a rule.

use super::{cause, homogeneity_alpha, Cause};
use crate::model::{Disturbances, System};
use crate::scenario::Problem;
use crate::seeded::sphere_points;
use crate::sim::Simulator;
use crate::strategy::EventRule;

/// Why `tau_star` was not computed.
#[derive(Debug, Clone, thiserror::Error)]
pub enum TauStarError {
    /// The scenario has no relative or Lebesgue event rule to compare with.
    #[error("no event rule (relative or lebesgue) in the file to compare with")]
    NoRule,
    /// The closed loop is not homogeneous (not polynomial): no `alpha`.
    #[error("{0}")]
    NotHomogeneous(Cause),
    /// The nominal event could not be predicted.
    #[error("{0}")]
    Prediction(Cause),
    /// No state of the homogenised sphere lies in the region.
    #[error("no state to check")]
    NoState,
}

/// `tau_star` of the homogeneous sampler and where it is attained.
#[derive(Debug, Clone, PartialEq)]
pub struct TauStar {
    /// The value \[s\].
    pub value: f64,
    /// The state `x_k` where the minimum is attained.
    pub at: Vec<f64>,
    /// How many states were checked.
    pub points: usize,
}

/// The largest `tau_star` for which `tau_star (1 + |x_k|^2)^(-alpha/2)` never exceeds the
/// nominal event time of `rule`, over a dense set of states: about `count` equally spaced
/// points `(y, w)` (see [`sphere_points`]) of the unit sphere of the homogenised space with `w > 0` and `|x_k| = |y|/w <=
/// radius` (`x_k = y / w`; rays with smaller `w` lie outside the design region). By
/// homogeneity the nominal event time scales as `(1 + |x_k|^2)^(-alpha/2)` along these rays,
/// so the bound is `min T(x_k) (1 + |x_k|^2)^(alpha/2)`.
pub fn tau_star<S: System>(sim: &Simulator<'_, S>, rule: &EventRule, alpha: f64, radius: f64, count: usize, cap: f64) -> Result<TauStar, TauStarError> {
    let n = sim.system.dims().n;
    let w_min = 1.0 / (1.0 + radius * radius).sqrt();
    let mut best = TauStar { value: f64::INFINITY, at: Vec::new(), points: 0 };
    // `2 count` points of the sphere in n + 1 dimensions: about `count` on the half w > 0
    // (the other half gives the same states); keep those with w >= w_min.
    for z in sphere_points(n + 1, 2 * count, 1.0) {
        let w = z[n];
        if w < w_min {
            continue;
        }
        let xk: Vec<f64> = z[..n].iter().map(|v| v / w).collect();
        let t = sim.predict_event(rule, &xk, cap).map_err(|e| TauStarError::Prediction(cause(e)))?;
        let r2: f64 = xk.iter().map(|v| v * v).sum();
        let scaled = t * (1.0 + r2).powf(alpha / 2.0);
        best.points += 1;
        if scaled < best.value {
            best.value = scaled;
            best.at = xk;
        }
    }
    if best.points == 0 {
        return Err(TauStarError::NoState);
    }
    Ok(best)
}

/// `tau_star` for a scenario's first relative or Lebesgue event rule, with the `alpha` used and
/// the rule's description.
#[derive(Debug, Clone, PartialEq)]
pub struct TauStarDesign {
    /// `tau_star` and where it is attained.
    pub tau_star: TauStar,
    /// The homogeneity degree.
    pub alpha: f64,
    /// The rule, e.g. `|x_k - x| = 0.079 |x| (event-triggered)`.
    pub rule: String,
}

/// `tau_star` over `|x_k| <= radius` (2000 states) for the first strategy of `problem` that
/// implements a relative or Lebesgue rule, on the nominal model.
pub fn design_tau_star(problem: &Problem, radius: f64) -> Result<TauStarDesign, TauStarError> {
    let model = &problem.model;
    let (s, rule) = problem
        .strategies
        .iter()
        .find_map(|s| match &s.implements {
            Some(rule @ (EventRule::Relative { .. } | EventRule::Lebesgue { .. })) => Some((s, rule)),
            _ => None,
        })
        .ok_or(TauStarError::NoRule)?;
    let alpha = homogeneity_alpha(model).map_err(|e| TauStarError::NotHomogeneous(cause(e)))?;
    let nominal = model.nominal();
    let none = Disturbances::none();
    let dist = if problem.disturbances.channels.is_empty() { &none } else { &problem.disturbances };
    let sim = Simulator { system: model, disturbances: dist, actual: &nominal, nominal: &nominal, settings: &problem.settings };
    let t = tau_star(&sim, rule, alpha, radius, 2000, problem.settings.horizon)?;
    Ok(TauStarDesign { tau_star: t, alpha, rule: format!("{} ({})", rule.describe(), s.name) })
}
