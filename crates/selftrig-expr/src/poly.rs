//! Sparse multivariate polynomials with `f64` coefficients, and the one rule for which
//! expressions are polynomials.
//!
//! [`Poly`] is the polynomial type of the workspace: the isochronous sampler expands the
//! closed loop and its Lie derivatives with it, `design` reads the homogeneity degree from it,
//! and the sum-of-squares crate builds its certificates on it.
//!
//! # What is a polynomial
//!
//! [`Poly::from_ast`] converts an expression, with the identifiers resolved by the caller
//! (to a variable, a number, or any polynomial):
//!
//! - numbers, identifiers, `+`, `-` (binary and unary) and `*`;
//! - **constant sub-expressions fold to numbers**: a function of constants (`cos(0.1)`,
//!   `sqrt(2)`, `min(1, k)` with `k` resolved to a number), a power of a constant (`2^3`,
//!   `2^0.5`), `pi` when the caller does not resolve it;
//! - an integer power `0..=64` of a polynomial expands (`(x + y)^2`);
//! - division by a constant that is finite and not zero (`x/4`, `x/sqrt(2)`).
//!
//! Anything else is a [`PolyError`] that names the offending sub-expression and says why: a
//! function of a non-constant argument, a division by a non-constant or by zero, an exponent
//! that is not a constant integer in `0..=64`, an identifier the caller does not know.
//!
//! # Rounding
//!
//! The arithmetic is plain `f64` in a fixed order (terms in lexicographic order of their
//! exponent vectors), so results are reproducible bit for bit. A coefficient whose sum cancels
//! to within [`CANCEL`] of the larger operand is rounding noise and is dropped, so that `x - x`
//! is the zero polynomial and a cancelling expansion does not keep `1e-17 x^3` terms.
//!
//! ```
//! use selftrig_expr::{parse, Poly};
//!
//! let vars = ["x1", "x2"];
//! let lookup = |s: &str| vars.iter().position(|v| *v == s).map(|i| Poly::var(2, i));
//! let p = Poly::from_ast(&parse("cos(0.1)*x1 + (x2 - 1)^2/2").unwrap(), 2, &lookup).unwrap();
//! assert_eq!(p.coeff(&[1, 0]), 0.1f64.cos());
//! assert_eq!(p.degree(), 2);
//! let err = Poly::from_ast(&parse("x1*sin(x2)").unwrap(), 2, &lookup).unwrap_err();
//! assert_eq!(err.to_string(), "`sin(x2)` applies `sin` to `x2`, which is not a constant");
//! ```

use std::collections::btree_map::Entry;
use std::collections::BTreeMap;

use crate::ast::{Ast, BinOp};

/// A coefficient sum `s = a + b` with `|s| <= CANCEL max(|a|, |b|)` is dropped as rounding
/// noise.
pub const CANCEL: f64 = 1e-12;

/// Largest integer exponent expanded by [`Poly::from_ast`].
pub const MAX_EXPONENT: u32 = 64;

/// Largest total degree [`Poly::from_ast`] expands to (`((x^64)^64)^64` is refused).
pub const MAX_DEGREE: u32 = 1024;

/// Most term products one multiplication of [`Poly::from_ast`] may take (the product of the
/// factors' term counts), so that no expansion such as `(x1 + x2 + x3 + x4)^64^2` runs for
/// minutes or exhausts memory.
pub const MAX_PRODUCTS: usize = 1_000_000;

/// An exponent vector: one exponent per variable.
pub type Exponents = Vec<u32>;

/// A polynomial in `nvars` variables: a map, sorted lexicographically, from exponent vectors
/// to nonzero coefficients.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Poly {
    nvars: usize,
    terms: BTreeMap<Exponents, f64>,
}

