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
    Interval {
        lo: next_down(LOG10_E),
        hi: next_up(LOG10_E),
    }
}

/// `sum_{j=lo}^{hi} a_j b_{k-j}`.
fn cauchy(a: &[Interval], b: &[Interval], lo: usize, hi: usize, k: usize) -> Interval {
    let mut s = ZERO;
    for j in lo..=hi {
        s = s + a[j] * b[k - j];
    }
    s
}

/// `sum_{j=lo}^{hi} j a_j b_{k-j}` (the derivative `a'` has coefficients
/// `(j + 1) a_{j+1}`).
fn weighted(a: &[Interval], b: &[Interval], lo: usize, hi: usize, k: usize) -> Interval {
    let mut s = ZERO;
    for j in lo..=hi {
        s = s + (a[j] * j as f64) * b[k - j];
    }
    s
}

/// `sum_{j=1}^{k-1} a_j a_{k-j}` by symmetry (pairs once, doubled; the
/// middle term squared, which keeps it non-negative).
fn inner_sqr(a: &[Interval], k: usize) -> Interval {
    let mut s = ZERO;
    for j in 1..=(k - 1) / 2 {
        s = s + a[j] * a[k - j];
    }
    s = s * 2.0;
    if k % 2 == 0 {
        s = s + a[k / 2].sqr();
    }
    s
}

/// Coefficient `k` of `a^2` (Cauchy product by symmetry).
fn sqr_coef(a: &[Interval], k: usize) -> Interval {
    (a[0] * a[k]) * 2.0 + inner_sqr(a, k)
}

/// Coefficient `k` of `y^2` from `y_0..y_{k-1}` and the new `y_k`.
fn sqr_with(y: &[Interval], yk: Interval, k: usize) -> Interval {
    (y[0] * yk) * 2.0 + if k >= 2 { inner_sqr(y, k) } else { ZERO }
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
        Rest::MulByA => (s.a[0] * s.b[k], ZERO),
        Rest::MulByB => (s.a[k] * s.b[0], ZERO),
        Rest::Sqr => (sqr_coef(s.a, k), ZERO),
        // y = a / b: b y = a, so y_k = (a_k - sum_{j=1}^{k} b_j y_{k-j}) / b_0.
        Rest::Div => ((s.a[k] - cauchy(s.b, s.y, 1, k, k)) / s.b[0], ZERO),
        Rest::DivByB => (s.a[k] / s.b[0], ZERO),
        // y = 1 / a: y_k = -(sum_{j=1}^{k} a_j y_{k-j}) / a_0.
        Rest::Recip => (-(cauchy(s.a, s.y, 1, k, k) / s.a[0]), ZERO),
        Rest::CopyM => (s.m[k], ZERO),
        Rest::PowConst(_) | Rest::PowNeg(_) => (power(rest, s, k), ZERO),
        // y = exp(m), m = b ln a, only where a > 0 on the whole box.
        Rest::Pow if s.a[0].lo > 0.0 => (weighted(s.m, s.y, 1, k, k) / k as f64, ZERO),
        Rest::Pow => (Interval::ENTIRE, ZERO),
        // y^2 = a: y_k = (a_k - sum_{j=1}^{k-1} y_j y_{k-j}) / (2 y_0).
        Rest::Sqrt => {
            let inner = if k >= 2 { inner_sqr(s.y, k) } else { ZERO };
            ((s.a[k] - inner) / (s.y[0] * 2.0), ZERO)
        }
        // y' = a' y.
        Rest::Exp => (weighted(s.a, s.y, 1, k, k) / k as f64, ZERO),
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
        sum = sum + f * (s.a[j] * s.y[k - j]);
    }
    sum / (a0 * k as f64)
}

/// `y = ln a` (`a y' = a'`) or `log10 a` (`a y' = a' / ln 10`):
/// `y_k = (a_k L - (1/k) sum_{j=1}^{k-1} j y_j a_{k-j}) / a_0` with `L = 1`
/// or `1 / ln 10`. A divisor containing 0 gives the entire line.
fn log(rest: Rest, s: &Args, k: usize) -> Interval {
    let ak = if rest == Rest::Log10 {
        s.a[k] * inv_ln10()
    } else {
        s.a[k]
    };
    let sum = if k >= 2 {
        weighted(s.y, s.a, 1, k - 1, k) / k as f64
    } else {
        ZERO
    };
    (ak - sum) / s.a[0]
}

/// The trigonometric and hyperbolic functions and the non-smooth ones.
fn elementary(rest: Rest, s: &Args, k: usize) -> (Interval, Interval) {
    let kf = k as f64;
    match rest {
        // (sin a)' = a' cos a, (cos a)' = -a' sin a; y and w swap for cos.
        Rest::Sin | Rest::Sinh | Rest::Cos | Rest::Cosh => {
            let p = weighted(s.a, s.w, 1, k, k) / kf;
            let q = weighted(s.a, s.y, 1, k, k) / kf;
            match rest {
                Rest::Sin => (p, -q),
                Rest::Cos => (-p, q),
                _ => (p, q),
            }
        }
        // y' = a' w with w = 1 + y^2 (tan) or 1 - y^2 (tanh).
        Rest::Tan | Rest::Tanh => {
            let y = weighted(s.a, s.w, 1, k, k) / kf;
            let q = sqr_with(s.y, y, k);
            (y, if rest == Rest::Tan { q } else { -q })
        }
        Rest::Asin | Rest::Acos => inverse_sine(rest, s, k),
        // w y' = a' with w = 1 + a^2.
        Rest::Atan => {
            let sum = if k >= 2 {
                weighted(s.y, s.w, 1, k - 1, k) / kf
            } else {
                ZERO
            };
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
    let (sum, inner) = if k >= 2 {
        (weighted(s.y, s.w, 1, k - 1, k) / k as f64, inner_sqr(s.w, k))
    } else {
        (ZERO, ZERO)
    };
    let y = (ak - sum) / s.w[0];
    let w = (-sqr_coef(s.a, k) - inner) / (s.w[0] * 2.0);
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
