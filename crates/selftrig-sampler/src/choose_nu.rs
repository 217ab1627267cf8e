//! Choosing `nu` for Theorem 1 from the design constants (`selftrig tune`).
//!
//! With `nu1 = L` and `nu0` given, `nu3` is fixed by the requested longest interval
//! ((12)): `h_max = (1/L) ln(1 + nu0/nu3)`, so `nu3 = nu0 / (e^{L h_max} - 1)`. The
//! left-hand side of the tuning rule ((8)) decreases in `nu2` for every `r`
//! (the bracket does), so its supremum does too; `nu2` is the smallest value whose certified
//! supremum is at most `delta`, found by bisection in `log nu2`. As `nu2 -> inf` the supremum
//! tends to its value at `r = 0`, `M2 wbar L [(1 + nu0/nu3)^(L/nu1) - 1] =
//! M2 wbar L (e^{L h_max} - 1)`: the request is feasible only when that is below `delta`.

use crate::delay::NetworkBounds;
use crate::error::{non_negative, positive, SamplerError};
use crate::{TuningCheck, TuningRule, Universal};
use core::fmt;

/// `nu0` and `h_max` checked, and `(e^{L h_max} - 1, nu3)` with `nu3 = nu0 / (e^{L h_max} - 1)`,
/// the `nu3` that makes `h(0) = h_max` for `nu1 = L` ((12)).
fn nu3_for(rule: &TuningRule, nu0: f64, h_max: f64) -> Result<(f64, f64), TuneError> {
    positive("nu0", nu0)?;
    positive("h_max", h_max)?;
    let growth = libm::expm1(rule.l() * h_max);
    non_negative("e^(L h_max) - 1", growth)?;
    let nu3 = nu0 / growth;
    positive("nu3", nu3)?;
    Ok((growth, nu3))
}

/// Why no `nu` meets a request.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TuneError {
    /// A constant of the request is not valid.
    Invalid(SamplerError),
    /// Even `nu2 -> inf` leaves the tuning rule above `delta`: the disturbance term at
    /// `r = 0`, `M2 wbar L (e^{L h_max} - 1)`, is `floor >= delta`. The longest `h_max` that
    /// can be met is `h_max_limit`.
    Infeasible {
        /// `M2 wbar L (e^{L h_max} - 1)`.
        floor: f64,
        /// `delta`.
        delta: f64,
        /// `(1/L) ln(1 + delta/(M2 wbar L))`: the supremum of feasible `h_max`.
        h_max_limit: f64,
    },
    /// No `nu2` meets the delay-aware rule ([`tune_delayed`]): as `nu2 -> inf` it tends to
    /// `floor >= delta`, or the smallest `nu2` that meets it has its shortest interval
    /// `h_min = h(R)` below the delay (packets would overtake the next sample).
    DelayInfeasible {
        /// The rule's limit as `nu2 -> inf` (or its value at the smallest `nu2`).
        floor: f64,
        /// `delta`.
        delta: f64,
        /// `D`.
        delay: f64,
        /// `h(R)` of the smallest `nu2` (`NaN` when no `nu2` meets the rule).
        h_min: f64,
    },
}

impl fmt::Display for TuneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TuneError::Invalid(e) => write!(f, "{e}"),
            TuneError::Infeasible { floor, delta, h_max_limit } => write!(
                f,
                "no nu meets the request: with the disturbance, the tuning rule at r = 0 is \
                 M2 wbar L (e^(L h_max) - 1) = {floor} >= delta = {delta} for every nu2; \
                 h_max must be below {h_max_limit} s"
            ),
            TuneError::DelayInfeasible { floor, delta, delay, h_min } if floor < delta => write!(
                f,
                "no nu meets the request under delay {delay} s: the shortest interval h(R) = \
                 {h_min} s of the smallest nu2 is below the delay, so packets would arrive \
                 after the next sample"
            ),
            TuneError::DelayInfeasible { floor, delta, delay, .. } => write!(
                f,
                "no nu meets the request under delay {delay} s: as nu2 -> inf the \
                 delay-aware rule tends to {floor} >= delta = {delta}; shorten h_max, the \
                 delay or the radius"
            ),
        }
    }
}

impl core::error::Error for TuneError {}

impl From<SamplerError> for TuneError {
    fn from(e: SamplerError) -> Self {
        TuneError::Invalid(e)
    }
}

/// The chosen sampler and its tuning-rule check.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tuned {
    /// `nu = (nu0, L, nu2, nu3)`.
    pub sampler: Universal,
    /// The tuning rule's value for it (`satisfied` is true and `upper <= delta`).
    pub check: TuningCheck,
}