/// Why an expression is not a polynomial; `expr` is always the offending sub-expression.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PolyError {
    /// A function of a non-constant argument (`sin(x)`).
    #[error("`{expr}` applies `{func}` to `{arg}`, which is not a constant")]
    Function {
        /// The call.
        expr: String,
        /// The function's name.
        func: &'static str,
        /// The non-constant argument.
        arg: String,
    },
    /// A division by a non-constant (`x/y`).
    #[error("`{expr}` divides by `{divisor}`, which is not a constant")]
    VariableDivisor {
        /// The quotient.
        expr: String,
        /// The divisor.
        divisor: String,
    },
    /// A division by zero or by a non-finite constant.
    #[error("`{expr}` divides by {value}")]
    BadDivisor {
        /// The quotient.
        expr: String,
        /// The divisor's value.
        value: f64,
    },
    /// A constant exponent that is not an integer in `0..=64` (`x^0.5`, `x^-1`).
    #[error("`{expr}` has the exponent {exponent}, not an integer in 0..=64")]
    Exponent {
        /// The power.
        expr: String,
        /// The exponent's value.
        exponent: f64,
    },
    /// A non-constant exponent (`x^y`).
    #[error("`{expr}` has the exponent `{exponent}`, which is not a constant")]
    VariableExponent {
        /// The power.
        expr: String,
        /// The exponent.
        exponent: String,
    },
    /// An identifier the caller does not resolve (other than `pi`).
    #[error("unknown variable `{name}`")]
    UnknownVariable {
        /// The identifier.
        name: String,
    },
    /// An expansion past [`MAX_DEGREE`] or [`MAX_PRODUCTS`].
    #[error("`{expr}` expands to a polynomial too large to handle ({what})")]
    TooLarge {
        /// The product or power.
        expr: String,
        /// Which limit, in words.
        what: String,
    },
}

impl Poly {
    /// The zero polynomial in `nvars` variables.
    pub fn zero(nvars: usize) -> Poly {
        Poly { nvars, terms: BTreeMap::new() }
    }

    /// The constant `c`.
    pub fn constant(nvars: usize, c: f64) -> Poly {
        let mut p = Poly::zero(nvars);
        p.add_term(vec![0; nvars], c);
        p
    }

    /// The variable `x_i`.
    ///
    /// # Panics
    ///
    /// If `i >= nvars`.
    pub fn var(nvars: usize, i: usize) -> Poly {
        let mut e = vec![0; nvars];
        e[i] = 1;
        Poly::monomial(e, 1.0)
    }

    /// The term `c x^e` (the number of variables is `e.len()`).
    pub fn monomial(e: Exponents, c: f64) -> Poly {
        let mut p = Poly::zero(e.len());
        p.add_term(e, c);
        p
    }

    /// Number of variables.
    pub fn nvars(&self) -> usize {
        self.nvars
    }

    /// Adds `c x^e` in place; a sum that cancels (see [`CANCEL`]) removes the term.
    ///
    /// # Panics
    ///
    /// If `e.len()` is not the number of variables.
    pub fn add_term(&mut self, e: Exponents, c: f64) {
        assert_eq!(e.len(), self.nvars, "exponent vector of {} entries for {} variables", e.len(), self.nvars);
        if c == 0.0 {
            return;
        }
        match self.terms.entry(e) {
            Entry::Vacant(v) => {
                v.insert(c);
            }
            Entry::Occupied(mut o) => {
                let old = *o.get();
                let s = old + c;
                if s.abs() <= CANCEL * old.abs().max(c.abs()) {
                    o.remove();
                } else {
                    *o.get_mut() = s;
                }
            }
        }
    }

