//! The rigorous bound of the induced 2-norm over an interval matrix, and the objective
//! `||A(z)||_2` of the two factors of `L` (its value by [`sigma_max`], its bound over a box by
//! [`norm_upper`]).
//!
//! # The norm of an interval matrix
//!
//! For `[A]` with midpoint `Ac` (an `f64` matrix) and entrywise radius `Rad` (rounded up, so
//! `|A - Ac| <= Rad` entrywise for every `A` in `[A]`), two rigorous bounds are computed and
//! the smaller is used:
//!
//! 1. `||A||_2 <= ||Ac||_2 + ||Rad||_2` (the 2-norm of a nonnegative matrix dominates that of
//!    every matrix it bounds entrywise), with `||Rad||_2 <= min(||Rad||_F,
//!    sqrt(||Rad||_1 ||Rad||_inf))`;
//! 2. `||A||_2^2 = lambda_max(A^T A)` bounded over the interval Gram matrix `[A]^T [A]`.
//!
//! `lambda_max` of a symmetric `k x k` matrix `G` (exact, or any matrix of an interval Gram
//! matrix `[G]`) is bounded by an approximate diagonalisation and Ostrowski's theorem: with `V`
//! the eigenvectors of `mid([G])` computed by Jacobi (any `f64` matrix would do, the bound is
//! only *tight* when `V` is nearly orthogonal and diagonalising), `C = V^T [G] V` and
//! `P = V^T V` are enclosed in interval arithmetic; Gershgorin's theorem gives
//! `lambda_max(V^T G V) <= max_i (C_ii + sum_{j != i} |C_ij|)` and
//! `lambda_min(P) >= min_i (P_ii - sum_{j != i} |P_ij|) =: theta > 0`, and Ostrowski's theorem
//! (`lambda_i(S G S^T) = theta_i lambda_i(G)` with `theta_i in [lambda_min(S S^T),
//! lambda_max(S S^T)]`, here `S = V^T`, `G` positive semidefinite) gives
//! `lambda_max(G) <= lambda_max(V^T G V) / theta`. Every operation is
//! [`Interval`] arithmetic with outward rounding, so the result is a true upper bound. For a
//! point matrix the off-diagonal entries of `C` are of the order of the rounding errors, so the
//! bound exceeds `sigma_max(Ac)` by a few ulps; for a box of width `h` it exceeds the true
//! maximum by `O(h)`: the bound converges as boxes shrink. Vectors (`k = 1`) use the interval
//! Euclidean norm directly, which is exact up to rounding.
#![allow(clippy::needless_range_loop)] // index loops mirror the matrix formulas

use selftrig_expr::{Interval, Program};

use super::bnb::Objective;
use crate::linalg::{gram, jacobi, sigma_max};

/// `||A(z)||_2` for a `rows x cols` matrix of expressions (row-major).
pub(super) struct MatrixNorm<'a> {
    pub(super) rows: usize,
    pub(super) cols: usize,
    pub(super) entries: &'a [Program],
    pub(super) labels: &'a [String],
}

impl Objective for MatrixNorm<'_> {
    fn value(&self, z: &[f64]) -> Result<f64, usize> {
        let mut a = Vec::with_capacity(self.entries.len());
        for (e, p) in self.entries.iter().enumerate() {
            let v = p.eval(z);
            if !v.is_finite() {
                return Err(e);
            }
            a.push(v);
        }
        Ok(sigma_max(&a, self.rows, self.cols))
    }
    fn upper(&self, b: &[Interval]) -> Result<f64, usize> {
        let mut a = Vec::with_capacity(self.entries.len());
        for (e, p) in self.entries.iter().enumerate() {
            let v = p.eval_interval(b);
            if v.is_empty() {
                return Err(e);
            }
            a.push(v);
        }
        Ok(norm_upper(&a, self.rows, self.cols))
    }
    fn uses(&self, i: usize) -> bool {
        self.entries.iter().any(|p| p.uses(i))
    }
    fn label(&self, e: usize) -> String {
        self.labels[e].clone()
    }
}

