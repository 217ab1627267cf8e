//! What `certify` proves for a strategy, and the two bounds a box needs: the longest hold the
//! sampler can give a sample in the box, and the ratio measured / allowed over an enclosure.

use selftrig_expr::Interval;
use selftrig_sampler::formula;

use super::field::{norm, Field};
use super::rounded::{pt, Rounded};
use crate::scenario::NamedStrategy;
use crate::strategy::{EventRule, NuFn, SelfTrigger, Strategy};
use crate::verify::{check_of, Check};

/// A claim over one hold interval `[0, h(x_k)]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Claim {
    /// `|x_k - x(t)| <= limit` (`lebesgue-stc`: `delta`; `robust`: `delta / L`).
    Deviation {
        /// The limit.
        limit: f64,
    },
    /// `|x_k - x(t)| <= c |x(t)|` (the relative rule).
    Relative {
        /// The threshold `c`.
        c: f64,
    },
}

impl Claim {
    /// The claim `verify` checks for `s`, with its text; `None` (and why) when there is none
    /// that certify can prove.
    pub fn of(s: &NamedStrategy) -> Result<(Claim, String), String> {
        if let Strategy::Petc { .. } = s.strategy {
            return Err("kind `petc` is not certified: its hold ends at the first check t_k + i h where the rule fires \
                        (or after `heartbeat` periods), which no proof here models"
                .into());
        }
        if let Strategy::Dynamic(_) = s.strategy {
            return Err("kind `dynamic` is not certified: its hold ends when eta + theta g falls to 0, eta an internal \
                        variable of the trigger, which no proof here models"
                .into());
        }
        if let Some(EventRule::Quadratic(_)) = s.implements {
            return Err("quadratic rules (`rule = \"quadratic\"`) are not certified".into());
        }
        match check_of(s) {
            (Check::Deviation { limit, text }, _) => Ok((Claim::Deviation { limit }, text)),
            (Check::Rule(EventRule::Lebesgue { delta }), _) => Ok((Claim::Deviation { limit: delta }, format!("|x_k - x| <= {delta}"))),
            (Check::Rule(EventRule::Relative { c }), _) => Ok((Claim::Relative { c }, format!("|x_k - x| <= {c} |x|"))),
            (Check::Rule(EventRule::Custom { .. }), _) => Err("custom rules are not certified".into()),
            (Check::Rule(EventRule::Quadratic(_)), _) => Err("quadratic rules (`rule = \"quadratic\"`) are not certified".into()),
            (Check::None, note) => Err(note.unwrap_or_else(|| "the strategy makes no claim over an interval".into())),
        }
    }

    /// The event rule of the claim: Lebesgue with `delta = limit`, or relative.
    pub fn rule(self) -> EventRule {
        match self {
            Claim::Deviation { limit } => EventRule::Lebesgue { delta: limit },
            Claim::Relative { c } => EventRule::Relative { c },
        }
    }

    /// A rigorous upper bound of `measured / allowed` over the boxes `x` of `x_k` and `e` of
    /// `e(t) = x(t) - x_k` (NaN when there is none). For the relative rule, `|x(t)|` is bounded
    /// below by the larger of `min |x_k + e|` over the boxes and `min |x_k| - max |e|`.
    pub fn ratio(self, x: &[Interval], e: &[Interval]) -> f64 {
        self.ratio_from(x, e, None)
    }

    /// [`ratio`](Self::ratio) for a deviation measured from the sample `x_k + q` the plant
    /// holds (`q` the box of the quantizer's error `q(x_k) - x_k`): `|e - q|` against the
    /// allowed `limit` or `c |x_k + e|`.
    pub fn ratio_from(self, x: &[Interval], e: &[Interval], q: Option<&[Interval]>) -> f64 {
        let dev = match q {
            Some(q) => norm(&e.iter().zip(q).map(|(a, b)| *a - *b).collect::<Vec<_>>()).hi,
            None => norm(e).hi,
        };
        let r = match self {
            Claim::Deviation { limit } => Interval::point(dev) / Interval::point(limit),
            Claim::Relative { c } => {
                let xe: Vec<Interval> = x.iter().zip(e).map(|(a, b)| *a + *b).collect();
                let by_box = norm(&xe).lo;
                let by_triangle = (Interval::point(norm(x).lo) - Interval::point(norm(e).hi)).lo;
                let lower = by_box.max(by_triangle);
                if lower <= 0.0 {
                    return f64::INFINITY;
                }
                Interval::point(dev) / (Interval::point(c) * Interval::point(lower))
            }
        };
        if r.is_empty() {
            f64::NAN
        } else {
            r.hi
        }
    }
}

/// The relative slack on a hold bound for the sampler's own floating-point evaluation (the
/// simulator computes `h` with `libm`, within a few ulps of the exact value the interval
/// arithmetic encloses).
const HOLD_SLACK: f64 = 1e-12;

