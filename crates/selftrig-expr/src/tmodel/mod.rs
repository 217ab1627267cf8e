//! Taylor models: a multivariate polynomial with `f64` coefficients in normalised variables
//! and an outward-rounded interval remainder (Berz & Makino 1998).
//!
//! A [`Tm`] over a [`TmSpace`] of `m` variables stands for the set of functions `g` of
//! `v = (v_0, .., v_{m-1})` with `g(v) - p(v)` in the remainder `I` for every `v` of the
//! domain, `p` the polynomial. Every variable ranges over `[-1, 1]`, except the space's time
//! variable, which ranges over `[0, 1]`. The polynomial has total degree at most the space's
//! order.
//!
//! # Soundness
//!
//! Each operation encloses the exact result of the operation on every pair of members:
//!
//! - Coefficients are computed in floating point; the rounding error of each operation is
//!   at most the unit roundoff times the magnitude of its result (plus the smallest normal
//!   number for an underflow), and the sum of these bounds, times the range of a monomial
//!   (at most 1 in magnitude), is added to the remainder (`settle`). Interval constants are
//!   split into a midpoint and a remainder.
//! - Terms above the order are bounded over the domain and moved to the remainder
//!   (truncation).
//! - A product `(p + I)(q + J) = pq + pJ + qI + IJ` adds `B(p) J + B(q) I + I J` to the
//!   remainder of `pq`, with `B` a range bound of the polynomial ([`Tm::bound`]).
//! - Elementary functions are composed by their Taylor polynomial at the constant part
//!   with the Lagrange remainder over the model's range ([`func`]).
//!
//! The range bound [`Tm::bound`] is exact for the terms that are univariate in one
//! `[-1, 1]` variable up to degree 2 (with coefficients that may depend on time, bounded over
//! `[0, 1]`), and bounds the others monomial by monomial.
//!
//! References: M. Berz, K. Makino, "Verified integration of ODEs and flows using differential
//! algebraic methods on high-order Taylor models", Reliable Computing 4 (1998); K. Makino,
//! M. Berz, "Taylor models and other validated functional inclusion methods", Int. J. Pure
//! Appl. Math. 4 (2003).

mod eval;
mod func;

use crate::interval::Interval;

/// The most variables a space can have (four bits of a `u128` per variable).
pub const MAX_TM_VARIABLES: usize = 32;

/// The highest order of a Taylor model (a variable's exponent fits in four bits).
pub const MAX_TM_ORDER: u32 = 15;

/// A monomial: variable `i`'s exponent in bits `4 i .. 4 i + 4`.
type Mono = u128;

/// The variables and the order of a family of Taylor models.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TmSpace {
    vars: usize,
    order: u32,
    /// The variable that ranges over `[0, 1]`.
    time: Option<usize>,
}

impl TmSpace {
    /// `vars` variables (at most [`MAX_TM_VARIABLES`]), polynomials of total degree at most
    /// `order` (at most [`MAX_TM_ORDER`]); `time` ranges over `[0, 1]`, the others over
    /// `[-1, 1]`. `None` when a limit is exceeded.
    pub fn new(vars: usize, order: u32, time: Option<usize>) -> Option<TmSpace> {
        let ok = vars <= MAX_TM_VARIABLES && (1..=MAX_TM_ORDER).contains(&order) && time.is_none_or(|t| t < vars);
        ok.then_some(TmSpace { vars, order, time })
    }

    /// The same variables with polynomials of degree up to `order` (capped at
    /// [`MAX_TM_ORDER`]): models of one space are models of the other, so that products
    /// can be formed without truncation.
    pub fn with_order(&self, order: u32) -> TmSpace {
        TmSpace { order: order.clamp(1, MAX_TM_ORDER), ..self.clone() }
    }

    /// The number of variables.
    pub fn vars(&self) -> usize {
        self.vars
    }

    /// The order.
    pub fn order(&self) -> u32 {
        self.order
    }

    /// The time variable.
    pub fn time(&self) -> Option<usize> {
        self.time
    }