/// `[A] [A]^T` (`by_rows`) or `[A]^T [A]`, in interval arithmetic (squares on the diagonal).
fn gram_interval(a: &[Interval], rows: usize, cols: usize, by_rows: bool) -> Vec<Interval> {
    let (k, l) = if by_rows { (rows, cols) } else { (cols, rows) };
    let at = |i: usize, t: usize| if by_rows { a[i * cols + t] } else { a[t * cols + i] };
    let mut g = vec![Interval::point(0.0); k * k];
    for i in 0..k {
        for j in i..k {
            let mut s = Interval::point(0.0);
            for t in 0..l {
                s = s + if i == j { at(i, t).sqr() } else { at(i, t) * at(j, t) };
            }
            g[i * k + j] = s;
            g[j * k + i] = s;
        }
    }
    g
}

/// A rigorous upper bound of `lambda_max(G)` for every symmetric positive semidefinite `G` in
/// the interval matrix `[g]` (`k x k`), from the approximate eigenvectors `v` (Gershgorin on
/// `V^T [g] V` and Ostrowski's theorem with `lambda_min(V^T V) >= theta`); `None` if `theta`
/// cannot be certified positive.
fn lambda_max_upper(g: &[Interval], v: &[f64], theta: f64, k: usize) -> Option<f64> {
    if theta.is_nan() || theta <= 0.0 {
        return None;
    }
    // T = [g] V, C = V^T T.
    let mut t = vec![Interval::point(0.0); k * k];
    for i in 0..k {
        for j in 0..k {
            let mut s = Interval::point(0.0);
            for l in 0..k {
                s = s + g[i * k + l] * v[l * k + j];
            }
            t[i * k + j] = s;
        }
    }
    let mut lam = f64::NEG_INFINITY;
    for i in 0..k {
        let mut row = Interval::point(0.0);
        for j in 0..k {
            let mut c = Interval::point(0.0);
            for l in 0..k {
                c = c + t[l * k + j] * v[l * k + i];
            }
            row = row + if i == j { c } else { Interval::point(c.mag()) };
        }
        lam = lam.max(row.hi);
    }
    if !lam.is_finite() {
        return None;
    }
    Some((Interval::point(lam.max(0.0)) / Interval::point(theta)).hi)
}

/// A rigorous lower bound of `lambda_min(V^T V)` by Gershgorin (may be `<= 0`).
fn theta_lower(v: &[f64], k: usize) -> f64 {
    let mut theta = f64::INFINITY;
    for i in 0..k {
        let mut diag = Interval::point(0.0);
        let mut off = Interval::point(0.0);
        for j in 0..k {
            let mut p = Interval::point(0.0);
            for l in 0..k {
                p = p + Interval::point(v[l * k + i]) * v[l * k + j];
            }
            if i == j {
                diag = p;
            } else {
                off = off + Interval::point(p.mag());
            }
        }
        theta = theta.min((diag - Interval::point(off.hi)).lo);
    }
    theta
}

