//! Design quantities of the comparison samplers, computed from a scenario by written rules:
//! the homogeneity degree `alpha` and `tau_star` of the homogeneous sampler (Anta & Tabuada
//! 2010), and the constants `L`, `W` of the ISS-Gronwall sampler.

pub mod lipschitz;

use crate::model::{Disturbances, Model};
use crate::sampling::{ball_points, sphere_points, SplitMix64};
use crate::sim::Simulator;
use crate::strategy::EventRule;
use selftrig_expr::{Ast, BinOp};

/// Total degree of a polynomial expression, given the degree of each variable (`None` for a
/// variable not in `deg`, i.e. a constant). `None` when the expression is not a polynomial.
pub fn polynomial_degree(ast: &Ast, deg: &dyn Fn(&str) -> Option<u32>) -> Option<u32> {
    match ast {
        Ast::Num(_) => Some(0),
        Ast::Var { name, .. } => Some(deg(name).unwrap_or(0)),
        Ast::Neg(a) => polynomial_degree(a, deg),
        Ast::Binary { op, lhs, rhs } => {
            let (a, b) = (polynomial_degree(lhs, deg), polynomial_degree(rhs, deg));
            match op {
                BinOp::Add | BinOp::Sub => Some(a?.max(b?)),
                BinOp::Mul => Some(a? + b?),
                BinOp::Div => match b? {
                    0 => a,
                    _ => None,
                },
                BinOp::Pow => {
                    let e = rhs.as_num()?;
                    if e >= 0.0 && e.fract() == 0.0 && e <= 64.0 {
                        Some(a? * e as u32)
                    } else if a? == 0 {
                        Some(0)
                    } else {
                        None
                    }
                }
            }
        }
        Ast::Call { args, .. } => {
            // A function of constants is a constant; of the variables, not a polynomial.
            if args.iter().all(|a| polynomial_degree(a, deg) == Some(0)) {
                Some(0)
            } else {
                None
            }
        }
    }
}

/// The homogeneity degree `alpha` of the closed loop with held input, made homogeneous with
/// one extra variable fixed at 1: `alpha + 1` is the largest total degree, in the states, of
/// `f(x, kappa(x_k))` (inputs replaced by the control law). Errors when the model is not
/// polynomial in the states.
pub fn homogeneity_alpha(model: &Model) -> Result<f64, String> {
    let states = &model.states;
    let state_deg = |n: &str| if states.iter().any(|s| s == n) { Some(1) } else { None };
    let mut input_deg = Vec::new();
    for (u, src) in model.inputs.iter().zip(&model.controller_src) {
        let ast = selftrig_expr::parse(src).map_err(|e| format!("controller `{src}`: {e}"))?;
        let d = polynomial_degree(&ast, &state_deg)
            .ok_or_else(|| format!("the control law for {u}, `{src}`, is not polynomial in the states"))?;
        input_deg.push((u.clone(), d));
    }
    let deg = |n: &str| state_deg(n).or_else(|| input_deg.iter().find(|(u, _)| u == n).map(|(_, d)| *d));
    let mut top = 0;
    for (x, src) in states.iter().zip(&model.dynamics_src) {
        let ast = selftrig_expr::parse(src).map_err(|e| format!("dynamics `{src}`: {e}"))?;
        let d = polynomial_degree(&ast, &deg)
            .ok_or_else(|| format!("the dynamics of {x}, `{src}`, are not polynomial in the states and inputs"))?;
        top = top.max(d);
    }
    Ok(top.saturating_sub(1) as f64)
}

