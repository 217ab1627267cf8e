//! Interval arithmetic with outward rounding.

use std::f64::consts::{FRAC_PI_2, PI, TAU};
use std::fmt;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Extra ulps by which the results of `std` transcendental functions (which
/// are not correctly rounded) are widened on each side. Arithmetic and
/// `sqrt`, which IEEE 754 rounds correctly, are widened by one ulp.
pub const TRANSCENDENTAL_ULPS: u32 = 4;

/// The next representable `f64` above `x` (as `f64::next_up`, written here when the
/// workspace still declared Rust 1.81; the proofs' outward rounding rests on it). NaN and
/// `+inf` map to themselves.
#[inline]
pub(crate) fn next_up(x: f64) -> f64 {
    if x.is_nan() || x == f64::INFINITY {
        return x;
    }
    if x == 0.0 {
        return f64::from_bits(1);
    }
    let bits = x.to_bits();
    if x > 0.0 {
        f64::from_bits(bits + 1)
    } else {
        f64::from_bits(bits - 1)
    }
}

/// The next representable `f64` below `x`.
#[inline]
pub(crate) fn next_down(x: f64) -> f64 {
    -next_up(-x)
}

fn down_n(mut x: f64, n: u32) -> f64 {
    for _ in 0..n {
        x = next_down(x);
    }
    x
}

fn up_n(mut x: f64, n: u32) -> f64 {
    for _ in 0..n {
        x = next_up(x);
    }
    x
}

/// Lower bound of `a + b` (exact when an operand is zero, and when the sum
/// is: with gradual underflow a rounded sum is 0 only if the exact one is, so
/// that `[1, 2] - 1` starts at 0, inside the domain of `sqrt`).
#[inline]
fn add_down(a: f64, b: f64) -> f64 {
    if a == 0.0 {
        b
    } else if b == 0.0 {
        a
    } else {
        let s = a + b;
        if s == 0.0 {
            0.0
        } else {
            next_down(s)
        }
    }
}

#[inline]
fn add_up(a: f64, b: f64) -> f64 {
    if a == 0.0 {
        b
    } else if b == 0.0 {
        a
    } else {
        let s = a + b;
        if s == 0.0 {
            0.0
        } else {
            next_up(s)
        }
    }
}

/// Lower bound of `a * b`, with `0 * inf = 0` (interval endpoints are limits,
/// not values).
#[inline]
fn mul_down(a: f64, b: f64) -> f64 {
    if a == 0.0 || b == 0.0 {
        0.0
    } else {
        next_down(a * b)
    }
}

#[inline]
fn mul_up(a: f64, b: f64) -> f64 {
    if a == 0.0 || b == 0.0 {
        0.0
    } else {
        next_up(a * b)
    }
}

#[inline]
fn div_down(a: f64, b: f64) -> f64 {
    if a == 0.0 {
        0.0
    } else {
        next_down(a / b)
    }
}

#[inline]
fn div_up(a: f64, b: f64) -> f64 {
    if a == 0.0 {
        0.0
    } else {
        next_up(a / b)
    }
}

/// `a^n` for `a >= 0` by binary powering (the same multiplication sequence
/// as the point evaluator's integer power), each product rounded down or up.
fn pow_dir(mut a: f64, n: u32, up: bool) -> f64 {
    let round = |p: f64, q: f64| {
        if up {
            mul_up(p, q)
        } else {
            mul_down(p, q).max(0.0)
        }
    };
    let mut r = 1.0;
    let mut first = true;
    let mut b = n;
    loop {
        if b & 1 == 1 {
            r = if first { a } else { round(r, a) };
            first = false;
        }
        b >>= 1;
        if b == 0 {
            break;
        }
        a = round(a, a);
    }
    r
}

/// `x^n` by binary powering; the point counterpart of [`Interval::powi`].
#[inline]
pub(crate) fn powi_f64(x: f64, n: i32) -> f64 {
    let mut a = x;
    let mut b = n.unsigned_abs();
    let mut r = 1.0;
    loop {
        if b & 1 == 1 {
            r *= a;
        }
        b >>= 1;
        if b == 0 {
            break;
        }
        a *= a;
    }
    if n < 0 {
        1.0 / r
    } else {
        r
    }
}

/// Whether some `offset + k * period` (`k` an integer) may lie in
/// `[lo, hi]`. Conservative: answers `true` when rounding errors make the
/// question undecidable.
fn may_contain_periodic(lo: f64, hi: f64, offset: f64, period: f64) -> bool {
    let a = (lo - offset) / period;
    let b = (hi - offset) / period;
    let slack = 1e-9 + 1e-12 * a.abs().max(b.abs());
    (a - slack).ceil() <= (b + slack).floor()
}

/// A closed interval `[lo, hi]` of real numbers, possibly unbounded.
///
/// # Semantics
///
/// * An interval stands for the set `{x : lo <= x <= hi}`; the bounds may be
///   infinite (`[-inf, inf]` is [`Interval::ENTIRE`]). Signed zeros are
///   treated as the same number.
/// * **Inclusion**: every operation returns an interval that contains the
///   exact real result for every choice of points in the operands. It also
///   contains the `f64` result computed by
///   [`Program::eval`](crate::Program::eval) for such points (NaN results
///   excepted), given that the platform's `libm` is accurate to
///   [`TRANSCENDENTAL_ULPS`] ulps.
/// * **Outward rounding**: after each arithmetic operation and `sqrt` the
///   lower bound is moved one ulp down and the upper bound one ulp up (except
///   where the result is exactly zero because an operand is zero); the
///   results of `std` transcendental functions, which are not correctly
///   rounded, are widened by [`TRANSCENDENTAL_ULPS`] ulps. Results are
///   clamped to the function's range where it is known (`exp >= 0`,
///   `|sin| <= 1`, ...).
/// * **Domains**: functions with a restricted domain (`sqrt`, `ln`, `log10`,
///   `asin`, `acos`, `x^y` with non-integer `y`) are evaluated on the part
///   of the interval inside their domain (`sqrt([-1, 4]) = [0, 2]`,
///   `ln([0, 1]) = [-inf, 0]`). An interval **entirely outside** the domain
///   gives the empty interval [`Interval::EMPTY`], whose bounds are both
///   NaN; test for it with [`is_empty`](Interval::is_empty). Empty
///   intervals propagate through every operation. An enclosure over a box
///   that reaches outside a domain therefore says nothing of the points
///   where the expression is undefined:
///   [`Program::undefined_on`](crate::Program::undefined_on) tells whether
///   a box stays inside every domain.
/// * **Division** by an interval containing zero gives
///   [`Interval::ENTIRE`].
///
/// The derived `PartialEq` compares bounds, so `EMPTY != EMPTY`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

impl Interval {
    /// The whole extended real line `[-inf, inf]`.
    pub const ENTIRE: Interval = Interval { lo: f64::NEG_INFINITY, hi: f64::INFINITY };

    /// The empty interval (both bounds NaN).
    pub const EMPTY: Interval = Interval { lo: f64::NAN, hi: f64::NAN };

    /// The interval `[lo, hi]`; a NaN bound gives an empty interval.
    ///
    /// # Panics
    ///
    /// If `lo > hi`.
    pub fn new(lo: f64, hi: f64) -> Interval {
        assert!(lo <= hi || lo.is_nan() || hi.is_nan(), "Interval::new: lo = {lo} > hi = {hi}");
        if lo.is_nan() || hi.is_nan() {
            Interval::EMPTY
        } else {
            Interval { lo, hi }
        }
    }

    /// The degenerate interval `[x, x]`.
    pub fn point(x: f64) -> Interval {
        Interval { lo: x, hi: x }
    }

    /// Whether the interval is empty (a bound is NaN).
    pub fn is_empty(self) -> bool {
        self.lo.is_nan() || self.hi.is_nan()
    }

    /// Whether `lo == hi`.
    pub fn is_point(self) -> bool {
        self.lo == self.hi
    }

    /// `hi - lo`, rounded up (NaN for the empty interval, `inf` for
    /// unbounded ones).
    pub fn width(self) -> f64 {
        let w = self.hi - self.lo;
        if !w.is_finite() {
            return w;
        }
        // TwoSum: `err` is exactly (hi - lo) - w.
        let bb = w - self.hi;
        let err = (self.hi - (w - bb)) + (-self.lo - bb);
        if err > 0.0 {
            next_up(w)
        } else {
            w
        }
    }

    /// A point inside the interval, close to the midpoint: `0` for
    /// [`ENTIRE`](Interval::ENTIRE), `±f64::MAX` for half-unbounded
    /// intervals, NaN for the empty one.
    pub fn mid(self) -> f64 {
        match (self.lo.is_infinite(), self.hi.is_infinite()) {
            _ if self.is_empty() => f64::NAN,
            _ if self.lo == self.hi => self.lo,
            (true, true) => 0.0,
            (true, false) => f64::MIN,
            (false, true) => f64::MAX,
            (false, false) => (0.5 * self.lo + 0.5 * self.hi).clamp(self.lo, self.hi),
        }
    }

    /// Largest absolute value of a point of the interval.
    pub fn mag(self) -> f64 {
        self.lo.abs().max(self.hi.abs())
    }

    /// Smallest absolute value of a point of the interval.
    pub fn mig(self) -> f64 {
        if self.lo <= 0.0 && self.hi >= 0.0 {
            0.0
        } else {
            self.lo.abs().min(self.hi.abs())
        }
    }

    /// Whether `x` lies in the interval (false for NaN `x` and for the empty
    /// interval).
    pub fn contains(self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }

    /// Whether `other` is a subset of `self` (the empty set is a subset of
    /// every interval).
    pub fn encloses(self, other: Interval) -> bool {
        other.is_empty() || (self.lo <= other.lo && other.hi <= self.hi)
    }

    /// The smallest interval containing both (the convex hull).
    pub fn hull(self, other: Interval) -> Interval {
        if self.is_empty() {
            other
        } else if other.is_empty() {
            self
        } else {
            Interval { lo: self.lo.min(other.lo), hi: self.hi.max(other.hi) }
        }
    }

    /// The intersection (possibly empty).
    pub fn intersect(self, other: Interval) -> Interval {
        let lo = self.lo.max(other.lo);
        let hi = self.hi.min(other.hi);
        if self.is_empty() || other.is_empty() || lo > hi {
            Interval::EMPTY
        } else {
            Interval { lo, hi }
        }
    }

    /// Widens by `n` ulps on each side.
    fn widen(self, n: u32) -> Interval {
        Interval { lo: down_n(self.lo, n), hi: up_n(self.hi, n) }
    }

    /// Image of a monotone non-decreasing `f`, widened by
    /// [`TRANSCENDENTAL_ULPS`].
    fn increasing(self, f: fn(f64) -> f64) -> Interval {
        if self.is_empty() {
            return self;
        }
        Interval { lo: f(self.lo), hi: f(self.hi) }.widen(TRANSCENDENTAL_ULPS)
    }

    /// `r`, an enclosure of `f` over `self` for an `f` that has the sign of its argument
    /// where it is evaluated (`f(x) >= 0` for `x >= 0`, `f(x) <= 0` for `x <= 0`), with
    /// that sign kept: the widening of `r` for the rounding of `std` could only have taken it
    /// past 0 (`sin([0, 0.1])` starts at 0, not at a few ulps below).
    fn keep_sign(self, mut r: Interval) -> Interval {
        if self.is_empty() || r.is_empty() {
            return r;
        }
        if self.lo >= 0.0 && r.lo < 0.0 {
            r.lo = 0.0;
        }
        if self.hi <= 0.0 && r.hi > 0.0 {
            r.hi = 0.0;
        }
        r
    }

    /// Clamps the bounds to `[lo, hi]` (a known range of the function).
    fn clamp_to(self, lo: f64, hi: f64) -> Interval {
        if self.is_empty() {
            return self;
        }
        Interval { lo: self.lo.max(lo), hi: self.hi.min(hi) }
    }

    /// `x^2`; starts at exactly 0 when the interval contains 0.
    pub fn sqr(self) -> Interval {
        self.powi(2)
    }

    /// `x^n` for an integer `n`: tight for even powers (`[-1, 2]^2 = [0, 4]`
    /// up to rounding), monotone for odd ones, `1 / x^|n|` for negative `n`.
    pub fn powi(self, n: i32) -> Interval {
        if self.is_empty() {
            return self;
        }
        if n < 0 {
            return self.powi_abs(n.unsigned_abs()).recip();
        }
        self.powi_abs(n.unsigned_abs())
    }

    fn powi_abs(self, n: u32) -> Interval {
        if n == 0 {
            return Interval::point(1.0);
        }
        if n.is_multiple_of(2) {
            Interval { lo: pow_dir(self.mig(), n, false), hi: pow_dir(self.mag(), n, true) }
        } else {
            let odd = |x: f64, up: bool| {
                if x >= 0.0 {
                    pow_dir(x, n, up)
                } else {
                    -pow_dir(-x, n, !up)
                }
            };
            Interval { lo: odd(self.lo, false), hi: odd(self.hi, true) }
        }
    }

    /// `1 / x`.
    pub fn recip(self) -> Interval {
        Interval::point(1.0) / self
    }

    /// `x^y` (`f64::powf` semantics): integer point exponents go through
    /// [`powi`](Interval::powi) (negative bases allowed); otherwise the base
    /// is clipped to `x >= 0`, except that a negative base with an exponent
    /// interval containing an integer gives [`ENTIRE`](Interval::ENTIRE).
    pub fn pow(self, y: Interval) -> Interval {
        if self.is_empty() || y.is_empty() {
            return Interval::EMPTY;
        }
        if y.is_point() && y.lo.fract() == 0.0 && y.lo.abs() <= f64::from(i32::MAX) {
            // Point evaluation uses `powf`, which need not match the
            // multiplication sequence of `powi`: allow a few more ulps.
            return self.powi(y.lo as i32).widen(TRANSCENDENTAL_ULPS);
        }
        if self.lo < 0.0 && y.lo.ceil() <= y.hi {
            return Interval::ENTIRE;
        }
        if self.hi < 0.0 {
            return Interval::EMPTY;
        }
        let (a, b) = (self.lo.max(0.0), self.hi);
        // x^y is monotone in each argument on x >= 0: extremes at corners.
        let c = [a.powf(y.lo), a.powf(y.hi), b.powf(y.lo), b.powf(y.hi)];
        let lo = c.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = c.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Interval { lo, hi }.widen(TRANSCENDENTAL_ULPS).clamp_to(0.0, f64::INFINITY)
    }

    /// `sqrt(x)` on the part of the interval with `x >= 0`.
    pub fn sqrt(self) -> Interval {
        if self.is_empty() || self.hi < 0.0 {
            return Interval::EMPTY;
        }
        let lo = if self.lo <= 0.0 { 0.0 } else { next_down(self.lo.sqrt()).max(0.0) };
        let hi = if self.hi == 0.0 { 0.0 } else { next_up(self.hi.sqrt()) };
        Interval { lo, hi }
    }

    /// `exp(x)`.
    pub fn exp(self) -> Interval {
        self.increasing(f64::exp).clamp_to(0.0, f64::INFINITY)
    }

    /// Shared code of `ln` and `log10`.
    fn log_with(self, f: fn(f64) -> f64) -> Interval {
        if self.is_empty() || self.hi < 0.0 {
            return Interval::EMPTY;
        }
        let lo = if self.lo <= 0.0 { f64::NEG_INFINITY } else { down_n(f(self.lo), TRANSCENDENTAL_ULPS) };
        Interval { lo, hi: up_n(f(self.hi), TRANSCENDENTAL_ULPS) }
    }

    /// Natural logarithm on the part of the interval with `x >= 0`
    /// (`ln(0) = -inf`).
    pub fn ln(self) -> Interval {
        self.log_with(f64::ln)
    }

    /// Base-10 logarithm on the part of the interval with `x >= 0`.
    pub fn log10(self) -> Interval {
        self.log_with(f64::log10)
    }

    /// Shared code of `sin` and `cos`: `max_at`/`min_at` are the positions of
    /// the maxima/minima modulo 2 pi.
    fn periodic(self, f: fn(f64) -> f64, max_at: f64, min_at: f64) -> Interval {
        if self.is_empty() {
            return self;
        }
        // Width >= 2 pi (or infinite bounds): the full range. (Narrower
        // intervals containing a full period are caught below anyway.)
        let width = self.hi - self.lo;
        if width.is_nan() || width >= TAU {
            return Interval::new(-1.0, 1.0);
        }
        let (a, b) = (f(self.lo), f(self.hi));
        let mut r = Interval { lo: a.min(b), hi: a.max(b) }.widen(TRANSCENDENTAL_ULPS);
        if may_contain_periodic(self.lo, self.hi, max_at, TAU) {
            r.hi = 1.0;
        }
        if may_contain_periodic(self.lo, self.hi, min_at, TAU) {
            r.lo = -1.0;
        }
        r.clamp_to(-1.0, 1.0)
    }

    /// `sin(x)`, including the extrema ±1 when the interval contains their
    /// positions; `[-1, 1]` for intervals of width `>= 2 pi`.
    pub fn sin(self) -> Interval {
        let r = self.periodic(f64::sin, FRAC_PI_2, -FRAC_PI_2);
        // sin has the sign of x on [-pi, pi], which holds [-PI, PI] (the double PI is below
        // pi).
        if !self.is_empty() && self.lo >= -PI && self.hi <= PI {
            self.keep_sign(r)
        } else {
            r
        }
    }

    /// `cos(x)`, like [`sin`](Interval::sin).
    pub fn cos(self) -> Interval {
        self.periodic(f64::cos, 0.0, PI)
    }

    /// `tan(x)`: monotone between poles; [`ENTIRE`](Interval::ENTIRE) if
    /// the interval may contain a pole.
    pub fn tan(self) -> Interval {
        if self.is_empty() {
            return self;
        }
        if self.may_contain_tan_pole() {
            return Interval::ENTIRE;
        }
        self.increasing(f64::tan)
    }

    /// Whether the (non-empty) interval may contain a pole `pi/2 + k pi` of `tan`
    /// (conservative, like [`tan`](Interval::tan), which is `ENTIRE` exactly then).
    pub(crate) fn may_contain_tan_pole(self) -> bool {
        let width = self.hi - self.lo;
        width.is_nan() || width >= PI || may_contain_periodic(self.lo, self.hi, FRAC_PI_2, PI)
    }

    /// `asin(x)` on the part of the interval inside `[-1, 1]`.
    pub fn asin(self) -> Interval {
        if self.is_empty() || self.hi < -1.0 || self.lo > 1.0 {
            return Interval::EMPTY;
        }
        let x = self.clamp_to(-1.0, 1.0);
        x.keep_sign(x.increasing(f64::asin))
    }

    /// `acos(x)` on the part of the interval inside `[-1, 1]`.
    pub fn acos(self) -> Interval {
        if self.is_empty() || self.hi < -1.0 || self.lo > 1.0 {
            return Interval::EMPTY;
        }
        let x = self.clamp_to(-1.0, 1.0);
        Interval { lo: x.hi.acos(), hi: x.lo.acos() }.widen(TRANSCENDENTAL_ULPS).clamp_to(0.0, f64::INFINITY)
    }

    /// `atan(x)`.
    pub fn atan(self) -> Interval {
        self.keep_sign(self.increasing(f64::atan))
    }

    /// `sinh(x)`.
    pub fn sinh(self) -> Interval {
        self.keep_sign(self.increasing(f64::sinh))
    }

    /// `cosh(x)` (minimum 1 at 0).
    pub fn cosh(self) -> Interval {
        if self.is_empty() {
            return self;
        }
        let r = if self.lo >= 0.0 {
            Interval { lo: self.lo.cosh(), hi: self.hi.cosh() }
        } else if self.hi <= 0.0 {
            Interval { lo: self.hi.cosh(), hi: self.lo.cosh() }
        } else {
            Interval { lo: 1.0, hi: self.lo.cosh().max(self.hi.cosh()) }
        };
        r.widen(TRANSCENDENTAL_ULPS).clamp_to(1.0, f64::INFINITY)
    }

    /// `tanh(x)`.
    pub fn tanh(self) -> Interval {
        self.keep_sign(self.increasing(f64::tanh).clamp_to(-1.0, 1.0))
    }

    /// `|x|` (exact).
    pub fn abs(self) -> Interval {
        if self.is_empty() || self.lo >= 0.0 {
            self
        } else if self.hi <= 0.0 {
            -self
        } else {
            Interval { lo: 0.0, hi: self.mag() }
        }
    }

    /// `sign(x)` (-1, 0 or 1; exact).
    pub fn sign(self) -> Interval {
        Interval { lo: crate::ast::sign(self.lo), hi: crate::ast::sign(self.hi) }
    }

    /// Pointwise minimum (exact).
    pub fn min(self, other: Interval) -> Interval {
        if self.is_empty() || other.is_empty() {
            return Interval::EMPTY;
        }
        Interval { lo: self.lo.min(other.lo), hi: self.hi.min(other.hi) }
    }

    /// Pointwise maximum (exact).
    pub fn max(self, other: Interval) -> Interval {
        if self.is_empty() || other.is_empty() {
            return Interval::EMPTY;
        }
        Interval { lo: self.lo.max(other.lo), hi: self.hi.max(other.hi) }
    }

    /// `atan2(y, x)` with `self = y`. If the box may touch the branch cut
    /// (`x <= 0`, `y = 0`), the result is the full range `[-pi, pi]`
    /// (outward rounded); otherwise the extremes are taken at the corners.
    pub fn atan2(self, x: Interval) -> Interval {
        let y = self;
        if y.is_empty() || x.is_empty() {
            return Interval::EMPTY;
        }
        let pi_up = next_up(PI);
        if x.lo <= 0.0 && y.lo <= 0.0 && y.hi >= 0.0 {
            return Interval { lo: -pi_up, hi: pi_up };
        }
        let c = [y.lo.atan2(x.lo), y.lo.atan2(x.hi), y.hi.atan2(x.lo), y.hi.atan2(x.hi)];
        let lo = c.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = c.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Interval { lo, hi }.widen(TRANSCENDENTAL_ULPS).clamp_to(-pi_up, pi_up)
    }
}

impl fmt::Display for Interval {
    /// `[lo, hi]`, with the bounds formatted like `f64` (honouring the
    /// precision, e.g. `{:.3}`).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("[")?;
        fmt::Display::fmt(&self.lo, f)?;
        f.write_str(", ")?;
        fmt::Display::fmt(&self.hi, f)?;
        f.write_str("]")
    }
}

