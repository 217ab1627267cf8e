//! Raw scenario -> validated [`Problem`]: one function per section of the file and one per
//! strategy kind. Checks run in file order, so the first error reported is the first in the
//! file's structure.

use super::error::Ctx;
use super::files::Files;
use super::raw::{NumOrExpr, RawController, RawDisturbance, RawInitial, RawModel, RawParameter, RawRegion, RawScenario, RawSimulation, RawStrategy};
use super::sweep::{sweep, SweepEnv};
use super::{
    NamedStrategy, Problem, ScenarioError, StrategyConstants, StrategyKind, Warning, DEFAULT_MAX_INITIAL_CONDITIONS, MAX_INITIAL_CONDITIONS,
    MAX_INITIAL_NUMBERS, MAX_PARAMETERS, MAX_STRATEGIES,
};
use crate::model::{Channel, Disturbances, Model, Parameter, Segment};
use crate::seeded::{ball_points, sphere_points};
use crate::sim::ode::Tolerances;
use crate::sim::Settings;
use crate::strategy::isochronous::{Isochronous, IsochronousSettings, Rule as IsoRule};
use crate::strategy::region::{Region, RegionTable, RegionTrigger, MAX_REGIONS, MAX_TABLE_BYTES};
use crate::strategy::{DynamicRule, EventRule, NuFn, NuTable, Quadratic, SelfTrigger, Strategy};
use selftrig_expr::Program;
use selftrig_sampler::{Homogeneous, IssGronwall, Lebesgue, Universal};
use std::collections::BTreeMap;
use std::ops::Range;
use std::sync::Arc;
use toml::Spanned;

// ---------------------------------------------------------------- values and names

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

/// An identifier of the expressions (letters of any script, digits and `_`, not starting
/// with a digit): the one rule of `selftrig_expr`.
fn valid_name(s: &str) -> bool {
    selftrig_expr::is_identifier(s)
}

/// What a valid name is, for messages.
const NAME_RULE: &str = "a letter (of any script, such as `θ`) or `_`, then letters, digits or `_`";