    /// The range of a monomial over the domain: `[1, 1]` for the constant, `[0, 1]` when
    /// every `[-1, 1]` variable has an even exponent, else `[-1, 1]`.
    fn range(&self, m: Mono) -> Interval {
        if m == 0 {
            return Interval::point(1.0);
        }
        let odd = (0..self.vars).any(|i| Some(i) != self.time && exponent(m, i) & 1 == 1);
        if odd {
            Interval::new(-1.0, 1.0)
        } else {
            Interval::new(0.0, 1.0)
        }
    }

    /// The model with the terms `terms` (in any order, repeated monomials summed), the
    /// remainder `rem`, and `err` a first-order bound of the absolute error of the computed
    /// coefficients (summed over the terms: every monomial's magnitude is at most 1 on the
    /// domain) after `ops` multiplications or divisions (each may underflow). The
    /// rounding of the sums of repeated monomials is added to it, terms above the order are
    /// bounded into the remainder, and so is the error.
    fn settle(&self, mut terms: Vec<(Mono, f64)>, mut rem: Interval, (err, ops): (f64, usize)) -> Tm {
        // A stable sort: it merges the sorted runs the operations give.
        terms.sort_by_key(|t| t.0);
        let mut out: Vec<(Mono, f64)> = Vec::with_capacity(terms.len());
        // Sum of |s| over the rounded sums s: each is within u |s| of the exact sum.
        let mut rounded = 0.0;
        let mut i = 0;
        while i < terms.len() {
            let (m, mut c) = terms[i];
            i += 1;
            while i < terms.len() && terms[i].0 == m {
                c += terms[i].1;
                rounded += c.abs();
                i += 1;
            }
            if degree(m) > self.order {
                rem = rem + Interval::point(c) * self.range(m);
            } else if c != 0.0 {
                out.push((m, c));
            }
        }
        let e = error_bound(err + rounded * UNIT_ROUNDOFF, ops);
        if e > 0.0 {
            rem = rem + Interval::new(-e, e);
        }
        Tm { terms: out, rem }
    }

    /// `c` as a point and the remainder of `c` around it.
    fn split(c: Interval) -> (f64, Interval) {
        let mid = c.mid();
        (mid, c - Interval::point(mid))
    }

    /// The constant `c` (an interval: its midpoint the polynomial, the rest the remainder).
    pub fn constant(&self, c: Interval) -> Tm {
        let (mid, rest) = Self::split(c);
        self.settle(vec![(0, mid)], rest, (0.0, 0))
    }

    /// `c + r v_i`: a variable's affine map onto an interval of values.
    pub fn affine(&self, i: usize, c: f64, r: f64) -> Tm {
        assert!(i < self.vars, "TmSpace::affine: variable {i} of {}", self.vars);
        let v: Mono = 1 << (4 * i);
        self.settle(vec![(0, c), (v, r)], Interval::point(0.0), (0.0, 0))
    }

    /// A model with a zero polynomial and the remainder `rem` (a value known only to lie in
    /// `rem`).
    pub fn interval(&self, rem: Interval) -> Tm {
        Tm { terms: Vec::new(), rem }
    }

    /// `a + b`.
    pub fn add(&self, a: &Tm, b: &Tm) -> Tm {
        let terms = a.terms.iter().chain(&b.terms).copied().collect();
        self.settle(terms, a.rem + b.rem, (0.0, 0))
    }

    /// `a - b`.
    pub fn sub(&self, a: &Tm, b: &Tm) -> Tm {
        self.add(a, &b.neg())
    }

    /// `c a` for an interval `c`: the polynomial times its midpoint, the rest of `c` times
    /// the polynomial's range into the remainder.
    pub fn scale(&self, a: &Tm, c: Interval) -> Tm {
        let (mid, rest) = Self::split(c);
        let mut err = 0.0;
        let terms = a
            .terms
            .iter()
            .map(|&(m, v)| {
                let p = v * mid;
                err += p.abs();
                (m, p)
            })
            .collect();
        let rem = a.rem * c + self.bound_poly(a) * rest;
        self.settle(terms, rem, (err * UNIT_ROUNDOFF, a.terms.len()))
    }

