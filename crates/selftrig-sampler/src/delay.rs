//! The tuning rule under transmission delays and packet losses.
//!
//! # Setting
//!
//! The sensor samples `x_k` at `t_k` and computes `t_{k+1} = t_k + h(x_k)` ((9)); the packet
//! reaches the actuator at `a_k = t_k + d_k`, `0 <= d_k <= D`, and `kappa(x_k)` is applied
//! from `a_k` until the next packet arrives. The sample *in force* at time `t` is the one
//! whose input is applied. The proof of Proposition 1 and Theorem 1 uses Lemma 1's bound
//! (6) only through `L |x_applied - x(t)| <= delta` at every `t` (the perturbation it
//! bounds), so that is the condition to keep.
//!
//! # Derivation
//!
//! Lemma 1's bound (6), `|g(t)| <= C (e^{L (t - t_k)} - 1)` for `g = x(t) - x_k` and
//! `C = M1 |x_k| + M2 wbar`, is the solution of the comparison equation
//! `phi' = L phi + L C`, `phi(0) = 0` ((17)-(20)): it rests on
//! `|f(x, kappa(x_k), w)| <= L (|x_k - x| + C)`, with `L = L_{f,u} L_{kappa,x}`.
//!
//! Under a delay the input on `[t_k, a_k)` is still `kappa(x_{k-1})`, and
//!
//! ```text
//! |f(x, kappa(x_{k-1}), w)| <= |f(x, kappa(x_k), w)| + L_{f,u} L_{kappa,x} |x_{k-1} - x_k|
//!                           <= L (|g| + C) + delta,
//! ```
//!
//! because `x_k = x(t_k)` and `t_k` lies in the stretch where `x_{k-1}` is in force (so
//! `L |x_{k-1} - x(t_k)| <= delta` by induction), provided every packet arrives before the
//! next sample: `D <= h(x)` on the region, which [`max_delay`] checks and caps at. (Both
//! samples lie in the region `|x| <= R` where `L` holds.) The comparison equation gains the
//! forcing `delta` on `[0, d]`:
//!
//! ```text
//! phi' = L phi + L C + delta 1[0, d](s),    phi(0) = 0,
//! phi(tau) = C (e^{L tau} - 1) + (delta/L)(e^{L tau} - e^{L (tau - d)}),   tau >= d,
//! ```
//!
//! which increases in `d` and in `tau`. The sample `x_k` stays in force until
//! `a_{k+1} <= t_k + h(x_k) + D`, so the worst case is `d = D`, `tau = h + D`. With
//! `E(r) = e^{L h(r)} = (1 + nu0/(nu2 r + nu3))^(L/nu1)` the condition `L phi <= delta`
//! is the delay-aware rule
//!
//! ```text
//! (M1 r + M2 wbar) L [E(r) e^{L D} - 1] + delta E(r) (e^{L D} - 1) <= delta,   r in [0, R].
//! ```
//!
//! At `D = 0` it is (8). The second term is the stale input's forcing; the rule without it
//! (the first term alone) does not follow from Lemma 1. For `D > 0` the first term grows like
//! `L M1 r (e^{L D} - 1)` as `r -> inf`, so the supremum must be over a bounded region
//! `[0, R]`, `R` the radius where `L` holds.
//!
//! # Losses
//!
//! With at most `m` consecutive losses, `kappa(x_k)` may stay in force through the next `m`
//! intervals (each at most `h_sup = h(0) = h_max`, (12)), so until
//! `t_k + h(x_k) + m h_sup + D`. The stale input at `t_k` is that of some earlier sample in
//! force at `t_k`, still within `delta/L` of `x_k`, so the forcing is the same. Evaluating
//! `phi` at `tau = h + m h_sup + D` gives the rule with `E(r)` replaced by
//! `E(r) e^{L m h_sup}` **in both terms** (stretching only the first does not follow).
//!
//! # The input before the first packet
//!
//! Until the first packet arrives the plant runs with the network's initial input `u0`, not
//! with the input of an earlier sample within the claim. For a sample `x_k` whose packet is
//! the first to arrive, the stale input's forcing on `[0, d]` is
//! `|f(x, u0, w) - f(x, kappa(x_k), w)| <= L_{f,u} |u0 - kappa(x_k)| =: sigma0` instead of
//! `delta` (with `L_{f,u}` a bound along the segment from `u0` to `kappa(x_k)`). The rule
//! takes the larger forcing, `sigma = max(delta, sigma0)`, in its second term:
//!
//! ```text
//! (M1 r + M2 wbar) L [E'(r) e^{L D} - 1] + sigma E'(r) (e^{L D} - 1) <= delta,   r in [0, R].
//! ```
//!
//! [`NetworkBounds::with_initial_forcing`] sets `sigma0` (0 by default: an initial input within
//! the claim, such as `kappa(x_0)`). At `D = 0` the term vanishes: every packet is applied at
//! its sample and `u0` is never in force while a sample is.
//!
//! # The supremum
//!
//! On the bounded region `[0, R]` the supremum is searched in `r` itself (`sup_on_ball`: a
//! branch and bound whose bound on a cell `[a, b]` takes `C` at `b` and `E` at `a`, both
//! monotone). The variable `x = nu0/(nu2 r + nu3)` of [`TuningRule::check`] is not used
//! there: for a tiny `nu2` (which `tune --delay` can choose when the region, not the rule's
//! behaviour at infinity, binds) its coefficients `L M1 nu0/nu2` and `-L M1 nu3/nu2` cancel
//! catastrophically. On the unbounded region (only `D = 0`, `m = 0` can hold) it is
//! [`TuningRule::check`]'s search, written for (8) in the notation of [`crate::tuning`]
//! (`L (M1 r + M2 wbar) = A/x + B`, `E = 1 + g2`, `E - 1 = x g1`, stretched by
//! `k = e^{L (m h_sup + D)}` and `q = e^{L m h_sup}`:
//! `F = k A g1 + (k B + delta (k - q)) g2 + (k - 1) A / x + (k - 1) B + delta (k - q)`; the
//! forcing `delta` there is not raised to `sigma`: with `D = 0` it is multiplied by
//! `k - q = 0`, and with `D > 0` the supremum is infinite anyway).
//!
//! # The largest delay
//!
//! At one `r`, with `E' = E(r) e^{L m h_sup}` and `CL = L (M1 r + M2 wbar)`, the rule
//! solves for the delay in closed form: `e^{L D} <= (delta + sigma E' + CL)/(E' (CL + sigma))`.
//! [`max_delay`] bisects `D` with the certified check over `[0, R]` (each closed-form value
//! at one `r` bounds it above), and caps the result at the shortest interval on the region,
//! `h(R)`.

