//! `[network]`: the delay, dropout, quantization, sampler site, timeout, initial input and
//! seed of the loop's network, checked key by key into a [`NetworkModel`].

use super::error::Ctx;
use super::raw::{RawDelay, RawDropout, RawNetwork, RawQuantization};
use super::ScenarioError;
use crate::sim::network::{profile_enclosure, Delay, Dropout, NetworkModel, Quantizer, SamplerSite, PROFILE_HALVINGS, PROFILE_PIECES};
use toml::Spanned;

/// `[network]`, for a model of `inputs` inputs simulated over `[0, horizon]`; `None` without
/// the section.
pub(super) fn network(ctx: &Ctx, raw: Option<&Spanned<RawNetwork>>, inputs: usize, horizon: f64) -> Result<Option<NetworkModel>, ScenarioError> {
    let Some(raw) = raw else { return Ok(None) };
    let rn = raw.get_ref();
    let delay = match &rn.delay {
        None => Delay::Constant(0.0),
        Some(d) => delay(ctx, d, horizon)?,
    };
    let dropout = match &rn.dropout {
        None => Dropout::default(),
        Some(d) => dropout(ctx, d)?,
    };
    let quantizer = rn.quantization.as_ref().map(|q| quantization(ctx, q)).transpose()?;
    let sampler = match &rn.sampler {
        None => SamplerSite::Sensor,
        Some(s) => match s.get_ref().as_str() {
            "sensor" => SamplerSite::Sensor,
            "controller" => SamplerSite::Controller,
            other => {
                let msg = format!("unknown sampler `{}` (expected `sensor` or `controller`)", selftrig_expr::excerpt(other));
                return Err(ctx.err("network.sampler", Some(s.span()), msg));
            }
        },
    };
    let timeout = timeout(ctx, rn, raw, sampler, &dropout)?;
    let initial_input = match &rn.initial_input {
        None => None,
        Some(v) => {
            let u = v.get_ref();
            if u.len() != inputs {
                return Err(ctx.err("network.initial_input", Some(v.span()), format!("expected {inputs} values (one per input), got {}", u.len())));
            }
            if let Some(x) = u.iter().find(|x| !x.is_finite()) {
                return Err(ctx.err("network.initial_input", Some(v.span()), format!("must be finite numbers, got {x}")));
            }
            Some(u.clone())
        }
    };
    let seed = match &rn.seed {
        None => 0,
        Some(s) => u64::try_from(*s.get_ref()).map_err(|_| ctx.err("network.seed", Some(s.span()), "must be a non-negative integer"))?,
    };
    Ok(Some(NetworkModel { delay, dropout, quantizer, sampler, timeout, initial_input, seed }))
}

/// `network.timeout`: only for the controller-side sampler, and required there when packets
/// or requests may be lost.
fn timeout(ctx: &Ctx, rn: &RawNetwork, raw: &Spanned<RawNetwork>, sampler: SamplerSite, dropout: &Dropout) -> Result<Option<f64>, ScenarioError> {
    match (&rn.timeout, sampler) {
        (Some(t), SamplerSite::Sensor) => Err(ctx.err("network.timeout", Some(t.span()), "applies only to `sampler = \"controller\"`")),
        (Some(t), SamplerSite::Controller) => {
            let v = *t.get_ref();
            if v.is_finite() && v > 0.0 {
                Ok(Some(v))
            } else {
                Err(ctx.err("network.timeout", Some(t.span()), format!("must be a positive finite number of seconds, got {v}")))
            }
        }
        (None, SamplerSite::Controller) if dropout.may_lose() => Err(ctx.err(
            "network.timeout",
            Some(raw.span()),
            "`sampler = \"controller\"` with packet losses needs a `timeout` (when the sensor samples again after a lost packet or request)",
        )),
        (None, _) => Ok(None),
    }
}

/// A non-negative finite number of seconds at `key`.
fn seconds(ctx: &Ctx, key: &str, v: f64, span: std::ops::Range<usize>) -> Result<f64, ScenarioError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(ctx.err(key, Some(span), format!("must be a non-negative finite number of seconds, got {v}")))
    }
}

