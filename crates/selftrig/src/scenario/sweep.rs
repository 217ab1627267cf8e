//! `[sweep]` -> [`Sweep`]: the axes (a list of values, a grid, or a range of seeded samples)
//! checked against the model's parameters and the limits before any case is made, then the
//! cases, in the order of the model's parameters, the first axis varying slowest.

use super::error::Ctx;
use super::raw::{RawSweep, SweepItem, SweepValue};
use super::warning::short;
use super::{Problem, ScenarioError, Sweep, Warning, MAX_INITIAL_CONDITIONS, MAX_SWEEP_CASES};
use crate::model::{Model, Parameter};
use crate::seeded::SplitMix64;
use std::ops::Range;
use toml::Spanned;

/// What `[sweep]` needs from the rest of the file.
pub(super) struct SweepEnv<'a> {
    pub(super) model: &'a Model,
    /// The number of initial conditions.
    pub(super) initial_conditions: usize,
    /// The initial-condition limit in force (`initial_conditions.max_count` or its default).
    pub(super) ic_limit: u64,
}

/// The values of an axis as given.
enum Values {
    /// A list of values.
    List(Vec<f64>),
    /// `from` and `to` (default: the parameter's range) and, for a grid, `count` (none with
    /// `samples`).
    Range { from: f64, to: f64, count: Option<u64> },
}

/// One swept parameter.
struct Axis {
    /// Its index in the model's parameters.
    parameter: usize,
    values: Values,
    /// Where its number of values is given (`sweep.k.count`, or the list `sweep.eta`).
    size_key: String,
    size_span: Range<usize>,
}

impl Axis {
    /// The number of values (a grid's count, a list's length; 1 for a sampled range).
    fn len(&self) -> u64 {
        match &self.values {
            Values::List(v) => v.len() as u64,
            Values::Range { count, .. } => count.unwrap_or(1),
        }
    }
}

/// `samples` and `seed`, when given.
#[derive(Default)]
struct Sampling {
    samples: Option<(u64, Range<usize>)>,
    seed: Option<(u64, Range<usize>)>,
}

/// `[sweep]`: none gives [`Sweep::default`]; values outside a parameter's range add a
/// [`Warning::SweepOutsideRange`].
pub(super) fn sweep(ctx: &Ctx, raw: Option<&Spanned<RawSweep>>, env: &SweepEnv, warnings: &mut Vec<Warning>) -> Result<Sweep, ScenarioError> {
    let Some(raw) = raw else { return Ok(Sweep::default()) };
    let sampling = sampling(ctx, raw.get_ref())?;
    let sampled = sampling.samples.is_some();
    let mut axes = Vec::new();
    for (name, value) in &raw.get_ref().entries {
        if !matches!(name.get_ref().as_str(), "samples" | "seed") {
            axes.push(axis(ctx, name, value, env.model, sampled, warnings)?);
        }
    }
    if axes.is_empty() {
        let (key, span) = match (&sampling.samples, &sampling.seed) {
            (Some((_, s)), _) => ("sweep.samples", s.clone()),
            (None, Some((_, s))) => ("sweep.seed", s.clone()),
            (None, None) => ("sweep", raw.span()),
        };
        let msg = "[sweep] names no parameter: give at least one axis, such as `eta = [0.8, 1.0, 1.2]` or `eta = { from = 0.5, to = 2.0, count = 4 }`";
        return Err(ctx.err(key, Some(span), msg));
    }
    if let (None, Some((_, span))) = (&sampling.samples, &sampling.seed) {
        return Err(ctx.err("sweep.seed", Some(span.clone()), "`seed` applies only with `samples` (seeded samples instead of a grid)"));
    }
    axes.sort_by_key(|a| a.parameter);
    let cases = count_cases(ctx, raw, &sampling, &axes, env)?;
    let parameters = axes.iter().map(|a| a.parameter).collect();
    let cases = match sampling.samples {
        Some(_) => sampled_cases(&axes, cases, sampling.seed.map_or(0, |s| s.0)),
        None => product_cases(&axes),
    };
    Ok(Sweep { parameters, cases })
}

