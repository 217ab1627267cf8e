//! Design quantities computed from a scenario by written rules: the constants of Lemma 1
//! and the tuning rule of each robust strategy (`selftrig design`, [`report`]), the tuning
//! of `nu` (`selftrig tune`, [`tune`]), the homogeneity degree `alpha` and `tau_star` of the
//! homogeneous sampler (Anta & Tabuada 2010, [`tau_star()`]), and the constants `L`, `W` of the
//! ISS-Gronwall sampler. Where each constant comes from is decided in [`constants`].

pub mod constants;
pub mod estimates;
pub mod features;
pub mod flow;
pub mod global;
pub mod lipschitz;
pub mod network;
pub mod tau_star;
pub mod tune;

pub use constants::{Constant, ConstantName, Constants, Source};
pub use estimates::{disturbance_gain, iss_constants, overshoot, range_corners, DisturbanceGain, Instability, IssConstants, Overshoot, UnstableRun};
pub use features::{covered_model, Unmodelled};
pub use flow::{design, DelayRequest};
pub use network::{check_network, delays_of, DelayAt, DelayDesign};
pub use tau_star::{tau_star, TauStar, TauStarDesign, TauStarError};
pub use tune::{tune, TuneJson, TuneNetwork, TuneReport, TuneRequest};