/// An upper bound of the hold `h(x_k)` the strategy gives every `x_k` in the box `x`
/// (`inf` when none is finite), or why the strategy's holds cannot be bounded.
pub(crate) fn hold_upper(s: &Strategy, field: &Field, x: &[Interval]) -> Result<f64, String> {
    let h = hold_range(s, field, x)?;
    if h.is_empty() || h.hi.is_nan() {
        return Ok(f64::INFINITY);
    }
    Ok(h.hi * (1.0 + HOLD_SLACK))
}

/// A lower bound of the hold `h(x_k)` over the box `x` (0 when none is known).
pub(crate) fn hold_lower(s: &Strategy, field: &Field, x: &[Interval]) -> f64 {
    match hold_range(s, field, x) {
        Ok(h) if !h.is_empty() && h.lo.is_finite() => (h.lo * (1.0 - HOLD_SLACK)).max(0.0),
        _ => 0.0,
    }
}

/// The range of `h` over the box `x`, by the sampler's formula in interval arithmetic.
fn hold_range(s: &Strategy, field: &Field, x: &[Interval]) -> Result<Interval, String> {
    let r = norm(x);
    match s {
        Strategy::Periodic { period } => Ok(Interval::point(*period)),
        Strategy::SelfTriggered(t) => self_triggered(t, field, x, r),
        other => Err(format!("certify cannot bound the intervals of `{}`", other.describe())),
    }
}

/// The interval of `h` over `|x_k|` in `r`, by the sampler's formula
/// ([`selftrig_sampler::formula`]) in interval arithmetic.
fn self_triggered(t: &SelfTrigger, field: &Field, x: &[Interval], r: Interval) -> Result<Interval, String> {
    let r = Rounded(r);
    Ok(match t {
        // (9): (1/nu1) ln(1 + nu0/(nu2 r + nu3))
        SelfTrigger::Universal(u) => formula::universal(u.nu().map(pt), r).0,
        // (7): (1/L) ln(1 + delta/(M1 r + M2 wbar)), (9) with nu = (delta, L, M1, M2 wbar)
        SelfTrigger::Lebesgue(l) => formula::universal([pt(l.delta()), pt(l.l()), pt(l.m1()), pt(l.m2()) * pt(l.wbar())], r).0,
        SelfTrigger::Homogeneous(h) => formula::homogeneous(pt(h.tau_star()), pt(-0.5 * h.alpha()), r).0,
        SelfTrigger::IssGronwall(g) => {
            let (l, c, w) = g.constants();
            let fnorm = nominal_field_norm(field, x)?;
            formula::iss_gronwall([pt(l), pt(c), pt(w)], r, Rounded(fnorm)).0
        }
        // (14), (16): (1/nu1(r)) ln(1 + nu0(r)/(nu2(r) + nu3(r)))
        SelfTrigger::Functional { nu, .. } => formula::functional(nu_functions(nu, field, r.0)?.map(Rounded)).0,
        SelfTrigger::Isochronous(_) => return Err("certify cannot bound the isochronous sampler's intervals".into()),
        SelfTrigger::RegionTable(_) => return Err("a region table's intervals are certified where they are made (`certify --timing`)".into()),
    })
}

/// `|f(x_k, kappa(x_k), 0, eta)|` over the box `x`, at the nominal parameters (the
/// [`IssGronwall`](selftrig_sampler::IssGronwall) sampler's `fn_norm`).
fn nominal_field_norm(field: &Field, x: &[Interval]) -> Result<Interval, String> {
    let u = field.control(x);
    let zero = vec![Interval::point(0.0); field.nw];
    let args = field.args(x, &u, &zero, &field.nominal);
    if let Some(why) = field.control_undefined(x).or_else(|| field.undefined(&args)) {
        return Err(format!("the sampler's |f(x_k, kappa(x_k), 0, eta)| cannot be bounded: {why}"));
    }
    Ok(norm(&field.eval(&args)))
}

/// The enclosures of `nu0(r)` .. `nu3(r)` over `r` (at the nominal parameters).
fn nu_functions(nu: &[NuFn; 4], field: &Field, r: Interval) -> Result<[Interval; 4], String> {
    let mut z = vec![r];
    z.extend_from_slice(&field.nominal);
    let undefined = nu.iter().enumerate().find_map(|(i, f)| match f {
        NuFn::Expr(p) => p.undefined_on(&z).map(|u| (i, u)),
        NuFn::Table(_) => None,
    });
    if let Some((i, u)) = undefined {
        return Err(format!("nu{i}(r) is not defined for |x_k| in {r}: {u}"));
    }
    Ok(core::array::from_fn(|i| nu[i].eval_interval(&z)))
}
