//! What a generated file computes, language-free: the controller and one strategy's sampler
//! or rule as [`Linear`] programs, constants and tables (the emitters print it, [`super::eval`]
//! evaluates it in either precision).

use selftrig_expr::{Linear, Operand, Program, Step};
use selftrig_sampler::Universal;

use super::CodegenError;
use crate::scenario::{NamedStrategy, Problem, StrategyKind};
use crate::strategy::{EventRule, NuFn, SelfTrigger, Strategy};

/// Everything an emitter prints.
#[derive(Debug, Clone)]
pub struct Plan {
    /// State names, in order.
    pub states: Vec<String>,
    /// Input names, in order.
    pub inputs: Vec<String>,
    /// `kappa_j` over `x` (the parameters bound to their nominal values).
    pub control: Vec<Linear>,
    /// The interval after a sample, for the self-triggered kinds and `periodic`.
    pub sampler: Option<Sampler>,
    /// The rule checked on the processor (`event`, `petc`, `dynamic`).
    pub rule: Option<Rule>,
}

/// A sampler `h(x_k)`, `r = |x_k|` (the sums of squares in state order, as the library).
#[derive(Debug, Clone)]
pub enum Sampler {
    /// `periodic`: the period.
    Periodic(f64),
    /// Theorem 1 (9): `log1p(nu0 / (nu2 |r| + nu3)) * (1 / nu1)`.
    Universal {
        /// `nu0 .. nu3`.
        nu: [f64; 4],
        /// `1 / nu1`, rounded once as the library does.
        inv_nu1: f64,
    },
    /// Proposition 1 (7): `log1p(delta / (M1 |r| + M2 wbar)) * (1 / L)`, infinite where the
    /// denominator is 0.
    Lebesgue {
        /// `M1`.
        m1: f64,
        /// `M2 wbar`.
        offset: f64,
        /// `delta`.
        delta: f64,
        /// `1 / L`.
        inv_l: f64,
    },
    /// Anta & Tabuada 2010: `tau_star pow(1 + r^2, -alpha/2)`.
    Homogeneous {
        /// `tau_star`.
        tau_star: f64,
        /// `-0.5 alpha`.
        exponent: f64,
    },
    /// Theorems 2-3 (14), (16): `log1p(nu0(r) / (nu2(r) + nu3(r))) * (1 / nu1(r))`, NaN where
    /// the coefficients are refused.
    Functional(Box<[Nu; 4]>),
    /// The largest `tau_lo` of the boxes holding `x_k` (the first listed among equal ones),
    /// else the fallback over `r`.
    Region {
        /// Boxes: lower corner, upper corner, `tau_lo`, in table order.
        boxes: Vec<(Vec<f64>, Vec<f64>, f64)>,
        /// The fallback `h(r)`.
        fallback: Linear,
    },
}

/// One `nu_i(r)`.
#[derive(Debug, Clone)]
pub enum Nu {
    /// An expression over `r`.
    Expr(Linear),
    /// A piecewise-linear table: knots, values.
    Table(Vec<f64>, Vec<f64>),
}

/// A rule `g(x, x_k)` and when it fires.
#[derive(Debug, Clone)]
pub struct Rule {
    /// `g`.
    pub g: RuleValue,
    /// When it fires.
    pub mode: RuleMode,
}

/// `g(x, x_k)` as the library's point check computes it.
#[derive(Debug, Clone)]
pub enum RuleValue {
    /// `|x_k - x|^2 k - |x|^2` with `k = (1/c)^2` (`c > 1`), or `|x_k - x|^2 - c^2 |x|^2`.
    Relative {
        /// `c`.
        c: f64,
    },
    /// `|x_k - x|^2 k - 1` with `k = (1/delta)^2` (`delta > 1`), or `|x_k - x|^2 - delta^2`.
    Lebesgue {
        /// `delta`.
        delta: f64,
    },
    /// An expression over `[x | x_k]`.
    Custom(Linear),
    /// `z' S z`, `z = [x; x_k]`, `S` the scaled symmetric part (row-major, `2n x 2n`).
    Quadratic(Vec<f64>),
}

/// When a rule fires.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RuleMode {
    /// `event`: `g >= 0`.
    Event,
    /// `petc`: `g > 0` at the checks `t_k + i period`, an update at the latest after
    /// `heartbeat` periods.
    Petc {
        /// The checking period.
        period: f64,
        /// `kbar`.
        heartbeat: u64,
    },
    /// `dynamic` (Girard 2015): `eta' = -lambda eta + g`, fires when `eta / theta + g <= 0`.
    Dynamic {
        /// `lambda`.
        lambda: f64,
        /// `theta`.
        theta: f64,
        /// `eta(0)`.
        eta0: f64,
    },
}