    /// `a + c` for an interval `c`.
    pub fn add_constant(&self, a: &Tm, c: Interval) -> Tm {
        self.add(a, &self.constant(c))
    }

    /// `a b`.
    ///
    /// The products above the order go to the remainder as they are formed (each at most
    /// its magnitude on the domain), and the others are sorted by merging: the products of
    /// one term of `a` with the sorted terms of `b` are sorted (adding a monomial to packed
    /// exponents without carries preserves their order).
    pub fn mul(&self, a: &Tm, b: &Tm) -> Tm {
        let mut terms = Vec::with_capacity(a.terms.len() * b.terms.len());
        let (mut err, mut high) = (0.0, 0.0);
        let degrees: Vec<u32> = b.terms.iter().map(|t| degree(t.0)).collect();
        for &(ma, ca) in &a.terms {
            let da = degree(ma);
            for (&(mb, cb), &db) in b.terms.iter().zip(&degrees) {
                let p = ca * cb;
                err += p.abs();
                if da + db > self.order {
                    high += p.abs();
                } else {
                    terms.push((ma + mb, p));
                }
            }
        }
        let (pa, pb) = (self.bound_poly(a), self.bound_poly(b));
        let mut rem = pa * b.rem + pb * a.rem + a.rem * b.rem;
        if high > 0.0 {
            // The sum of the magnitudes, rounded up by the error bound of its own sum.
            let h = high * (1.0 + 2f64.powi(-40));
            rem = rem + Interval::new(-h, h);
        }
        self.settle(terms, rem, (err * UNIT_ROUNDOFF, a.terms.len() * b.terms.len()))
    }

    /// `int_0^t a dt` over the time variable (`t` in `[0, 1]`); `None` without one.
    pub fn integrate_time(&self, a: &Tm) -> Option<Tm> {
        let t = self.time?;
        let unit: Mono = 1 << (4 * t);
        let mut err = 0.0;
        let terms = a
            .terms
            .iter()
            .map(|&(m, c)| {
                let q = c / (exponent(m, t) as f64 + 1.0);
                err += q.abs();
                (m + unit, q)
            })
            .collect();
        // int_0^t r(s) ds lies in t I, within the hull of 0 and I for t in [0, 1].
        Some(self.settle(terms, a.rem.hull(Interval::point(0.0)), (err * UNIT_ROUNDOFF, a.terms.len())))
    }

    /// The model at time 1 (a model in the other variables); `None` without a time variable.
    pub fn at_time_end(&self, a: &Tm) -> Option<Tm> {
        let t = self.time?;
        let mask: Mono = !(0xf << (4 * t));
        Some(self.settle(a.terms.iter().map(|&(m, c)| (m & mask, c)).collect(), a.rem, (0.0, 0)))
    }