fn check_names(ctx: &Ctx, key: &str, names: &Spanned<Vec<Spanned<String>>>, seen: &mut Vec<String>) -> Result<Vec<String>, ScenarioError> {
    let mut out = Vec::new();
    for (i, n) in names.get_ref().iter().enumerate() {
        let s = n.get_ref();
        let k = format!("{key}[{i}]");
        if !valid_name(s) {
            return Err(ctx.err(k, Some(n.span()), format!("`{}` is not a valid name ({NAME_RULE})", selftrig_expr::excerpt(s))));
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

/// One expression per name of `names`, compiled over `vars`; `key` is the list's key.
fn expressions(
    ctx: &Ctx,
    key: &str,
    list: &Spanned<Vec<Spanned<String>>>,
    per: (&str, usize),
    vars: &[String],
    what: &str,
) -> Result<Vec<Program>, ScenarioError> {
    let exprs = list.get_ref();
    if exprs.len() != per.1 {
        return Err(ctx.err(key, Some(list.span()), format!("expected {} expressions (one per {}), got {}", per.1, per.0, exprs.len())));
    }
    exprs.iter().enumerate().map(|(i, e)| compile(ctx, &format!("{key}[{i}]"), e, vars, what)).collect()
}

// ---------------------------------------------------------------- sections

/// The whole file, section by section, in the order the checks run; `files` reads the files
/// the scenario names (a region table's `table`), and keeps them for [`Problem::files`].
pub(super) fn convert(ctx: &Ctx, raw: RawScenario, files: Files) -> Result<Problem, ScenarioError> {
    let name = raw.name.as_ref().map_or_else(|| "scenario".to_string(), |n| n.get_ref().clone());
    let model = model(ctx, raw.model.get_ref(), raw.controller.get_ref())?;
    let disturbances = disturbances(ctx, &raw.disturbances, &model.disturbances)?;
    let mut warnings = Vec::new();
    let settings = simulation(ctx, raw.simulation.get_ref(), &mut warnings)?;
    let initial_conditions = initial_conditions(ctx, &raw.initial_conditions, &model.states)?;
    let ic_limit = raw.initial_conditions.get_ref().max_count.as_ref().map_or(DEFAULT_MAX_INITIAL_CONDITIONS, |m| *m.get_ref() as u64);
    let sweep_env = SweepEnv { model: &model, initial_conditions: initial_conditions.len(), ic_limit };
    let sweep = sweep(ctx, raw.sweep.as_ref(), &sweep_env, &mut warnings)?;
    let env = StrategyEnv::new(&model, disturbances.wbar(), settings.horizon, &files);
    let strategies = strategies(ctx, &raw.strategy, &env)?;
    let files = files.into_read();
    let network = super::network::network(ctx, raw.network.as_ref(), model.inputs.len(), settings.horizon)?;
    let (nominal, actual) = (model.nominal(), model.actual());
    let source = ctx.src.to_string();
    Ok(Problem { name, model, disturbances, settings, initial_conditions, strategies, nominal, actual, warnings, sweep, source, files, network })
}

/// `[model]` and `[controller]`: names, parameters, dynamics and the control law.
fn model(ctx: &Ctx, rm: &RawModel, rc: &RawController) -> Result<Model, ScenarioError> {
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
    let parameters = parameters(ctx, &rm.parameters, &mut seen)?;
    let pnames: Vec<String> = parameters.iter().map(|p| p.name.clone()).collect();
    let field_vars: Vec<String> = states.iter().chain(&inputs).chain(&disturbances).chain(&pnames).cloned().collect();
    let dynamics = expressions(ctx, "model.dynamics", &rm.dynamics, ("state", states.len()), &field_vars, "the dynamics")?;
    let control_vars: Vec<String> = states.iter().chain(&pnames).cloned().collect();
    let controller = expressions(ctx, "controller.law", &rc.law, ("input", inputs.len()), &control_vars, "the control law")?;
    Ok(Model {
        states,
        inputs,
        disturbances,
        parameters,
        dynamics,
        controller,
        dynamics_src: rm.dynamics.get_ref().iter().map(|s| s.get_ref().clone()).collect(),
        controller_src: rc.law.get_ref().iter().map(|s| s.get_ref().clone()).collect(),
    })
}

/// `[model.parameters]`, in name order; `seen` holds the names declared so far.
fn parameters(ctx: &Ctx, raw: &BTreeMap<String, Spanned<RawParameter>>, seen: &mut Vec<String>) -> Result<Vec<Parameter>, ScenarioError> {
    let mut out = Vec::new();
    for (pname, p) in raw {
        let key = format!("model.parameters.{pname}");
        if !valid_name(pname) {
            return Err(ctx.err(key, Some(p.span()), format!("`{}` is not a valid parameter name ({NAME_RULE})", selftrig_expr::excerpt(pname))));
        }
        if reserved(pname) {
            return Err(ctx.err(key, Some(p.span()), format!("`{pname}` is a function or constant name and cannot be a parameter")));
        }
        if out.len() == MAX_PARAMETERS {
            return Err(ctx.err(
                key,
                Some(p.span()),
                format!("more than {MAX_PARAMETERS} parameters (design and verify simulate every corner of the parameter range, 2^n of them)"),
            ));
        }
        if seen.contains(pname) {
            return Err(ctx.err(key, Some(p.span()), format!("the name `{pname}` is declared twice")));
        }
        seen.push(pname.clone());
        out.push(parameter(ctx, &key, pname, p.get_ref())?);
    }
    Ok(out)
}

fn parameter(ctx: &Ctx, key: &str, name: &str, rp: &RawParameter) -> Result<Parameter, ScenarioError> {
    let nominal = *rp.nominal.get_ref();
    if !nominal.is_finite() {
        return Err(ctx.err(format!("{key}.nominal"), Some(rp.nominal.span()), "must be finite"));
    }
    let actual = match &rp.actual {
        Some(a) if !a.get_ref().is_finite() => return Err(ctx.err(format!("{key}.actual"), Some(a.span()), "must be finite")),
        Some(a) => *a.get_ref(),
        None => nominal,
    };
    let range = match &rp.range {
        None => [nominal.min(actual), nominal.max(actual)],
        Some(r) => {
            let v = r.get_ref();
            if v.len() != 2 || !(v[0].is_finite() && v[1].is_finite()) || v[0] > v[1] {
                return Err(ctx.err(format!("{key}.range"), Some(r.span()), format!("must be two finite numbers [lo, hi] with lo <= hi, got {v:?}")));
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
    Ok(Parameter { name: name.to_string(), nominal, actual, range, time_varying: rp.time_varying })
}

/// `[disturbances.NAME]`: one channel per declared disturbance (zero when not given).
fn disturbances(ctx: &Ctx, raw: &BTreeMap<String, Spanned<RawDisturbance>>, declared: &[String]) -> Result<Disturbances, ScenarioError> {
    for (dname, d) in raw {
        if !declared.contains(dname) {
            return Err(ctx.err(
                format!("disturbances.{dname}"),
                Some(d.span()),
                format!("`{dname}` is not declared in model.disturbances ({})", declared.join(", ")),
            ));
        }
    }
    let channels = declared
        .iter()
        .map(|dname| match raw.get(dname) {
            None => Ok(Channel { bound: 0.0, segments: Vec::new() }),
            Some(d) => channel(ctx, &format!("disturbances.{dname}"), d.get_ref()),
        })
        .collect::<Result<_, _>>()?;
    Ok(Disturbances { channels })
}

fn channel(ctx: &Ctx, key: &str, rd: &RawDisturbance) -> Result<Channel, ScenarioError> {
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
    Ok(Channel { bound, segments })
}

/// `[simulation]`, with the defaults of [`Settings`]; loose tolerances add a warning.
fn simulation(ctx: &Ctx, rs: &RawSimulation, warnings: &mut Vec<Warning>) -> Result<Settings, ScenarioError> {
    let horizon = positive(ctx, "simulation.horizon", &rs.horizon)?;
    let opt_pos = |k: &str, v: &Option<Spanned<f64>>, d: f64| v.as_ref().map_or(Ok(d), |v| positive(ctx, k, v));
    let opt_nonneg = |k: &str, v: &Option<Spanned<f64>>, d: f64| v.as_ref().map_or(Ok(d), |v| nonneg(ctx, k, v));
    let defaults = Settings::default();
    let count = |key: &str, v: &Option<Spanned<i64>>, d: u64| match v {
        None => Ok(d),
        Some(v) if *v.get_ref() >= 1 => Ok(*v.get_ref() as u64),
        Some(v) => Err(ctx.err(key, Some(v.span()), "must be at least 1")),
    };
    Ok(Settings {
        horizon,
        state_weight: opt_nonneg("simulation.state_weight", &rs.state_weight, 1.0)?,
        input_weight: opt_nonneg("simulation.input_weight", &rs.input_weight, 1.0)?,
        tolerances: tolerances(ctx, rs, warnings)?,
        divergence_bound: opt_pos("simulation.divergence_bound", &rs.divergence_bound, defaults.divergence_bound)?,
        zeno_floor: opt_pos("simulation.zeno_floor", &rs.zeno_floor, defaults.zeno_floor)?,
        max_updates: count("simulation.max_updates", &rs.max_updates, defaults.max_updates)?,
        max_steps: count("simulation.max_steps", &rs.max_steps, defaults.max_steps)?,
    })
}

/// The smallest `rtol` accepted: the error estimate of a step is a difference of stage sums,
/// each rounded at about `1.1e-16` relative, so below some hundred units of rounding the
/// estimate is noise and the step size collapses (or never settles).
pub(super) const MIN_RTOL: f64 = 1e-14;

/// `simulation.rtol` in `[1e-14, 1)` and `simulation.atol` a normal positive double (a
/// subnormal or zero `atol` cannot be honoured: `atol + rtol |y|` is then 0 or inexact at a
/// zero component); above [`crate::scenario::LOOSE_TOLERANCE`] either adds a warning.
fn tolerances(ctx: &Ctx, rs: &RawSimulation, warnings: &mut Vec<Warning>) -> Result<Tolerances, ScenarioError> {
    let d = Tolerances::default();
    let mut get = |key: &str, v: &Option<Spanned<f64>>, default: f64, ok: &dyn Fn(f64) -> Option<String>| -> Result<f64, ScenarioError> {
        let Some(v) = v else { return Ok(default) };
        let x = positive(ctx, key, v)?;
        if let Some(why) = ok(x) {
            return Err(ctx.err(key, Some(v.span()), why));
        }
        if x > crate::scenario::LOOSE_TOLERANCE {
            let e = ctx.err(key, Some(v.span()), "");
            warnings.push(Warning::LooseTolerance { file: e.file, position: e.position, key: key.to_string(), value: x });
        }
        Ok(x)
    };
    let rtol = get("simulation.rtol", &rs.rtol, d.rtol, &|x| {
        if x < MIN_RTOL {
            Some(format!("{x:e} is below {MIN_RTOL:e}, finer than double precision can honour (rounding is 1.1e-16 relative)"))
        } else if x >= 1.0 {
            Some(format!("{x} allows errors as large as the state itself; give a value below 1 (1e-6 to 1e-10 is usual)"))
        } else {
            None
        }
    })?;
    let atol = get("simulation.atol", &rs.atol, d.atol, &|x| {
        (x < f64::MIN_POSITIVE).then(|| format!("{x:e} is below the smallest normal double {:e}: give 1e-300 or more", f64::MIN_POSITIVE))
    })?;
    Ok(Tolerances { rtol, atol })
}

/// `[initial_conditions]`: the points, then the sphere, then the ball, at most `max_count`
/// of them (checked before any point is made).
fn initial_conditions(ctx: &Ctx, raw: &Spanned<RawInitial>, states: &[String]) -> Result<Vec<Vec<f64>>, ScenarioError> {
    let n = states.len();
    let ri = raw.get_ref();
    check_count(ctx, raw, n)?;
    let mut out = Vec::new();
    if let Some(pts) = &ri.points {
        for (i, p) in pts.get_ref().iter().enumerate() {
            let key = format!("initial_conditions.points[{i}]");
            if p.get_ref().len() != n {
                return Err(ctx.err(key, Some(p.span()), format!("has {} components, the model has {n} states ({})", p.get_ref().len(), states.join(", "))));
            }
            if p.get_ref().iter().any(|v| !v.is_finite()) {
                return Err(ctx.err(key, Some(p.span()), "components must be finite"));
            }
            out.push(p.get_ref().clone());
        }
    }
    if let Some(s) = &ri.sphere {
        let r = s.get_ref();
        out.extend(sphere_points(n, r.count as usize, r.radius));
    }
    if let Some(b) = &ri.ball {
        let r = b.get_ref();
        out.extend(ball_points(n, r.count as usize, r.radius, r.seed));
    }
    if out.is_empty() {
        return Err(ctx.err("initial_conditions", Some(raw.span()), "give `points`, `sphere` or `ball`"));
    }
    Ok(out)
}

/// The radii and counts of `sphere` and `ball`, and their total against `max_count` and
/// [`MAX_INITIAL_NUMBERS`].
fn check_count(ctx: &Ctx, raw: &Spanned<RawInitial>, n: usize) -> Result<(), ScenarioError> {
    let ri = raw.get_ref();
    let limit = match &ri.max_count {
        None => DEFAULT_MAX_INITIAL_CONDITIONS,
        Some(m) if (1..=MAX_INITIAL_CONDITIONS as i64).contains(m.get_ref()) => *m.get_ref() as u64,
        Some(m) => {
            let msg = format!("must be an integer from 1 to {MAX_INITIAL_CONDITIONS}, got {}", m.get_ref());
            return Err(ctx.err("initial_conditions.max_count", Some(m.span()), msg));
        }
    };
    let mut total = ri.points.as_ref().map_or(0, |p| p.get_ref().len() as u64);
    let sets = [
        ("sphere", ri.sphere.as_ref().map(|s| (s.span(), s.get_ref().radius, s.get_ref().count))),
        ("ball", ri.ball.as_ref().map(|b| (b.span(), b.get_ref().radius, b.get_ref().count))),
    ];
    for (name, set) in sets {
        let Some((span, radius, count)) = set else { continue };
        let key = format!("initial_conditions.{name}");
        if !(radius.is_finite() && radius > 0.0) || count < 1 {
            return Err(ctx.err(key, Some(span), format!("needs radius > 0 and count >= 1 (radius = {radius}, count = {count})")));
        }
        total = total.saturating_add(count as u64);
        if total > limit {
            let raise = if limit < MAX_INITIAL_CONDITIONS {
                format!("; `max_count = N` in [initial_conditions] raises the limit, up to {MAX_INITIAL_CONDITIONS}")
            } else {
                String::new()
            };
            return Err(ctx.err(format!("{key}.count"), Some(span), format!("{total} initial conditions in all, more than the limit of {limit}{raise}")));
        }
    }
    if total > limit {
        let p = ri.points.as_ref().expect("only points remain");
        return Err(ctx.err("initial_conditions.points", Some(p.span()), format!("{total} initial conditions, more than the limit of {limit}")));
    }
    let numbers = total.saturating_mul(n as u64);
    if numbers > MAX_INITIAL_NUMBERS {
        let msg = format!("{total} initial conditions of {n} states are {numbers} numbers, more than the limit of {MAX_INITIAL_NUMBERS}");
        return Err(ctx.err("initial_conditions", Some(raw.span()), msg));
    }
    Ok(())
}

// ---------------------------------------------------------------- strategies

/// What converting a strategy needs from the rest of the file.
struct StrategyEnv<'a> {
    /// Variables of `gamma`: `[states | states_k | parameters]`.
    gamma_vars: Vec<String>,
    /// Variables of `nu` expressions: `[r | parameters]`.
    nu_vars: Vec<String>,
    wbar: f64,
    model: &'a Model,
    horizon: f64,
    /// The files the scenario names.
    files: &'a Files<'a>,
}

impl<'a> StrategyEnv<'a> {
    fn new(model: &'a Model, wbar: f64, horizon: f64, files: &'a Files<'a>) -> Self {
        let pnames: Vec<String> = model.parameters.iter().map(|p| p.name.clone()).collect();
        let states = &model.states;
        let gamma_vars = states.iter().cloned().chain(states.iter().map(|s| format!("{s}_k"))).chain(pnames.iter().cloned()).collect();
        let nu_vars = std::iter::once("r".to_string()).chain(pnames).collect();
        StrategyEnv { gamma_vars, nu_vars, wbar, model, horizon, files }
    }
}

/// `[[strategy]]` tables, in file order, with distinct names.
fn strategies(ctx: &Ctx, raw: &[Spanned<RawStrategy>], env: &StrategyEnv) -> Result<Vec<NamedStrategy>, ScenarioError> {
    if raw.is_empty() {
        return Err(ctx.err("strategy", None, "at least one [[strategy]] is needed"));
    }
    if raw.len() > MAX_STRATEGIES {
        let s = &raw[MAX_STRATEGIES];
        return Err(ctx.err(
            format!("strategy[{MAX_STRATEGIES}]"),
            Some(s.span()),
            format!("{} strategies, more than the limit of {MAX_STRATEGIES}", raw.len()),
        ));
    }
    let mut out: Vec<NamedStrategy> = Vec::new();
    for (i, s) in raw.iter().enumerate() {
        let ns = strategy(ctx, i, s, env)?;
        if let Some(prev) = out.iter().find(|p| p.name == ns.name) {
            let span = s.get_ref().name.as_ref().map(|n| n.span()).unwrap_or(s.span());
            return Err(ctx.err(format!("strategy[{i}].name"), Some(span), format!("the name `{}` is used twice", prev.name)));
        }
        out.push(ns);
    }
    Ok(out)
}

/// One strategy table being converted: where it is and what it says.
struct Entry<'a> {
    ctx: &'a Ctx<'a>,
    /// `strategy[i]`.
    base: String,
    s: &'a Spanned<RawStrategy>,
    kind: StrategyKind,
    env: &'a StrategyEnv<'a>,
}

impl<'a> Entry<'a> {
    fn r(&self) -> &'a RawStrategy {
        self.s.get_ref()
    }
    fn key(&self, k: &str) -> String {
        format!("{}.{k}", self.base)
    }
    /// An error on the whole table.
    fn err(&self, message: impl std::fmt::Display) -> ScenarioError {
        self.ctx.err(self.base.clone(), Some(self.s.span()), message)
    }
    fn need(&self, k: &str) -> ScenarioError {
        self.ctx.err(self.key(k), Some(self.s.span()), format!("kind `{}` needs the key `{k}`", self.kind))
    }
    fn required<T>(&self, k: &str, v: &'a Option<Spanned<T>>) -> Result<&'a Spanned<T>, ScenarioError> {
        v.as_ref().ok_or_else(|| self.need(k))
    }
    fn positive(&self, k: &str, v: &'a Option<Spanned<f64>>) -> Result<f64, ScenarioError> {
        positive(self.ctx, &self.key(k), self.required(k, v)?)
    }
    fn nonneg(&self, k: &str, v: &'a Option<Spanned<f64>>) -> Result<f64, ScenarioError> {
        nonneg(self.ctx, &self.key(k), self.required(k, v)?)
    }
    fn optional_positive(&self, k: &str, v: &'a Option<Spanned<f64>>) -> Result<Option<f64>, ScenarioError> {
        v.as_ref().map(|v| positive(self.ctx, &self.key(k), v)).transpose()
    }
}

/// What a kind's conversion gives besides the name.
struct Converted {
    strategy: Strategy,
    implements: Option<EventRule>,
    constants: StrategyConstants,
}

impl Converted {
    fn plain(strategy: Strategy) -> Self {
        Converted { strategy, implements: None, constants: StrategyConstants::default() }
    }
}

fn strategy(ctx: &Ctx, i: usize, s: &Spanned<RawStrategy>, env: &StrategyEnv) -> Result<NamedStrategy, ScenarioError> {
    let r = s.get_ref();
    let base = format!("strategy[{i}]");
    let kind: StrategyKind = r.kind.get_ref().parse().map_err(|e: super::kinds::UnknownKind| ctx.err(format!("{base}.kind"), Some(r.kind.span()), e))?;
    let allowed = kind.keys();
    for (k, span) in r.present_keys() {
        if let Some(span) = span {
            if !allowed.contains(&k) && k != "b" {
                let takes = if allowed.is_empty() { "no other keys".to_string() } else { allowed.join(", ") };
                return Err(ctx.err(format!("{base}.{k}"), Some(span), format!("the key `{k}` does not apply to kind `{kind}` (it takes: {takes})")));
            }
        }
    }
    let e = Entry { ctx, base, s, kind, env };
    let ultimate_bound = e.optional_positive("b", &r.b)?;
    let c = match kind {
        StrategyKind::Continuous => Converted::plain(Strategy::Continuous),
        StrategyKind::Periodic => Converted::plain(Strategy::Periodic { period: e.positive("period", &r.period)? }),
        StrategyKind::Event => event(&e)?,
        StrategyKind::Petc => petc(&e)?,
        StrategyKind::Dynamic => dynamic(&e)?,
        StrategyKind::ModelPrediction => model_prediction(&e)?,
        StrategyKind::Isochronous => isochronous(&e)?,
        StrategyKind::Homogeneous => homogeneous(&e)?,
        StrategyKind::IssGronwall => iss_gronwall(&e)?,
        StrategyKind::Robust => robust(&e)?,
        StrategyKind::LebesgueStc => lebesgue_stc(&e)?,
        StrategyKind::RegionTable => region_table(&e)?,
    };
    let name = r.name.as_ref().map_or_else(|| kind.to_string(), |n| n.get_ref().clone());
    if name.trim().is_empty() {
        return Err(ctx.err(e.key("name"), r.name.as_ref().map(|n| n.span()), "must not be empty"));
    }
    Ok(NamedStrategy { name, kind, strategy: c.strategy, constants: c.constants, implements: c.implements, ultimate_bound })
}

/// The event rule of a strategy (`rule` with its `c`, `delta`, `gamma` or `Q`; `quadratic`
/// only for the kinds that take `Q`, `event` and `petc`).
fn event_rule(e: &Entry) -> Result<EventRule, ScenarioError> {
    let r = e.r();
    let rule = e.required("rule", &r.rule)?;
    let not_for = |k: &str, span: Option<Range<usize>>| -> Result<(), ScenarioError> {
        match span {
            Some(sp) => Err(e.ctx.err(e.key(k), Some(sp), format!("the key `{k}` does not apply to rule `{}`", rule.get_ref()))),
            None => Ok(()),
        }
    };
    let (cs, ds, gs) = (r.c.as_ref().map(|v| v.span()), r.delta.as_ref().map(|v| v.span()), r.gamma.as_ref().map(|v| v.span()));
    let qs = r.q.as_ref().map(|v| v.span());
    let quadratic_ok = e.kind.keys().contains(&"Q");
    Ok(match rule.get_ref().as_str() {
        "relative" => {
            not_for("delta", ds)?;
            not_for("gamma", gs)?;
            not_for("Q", qs)?;
            EventRule::Relative { c: e.positive("c", &r.c)? }
        }
        "lebesgue" => {
            not_for("c", cs)?;
            not_for("gamma", gs)?;
            not_for("Q", qs)?;
            EventRule::Lebesgue { delta: e.positive("delta", &r.delta)? }
        }
        "custom" => {
            not_for("c", cs)?;
            not_for("delta", ds)?;
            not_for("Q", qs)?;
            let g = e.required("gamma", &r.gamma)?;
            gamma_names(e, "gamma", g)?;
            let gamma = compile(e.ctx, &e.key("gamma"), g, &e.env.gamma_vars, "gamma")?;
            EventRule::Custom { gamma, source: g.get_ref().clone() }
        }
        "quadratic" if quadratic_ok => {
            not_for("c", cs)?;
            not_for("delta", ds)?;
            not_for("gamma", gs)?;
            quadratic(e)?
        }
        "quadratic" => {
            let msg = format!("rule `quadratic` applies only to kinds `event` and `petc`, not to kind `{}`", e.kind);
            return Err(e.ctx.err(e.key("rule"), Some(rule.span()), msg));
        }
        other => {
            let expected = if quadratic_ok { "relative, lebesgue, custom or quadratic" } else { "relative, lebesgue or custom" };
            return Err(e.ctx.err(e.key("rule"), Some(rule.span()), format!("unknown rule `{}`; expected {expected}", selftrig_expr::excerpt(other))));
        }
    })
}

/// `Q` of `rule = "quadratic"`: `2n` rows of `2n` finite numbers (`n` states), over
/// `z = [x; x_k]`; not necessarily symmetric. A wrong number of rows is an error at `Q`, a
/// row of the wrong length at `Q[i]`, an entry that is not finite at `Q[i][j]`.
fn quadratic(e: &Entry) -> Result<EventRule, ScenarioError> {
    let q = e.required("Q", &e.r().q)?;
    let rows = q.get_ref();
    let values: Vec<Vec<f64>> = rows.iter().map(|row| row.get_ref().iter().map(|v| *v.get_ref()).collect()).collect();
    Quadratic::new(e.env.model.states.len(), &values).map(EventRule::Quadratic).map_err(|err| {
        let (key, span) = match err.location() {
            None => (e.key("Q"), q.span()),
            Some((i, None)) => (format!("{}.Q[{i}]", e.base), rows[i].span()),
            Some((i, Some(j))) => (format!("{}.Q[{i}][{j}]", e.base), rows[i].get_ref()[j].span()),
        };
        e.ctx.err(key, Some(span), err)
    })
}

/// The names of `gamma` (or of a dynamic rule's `g`, `key`) are unambiguous: `<state>_k`
/// means the state at the last sample, so no state or parameter may be named so (as no
/// parameter may be named `r` in `nu`).
fn gamma_names(e: &Entry, key: &str, g: &Spanned<String>) -> Result<(), ScenarioError> {
    let model = e.env.model;
    let declared = model.states.iter().map(|n| ("state", n)).chain(model.parameters.iter().map(|p| ("parameter", &p.name)));
    for (what, name) in declared {
        if let Some(s) = model.states.iter().find(|s| format!("{s}_k") == *name) {
            let msg = format!("a {what} is named `{name}`, which in `{key}` means the state `{s}` at the last sample: rename the {what}");
            return Err(e.ctx.err(e.key(key), Some(g.span()), msg));
        }
    }
    Ok(())
}

/// `event`: the rule, watched on the plant.
fn event(e: &Entry) -> Result<Converted, ScenarioError> {
    let rule = event_rule(e)?;
    Ok(Converted { strategy: Strategy::Event(rule.clone()), implements: Some(rule), constants: StrategyConstants::default() })
}

/// `petc`: the checking `period` h, the `heartbeat` kbar (an integer >= 1) and the rule,
/// checked at `t_k + i h` only. It claims no rule between checks (`implements` is `None`).
fn petc(e: &Entry) -> Result<Converted, ScenarioError> {
    let r = e.r();
    let period = e.positive("period", &r.period)?;
    let hb = e.required("heartbeat", &r.heartbeat)?;
    let heartbeat = match *hb.get_ref() {
        k if k >= 1 => k as u64,
        k => {
            let msg = format!("must be an integer of at least 1 (the checks after which an update is forced), got {k}");
            return Err(e.ctx.err(e.key("heartbeat"), Some(hb.span()), msg));
        }
    };
    let rule = event_rule(e)?;
    Ok(Converted::plain(Strategy::Petc { period, heartbeat, rule }))
}

/// `dynamic` (Girard 2015): the static margin `g` (an expression over the variables of a
/// custom `gamma`), `lambda > 0`, `theta > 0` (finite) and `eta0 >= 0` (default 0). It claims
/// no rule between updates (`implements` is `None`): `g` may fall to `-eta / theta` there.
fn dynamic(e: &Entry) -> Result<Converted, ScenarioError> {
    let r = e.r();
    let src = e.required("g", &r.g)?;
    gamma_names(e, "g", src)?;
    let g = compile(e.ctx, &e.key("g"), src, &e.env.gamma_vars, "g")?;
    let lambda = e.positive("lambda", &r.lambda)?;
    let theta = e.positive("theta", &r.theta)?;
    let eta0 = r.eta0.as_ref().map(|v| nonneg(e.ctx, &e.key("eta0"), v)).transpose()?.unwrap_or(0.0);
    Ok(Converted::plain(Strategy::Dynamic(DynamicRule { g, source: src.get_ref().clone(), lambda, theta, eta0 })))
}

/// `model-prediction`: the rule predicted on the nominal model, capped by `max_interval`.
fn model_prediction(e: &Entry) -> Result<Converted, ScenarioError> {
    let max_interval = e.optional_positive("max_interval", &e.r().max_interval)?.unwrap_or(f64::INFINITY);
    let rule = event_rule(e)?;
    let strategy = Strategy::ModelPrediction { rule: rule.clone(), max_interval };
    Ok(Converted { strategy, implements: Some(rule), constants: StrategyConstants::default() })
}

/// `isochronous`: the bound of order `p` (default of [`IsochronousSettings`]) for a relative
/// or Lebesgue rule, capped by `max_interval` (default: the horizon).
fn isochronous(e: &Entry) -> Result<Converted, ScenarioError> {
    let r = e.r();
    let rule = event_rule(e)?;
    let iso_rule = match &rule {
        EventRule::Relative { c } => IsoRule::Relative { c: *c },
        EventRule::Lebesgue { delta } => IsoRule::Lebesgue { delta: *delta },
        EventRule::Custom { .. } | EventRule::Quadratic(_) => {
            return Err(e.ctx.err(e.key("rule"), r.rule.as_ref().map(|v| v.span()), "the isochronous bound needs rule = \"relative\" or \"lebesgue\""))
        }
    };
    let mut settings = IsochronousSettings::default();
    if let Some(p) = &r.p {
        let v = *p.get_ref();
        if !(2..=4).contains(&v) {
            return Err(e.ctx.err(e.key("p"), Some(p.span()), format!("the order p must be 2, 3 or 4, got {v}")));
        }
        settings.p = v as usize;
    }
    settings.max_interval = e.optional_positive("max_interval", &r.max_interval)?.unwrap_or(e.env.horizon);
    let iso = Isochronous::new(e.env.model, iso_rule, &settings).map_err(|err| e.err(format!("the isochronous bound cannot be built: {err}")))?;
    let strategy = Strategy::SelfTriggered(SelfTrigger::Isochronous(Box::new(iso)));
    Ok(Converted { strategy, implements: Some(rule), constants: StrategyConstants::default() })
}

/// `homogeneous`: `tau_star`, `alpha`, and optionally the rule it implements.
fn homogeneous(e: &Entry) -> Result<Converted, ScenarioError> {
    let r = e.r();
    let tau = e.positive("tau_star", &r.tau_star)?;
    let alpha = e.nonneg("alpha", &r.alpha)?;
    let h = Homogeneous::new(tau, alpha).map_err(|err| e.err(err))?;
    let implements = if r.rule.is_some() {
        Some(event_rule(e)?)
    } else if let Some(k) = [("c", &r.c), ("delta", &r.delta)].iter().find(|(_, v)| v.is_some()) {
        return Err(e.ctx.err(e.key(k.0), k.1.as_ref().map(|v| v.span()), "give `rule` with it (the event rule the sampler implements)"));
    } else {
        None
    };
    let strategy = Strategy::SelfTriggered(SelfTrigger::Homogeneous(h));
    Ok(Converted { strategy, implements, constants: StrategyConstants::default() })
}

/// `iss-gronwall`: `L`, `c`, `W`; it implements the relative rule with its `c`.
fn iss_gronwall(e: &Entry) -> Result<Converted, ScenarioError> {
    let r = e.r();
    let l = e.positive("L", &r.l)?;
    let c = e.positive("c", &r.c)?;
    let w = e.nonneg("W", &r.w)?;
    let g = IssGronwall::new(l, c, w).map_err(|err| e.err(err))?;
    let strategy = Strategy::SelfTriggered(SelfTrigger::IssGronwall(g));
    Ok(Converted { strategy, implements: Some(EventRule::Relative { c }), constants: StrategyConstants::default() })
}

/// `robust`: `nu` as four numbers (Theorem 1) or expressions of `r` (Theorems 2–3), with the
/// optional design constants `L`, `M1`, `M2`, `delta`.
fn robust(e: &Entry) -> Result<Converted, ScenarioError> {
    let r = e.r();
    let constants = StrategyConstants {
        l: e.optional_positive("L", &r.l)?,
        m1: e.optional_positive("M1", &r.m1)?,
        delta: e.optional_positive("delta", &r.delta)?,
        m2: r.m2.as_ref().map(|v| nonneg(e.ctx, &e.key("M2"), v)).transpose()?,
    };
    let nu = e.required("nu", &r.nu)?;
    let list = nu.get_ref();
    if list.len() != 4 {
        return Err(e.ctx.err(e.key("nu"), Some(nu.span()), format!("expected 4 values [nu0, nu1, nu2, nu3], got {}", list.len())));
    }
    let numbers: Vec<f64> = list.iter().filter_map(|v| if let NumOrExpr::Num(x) = v.get_ref() { Some(*x) } else { None }).collect();
    if !numbers.is_empty() && numbers.len() < 4 {
        return Err(mixed_nu(e, nu));
    }
    let trigger = match <[f64; 4]>::try_from(numbers) {
        Ok(v) => {
            let u = Universal::new(v).map_err(|err| {
                let j = ["nu0", "nu1", "nu2", "nu3"].iter().position(|n| *n == err.name()).unwrap_or(0);
                e.ctx.err(format!("{}.nu[{j}]", e.base), Some(list[j].span()), err)
            })?;
            SelfTrigger::Universal(u)
        }
        Err(_) => functional_nu(e, nu)?,
    };
    Ok(Converted { strategy: Strategy::SelfTriggered(trigger), implements: None, constants })
}

/// `nu` with both numbers and expressions: refused, since a number means something else in
/// each form (`nu2 = 10` multiplies `|x_k|` in Theorem 1, `nu2(r) = 10` does not in
/// Theorems 2–3).
fn mixed_nu(e: &Entry, nu: &Spanned<Vec<Spanned<NumOrExpr>>>) -> ScenarioError {
    let list = nu.get_ref();
    let which = |want_num: bool| -> Vec<String> {
        list.iter()
            .enumerate()
            .filter(|(_, v)| matches!(v.get_ref(), NumOrExpr::Num(_)) == want_num)
            .map(|(j, v)| match v.get_ref() {
                NumOrExpr::Num(x) => format!("nu{j} = {x:?}"),
                NumOrExpr::Expr(s) => format!("nu{j} = \"{}\"", selftrig_expr::excerpt(s)),
                NumOrExpr::Table(_) => format!("nu{j} = a table"),
            })
            .collect()
    };
    let msg = format!(
        "mixes numbers ({}) and expressions ({}): four numbers are Theorem 1's constants, \
         h = (1/nu1) ln(1 + nu0/(nu2 |x_k| + nu3)); four expressions in r = |x_k| are Theorems 2-3's functions, \
         h = (1/nu1(r)) ln(1 + nu0(r)/(nu2(r) + nu3(r))), where a number nu2 is not multiplied by |x_k|. \
         Write all four as numbers, or all four as strings (\"10*r\" for Theorem 1's nu2 = 10)",
        which(true).join(", "),
        which(false).join(", ")
    );
    e.ctx.err(e.key("nu"), Some(nu.span()), msg)
}

/// `nu` as four expressions of `r = |x_k|` and the parameters, or tables in `r` (Theorems
/// 2–3).
fn functional_nu(e: &Entry, nu: &Spanned<Vec<Spanned<NumOrExpr>>>) -> Result<SelfTrigger, ScenarioError> {
    if e.env.model.parameters.iter().any(|p| p.name == "r") {
        return Err(e.ctx.err(e.key("nu"), Some(nu.span()), "a parameter is named `r`, which in `nu` expressions means r = |x_k|: rename the parameter"));
    }
    let mut progs = Vec::new();
    let mut srcs = Vec::new();
    for (j, x) in nu.get_ref().iter().enumerate() {
        let key = format!("{}.nu[{j}]", e.base);
        let text = match x.get_ref() {
            NumOrExpr::Num(v) => format!("{v:?}"),
            NumOrExpr::Expr(s) => s.clone(),
            NumOrExpr::Table(t) => {
                let table = NuTable::new(t.r.clone(), t.value.clone()).map_err(|err| e.ctx.err(key.clone(), Some(x.span()), err))?;
                srcs.push(table.source());
                progs.push(NuFn::Table(table));
                continue;
            }
        };
        let sp = Spanned::new(x.span(), text.clone());
        progs.push(NuFn::Expr(compile(e.ctx, &key, &sp, &e.env.nu_vars, "nu expressions")?));
        srcs.push(text);
    }
    let nu: [NuFn; 4] = progs.try_into().expect("four entries");
    let source: [String; 4] = srcs.try_into().expect("four sources");
    Ok(SelfTrigger::Functional { nu: Box::new(nu), source })
}

/// `lebesgue-stc`: Proposition 1 with `L`, `M1`, `delta` and `M2` (needed when `wbar > 0`).
fn lebesgue_stc(e: &Entry) -> Result<Converted, ScenarioError> {
    let r = e.r();
    let wbar = e.env.wbar;
    let l = e.positive("L", &r.l)?;
    let m1 = e.positive("M1", &r.m1)?;
    let delta = e.positive("delta", &r.delta)?;
    let m2 = match &r.m2 {
        Some(v) => nonneg(e.ctx, &e.key("M2"), v)?,
        None if wbar > 0.0 => return Err(e.ctx.err(e.key("M2"), Some(e.s.span()), format!("the disturbances have wbar = {wbar}: give `M2`"))),
        None => 0.0,
    };
    let lb = Lebesgue::new(l, m1, m2, delta, wbar).map_err(|err| e.err(err))?;
    let constants = StrategyConstants { l: Some(l), m1: Some(m1), m2: Some(m2), delta: Some(delta) };
    Ok(Converted { strategy: Strategy::SelfTriggered(SelfTrigger::Lebesgue(lb)), implements: None, constants })
}

/// `region-table`: a table of boxes (`table = "FILE"`, or inline `regions` with an optional
/// `rule`) and the `fallback` outside it; it implements the table's rule (when it states one).
fn region_table(e: &Entry) -> Result<Converted, ScenarioError> {
    let r = e.r();
    let (table, origin) = match (&r.table, &r.regions) {
        (Some(_), Some(g)) => return Err(e.ctx.err(e.key("regions"), Some(g.span()), "give `table` or `regions`, not both")),
        (None, None) => return Err(e.err("kind `region-table` needs `table = \"FILE\"` (a table of `certify --timing`) or inline `regions`")),
        (Some(f), None) => {
            if let Some(rule) = &r.rule {
                return Err(e.ctx.err(e.key("rule"), Some(rule.span()), "the table file states the rule: give `rule` only with inline `regions`"));
            }
            (table_file(e, f)?, f.get_ref().clone())
        }
        (None, Some(g)) => (inline_regions(e, g)?, "inline".to_string()),
    };
    let (fallback, source) = fallback(e)?;
    let states = e.env.model.states.len();
    // The table is checked and its rule parsed above: this cannot fail, but say so if it did.
    let trigger = RegionTrigger::new(table, states, fallback, source, origin).map_err(|err| e.err(err))?;
    let implements = trigger.claim().cloned();
    let strategy = Strategy::SelfTriggered(SelfTrigger::RegionTable(Arc::new(trigger)));
    Ok(Converted { strategy, implements, constants: StrategyConstants::default() })
}

/// The table of `table = "FILE"` (relative to the scenario's directory): at most
/// [`MAX_TABLE_BYTES`], JSON of `certify --timing`, its boxes and rule checked. Errors are at
/// the key `table` and name the file.
fn table_file(e: &Entry, f: &Spanned<String>) -> Result<RegionTable, ScenarioError> {
    let fail = |m: String| e.ctx.err(e.key("table"), Some(f.span()), format!("the table {}: {m}", e.env.files.describe(f.get_ref())));
    let text = e.env.files.read(f.get_ref(), MAX_TABLE_BYTES).map_err(fail)?;
    let table = RegionTable::from_json(&text).map_err(|err| fail(err.to_string()))?;
    table.check(e.env.model.states.len()).map_err(|err| fail(err.to_string()))?;
    table.claim().map_err(|err| fail(err.to_string()))?;
    Ok(table)
}

/// Inline `regions` (at most [`MAX_REGIONS`], counted before they are copied) with the
/// optional `rule`; an error in a box is at its key (`regions[j].lower`, ...).
fn inline_regions(e: &Entry, g: &Spanned<Vec<Spanned<RawRegion>>>) -> Result<RegionTable, ScenarioError> {
    let list = g.get_ref();
    if list.is_empty() || list.len() > MAX_REGIONS {
        let msg = if list.is_empty() { "has no box".to_string() } else { format!("{} boxes, more than the limit of {MAX_REGIONS}", list.len()) };
        return Err(e.ctx.err(e.key("regions"), Some(g.span()), msg));
    }
    let regions = list
        .iter()
        .map(|b| {
            let b = b.get_ref();
            Region {
                lower: b.lower.get_ref().clone(),
                upper: b.upper.get_ref().clone(),
                tau_lo: *b.tau_lo.get_ref(),
                tau_hi: b.tau_hi.as_ref().map(|t| *t.get_ref()),
            }
        })
        .collect();
    let rule = e.r().rule.as_ref().map_or_else(String::new, |r| r.get_ref().clone());
    let table = RegionTable { rule, regions };
    if let Err(err) = table.check(e.env.model.states.len()) {
        let (j, field) = err.location().unwrap_or((0, "lower"));
        let b = list[j].get_ref();
        let span = match field {
            "upper" => b.upper.span(),
            "tau_lo" => b.tau_lo.span(),
            "tau_hi" => b.tau_hi.as_ref().map_or(list[j].span(), |t| t.span()),
            _ => b.lower.span(),
        };
        return Err(e.ctx.err(format!("{}.regions[{j}].{field}", e.base), Some(span), err));
    }
    if let (Err(err), Some(rule)) = (table.claim(), &e.r().rule) {
        return Err(e.ctx.err(e.key("rule"), Some(rule.span()), err));
    }
    Ok(table)
}

/// `fallback`: the interval outside the table, a number or an expression of `r = |x_k|` and
/// the parameters (nominal values), as a `nu` of Theorems 2-3; positive and finite at `r = 0`.
fn fallback(e: &Entry) -> Result<(Program, String), ScenarioError> {
    let f = e.required("fallback", &e.r().fallback)?;
    if e.env.model.parameters.iter().any(|p| p.name == "r") {
        return Err(e.ctx.err(e.key("fallback"), Some(f.span()), "a parameter is named `r`, which in `fallback` means r = |x_k|: rename the parameter"));
    }
    let text = match f.get_ref() {
        NumOrExpr::Num(v) => format!("{v:?}"),
        NumOrExpr::Expr(s) => s.clone(),
        NumOrExpr::Table(_) => return Err(e.ctx.err(e.key("fallback"), Some(f.span()), "must be a number or an expression of r, not a table")),
    };
    let program = compile(e.ctx, &e.key("fallback"), &Spanned::new(f.span(), text.clone()), &e.env.nu_vars, "the fallback")?;
    let at_zero: Vec<f64> = std::iter::once(0.0).chain(e.env.model.nominal()).collect();
    let h0 = program.eval(&at_zero);
    if !(h0.is_finite() && h0 > 0.0) {
        let msg = format!("is {h0} at r = 0 (nominal parameters): the fallback must be a positive finite interval there");
        return Err(e.ctx.err(e.key("fallback"), Some(f.span()), msg));
    }
    Ok((program, text))
}
