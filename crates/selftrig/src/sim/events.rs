//! Event functions on the dense output of one step: the polynomial rules (`relative`,
//! `lebesgue`, `quadratic`) as degree-8 polynomials in `theta`, the custom rule's enclosure
//! over the Bernstein box of the states, the point check of a periodic (PETC) rule, the
//! dynamic rule's `eta + theta g` (Girard 2015) by the same enclosures, the check of a
//! monitored rule, and the largest deviation `|x_k - x(t)|` of a step.

use crate::sim::bernstein::{first_nonneg, first_nonneg_padded, max_on, quartic_range, Enclosure, Padded, Poly8};
use crate::sim::error::EventStartError;
use crate::sim::ode::Dopri5;
use crate::strategy::{DynamicRule, EventRule, Quadratic};
use selftrig_expr::{Interval, Program};

/// The worst instant of a monitored event rule `|x_k - x| <= c |x|` (relative) or
/// `|x_k - x| <= delta` (Lebesgue), over the dense output of a whole run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RuleCheck {
    /// `|x_k - x|` divided by its allowed value (`c |x|` or `delta`) at the worst instant:
    /// the rule holds when this is at most 1.
    pub ratio: f64,
    /// `|x_k - x|` minus its allowed value there (state units).
    pub excess: f64,
    /// The worst instant [s].
    pub t: f64,
}

/// What the integration searches on the dense output of every accepted step: the first
/// `theta` in `(0, 1]` of the last step of `integ` at which the rule fires for the sample
/// `xk`, `None` when it is proved not to fire on the step.
pub(crate) trait EventSearch {
    /// The first `theta` of the step at which the rule fires.
    fn first_event(&mut self, integ: &Dopri5, xk: &[f64]) -> Option<f64>;
}

impl EventSearch for EventWatch<'_> {
    #[inline]
    fn first_event(&mut self, integ: &Dopri5, xk: &[f64]) -> Option<f64> {
        EventWatch::first_event(self, integ, xk)
    }
}

/// The event rule watched along an integration, with the working state of a custom rule.
pub(crate) struct EventWatch<'a> {
    rule: &'a EventRule,
    custom: Option<CustomEvent<'a>>,
}

impl<'a> EventWatch<'a> {
    /// Watch `rule` for a system whose states have the size of `x0`; `nominal` are the
    /// parameters a custom `gamma` reads.
    pub(crate) fn new(rule: &'a EventRule, x0: &[f64], nominal: &[f64]) -> Self {
        let custom = match rule {
            EventRule::Custom { gamma, .. } => Some(CustomEvent::new(gamma, x0, nominal)),
            _ => None,
        };
        EventWatch { rule, custom }
    }

    /// At a sample: the rule must not hold already (`g(t_k) < 0`).
    pub(crate) fn start(&mut self, xk: &[f64]) -> Result<(), EventStartError> {
        match (self.rule, self.custom.as_mut()) {
            (EventRule::Relative { .. }, _) if norm(xk) == 0.0 => Err(EventStartError::RelativeAtOrigin),
            (EventRule::Custom { .. }, Some(ce)) => ce.start(xk),
            (EventRule::Quadratic(q), _) => {
                // At t_k, z = [x_k; x_k].
                let value = q.value(xk, xk);
                if value < 0.0 {
                    Ok(())
                } else {
                    Err(EventStartError::QuadraticNonNegative { value })
                }
            }
            _ => Ok(()),
        }
    }

    /// At a check instant of a periodic rule (PETC): whether the rule fires at the state `x`
    /// for the sample `xk`, `g(x, x_k) > 0` (NaN does not fire). The same scaled forms as the
    /// event search: for `c > 1` and `delta > 1` divided by `c^2`, `delta^2`.
    pub(crate) fn fires_at(&mut self, x: &[f64], xk: &[f64]) -> bool {
        let (rule, custom) = (self.rule, self.custom.as_mut());
        let g = rule.check_value(x, xk, || custom.expect("custom event state").value_at(x, xk));
        g > 0.0
    }