use crate::model::Model;
use crate::scenario::{NamedStrategy, Problem};
use crate::seeded::{ball_points, sphere_points, SplitMix64};
use crate::strategy::isochronous::{nominal_closed_loop, ClosedLoopError};
use crate::strategy::{SelfTrigger, Strategy};
use selftrig_expr::{Ast, Poly, PolyError};
use selftrig_sampler::{Argmax, SamplerError, TuneError, TuningRule, Universal};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Total degree of a polynomial expression, each identifier weighted by `deg` (`None`: degree
/// 0, e.g. a parameter, which stays an unknown coefficient). What is polynomial is the one rule
/// of [`Poly::from_ast`]: constant sub-expressions such as `sqrt(2)` fold, so
/// `sqrt(2)*x1` has degree 1, but a function of an identifier (`sqrt(eta)`) is not a constant
/// here. Cancelling terms are gone before the degree is read (`x^2 - x^2 + x` has degree 1).
pub fn polynomial_degree(ast: &Ast, deg: &dyn Fn(&str) -> Option<u32>) -> Result<u32, PolyError> {
    let vars = ast.variables();
    let nv = vars.len();
    let lookup = |s: &str| vars.iter().position(|v| v == s).map(|i| Poly::var(nv, i));
    let p = Poly::from_ast(ast, nv, &lookup)?;
    let weights: Vec<u32> = vars.iter().map(|v| deg(v).unwrap_or(0)).collect();
    Ok(p.terms().map(|(e, _)| e.iter().zip(&weights).map(|(k, w)| k * w).sum()).max().unwrap_or(0))
}

/// The homogeneity degree `alpha` of the nominal closed loop with held input, made homogeneous
/// with one extra variable fixed at 1: `alpha + 1` is the largest total degree, in `(x, x_k)`,
/// of `f(x, kappa(x_k), 0)` with the parameters at their nominal values (the closed loop of
/// [`nominal_closed_loop`], the one the isochronous bound homogenises, so both agree on
/// `alpha`); 0 for a linear or constant loop. Errors when the loop is not polynomial.
pub fn homogeneity_alpha(model: &Model) -> Result<f64, ClosedLoopError> {
    let f = nominal_closed_loop(model)?;
    let top = f.iter().map(Poly::degree).max().unwrap_or(0);
    Ok(top.saturating_sub(1) as f64)
}

/// An error of another module kept as the cause of a design error.
pub type Cause = Arc<dyn std::error::Error + Send + Sync>;

/// A [`Cause`] from an error or a message.
pub(crate) fn cause(e: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> Cause {
    Arc::from(e.into())
}

/// Why a design or a tuning could not be made.
#[derive(Debug, Clone, thiserror::Error)]
pub enum DesignError {
    /// The region's radius is not positive and finite.
    #[error("the radius must be a positive finite number, got {radius}")]
    Radius {
        /// The radius given.
        radius: f64,
    },
    /// `delta` of a tuning is not positive and finite.
    #[error("delta must be a positive finite number, got {delta}")]
    Delta {
        /// The value given.
        delta: f64,
    },
    /// `h_max` of a tuning is not positive and finite.
    #[error("h_max must be a positive finite number of seconds, got {h_max}")]
    HMax {
        /// The value given.
        h_max: f64,
    },
    /// No robust strategy has the requested name.
    #[error("no robust strategy named `{name}`")]
    NoRobustStrategy {
        /// The name asked for.
        name: String,
    },
    /// A constant is given neither directly nor in the strategy, and no region is given to
    /// compute it over.
    #[error("{name} is neither given nor in the robust strategy, and no radius is given to compute it")]
    ConstantNeeded {
        /// The constant.
        name: ConstantName,
    },
    /// A simulation estimate needed (of `M1` or `M2`) rests on a continuous loop that is not
    /// stable on the region: some of its runs diverged or failed.
    #[error("{name} cannot be estimated over |x| <= {radius}: the continuous loop is not stable there ({instability})")]
    UnstableLoop {
        /// The constant.
        name: ConstantName,
        /// The region's radius.
        radius: f64,
        /// The runs that did not end `ok`.
        instability: Instability,
    },
    /// `design --global` or `tune --global` failed.
    #[error(transparent)]
    Global(Box<global::GlobalError>),
    /// `L` of Lemma 1 could not be bounded; `key` is the scenario key of the expression the
    /// error names (`model.dynamics[i]`, `controller.law[j]`), when it names one.
    #[error("{}{source}", features::key_prefix(key))]
    Lipschitz {
        /// The expression's key.
        key: Option<String>,
        /// Why.
        source: lipschitz::LipschitzError,
    },
    /// A feature of the scenario the command does not model (its key in the message).
    #[error(transparent)]
    Unmodelled(#[from] Unmodelled),
    /// The constants of a robust strategy do not make a tuning rule.
    #[error("strategy `{strategy}`: {source}")]
    StrategyRule {
        /// The strategy.
        strategy: String,
        /// Why.
        source: SamplerError,
    },
    /// The constants of a tuning do not make a tuning rule.
    #[error(transparent)]
    Rule(#[from] SamplerError),
    /// No `nu` meets the tuning request.
    #[error(transparent)]
    Tune(#[from] TuneError),
    /// `h_max` of a tuning is below the scenario's Zeno floor: every run would end `zeno`.
    #[error("h_max = {h_max} s is below the scenario's zeno_floor = {floor} s")]
    HMaxBelowFloor {
        /// The value given.
        h_max: f64,
        /// `simulation.zeno_floor`.
        floor: f64,
    },
    /// A constant given to a tuning (`L`, `M1`, `M2` or `nu0`) is out of range.
    #[error("{name} must be {need}, got {value}")]
    Given {
        /// `L`, `M1`, `M2` or `nu0`, as the command line's flags spell them.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What it must be, in words.
        need: &'static str,
    },
    /// The tuning rule overflows double precision with these constants.
    #[error("the tuning rule overflows double precision with L = {l:?}, M1 = {m1:?}, M2 = {m2:?} and h_max = {h_max:?} s (e^(L h_max) or the products of the constants are not finite): use smaller constants or a shorter h_max")]
    Overflow {
        /// `L`.
        l: f64,
        /// `M1`.
        m1: f64,
        /// `M2`.
        m2: f64,
        /// `h_max`.
        h_max: f64,
    },
    /// A delay bound (`--delay`) is negative or not finite.
    #[error("the delay must be a non-negative finite number of seconds, got {delay}")]
    Delay {
        /// The value given.
        delay: f64,
    },
    /// The scenario's `[network]` loses packets at random without `max_consecutive`, and no
    /// number of losses was given: no bound to design for.
    #[error("`network.dropout`: the losses are random without `max_consecutive`, so no number of losses in a row bounds them; give `network.dropout.max_consecutive` in the file, or the losses to design for")]
    UnboundedLosses,
    /// The number of consecutive losses is above `selftrig_sampler::delay::MAX_LOSSES`.
    #[error("at most {limit} consecutive losses are accepted, got {losses}")]
    Losses {
        /// The value given.
        losses: u32,
        /// `selftrig_sampler::delay::MAX_LOSSES`.
        limit: u32,
    },
    /// A delay-aware tuning needs the region's radius (where `L` holds).
    #[error("a delay-aware tuning needs the radius of the region (|x| <= R, where L holds): the rule fails as r -> inf for every delay > 0")]
    DelayRadius,
    /// A tuning of a scenario whose `[network]` delays or loses packets is delay-aware, and
    /// needs the region's radius.
    #[error("`network`: the scenario's [network] (delays up to {delay} s, at most {losses} losses in a row) is tuned for by the delay-aware rule, which needs the radius of the region (|x| <= R, where L holds)")]
    NetworkRadius {
        /// The network's delay bound [s].
        delay: f64,
        /// Its losses in a row.
        losses: u32,
    },
    /// A Lyapunov certificate that cannot be used.
    #[error("{}: {reason}", path.display())]
    Certificate {
        /// The certificate file.
        path: PathBuf,
        /// What is wrong with it.
        reason: CertificateProblem,
    },
}

/// What is wrong with a certificate file.
#[derive(Debug, Clone, thiserror::Error)]
pub enum CertificateProblem {
    /// It cannot be read.
    #[error("cannot read the certificate: {0}")]
    Unreadable(Arc<std::io::Error>),
    /// It is not the JSON of `selftrig lyapunov --format json`.
    #[error("not a certificate (JSON of `selftrig lyapunov --format json`): {0}")]
    NotJson(Arc<serde_json::Error>),
    /// Its search did not end `certified`.
    #[error("the certificate's status is `{status}`, not `certified`")]
    NotCertified {
        /// The status written.
        status: String,
    },
    /// It is `certified` but carries no proof (`"proof": {"proved": true}`), as written by a
    /// `selftrig lyapunov` whose `certified` meant a sample check only.
    #[error("the certificate carries no proof (`proof.proved` is not true); run `selftrig lyapunov` again")]
    NotProved,
    /// It has no `radius`.
    #[error("no `radius`")]
    NoRadius,
    /// It holds on a smaller ball than the design region.
    #[error("the certificate holds on |x| <= {certified}, smaller than the design region |x| <= {radius}")]
    TooSmall {
        /// The certificate's radius.
        certified: f64,
        /// The design region's radius.
        radius: f64,
    },
    /// It has no finite `M1 >= 1`.
    #[error("no valid `M1`")]
    NoM1,
    /// It does not cover the box of a parameter the simulator runs the plant in (the range
    /// widened to `actual` and the `[sweep]` values).
    #[error("`model.parameters.{name}`: the certificate covers {name} in {certified:?}, not the box {needed:?} the plant runs in (its range, `actual` and [sweep] values); run `selftrig lyapunov` on this scenario")]
    Parameter {
        /// The parameter.
        name: String,
        /// The range the certificate covers.
        certified: [f64; 2],
        /// The box needed.
        needed: [f64; 2],
    },
    /// It has no range for a parameter of the scenario (`variables`, `parameter_ranges`).
    #[error(
        "`model.parameters.{name}`: the certificate has no range of {name} (its `variables` and `parameter_ranges`); run `selftrig lyapunov` on this scenario"
    )]
    NoParameter {
        /// The parameter.
        name: String,
    },
    /// Its `V` depends on a parameter that varies in time: its decrease holds for constant
    /// values only.
    #[error("`model.parameters.{name}.time_varying`: the certificate's V depends on {name}, so it decreases along trajectories with {name} constant only; run `selftrig lyapunov` on this scenario (V then does not depend on time-varying parameters)")]
    TimeVarying {
        /// The parameter.
        name: String,
    },
}

/// `M1` of a certificate file written by `selftrig lyapunov --format json`, checked to be a
/// proved certificate (`status` `certified` and `proof.proved` true) that covers the ball of
/// radius `radius` and the box of every parameter of `problem` (its range widened to the
/// values the plant runs at, [`covered_model`]), with a `V` that does not depend on a
/// `time_varying` parameter.
pub fn certificate_m1(problem: &Problem, path: &Path, radius: f64) -> Result<f64, DesignError> {
    let fail = |reason| DesignError::Certificate { path: path.to_path_buf(), reason };
    let text = std::fs::read_to_string(path).map_err(|e| fail(CertificateProblem::Unreadable(Arc::new(e))))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| fail(CertificateProblem::NotJson(Arc::new(e))))?;
    let status = v["status"].as_str().unwrap_or("");
    if status != "certified" {
        return Err(fail(CertificateProblem::NotCertified { status: status.to_string() }));
    }
    if v["proof"]["proved"].as_bool() != Some(true) {
        return Err(fail(CertificateProblem::NotProved));
    }
    let certified = v["radius"].as_f64().ok_or_else(|| fail(CertificateProblem::NoRadius))?;
    if certified < radius {
        return Err(fail(CertificateProblem::TooSmall { certified, radius }));
    }
    certificate_covers(problem, &v).map_err(fail)?;
    v["M1"].as_f64().filter(|m| m.is_finite() && *m >= 1.0).ok_or_else(|| fail(CertificateProblem::NoM1))
}

/// The certificate `v` covers every parameter's box of `problem`, and its `V` has no term in
/// a time-varying parameter.
fn certificate_covers(problem: &Problem, v: &serde_json::Value) -> Result<(), CertificateProblem> {
    let names: Vec<&str> = v["variables"].as_array().map_or_else(Vec::new, |a| a.iter().filter_map(|n| n.as_str()).collect());
    let ranges: Vec<[f64; 2]> =
        v["parameter_ranges"].as_array().map_or_else(Vec::new, |a| a.iter().filter_map(|r| Some([r[0].as_f64()?, r[1].as_f64()?])).collect());
    for p in &covered_model(problem).parameters {
        let Some(j) = names.iter().position(|n| *n == p.name).filter(|&j| j < ranges.len()) else {
            return Err(CertificateProblem::NoParameter { name: p.name.clone() });
        };
        let certified = ranges[j];
        if !(certified[0] <= p.range[0] && p.range[1] <= certified[1]) {
            return Err(CertificateProblem::Parameter { name: p.name.clone(), certified, needed: p.range });
        }
        let depends = v["V"].as_array().is_some_and(|t| t.iter().any(|t| t["exponents"][j].as_u64().is_some_and(|e| e > 0)));
        if p.time_varying && depends {
            return Err(CertificateProblem::TimeVarying { name: p.name.clone() });
        }
    }
    Ok(())
}

/// Design values for one robust strategy of Theorem 1.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustDesign {
    /// Strategy name.
    pub name: String,
    /// `nu`.
    pub nu: [f64; 4],
    /// `L, M1, M2, wbar, delta` used, each with where it came from.
    pub constants: Constants,
    /// Left-hand side of the tuning rule (`None` without `delta`).
    pub tuning_value: Option<f64>,
    /// Whether it is at most `delta`.
    pub satisfied: Option<bool>,
    /// `r` where the tuning rule's supremum is attained (`None`: as `r -> inf`).
    pub tuning_argmax: Option<f64>,
    /// `h_min` for the largest `|x0|` of the file (10).
    pub h_min: f64,
    /// `h_mid` for the strategy's ultimate bound `b`, when given (11).
    pub h_mid: Option<f64>,
    /// `h_max` (12).
    pub h_max: f64,
    /// The smallest `nu2` that satisfies the tuning rule with this strategy's `nu0`, `nu1`,
    /// `nu3` and the constants used (`None` without `delta`, or when none does).
    pub nu2_required: Option<f64>,
    /// The delay-aware rule on `|x| <= radius` (`design --d-max`, [`DesignReport::with_delays`]);
    /// `None` unless asked for, or without `delta`.
    pub delay: Option<DelayDesign>,
}

/// The report of `selftrig design`.
#[derive(Debug, Clone)]
pub struct DesignReport {
    /// Region radius.
    pub radius: f64,
    /// The box of each parameter the bounds and estimates cover: its range, widened to the
    /// values the plant runs at (`actual`, `[sweep]`; [`covered_model`]).
    pub parameters: Vec<(String, [f64; 2])>,
    /// `L` of Lemma 1, lower estimate and rigorous upper bound.
    pub lipschitz: lipschitz::LipschitzReport,
    /// `M1` estimate.
    pub m1: Overshoot,
    /// `M1` proven by a Lyapunov certificate (`sqrt(c2/c1)`), when one was given.
    pub m1_proven: Option<f64>,
    /// `M2` estimate (`None` without disturbance).
    pub m2: Option<DisturbanceGain>,
    /// `wbar`.
    pub wbar: f64,
    /// `tau_star` of the homogeneous sampler for the file's event rule, or why not.
    pub tau_star: Result<TauStarDesign, TauStarError>,
    /// Robust strategies of Theorem 1.
    pub robust: Vec<RobustDesign>,
    /// Robust strategies skipped, with the reason.
    pub skipped: Vec<(String, String)>,
    /// The states the dynamics depend on directly, not through the input ([`drift_states`]).
    pub drift: Vec<String>,
}

/// The states that appear in the dynamics `f` themselves (a drift), in the model's order.
/// Lemma 1's bound (6) rests on `|f(x, kappa(x_k), w)| <= L (|x_k - x| + M1 |x_k| + M2 wbar)`
/// along each hold, and `L = L_{f,u} L_{kappa,x}` bounds only the change of `f` through `u`:
/// with a drift, the estimated `M1` (the continuous loop's overshoot) does not imply it (on
/// `x' = -x + u`, `u = -x`: `L = M1 = 1`, the deviation `2 |x_k| (1 - e^{-t})` exceeds
/// `|x_k| (e^t - 1)` for `t < ln 2`), so the tuning rule and `d_max` are design figures there.
pub fn drift_states(model: &Model) -> Vec<String> {
    let asts: Vec<Ast> = model.dynamics_src.iter().filter_map(|s| selftrig_expr::parse(s).ok()).collect();
    model.states.iter().filter(|x| asts.iter().any(|a| a.depends_on(x))).cloned().collect()
}

/// The largest `|x0|` of the scenario's initial conditions.
pub(crate) fn largest_x0(problem: &Problem) -> f64 {
    problem.initial_conditions.iter().map(|x| x.iter().map(|v| v * v).sum::<f64>().sqrt()).fold(0.0, f64::max)
}

/// Seeded parameter paths the estimates run when a parameter is `time_varying`.
const ESTIMATE_PATHS: usize = 4;

/// `M1` and `M2` estimates of the region: seeded states (uniform in the ball and on its
/// sphere), parameters at the corners of the box the plant runs in ([`covered_model`]) and
/// seeded interior points, and seeded paths of the `time_varying` parameters.
fn estimates(problem: &Problem, radius: f64, seed: u64) -> (Overshoot, Option<DisturbanceGain>) {
    let model = covered_model(problem);
    let n = model.states.len();
    let mut x0s = ball_points(n, 48, radius, seed);
    x0s.extend(sphere_points(n, 16, radius));
    let mut etas = range_corners(&model);
    let mut rng = SplitMix64(seed ^ 0xe7a);
    for _ in 0..4 {
        etas.push(model.parameters.iter().map(|p| p.range[0] + rng.uniform() * (p.range[1] - p.range[0])).collect());
    }
    let mut cases = estimates::constant_paths(&etas);
    cases.extend(estimates::parameter_paths(&model, problem.settings.horizon, ESTIMATE_PATHS, seed));
    let m1 = estimates::overshoot_on(&model, &problem.settings, &x0s, &cases);
    let m2 = estimates::disturbance_gain_on(&model, &problem.disturbances, &problem.settings, &cases);
    (m1, m2)
}

/// `L` of Lemma 1 over `|x| <= radius` for the box the plant runs in ([`covered_model`]),
/// its errors given the key of the expression they name.
pub fn lipschitz_of(problem: &Problem, radius: f64) -> Result<lipschitz::LipschitzReport, DesignError> {
    let model = covered_model(problem);
    let bounds = lipschitz::disturbance_bounds(&problem.disturbances);
    lipschitz::lipschitz(&model, &bounds, &lipschitz::LipschitzSettings::new(radius))
        .map_err(|source| DesignError::Lipschitz { key: features::expression_key(&model, &source), source })
}

/// The tuning rule of Theorem 1 checked for one robust strategy `u` with its constants.
fn robust_design(s: &NamedStrategy, u: &Universal, constants: Constants, x0max: f64) -> Result<RobustDesign, DesignError> {
    let (l, m1, m2, wbar) = (constants.l.value, constants.m1.value, constants.m2.value, constants.wbar.value);
    let nu = u.nu();
    let h_min = u.h_min(m1, m2, wbar, x0max);
    let (value, satisfied, argmax, nu2_required) = match constants.delta {
        Some(d) => {
            let rule = TuningRule::new(l, m1, m2, d.value, wbar).map_err(|source| DesignError::StrategyRule { strategy: s.name.clone(), source })?;
            let c = rule.check(u);
            let at = match c.argmax {
                Argmax::At(r) => Some(r),
                Argmax::AtInfinity => None,
            };
            let need = selftrig_sampler::min_nu2(&rule, nu[0], nu[1], nu[3]).map(|(s, _)| s.nu()[2]);
            (Some(c.value), Some(c.satisfied), at, need)
        }
        None => (None, None, None, None),
    };
    Ok(RobustDesign {
        name: s.name.clone(),
        nu,
        constants,
        tuning_value: value,
        satisfied,
        tuning_argmax: argmax,
        h_min,
        h_mid: s.ultimate_bound.map(|b| u.h_mid(b)),
        h_max: u.h_max(),
        nu2_required,
        delay: None,
    })
}

/// Compute the design report over the ball `|x| <= radius`. `m1_proven` is `M1` from a
/// Lyapunov certificate valid on that ball, used (labelled "proven") in the tuning rule of a
/// robust strategy whose file gives no `M1`.
pub fn report(problem: &Problem, radius: f64, seed: u64, m1_proven: Option<f64>) -> Result<DesignReport, DesignError> {
    if !(radius.is_finite() && radius > 0.0) {
        return Err(DesignError::Radius { radius });
    }
    let lip = lipschitz_of(problem, radius)?;
    let (m1, m2) = estimates(problem, radius, seed);
    let wbar = problem.disturbances.wbar();
    let tau = tau_star::design_tau_star(problem, radius);
    let x0max = largest_x0(problem);
    let computed = constants::Computed { radius, l: lip.l.upper, m1: m1.estimate(), m2: m2.as_ref().map(DisturbanceGain::estimate) };
    let mut robust = Vec::new();
    let mut skipped = Vec::new();
    for s in &problem.strategies {
        match &s.strategy {
            Strategy::SelfTriggered(SelfTrigger::Universal(u)) => {
                // A constant that would come from an unstable loop's estimate: not checked.
                match constants::robust_constants(&s.constants, &computed, m1_proven, wbar) {
                    Ok(c) => robust.push(robust_design(s, u, c, x0max)?),
                    Err(DesignError::UnstableLoop { name, radius, .. }) => skipped.push((
                        s.name.clone(),
                        format!("tuning rule not checked: {name} is unavailable (the continuous loop is not stable on |x| <= {radius}); give `{name}` in the strategy"),
                    )),
                    Err(e) => return Err(e),
                }
            }
            Strategy::SelfTriggered(SelfTrigger::Functional { .. }) => {
                skipped.push((s.name.clone(), "nu given as functions of r (Theorems 2-3): the constant tuning rule does not apply".into()))
            }
            _ => {}
        }
    }
    let parameters = covered_model(problem).parameters.iter().map(|p| (p.name.clone(), p.range)).collect();
    let drift = drift_states(&problem.model);
    Ok(DesignReport { radius, parameters, lipschitz: lip, m1, m1_proven, m2, wbar, tau_star: tau, robust, skipped, drift })
}

/// The JSON of `selftrig design` (fields in the order written: alphabetical).
#[derive(Debug, Serialize)]
pub struct DesignJson<'a> {
    #[serde(rename = "L_boxes")]
    l_boxes: usize,
    #[serde(rename = "L_converged")]
    l_converged: bool,
    #[serde(rename = "L_fu")]
    l_fu: [f64; 2],
    #[serde(rename = "L_gap")]
    l_gap: f64,
    #[serde(rename = "L_kappa_x")]
    l_kappa_x: [f64; 2],
    #[serde(rename = "L_lower")]
    l_lower: f64,
    #[serde(rename = "L_lower_at")]
    l_lower_at: &'a [f64],
    #[serde(rename = "L_lower_eta")]
    l_lower_eta: &'a [f64],
    #[serde(rename = "L_upper")]
    l_upper: f64,
    /// The simulation estimate; `null` when unavailable (`M1_unstable` says why).
    #[serde(rename = "M1")]
    m1: Option<f64>,
    #[serde(rename = "M1_eta")]
    m1_eta: &'a [f64],
    /// `estimate` (`M1` here is the simulation estimate, see `M1_proven`), or `unavailable`
    /// when the continuous loop is not stable on the region.
    #[serde(rename = "M1_kind")]
    m1_kind: &'static str,
    #[serde(rename = "M1_proven")]
    m1_proven: Option<f64>,
    #[serde(rename = "M1_runs")]
    m1_runs: usize,
    /// Runs of the continuous loop for `M1` that did not end `ok` (empty when stable).
    #[serde(rename = "M1_unstable")]
    m1_unstable: Vec<UnstableJson<'a>>,
    #[serde(rename = "M1_x0")]
    m1_x0: &'a [f64],
    /// The simulation estimate; `null` without disturbance and when unavailable.
    #[serde(rename = "M2")]
    m2: Option<f64>,
    #[serde(rename = "M2_runs")]
    m2_runs: Option<usize>,
    /// Runs of the continuous loop for `M2` that did not end `ok` (empty when stable or
    /// without disturbance).
    #[serde(rename = "M2_unstable")]
    m2_unstable: Vec<UnstableJson<'a>>,
    alpha: Option<f64>,
    /// The states the dynamics depend on directly ([`drift_states`]): Lemma 1's bound is then
    /// not implied by `L` and the estimated `M1`.
    drift: &'a [String],
    radius: f64,
    strategies: std::collections::BTreeMap<&'a str, RobustJson>,
    tau_star: Option<f64>,
    /// Where `tau_star` is attained, or why it was not computed.
    tau_star_at: TauStarAt<'a>,
    wbar: f64,
}