use crate::error::{non_negative, positive, SamplerError};
use crate::{TuningCheck, TuningRule, Universal};

/// Largest number of consecutive losses accepted: more is no longer a bound a tuning can
/// meet (each loss multiplies the rule by `e^{L h_max}`), and it keeps `m h_max` finite.
pub const MAX_LOSSES: u32 = 1_000_000;

/// The network's bounds for the delay-aware rule.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NetworkBounds {
    delay: f64,
    losses: u32,
    radius: f64,
    initial_forcing: f64,
}

impl NetworkBounds {
    /// The largest delay `D >= 0` (finite), the most consecutive losses `m`
    /// (at most [`MAX_LOSSES`]) and the region's radius `R > 0` (`+inf` allowed: then
    /// only `D = 0`, `m = 0` can hold).
    ///
    /// # Errors
    ///
    /// [`SamplerError::NotFinite`] or [`SamplerError::Negative`] naming `"delay"`;
    /// [`SamplerError::NotPositive`] naming `"radius"` (or `"losses"` above the limit).
    pub fn new(delay: f64, losses: u32, radius: f64) -> Result<Self, SamplerError> {
        non_negative("delay", delay)?;
        if radius.is_nan() || radius <= 0.0 {
            return Err(SamplerError::NotPositive { name: "radius", value: radius });
        }
        if losses > MAX_LOSSES {
            return Err(SamplerError::NotPositive { name: "losses", value: f64::from(losses) });
        }
        Ok(Self { delay, losses, radius, initial_forcing: 0.0 })
    }