    /// The first `theta` in `(0, 1]` of the last accepted step of `integ` at which the rule
    /// fires, for the sample `xk`; `None` when `g < 0` is proved on the whole step.
    pub(crate) fn first_event(&mut self, integ: &Dopri5, xk: &[f64]) -> Option<f64> {
        let n = xk.len();
        match (self.rule, self.custom.as_mut()) {
            (EventRule::Relative { c }, _) => {
                // |x_k - x|^2 - c^2 |x|^2, degree 8 on the interpolant.
                let mut g = Padded::new(relative_poly(integ, xk, *c, deviation_poly(integ, xk)));
                first_nonneg_padded(&mut g, 1.0)
            }
            (EventRule::Lebesgue { delta }, _) => {
                // |x_k - x|^2 - delta^2; for delta > 1 divided by delta^2 (no overflow).
                let mut p = deviation_poly(integ, xk);
                if *delta > 1.0 {
                    let s = (1.0 / delta) * (1.0 / delta);
                    p.c.iter_mut().for_each(|c| *c *= s);
                    p.c[0] -= 1.0;
                } else {
                    p.c[0] -= delta * delta;
                }
                first_nonneg_padded(&mut Padded::new(p), 1.0)
            }
            (EventRule::Custom { .. }, ce) => {
                let ce = ce.expect("custom event state");
                for i in 0..n {
                    ce.coeffs[i] = integ.dense_coefficients(i);
                }
                first_nonneg(ce, 1.0)
            }
            (EventRule::Quadratic(q), _) => first_nonneg_padded(&mut Padded::new(quadratic_poly(q, integ, xk)), 1.0),
        }
    }
}

/// `g(theta) = z' S z` of a quadratic rule on the last accepted step, `z = [x(theta); x_k]`,
/// `S = [A B; B' C]` the scaled symmetric part of `Q` ([`Quadratic::scaled`]), degree 8:
/// `g = x' (A x) + (2 B x_k)' x + x_k' C x_k`, each `x_i(theta)` the quartic of the dense
/// output.
fn quadratic_poly(q: &Quadratic, integ: &Dopri5, xk: &[f64]) -> Poly8 {
    let n = xk.len();
    let mut g = Poly8::ZERO;
    for i in 0..n {
        let ci = integ.dense_coefficients(i);
        // (A x)_i, a quartic, and the linear coefficient 2 (B x_k)_i.
        let mut ax = [0.0; 5];
        let mut lin = 0.0;
        for j in 0..n {
            let (a, cj) = (q.scaled(i, j), integ.dense_coefficients(j));
            for (v, c) in ax.iter_mut().zip(cj) {
                *v += a * c;
            }
            lin += 2.0 * q.scaled(i, n + j) * xk[j];
        }
        g.add_scaled_product(&ci, &ax, 1.0);
        for (gd, c) in g.c.iter_mut().zip(ci) {
            *gd += lin * c;
        }
    }
    // x_k' C x_k.
    for i in 0..n {
        for j in 0..n {
            g.c[0] += q.scaled(n + i, n + j) * xk[i] * xk[j];
        }
    }
    g
}

/// A custom `gamma` on the dense output: states from their Bernstein boxes.
struct CustomEvent<'a> {
    gamma: &'a Program,
    coeffs: Vec<[f64; 5]>,
    /// `[x | x_k | eta_nominal]` as points and as intervals.
    z: Vec<f64>,
    zi: Vec<Interval>,
    n: usize,
}

impl<'a> CustomEvent<'a> {
    fn new(gamma: &'a Program, x0: &[f64], nominal: &[f64]) -> Self {
        CustomEvent {
            gamma,
            coeffs: vec![[0.0; 5]; x0.len()],
            z: [x0, x0, nominal].concat(),
            zi: [x0, x0, nominal].concat().into_iter().map(Interval::point).collect(),
            n: x0.len(),
        }
    }

    /// `gamma(x_k, x_k, eta) < 0` is required at the sample.
    fn start(&mut self, xk: &[f64]) -> Result<(), EventStartError> {
        let n = self.n;
        self.z[..n].copy_from_slice(xk);
        self.z[n..2 * n].copy_from_slice(xk);
        for i in 0..n {
            self.zi[n + i] = Interval::point(xk[i]);
        }
        let gamma = self.gamma.eval(&self.z);
        if gamma < 0.0 {
            Ok(())
        } else {
            Err(EventStartError::GammaNonNegative { gamma })
        }
    }

    /// `gamma(x, x_k, eta)` at a point.
    fn value_at(&mut self, x: &[f64], xk: &[f64]) -> f64 {
        let n = self.n;
        self.z[..n].copy_from_slice(x);
        self.z[n..2 * n].copy_from_slice(xk);
        self.gamma.eval(&self.z)
    }
}

