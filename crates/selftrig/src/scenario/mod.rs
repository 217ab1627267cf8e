//! Scenario files (TOML): plain serde structs, converted once into a validated [`Problem`].
//!
//! Every error is a [`ScenarioError`] that names the file, the key (a dotted path such as
//! `strategy[2].nu[1]`) and, where it can, the line and column; for expressions the column
//! points into the expression itself.

use crate::model::{Channel, Disturbances, Model, Parameter, Segment};
use crate::sampling::{ball_points, sphere_points};
use crate::sim::ode::Tolerances;
use crate::sim::Settings;
use crate::strategy::{EventRule, SelfTrigger, Strategy};
use selftrig_expr::{ExprError, Program};
use selftrig_sampler::{Homogeneous, IssGronwall, Lebesgue, Universal};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt;
use std::ops::Range;
use toml::Spanned;

/// A scenario file that could not be read or is not valid.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioError {
    /// The file (as given by the user).
    pub file: String,
    /// The key, as a dotted path; empty for file-level errors.
    pub key: String,
    /// 1-based line and column, where known.
    pub position: Option<(usize, usize)>,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some((l, c)) = self.position {
            write!(f, ":{l}:{c}")?;
        }
        if self.key.is_empty() {
            write!(f, ": {}", self.message)
        } else {
            write!(f, ": `{}`: {}", self.key, self.message)
        }
    }
}

impl std::error::Error for ScenarioError {}

/// A named strategy of a scenario.
#[derive(Debug, Clone)]
pub struct NamedStrategy {
    /// Its `name`.
    pub name: String,
    /// Its `kind`, as written.
    pub kind: String,
    /// The strategy.
    pub strategy: Strategy,
    /// Optional design constants of a `robust` strategy (`L`, `M1`, `M2`, `delta`), kept for
    /// design and verification tools.
    pub constants: BTreeMap<String, f64>,
    /// The event rule a self-triggered implementation stands for, checked by `verify`:
    /// the rule of `model-prediction` and `isochronous`, the relative rule with the `c` of
    /// `iss-gronwall`, the optional `rule` of `homogeneous`, the rule of `event` itself.
    pub implements: Option<EventRule>,
    /// An ultimate bound `b` the trajectory should end inside (optional key `b`).
    pub ultimate_bound: Option<f64>,
}

/// A validated scenario, ready to simulate.
#[derive(Debug, Clone)]
pub struct Problem {
    /// `name`.
    pub name: String,
    /// Plant and controller.
    pub model: Model,
    /// Disturbance profiles, one per declared disturbance.
    pub disturbances: Disturbances,
    /// Simulation settings.
    pub settings: Settings,
    /// Initial conditions.
    pub initial_conditions: Vec<Vec<f64>>,
    /// Strategies, in file order.
    pub strategies: Vec<NamedStrategy>,
    /// Nominal parameter values, in parameter order.
    pub nominal: Vec<f64>,
    /// Actual parameter values, in parameter order.
    pub actual: Vec<f64>,
}

impl Problem {
    /// The simulator of this problem: its model, disturbances and settings, the plant with
    /// the actual parameters and the controller with the nominal ones.
    pub fn simulator(&self) -> crate::sim::Simulator<'_, Model> {
        crate::sim::Simulator {
            system: &self.model,
            disturbances: &self.disturbances,
            actual: &self.actual,
            nominal: &self.nominal,
            settings: &self.settings,
        }
    }
}