    /// The terms `(exponents, coefficient)`, in lexicographic order of the exponents.
    pub fn terms(&self) -> impl DoubleEndedIterator<Item = (&Exponents, f64)> + '_ {
        self.terms.iter().map(|(e, c)| (e, *c))
    }

    /// Number of nonzero terms.
    pub fn len(&self) -> usize {
        self.terms.len()
    }

    /// Whether there is no term (same as [`Poly::is_zero`]).
    pub fn is_empty(&self) -> bool {
        self.terms.is_empty()
    }

    /// Whether this is the zero polynomial.
    pub fn is_zero(&self) -> bool {
        self.terms.is_empty()
    }

    /// The coefficient of `x^e` (0 if absent).
    pub fn coeff(&self, e: &[u32]) -> f64 {
        self.terms.get(e).copied().unwrap_or(0.0)
    }

    /// `Some(c)` if the polynomial is the constant `c` (0 for the zero polynomial).
    pub fn as_constant(&self) -> Option<f64> {
        match self.terms.len() {
            0 => Some(0.0),
            1 => self.terms.iter().next().filter(|(e, _)| e.iter().all(|&k| k == 0)).map(|(_, c)| *c),
            _ => None,
        }
    }

    /// Total degree (0 for the zero polynomial).
    pub fn degree(&self) -> u32 {
        self.degree_range().map_or(0, |(_, hi)| hi)
    }

    /// `(lowest, highest)` total degree of the terms, `None` for the zero polynomial.
    pub fn degree_range(&self) -> Option<(u32, u32)> {
        self.terms.keys().map(|e| e.iter().sum::<u32>()).fold(None, |acc, d| match acc {
            None => Some((d, d)),
            Some((a, b)) => Some((a.min(d), b.max(d))),
        })
    }

    /// Largest total degree in the variables `idx` (0 for the zero polynomial).
    pub fn degree_in(&self, idx: &[usize]) -> u32 {
        self.terms.keys().map(|e| idx.iter().map(|&i| e[i]).sum()).max().unwrap_or(0)
    }

    /// Smallest total degree in the variables `idx` over the terms (0 for the zero polynomial).
    pub fn min_degree_in(&self, idx: &[usize]) -> u32 {
        self.terms.keys().map(|e| idx.iter().map(|&i| e[i]).sum()).min().unwrap_or(0)
    }

    /// `self + other`.
    pub fn add(&self, other: &Poly) -> Poly {
        let mut r = self.clone();
        for (e, c) in &other.terms {
            r.add_term(e.clone(), *c);
        }
        r
    }

    /// `self - other` (as `self + (-1) other`).
    pub fn sub(&self, other: &Poly) -> Poly {
        self.add(&other.scale(-1.0))
    }

    /// `k self`.
    pub fn scale(&self, k: f64) -> Poly {
        self.map_coefficients(|c| c * k)
    }

    /// `self / k`, coefficient by coefficient (`c / k`, not `c * (1/k)`).
    pub fn div_scalar(&self, k: f64) -> Poly {
        self.map_coefficients(|c| c / k)
    }

    fn map_coefficients(&self, f: impl Fn(f64) -> f64) -> Poly {
        let mut r = Poly::zero(self.nvars);
        for (e, c) in &self.terms {
            r.add_term(e.clone(), f(*c));
        }
        r
    }

    /// `self * other` (terms of `self` in the outer loop).
    pub fn mul(&self, other: &Poly) -> Poly {
        assert_eq!(self.nvars, other.nvars, "product of polynomials in {} and {} variables", self.nvars, other.nvars);
        let mut r = Poly::zero(self.nvars);
        for (ea, ca) in &self.terms {
            for (eb, cb) in &other.terms {
                let e: Exponents = ea.iter().zip(eb).map(|(a, b)| a + b).collect();
                r.add_term(e, ca * cb);
            }
        }
        r
    }

    /// `self^k` by repeated squaring (`self^0 = 1`).
    pub fn pow(&self, mut k: u32) -> Poly {
        let mut r = Poly::constant(self.nvars, 1.0);
        let mut b = self.clone();
        while k > 0 {
            if k & 1 == 1 {
                r = r.mul(&b);
            }
            k >>= 1;
            if k > 0 {
                b = b.mul(&b);
            }
        }
        r
    }

    /// `d self / d x_i`.
    pub fn derivative(&self, i: usize) -> Poly {
        let mut r = Poly::zero(self.nvars);
        for (e, c) in &self.terms {
            if e[i] > 0 {
                let mut d = e.clone();
                d[i] -= 1;
                r.add_term(d, c * f64::from(e[i]));
            }
        }
        r
    }

    /// The value at `x` (at least `nvars` entries), term by term with `powi`.
    pub fn eval(&self, x: &[f64]) -> f64 {
        self.terms.iter().map(|(e, c)| c * e.iter().zip(x).map(|(&k, &v)| v.powi(k as i32)).product::<f64>()).sum()
    }

    /// Substitutes `x_i -> subs[i]`; all `subs` share one number of variables, which becomes
    /// the result's.
    pub fn compose(&self, subs: &[Poly]) -> Poly {
        assert_eq!(subs.len(), self.nvars, "one substitute per variable");
        let m = subs.first().map_or(0, Poly::nvars);
        let mut r = Poly::zero(m);
        for (e, c) in &self.terms {
            let mut t = Poly::constant(m, *c);
            for (&k, s) in e.iter().zip(subs) {
                if k > 0 {
                    t = t.mul(&s.pow(k));
                }
            }
            r = r.add(&t);
        }
        r
    }

    /// Multiplies every term by the power of variable `w` that raises its total degree to
    /// `deg`, making the polynomial homogeneous of degree `deg`.
    ///
    /// # Panics
    ///
    /// If a term has a degree above `deg`.
    pub fn homogenize(&self, w: usize, deg: u32) -> Poly {
        let mut r = Poly::zero(self.nvars);
        for (e, c) in &self.terms {
            let d: u32 = e.iter().sum();
            let mut h = e.clone();
            h[w] += deg - d;
            r.add_term(h, *c);
        }
        r
    }

    /// The polynomial in `nvars` variables where variable `i` becomes variable `map[i]`
    /// (several variables may map to one).
    pub fn map_vars(&self, nvars: usize, map: &[usize]) -> Poly {
        let mut r = Poly::zero(nvars);
        for (e, c) in &self.terms {
            let mut m = vec![0; nvars];
            for (i, &k) in e.iter().enumerate() {
                m[map[i]] += k;
            }
            r.add_term(m, *c);
        }
        r
    }

    /// Drops the terms with `|c| <= tol`.
    pub fn prune(&self, tol: f64) -> Poly {
        let mut p = self.clone();
        p.terms.retain(|_, c| c.abs() > tol);
        p
    }

    /// Largest absolute coefficient (0 for the zero polynomial).
    pub fn max_abs_coeff(&self) -> f64 {
        self.terms.values().fold(0.0, |m, c| m.max(c.abs()))
    }

    /// The term `c x^e` as an expression over the variable `names` (`2*x1*x2^3`).
    pub fn monomial_ast(e: &[u32], c: f64, names: &[String]) -> Ast {
        let mut m = if c == 1.0 && e.iter().any(|&k| k > 0) { None } else { Some(Ast::Num(c)) };
        for (i, &k) in e.iter().enumerate().filter(|(_, &k)| k > 0) {
            let v = Ast::var(names[i].clone());
            let f = if k == 1 { v } else { Ast::binary(BinOp::Pow, v, Ast::Num(f64::from(k))) };
            m = Some(match m {
                None => f,
                Some(a) => Ast::binary(BinOp::Mul, a, f),
            });
        }
        m.expect("a monomial has a factor")
    }

    /// The polynomial as an expression over the variable `names`: a balanced sum of its
    /// monomials (so that the recursive tree algorithms stay shallow).
    pub fn to_ast(&self, names: &[String]) -> Ast {
        fn balanced(v: &[Ast]) -> Ast {
            match v.len() {
                0 => Ast::Num(0.0),
                1 => v[0].clone(),
                k => Ast::binary(BinOp::Add, balanced(&v[..k / 2]), balanced(&v[k / 2..])),
            }
        }
        let monos: Vec<Ast> = self.terms.iter().map(|(e, c)| Poly::monomial_ast(e, *c, names)).collect();
        balanced(&monos)
    }

    /// The polynomial as text over the variable `names`, highest total degree first (ties in
    /// increasing lexicographic order of the exponents): `10*x2^2 + 8*x1*x2 - 0.5*w`; `0` for
    /// the zero polynomial.
    pub fn to_text(&self, names: &[String]) -> String {
        let mut terms: Vec<(&Exponents, &f64)> = self.terms.iter().collect();
        terms.sort_by_key(|(e, _)| std::cmp::Reverse(e.iter().sum::<u32>()));
        let mut out = String::new();
        for (e, c) in terms {
            let m = Poly::monomial_ast(e, *c, names).to_string();
            match (out.is_empty(), m.strip_prefix('-')) {
                (true, _) => out = m,
                (false, Some(rest)) => {
                    out.push_str(" - ");
                    out.push_str(rest);
                }
                (false, None) => {
                    out.push_str(" + ");
                    out.push_str(&m);
                }
            }
        }
        if out.is_empty() {
            out.push('0');
        }
        out
    }

    /// Converts an expression to a polynomial in `nvars` variables by the rule of the module
    /// documentation; `lookup` resolves identifiers (`None`: unknown, except `pi`, which is
    /// then the constant).
    pub fn from_ast(ast: &Ast, nvars: usize, lookup: &dyn Fn(&str) -> Option<Poly>) -> Result<Poly, PolyError> {
        match ast {
            Ast::Num(v) => Ok(Poly::constant(nvars, *v)),
            Ast::Var { name, .. } => match lookup(name) {
                Some(p) => Ok(p),
                None if name == "pi" => Ok(Poly::constant(nvars, std::f64::consts::PI)),
                None => Err(PolyError::UnknownVariable { name: name.clone() }),
            },
            Ast::Neg(x) => Ok(Poly::from_ast(x, nvars, lookup)?.scale(-1.0)),
            Ast::Binary { op, lhs, rhs } => {
                let l = Poly::from_ast(lhs, nvars, lookup)?;
                let r = Poly::from_ast(rhs, nvars, lookup)?;
                match op {
                    BinOp::Add => Ok(l.add(&r)),
                    BinOp::Sub => Ok(l.sub(&r)),
                    BinOp::Mul => checked_mul(ast, &l, &r),
                    BinOp::Div => quotient(ast, rhs, &l, &r),
                    BinOp::Pow => power(ast, rhs, &l, &r),
                }
            }
            Ast::Call { func, args, .. } => {
                let mut vals = Vec::with_capacity(args.len());
                for a in args {
                    match Poly::from_ast(a, nvars, lookup)?.as_constant() {
                        Some(v) => vals.push(v),
                        None => return Err(PolyError::Function { expr: quote(ast), func: func.name(), arg: quote(a) }),
                    }
                }
                Ok(Poly::constant(nvars, func.eval(&vals)))
            }
        }
    }
}