/// `samples` (at least 1) and `seed` (at least 0), integers; a list or a table under either
/// name is a parameter of that name, which cannot be swept.
fn sampling(ctx: &Ctx, raw: &RawSweep) -> Result<Sampling, ScenarioError> {
    let mut out = Sampling::default();
    for (name, value) in &raw.entries {
        let (min, what, slot) = match name.get_ref().as_str() {
            "samples" => (1, "the number of seeded samples", &mut out.samples),
            "seed" => (0, "the seed of the samples", &mut out.seed),
            _ => continue,
        };
        let key = format!("sweep.{}", name.get_ref());
        let span = value.span();
        let got = match value.get_ref() {
            SweepValue::Int(i) if *i >= min => {
                *slot = Some((*i as u64, span));
                continue;
            }
            SweepValue::Int(i) => format!("must be at least {min}, got {i}"),
            SweepValue::Float(x) => format!("must be an integer, got {}", short(*x)),
            SweepValue::Other(kind) => format!("must be an integer, got {kind}"),
            SweepValue::List(_) | SweepValue::Table(_) => format!(
                "`{}` is a key of [sweep] ({what}) and takes an integer: a parameter named `{}` cannot be swept (rename the parameter)",
                name.get_ref(),
                name.get_ref()
            ),
        };
        return Err(ctx.err(key, Some(span), got));
    }
    Ok(out)
}

/// What a value of `[sweep]` may be, for messages.
fn expected(sampled: bool) -> &'static str {
    if sampled {
        "with `samples`, a table with `from` and `to` (each defaults to the parameter's range), such as `{ from = 0.5, to = 1.5 }` or `{}`"
    } else {
        "a list of numbers, such as `[0.8, 1.0, 1.2]`, or a table with `from`, `to` and `count`, such as `{ from = 0.5, to = 2.0, count = 4 }`"
    }
}

/// One axis `name = value`: its parameter (declared, not time-varying) and its values.
fn axis(
    ctx: &Ctx,
    name: &Spanned<String>,
    value: &Spanned<SweepValue>,
    model: &Model,
    sampled: bool,
    warnings: &mut Vec<Warning>,
) -> Result<Axis, ScenarioError> {
    let n = name.get_ref();
    let key = format!("sweep.{}", selftrig_expr::excerpt(n));
    let Some(parameter) = model.parameters.iter().position(|p| p.name == *n) else {
        let names: Vec<&str> = model.parameters.iter().map(|p| p.name.as_str()).collect();
        let has = if names.is_empty() { "the model has no parameters".to_string() } else { format!("its parameters: {}", names.join(", ")) };
        let msg = format!("`{}` is not a parameter of the model ({has}); [sweep] also takes `samples` and `seed`", selftrig_expr::excerpt(n));
        return Err(ctx.err(key, Some(name.span()), msg));
    };
    let p = &model.parameters[parameter];
    if p.time_varying {
        let msg = format!(
            "the parameter `{n}` is declared `time_varying = true`: a swept value is held constant through each run, while time \
             variation is what `verify` explores (seeded piecewise-constant paths in the range); remove `time_varying` to sweep it"
        );
        return Err(ctx.err(key, Some(name.span()), msg));
    }
    let at = AxisAt { ctx, key, span: value.span(), index: parameter, p, sampled };
    let mut outside = Vec::new();
    let axis = match value.get_ref() {
        SweepValue::List(items) => list(&at, items, &mut outside)?,
        SweepValue::Table(entries) => range(&at, entries, &mut outside)?,
        SweepValue::Int(_) | SweepValue::Float(_) => {
            let msg = format!("expected {}, got a number (for one value write it as a list: `[x]`)", expected(sampled));
            return Err(ctx.err(at.key, Some(at.span), msg));
        }
        SweepValue::Other(kind) => return Err(ctx.err(at.key, Some(at.span), format!("expected {}, got {kind}", expected(sampled)))),
    };
    if let Some(first) = outside.first() {
        let e = ctx.err("", Some(first.span.clone()), "");
        let (key, others) = (first.key.clone(), outside.len() - 1);
        warnings.push(Warning::SweepOutsideRange { file: e.file, position: e.position, key, parameter: n.clone(), value: first.value, range: p.range, others });
    }
    Ok(axis)
}

