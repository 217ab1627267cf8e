//! The recurrences of Taylor arithmetic: coefficient `k >= 1` of a result
//! from coefficients `0..=k` of its operands and `0..k` of itself.
//!
//! Notation: operands `a`, `b` (and `m`, a helper series such as `y ln x`),
//! result `y`, auxiliary series `w` (the companion of a result, e.g. `cos`
//! for `sin`). Every formula is an identity between the exact coefficients
//! at each point of the operands' boxes, so evaluating it in outward-rounded
//! interval arithmetic on enclosures of the operands gives an enclosure of
//! the result (Moore 1966, ch. 11; Griewank & Walther, "Evaluating
//! Derivatives", 2nd ed., Table 13.2 and Section 13.2; Jorba & Zou 2005,
//! Section 3; the same recurrences as VNODE-LP's Taylor coefficients).
//! Most rules come from an ODE the result satisfies, e.g. `y = exp(a)`
//! solves `y' = a' y`: matching the coefficients of `t^(k-1)` gives
//! `k y_k = sum_{j=1}^{k} j a_j y_{k-j}`.

use std::f64::consts::LOG10_E;

use crate::interval::{next_down, next_up, Interval};
use crate::program::{arith_interval, ifn2, unary_interval, Fn2, Op};

const ZERO: Interval = Interval { lo: 0.0, hi: 0.0 };

/// How coefficient 0 of a result is computed: the interval instruction of
/// [`Program::eval_interval`](crate::Program::eval_interval) itself, so
/// that order 0 agrees with it bit for bit.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Zero {
    /// `a op b` for `Add`, `Sub`, `Mul`, `Div`.
    Arith(Op),
    /// A unary instruction on `a`, with the enclosure of its constant
    /// (`PowConst`).
    Unary(Op, Interval),
    /// `f(a, b)`.
    Fun2(Fn2),
}

impl Zero {
    pub(crate) fn eval(self, a: Interval, b: Interval) -> Interval {
        match self {
            Zero::Arith(op) => arith_interval(op, a, b),
            Zero::Unary(op, c) => unary_interval(op, a, c),
            Zero::Fun2(f) => ifn2(f, a, b),
        }
    }
}

/// How coefficients `k >= 1` of a result are computed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Rest {
    /// A result that does not depend on `t`: all zero.
    Zero,
    Add,
    Sub,
    Neg,
    /// `a_k` (`a + c`, `a - c` with a constant `c`).
    PassA,
    /// `b_k` (`c + b`).
    PassB,
    /// `-b_k` (`c - b`).
    NegB,
    Mul,
    /// `a_0 b_k` (`a` constant).
    MulByA,
    /// `a_k b_0` (`b` constant).
    MulByB,
    Sqr,
    Div,
    /// `a_k / b_0` (`b` constant).
    DivByB,
    /// `1 / a`.
    Recip,
    /// `m_k` (`m = a^n`, `n > 0`, by binary powering).
    CopyM,
    /// `a^c` for a constant `c`.
    PowConst(Interval),
    /// `a^n` for an integer `n < 0` (negative bases allowed).
    PowNeg(i32),
    /// `a^b = exp(m)` with `m = b ln a`.
    Pow,
    Sqrt,
    Exp,
    Ln,
    Log10,
    /// `sin a`, with `w = cos a`.
    Sin,
    /// `cos a`, with `w = sin a`.
    Cos,
    /// `tan a`, with `w = 1 + y^2`.
    Tan,
    /// `asin a`, with `w = sqrt(1 - a^2)`.
    Asin,
    /// `acos a`, with `w = sqrt(1 - a^2)`.
    Acos,
    /// `atan a`, with `w = 1 + a^2`.
    Atan,
    /// `sinh a`, with `w = cosh a`.
    Sinh,
    /// `cosh a`, with `w = sinh a`.
    Cosh,
    /// `tanh a`, with `w = 1 - y^2`.
    Tanh,
    Abs,
    Sign,
    Min,
    Max,
    /// `atan2(a, b)` (`a` the ordinate), with `w = a^2 + b^2`.
    Atan2,
}

impl Rest {
    /// Whether the result carries an auxiliary series `w`.
    pub(crate) fn has_aux(self) -> bool {
        use Rest::*;
        matches!(self, Sin | Cos | Tan | Asin | Acos | Atan | Sinh | Cosh | Tanh | Atan2)
    }

