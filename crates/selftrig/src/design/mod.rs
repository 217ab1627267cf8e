//! Design quantities computed from a scenario by written rules: the constants of Lemma 1
//! and the tuning rule of each robust strategy (`selftrig design`, [`report`]), the tuning
//! of `nu` (`selftrig tune`, [`tune`]), the homogeneity degree `alpha` and `tau_star` of the
//! homogeneous sampler (Anta & Tabuada 2010, [`tau_star()`]), and the constants `L`, `W` of the
//! ISS-Gronwall sampler. Where each constant comes from is decided in [`constants`].

pub mod constants;
pub mod lipschitz;
pub mod tau_star;

pub use constants::{Constant, ConstantName, Constants, Source};
pub use tau_star::{tau_star, TauStar, TauStarDesign, TauStarError};

use crate::model::{Disturbances, Model};
use crate::sampling::{ball_points, sphere_points, SplitMix64};
use crate::scenario::{NamedStrategy, Problem, StrategyKind};
use crate::sim::Simulator;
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

/// Watches the largest `|x|` at the ends of accepted steps.
struct Peak(f64);
impl crate::sim::Observer for Peak {
    fn on_step(&mut self, _t: f64, x: &[f64]) {
        self.0 = self.0.max(x.iter().map(|v| v * v).sum::<f64>().sqrt());
    }
}

/// A simulation estimate of `M1` of Lemma 1 for the continuous loop without disturbance:
/// the largest `sup_t |xi(t)| / |xi_0|` over the given initial states and parameter vectors.
#[derive(Debug, Clone, PartialEq)]
pub struct Overshoot {
    /// The estimate.
    pub m1: f64,
    /// Where it is attained: initial state and parameters.
    pub x0: Vec<f64>,
    /// Parameters of the worst run.
    pub eta: Vec<f64>,
    /// Runs it rests on.
    pub runs: usize,
}

/// The corners of the parameter range (all `2^np` of them; the nominal values when there is
/// no parameter).
pub fn range_corners(model: &Model) -> Vec<Vec<f64>> {
    let np = model.parameters.len();
    (0..1usize << np).map(|c| (0..np).map(|j| model.parameters[j].range[(c >> j) & 1]).collect()).collect()
}

/// Estimate `M1` by simulating the continuous loop (`u = kappa(x(t))`, no disturbance) from
/// every `x0` for every parameter vector in `etas`; `|x(t)|` is read at every accepted step.
pub fn overshoot(model: &Model, settings: &crate::sim::Settings, x0s: &[Vec<f64>], etas: &[Vec<f64>]) -> Overshoot {
    let nominal = model.nominal();
    let none = Disturbances { channels: vec![crate::model::Channel { bound: 0.0, segments: Vec::new() }; model.disturbances.len()] };
    let mut best = Overshoot { m1: 1.0, x0: Vec::new(), eta: Vec::new(), runs: 0 };
    for eta in etas {
        let sim = Simulator { system: model, disturbances: &none, actual: eta, nominal: &nominal, settings };
        for x0 in x0s {
            let r0 = x0.iter().map(|v| v * v).sum::<f64>().sqrt();
            if r0 == 0.0 {
                continue;
            }
            let mut peak = Peak(r0);
            sim.run(&crate::strategy::Strategy::Continuous, x0, &mut peak);
            best.runs += 1;
            if peak.0 / r0 > best.m1 || best.x0.is_empty() {
                best.m1 = best.m1.max(peak.0 / r0);
                best.x0 = x0.clone();
                best.eta = eta.clone();
            }
        }
    }
    best
}

/// Estimated constants of the ISS-Gronwall sampler over the ball `|x| <= radius`.
#[derive(Debug, Clone, PartialEq)]
pub struct IssConstants {
    /// `L`: the largest induced 2-norm of `df_n/dx` (nominal parameters, input held at
    /// `kappa(x)`, no disturbance) found.
    pub l: f64,
    /// `W`: the largest `|f(eta, x, u, w) - f_n(x, u)|` found over the parameter range
    /// (corners included) and the disturbance bounds: model error plus disturbance.
    pub w: f64,
    /// Sampled states.
    pub samples: usize,
}