/// The axis being read: where it is and whose.
struct AxisAt<'a> {
    ctx: &'a Ctx<'a>,
    /// `sweep.NAME`.
    key: String,
    /// The span of its value.
    span: Range<usize>,
    /// The parameter's index in the model, and the parameter.
    index: usize,
    p: &'a Parameter,
    /// Whether `[sweep]` has `samples`.
    sampled: bool,
}

impl AxisAt<'_> {
    fn err(&self, key: impl Into<String>, span: Range<usize>, message: impl std::fmt::Display) -> ScenarioError {
        self.ctx.err(key, Some(span), message)
    }
    /// Whether `v` lies outside the parameter's range.
    fn outside(&self, v: f64) -> bool {
        v < self.p.range[0] || v > self.p.range[1]
    }
    /// A number of the axis: finite.
    fn number(&self, key: &str, v: &Spanned<SweepItem>) -> Result<f64, ScenarioError> {
        let x = match *v.get_ref() {
            SweepItem::Other(kind) => return Err(self.err(key, v.span(), format!("expected a number, got {kind}"))),
            it => it.number().unwrap_or(f64::NAN),
        };
        if !x.is_finite() {
            return Err(self.err(key, v.span(), format!("must be a finite number, got {x}")));
        }
        Ok(x)
    }
}

/// A value of the file with its key and span.
struct Given<T> {
    value: T,
    key: String,
    span: Range<usize>,
}

/// A list of values: numbers, finite, at least one; not with `samples`. Values outside the
/// parameter's range go to `outside`.
fn list(at: &AxisAt, items: &[Spanned<SweepItem>], outside: &mut Vec<Given<f64>>) -> Result<Axis, ScenarioError> {
    if at.sampled {
        return Err(at.err(at.key.clone(), at.span.clone(), format!("a list of values cannot be sampled: {}", expected(true))));
    }
    if items.is_empty() {
        return Err(at.err(at.key.clone(), at.span.clone(), "an empty list: give at least one value"));
    }
    let mut values = Vec::with_capacity(items.len());
    for (i, item) in items.iter().enumerate() {
        let key = format!("{}[{i}]", at.key);
        let v = at.number(&key, item)?;
        if at.outside(v) {
            outside.push(Given { value: v, key, span: item.span() });
        }
        values.push(v);
    }
    Ok(Axis { parameter: at.index, values: Values::List(values), size_key: at.key.clone(), size_span: at.span.clone() })
}

/// A range `{ from, to, count }`: `from` and `to` finite (default the parameter's range),
/// `from <= to`; `count` an integer of at least 1 for a grid, absent with `samples`.
fn range(at: &AxisAt, entries: &[(Spanned<String>, Spanned<SweepItem>)], outside: &mut Vec<Given<f64>>) -> Result<Axis, ScenarioError> {
    let (mut from, mut to): (Option<Given<f64>>, Option<Given<f64>>) = (None, None);
    let mut count: Option<Given<u64>> = None;
    for (k, v) in entries {
        let key = format!("{}.{}", at.key, selftrig_expr::excerpt(k.get_ref()));
        let slot = match k.get_ref().as_str() {
            "from" => &mut from,
            "to" => &mut to,
            "count" if at.sampled => {
                return Err(at.err(key, k.span(), "`count` does not apply with `samples`: each sample draws every swept parameter uniformly in [from, to]"))
            }
            "count" => {
                count = Some(Given { value: grid_count(at.ctx, &key, v)?, key, span: v.span() });
                continue;
            }
            other => {
                let takes = if at.sampled { "`from` and `to` (with `samples`)" } else { "`from`, `to` and `count`" };
                return Err(at.err(key, k.span(), format!("unknown key `{}`: an axis table takes {takes}", selftrig_expr::excerpt(other))));
            }
        };
        *slot = Some(Given { value: at.number(&key, v)?, key, span: v.span() });
    }
    let (lo_given, hi_given) = (from.is_some(), to.is_some());
    let lo = from.unwrap_or(Given { value: at.p.range[0], key: format!("{}.from", at.key), span: at.span.clone() });
    let hi = to.unwrap_or(Given { value: at.p.range[1], key: format!("{}.to", at.key), span: at.span.clone() });
    if lo.value > hi.value {
        let what_lo = if lo_given { "" } else { " (the bottom of the parameter's range)" };
        let what_hi = if hi_given { "" } else { " (the top of the parameter's range)" };
        return Err(at.err(lo.key, lo.span, format!("from = {}{what_lo} is above to = {}{what_hi}", short(lo.value), short(hi.value))));
    }
    if !(hi.value - lo.value).is_finite() {
        return Err(at.err(hi.key, hi.span, format!("to - from = {} - ({}) overflows a double", short(hi.value), short(lo.value))));
    }
    let (from, to) = (lo.value, hi.value);
    let (count, size_key, size_span) = match (at.sampled, count) {
        (true, _) => (None, at.key.clone(), at.span.clone()),
        (false, Some(c)) => (Some(c.value), c.key, c.span),
        (false, None) => {
            let msg = "needs `count`, the number of evenly spaced values from `from` to `to` (ends included), or give `samples` in [sweep] for seeded samples";
            return Err(at.err(at.key.clone(), at.span.clone(), msg));
        }
    };
    // The values reach `from` and, unless a grid has one value, `to`.
    let ends = if count == Some(1) { vec![lo] } else { vec![lo, hi] };
    outside.extend(ends.into_iter().filter(|b| at.outside(b.value)));
    Ok(Axis { parameter: at.index, values: Values::Range { from, to, count }, size_key, size_span })
}