    /// Coefficient 0 of the auxiliary series, from `a_0`, `b_0` and `y_0`.
    pub(crate) fn aux0(self, a: Interval, b: Interval, y: Interval) -> Interval {
        let one = Interval::point(1.0);
        match self {
            Rest::Sin => a.cos(),
            Rest::Cos => a.sin(),
            Rest::Sinh => a.cosh(),
            Rest::Cosh => a.sinh(),
            Rest::Tan => one + y.sqr(),
            Rest::Tanh => one - y.sqr(),
            Rest::Asin | Rest::Acos => (one - a.sqr()).sqrt(),
            Rest::Atan => one + a.sqr(),
            Rest::Atan2 => a.sqr() + b.sqr(),
            _ => Interval::EMPTY,
        }
    }
}

/// The series a recurrence reads: operands `a`, `b`, `m` (at least `k + 1`
/// coefficients each), the result `y` and its auxiliary `w` so far (at least
/// `k` coefficients).
pub(crate) struct Args<'s> {
    pub a: &'s [Interval],
    pub b: &'s [Interval],
    pub m: &'s [Interval],
    pub y: &'s [Interval],
    pub w: &'s [Interval],
}

/// `[1/ln 10]`: `LOG10_E` is the rounded value, within half an ulp.
fn inv_ln10() -> Interval {
    Interval { lo: next_down(LOG10_E), hi: next_up(LOG10_E) }
}

/// Whether `x` is exactly `[0, 0]`: its products with bounded or
/// unbounded intervals are exactly 0 and adding them changes nothing, so
/// sums skip them (the series of inputs such as `x0 + v t` are mostly
/// zeros). A product with an empty coefficient is skipped too, which only
/// matters for series whose coefficient 0 is empty, and those are replaced
/// by empty series (see [`guarded`]).
#[inline]
fn is_zero(x: Interval) -> bool {
    x.lo == 0.0 && x.hi == 0.0
}

/// `a * b` rounded outward once per bound: the extremes of the four
/// round-to-nearest endpoint products, moved one ulp outward. The exact
/// product lies within one ulp of its rounding and `next_down` is monotone,
/// so this equals `Interval::mul` (which widens each of the four products)
/// except that it skips four of its eight `next_up`/`next_down` steps.
/// Exact zeros stay exact; empty and unbounded operands take
/// `Interval::mul` (its `0 * inf = 0` convention).
#[inline]
fn mul(a: Interval, b: Interval) -> Interval {
    if a.is_empty() || b.is_empty() {
        return Interval::EMPTY;
    }
    if is_zero(a) || is_zero(b) {
        return ZERO;
    }
    if !(a.lo.is_finite() && a.hi.is_finite() && b.lo.is_finite() && b.hi.is_finite()) {
        return a * b;
    }
    let (p, q, r, t) = (a.lo * b.lo, a.lo * b.hi, a.hi * b.lo, a.hi * b.hi);
    Interval { lo: next_down(p.min(q).min(r.min(t))), hi: next_up(p.max(q).max(r.max(t))) }
}

/// `a * f` for a finite `f > 0` (an order `j`), rounded outward.
#[inline]
fn scale(a: Interval, f: f64) -> Interval {
    let out = |x: f64, up: bool| match x * f {
        _ if x == 0.0 => 0.0,
        y if up => next_up(y),
        y => next_down(y),
    };
    Interval { lo: out(a.lo, false), hi: out(a.hi, true) }
}

/// `a / f` for a finite `f > 0` (an order `k`), rounded outward.
#[inline]
pub(crate) fn shrink(a: Interval, f: f64) -> Interval {
    let out = |x: f64, up: bool| match x / f {
        _ if x == 0.0 => 0.0,
        y if up => next_up(y),
        y => next_down(y),
    };
    Interval { lo: out(a.lo, false), hi: out(a.hi, true) }
}

/// `sum_{j=lo}^{hi} a_j b_{k-j}`.
fn cauchy(a: &[Interval], b: &[Interval], lo: usize, hi: usize, k: usize) -> Interval {
    let mut s = ZERO;
    for j in lo..=hi {
        if !(is_zero(a[j]) || is_zero(b[k - j])) {
            s = s + mul(a[j], b[k - j]);
        }
    }
    s
}