impl From<f64> for Interval {
    /// The point interval `[x, x]`.
    fn from(x: f64) -> Interval {
        Interval::point(x)
    }
}

impl Neg for Interval {
    type Output = Interval;
    /// `[-hi, -lo]` (exact).
    fn neg(self) -> Interval {
        Interval { lo: -self.hi, hi: -self.lo }
    }
}

impl Add for Interval {
    type Output = Interval;
    /// `[lo1 + lo2, hi1 + hi2]`, rounded outward.
    fn add(self, rhs: Interval) -> Interval {
        Interval { lo: add_down(self.lo, rhs.lo), hi: add_up(self.hi, rhs.hi) }
    }
}

impl Sub for Interval {
    type Output = Interval;
    /// `[lo1 - hi2, hi1 - lo2]`, rounded outward.
    fn sub(self, rhs: Interval) -> Interval {
        Interval { lo: add_down(self.lo, -rhs.hi), hi: add_up(self.hi, -rhs.lo) }
    }
}

impl Mul for Interval {
    type Output = Interval;
    /// Hull of the four endpoint products, rounded outward (`0 * inf = 0`).
    fn mul(self, rhs: Interval) -> Interval {
        if self.is_empty() || rhs.is_empty() {
            return Interval::EMPTY;
        }
        let (a, b, c, d) = (self.lo, self.hi, rhs.lo, rhs.hi);
        Interval {
            lo: mul_down(a, c).min(mul_down(a, d)).min(mul_down(b, c)).min(mul_down(b, d)),
            hi: mul_up(a, c).max(mul_up(a, d)).max(mul_up(b, c)).max(mul_up(b, d)),
        }
    }
}