/// `l / r` for the expression `ast = lhs / rhs`: division by a finite nonzero constant only.
fn quotient(ast: &Ast, rhs: &Ast, l: &Poly, r: &Poly) -> Result<Poly, PolyError> {
    match r.as_constant() {
        Some(c) if c != 0.0 && c.is_finite() => Ok(l.div_scalar(c)),
        Some(value) => Err(PolyError::BadDivisor { expr: quote(ast), value }),
        None => Err(PolyError::VariableDivisor { expr: quote(ast), divisor: quote(rhs) }),
    }
}

/// `l ^ r` for the expression `ast = lhs ^ rhs`: a constant to a constant power folds (`powf`),
/// a polynomial to an integer power in `0..=64` expands.
fn power(ast: &Ast, rhs: &Ast, l: &Poly, r: &Poly) -> Result<Poly, PolyError> {
    match (l.as_constant(), r.as_constant()) {
        (Some(b), Some(k)) => Ok(Poly::constant(l.nvars, b.powf(k))),
        (None, Some(k)) if k >= 0.0 && k.fract() == 0.0 && k <= f64::from(MAX_EXPONENT) => checked_pow(ast, l, k as u32),
        (None, Some(exponent)) => Err(PolyError::Exponent { expr: quote(ast), exponent }),
        (_, None) => Err(PolyError::VariableExponent { expr: quote(ast), exponent: quote(rhs) }),
    }
}