    /// An enclosure of the range of the polynomial part over the domain.
    ///
    /// Every term but the constant and the terms in time alone is written, at each point,
    /// as `a v_i^2 + b v_i` for one `[-1, 1]` variable `v_i`, with `a` and `b` in intervals
    /// (see [`Slot`]): then the sum is separable, and the range of each variable's
    /// quadratic is exact ([`quadratic_range`]). A term of several variables goes to the
    /// first with an exponent of 2 or more (`m = theta v_i^2`, `theta` in the range of the
    /// rest of the monomial), else to its first two variables by `|v_i v_j| <= (v_i^2 +
    /// v_j^2) / 2`: the variables of lower index (a caller's states) take the terms.
    pub fn bound_poly(&self, a: &Tm) -> Interval {
        let mut acc = Interval::point(0.0);
        let mut slots = [Slot::default(); MAX_TM_VARIABLES];
        for &(m, c) in &a.terms {
            let c = Interval::point(c);
            let time = match self.time {
                Some(t) if exponent(m, t) > 0 => Interval::new(0.0, 1.0),
                _ => Interval::point(1.0),
            };
            let mut vars = (0..self.vars).filter(|&i| Some(i) != self.time && exponent(m, i) > 0);
            let square = (0..self.vars).find(|&i| Some(i) != self.time && exponent(m, i) >= 2);
            match (vars.next(), vars.next(), square) {
                (None, _, _) => acc = acc + c * self.range(m),
                (Some(i), None, _) => slots[i].add_power(c * time, exponent(m, i)),
                (Some(_), Some(_), Some(i)) => {
                    // m = theta v_i^2, theta the rest of the monomial times v_i^(k-2).
                    let rest = m - (2 << (4 * i));
                    slots[i].a = slots[i].a + c * time * self.range(rest);
                }
                (Some(i), Some(j), None) => {
                    // |m| <= |v_i| |v_j| <= (v_i^2 + v_j^2) / 2 (the other factors at most 1).
                    let half = Interval::new(-0.5, 0.5) * Interval::point((c * time).mag());
                    slots[i].a = slots[i].a + half;
                    slots[j].a = slots[j].a + half;
                }
            }
        }
        slots[..self.vars].iter().fold(acc, |acc, s| if s.is_zero() { acc } else { acc + quadratic_range(s.a, s.b) })
    }

    /// The range of `a` over the domain: polynomial part and remainder.
    pub fn bound(&self, a: &Tm) -> Interval {
        self.bound_poly(a) + a.rem
    }

    /// For each variable, the sum of the magnitudes of the coefficients of the terms with
    /// it (the constant aside): how much of the model's width that variable accounts for.
    pub fn weights(&self, a: &Tm) -> Vec<f64> {
        let mut w = vec![0.0; self.vars];
        for &(m, c) in &a.terms {
            for (i, wi) in w.iter_mut().enumerate() {
                if exponent(m, i) > 0 {
                    *wi += c.abs();
                }
            }
        }
        w
    }
}

/// The unit roundoff of `f64` (round to nearest): `|fl(x op y) - x op y| <= u |fl(x op y)|`
/// for the results in the normal range.
const UNIT_ROUNDOFF: f64 = f64::EPSILON / 2.0;

/// `e` made an upper bound of an error that `e` estimates to first order, after `ops`
/// multiplications or divisions: widened by a relative `2^-40` (the rounding of the
/// estimate's own sums, and the second-order terms) and by the smallest normal number per
/// operation (the absolute error of an underflow; additions of floating-point numbers
/// are exact where their result is subnormal).
fn error_bound(e: f64, ops: usize) -> f64 {
    if e == 0.0 && ops == 0 {
        return 0.0;
    }
    e * (1.0 + 2f64.powi(-40)) + ops as f64 * f64::MIN_POSITIVE
}

/// The exponent of variable `i` in `m`.
fn exponent(m: Mono, i: usize) -> u32 {
    ((m >> (4 * i)) & 0xf) as u32
}

/// The total degree of `m` (at most 255: the degrees of models and their products, at
/// most twice [`MAX_TM_ORDER`]).
fn degree(m: Mono) -> u32 {
    const NIBBLES: u128 = 0x0f0f_0f0f_0f0f_0f0f_0f0f_0f0f_0f0f_0f0f;
    const BYTES: u128 = 0x0101_0101_0101_0101_0101_0101_0101_0101;
    // Pairs of nibbles summed into bytes, then the bytes summed into the top byte.
    let pairs = (m & NIBBLES) + ((m >> 4) & NIBBLES);
    (pairs.wrapping_mul(BYTES) >> 120) as u32
}

/// The terms of one variable `v` in [`TmSpace::bound_poly`]: at every point, their sum is
/// `a v^2 + b v` for some `a` in `a` and `b` in `b`.
#[derive(Clone, Copy, Debug)]
struct Slot {
    a: Interval,
    b: Interval,
}

impl Default for Slot {
    fn default() -> Self {
        Slot { a: Interval::point(0.0), b: Interval::point(0.0) }
    }
}