/// Estimate `L` and `W` of the ISS-Gronwall sampler by sampling the ball (a seeded uniform
/// sample, the sphere and the centre), the corners of the parameter range and the
/// disturbance bounds. These are sampled estimates, not bounds; `L` uses central differences
/// of the compiled field (step `1e-6 (1 + |x|)`).
pub fn iss_constants(model: &Model, dist: &Disturbances, radius: f64, samples: usize, seed: u64) -> IssConstants {
    use crate::model::System;
    let d = model.dims();
    let (n, m, nw, np) = (d.n, d.m, d.nw, d.np);
    let nominal = model.nominal();
    let mut pts = ball_points(n, samples, radius, seed);
    pts.extend(sphere_points(n, samples / 4 + 1, radius));
    pts.push(vec![0.0; n]);
    // Corners of the parameter range, and a few interior points.
    let mut etas = range_corners(model);
    let mut rng = SplitMix64(seed ^ 0x5eed);
    for _ in 0..4 {
        etas.push(model.parameters.iter().map(|p| p.range[0] + rng.uniform() * (p.range[1] - p.range[0])).collect());
    }
    let ws: Vec<Vec<f64>> = (0..1usize << nw)
        .map(|c| (0..nw).map(|j| if (c >> j) & 1 == 1 { dist.channels[j].bound } else { -dist.channels[j].bound }).collect())
        .collect();
    let ws = if ws.is_empty() { vec![Vec::new()] } else { ws };
    let (mut l, mut wmax) = (0.0f64, 0.0f64);
    let mut z = vec![0.0; n + m + nw + np];
    let mut zc = vec![0.0; n + np];
    let (mut f0, mut fp, mut fm) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut jac = vec![0.0; n * n];
    for x in &pts {
        zc[..n].copy_from_slice(x);
        zc[n..].copy_from_slice(&nominal);
        let mut u = vec![0.0; m];
        model.control(&zc, &mut u);
        z[..n].copy_from_slice(x);
        z[n..n + m].copy_from_slice(&u);
        z[n + m..n + m + nw].fill(0.0);
        z[n + m + nw..].copy_from_slice(&nominal);
        model.field(&z, &mut f0);
        // Jacobian in x by central differences.
        for j in 0..n {
            let hstep = 1e-6 * (1.0 + x[j].abs());
            z[j] = x[j] + hstep;
            model.field(&z, &mut fp);
            z[j] = x[j] - hstep;
            model.field(&z, &mut fm);
            z[j] = x[j];
            for i in 0..n {
                jac[i * n + j] = (fp[i] - fm[i]) / (2.0 * hstep);
            }
        }
        l = l.max(crate::linalg::sigma_max(&jac, n, n));
        for eta in &etas {
            for w in &ws {
                z[n + m..n + m + nw].copy_from_slice(w);
                z[n + m + nw..].copy_from_slice(eta);
                model.field(&z, &mut fp);
                let e: f64 = fp.iter().zip(&f0).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
                wmax = wmax.max(e);
            }
        }
    }
    IssConstants { l, w: wmax, samples: pts.len() }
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

/// A simulation estimate of `M2` of Lemma 1: the largest `sup_t |xi(t)| / wbar` of the
/// continuous loop started at the origin under each constant disturbance at a corner of the
/// bound box (every sign pattern), for every parameter vector in `etas`. `None` without
/// disturbances (`wbar = 0`).
pub fn disturbance_gain(model: &Model, dist: &Disturbances, settings: &crate::sim::Settings, etas: &[Vec<f64>]) -> Option<(f64, usize)> {
    let wbar = dist.wbar();
    if wbar == 0.0 {
        return None;
    }
    let nw = dist.channels.len();
    let nominal = model.nominal();
    let x0 = vec![0.0; model.states.len()];
    let (mut best, mut runs) = (0.0f64, 0);
    for signs in 0..1usize << nw {
        let d = Disturbances {
            channels: (0..nw)
                .map(|j| {
                    let b = dist.channels[j].bound;
                    let v = if (signs >> j) & 1 == 1 { b } else { -b };
                    crate::model::Channel { bound: b, segments: vec![crate::model::Segment { from: 0.0, to: f64::MAX, value: v }] }
                })
                .collect(),
        };
        for eta in etas {
            let sim = Simulator { system: model, disturbances: &d, actual: eta, nominal: &nominal, settings };
            let mut peak = Peak(0.0);
            sim.run(&crate::strategy::Strategy::Continuous, &x0, &mut peak);
            best = best.max(peak.0 / wbar);
            runs += 1;
        }
    }
    Some((best, runs))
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
    /// `L` of Lemma 1 could not be bounded.
    #[error(transparent)]
    Lipschitz(#[from] lipschitz::LipschitzError),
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
}

/// `M1` of a certificate file written by `selftrig lyapunov --format json`, checked to be a
/// certificate that passed its check and that covers the ball of radius `radius`.
pub fn certificate_m1(path: &Path, radius: f64) -> Result<f64, DesignError> {
    let fail = |reason| DesignError::Certificate { path: path.to_path_buf(), reason };
    let text = std::fs::read_to_string(path).map_err(|e| fail(CertificateProblem::Unreadable(Arc::new(e))))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| fail(CertificateProblem::NotJson(Arc::new(e))))?;
    let status = v["status"].as_str().unwrap_or("");
    if status != "certified" {
        return Err(fail(CertificateProblem::NotCertified { status: status.to_string() }));
    }
    let certified = v["radius"].as_f64().ok_or_else(|| fail(CertificateProblem::NoRadius))?;
    if certified < radius {
        return Err(fail(CertificateProblem::TooSmall { certified, radius }));
    }
    v["M1"].as_f64().filter(|m| m.is_finite() && *m >= 1.0).ok_or_else(|| fail(CertificateProblem::NoM1))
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
    /// `h_min` for the largest `|x0|` of the file (eqn:h_min).
    pub h_min: f64,
    /// `h_mid` for the strategy's ultimate bound `b`, when given (eqn:h_mid).
    pub h_mid: Option<f64>,
    /// `h_max` (eqn:h_max).
    pub h_max: f64,
    /// The smallest `nu2` that satisfies the tuning rule with this strategy's `nu0`, `nu1`,
    /// `nu3` and the constants used (`None` without `delta`, or when none does).
    pub nu2_required: Option<f64>,
}

/// The report of `selftrig design`.
#[derive(Debug, Clone)]
pub struct DesignReport {
    /// Region radius.
    pub radius: f64,
    /// `L` of Lemma 1, lower estimate and rigorous upper bound.
    pub lipschitz: lipschitz::LipschitzReport,
    /// `M1` estimate.
    pub m1: Overshoot,
    /// `M1` proven by a Lyapunov certificate (`sqrt(c2/c1)`), when one was given.
    pub m1_proven: Option<f64>,
    /// `M2` estimate and its number of runs (`None` without disturbance).
    pub m2: Option<(f64, usize)>,
    /// `wbar`.
    pub wbar: f64,
    /// `tau_star` of the homogeneous sampler for the file's event rule, or why not.
    pub tau_star: Result<TauStarDesign, TauStarError>,
    /// Robust strategies of Theorem 1.
    pub robust: Vec<RobustDesign>,
    /// Robust strategies skipped, with the reason.
    pub skipped: Vec<(String, String)>,
}

/// The largest `|x0|` of the scenario's initial conditions.
fn largest_x0(problem: &Problem) -> f64 {
    problem.initial_conditions.iter().map(|x| x.iter().map(|v| v * v).sum::<f64>().sqrt()).fold(0.0, f64::max)
}

/// `M1` and `M2` estimates of the region: seeded states (uniform in the ball and on its
/// sphere), parameters at the corners of the range and seeded interior points.
fn estimates(problem: &Problem, radius: f64, seed: u64) -> (Overshoot, Option<(f64, usize)>) {
    let model = &problem.model;
    let n = model.states.len();
    let mut x0s = ball_points(n, 48, radius, seed);
    x0s.extend(sphere_points(n, 16, radius));
    let mut etas = range_corners(model);
    let mut rng = SplitMix64(seed ^ 0xe7a);
    for _ in 0..4 {
        etas.push(model.parameters.iter().map(|p| p.range[0] + rng.uniform() * (p.range[1] - p.range[0])).collect());
    }
    let m1 = overshoot(model, &problem.settings, &x0s, &etas);
    let m2 = disturbance_gain(model, &problem.disturbances, &problem.settings, &etas);
    (m1, m2)
}

/// The tuning rule of Theorem 1 checked for one robust strategy `u` with its constants.
fn robust_design(s: &NamedStrategy, u: &Universal, constants: Constants, x0max: f64) -> Result<RobustDesign, DesignError> {
    let (l, m1, m2, wbar) = (constants.l.value, constants.m1.value, constants.m2.value, constants.wbar.value);
    let nu = u.nu();
    let h_min = u.h_min(m1, m2, wbar, x0max);
    let (value, satisfied, argmax, nu2_required) = match constants.delta {
        Some(d) => {
            let rule = TuningRule::new(l, m1, m2, d.value, wbar)
                .map_err(|source| DesignError::StrategyRule { strategy: s.name.clone(), source })?;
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
    })
}

/// Compute the design report over the ball `|x| <= radius`. `m1_proven` is `M1` from a
/// Lyapunov certificate valid on that ball, used (labelled "proven") in the tuning rule of a
/// robust strategy whose file gives no `M1`.
pub fn report(problem: &Problem, radius: f64, seed: u64, m1_proven: Option<f64>) -> Result<DesignReport, DesignError> {
    if !(radius.is_finite() && radius > 0.0) {
        return Err(DesignError::Radius { radius });
    }
    let bounds = lipschitz::disturbance_bounds(&problem.disturbances);
    let lip = lipschitz::lipschitz(&problem.model, &bounds, &lipschitz::LipschitzSettings::new(radius))?;
    let (m1, m2) = estimates(problem, radius, seed);
    let wbar = problem.disturbances.wbar();
    let tau = tau_star::design_tau_star(problem, radius);
    let x0max = largest_x0(problem);
    let computed = constants::Computed { radius, l: lip.l.upper, m1: m1.m1, m2: m2.map(|m| m.0) };
    let mut robust = Vec::new();
    let mut skipped = Vec::new();
    for s in &problem.strategies {
        match &s.strategy {
            Strategy::SelfTriggered(SelfTrigger::Universal(u)) => {
                let c = constants::robust_constants(&s.constants, &computed, m1_proven, wbar);
                robust.push(robust_design(s, u, c, x0max)?);
            }
            Strategy::SelfTriggered(SelfTrigger::Functional { .. }) => {
                skipped.push((s.name.clone(), "nu given as functions of r (Theorems 2-3): the constant tuning rule does not apply".into()))
            }
            _ => {}
        }
    }
    Ok(DesignReport { radius, lipschitz: lip, m1, m1_proven, m2, wbar, tau_star: tau, robust, skipped })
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
    #[serde(rename = "M1")]
    m1: f64,
    #[serde(rename = "M1_eta")]
    m1_eta: &'a [f64],
    /// Always `estimate`: `M1` here is the simulation estimate (see `M1_proven`).
    #[serde(rename = "M1_kind")]
    m1_kind: &'static str,
    #[serde(rename = "M1_proven")]
    m1_proven: Option<f64>,
    #[serde(rename = "M1_runs")]
    m1_runs: usize,
    #[serde(rename = "M1_x0")]
    m1_x0: &'a [f64],
    #[serde(rename = "M2")]
    m2: Option<f64>,
    #[serde(rename = "M2_runs")]
    m2_runs: Option<usize>,
    alpha: Option<f64>,
    radius: f64,
    strategies: std::collections::BTreeMap<&'a str, RobustJson>,
    tau_star: Option<f64>,
    /// Where `tau_star` is attained, or why it was not computed.
    tau_star_at: TauStarAt<'a>,
    wbar: f64,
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
            satisfied: self.satisfied,
            tuning_argmax_r: self.tuning_argmax,
            tuning_value: self.tuning_value,
            wbar: c.wbar.value,
            wbar_source: c.wbar.source_word(),
        }
    }
}

