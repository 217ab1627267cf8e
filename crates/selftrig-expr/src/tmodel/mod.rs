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
//! - Coefficients are computed in outward-rounded interval arithmetic; each is then replaced
//!   by a floating-point number inside it, and the difference times the range of its monomial
//!   (a subset of `[-1, 1]`) is added to the remainder (`settle`).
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

    /// The model with the terms `terms` (in any order, repeated monomials summed) and the
    /// remainder `rem`: each coefficient replaced by a point inside it (the difference to
    /// the remainder), terms above the order bounded into the remainder.
    fn settle(&self, mut terms: Vec<(Mono, Interval)>, mut rem: Interval) -> Tm {
        terms.sort_unstable_by_key(|t| t.0);
        let mut out: Vec<(Mono, f64)> = Vec::with_capacity(terms.len());
        let mut i = 0;
        while i < terms.len() {
            let m = terms[i].0;
            let mut c = terms[i].1;
            i += 1;
            while i < terms.len() && terms[i].0 == m {
                c = c + terms[i].1;
                i += 1;
            }
            let range = self.range(m);
            if degree(m) > self.order {
                rem = rem + c * range;
                continue;
            }
            let mid = c.mid();
            if mid != 0.0 {
                out.push((m, mid));
            }
            if !c.is_point() || mid != c.lo {
                rem = rem + (c - Interval::point(mid)) * range;
            }
        }
        Tm { terms: out, rem }
    }

    /// The constant `c` (an interval: its midpoint the polynomial, the rest the remainder).
    pub fn constant(&self, c: Interval) -> Tm {
        self.settle(vec![(0, c)], Interval::point(0.0))
    }

    /// `c + r v_i`: a variable's affine map onto an interval of values.
    pub fn affine(&self, i: usize, c: f64, r: f64) -> Tm {
        assert!(i < self.vars, "TmSpace::affine: variable {i} of {}", self.vars);
        let v: Mono = 1 << (4 * i);
        self.settle(vec![(0, Interval::point(c)), (v, Interval::point(r))], Interval::point(0.0))
    }

    /// A model with a zero polynomial and the remainder `rem` (a value known only to lie in
    /// `rem`).
    pub fn interval(&self, rem: Interval) -> Tm {
        Tm { terms: Vec::new(), rem }
    }

    /// `a + b`.
    pub fn add(&self, a: &Tm, b: &Tm) -> Tm {
        let terms = a.terms.iter().chain(&b.terms).map(|&(m, c)| (m, Interval::point(c))).collect();
        self.settle(terms, a.rem + b.rem)
    }

    /// `a - b`.
    pub fn sub(&self, a: &Tm, b: &Tm) -> Tm {
        self.add(a, &b.neg())
    }

    /// `c a` for an interval `c`.
    pub fn scale(&self, a: &Tm, c: Interval) -> Tm {
        let terms = a.terms.iter().map(|&(m, v)| (m, Interval::point(v) * c)).collect();
        self.settle(terms, a.rem * c)
    }

    /// `a + c` for an interval `c`.
    pub fn add_constant(&self, a: &Tm, c: Interval) -> Tm {
        self.add(a, &self.constant(c))
    }

    /// `a b`.
    pub fn mul(&self, a: &Tm, b: &Tm) -> Tm {
        let mut terms = Vec::with_capacity(a.terms.len() * b.terms.len());
        for &(ma, ca) in &a.terms {
            for &(mb, cb) in &b.terms {
                terms.push((ma + mb, Interval::point(ca) * Interval::point(cb)));
            }
        }
        let (pa, pb) = (self.bound_poly(a), self.bound_poly(b));
        let rem = pa * b.rem + pb * a.rem + a.rem * b.rem;
        self.settle(terms, rem)
    }

    /// `int_0^t a dt` over the time variable (`t` in `[0, 1]`); `None` without one.
    pub fn integrate_time(&self, a: &Tm) -> Option<Tm> {
        let t = self.time?;
        let unit: Mono = 1 << (4 * t);
        let terms = a
            .terms
            .iter()
            .map(|&(m, c)| {
                let k = exponent(m, t) as f64;
                (m + unit, Interval::point(c) / Interval::point(k + 1.0))
            })
            .collect();
        // int_0^t r(s) ds lies in t I, within the hull of 0 and I for t in [0, 1].
        Some(self.settle(terms, a.rem.hull(Interval::point(0.0))))
    }

    /// The model at time 1 (a model in the other variables); `None` without a time variable.
    pub fn at_time_end(&self, a: &Tm) -> Option<Tm> {
        let t = self.time?;
        let mask: Mono = !(0xf << (4 * t));
        Some(self.settle(a.terms.iter().map(|&(m, c)| (m & mask, Interval::point(c))).collect(), a.rem))
    }

    /// An enclosure of the range of the polynomial part over the domain.
    pub fn bound_poly(&self, a: &Tm) -> Interval {
        let mut acc = Interval::point(0.0);
        // Per [-1, 1] variable: the coefficients of v_i and v_i^2 (bounded over time).
        let mut quad: Vec<(Interval, Interval)> = vec![(Interval::point(0.0), Interval::point(0.0)); self.vars];
        for &(m, c) in &a.terms {
            let c = Interval::point(c);
            match self.univariate(m) {
                Some((i, k, time_range)) if k <= 2 => {
                    let slot = &mut quad[i];
                    if k == 1 {
                        slot.0 = slot.0 + c * time_range;
                    } else {
                        slot.1 = slot.1 + c * time_range;
                    }
                }
                _ => acc = acc + c * self.range(m),
            }
        }
        for (b, a2) in quad {
            if b != Interval::point(0.0) || a2 != Interval::point(0.0) {
                acc = acc + quadratic_range(a2, b);
            }
        }
        acc
    }

    /// The range of `a` over the domain: polynomial part and remainder.
    pub fn bound(&self, a: &Tm) -> Interval {
        self.bound_poly(a) + a.rem
    }

    /// `Some((i, k, range of the time factor))` when the monomial is `v_i^k t^j` for one
    /// `[-1, 1]` variable `i` and `k >= 1`.
    fn univariate(&self, m: Mono) -> Option<(usize, u32, Interval)> {
        let mut found = None;
        for i in 0..self.vars {
            let k = exponent(m, i);
            if k == 0 || Some(i) == self.time {
                continue;
            }
            if found.is_some() {
                return None;
            }
            found = Some((i, k));
        }
        let (i, k) = found?;
        let time_range = match self.time {
            Some(t) if exponent(m, t) > 0 => Interval::new(0.0, 1.0),
            _ => Interval::point(1.0),
        };
        Some((i, k, time_range))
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

/// The exponent of variable `i` in `m`.
fn exponent(m: Mono, i: usize) -> u32 {
    ((m >> (4 * i)) & 0xf) as u32
}

/// The total degree of `m`.
fn degree(mut m: Mono) -> u32 {
    let mut d = 0;
    while m != 0 {
        d += (m & 0xf) as u32;
        m >>= 4;
    }
    d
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