impl Slot {
    /// Adds `c v^k` (`k >= 1`, `c` an interval): `v` and `v^2` as they are; for `k >= 3`,
    /// `v^k = theta v^2` with `theta = v^(k-2)` in `[0, 1]` (`k` even) or `[-1, 1]` (odd).
    fn add_power(&mut self, c: Interval, k: u32) {
        match k {
            1 => self.b = self.b + c,
            2 => self.a = self.a + c,
            _ if k.is_multiple_of(2) => self.a = self.a + c * Interval::new(0.0, 1.0),
            _ => self.a = self.a + c * Interval::new(-1.0, 1.0),
        }
    }

    fn is_zero(&self) -> bool {
        self.a == Interval::point(0.0) && self.b == Interval::point(0.0)
    }
}

/// An enclosure of `{a v^2 + b v : v in [-1, 1], a in A, b in B}`: the upper end at
/// `a = A.hi`, `|b| = mag B`; the lower end at `a = A.lo`, `|b| = mag B` (the extreme of a
/// quadratic over `[-1, 1]` is monotone in `a` and in `|b|`).
fn quadratic_range(a: Interval, b: Interval) -> Interval {
    let bm = Interval::point(b.mag());
    let hi = quadratic_max(Interval::point(a.hi), bm);
    let lo = -quadratic_max(Interval::point(-a.lo), bm);
    Interval::new(lo.lo.min(hi.hi), hi.hi)
}

/// An enclosure of the maximum of `a v^2 + b v` over `v` in `[-1, 1]` for `b >= 0`, whose
/// upper end is an upper bound: `a + b` when the vertex lies outside (`a >= 0` or
/// `b >= -2a`), else `-b^2 / (4 a)`.
fn quadratic_max(a: Interval, b: Interval) -> Interval {
    if a.lo >= 0.0 || b.lo >= -2.0 * a.lo {
        a + b
    } else {
        -(b.sqr() / (Interval::point(4.0) * a))
    }
}

/// A Taylor model: polynomial terms (sorted by monomial, no zero coefficient) and an
/// interval remainder.
#[derive(Clone, Debug, PartialEq)]
pub struct Tm {
    terms: Vec<(Mono, f64)>,
    rem: Interval,
}

impl Tm {
    /// The remainder.
    pub fn remainder(&self) -> Interval {
        self.rem
    }

    /// The constant coefficient.
    pub fn constant_term(&self) -> f64 {
        self.terms.first().filter(|t| t.0 == 0).map_or(0.0, |t| t.1)
    }

    /// The number of polynomial terms.
    pub fn len(&self) -> usize {
        self.terms.len()
    }

    /// Whether the polynomial is zero.
    pub fn is_empty(&self) -> bool {
        self.terms.is_empty()
    }

    /// `-a` (exact).
    pub fn neg(&self) -> Tm {
        Tm { terms: self.terms.iter().map(|&(m, c)| (m, -c)).collect(), rem: -self.rem }
    }

    /// The model without its remainder (the polynomial alone).
    pub fn polynomial(&self) -> Tm {
        Tm { terms: self.terms.clone(), rem: Interval::point(0.0) }
    }

    /// The model with the remainder `rem`.
    pub fn with_remainder(&self, rem: Interval) -> Tm {
        Tm { terms: self.terms.clone(), rem }
    }

    /// Whether every coefficient and the remainder are finite (and the remainder not empty).
    pub fn is_finite(&self) -> bool {
        self.rem.lo.is_finite() && self.rem.hi.is_finite() && self.terms.iter().all(|t| t.1.is_finite())
    }

    /// The value at a point `v` of the domain, as an enclosure (the remainder included).
    pub fn eval_at(&self, v: &[f64]) -> Interval {
        let mut acc = self.rem;
        for &(m, c) in &self.terms {
            let mut x = Interval::point(c);
            for (i, &vi) in v.iter().enumerate() {
                let k = exponent(m, i);
                if k > 0 {
                    x = x * Interval::point(vi).powi(k as i32);
                }
            }
            acc = acc + x;
        }
        acc
    }
}

#[cfg(test)]
mod tests;