impl Enclosure for CustomEvent<'_> {
    fn upper(&mut self, a: f64, b: f64) -> f64 {
        for i in 0..self.n {
            let (lo, hi) = quartic_range(&self.coeffs[i], a, b);
            self.zi[i] = Interval::new(lo, hi);
        }
        let v = self.gamma.eval_interval(&self.zi);
        // An empty or undefined enclosure proves nothing: keep searching.
        if v.hi.is_nan() {
            f64::INFINITY
        } else {
            v.hi
        }
    }
    fn value(&mut self, theta: f64) -> f64 {
        for i in 0..self.n {
            let c = &self.coeffs[i];
            self.z[i] = c[0] + theta * (c[1] + theta * (c[2] + theta * (c[3] + theta * c[4])));
        }
        self.gamma.eval(&self.z)
    }
}

/// The dynamic rule (Girard 2015) on the dense output: it fires at the first `t > t_k` with
/// `eta(t) + theta g(x(t), x_k) <= 0`, searched as `h = -(eta / theta + g) >= 0` (the same sign
/// for `theta > 0`, and no `theta g` to overflow: `theta -> infinity` is the static rule
/// `g <= 0`) by [`first_nonneg`], which cannot miss a dip below zero inside a step. `h` is
/// enclosed on `[a, b]` from the Bernstein boxes of the states (for `g`, in interval
/// arithmetic, as a custom `gamma`) and of `eta`, the last component of `y = [x | J | eta]`.
pub(crate) struct DynamicWatch<'a> {
    rule: &'a DynamicRule,
    /// The dense coefficients of the states, then of `eta`.
    coeffs: Vec<[f64; 5]>,
    /// `[x | x_k | eta_nominal]` as points and as intervals.
    z: Vec<f64>,
    zi: Vec<Interval>,
    n: usize,
}

impl<'a> DynamicWatch<'a> {
    /// Watch `rule` for a system whose states have the size of `x0`; `nominal` are the
    /// parameters `g` reads.
    pub(crate) fn new(rule: &'a DynamicRule, x0: &[f64], nominal: &[f64]) -> Self {
        let z = [x0, x0, nominal].concat();
        let zi = z.iter().copied().map(Interval::point).collect();
        DynamicWatch { rule, coeffs: vec![[0.0; 5]; x0.len() + 1], z, zi, n: x0.len() }
    }

    /// At a sample `x_k` with `eta = eta(t_k)`: `eta + theta g(x_k, x_k) > 0` is required.
    pub(crate) fn start(&mut self, xk: &[f64], eta: f64) -> Result<(), EventStartError> {
        let n = self.n;
        self.z[..n].copy_from_slice(xk);
        self.z[n..2 * n].copy_from_slice(xk);
        for i in 0..n {
            self.zi[n + i] = Interval::point(xk[i]);
        }
        let (g, theta) = (self.rule.g.eval(&self.z), self.rule.theta);
        if eta / theta + g > 0.0 {
            Ok(())
        } else {
            Err(EventStartError::DynamicNonPositive { value: eta + theta * g, eta, g, theta })
        }
    }
}

impl EventSearch for DynamicWatch<'_> {
    fn first_event(&mut self, integ: &Dopri5, _xk: &[f64]) -> Option<f64> {
        let n = self.n;
        for i in 0..n {
            self.coeffs[i] = integ.dense_coefficients(i);
        }
        // y = [x | J | eta].
        self.coeffs[n] = integ.dense_coefficients(n + 1);
        first_nonneg(self, 1.0)
    }
}

impl Enclosure for DynamicWatch<'_> {
    fn upper(&mut self, a: f64, b: f64) -> f64 {
        let n = self.n;
        for i in 0..n {
            let (lo, hi) = quartic_range(&self.coeffs[i], a, b);
            self.zi[i] = Interval::new(lo, hi);
        }
        let g = self.rule.g.eval_interval(&self.zi);
        let (eta_lo, _) = quartic_range(&self.coeffs[n], a, b);
        let s = eta_lo / self.rule.theta + g.lo;
        // An undefined enclosure proves nothing: keep searching.
        if s.is_nan() {
            return f64::INFINITY;
        }
        // -(eta_lo / theta + g_lo), rounded up: a pad of a few ulps of its terms.
        -s + 4.0 * f64::EPSILON * ((eta_lo / self.rule.theta).abs() + g.lo.abs())
    }
    fn value(&mut self, theta: f64) -> f64 {
        let p = |c: &[f64; 5]| c[0] + theta * (c[1] + theta * (c[2] + theta * (c[3] + theta * c[4])));
        for i in 0..self.n {
            self.z[i] = p(&self.coeffs[i]);
        }
        -(p(&self.coeffs[self.n]) / self.rule.theta + self.rule.g.eval(&self.z))
    }
}