/// `tau_star` of the homogeneous sampler and where it is attained.
#[derive(Debug, Clone, PartialEq)]
pub struct TauStar {
    /// The value [s].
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
pub fn tau_star<S: crate::model::System>(
    sim: &Simulator<'_, S>,
    rule: &EventRule,
    alpha: f64,
    radius: f64,
    count: usize,
    cap: f64,
) -> Result<TauStar, String> {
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
        let t = sim.predict_event(rule, &xk, cap)?;
        let r2: f64 = xk.iter().map(|v| v * v).sum();
        let scaled = t * (1.0 + r2).powf(alpha / 2.0);
        best.points += 1;
        if scaled < best.value {
            best.value = scaled;
            best.at = xk;
        }
    }
    if best.points == 0 {
        return Err("no state to check".into());
    }
    Ok(best)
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
        let d = |s: &str| polynomial_degree(&selftrig_expr::parse(s).unwrap(), &deg);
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

/// Design values for one robust strategy of Theorem 1.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustDesign {
    /// Strategy name.
    pub name: String,
    /// `nu`.
    pub nu: [f64; 4],
    /// `(L, M1, M2, wbar, delta)` used, and where each came from ("file" or "computed").
    pub constants: Vec<(String, f64, &'static str)>,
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
    pub lipschitz: crate::design::lipschitz::LipschitzReport,
    /// `M1` estimate.
    pub m1: Overshoot,
    /// `M1` proven by a Lyapunov certificate (`sqrt(c2/c1)`), when one was given.
    pub m1_proven: Option<f64>,
    /// `M2` estimate and its number of runs (`None` without disturbance).
    pub m2: Option<(f64, usize)>,
    /// `wbar`.
    pub wbar: f64,
    /// `tau_star` of the homogeneous sampler for the file's event rule, or why not.
    pub tau_star: Result<(TauStar, f64, String), String>,
    /// Robust strategies of Theorem 1.
    pub robust: Vec<RobustDesign>,
    /// Robust strategies skipped, with the reason.
    pub skipped: Vec<(String, String)>,
}

/// Compute the design report over the ball `|x| <= radius`. `m1_proven` is `M1` from a
/// Lyapunov certificate valid on that ball, used (labelled "proven") in the tuning rule of a
/// robust strategy whose file gives no `M1`.
pub fn report(problem: &crate::scenario::Problem, radius: f64, seed: u64, m1_proven: Option<f64>) -> Result<DesignReport, String> {
    if !(radius.is_finite() && radius > 0.0) {
        return Err(format!("the radius must be a positive finite number, got {radius}"));
    }
    let model = &problem.model;
    let n = model.states.len();
    let bounds = crate::design::lipschitz::disturbance_bounds(&problem.disturbances);
    let lip = crate::design::lipschitz::lipschitz(model, &bounds, &crate::design::lipschitz::LipschitzSettings::new(radius)).map_err(|e| e.to_string())?;
    // M1: seeded states of the region (uniform in the ball and on its sphere), parameters at
    // the corners of the range and seeded interior points.
    let mut x0s = ball_points(n, 48, radius, seed);
    x0s.extend(sphere_points(n, 16, radius));
    let mut etas = range_corners(model);
    let mut rng = SplitMix64(seed ^ 0xe7a);
    for _ in 0..4 {
        etas.push(model.parameters.iter().map(|p| p.range[0] + rng.uniform() * (p.range[1] - p.range[0])).collect());
    }
    let m1 = overshoot(model, &problem.settings, &x0s, &etas);
    let m2 = disturbance_gain(model, &problem.disturbances, &problem.settings, &etas);
    let wbar = problem.disturbances.wbar();
    let tau = (|| {
        let s = problem
            .strategies
            .iter()
            .find(|s| matches!(s.implements, Some(EventRule::Relative { .. } | EventRule::Lebesgue { .. })))
            .ok_or("no event rule (relative or lebesgue) in the file to compare with")?;
        let rule = s.implements.clone().expect("checked");
        let alpha = homogeneity_alpha(model)?;
        let nominal = model.nominal();
        let none = Disturbances::none();
        let dist = if problem.disturbances.channels.is_empty() { &none } else { &problem.disturbances };
        let sim = Simulator { system: model, disturbances: dist, actual: &nominal, nominal: &nominal, settings: &problem.settings };
        let t = tau_star(&sim, &rule, alpha, radius, 2000, problem.settings.horizon)?;
        Ok::<_, String>((t, alpha, format!("{} ({})", rule.describe(), s.name)))
    })();
    let x0max = problem.initial_conditions.iter().map(|x| x.iter().map(|v| v * v).sum::<f64>().sqrt()).fold(0.0, f64::max);
    let mut robust = Vec::new();
    let mut skipped = Vec::new();
    for s in &problem.strategies {
        match &s.strategy {
            crate::strategy::Strategy::SelfTriggered(crate::strategy::SelfTrigger::Universal(u)) => {
                let pick = |k: &str, computed: f64| match s.constants.get(k) {
                    Some(v) => (k.to_string(), *v, "file"),
                    None => (k.to_string(), computed, "computed"),
                };
                let l = pick("L", lip.l.upper);
                let m1v = match (s.constants.get("M1"), m1_proven) {
                    (Some(v), _) => ("M1".to_string(), *v, "file"),
                    (None, Some(v)) => ("M1".to_string(), v, "proven by the Lyapunov certificate"),
                    (None, None) => ("M1".to_string(), m1.m1, "simulation estimate"),
                };
                let m2v = pick("M2", m2.map_or(0.0, |m| m.0));
                let delta = s.constants.get("delta").copied();
                let nu = u.nu();
                let h_min = u.h_min(m1v.1, m2v.1, wbar, x0max);
                let (value, satisfied, argmax, nu2_required) = match delta {
                    Some(d) => match selftrig_sampler::TuningRule::new(l.1, m1v.1, m2v.1, d, wbar) {
                        Ok(rule) => {
                            let c = rule.check(u);
                            let at = match c.argmax {
                                selftrig_sampler::Argmax::At(r) => Some(r),
                                selftrig_sampler::Argmax::AtInfinity => None,
                            };
                            let need = selftrig_sampler::min_nu2(&rule, nu[0], nu[1], nu[3]).map(|(s, _)| s.nu()[2]);
                            (Some(c.value), Some(c.satisfied), at, need)
                        }
                        Err(e) => return Err(format!("strategy `{}`: {e}", s.name)),
                    },
                    None => (None, None, None, None),
                };
                let mut constants = vec![l, m1v, m2v, ("wbar".to_string(), wbar, "file")];
                if let Some(d) = delta {
                    constants.push(("delta".to_string(), d, "file"));
                }
                robust.push(RobustDesign {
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
                });
            }
            crate::strategy::Strategy::SelfTriggered(crate::strategy::SelfTrigger::Functional { .. }) => {
                skipped.push((s.name.clone(), "nu given as functions of r (Theorems 2-3): the constant tuning rule does not apply".into()))
            }
            _ => {}
        }
    }
    Ok(DesignReport { radius, lipschitz: lip, m1, m1_proven, m2, wbar, tau_star: tau, robust, skipped })
}
