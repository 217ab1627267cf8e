//! Tight outward-rounded intervals and polynomials with interval coefficients, for the
//! proofs of [`crate::gram`].
//!
//! [`Ival`] rounds like [`selftrig_expr::Interval`] (every bound is a float on the correct
//! side of the exact result), but it widens only when the floating-point operation was
//! inexact: the rounding error of `a + b` is found exactly by Knuth's TwoSum and that of
//! `a * b` by a fused multiply-add (the error-free transformations of Ogita, Rump and Oishi,
//! "Accurate sum and dot product", SIAM J. Sci. Comput. 26, 2005). An exact result is a point,
//! so `a - a` is exactly `[0, 0]`: the proofs need that to see that a coefficient which must
//! vanish (a monomial no Gram basis can produce) does vanish.

use std::collections::BTreeMap;

use crate::poly::{Exponents, Poly};

/// A closed interval `[lo, hi]` of reals (bounds may be infinite; NaN bounds never arise
/// from finite inputs, and an infinite or NaN result makes every proof fail).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ival {
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

fn next_up(x: f64) -> f64 {
    if x.is_nan() || x == f64::INFINITY {
        return x;
    }
    if x == 0.0 {
        return f64::from_bits(1);
    }
    let b = x.to_bits();
    f64::from_bits(if x > 0.0 { b + 1 } else { b - 1 })
}

fn next_down(x: f64) -> f64 {
    -next_up(-x)
}

/// `a + b` rounded down (`up = false`) or up, exact when the sum is (TwoSum).
fn add_dir(a: f64, b: f64, up: bool) -> f64 {
    let s = a + b;
    if !s.is_finite() {
        return if up { f64::INFINITY } else { f64::NEG_INFINITY };
    }
    // Knuth's TwoSum: s + e = a + b exactly.
    let bb = s - a;
    let e = (a - (s - bb)) + (b - bb);
    match (up, e > 0.0, e < 0.0) {
        (true, true, _) => next_up(s),
        (false, _, true) => next_down(s),
        _ => s,
    }
}

/// `a * b` rounded down or up, exact when the product is (FMA error term, trusted while the
/// product is far from the underflow range; otherwise widened by one ulp).
fn mul_dir(a: f64, b: f64, up: bool) -> f64 {
    if a == 0.0 || b == 0.0 {
        return 0.0;
    }
    let p = a * b;
    if !p.is_finite() {
        return if up { f64::INFINITY } else { f64::NEG_INFINITY };
    }
    if p.abs() < 1e-290 {
        return if up { next_up(p) } else { next_down(p) };
    }
    let e = a.mul_add(b, -p);
    match (up, e > 0.0, e < 0.0) {
        (true, true, _) => next_up(p),
        (false, _, true) => next_down(p),
        _ => p,
    }
}

impl Ival {
    /// `[0, 0]`.
    pub const ZERO: Ival = Ival { lo: 0.0, hi: 0.0 };
    /// The point `[x, x]`.
    pub fn point(x: f64) -> Ival {
        Ival { lo: x, hi: x }
    }
    /// `self * s` for a float `s`.
    pub fn scale(self, s: f64) -> Ival {
        self * Ival::point(s)
    }
    /// `max |v|` over the interval (`+inf` if a bound is not finite).
    pub fn mag(self) -> f64 {
        if self.lo.is_nan() || self.hi.is_nan() {
            return f64::INFINITY;
        }
        self.lo.abs().max(self.hi.abs())
    }
    /// Whether the interval is exactly `[0, 0]`.
    pub fn is_zero(self) -> bool {
        self.lo == 0.0 && self.hi == 0.0
    }
    /// The midpoint (a float inside the interval).
    pub fn mid(self) -> f64 {
        if self.lo == self.hi {
            self.lo
        } else {
            0.5 * self.lo + 0.5 * self.hi
        }
    }
    /// Whether `x` lies in the interval.
    pub fn contains(self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }
}

/// `self + o`, rounded outward (exact when the float sum is).
impl std::ops::Add for Ival {
    type Output = Ival;
    fn add(self, o: Ival) -> Ival {
        Ival { lo: add_dir(self.lo, o.lo, false), hi: add_dir(self.hi, o.hi, true) }
    }
}

/// `-self` (exact).
impl std::ops::Neg for Ival {
    type Output = Ival;
    fn neg(self) -> Ival {
        Ival { lo: -self.hi, hi: -self.lo }
    }
}

/// `self - o`.
impl std::ops::Sub for Ival {
    type Output = Ival;
    fn sub(self, o: Ival) -> Ival {
        self + (-o)
    }
}