/// `sum_{j=lo}^{hi} j a_j b_{k-j}` (the derivative `a'` has coefficients
/// `(j + 1) a_{j+1}`).
fn weighted(a: &[Interval], b: &[Interval], lo: usize, hi: usize, k: usize) -> Interval {
    let mut s = ZERO;
    for j in lo..=hi {
        if !(is_zero(a[j]) || is_zero(b[k - j])) {
            s = s + scale(mul(a[j], b[k - j]), j as f64);
        }
    }
    s
}

/// `sum_{j=1}^{k-1} a_j a_{k-j}` by symmetry (pairs once, doubled; the
/// middle term squared, which keeps it non-negative).
fn inner_sqr(a: &[Interval], k: usize) -> Interval {
    let mut s = ZERO;
    for j in 1..=(k - 1) / 2 {
        s = s + mul(a[j], a[k - j]);
    }
    s = scale(s, 2.0);
    if k.is_multiple_of(2) {
        s = s + a[k / 2].sqr();
    }
    s
}

/// Coefficient `k` of `a^2` (Cauchy product by symmetry).
fn sqr_coef(a: &[Interval], k: usize) -> Interval {
    scale(mul(a[0], a[k]), 2.0) + inner_sqr(a, k)
}

/// Coefficient `k` of `y^2` from `y_0..y_{k-1}` and the new `y_k`.
fn sqr_with(y: &[Interval], yk: Interval, k: usize) -> Interval {
    scale(mul(y[0], yk), 2.0) + if k >= 2 { inner_sqr(y, k) } else { ZERO }
}

/// Coefficient `k >= 1` of the result, and of its auxiliary series.
pub(crate) fn step(rest: Rest, s: &Args, k: usize) -> (Interval, Interval) {
    match rest {
        Rest::Zero => (ZERO, ZERO),
        Rest::Add => (s.a[k] + s.b[k], ZERO),
        Rest::Sub => (s.a[k] - s.b[k], ZERO),
        Rest::Neg => (-s.a[k], ZERO),
        Rest::PassA => (s.a[k], ZERO),
        Rest::PassB => (s.b[k], ZERO),
        Rest::NegB => (-s.b[k], ZERO),
        Rest::Mul => (cauchy(s.a, s.b, 0, k, k), ZERO),
        Rest::MulByA => (mul(s.a[0], s.b[k]), ZERO),
        Rest::MulByB => (mul(s.a[k], s.b[0]), ZERO),
        Rest::Sqr => (sqr_coef(s.a, k), ZERO),
        // y = a / b: b y = a, so y_k = (a_k - sum_{j=1}^{k} b_j y_{k-j}) / b_0.
        Rest::Div => ((s.a[k] - cauchy(s.b, s.y, 1, k, k)) / s.b[0], ZERO),
        Rest::DivByB => (s.a[k] / s.b[0], ZERO),
        // y = 1 / a: y_k = -(sum_{j=1}^{k} a_j y_{k-j}) / a_0.
        Rest::Recip => (-(cauchy(s.a, s.y, 1, k, k) / s.a[0]), ZERO),
        Rest::CopyM => (s.m[k], ZERO),
        Rest::PowConst(_) | Rest::PowNeg(_) => (power(rest, s, k), ZERO),
        // y = exp(m), m = b ln a, only where a > 0 on the whole box.
        Rest::Pow if s.a[0].lo > 0.0 => (shrink(weighted(s.m, s.y, 1, k, k), k as f64), ZERO),
        Rest::Pow => (Interval::ENTIRE, ZERO),
        // y^2 = a: y_k = (a_k - sum_{j=1}^{k-1} y_j y_{k-j}) / (2 y_0).
        Rest::Sqrt => {
            let inner = if k >= 2 { inner_sqr(s.y, k) } else { ZERO };
            ((s.a[k] - inner) / scale(s.y[0], 2.0), ZERO)
        }
        // y' = a' y.
        Rest::Exp => (shrink(weighted(s.a, s.y, 1, k, k), k as f64), ZERO),
        Rest::Ln | Rest::Log10 => (log(rest, s, k), ZERO),
        _ => elementary(rest, s, k),
    }
}

