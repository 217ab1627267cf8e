//! Elementary functions of Taylor models.
//!
//! For `a = c + z` (`c` the constant coefficient, `z` the rest, with range `Z`) and a
//! function `f` smooth on `A = c + Z`, Taylor's theorem with the Lagrange remainder gives,
//! for every value of `z`,
//!
//! ```text
//! f(c + z) = sum_{k=0}^{K-1} f^(k)(c)/k! z^k + f^(K)(xi)/K! z^K,   xi in A,
//! ```
//!
//! with `K = order + 1`. The coefficients `f^(k)(c)/k!` are enclosed by the interval Taylor
//! series of `f` at the point `c` ([`Taylor`]), the last one by the series at the interval
//! `A` (which encloses `f^(K)(a)/K!` for every `a` in `A`); the sum is evaluated by Horner's
//! scheme in Taylor-model arithmetic and `f^(K)(A)/K! Z^K` is added to the remainder. A
//! function whose argument's range `A` reaches the edge of its domain or a kink (`abs`,
//! `sign`, `min`, `max` where the two sides may meet) gives `None`: the caller falls back to
//! interval enclosures, which report where the function is undefined or jumps.

use super::{Tm, TmSpace};
use crate::interval::Interval;
use crate::program::Fn1;
use crate::taylor::Taylor;

/// Whether `f` is smooth on the whole interval `a` (its domain's edges and poles excluded).
fn smooth_on(f: Fn1, a: Interval) -> bool {
    let open_unit = a.lo > -1.0 && a.hi < 1.0;
    match f {
        Fn1::Ln | Fn1::Log10 => a.lo > 0.0,
        Fn1::Asin | Fn1::Acos => open_unit,
        Fn1::Tan => a.width() < 3.0 && !a.cos().contains(0.0),
        Fn1::Sin | Fn1::Cos | Fn1::Atan | Fn1::Sinh | Fn1::Cosh | Fn1::Tanh | Fn1::Exp => true,
        Fn1::Abs | Fn1::Sign => a.lo > 0.0 || a.hi < 0.0,
    }
}

impl TmSpace {
    /// The interval of values of `a`, with its constant coefficient (the centre of the
    /// expansions: the Lagrange point lies between it and the value).
    fn arg_range(&self, a: &Tm) -> Interval {
        self.bound(a).hull(Interval::point(a.constant_term()))
    }

    /// `f(a)` for a function of one argument; `None` where `f` is not smooth on the range of
    /// `a` (or a bound is not finite).
    pub(crate) fn fn1(&self, f: Fn1, a: &Tm) -> Option<Tm> {
        let range = self.arg_range(a);
        if range.is_empty() || !smooth_on(f, range) {
            return None;
        }
        match f {
            Fn1::Abs if range.lo > 0.0 => Some(a.clone()),
            Fn1::Abs => Some(a.neg()),
            Fn1::Sign => Some(self.constant(Interval::point(if range.lo > 0.0 { 1.0 } else { -1.0 }))),
            _ => self.compose(a, range, |t| t.fn1(f)),
        }
    }

    /// `sqrt a`, for `a` positive on its range.
    pub(crate) fn sqrt(&self, a: &Tm) -> Option<Tm> {
        let range = self.arg_range(a);
        (range.lo > 0.0).then(|| self.compose(a, range, Taylor::sqrt)).flatten()
    }

    /// `1 / a`, for `a` away from 0 on its range.
    pub(crate) fn recip(&self, a: &Tm) -> Option<Tm> {
        let range = self.arg_range(a);
        (range.lo > 0.0 || range.hi < 0.0).then(|| self.compose(a, range, Taylor::recip)).flatten()
    }

    /// `a^c` for a constant exponent: integer exponents by multiplication (and `recip`),
    /// others for `a` positive on its range.
    pub(crate) fn pow_const(&self, a: &Tm, c: Interval) -> Option<Tm> {
        if c.is_point() && c.lo.fract() == 0.0 && c.lo.abs() <= 64.0 {
            return self.powi(a, c.lo as i32);
        }
        let range = self.arg_range(a);
        (range.lo > 0.0).then(|| self.compose(a, range, |t| t.pow_const(c))).flatten()
    }

    /// `a^n` by binary powering (then `1 / r` for `n < 0`), as the tape computes it.
    pub(crate) fn powi(&self, a: &Tm, n: i32) -> Option<Tm> {
        let mut result: Option<Tm> = None;
        let mut base = a.clone();
        let mut k = n.unsigned_abs();
        while k > 0 {
            if k & 1 == 1 {
                result = Some(match result {
                    None => base.clone(),
                    Some(r) => self.mul(&r, &base),
                });
            }
            k >>= 1;
            if k > 0 {
                base = self.mul(&base, &base);
            }
        }
        let r = result.unwrap_or_else(|| self.constant(Interval::point(1.0)));
        if n < 0 {
            self.recip(&r)
        } else {
            Some(r)
        }
    }

    /// `f(a)` by the Taylor polynomial of `f` at the constant part of `a` and the Lagrange
    /// remainder over `range` (the range of `a`); `series` maps the series of the argument
    /// to that of `f`.
    fn compose(&self, a: &Tm, range: Interval, series: impl Fn(&Taylor) -> Taylor) -> Option<Tm> {
        let k = self.order as usize + 1;
        let c = a.constant_term();
        let at_c = series(&Taylor::variable(Interval::point(c), k - 1));
        let over = series(&Taylor::variable(range, k));
        let coef = at_c.coeffs();
        let last = over.coeffs()[k];
        if coef.iter().chain([&last]).any(|v| v.is_empty() || !v.lo.is_finite() || !v.hi.is_finite()) {
            return None;
        }
        let z = self.add_constant(a, Interval::point(-c));
        let zr = self.bound(&z);
        let mut r = self.constant(coef[k - 1]);
        for j in (0..k - 1).rev() {
            r = self.add_constant(&self.mul(&r, &z), coef[j]);
        }
        let rem = r.rem + last * zr.powi(k as i32);
        let out = Tm { terms: r.terms, rem };
        out.is_finite().then_some(out)
    }
}