/// `p` with input `i >= from` replaced by the constant `values[i - from]` (the nominal
/// parameters): the same operations on the same values.
fn bind(p: &Program, from: usize, values: &[f64]) -> Linear {
    let mut l = p.linear();
    let sub = |o: Operand| match o {
        Operand::Input(i) if i >= from => Operand::Const(values[i - from]),
        o => o,
    };
    for s in &mut l.steps {
        *s = match *s {
            Step::Add(a, b) => Step::Add(sub(a), sub(b)),
            Step::Sub(a, b) => Step::Sub(sub(a), sub(b)),
            Step::Mul(a, b) => Step::Mul(sub(a), sub(b)),
            Step::Div(a, b) => Step::Div(sub(a), sub(b)),
            Step::Neg(a) => Step::Neg(sub(a)),
            Step::Pow(a, b) => Step::Pow(sub(a), sub(b)),
            Step::Call(f, a) => Step::Call(f, sub(a)),
            Step::Call2(f, a, b) => Step::Call2(f, sub(a), sub(b)),
        };
    }
    l.result = sub(l.result);
    l
}

impl Plan {
    /// The plan of strategy `s` of `p`; kinds that need the model online are refused.
    pub fn new(p: &Problem, s: &NamedStrategy) -> Result<Plan, CodegenError> {
        let (n, nominal) = (p.model.states.len(), &p.nominal);
        let control = p.model.controller.iter().map(|k| bind(k, n, nominal)).collect();
        let (sampler, rule) = match &s.strategy {
            Strategy::Periodic { period } => (Some(Sampler::Periodic(*period)), None),
            Strategy::SelfTriggered(t) => (Some(sampler(s, t, nominal)?), None),
            Strategy::Event(r) => (None, Some(Rule { g: rule_value(r, n, nominal), mode: RuleMode::Event })),
            Strategy::Petc { period, heartbeat, rule } => {
                let mode = RuleMode::Petc { period: *period, heartbeat: *heartbeat };
                (None, Some(Rule { g: rule_value(rule, n, nominal), mode }))
            }
            Strategy::Dynamic(d) => {
                let mode = RuleMode::Dynamic { lambda: d.lambda, theta: d.theta, eta0: d.eta0 };
                (None, Some(Rule { g: RuleValue::Custom(bind(&d.g, 2 * n, nominal)), mode }))
            }
            Strategy::Continuous | Strategy::ModelPrediction { .. } => return Err(refused(s)),
        };
        Ok(Plan { states: p.model.states.clone(), inputs: p.model.inputs.clone(), control, sampler, rule })
    }
}

/// Why a kind cannot run on the processor without the model.
fn refused(s: &NamedStrategy) -> CodegenError {
    let why = match s.kind {
        StrategyKind::Continuous => "it recomputes u = kappa(x(t)) at every instant: there is no sampler",
        StrategyKind::ModelPrediction => "it needs the plant's model online: it integrates the nominal model from every sample to predict the event",
        StrategyKind::Isochronous => "it needs the plant's model online: it evaluates Lie derivatives of the homogenised nominal loop at every sample",
        _ => "it needs the plant's model online: it evaluates the nominal vector field f_n(x_k, kappa(x_k)) at every sample",
    };
    CodegenError::Refused { strategy: s.name.clone(), kind: s.kind.name(), why }
}

fn sampler(s: &NamedStrategy, t: &SelfTrigger, nominal: &[f64]) -> Result<Sampler, CodegenError> {
    Ok(match t {
        SelfTrigger::Universal(u) => universal(u),
        SelfTrigger::Lebesgue(l) => Sampler::Lebesgue { m1: l.m1(), offset: l.m2() * l.wbar(), delta: l.delta(), inv_l: 1.0 / l.l() },
        SelfTrigger::Homogeneous(h) => Sampler::Homogeneous { tau_star: h.tau_star(), exponent: -0.5 * h.alpha() },
        SelfTrigger::Functional { nu, .. } => {
            let one = |f: &NuFn| match f {
                NuFn::Expr(p) => Nu::Expr(bind(p, 1, nominal)),
                NuFn::Table(t) => Nu::Table(t.knots().0.to_vec(), t.knots().1.to_vec()),
            };
            Sampler::Functional(Box::new([one(&nu[0]), one(&nu[1]), one(&nu[2]), one(&nu[3])]))
        }
        SelfTrigger::RegionTable(r) => Sampler::Region {
            boxes: r.table.regions.iter().map(|b| (b.lower.clone(), b.upper.clone(), b.tau_lo)).collect(),
            fallback: bind(r.fallback(), 1, nominal),
        },
        SelfTrigger::IssGronwall(_) | SelfTrigger::Isochronous(_) => return Err(refused(s)),
    })
}

fn universal(u: &Universal) -> Sampler {
    let nu = u.nu();
    Sampler::Universal { nu, inv_nu1: 1.0 / nu[1] }
}

fn rule_value(r: &EventRule, n: usize, nominal: &[f64]) -> RuleValue {
    match r {
        EventRule::Relative { c } => RuleValue::Relative { c: *c },
        EventRule::Lebesgue { delta } => RuleValue::Lebesgue { delta: *delta },
        EventRule::Custom { gamma, .. } => RuleValue::Custom(bind(gamma, 2 * n, nominal)),
        EventRule::Quadratic(q) => {
            let d = 2 * q.states();
            RuleValue::Quadratic((0..d * d).map(|k| q.scaled(k / d, k % d)).collect())
        }
    }
}