/// One run of [`UnstableRun`] in [`DesignJson`] (alphabetical).
#[derive(Debug, Serialize)]
pub struct UnstableJson<'a> {
    eta: &'a [f64],
    /// Why, for `zeno` and `failed`.
    reason: Option<&'a str>,
    /// `diverged`, `zeno` or `failed`.
    status: &'static str,
    /// When it stopped [s].
    t: f64,
    w: &'a [f64],
    x0: &'a [f64],
}

impl<'a> UnstableJson<'a> {
    fn of(r: &'a UnstableRun) -> Self {
        use crate::sim::Status;
        let (t, reason) = match &r.status {
            Status::Ok => (f64::NAN, None),
            Status::Diverged { t, reason } => (*t, reason.as_deref()),
            Status::Zeno { t, reason } | Status::Failed { t, reason } => (*t, Some(reason.as_str())),
        };
        UnstableJson { eta: &r.eta, reason, status: r.status.word(), t, w: &r.w, x0: &r.x0 }
    }

    fn list(runs: &'a [UnstableRun]) -> Vec<Self> {
        runs.iter().map(UnstableJson::of).collect()
    }
}

/// `tau_star_at` of [`DesignJson`].
#[derive(Debug, Serialize)]
#[serde(untagged)]
enum TauStarAt<'a> {
    At(&'a [f64]),
    #[serde(serialize_with = "serialize_display")]
    Why(&'a TauStarError),
}

fn serialize_display<S: serde::Serializer>(e: &&TauStarError, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(e)
}

/// One robust strategy of [`DesignJson`] (alphabetical; `delta` only when given).
#[derive(Debug, Serialize)]
pub struct RobustJson {
    #[serde(rename = "L")]
    l: f64,
    #[serde(rename = "L_source")]
    l_source: &'static str,
    #[serde(rename = "M1")]
    m1: f64,
    #[serde(rename = "M1_source")]
    m1_source: &'static str,
    #[serde(rename = "M2")]
    m2: f64,
    #[serde(rename = "M2_source")]
    m2_source: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    delta: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    delta_source: Option<&'static str>,
    h_max: f64,
    h_mid: Option<f64>,
    h_min: f64,
    nu: [f64; 4],
    nu2_required: Option<f64>,
    /// The delay-aware rule (only with `design --d-max`).
    #[serde(skip_serializing_if = "Option::is_none")]
    network: Option<DelayDesign>,
    satisfied: Option<bool>,
    tuning_argmax_r: Option<f64>,
    tuning_value: Option<f64>,
    wbar: f64,
    wbar_source: &'static str,
}

impl RobustDesign {
    /// Its entry in the JSON of `selftrig design`.
    pub fn json(&self) -> RobustJson {
        let c = &self.constants;
        RobustJson {
            l: c.l.value,
            l_source: c.l.source_word(),
            m1: c.m1.value,
            m1_source: c.m1.source_word(),
            m2: c.m2.value,
            m2_source: c.m2.source_word(),
            delta: c.delta.map(|d| d.value),
            delta_source: c.delta.map(|d| d.source_word()),
            h_max: self.h_max,
            h_mid: self.h_mid,
            h_min: self.h_min,
            nu: self.nu,
            nu2_required: self.nu2_required,
            network: self.delay,
            satisfied: self.satisfied,
            tuning_argmax_r: self.tuning_argmax,
            tuning_value: self.tuning_value,
            wbar: c.wbar.value,
            wbar_source: c.wbar.source_word(),
        }
    }
}

impl DesignReport {
    /// The report with the delay-aware rule of each robust strategy that has `delta`
    /// (`design --d-max, --delay D, --losses M`) for `problem`'s network (the features of its
    /// `[network]` the rule does not model are refused; the input before the first packet is
    /// modelled by its forcing, [`network::initial_forcing`]): the largest tolerated delay on
    /// `|x| <= radius`, and with `at = Some(D)` the rule at `D`.
    ///
    /// # Errors
    ///
    /// [`DesignError::Delay`], [`DesignError::Losses`] for bad bounds;
    /// [`DesignError::Unmodelled`] for a feature the rule does not model;
    /// [`DesignError::StrategyRule`] when a strategy's constants make no rule.
    pub fn with_delays(mut self, problem: &Problem, at: Option<f64>, losses: u32) -> Result<Self, DesignError> {
        check_network(at, losses)?;
        network::check_modelled(problem, at, losses)?;
        let sigma0 = network::initial_forcing(problem, &self.lipschitz, losses, self.radius)?;
        for d in &mut self.robust {
            d.delay = network::delay_design(d, self.radius, at, losses, sigma0)?;
        }
        Ok(self)
    }

    /// The JSON of `selftrig design`.
    pub fn json(&self) -> DesignJson<'_> {
        let l = &self.lipschitz;
        let (tau_star, tau_star_at, alpha) = match &self.tau_star {
            Ok(t) => (Some(t.tau_star.value), TauStarAt::At(&t.tau_star.at), Some(t.alpha)),
            Err(e) => (None, TauStarAt::Why(e), None),
        };
        DesignJson {
            l_boxes: l.l.boxes,
            l_converged: l.l.converged,
            l_fu: [l.l_fu.lower, l.l_fu.upper],
            l_gap: l.l.gap,
            l_kappa_x: [l.l_kx.lower, l.l_kx.upper],
            l_lower: l.l.lower,
            l_lower_at: &l.l.lower_at,
            l_lower_eta: &l.l.lower_eta,
            l_upper: l.l.upper,
            m1: self.m1.estimate().ok(),
            m1_eta: &self.m1.eta,
            m1_kind: if self.m1.unstable.is_empty() { "estimate" } else { "unavailable" },
            m1_proven: self.m1_proven,
            m1_runs: self.m1.runs,
            m1_unstable: UnstableJson::list(&self.m1.unstable),
            m1_x0: &self.m1.x0,
            m2: self.m2.as_ref().and_then(|m| m.estimate().ok()),
            m2_runs: self.m2.as_ref().map(|m| m.runs),
            m2_unstable: self.m2.as_ref().map_or_else(Vec::new, |m| UnstableJson::list(&m.unstable)),
            alpha,
            drift: &self.drift,
            radius: self.radius,
            strategies: self.robust.iter().map(|d| (d.name.as_str(), d.json())).collect(),
            tau_star,
            tau_star_at,
            wbar: self.wbar,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn degrees() {
        let deg = |n: &str| if n.starts_with('x') { Some(1) } else { None };
        let d = |s: &str| polynomial_degree(&selftrig_expr::parse(s).unwrap(), &deg).ok();
        assert_eq!(d("2*x1*x2*x3 + 3*x3^2 - x2"), Some(3));
        assert_eq!(d("eta*x1*x2"), Some(2));
        assert_eq!(d("(x1 + 1)^3 / 2"), Some(3));
        assert_eq!(d("sin(x1)"), None);
        assert_eq!(d("x1 / x2"), None);
        assert_eq!(d("sqrt(2) * x1"), Some(1));
    }
}