/// `count` of a grid: an integer of at least 1.
fn grid_count(ctx: &Ctx, key: &str, v: &Spanned<SweepItem>) -> Result<u64, ScenarioError> {
    match *v.get_ref() {
        SweepItem::Int(i) if i >= 1 => Ok(i as u64),
        SweepItem::Int(i) => Err(ctx.err(key, Some(v.span()), format!("must be at least 1, got {i}"))),
        SweepItem::Float(x) => Err(ctx.err(key, Some(v.span()), format!("must be an integer, got {}", short(x)))),
        SweepItem::Other(kind) => Err(ctx.err(key, Some(v.span()), format!("must be an integer, got {kind}"))),
    }
}

/// A count for messages: exact up to 10^15, then in scientific notation.
fn shown(x: f64) -> String {
    if x <= 1e15 {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// The number of cases, checked against [`MAX_SWEEP_CASES`] and, times the initial
/// conditions, against the initial-condition limit in force; computed from the counts alone
/// (in `f64`, which cannot overflow for 16 axes of `i64` counts), before any case is made.
fn count_cases(ctx: &Ctx, raw: &Spanned<RawSweep>, sampling: &Sampling, axes: &[Axis], env: &SweepEnv) -> Result<usize, ScenarioError> {
    let names = |n: usize| -> Vec<String> { axes[..n].iter().map(|a| format!("{}: {}", env.model.parameters[a.parameter].name, a.len())).collect() };
    let (cases, key, span) = match &sampling.samples {
        Some((n, span)) => {
            if *n > MAX_SWEEP_CASES as u64 {
                return Err(ctx.err("sweep.samples", Some(span.clone()), format!("{n} samples, more than the limit of {MAX_SWEEP_CASES} cases")));
            }
            (*n as f64, "sweep.samples", span.clone())
        }
        None => {
            let mut product = 1.0f64;
            for (i, a) in axes.iter().enumerate() {
                product *= a.len() as f64;
                if product > MAX_SWEEP_CASES as f64 {
                    let msg = format!("the axes ({}) make {} cases, more than the limit of {MAX_SWEEP_CASES}", names(i + 1).join(" x "), shown(product));
                    return Err(ctx.err(a.size_key.clone(), Some(a.size_span.clone()), msg));
                }
            }
            (product, "sweep", raw.span())
        }
    };
    let ics = env.initial_conditions as f64;
    if cases * ics > env.ic_limit as f64 {
        let raise = if env.ic_limit < MAX_INITIAL_CONDITIONS {
            format!("`max_count = N` in [initial_conditions] raises the limit, up to {MAX_INITIAL_CONDITIONS}")
        } else {
            "the limit is at its largest: sweep fewer values or give fewer initial conditions".to_string()
        };
        let msg = format!(
            "{} parameter cases x {} initial conditions = {} runs per strategy, more than the initial-condition limit of {}; {raise}",
            shown(cases),
            env.initial_conditions,
            shown(cases * ics),
            env.ic_limit
        );
        return Err(ctx.err(key, Some(span), msg));
    }
    Ok(cases as usize)
}

/// The values of a grid: `from + (to - from) i / (count - 1)` for `i < count - 1`, exactly
/// `to` last; one value is `from`.
fn grid(from: f64, to: f64, count: u64) -> Vec<f64> {
    if count == 1 {
        return vec![from];
    }
    let last = count - 1;
    (0..count).map(|i| if i == last { to } else { from + (to - from) * i as f64 / last as f64 }).collect()
}

/// The Cartesian product of the axes (lists and grids), the first axis varying slowest.
fn product_cases(axes: &[Axis]) -> Vec<Vec<f64>> {
    let values: Vec<Vec<f64>> = axes
        .iter()
        .map(|a| match &a.values {
            Values::List(v) => v.clone(),
            Values::Range { from, to, count } => grid(*from, *to, count.unwrap_or(1)),
        })
        .collect();
    let total: usize = values.iter().map(Vec::len).product();
    (0..total)
        .map(|c| {
            let mut case = vec![0.0; values.len()];
            let mut rest = c;
            for (j, v) in values.iter().enumerate().rev() {
                case[j] = v[rest % v.len()];
                rest /= v.len();
            }
            case
        })
        .collect()
}

/// `n` cases uniform in the box of the axes' ranges, from SplitMix64 seeded with `seed`:
/// case by case, axis by axis, `from + (to - from) u`.
fn sampled_cases(axes: &[Axis], n: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = SplitMix64(seed);
    let bounds: Vec<(f64, f64)> = axes
        .iter()
        .map(|a| match &a.values {
            Values::Range { from, to, .. } => (*from, *to),
            Values::List(v) => (v[0], v[0]),
        })
        .collect();
    (0..n).map(|_| bounds.iter().map(|&(lo, hi)| lo + (hi - lo) * rng.uniform()).collect()).collect()
}

/// `[sweep]` alone, to describe a valid file's sweep again from its text.
#[derive(serde::Deserialize)]
struct OnlySweep {
    sweep: Option<RawSweep>,
}

/// `n` and a noun, singular for one.
fn counted(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

impl Problem {
    /// What the `[sweep]` of this problem makes, for `selftrig check`:
    /// `12 cases (eta: 3 values, k: 4 values)` or `100 seeded samples (seed 7) of eta, k`;
    /// `None` without `[sweep]`. The axes' sizes are read again from [`Problem::source`]
    /// (without it, only the number of cases and the parameters are said).
    pub fn sweep_summary(&self) -> Option<String> {
        if self.sweep.cases.is_empty() {
            return None;
        }
        let n = self.sweep.cases.len();
        let names: Vec<&str> = self.sweep.parameters.iter().map(|&j| self.model.parameters[j].name.as_str()).collect();
        let Some(raw) = toml::from_str::<OnlySweep>(&self.source).ok().and_then(|o| o.sweep) else {
            return Some(format!("{} of {}", counted(n, "case", "cases"), names.join(", ")));
        };
        let get = |k: &str| raw.entries.iter().find(|(name, _)| name.get_ref() == k).map(|(_, v)| v.get_ref());
        if let Some(SweepValue::Int(_)) = get("samples") {
            let seed = match get("seed") {
                Some(SweepValue::Int(s)) => *s,
                _ => 0,
            };
            return Some(format!("{} (seed {seed}) of {}", counted(n, "seeded sample", "seeded samples"), names.join(", ")));
        }
        let sizes: Vec<String> = names
            .iter()
            .map(|name| {
                let len = match get(name) {
                    Some(SweepValue::List(v)) => Some(v.len()),
                    Some(SweepValue::Table(t)) => t.iter().find(|(k, _)| k.get_ref() == "count").and_then(|(_, c)| match c.get_ref() {
                        SweepItem::Int(i) => usize::try_from(*i).ok(),
                        _ => None,
                    }),
                    _ => None,
                };
                len.map_or_else(|| name.to_string(), |len| format!("{name}: {}", counted(len, "value", "values")))
            })
            .collect();
        Some(format!("{} ({})", counted(n, "case", "cases"), sizes.join(", ")))
    }
}