    /// The network with `sigma0`, the forcing of the input in force before the first packet
    /// (see the [module docs](self)): a bound of `L_{f,u} |u0 - kappa(x_k)|` over the samples
    /// that can be taken before it arrives.
    ///
    /// # Errors
    ///
    /// [`SamplerError::NotFinite`] or [`SamplerError::Negative`] naming `"initial forcing"`.
    pub fn with_initial_forcing(self, sigma0: f64) -> Result<Self, SamplerError> {
        non_negative("initial forcing", sigma0)?;
        Ok(Self { initial_forcing: sigma0, ..self })
    }

    /// `sigma0`.
    pub fn initial_forcing(&self) -> f64 {
        self.initial_forcing
    }

    /// `sigma = max(delta, sigma0)`: the stale input's forcing under `rule`.
    pub fn forcing(&self, rule: &TuningRule) -> f64 {
        rule.delta().max(self.initial_forcing)
    }

    /// `D`.
    pub fn delay(&self) -> f64 {
        self.delay
    }

    /// `m`.
    pub fn losses(&self) -> u32 {
        self.losses
    }

    /// `R`.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    fn with_delay(self, delay: f64) -> Self {
        Self { delay, ..self }
    }
}

/// Result of [`check`]: the certified supremum of the delay-aware rule over `[0, R]` and
/// the arrival condition `D <= h(R)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DelayCheck {
    /// The rule's supremum (as [`TuningRule::check`] reports it; `argmax` in `[0, R]`).
    pub check: TuningCheck,
    /// `h(R)`: the shortest interval on the region.
    pub h_min: f64,
    /// `D <= h(R)`: every packet arrives before the next sample.
    pub arrives: bool,
    /// `check.upper <= delta` and `arrives`: the rule holds at `D`, certified.
    pub satisfied: bool,
}

/// `(k, q) = (e^{L (m h_sup + D)}, e^{L m h_sup})` and `x_lo = nu0/(nu2 R + nu3)`.
fn stretch(rule: &TuningRule, s: &Universal, net: &NetworkBounds) -> (f64, f64, f64) {
    let l = rule.l();
    let held = f64::from(net.losses) * s.h_max();
    let q = libm::exp(l * held);
    let k = libm::exp(l * (held + net.delay));
    let [nu0, _, nu2, nu3] = s.nu();
    let x_lo = if net.radius == f64::INFINITY { 0.0 } else { nu0 / (nu2 * net.radius + nu3) };
    (k, q, x_lo)
}

/// The delay-aware rule's left-hand side at one `r` (see the [module docs](self)):
/// `(M1 r + M2 wbar) L [E' e^{L D} - 1] + sigma E' (e^{L D} - 1)`, `E' = E(r) e^{L m h_sup}`.
pub fn value_at(rule: &TuningRule, s: &Universal, net: &NetworkBounds, r: f64) -> f64 {
    let l = rule.l();
    let cl = l * (rule.m1() * r.abs() + rule.m2() * rule.wbar());
    let e = libm::exp(l * (s.interval(r) + f64::from(net.losses) * s.h_max()));
    let g = libm::exp(l * net.delay);
    cl * (e * g - 1.0) + net.forcing(rule) * e * (g - 1.0)
}