/// `network.delay`: a number, `{ min, max }`, or an expression of `t` bounded on `[0, T]`.
fn delay(ctx: &Ctx, d: &Spanned<RawDelay>, horizon: f64) -> Result<Delay, ScenarioError> {
    match d.get_ref() {
        RawDelay::Num(v) => Ok(Delay::Constant(seconds(ctx, "network.delay", *v, d.span())?)),
        RawDelay::Table(entries) => {
            let (mut min, mut max) = (None, None);
            for (k, v) in entries {
                let key = format!("network.delay.{}", k.get_ref());
                let value = match k.get_ref().as_str() {
                    "min" => &mut min,
                    "max" => &mut max,
                    other => {
                        let msg = format!("unknown key `{}` (a delay table has `min` and `max`)", selftrig_expr::excerpt(other));
                        return Err(ctx.err(key, Some(k.span()), msg));
                    }
                };
                *value = Some((seconds(ctx, &key, *v.get_ref(), v.span())?, v.span()));
            }
            let need = |k: &str| ctx.err(format!("network.delay.{k}"), Some(d.span()), format!("a delay table needs `min` and `max`; `{k}` is missing"));
            let (min, _) = min.ok_or_else(|| need("min"))?;
            let (max, max_span) = max.ok_or_else(|| need("max"))?;
            if min > max {
                return Err(ctx.err("network.delay.max", Some(max_span), format!("must not be below `min` = {min}, got {max}")));
            }
            Ok(Delay::Uniform { min, max })
        }
        RawDelay::Expr(src) => {
            let ast = selftrig_expr::parse(src).map_err(|e| ctx.expr_err("network.delay", d.span(), src, &e))?;
            let program = ast.compile(&["t"]).map_err(|e| {
                let mut se = ctx.expr_err("network.delay", d.span(), src, &e);
                se.message = format!("{}\n    a delay profile may use: t", se.message);
                se
            })?;
            let e = profile_enclosure(&program, horizon);
            let (lo, hi, t_end) = (g6(e.lo), g6(e.hi), g6(horizon));
            if !e.hi.is_finite() {
                return Err(ctx.err(
                    "network.delay",
                    Some(d.span()),
                    format!("the delay profile is not bounded on [0, {t_end}] (its enclosure is [{lo}, {hi}])"),
                ));
            }
            if let Some((t, v)) = e.negative_at {
                let msg = format!("the delay profile is negative at t = {} (d = {}), within [0, {t_end}]", g6(t), g6(v));
                return Err(ctx.err("network.delay", Some(d.span()), msg));
            }
            if e.lo < 0.0 {
                let msg = format!(
                    "the delay profile may be negative on [0, {t_end}]: interval evaluation on {PROFILE_PIECES} pieces of it, halved up to {PROFILE_HALVINGS} times where needed, encloses it in [{lo}, {hi}]"
                );
                return Err(ctx.err("network.delay", Some(d.span()), msg));
            }
            Ok(Delay::Profile { expression: src.clone(), program, bound: e.hi })
        }
    }
}

/// `network.dropout = { p, max_consecutive }` (at least one of them).
fn dropout(ctx: &Ctx, d: &Spanned<RawDropout>) -> Result<Dropout, ScenarioError> {
    let r = d.get_ref();
    let p = match &r.p {
        None => None,
        Some(p) => {
            let v = *p.get_ref();
            if !(0.0..1.0).contains(&v) {
                return Err(ctx.err("network.dropout.p", Some(p.span()), format!("must be a probability in [0, 1), got {v}")));
            }
            Some(v)
        }
    };
    let max_consecutive = match &r.max_consecutive {
        None => None,
        Some(m) => Some(u32::try_from(*m.get_ref()).map_err(|_| {
            ctx.err("network.dropout.max_consecutive", Some(m.span()), format!("must be an integer from 0 to {}, got {}", u32::MAX, m.get_ref()))
        })?),
    };
    if p.is_none() && max_consecutive.is_none() {
        return Err(ctx.err("network.dropout", Some(d.span()), "needs `p`, `max_consecutive` or both"));
    }
    Ok(Dropout { p, max_consecutive })
}

/// `network.quantization = { step }` or `{ ratio }`.
fn quantization(ctx: &Ctx, q: &Spanned<RawQuantization>) -> Result<Quantizer, ScenarioError> {
    match (&q.get_ref().step, &q.get_ref().ratio) {
        (Some(s), None) => {
            let v = *s.get_ref();
            if v.is_finite() && v > 0.0 {
                Ok(Quantizer::Uniform { step: v })
            } else {
                Err(ctx.err("network.quantization.step", Some(s.span()), format!("must be a positive finite number, got {v}")))
            }
        }
        (None, Some(r)) => {
            let v = *r.get_ref();
            if v > 0.0 && v < 1.0 {
                Ok(Quantizer::Logarithmic { ratio: v })
            } else {
                Err(ctx.err("network.quantization.ratio", Some(r.span()), format!("must be in (0, 1), got {v}")))
            }
        }
        (Some(_), Some(r)) => Err(ctx.err("network.quantization.ratio", Some(r.span()), "give either `step` (uniform) or `ratio` (logarithmic), not both")),
        (None, None) => Err(ctx.err("network.quantization", Some(q.span()), "needs `step` (uniform) or `ratio` (logarithmic)")),
    }
}

/// `x` to 6 significant digits, as `%g` prints it: `0.001`, `1.5e-7`, `-4.94066e-324`, `inf`.
fn g6(x: f64) -> String {
    if !x.is_finite() {
        return x.to_string();
    }
    if x == 0.0 {
        return "0".to_string();
    }
    fn trim(s: &str) -> &str {
        match s.contains('.') {
            true => s.trim_end_matches('0').trim_end_matches('.'),
            false => s,
        }
    }
    let sci = format!("{x:.5e}");
    let (mantissa, exp) = sci.split_once('e').unwrap_or((&sci, "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    if (-5..6).contains(&exp) {
        let decimals = (5 - exp).max(0) as usize;
        trim(&format!("{x:.decimals$}")).to_string()
    } else {
        format!("{}e{exp}", trim(mantissa))
    }
}

#[cfg(test)]
mod tests {
    use super::g6;

    #[test]
    fn six_significant_digits() {
        let cases = [
            (0.0, "0"),
            (1.0, "1"),
            (15.0, "15"),
            (0.001, "0.001"),
            (-0.000123456789, "-0.000123457"),
            (123456.7, "123457"),
            (999999.5, "1e6"),
            (1.5e-7, "1.5e-7"),
            (-f64::from_bits(4), "-1.97626e-323"),
            (f64::INFINITY, "inf"),
            (f64::NEG_INFINITY, "-inf"),
        ];
        for (x, want) in cases {
            assert_eq!(g6(x), want, "{x:e}");
        }
        assert_eq!(g6(f64::NAN), "NaN");
    }
}
