//! What `certify` proves for a strategy, and the two bounds a box needs: the longest hold the
//! sampler can give a sample in the box, and the ratio measured / allowed over an enclosure.

use selftrig_expr::Interval;

use serde::Serialize;

use super::field::{norm, Field};
use super::{CertifyError, CertifyOptions};
use crate::scenario::NamedStrategy;
use crate::strategy::{EventRule, SelfTrigger, Strategy};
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
        match check_of(s) {
            (Check::Deviation { limit, text }, _) => Ok((Claim::Deviation { limit }, text)),
            (Check::Rule(EventRule::Lebesgue { delta }), _) => {
                Ok((Claim::Deviation { limit: delta }, format!("|x_k - x| <= {delta}")))
            }
            (Check::Rule(EventRule::Relative { c }), _) => Ok((Claim::Relative { c }, format!("|x_k - x| <= {c} |x|"))),
            (Check::Rule(EventRule::Custom { .. }), _) => Err("custom rules are not certified".into()),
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
        let dev = norm(e).hi;
        let r = match self {
            Claim::Deviation { limit } => Interval::point(dev) / Interval::point(limit),
            Claim::Relative { c } => {
                let xe: Vec<Interval> = x.iter().zip(e).map(|(a, b)| *a + *b).collect();
                let by_box = norm(&xe).lo;
                let by_triangle = (Interval::point(norm(x).lo) - Interval::point(dev)).lo;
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

/// The interval of `h` over `|x_k|` in `r`, by the sampler's formula in interval arithmetic.
fn self_triggered(t: &SelfTrigger, field: &Field, x: &[Interval], r: Interval) -> Result<Interval, String> {
    let one = Interval::point(1.0);
    let pt = Interval::point;
    Ok(match t {
        // (9): (1/nu1) ln(1 + nu0/(nu2 r + nu3))
        SelfTrigger::Universal(u) => {
            let [nu0, nu1, nu2, nu3] = u.nu();
            (one + pt(nu0) / (pt(nu2) * r + pt(nu3))).ln() / pt(nu1)
        }
        // Proposition 1: (1/L) ln(1 + delta/(M1 r + M2 wbar))
        SelfTrigger::Lebesgue(l) => {
            (one + pt(l.delta()) / (pt(l.m1()) * r + pt(l.m2()) * pt(l.wbar()))).ln() / pt(l.l())
        }
        SelfTrigger::Homogeneous(h) => pt(h.tau_star()) * (one + r.sqr()).pow(pt(-0.5 * h.alpha())),
        SelfTrigger::IssGronwall(g) => {
            let (l, c, w) = g.constants();
            let u = field.control(x);
            let zero = vec![Interval::point(0.0); field.nw];
            let fnorm = norm(&field.eval(&field.args(x, &u, &zero, &field.nominal)));
            (one + pt(l) * pt(c) * r / ((one + pt(c)) * (fnorm + pt(w)))).ln() / pt(l)
        }
        SelfTrigger::Functional { nu, .. } => {
            let mut z = vec![r];
            z.extend_from_slice(&field.nominal);
            let v: Vec<Interval> = nu.iter().map(|p| p.eval_interval(&z)).collect();
            (one + v[0] / (v[2] + v[3])).ln() / v[1]
        }
        SelfTrigger::Isochronous(_) => return Err("certify cannot bound the isochronous sampler's intervals".into()),
        SelfTrigger::RegionTable(_) => {
            return Err("a region table's intervals are certified where they are made (`certify --timing`)".into())
        }
    })
}

/// Largest number of consecutive losses `certify --losses` accepts (as the sampler crate's
/// `delay::MAX_LOSSES`).
pub const MAX_LOSSES: u32 = selftrig_sampler::delay::MAX_LOSSES;

/// The network bounds a certificate is proved against (fields alphabetical, as in the JSON).
///
/// With transmission delays up to `D` and at most `M` consecutive losses, the sample `x_k`
/// taken at `t_k` is in force from `t_k + d_k` (`d_k <= D`) until the next packet that
/// arrives: at most `h(x_k) + M h_sup + D` after `t_k`, `h_sup` the hold's upper bound over
/// the whole region. Until `t_k + d_k` the input is that of the sample in force before, and
/// since the claim held for it at `t_k`, that sample lies within the claim's limit of `x_k`
/// (deviation claim: `|x_{k-1} - x_k| <= limit`; relative claim: `|x_{k-1} - x_k| <= c |x_k|`).
/// The claim `|x_k - x(t)|` is then proved over `[0, h + M h_sup + D]` in two phases: on
/// `[0, D]` with the input box the hull of both inputs (a first-order enclosure, valid for any
/// input signal with values in the box, so for any switch time `d_k <= D`), then with
/// `kappa(x_k)` from the enclosure of `e(D)`. The derivation is that of `selftrig_sampler::delay`; it
/// needs every packet to arrive before the next sample, so a box is proved only when
/// `D <= h(x_k)` for every `x_k` in it (a lower bound of the hold by the same formula).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Network {
    /// `D` \[s\].
    pub delay: f64,
    /// `M`.
    pub losses: u32,
}

impl Network {
    /// The bounds of `o`, checked; `None` when both are 0 (today's single hold).
    pub(crate) fn of(o: &CertifyOptions) -> Result<Option<Network>, CertifyError> {
        if !(o.delay.is_finite() && o.delay >= 0.0) {
            return Err(CertifyError::Delay(o.delay));
        }
        if o.losses > MAX_LOSSES {
            return Err(CertifyError::Losses { losses: o.losses, limit: MAX_LOSSES });
        }
        Ok((o.delay > 0.0 || o.losses > 0).then_some(Network { delay: o.delay, losses: o.losses }))
    }
}

/// `t + M h_sup + D`, rounded up (the hold a sample may stay in force under `o`'s network).
pub(crate) fn stretched_hold(t: f64, h_sup: f64, o: &CertifyOptions) -> f64 {
    if o.delay == 0.0 && o.losses == 0 {
        return t;
    }
    let extra = Interval::point(f64::from(o.losses)) * Interval::point(h_sup) + Interval::point(o.delay);
    (Interval::point(t) + extra).hi
}

/// The hull of `u = kappa(X)` and the stale input `kappa(X + [-rho, rho]^n)`, `rho` the
/// claim's bound of `|x_{k-1} - x_k|` over the box (`limit`, or `c max |x_k|`).
pub(crate) fn delayed_input(field: &Field, claim: Claim, x: &[Interval], u: &[Interval]) -> Vec<Interval> {
    let rho = match claim {
        Claim::Deviation { limit } => Interval::point(limit),
        Claim::Relative { c } => Interval::point(c) * Interval::point(norm(x).hi),
    };
    let stale: Vec<Interval> = x.iter().map(|v| *v + Interval::new(-rho.hi, rho.hi)).collect();
    field.control(&stale).iter().zip(u).map(|(a, b)| a.hull(*b)).collect()
}