/// `y = a^c`: `a y' = c a' y`, so (Griewank & Walther, Table 13.2)
/// `k a_0 y_k = sum_{j=1}^{k} (c j - (k - j)) a_j y_{k-j}`. For a constant
/// `c`, only where `a > 0` on the whole box (powers with non-integer
/// exponents are not analytic at 0); for an integer `n < 0`, where `a != 0`.
/// (For `a = x0 + t` the sum has one term and gives the exact range,
/// unlike `1 / a^|n|`, whose recurrence cancels.)
fn power(rest: Rest, s: &Args, k: usize) -> Interval {
    let a0 = s.a[0];
    let c = match rest {
        Rest::PowConst(c) if a0.lo > 0.0 => c,
        Rest::PowNeg(n) if a0.lo > 0.0 || a0.hi < 0.0 => Interval::point(f64::from(n)),
        _ => return Interval::ENTIRE,
    };
    let mut sum = ZERO;
    for j in 1..=k {
        let f = c * j as f64 - (k - j) as f64;
        sum = sum + mul(f, mul(s.a[j], s.y[k - j]));
    }
    sum / (a0 * k as f64)
}

/// `y = ln a` (`a y' = a'`) or `log10 a` (`a y' = a' / ln 10`):
/// `y_k = (a_k L - (1/k) sum_{j=1}^{k-1} j y_j a_{k-j}) / a_0` with `L = 1`
/// or `1 / ln 10`. A divisor containing 0 gives the entire line.
fn log(rest: Rest, s: &Args, k: usize) -> Interval {
    let ak = if rest == Rest::Log10 { s.a[k] * inv_ln10() } else { s.a[k] };
    let sum = if k >= 2 { shrink(weighted(s.y, s.a, 1, k - 1, k), k as f64) } else { ZERO };
    (ak - sum) / s.a[0]
}

/// The trigonometric and hyperbolic functions and the non-smooth ones.
fn elementary(rest: Rest, s: &Args, k: usize) -> (Interval, Interval) {
    match rest {
        // (sin a)' = a' cos a, (cos a)' = -a' sin a; y and w swap for cos.
        Rest::Sin | Rest::Sinh | Rest::Cos | Rest::Cosh => {
            let p = shrink(weighted(s.a, s.w, 1, k, k), k as f64);
            let q = shrink(weighted(s.a, s.y, 1, k, k), k as f64);
            match rest {
                Rest::Sin => (p, -q),
                Rest::Cos => (-p, q),
                _ => (p, q),
            }
        }
        // y' = a' w with w = 1 + y^2 (tan) or 1 - y^2 (tanh).
        Rest::Tan | Rest::Tanh => {
            let y = shrink(weighted(s.a, s.w, 1, k, k), k as f64);
            let q = sqr_with(s.y, y, k);
            (y, if rest == Rest::Tan { q } else { -q })
        }
        Rest::Asin | Rest::Acos => inverse_sine(rest, s, k),
        // w y' = a' with w = 1 + a^2.
        Rest::Atan => {
            let sum = if k >= 2 { shrink(weighted(s.y, s.w, 1, k - 1, k), k as f64) } else { ZERO };
            ((s.a[k] - sum) / s.w[0], sqr_coef(s.a, k))
        }
        Rest::Atan2 => atan2(s, k),
        _ => (kink(rest, s, k), ZERO),
    }
}

/// `y = asin a` or `acos a`, `w = sqrt(1 - a^2)`: `w y' = +-a'` gives
/// `y_k = (+-a_k - (1/k) sum_{j=1}^{k-1} j y_j w_{k-j}) / w_0`, and
/// `w^2 = 1 - a^2` gives `w_k = (-(a^2)_k - sum_{j=1}^{k-1} w_j w_{k-j}) / (2 w_0)`.
fn inverse_sine(rest: Rest, s: &Args, k: usize) -> (Interval, Interval) {
    let ak = if rest == Rest::Acos { -s.a[k] } else { s.a[k] };
    let (sum, inner) = if k >= 2 { (shrink(weighted(s.y, s.w, 1, k - 1, k), k as f64), inner_sqr(s.w, k)) } else { (ZERO, ZERO) };
    let y = (ak - sum) / s.w[0];
    let w = (-sqr_coef(s.a, k) - inner) / scale(s.w[0], 2.0);
    (y, w)
}

/// `y = atan2(a, b)`, `w = a^2 + b^2`: `w y' = b a' - a b'`, so
/// `k w_0 y_k = sum_{j=1}^{k} j (a_j b_{k-j} - b_j a_{k-j}) - sum_{j=1}^{k-1} j y_j w_{k-j}`.
/// The entire line where the box may touch the branch cut `b <= 0, a = 0`
/// (where the function is not continuous).
fn atan2(s: &Args, k: usize) -> (Interval, Interval) {
    let w = sqr_coef(s.a, k) + sqr_coef(s.b, k);
    let (a0, b0) = (s.a[0], s.b[0]);
    if b0.lo <= 0.0 && a0.lo <= 0.0 && a0.hi >= 0.0 {
        return (Interval::ENTIRE, w);
    }
    let mut sum = weighted(s.a, s.b, 1, k, k) - weighted(s.b, s.a, 1, k, k);
    if k >= 2 {
        sum = sum - weighted(s.y, s.w, 1, k - 1, k);
    }
    (sum / (s.w[0] * k as f64), w)
}