impl DesignReport {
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
            m1: self.m1.m1,
            m1_eta: &self.m1.eta,
            m1_kind: "estimate",
            m1_proven: self.m1_proven,
            m1_runs: self.m1.runs,
            m1_x0: &self.m1.x0,
            m2: self.m2.map(|m| m.0),
            m2_runs: self.m2.map(|m| m.1),
            alpha,
            radius: self.radius,
            strategies: self.robust.iter().map(|d| (d.name.as_str(), d.json())).collect(),
            tau_star,
            tau_star_at,
            wbar: self.wbar,
        }
    }
}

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
    /// `h_min` for the largest `|x0|` of the file (eqn:h_min).
    pub h_min: f64,
    /// `h_mid` for the strategy's ultimate bound `b`, when given (eqn:h_mid).
    pub h_mid: Option<f64>,
    /// The `[[strategy]]` table of the tuned sampler.
    pub strategy_block: String,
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

/// Choose `nu` of Theorem 1 for `delta` and `h_max` (`selftrig_sampler::tune`), with the
/// constants decided by [`constants::tune_constants`].
pub fn tune(problem: &Problem, req: &TuneRequest<'_>) -> Result<TuneReport, DesignError> {
    if !(req.delta.is_finite() && req.delta > 0.0) {
        return Err(DesignError::Delta { delta: req.delta });
    }
    if !(req.h_max.is_finite() && req.h_max > 0.0) {
        return Err(DesignError::HMax { h_max: req.h_max });
    }
    let chosen = tuned_strategy(problem, req.strategy)?;
    let proven = req.certificate.map(|c| certificate_m1(c, req.radius.unwrap_or(0.0))).transpose()?;
    let constants = constants::tune_constants(problem, chosen, &req.given, req.radius, proven)?;
    let (l, m1, m2, wbar) = (constants.l.value, constants.m1.value, constants.m2.value, constants.wbar);
    let nu0 = req.nu0.unwrap_or(0.15 * req.delta);
    let rule = TuningRule::new(l, m1, m2, req.delta, wbar)?;
    let tuned = selftrig_sampler::tune(&rule, nu0, req.h_max)?;
    let nu = tuned.sampler.nu();
    let h_min = tuned.sampler.h_min(m1, m2, wbar, largest_x0(problem));
    let h_mid = chosen.and_then(|s| s.ultimate_bound).map(|b| tuned.sampler.h_mid(b));
    let name = chosen.map_or("robust self-triggered (tuned)".to_string(), |s| s.name.clone());
    let strategy_block = format!(
        "[[strategy]]\nname = \"{name}\"\nkind = \"robust\"\nnu = [{:?}, {:?}, {:?}, {:?}]\nL = {l:?}\nM1 = {m1:?}\nM2 = {m2:?}\ndelta = {:?}\n",
        nu[0], nu[1], nu[2], nu[3], req.delta
    );
    Ok(TuneReport { constants, delta: req.delta, nu0, tuned, h_min, h_mid, strategy_block })
}
