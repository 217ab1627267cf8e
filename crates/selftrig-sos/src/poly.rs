//! The polynomials of the SOS tools: [`selftrig_expr::Poly`], the workspace's one polynomial
//! type (with its one rule for which expressions are polynomials), plus what the SOS programs
//! need besides: monomial bases, `|x|^2`, and the rounded text of certificates.

use std::fmt::Write as _;

pub use selftrig_expr::{Exponents, Poly, PolyError};

/// `sum_{i in idx} x_i^2` in `nvars` variables.
pub fn sum_squares(nvars: usize, idx: &[usize]) -> Poly {
    let mut p = Poly::zero(nvars);
    for &i in idx {
        let mut e = vec![0; nvars];
        e[i] = 2;
        p.add_term(e, 1.0);
    }
    p
}

/// Text form over the variable `names`, coefficients with `digits` significant digits
/// (terms in decreasing exponent order; `0` for the zero polynomial).
pub fn text(p: &Poly, names: &[String], digits: usize) -> String {
    let mut s = String::new();
    for (e, c) in p.terms().rev() {
        let mono: Vec<String> = e.iter().zip(names).filter(|(k, _)| **k > 0).map(|(k, n)| if *k == 1 { n.clone() } else { format!("{n}^{k}") }).collect();
        let mag = format!("{:.*e}", digits.saturating_sub(1), c.abs());
        let mag = tidy_number(&mag);
        let sign = if c < 0.0 { "-" } else { "+" };
        if s.is_empty() {
            if c < 0.0 {
                s.push('-');
            }
        } else {
            let _ = write!(s, " {sign} ");
        }
        if mono.is_empty() {
            s.push_str(&mag);
        } else if mag == "1" {
            s.push_str(&mono.join("*"));
        } else {
            let _ = write!(s, "{mag}*{}", mono.join("*"));
        }
    }
    if s.is_empty() {
        s.push('0');
    }
    s
}

fn tidy_number(s: &str) -> String {
    // "1.2300e0" -> "1.23", "5.000e-3" -> "5e-3"
    let (mant, exp) = s.split_once('e').unwrap_or((s, "0"));
    let mant = if mant.contains('.') { mant.trim_end_matches('0').trim_end_matches('.') } else { mant };
    match exp.parse::<i32>().unwrap_or(0) {
        0 => mant.to_string(),
        e if (-3..=4).contains(&e) => {
            let v: f64 = format!("{mant}e{e}").parse().unwrap_or(0.0);
            let t = format!("{v}");
            t
        }
        e => format!("{mant}e{e}"),
    }
}

/// All exponent vectors in `k` variables with total degree in `[dmin, dmax]`, by increasing
/// degree and, within a degree, in decreasing lexicographic order (`x1^2, x1 x2, ...`).
pub fn monomials(k: usize, dmin: u32, dmax: u32) -> Vec<Exponents> {
    fn rec(k: usize, d: u32, prefix: &mut Vec<u32>, out: &mut Vec<Exponents>) {
        if prefix.len() + 1 == k {
            prefix.push(d);
            out.push(prefix.clone());
            prefix.pop();
            return;
        }
        for a in (0..=d).rev() {
            prefix.push(a);
            rec(k, d - a, prefix, out);
            prefix.pop();
        }
    }
    let mut out = Vec::new();
    if k == 0 {
        if dmin == 0 {
            out.push(Vec::new());
        }
        return out;
    }
    for d in dmin..=dmax {
        rec(k, d, &mut Vec::new(), &mut out);
    }
    out
}

/// [`monomials`] of the variables `idx` only, embedded in `nvars` variables.
pub fn monomials_in(nvars: usize, idx: &[usize], dmin: u32, dmax: u32) -> Vec<Exponents> {
    monomials(idx.len(), dmin, dmax)
        .into_iter()
        .map(|m| {
            let mut e = vec![0; nvars];
            for (&i, &a) in idx.iter().zip(&m) {
                e[i] = a;
            }
            e
        })
        .collect()
}