/// A rigorous upper bound of `max over A in [a] of ||A||_2` for the `rows x cols` interval
/// matrix `[a]` (row-major); see the module documentation. `inf` if an entry is unbounded.
pub(super) fn norm_upper(a: &[Interval], rows: usize, cols: usize) -> f64 {
    if rows == 0 || cols == 0 {
        return 0.0;
    }
    if a.iter().any(|iv| !(iv.lo.is_finite() && iv.hi.is_finite())) {
        return f64::INFINITY;
    }
    // Frobenius norm: exact up to rounding for vectors, a fallback otherwise.
    let frob = a.iter().fold(Interval::point(0.0), |s, iv| s + iv.sqr()).sqrt().hi;
    let (k, by_rows) = if rows <= cols { (rows, true) } else { (cols, false) };
    if k == 1 {
        return frob;
    }
    let mut best = frob;
    // Midpoint and radius.
    let ac: Vec<f64> = a.iter().map(|iv| iv.mid()).collect();
    let rad: Vec<f64> = a
        .iter()
        .zip(&ac)
        .map(|(iv, &c)| {
            let up = (Interval::point(iv.hi) - Interval::point(c)).hi;
            let down = (Interval::point(c) - Interval::point(iv.lo)).hi;
            up.max(down).max(0.0)
        })
        .collect();
    // Approximate eigenvectors of the Gram matrix of the midpoint.
    let mut gm = gram(&ac, rows, cols, by_rows);
    if gm.iter().any(|v| !v.is_finite()) {
        return best;
    }
    let v = jacobi(&mut gm, k);
    let theta = theta_lower(&v, k);
    // Bound 1: ||Ac|| + ||Rad||.
    let ac_iv: Vec<Interval> = ac.iter().map(|&c| Interval::point(c)).collect();
    let gc = gram_interval(&ac_iv, rows, cols, by_rows);
    if let Some(l) = lambda_max_upper(&gc, &v, theta, k) {
        let s_ac = Interval::point(l).sqrt().hi;
        let r_iv: Vec<Interval> = rad.iter().map(|&r| Interval::point(r)).collect();
        let r_frob = r_iv.iter().fold(Interval::point(0.0), |s, r| s + r.sqr()).sqrt().hi;
        let mut r1 = 0.0f64; // max column sum
        for j in 0..cols {
            r1 = r1.max((0..rows).fold(Interval::point(0.0), |s, i| s + r_iv[i * cols + j]).hi);
        }
        let mut rinf = 0.0f64; // max row sum
        for i in 0..rows {
            rinf = rinf.max((0..cols).fold(Interval::point(0.0), |s, j| s + r_iv[i * cols + j]).hi);
        }
        let r_mix = (Interval::point(r1) * Interval::point(rinf)).sqrt().hi;
        let bound = (Interval::point(s_ac) + Interval::point(r_frob.min(r_mix))).hi;
        best = best.min(bound);
    }
    // Bound 2: lambda_max over the interval Gram matrix.
    let g = gram_interval(a, rows, cols, by_rows);
    if let Some(l) = lambda_max_upper(&g, &v, theta, k) {
        best = best.min(Interval::point(l).sqrt().hi);
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::seeded::SplitMix64;

    #[test]
    fn norm_upper_is_tight_on_points() {
        let mut rng = SplitMix64(11);
        for _ in 0..500 {
            let (rows, cols) = (2 + (rng.next_u64() % 3) as usize, 2 + (rng.next_u64() % 3) as usize);
            let a: Vec<f64> = (0..rows * cols).map(|_| 10.0 * rng.uniform() - 5.0).collect();
            let iv: Vec<Interval> = a.iter().map(|&v| Interval::point(v)).collect();
            let s = sigma_max(&a, rows, cols);
            let u = norm_upper(&iv, rows, cols);
            assert!(u >= s && u <= s * (1.0 + 1e-13), "{u} vs {s}");
        }
    }

    #[test]
    fn norm_upper_bounds_and_converges_on_boxes() {
        let mut rng = SplitMix64(5);
        for _ in 0..200 {
            let (rows, cols) = (3, 2);
            let c: Vec<f64> = (0..6).map(|_| 4.0 * rng.uniform() - 2.0).collect();
            let s0 = sigma_max(&c, rows, cols);
            for h in [1.0, 0.1, 1e-3, 1e-6] {
                let iv: Vec<Interval> = c.iter().map(|&v| Interval::new(v - h, v + h)).collect();
                let u = norm_upper(&iv, rows, cols);
                for _ in 0..50 {
                    let a: Vec<f64> = c.iter().map(|&v| v + h * (2.0 * rng.uniform() - 1.0)).collect();
                    assert!(sigma_max(&a, rows, cols) <= u);
                }
                // ||A|| <= ||Ac|| + ||Rad||_F = s0 + h sqrt(6).
                assert!(u <= s0 + h * 6f64.sqrt() * (1.0 + 1e-12) + 1e-14, "h = {h}: {u} vs {s0}");
            }
        }
    }

    #[test]
    fn norm_upper_of_unbounded_is_infinite() {
        let iv = vec![Interval::ENTIRE, Interval::point(1.0), Interval::point(0.0), Interval::point(2.0)];
        assert_eq!(norm_upper(&iv, 2, 2), f64::INFINITY);
    }
}