/// `|x_k - x(theta)|^2` on the last accepted step, degree 8.
pub(crate) fn deviation_poly(integ: &Dopri5, xk: &[f64]) -> Poly8 {
    let mut p = Poly8::ZERO;
    for (i, &xki) in xk.iter().enumerate() {
        let mut e = integ.dense_coefficients(i);
        for (j, v) in e.iter_mut().enumerate() {
            *v = if j == 0 { xki - *v } else { -*v };
        }
        p.add_scaled_square(&e, 1.0);
    }
    p
}

/// `s |x(theta)|^2` on the last accepted step, first `n` components.
fn norm_poly(integ: &Dopri5, n: usize, s: f64) -> Poly8 {
    let mut p = Poly8::ZERO;
    for i in 0..n {
        p.add_scaled_square(&integ.dense_coefficients(i), s);
    }
    p
}

/// `g = |x_k - x|^2 - c^2 |x|^2` of the relative rule, from `dev = |x_k - x|^2`; for `c > 1`
/// the same `g` divided by `c^2`, `|x_k - x|^2 / c^2 - |x|^2` (the same sign and roots,
/// with no `c^2` to overflow: `c = 1e300` gives `-|x|^2`, which never fires, instead of
/// infinite coefficients).
fn relative_poly(integ: &Dopri5, xk: &[f64], c: f64, dev: Poly8) -> Poly8 {
    let mut g = dev;
    let q = if c > 1.0 {
        let s = (1.0 / c) * (1.0 / c);
        for gj in g.c.iter_mut() {
            *gj *= s;
        }
        norm_poly(integ, xk.len(), -1.0)
    } else {
        norm_poly(integ, xk.len(), -c * c)
    };
    for (gj, qj) in g.c.iter_mut().zip(q.c) {
        *gj += qj;
    }
    g
}

/// An upper bound, with a margin for rounding, of every value [`max_on`] can return for
/// [`deviation_poly`] on `[0, theta_end]`: `sum_i (sum_j |e_ij| theta_end^j)^2` for the
/// coefficients `e_ij` of `x_k - x(theta)`. When it is below the running maximum, the step
/// cannot raise it and the exact search is skipped (same result, a fraction of the cost).
#[inline]
pub(crate) fn deviation_bound(integ: &Dopri5, xk: &[f64], theta_end: f64) -> f64 {
    let w = theta_end;
    let mut s = 0.0;
    for (i, &xki) in xk.iter().enumerate() {
        let c = integ.dense_coefficients(i);
        let b = (xki - c[0]).abs() + w * (c[1].abs() + w * (c[2].abs() + w * (c[3].abs() + w * c[4].abs())));
        s += b * b;
    }
    // The point values behind max_on carry rounding errors of a few tens of eps relative to
    // this sum; 1e-12 is far above them.
    s * (1.0 + 1e-12)
}

/// The worst instant of `rule` on the current step, restricted to `[0, theta_end]`; `dev` is
/// `|x_k - x|^2` on the step.
pub(crate) fn rule_check(rule: &EventRule, integ: &Dopri5, xk: &[f64], dev: Poly8, theta_end: f64) -> Option<RuleCheck> {
    let n = xk.len();
    let t_of = |theta: f64| integ.step_t0 + theta * integ.step_h;
    match rule {
        EventRule::Relative { c } => {
            // max of g = |e|^2 - c^2 |x|^2, then the ratio |e| / (c |x|) at that instant.
            let g = relative_poly(integ, xk, *c, dev);
            let (_, at) = max_on(&g, theta_end);
            let mut x = vec![0.0; n];
            integ.dense_eval(at, &mut x);
            let e: f64 = xk.iter().zip(&x).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
            let allowed = c * norm(&x);
            let ratio = if allowed > 0.0 {
                e / allowed
            } else if e > 0.0 {
                f64::INFINITY
            } else {
                0.0
            };
            Some(RuleCheck { ratio, excess: e - allowed, t: t_of(at) })
        }
        EventRule::Lebesgue { delta } => {
            let (v, at) = max_on(&dev, theta_end);
            let e = v.max(0.0).sqrt();
            Some(RuleCheck { ratio: e / delta, excess: e - delta, t: t_of(at) })
        }
        EventRule::Custom { .. } | EventRule::Quadratic(_) => None,
    }
}

/// The Euclidean norm.
#[inline]
pub(crate) fn norm(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}