/// Choose `nu = (nu0, L, nu2, nu3)` for `rule` (which holds `L`, `M1`, `M2`, `wbar`,
/// `delta`) with the longest interval `h_max`.
///
/// # Errors
///
/// [`TuneError::Invalid`] for `nu0 <= 0`, `h_max <= 0` (or not finite),
/// [`TuneError::Infeasible`] when no `nu2` satisfies the rule.
pub fn tune(rule: &TuningRule, nu0: f64, h_max: f64) -> Result<Tuned, TuneError> {
    let (growth, nu3) = nu3_for(rule, nu0, h_max)?;
    let l = rule.l();
    let floor = rule.m2() * rule.wbar() * l * growth;
    if floor >= rule.delta() {
        let h_max_limit = if rule.m2() * rule.wbar() > 0.0 { libm::log1p(rule.delta() / (rule.m2() * rule.wbar() * l)) / l } else { f64::INFINITY };
        return Err(TuneError::Infeasible { floor, delta: rule.delta(), h_max_limit });
    }
    match min_nu2(rule, nu0, l, nu3) {
        Some((sampler, check)) => Ok(Tuned { sampler, check }),
        None => Err(TuneError::Infeasible { floor, delta: rule.delta(), h_max_limit: f64::NAN }),
    }
}

/// The smallest `nu2` for which `(nu0, nu1, nu2, nu3)` satisfies `rule` (certified upper
/// bound of the supremum at most `delta`), with the sampler and its check; `None` when no
/// finite `nu2` does. The tuning rule decreases in `nu2`, so this is a bisection in
/// `log nu2`, to `1e-12` relative.
pub fn min_nu2(rule: &TuningRule, nu0: f64, nu1: f64, nu3: f64) -> Option<(Universal, TuningCheck)> {
    min_nu2_by(
        |s| {
            let c = rule.check(s);
            (c.upper <= rule.delta()).then_some(c)
        },
        nu0,
        nu1,
        nu3,
    )
}