/// `abs`, `sign`, `min`, `max`: the series of the branch taken on the whole
/// box, or the entire line when the box may contain the kink.
fn kink(rest: Rest, s: &Args, k: usize) -> Interval {
    let (a0, b0) = (s.a[0], s.b[0]);
    match rest {
        Rest::Abs if a0.lo > 0.0 => s.a[k],
        Rest::Abs if a0.hi < 0.0 => -s.a[k],
        Rest::Sign if a0.lo > 0.0 || a0.hi < 0.0 => ZERO,
        Rest::Min if a0.hi < b0.lo => s.a[k],
        Rest::Min if b0.hi < a0.lo => s.b[k],
        Rest::Max if a0.lo > b0.hi => s.a[k],
        Rest::Max if b0.lo > a0.hi => s.b[k],
        _ => Interval::ENTIRE,
    }
}

/// Coefficient 0 and, for `k >= 1`, the recurrence, with the rules on
/// empty results: an empty coefficient 0 (a box entirely outside the
/// domain) makes the whole series empty; otherwise an empty coefficient
/// `k >= 1` (an operand with empty coefficients) is widened to the entire
/// line, so that "empty" never claims that a defined function has no value.
pub(crate) fn guarded(rest: Rest, s: &Args, k: usize) -> (Interval, Interval) {
    if s.y[0].is_empty() {
        return (Interval::EMPTY, Interval::EMPTY);
    }
    let (y, w) = step(rest, s, k);
    let fix = |v: Interval| if v.is_empty() { Interval::ENTIRE } else { v };
    (fix(y), fix(w))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Endpoints with zeros, signs, subnormals, huge and infinite values.
    const ENDS: [f64; 12] = [0.0, -0.0, 1.0, -1.5, 0.1, -3.7e-5, 5e-324, 1e300, -1e300, 2.5e-160, f64::INFINITY, f64::NEG_INFINITY];

    fn intervals() -> Vec<Interval> {
        let mut v = vec![Interval::EMPTY, Interval::ENTIRE];
        for &a in &ENDS {
            for &b in &ENDS {
                if a <= b {
                    v.push(Interval { lo: a, hi: b });
                }
            }
        }
        v
    }

    #[test]
    fn fast_product_encloses_the_interval_product() {
        // Equal to Interval::mul where no endpoint is zero or infinite,
        // never narrower; empty stays empty.
        for a in intervals() {
            for b in intervals() {
                let (fast, slow) = (mul(a, b), a * b);
                if slow.is_empty() {
                    assert!(fast.is_empty(), "{a} * {b}: {fast}");
                    continue;
                }
                assert!(fast.encloses(slow), "{a} * {b}: {fast} vs {slow}");
                let plain = [a.lo, a.hi, b.lo, b.hi].iter().all(|x| x.is_finite() && *x != 0.0);
                if plain {
                    assert_eq!(fast, slow, "{a} * {b}");
                }
            }
        }
    }

    #[test]
    fn scaling_by_orders_encloses_the_interval_operations() {
        for a in intervals() {
            for f in [1.0, 2.0, 3.0, 7.0, 24.0] {
                let (s, d) = (scale(a, f), shrink(a, f));
                if a.is_empty() {
                    assert!(s.is_empty() && d.is_empty());
                    continue;
                }
                // As the interval operations, except that a zero endpoint
                // stays exactly zero (Interval's quotient may move it by a
                // subnormal, taking the other endpoint's rounding).
                let exact_zero = |mut r: Interval| {
                    if a.lo == 0.0 {
                        r.lo = 0.0;
                    }
                    if a.hi == 0.0 {
                        r.hi = 0.0;
                    }
                    r
                };
                let (ms, md) = (exact_zero(a * f), exact_zero(a / f));
                assert!(s.encloses(ms) && d.encloses(md), "{a} by {f}: {s}, {d} vs {ms}, {md}");
                assert!(s.lo <= s.hi && d.lo <= d.hi);
            }
        }
    }
}