/// Certified check of the delay-aware rule for the sampler `s` under `net`: on a bounded
/// region by [`sup_on_ball`] (in `r`, no cancellation), on the unbounded one (only `D = 0`,
/// `m = 0` can hold there) by [`TuningRule::check`]'s search in `x = nu0/(nu2 r + nu3)`.
pub fn check(rule: &TuningRule, s: &Universal, net: &NetworkBounds) -> DelayCheck {
    let check = if net.radius.is_finite() {
        sup_on_ball(rule, s, net)
    } else {
        let (k, q, x_lo) = stretch(rule, s, net);
        rule.check_stretched(s, k, q, x_lo)
    };
    let h_min = s.interval(net.radius);
    let arrives = net.delay <= h_min;
    DelayCheck { check, h_min, arrives, satisfied: check.upper <= rule.delta() && arrives }
}

/// Most evaluations of [`sup_on_ball`]'s branch and bound (the cells left then count with
/// their bounds, so the result stays certified, only less tight).
const MAX_EVALUATIONS: usize = 200_000;

/// The supremum of the delay-aware rule over `r in [0, R]` by branch and bound in `r`.
///
/// On a cell `[a, b]` the left-hand side `C(r) L [E'(r) g - 1] + sigma E'(r) (g - 1)` is at
/// most `C(b) L [E'(a) g - 1] + sigma E'(a) (g - 1)`: `C(r) = M1 r + M2 wbar` increases,
/// `E'(r) = e^{L (h(r) + m h_sup)}` decreases (`h` decreases in `r`), and `g = e^{L D} >= 1`.
/// The bound is widened by `1e-12` relative for rounding. Searching in `r` itself keeps
/// tunings with a tiny `nu2` exact, where the variable `x = nu0/(nu2 r + nu3)` of
/// [`TuningRule::check`] cancels catastrophically. Depth-first with a fixed stack (no
/// allocation); a cell is retired when its bound cannot beat the best value by more than
/// `1e-10` relative, when its bound is at most `delta` (it cannot break the rule: `upper`
/// then bounds the supremum without being tight), or when it is `2^-64 R` wide.
fn sup_on_ball(rule: &TuningRule, s: &Universal, net: &NetworkBounds) -> TuningCheck {
    let l = rule.l();
    let g = libm::exp(l * net.delay);
    let held = f64::from(net.losses) * s.h_max();
    let e = |r: f64| libm::exp(l * (s.interval(r) + held));
    let c = |r: f64| l * (rule.m1() * r + rule.m2() * rule.wbar());
    let sigma = net.forcing(rule);
    let bound = |a: f64, b: f64| {
        let ea = e(a);
        let ub = (c(b) * (ea * g - 1.0) + sigma * ea * (g - 1.0)) * (1.0 + 1e-12);
        if ub.is_nan() {
            f64::INFINITY
        } else {
            ub
        }
    };
    let radius = net.radius;
    let mut best = (0.0, value_at(rule, s, net, 0.0));
    let at_r = value_at(rule, s, net, radius);
    if at_r > best.1 || at_r.is_nan() {
        best = (radius, at_r);
    }
    let mut retired = f64::NEG_INFINITY;
    let mut stack = [(0.0f64, 0.0f64); 72];
    stack[0] = (0.0, radius);
    let (mut n, mut evaluations) = (1usize, 2usize);
    while n > 0 && best.1.is_finite() {
        n -= 1;
        let (a, b) = stack[n];
        let ub = bound(a, b);
        let m = 0.5 * (a + b);
        let fm = value_at(rule, s, net, m);
        evaluations += 1;
        if fm > best.1 || fm.is_nan() {
            best = (m, fm);
        }
        let tol = 1e-10 * best.1.abs().max(rule.delta());
        // Settled: the cell cannot beat the best value found, or cannot break the rule.
        let settled = ub <= best.1 + tol || ub <= rule.delta() || b - a <= radius * 5.42e-20;
        if settled || n + 2 > stack.len() || evaluations >= MAX_EVALUATIONS {
            retired = retired.max(ub);
            continue;
        }
        stack[n] = (m, b);
        stack[n + 1] = (a, m);
        n += 2;
    }
    for &(a, b) in &stack[..n] {
        retired = retired.max(bound(a, b));
    }
    let value = if best.1.is_nan() { f64::INFINITY } else { best.1 };
    let upper = if value.is_finite() { value.max(retired) } else { f64::INFINITY };
    TuningCheck { value, upper, argmax: crate::Argmax::At(best.0), satisfied: value <= rule.delta() }
}