/// `self * o` (hull of the endpoint products, each rounded outward).
impl std::ops::Mul for Ival {
    type Output = Ival;
    fn mul(self, o: Ival) -> Ival {
        let c = [(self.lo, o.lo), (self.lo, o.hi), (self.hi, o.lo), (self.hi, o.hi)];
        let lo = c.iter().map(|&(a, b)| mul_dir(a, b, false)).fold(f64::INFINITY, f64::min);
        let hi = c.iter().map(|&(a, b)| mul_dir(a, b, true)).fold(f64::NEG_INFINITY, f64::max);
        Ival { lo, hi }
    }
}

/// `sum a_i b_i` rounded up for nonnegative terms given as upper bounds (`a_i, b_i >= 0`).
pub fn dot_up(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |s, (&x, &y)| add_dir(s, mul_dir(x, y, true), true))
}

/// `a / b` rounded down for `a`, `b > 0`... or any finite operands (one ulp outward).
pub fn div_down(a: f64, b: f64) -> f64 {
    let q = a / b;
    if !q.is_finite() {
        return f64::NEG_INFINITY;
    }
    next_down(q)
}

/// `sqrt a` rounded up (`a >= 0`; IEEE `sqrt` is correctly rounded, one ulp up suffices).
pub fn sqrt_up(a: f64) -> f64 {
    next_up(a.max(0.0).sqrt())
}

/// A polynomial with interval coefficients: it stands for every polynomial whose coefficients
/// lie in the intervals (in particular the exact result of the operations that built it).
#[derive(Debug, Clone, PartialEq)]
pub struct IPoly {
    nvars: usize,
    /// Coefficient per exponent vector (no entry: exactly zero).
    pub terms: BTreeMap<Exponents, Ival>,
}

impl IPoly {
    /// Zero in `nvars` variables.
    pub fn zero(nvars: usize) -> IPoly {
        IPoly { nvars, terms: BTreeMap::new() }
    }
    /// The float polynomial `p`, exactly.
    pub fn from_poly(p: &Poly) -> IPoly {
        let mut r = IPoly::zero(p.nvars());
        for (e, c) in p.terms() {
            r.add_term(e.clone(), Ival::point(c));
        }
        r
    }
    /// Number of variables.
    pub fn nvars(&self) -> usize {
        self.nvars
    }
    /// `self += c x^e`.
    pub fn add_term(&mut self, e: Exponents, c: Ival) {
        if c.is_zero() {
            return;
        }
        let t = self.terms.entry(e).or_insert(Ival::ZERO);
        *t = *t + c;
    }
    /// `self + s other` for a float `s`.
    pub fn add_scaled(&self, other: &IPoly, s: f64) -> IPoly {
        let mut r = self.clone();
        for (e, c) in &other.terms {
            r.add_term(e.clone(), c.scale(s));
        }
        r
    }
    /// `self * other`.
    pub fn mul(&self, other: &IPoly) -> IPoly {
        let mut r = IPoly::zero(self.nvars);
        for (e1, c1) in &self.terms {
            for (e2, c2) in &other.terms {
                let e: Exponents = e1.iter().zip(e2).map(|(a, b)| a + b).collect();
                r.add_term(e, *c1 * *c2);
            }
        }
        r
    }
    /// `self * c` for an interval `c`.
    pub fn scale_ival(&self, c: Ival) -> IPoly {
        let mut r = IPoly::zero(self.nvars);
        for (e, v) in &self.terms {
            r.add_term(e.clone(), *v * c);
        }
        r
    }
    /// `d self / d x_i`.
    pub fn derivative(&self, i: usize) -> IPoly {
        let mut r = IPoly::zero(self.nvars);
        for (e, c) in &self.terms {
            if e[i] > 0 {
                let mut f = e.clone();
                f[i] -= 1;
                r.add_term(f, c.scale(f64::from(e[i])));
            }
        }
        r
    }
    /// The polynomial with the variables `offset..offset + n` replaced by `x = S y`
    /// (`s` is `n x n`, row-major): `p(.., S y, ..)`.
    pub fn substitute(&self, s: &[Vec<f64>], offset: usize) -> IPoly {
        let nv = self.nvars;
        let lin: Vec<IPoly> = s
            .iter()
            .map(|row| {
                let mut l = IPoly::zero(nv);
                for (j, &c) in row.iter().enumerate() {
                    let mut e = vec![0; nv];
                    e[offset + j] = 1;
                    l.add_term(e, Ival::point(c));
                }
                l
            })
            .collect();
        let mut r = IPoly::zero(nv);
        for (e, c) in &self.terms {
            let mut rest = e.clone();
            let mut t = IPoly::zero(nv);
            for v in rest.iter_mut().skip(offset).take(s.len()) {
                *v = 0;
            }
            t.add_term(rest, *c);
            for (i, l) in lin.iter().enumerate() {
                for _ in 0..e[offset + i] {
                    t = t.mul(l);
                }
            }
            r = r.add_scaled(&t, 1.0);
        }
        r
    }
}