impl Div for Interval {
    type Output = Interval;
    /// Hull of the four endpoint quotients, rounded outward;
    /// [`ENTIRE`](Interval::ENTIRE) if the divisor contains 0.
    fn div(self, rhs: Interval) -> Interval {
        if self.is_empty() || rhs.is_empty() {
            return Interval::EMPTY;
        }
        if rhs.contains(0.0) {
            return Interval::ENTIRE;
        }
        let (a, b, c, d) = (self.lo, self.hi, rhs.lo, rhs.hi);
        Interval {
            lo: div_down(a, c).min(div_down(a, d)).min(div_down(b, c)).min(div_down(b, d)),
            hi: div_up(a, c).max(div_up(a, d)).max(div_up(b, c)).max(div_up(b, d)),
        }
    }
}

macro_rules! scalar_ops {
    ($($tr:ident $method:ident),*) => {$(
        impl $tr<f64> for Interval {
            type Output = Interval;
            /// The operation with the point interval `[rhs, rhs]`.
            fn $method(self, rhs: f64) -> Interval {
                $tr::$method(self, Interval::point(rhs))
            }
        }
    )*};
}
scalar_ops!(Add add, Sub sub, Mul mul, Div div);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn next_up_down() {
        assert_eq!(next_up(1.0), 1.0 + f64::EPSILON);
        assert_eq!(next_down(1.0), 1.0 - f64::EPSILON / 2.0);
        assert_eq!(next_up(0.0), f64::from_bits(1));
        assert_eq!(next_up(-0.0), f64::from_bits(1));
        assert_eq!(next_down(0.0), -f64::from_bits(1));
        assert_eq!(next_up(f64::MAX), f64::INFINITY);
        assert_eq!(next_up(f64::NEG_INFINITY), f64::MIN);
        assert_eq!(next_down(f64::INFINITY), f64::MAX);
        assert_eq!(next_up(f64::INFINITY), f64::INFINITY);
        assert_eq!(next_up(-1.0), -1.0 + f64::EPSILON / 2.0);
    }

    /// The odd functions keep the sign of their argument at 0 instead of widening past it:
    /// `sin([0, b]) >= 0` is proved (a delay profile `sin(t)` is non-negative), and the
    /// enclosures still hold the values on the other side of 0 and past pi.
    #[test]
    fn odd_functions_keep_their_sign_at_zero() {
        let (pos, neg) = (Interval::new(0.0, 0.1), Interval::new(-0.1, 0.0));
        type Pair = (fn(Interval) -> Interval, fn(f64) -> f64);
        let fs: [(&str, Pair); 5] = [
            ("sin", (Interval::sin, f64::sin)),
            ("atan", (Interval::atan, f64::atan)),
            ("sinh", (Interval::sinh, f64::sinh)),
            ("tanh", (Interval::tanh, f64::tanh)),
            ("asin", (Interval::asin, f64::asin)),
        ];
        for (name, (f, g)) in fs {
            let (p, n) = (f(pos), f(neg));
            assert_eq!(p.lo, 0.0, "{name}: {p:?}");
            assert_eq!(n.hi, 0.0, "{name}: {n:?}");
            assert!(p.contains(g(0.1)) && n.contains(g(-0.1)), "{name}");
            assert_eq!(f(Interval::point(0.0)), Interval::new(0.0, 0.0), "{name}");
            let both = f(Interval::new(-0.1, 0.1));
            assert!(both.lo < g(-0.1) && both.hi > g(0.1), "{name}: {both:?}");
        }
        // Past pi sin is negative: no sign kept there.
        assert!(Interval::new(3.0, 3.2).sin().lo <= (3.2f64).sin());
        assert!(Interval::new(0.0, 3.2).sin().lo < 0.0);
        assert!(Interval::new(-PI, 0.0).sin().hi == 0.0 && Interval::new(-PI, 0.0).sin().lo == -1.0);
    }

    #[test]
    fn pow_dir_brackets_powi() {
        for &x in &[0.3, 1.1, 2.7, 10.0, 1e-3] {
            for n in 0..20 {
                let p = powi_f64(x, n as i32);
                assert!(pow_dir(x, n, false) <= p && p <= pow_dir(x, n, true));
            }
        }
    }

    #[test]
    fn periodic_test_is_conservative() {
        assert!(may_contain_periodic(1.0, 2.0, FRAC_PI_2, TAU));
        assert!(!may_contain_periodic(2.0, 3.0, FRAC_PI_2, TAU));
        assert!(may_contain_periodic(FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, TAU));
        assert!(may_contain_periodic(-5.0, -4.0, FRAC_PI_2, TAU)); // -3pi/2
    }
}