/// The largest delay at one `r` (closed form; `None` when even `D = 0` fails there).
fn delay_at(rule: &TuningRule, s: &Universal, net: &NetworkBounds, r: f64) -> Option<f64> {
    let l = rule.l();
    let (delta, sigma) = (rule.delta(), net.forcing(rule));
    let cl = l * (rule.m1() * r + rule.m2() * rule.wbar());
    let e = libm::exp(l * (s.interval(r) + f64::from(net.losses) * s.h_max()));
    let ratio = (delta + sigma * e + cl) / (e * (cl + sigma));
    (ratio >= 1.0).then(|| libm::log(ratio) / l)
}

/// Result of [`max_delay`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MaxDelay {
    /// The largest delay the rule tolerates on `[0, R]` (certified: the check at this `D`
    /// passes), before the cap.
    pub by_rule: f64,
    /// `h(R)`, the shortest interval on the region: packets must arrive before the next
    /// sample.
    pub cap: f64,
    /// `min(by_rule, cap)`: the tolerated delay.
    pub d_max: f64,
    /// `cap < by_rule`: the arrival condition, not the rule, limits the delay.
    pub capped: bool,
}

/// The largest delay `D` that the tuning `s` tolerates on `|x| <= radius` with at most
/// `losses` consecutive losses and an initial input within the claim; `None` when the rule
/// fails already at `D = 0` (or the radius is infinite). [`max_delay_on`] with
/// `NetworkBounds::new(0.0, losses, radius)`.
///
/// # Errors
///
/// As [`NetworkBounds::new`] (with `D = 0`).
pub fn max_delay(rule: &TuningRule, s: &Universal, losses: u32, radius: f64) -> Result<Option<MaxDelay>, SamplerError> {
    max_delay_on(rule, s, &NetworkBounds::new(0.0, losses, radius)?)
}

/// The largest delay `D` that the tuning `s` tolerates under `net` (its losses, radius and
/// initial forcing; its own delay is not read); `None` when the rule fails already at
/// `D = 0` (or the radius is infinite).
///
/// # Errors
///
/// [`SamplerError::NotPositive`] naming `"h(R)"` when the shortest interval is not positive.
pub fn max_delay_on(rule: &TuningRule, s: &Universal, net: &NetworkBounds) -> Result<Option<MaxDelay>, SamplerError> {
    let net = net.with_delay(0.0);
    let radius = net.radius;
    if !radius.is_finite() || check(rule, s, &net).check.upper > rule.delta() {
        return Ok(None);
    }
    // Upper bracket: the closed form at a few radii (each bounds the answer above).
    let at = |r: f64| delay_at(rule, s, &net, r).unwrap_or(0.0);
    let mut hi = at(0.0).min(at(radius));
    if let crate::Argmax::At(r) = check(rule, s, &net).check.argmax {
        hi = hi.min(at(r.min(radius)));
    }
    let holds = |d: f64| check(rule, s, &net.with_delay(d)).check.upper <= rule.delta();
    let mut lo = 0.0;
    if holds(hi) {
        lo = hi;
    } else {
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if !(mid > lo && mid < hi) || hi - lo <= 1e-12 * hi {
                break;
            }
            if holds(mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
    }
    let cap = s.interval(radius);
    positive("h(R)", cap)?;
    Ok(Some(MaxDelay { by_rule: lo, cap, d_max: lo.min(cap), capped: cap < lo }))
}