// ---------------------------------------------------------------- raw serde structs

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    name: Option<Spanned<String>>,
    model: Spanned<RawModel>,
    controller: Spanned<RawController>,
    #[serde(default)]
    disturbances: BTreeMap<String, Spanned<RawDisturbance>>,
    simulation: Spanned<RawSimulation>,
    initial_conditions: Spanned<RawInitial>,
    #[serde(default)]
    strategy: Vec<Spanned<RawStrategy>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawModel {
    states: Spanned<Vec<Spanned<String>>>,
    inputs: Spanned<Vec<Spanned<String>>>,
    #[serde(default)]
    disturbances: Option<Spanned<Vec<Spanned<String>>>>,
    dynamics: Spanned<Vec<Spanned<String>>>,
    #[serde(default)]
    parameters: BTreeMap<String, Spanned<RawParameter>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawParameter {
    nominal: Spanned<f64>,
    actual: Option<Spanned<f64>>,
    range: Option<Spanned<Vec<f64>>>,
    #[serde(default)]
    time_varying: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawController {
    law: Spanned<Vec<Spanned<String>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDisturbance {
    bound: Spanned<f64>,
    #[serde(default)]
    profile: Vec<Spanned<RawSegment>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSegment {
    from: f64,
    to: f64,
    value: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSimulation {
    horizon: Spanned<f64>,
    state_weight: Option<Spanned<f64>>,
    input_weight: Option<Spanned<f64>>,
    rtol: Option<Spanned<f64>>,
    atol: Option<Spanned<f64>>,
    divergence_bound: Option<Spanned<f64>>,
    zeno_floor: Option<Spanned<f64>>,
    max_updates: Option<Spanned<i64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawInitial {
    points: Option<Spanned<Vec<Spanned<Vec<f64>>>>>,
    sphere: Option<Spanned<RawSphere>>,
    ball: Option<Spanned<RawBall>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSphere {
    radius: f64,
    count: i64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBall {
    radius: f64,
    count: i64,
    #[serde(default)]
    seed: u64,
}

#[derive(Deserialize, Clone)]
#[serde(untagged)]
enum NumOrExpr {
    Num(f64),
    Expr(String),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStrategy {
    name: Option<Spanned<String>>,
    kind: Spanned<String>,
    period: Option<Spanned<f64>>,
    rule: Option<Spanned<String>>,
    c: Option<Spanned<f64>>,
    delta: Option<Spanned<f64>>,
    gamma: Option<Spanned<String>>,
    nu: Option<Spanned<Vec<Spanned<NumOrExpr>>>>,
    #[serde(rename = "L")]
    l: Option<Spanned<f64>>,
    #[serde(rename = "M1")]
    m1: Option<Spanned<f64>>,
    #[serde(rename = "M2")]
    m2: Option<Spanned<f64>>,
    max_interval: Option<Spanned<f64>>,
    tau_star: Option<Spanned<f64>>,
    alpha: Option<Spanned<f64>>,
    #[serde(rename = "W")]
    w: Option<Spanned<f64>>,
    p: Option<Spanned<i64>>,
    b: Option<Spanned<f64>>,
}

// ---------------------------------------------------------------- conversion

/// Context for errors: file name and source text.
struct Ctx<'a> {
    file: &'a str,
    src: &'a str,
}

impl Ctx<'_> {
    fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.src.len());
        let before = &self.src[..offset];
        let line = before.matches('\n').count() + 1;
        let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        (line, col)
    }
    fn err(&self, key: impl Into<String>, span: Option<Range<usize>>, message: impl Into<String>) -> ScenarioError {
        ScenarioError {
            file: self.file.to_string(),
            key: key.into(),
            position: span.map(|s| self.line_col(s.start)),
            message: message.into(),
        }
    }
    /// An expression error: position inside the string literal at `span`.
    fn expr_err(&self, key: &str, span: Range<usize>, src: &str, e: &ExprError) -> ScenarioError {
        // The literal starts with a quote; without escapes, column = start + 1 + position.
        let raw = self.src.get(span.clone()).unwrap_or("");
        let exact = raw.len() >= 2 && raw[1..raw.len() - 1] == *src;
        let mut err = self.err(key, Some(span.clone()), "");
        if exact {
            let (l, c) = self.line_col(span.start);
            err.position = Some((l, c + 1 + e.position));
        }
        err.message = format!("{e} in `{src}`\n    {}", e.caret(src).replace('\n', "\n    "));
        err
    }
}

fn positive(ctx: &Ctx, key: &str, v: &Spanned<f64>) -> Result<f64, ScenarioError> {
    let x = *v.get_ref();
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(ctx.err(key, Some(v.span()), format!("must be a positive finite number, got {x}")))
    }
}

fn nonneg(ctx: &Ctx, key: &str, v: &Spanned<f64>) -> Result<f64, ScenarioError> {
    let x = *v.get_ref();
    if x.is_finite() && x >= 0.0 {
        Ok(x)
    } else {
        Err(ctx.err(key, Some(v.span()), format!("must be a non-negative finite number, got {x}")))
    }
}

/// Names that expressions reserve: the functions of `selftrig-expr` (with their aliases
/// `log` and `pow`) and the constant `pi`.
fn reserved(name: &str) -> bool {
    selftrig_expr::Func::from_name(name).is_some() || matches!(name, "log" | "pow" | "pi")
}

fn check_names(ctx: &Ctx, key: &str, names: &Spanned<Vec<Spanned<String>>>, seen: &mut Vec<String>) -> Result<Vec<String>, ScenarioError> {
    let mut out = Vec::new();
    for (i, n) in names.get_ref().iter().enumerate() {
        let s = n.get_ref();
        let k = format!("{key}[{i}]");
        let valid = s.chars().next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
            && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !valid {
            return Err(ctx.err(k, Some(n.span()), format!("`{s}` is not a valid name (letters, digits, `_`; not starting with a digit)")));
        }
        if reserved(s) {
            return Err(ctx.err(k, Some(n.span()), format!("`{s}` is a function or constant name and cannot be a variable")));
        }
        if seen.contains(s) {
            return Err(ctx.err(k, Some(n.span()), format!("the name `{s}` is declared twice")));
        }
        seen.push(s.clone());
        out.push(s.clone());
    }
    Ok(out)
}

fn compile(ctx: &Ctx, key: &str, e: &Spanned<String>, vars: &[String], what: &str) -> Result<Program, ScenarioError> {
    let refs: Vec<&str> = vars.iter().map(String::as_str).collect();
    let src = e.get_ref();
    let ast = selftrig_expr::parse(src).map_err(|err| ctx.expr_err(key, e.span(), src, &err))?;
    ast.compile(&refs).map_err(|err| {
        let mut se = ctx.expr_err(key, e.span(), src, &err);
        se.message = format!("{}\n    {what} may use: {}", se.message, vars.join(", "));
        se
    })
}

/// Parse and validate a scenario from its text; `file` names it in errors.
pub fn from_str(src: &str, file: &str) -> Result<Problem, ScenarioError> {
    let ctx = Ctx { file, src };
    let raw: RawScenario = toml::from_str(src).map_err(|e| {
        let mut err = ctx.err("", e.span(), e.message().trim().to_string());
        if err.position.is_none() {
            err.message = e.to_string();
        }
        err
    })?;
    convert(&ctx, raw)
}

/// Read, parse and validate a scenario file.
pub fn load(path: &std::path::Path) -> Result<Problem, ScenarioError> {
    let file = path.display().to_string();
    let src = std::fs::read_to_string(path).map_err(|e| ScenarioError {
        file: file.clone(),
        key: String::new(),
        position: None,
        message: format!("cannot read the file: {e}"),
    })?;
    from_str(&src, &file)
}

fn convert(ctx: &Ctx, raw: RawScenario) -> Result<Problem, ScenarioError> {
    let name = raw.name.as_ref().map_or_else(|| "scenario".to_string(), |n| n.get_ref().clone());
    let rm = raw.model.get_ref();

    // --- names
    let mut seen = Vec::new();
    let states = check_names(ctx, "model.states", &rm.states, &mut seen)?;
    if states.is_empty() {
        return Err(ctx.err("model.states", Some(rm.states.span()), "at least one state is needed"));
    }
    let inputs = check_names(ctx, "model.inputs", &rm.inputs, &mut seen)?;
    let disturbances = match &rm.disturbances {
        Some(d) => check_names(ctx, "model.disturbances", d, &mut seen)?,
        None => Vec::new(),
    };
    let mut parameters = Vec::new();
    for (pname, p) in &rm.parameters {
        let key = format!("model.parameters.{pname}");
        let valid = pname.chars().next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
            && pname.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !valid || reserved(pname) {
            return Err(ctx.err(key, Some(p.span()), format!("`{pname}` is not a valid parameter name")));
        }
        if seen.contains(pname) {
            return Err(ctx.err(key, Some(p.span()), format!("the name `{pname}` is declared twice")));
        }
        seen.push(pname.clone());
        let rp = p.get_ref();
        let nominal = *rp.nominal.get_ref();
        if !nominal.is_finite() {
            return Err(ctx.err(format!("{key}.nominal"), Some(rp.nominal.span()), "must be finite"));
        }
        let actual = match &rp.actual {
            Some(a) if !a.get_ref().is_finite() => {
                return Err(ctx.err(format!("{key}.actual"), Some(a.span()), "must be finite"))
            }
            Some(a) => *a.get_ref(),
            None => nominal,
        };
        let range = match &rp.range {
            None => [nominal.min(actual), nominal.max(actual)],
            Some(r) => {
                let v = r.get_ref();
                if v.len() != 2 || !(v[0].is_finite() && v[1].is_finite()) || v[0] > v[1] {
                    return Err(ctx.err(
                        format!("{key}.range"),
                        Some(r.span()),
                        format!("must be two finite numbers [lo, hi] with lo <= hi, got {v:?}"),
                    ));
                }
                if !(v[0] <= nominal && nominal <= v[1]) {
                    return Err(ctx.err(
                        format!("{key}.range"),
                        Some(r.span()),
                        format!("the range [{}, {}] does not contain the nominal value {nominal}", v[0], v[1]),
                    ));
                }
                [v[0], v[1]]
            }
        };
        parameters.push(Parameter { name: pname.clone(), nominal, actual, range, time_varying: rp.time_varying });
    }
    let pnames: Vec<String> = parameters.iter().map(|p| p.name.clone()).collect();

    // --- dynamics and controller
    let dyn_list = rm.dynamics.get_ref();
    if dyn_list.len() != states.len() {
        return Err(ctx.err(
            "model.dynamics",
            Some(rm.dynamics.span()),
            format!("expected {} expressions (one per state), got {}", states.len(), dyn_list.len()),
        ));
    }
    let field_vars: Vec<String> =
        states.iter().chain(&inputs).chain(&disturbances).chain(&pnames).cloned().collect();
    let mut dynamics = Vec::new();
    for (i, e) in dyn_list.iter().enumerate() {
        dynamics.push(compile(ctx, &format!("model.dynamics[{i}]"), e, &field_vars, "the dynamics")?);
    }
    let rc = raw.controller.get_ref();
    let law = rc.law.get_ref();
    if law.len() != inputs.len() {
        return Err(ctx.err(
            "controller.law",
            Some(rc.law.span()),
            format!("expected {} expressions (one per input), got {}", inputs.len(), law.len()),
        ));
    }
    let control_vars: Vec<String> = states.iter().chain(&pnames).cloned().collect();
    let mut controller = Vec::new();
    for (i, e) in law.iter().enumerate() {
        controller.push(compile(ctx, &format!("controller.law[{i}]"), e, &control_vars, "the control law")?);
    }
    let model = Model {
        states: states.clone(),
        inputs,
        disturbances: disturbances.clone(),
        parameters,
        dynamics,
        controller,
        dynamics_src: dyn_list.iter().map(|s| s.get_ref().clone()).collect(),
        controller_src: law.iter().map(|s| s.get_ref().clone()).collect(),
    };

    // --- disturbances
    for (dname, d) in &raw.disturbances {
        if !disturbances.contains(dname) {
            return Err(ctx.err(
                format!("disturbances.{dname}"),
                Some(d.span()),
                format!("`{dname}` is not declared in model.disturbances ({})", disturbances.join(", ")),
            ));
        }
    }
    let mut channels = Vec::new();
    for dname in &disturbances {
        let key = format!("disturbances.{dname}");
        let ch = match raw.disturbances.get(dname) {
            None => Channel { bound: 0.0, segments: Vec::new() },
            Some(d) => {
                let rd = d.get_ref();
                let bound = nonneg(ctx, &format!("{key}.bound"), &rd.bound)?;
                let mut segments: Vec<Segment> = Vec::new();
                for (i, s) in rd.profile.iter().enumerate() {
                    let k = format!("{key}.profile[{i}]");
                    let r = s.get_ref();
                    if !(r.from.is_finite() && r.to.is_finite() && r.value.is_finite()) || r.from >= r.to {
                        return Err(ctx.err(k, Some(s.span()), format!("needs finite from < to and a finite value (from = {}, to = {})", r.from, r.to)));
                    }
                    if r.value.abs() > bound {
                        return Err(ctx.err(k, Some(s.span()), format!("|value| = {} exceeds the declared bound {bound}", r.value.abs())));
                    }
                    if let Some(o) = segments.iter().find(|o| r.from < o.to && o.from < r.to) {
                        return Err(ctx.err(k, Some(s.span()), format!("[{}, {}) overlaps [{}, {})", r.from, r.to, o.from, o.to)));
                    }
                    segments.push(Segment { from: r.from, to: r.to, value: r.value });
                }
                segments.sort_by(|a, b| a.from.total_cmp(&b.from));
                Channel { bound, segments }
            }
        };
        channels.push(ch);
    }
    let disturbances = Disturbances { channels };

    // --- simulation settings
    let rs = raw.simulation.get_ref();
    let horizon = positive(ctx, "simulation.horizon", &rs.horizon)?;
    let opt_pos = |k: &str, v: &Option<Spanned<f64>>, d: f64| v.as_ref().map_or(Ok(d), |v| positive(ctx, k, v));
    let opt_nonneg = |k: &str, v: &Option<Spanned<f64>>, d: f64| v.as_ref().map_or(Ok(d), |v| nonneg(ctx, k, v));
    let defaults = Settings::default();
    let max_updates = match &rs.max_updates {
        None => defaults.max_updates,
        Some(v) if *v.get_ref() >= 1 => *v.get_ref() as u64,
        Some(v) => return Err(ctx.err("simulation.max_updates", Some(v.span()), "must be at least 1")),
    };
    let settings = Settings {
        horizon,
        state_weight: opt_nonneg("simulation.state_weight", &rs.state_weight, 1.0)?,
        input_weight: opt_nonneg("simulation.input_weight", &rs.input_weight, 1.0)?,
        tolerances: Tolerances {
            rtol: opt_pos("simulation.rtol", &rs.rtol, defaults.tolerances.rtol)?,
            atol: opt_pos("simulation.atol", &rs.atol, defaults.tolerances.atol)?,
        },
        divergence_bound: opt_pos("simulation.divergence_bound", &rs.divergence_bound, defaults.divergence_bound)?,
        zeno_floor: opt_pos("simulation.zeno_floor", &rs.zeno_floor, defaults.zeno_floor)?,
        max_updates,
    };

    // --- initial conditions
    let n = states.len();
    let ri = raw.initial_conditions.get_ref();
    let mut initial_conditions = Vec::new();
    if let Some(pts) = &ri.points {
        for (i, p) in pts.get_ref().iter().enumerate() {
            let key = format!("initial_conditions.points[{i}]");
            if p.get_ref().len() != n {
                return Err(ctx.err(key, Some(p.span()), format!("has {} components, the model has {n} states ({})", p.get_ref().len(), states.join(", "))));
            }
            if p.get_ref().iter().any(|v| !v.is_finite()) {
                return Err(ctx.err(key, Some(p.span()), "components must be finite"));
            }
            initial_conditions.push(p.get_ref().clone());
        }
    }
    if let Some(s) = &ri.sphere {
        let r = s.get_ref();
        if !(r.radius.is_finite() && r.radius > 0.0) || r.count < 1 {
            return Err(ctx.err("initial_conditions.sphere", Some(s.span()), "needs radius > 0 and count >= 1"));
        }
        initial_conditions.extend(sphere_points(n, r.count as usize, r.radius));
    }
    if let Some(b) = &ri.ball {
        let r = b.get_ref();
        if !(r.radius.is_finite() && r.radius > 0.0) || r.count < 1 {
            return Err(ctx.err("initial_conditions.ball", Some(b.span()), "needs radius > 0 and count >= 1"));
        }
        initial_conditions.extend(ball_points(n, r.count as usize, r.radius, r.seed));
    }
    if initial_conditions.is_empty() {
        return Err(ctx.err("initial_conditions", Some(raw.initial_conditions.span()), "give `points`, `sphere` or `ball`"));
    }

    // --- strategies
    if raw.strategy.is_empty() {
        return Err(ctx.err("strategy", None, "at least one [[strategy]] is needed"));
    }
    let gamma_vars: Vec<String> =
        states.iter().cloned().chain(states.iter().map(|s| format!("{s}_k"))).chain(pnames.iter().cloned()).collect();
    let nu_vars: Vec<String> = std::iter::once("r".to_string()).chain(pnames.iter().cloned()).collect();
    let mut strategies: Vec<NamedStrategy> = Vec::new();
    for (i, s) in raw.strategy.iter().enumerate() {
        let env = StrategyEnv { gamma_vars: &gamma_vars, nu_vars: &nu_vars, wbar: disturbances.wbar(), model: &model, horizon: settings.horizon };
        let ns = convert_strategy(ctx, i, s, &env)?;
        if let Some(prev) = strategies.iter().find(|p| p.name == ns.name) {
            let span = s.get_ref().name.as_ref().map(|n| n.span()).unwrap_or(s.span());
            return Err(ctx.err(format!("strategy[{i}].name"), Some(span), format!("the name `{}` is used twice", prev.name)));
        }
        strategies.push(ns);
    }
    let (nominal, actual) = (model.nominal(), model.actual());
    Ok(Problem { name, model, disturbances, settings, initial_conditions, strategies, nominal, actual })
}

/// The event rule of an `event` or `model-prediction` strategy.
fn event_rule(ctx: &Ctx, base: &str, s: &Spanned<RawStrategy>, gamma_vars: &[String]) -> Result<EventRule, ScenarioError> {
    let r = s.get_ref();
    let key = |k: &str| format!("{base}.{k}");
    let need = |k: &str| ctx.err(key(k), Some(s.span()), format!("kind `{}` needs the key `{k}`", r.kind.get_ref()));
    let rule = r.rule.as_ref().ok_or_else(|| need("rule"))?;
    let not_for = |k: &str, span: Option<Range<usize>>| -> Result<(), ScenarioError> {
        match span {
            Some(sp) => Err(ctx.err(key(k), Some(sp), format!("the key `{k}` does not apply to rule `{}`", rule.get_ref()))),
            None => Ok(()),
        }
    };
    let (cs, ds, gs) = (r.c.as_ref().map(|v| v.span()), r.delta.as_ref().map(|v| v.span()), r.gamma.as_ref().map(|v| v.span()));
    Ok(match rule.get_ref().as_str() {
        "relative" => {
            not_for("delta", ds)?;
            not_for("gamma", gs)?;
            EventRule::Relative { c: positive(ctx, &key("c"), r.c.as_ref().ok_or_else(|| need("c"))?)? }
        }
        "lebesgue" => {
            not_for("c", cs)?;
            not_for("gamma", gs)?;
            EventRule::Lebesgue { delta: positive(ctx, &key("delta"), r.delta.as_ref().ok_or_else(|| need("delta"))?)? }
        }
        "custom" => {
            not_for("c", cs)?;
            not_for("delta", ds)?;
            let g = r.gamma.as_ref().ok_or_else(|| need("gamma"))?;
            let gamma = compile(ctx, &key("gamma"), g, gamma_vars, "gamma")?;
            EventRule::Custom { gamma, source: g.get_ref().clone() }
        }
        other => {
            return Err(ctx.err(key("rule"), Some(rule.span()), format!("unknown rule `{other}`; expected relative, lebesgue or custom")))
        }
    })
}

/// The keys each kind accepts, besides `name` and `kind`.
const KIND_KEYS: &[(&str, &[&str])] = &[
    ("continuous", &[]),
    ("periodic", &["period"]),
    ("event", &["rule", "c", "delta", "gamma"]),
    ("robust", &["nu", "L", "M1", "M2", "delta"]),
    ("lebesgue-stc", &["L", "M1", "M2", "delta"]),
    ("model-prediction", &["rule", "c", "delta", "gamma", "max_interval"]),
    ("homogeneous", &["tau_star", "alpha", "rule", "c", "delta"]),
    ("iss-gronwall", &["L", "c", "W"]),
    ("isochronous", &["rule", "c", "delta", "p", "max_interval"]),
];

/// What converting a strategy needs from the rest of the file.
struct StrategyEnv<'a> {
    /// Variables of `gamma`: `[states | states_k | parameters]`.
    gamma_vars: &'a [String],
    /// Variables of `nu` expressions: `[r | parameters]`.
    nu_vars: &'a [String],
    wbar: f64,
    model: &'a Model,
    horizon: f64,
}

fn convert_strategy(ctx: &Ctx, i: usize, s: &Spanned<RawStrategy>, env: &StrategyEnv) -> Result<NamedStrategy, ScenarioError> {
    let StrategyEnv { gamma_vars, nu_vars, wbar, model, horizon } = *env;
    let r = s.get_ref();
    let base = format!("strategy[{i}]");
    let kind = r.kind.get_ref().clone();
    let Some((_, allowed)) = KIND_KEYS.iter().find(|(k, _)| *k == kind) else {
        let kinds: Vec<&str> = KIND_KEYS.iter().map(|(k, _)| *k).collect();
        return Err(ctx.err(format!("{base}.kind"), Some(r.kind.span()), format!("unknown kind `{kind}`; expected one of {}", kinds.join(", "))));
    };
    let present: [(&str, Option<Range<usize>>); 15] = [
        ("b", r.b.as_ref().map(|v| v.span())),
        ("period", r.period.as_ref().map(|v| v.span())),
        ("rule", r.rule.as_ref().map(|v| v.span())),
        ("c", r.c.as_ref().map(|v| v.span())),
        ("delta", r.delta.as_ref().map(|v| v.span())),
        ("gamma", r.gamma.as_ref().map(|v| v.span())),
        ("nu", r.nu.as_ref().map(|v| v.span())),
        ("L", r.l.as_ref().map(|v| v.span())),
        ("M1", r.m1.as_ref().map(|v| v.span())),
        ("M2", r.m2.as_ref().map(|v| v.span())),
        ("max_interval", r.max_interval.as_ref().map(|v| v.span())),
        ("tau_star", r.tau_star.as_ref().map(|v| v.span())),
        ("alpha", r.alpha.as_ref().map(|v| v.span())),
        ("W", r.w.as_ref().map(|v| v.span())),
        ("p", r.p.as_ref().map(|v| v.span())),
    ];
    for (k, span) in present.iter().cloned() {
        if let Some(span) = span {
            if !allowed.contains(&k) && k != "b" {
                return Err(ctx.err(format!("{base}.{k}"), Some(span), format!("the key `{k}` does not apply to kind `{kind}` (it takes: {})", if allowed.is_empty() { "no other keys".to_string() } else { allowed.join(", ") })));
            }
        }
    }
    let need = |k: &str| ctx.err(format!("{base}.{k}"), Some(s.span()), format!("kind `{kind}` needs the key `{k}`"));
    let key = |k: &str| format!("{base}.{k}");
    let mut constants = BTreeMap::new();
    let mut implements = None;
    let ultimate_bound = match &r.b {
        Some(v) => Some(positive(ctx, &key("b"), v)?),
        None => None,
    };
    let strategy = match kind.as_str() {
        "continuous" => Strategy::Continuous,
        "periodic" => Strategy::Periodic { period: positive(ctx, &key("period"), r.period.as_ref().ok_or_else(|| need("period"))?)? },
        "event" => {
            let rule = event_rule(ctx, &base, s, gamma_vars)?;
            implements = Some(rule.clone());
            Strategy::Event(rule)
        }
        "model-prediction" => {
            let max_interval = match &r.max_interval {
                Some(v) => positive(ctx, &key("max_interval"), v)?,
                None => f64::INFINITY,
            };
            let rule = event_rule(ctx, &base, s, gamma_vars)?;
            implements = Some(rule.clone());
            Strategy::ModelPrediction { rule, max_interval }
        }
        "isochronous" => {
            let rule = event_rule(ctx, &base, s, gamma_vars)?;
            let iso_rule = match &rule {
                EventRule::Relative { c } => crate::strategy::isochronous::Rule::Relative { c: *c },
                EventRule::Lebesgue { delta } => crate::strategy::isochronous::Rule::Lebesgue { delta: *delta },
                EventRule::Custom { .. } => {
                    return Err(ctx.err(key("rule"), r.rule.as_ref().map(|v| v.span()), "the isochronous bound needs rule = \"relative\" or \"lebesgue\""))
                }
            };
            let mut settings = crate::strategy::isochronous::IsochronousSettings::default();
            if let Some(p) = &r.p {
                let v = *p.get_ref();
                if !(2..=4).contains(&v) {
                    return Err(ctx.err(key("p"), Some(p.span()), format!("the order p must be 2, 3 or 4, got {v}")));
                }
                settings.p = v as usize;
            }
            settings.max_interval = match &r.max_interval {
                Some(v) => positive(ctx, &key("max_interval"), v)?,
                None => horizon,
            };
            let iso = crate::strategy::isochronous::Isochronous::new(model, iso_rule, &settings)
                .map_err(|e| ctx.err(base.clone(), Some(s.span()), format!("the isochronous bound cannot be built: {e}")))?;
            implements = Some(rule);
            Strategy::SelfTriggered(SelfTrigger::Isochronous(Box::new(iso)))
        }
        "homogeneous" => {
            let tau = positive(ctx, &key("tau_star"), r.tau_star.as_ref().ok_or_else(|| need("tau_star"))?)?;
            let alpha = nonneg(ctx, &key("alpha"), r.alpha.as_ref().ok_or_else(|| need("alpha"))?)?;
            let h = Homogeneous::new(tau, alpha).map_err(|e| ctx.err(base.clone(), Some(s.span()), e.to_string()))?;
            if r.rule.is_some() {
                implements = Some(event_rule(ctx, &base, s, gamma_vars)?);
            } else if let Some(k) = [("c", &r.c), ("delta", &r.delta)].iter().find(|(_, v)| v.is_some()) {
                return Err(ctx.err(key(k.0), k.1.as_ref().map(|v| v.span()), "give `rule` with it (the event rule the sampler implements)"));
            }
            Strategy::SelfTriggered(SelfTrigger::Homogeneous(h))
        }
        "iss-gronwall" => {
            let l = positive(ctx, &key("L"), r.l.as_ref().ok_or_else(|| need("L"))?)?;
            let c = positive(ctx, &key("c"), r.c.as_ref().ok_or_else(|| need("c"))?)?;
            let w = nonneg(ctx, &key("W"), r.w.as_ref().ok_or_else(|| need("W"))?)?;
            let g = IssGronwall::new(l, c, w).map_err(|e| ctx.err(base.clone(), Some(s.span()), e.to_string()))?;
            implements = Some(EventRule::Relative { c });
            Strategy::SelfTriggered(SelfTrigger::IssGronwall(g))
        }
        "robust" => {
            for (k, v) in [("L", &r.l), ("M1", &r.m1), ("delta", &r.delta)] {
                if let Some(v) = v {
                    constants.insert(k.to_string(), positive(ctx, &key(k), v)?);
                }
            }
            if let Some(v) = &r.m2 {
                constants.insert("M2".to_string(), nonneg(ctx, &key("M2"), v)?);
            }
            let nu = r.nu.as_ref().ok_or_else(|| need("nu"))?;
            let list = nu.get_ref();
            if list.len() != 4 {
                return Err(ctx.err(key("nu"), Some(nu.span()), format!("expected 4 values [nu0, nu1, nu2, nu3], got {}", list.len())));
            }
            if list.iter().all(|v| matches!(v.get_ref(), NumOrExpr::Num(_))) {
                let mut v = [0.0; 4];
                for (j, x) in list.iter().enumerate() {
                    if let NumOrExpr::Num(x) = x.get_ref() {
                        v[j] = *x;
                    }
                }
                let u = Universal::new(v).map_err(|e| {
                    let j = ["nu0", "nu1", "nu2", "nu3"].iter().position(|n| *n == e.name()).unwrap_or(0);
                    ctx.err(format!("{base}.nu[{j}]"), Some(list[j].span()), e.to_string())
                })?;
                Strategy::SelfTriggered(SelfTrigger::Universal(u))
            } else {
                if model.parameters.iter().any(|p| p.name == "r") {
                    return Err(ctx.err(key("nu"), Some(nu.span()), "a parameter is named `r`, which in `nu` expressions means r = |x_k|: rename the parameter"));
                }
                let mut progs = Vec::new();
                let mut srcs = Vec::new();
                for (j, x) in list.iter().enumerate() {
                    let text = match x.get_ref() {
                        NumOrExpr::Num(v) => format!("{v:?}"),
                        NumOrExpr::Expr(e) => e.clone(),
                    };
                    let sp = Spanned::new(x.span(), text.clone());
                    progs.push(compile(ctx, &format!("{base}.nu[{j}]"), &sp, nu_vars, "nu expressions")?);
                    srcs.push(text);
                }
                let nu: [Program; 4] = progs.try_into().expect("four programs");
                let source: [String; 4] = srcs.try_into().expect("four sources");
                Strategy::SelfTriggered(SelfTrigger::Functional { nu: Box::new(nu), source })
            }
        }
        "lebesgue-stc" => {
            let l = positive(ctx, &key("L"), r.l.as_ref().ok_or_else(|| need("L"))?)?;
            let m1 = positive(ctx, &key("M1"), r.m1.as_ref().ok_or_else(|| need("M1"))?)?;
            let delta = positive(ctx, &key("delta"), r.delta.as_ref().ok_or_else(|| need("delta"))?)?;
            let m2 = match &r.m2 {
                Some(v) => nonneg(ctx, &key("M2"), v)?,
                None if wbar > 0.0 => {
                    return Err(ctx.err(key("M2"), Some(s.span()), format!("the disturbances have wbar = {wbar}: give `M2`")))
                }
                None => 0.0,
            };
            let lb = Lebesgue::new(l, m1, m2, delta, wbar).map_err(|e| ctx.err(base.clone(), Some(s.span()), e.to_string()))?;
            for (k, v) in [("L", l), ("M1", m1), ("M2", m2), ("delta", delta)] {
                constants.insert(k.to_string(), v);
            }
            Strategy::SelfTriggered(SelfTrigger::Lebesgue(lb))
        }
        _ => unreachable!("kind checked above"),
    };
    let name = r.name.as_ref().map_or_else(|| kind.clone(), |n| n.get_ref().clone());
    if name.trim().is_empty() {
        return Err(ctx.err(key("name"), r.name.as_ref().map(|n| n.span()), "must not be empty"));
    }
    Ok(NamedStrategy { name, kind, strategy, constants, implements, ultimate_bound })
}