/// The smallest `nu2` whose sampler passes `passes` (which must be monotone: passing at
/// `nu2` implies passing at every larger one), by bisection in `log nu2` to `1e-12`
/// relative.
fn min_nu2_by<C>(passes: impl Fn(&Universal) -> Option<C>, nu0: f64, nu1: f64, nu3: f64) -> Option<(Universal, C)> {
    let holds = |nu2: f64| -> Option<(Universal, C)> {
        let s = Universal::new([nu0, nu1, nu2, nu3]).ok()?;
        passes(&s).map(|c| (s, c))
    };
    // Bracket: hi satisfies the rule, lo does not (or is tiny).
    let mut hi = 1.0f64;
    while holds(hi).is_none() {
        hi *= 2.0;
        if hi > 1e300 {
            return None;
        }
    }
    let mut lo = hi / 2.0;
    while lo > 1e-300 && holds(lo).is_some() {
        hi = lo;
        lo /= 2.0;
    }
    for _ in 0..200 {
        let mid = libm::sqrt(lo * hi);
        if !(mid > lo && mid < hi) || hi / lo < 1.0 + 1e-12 {
            break;
        }
        if holds(mid).is_some() {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    holds(hi)
}

/// Choose `nu = (nu0, L, nu2, nu3)` as [`tune`] does, for the delay-aware rule of
/// [`crate::delay`] under `net` (the smallest `nu2` whose certified supremum over
/// `[0, R]` is at most `delta`). The rule decreases in `nu2` for every `r` (it increases in
/// `E(r)`), so the bisection applies. As `nu2 -> inf` it tends to the larger of its value at
/// `r = 0` and `L (M1 R + M2 wbar)(k - 1) + sigma (k - q)` at `r = R`
/// (`k = e^{L (m h_max + D)}`, `q = e^{L m h_max}`, `sigma` the stale input's forcing,
/// [`NetworkBounds::forcing`]): the request is feasible only when both are below `delta`.
///
/// # Errors
///
/// As [`tune`]; [`TuneError::DelayInfeasible`] when no `nu2` meets the rule or the
/// shortest interval `h(R)` of the smallest `nu2` is below `D` (a larger `nu2` only
/// shortens it).
pub fn tune_delayed(rule: &TuningRule, nu0: f64, h_max: f64, net: &NetworkBounds) -> Result<Tuned, TuneError> {
    let (growth, nu3) = nu3_for(rule, nu0, h_max)?;
    let l = rule.l();
    let delta = rule.delta();
    let held = f64::from(net.losses()) * h_max;
    let (k, q) = (libm::exp(l * (held + net.delay())), libm::exp(l * held));
    let e0 = q * (1.0 + growth);
    let g = libm::exp(l * net.delay());
    let sigma = net.forcing(rule);
    let at_zero = l * rule.m2() * rule.wbar() * (e0 * g - 1.0) + sigma * e0 * (g - 1.0);
    let at_radius = l * (rule.m1() * net.radius() + rule.m2() * rule.wbar()) * (k - 1.0) + sigma * (k - q);
    let floor = at_zero.max(at_radius);
    let infeasible = |floor: f64, h_min: f64| TuneError::DelayInfeasible { floor, delta, delay: net.delay(), h_min };
    if floor.is_nan() || floor >= delta {
        return Err(infeasible(floor, h_max));
    }
    let passes = |s: &Universal| {
        let c = crate::delay::check(rule, s, net);
        (c.check.upper <= delta).then_some(c)
    };
    let (sampler, c) = min_nu2_by(passes, nu0, l, nu3).ok_or(infeasible(floor, f64::NAN))?;
    if !c.arrives {
        return Err(infeasible(c.check.upper, c.h_min));
    }
    Ok(Tuned { sampler, check: c.check })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_table1_request() {
        // delta = 2.8, L = 61.1945, nu0 = 0.42, h_max = 211.6 ms, M1 = 1, wbar = 0.
        let rule = TuningRule::new(61.1945, 1.0, 0.0, 2.8, 0.0).unwrap();
        let t = tune(&rule, 0.42, 0.2116).unwrap();
        let [nu0, nu1, nu2, nu3] = t.sampler.nu();
        assert_eq!((nu0, nu1), (0.42, 61.1945));
        // nu3 = 0.42/(e^(61.1945 * 0.2116) - 1) ~ 1.0e-6 (the paper's value), 1% tolerance.
        assert!((nu3 / 1e-6 - 1.0).abs() < 0.01, "nu3 = {nu3}");
        // p = 1, no disturbance: sup = L M1 nu0 / nu2 at r -> inf, so nu2 = L nu0 / delta.
        let want = 61.1945 * 0.42 / 2.8;
        assert!((nu2 / want - 1.0).abs() < 1e-9, "nu2 = {nu2} vs {want}");
        assert!(nu2 <= 10.0);
        assert!(t.check.satisfied && t.check.upper <= 2.8);
        // The bisection returned the smallest such nu2: 1e-6 less fails.
        let less = Universal::new([0.42, 61.1945, nu2 * (1.0 - 1e-6), nu3]).unwrap();
        assert!(!rule.check(&less).satisfied);
    }

    #[test]
    fn disturbance_makes_long_intervals_infeasible() {
        let rule = TuningRule::new(61.1945, 2.414, 1.0, 2.8, 0.6).unwrap();
        // floor = 0.6 * 61.1945 * (e^(61.1945 h) - 1) >= 2.8 when h >= ln(1 + 2.8/36.7)/61.19.
        let limit = (2.8f64 / (0.6 * 61.1945)).ln_1p() / 61.1945;
        let e = tune(&rule, 0.14, 2.0 * limit).unwrap_err();
        match e {
            TuneError::Infeasible { h_max_limit, .. } => assert!((h_max_limit - limit).abs() < 1e-15),
            other => panic!("{other:?}"),
        }
        // Just below the limit it is feasible, and the result satisfies the rule.
        let t = tune(&rule, 0.14, 0.9 * limit).unwrap();
        assert!(rule.check(&t.sampler).upper <= 2.8);
    }

    #[test]
    fn bad_requests() {
        let rule = TuningRule::new(10.0, 1.0, 0.0, 1.0, 0.0).unwrap();
        assert!(matches!(tune(&rule, 0.0, 0.1), Err(TuneError::Invalid(e)) if e.name() == "nu0"));
        assert!(matches!(tune(&rule, 0.1, -1.0), Err(TuneError::Invalid(e)) if e.name() == "h_max"));
        assert!(matches!(tune(&rule, 0.1, f64::NAN), Err(TuneError::Invalid(e)) if e.name() == "h_max"));
    }

    #[test]
    fn every_returned_nu_satisfies_the_rule() {
        // A grid of requests, p = 1 (nu1 = L): every result is certified.
        for &(m1, m2, wbar) in &[(1.0, 0.0, 0.0), (2.4, 1.0, 0.3), (11.0, 3.0, 0.6)] {
            for &delta in &[0.5, 2.8, 10.0] {
                for &h in &[1e-4, 1e-3, 1e-2, 0.2] {
                    let rule = TuningRule::new(61.1945, m1, m2, delta, wbar).unwrap();
                    if let Ok(t) = tune(&rule, 0.15 * delta, h) {
                        assert!(rule.check(&t.sampler).upper <= delta);
                        assert!((t.sampler.h_max() / h - 1.0).abs() < 1e-9, "h_max");
                    }
                }
            }
        }
    }
}