/// A sub-expression as quoted in a [`PolyError`]: at most [`crate::EXCERPT`] characters.
fn quote(ast: &Ast) -> String {
    crate::excerpt(&ast.to_string())
}

/// `l * r` for the expression `ast`, refused past [`MAX_DEGREE`] or [`MAX_PRODUCTS`] before
/// any work is done.
fn checked_mul(ast: &Ast, l: &Poly, r: &Poly) -> Result<Poly, PolyError> {
    let degree = u64::from(l.degree()) + u64::from(r.degree());
    let products = l.len().saturating_mul(r.len());
    let what = if degree > u64::from(MAX_DEGREE) {
        format!("degree {degree}, more than {MAX_DEGREE}")
    } else if products > MAX_PRODUCTS {
        format!("{} x {} term products, more than {MAX_PRODUCTS}", l.len(), r.len())
    } else {
        return Ok(l.mul(r));
    };
    Err(PolyError::TooLarge { expr: quote(ast), what })
}

/// `l^k` by the repeated squaring of [`Poly::pow`] (the same products in the same order, so
/// the same coefficients), each product through [`checked_mul`].
fn checked_pow(ast: &Ast, l: &Poly, mut k: u32) -> Result<Poly, PolyError> {
    let mut r = Poly::constant(l.nvars, 1.0);
    let mut b = l.clone();
    while k > 0 {
        if k & 1 == 1 {
            r = checked_mul(ast, &r, &b)?;
        }
        k >>= 1;
        if k > 0 {
            b = checked_mul(ast, &b, &b)?;
        }
    }
    Ok(r)
}
