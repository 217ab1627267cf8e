//! S-procedure certificates that a set of quadratic constraints has no nonzero solution, found
//! by a small concave maximisation and checked in interval arithmetic.
//!
//! Constraints are `x' G_j x <= 0` (the rule has not fired at a check) and `x' H_m x > 0` (it
//! fires). Multipliers `w >= 0` with `T = sum w_j G_j - sum w_m H_m` positive definite prove
//! that no `x != 0` satisfies all of them: such an `x` would give `x' T x <= 0`.

use selftrig_expr::Interval;
use serde::Serialize;

use super::imat::IMat;
use crate::linalg::jacobi;

/// One constraint on `x` (the sample that starts a sequence): with `y = M_{path[last]} ...
/// M_{path[0]} x` (the sample reached through the inter-sample times in `path`),
/// `y' N_check y > 0` when `fires`, else `<= 0`.
#[derive(Debug, Clone)]
pub struct Constraint {
    /// The checks between `x` and the sample `y` the rule is checked from.
    pub path: Vec<u64>,
    /// The check `i` (`t = t_y + i h`).
    pub check: u64,
    /// Whether the rule fires there.
    pub fires: bool,
    /// An enclosure of the matrix of the form (`n x n`, symmetric).
    pub g: IMat,
}

/// One multiplier of a certificate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Multiplier {
    /// The inter-sample times (in checks) leading from `x` to the sample checked.
    pub path: Vec<u64>,
    /// The check.
    pub check: u64,
    /// `true`: the constraint `y' N_check y > 0` (its multiplier enters with a minus sign).
    pub fires: bool,
    /// The multiplier (of the unnormalised matrix).
    pub weight: f64,
}

/// A certificate: `T = sum_{not fires} w G - sum_{fires} w H` has smallest eigenvalue at least
/// `margin > 0`, proved by Gershgorin discs of `V' T V` in interval arithmetic (`V` the
/// eigenvectors of the midpoint: a congruence, so `T` is positive definite with it).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Certificate {
    /// The multipliers (zero ones left out).
    pub multipliers: Vec<Multiplier>,
    /// The proved lower bound of `lambda_min(V' T V)` and a lower bound of `lambda_min(T)`
    /// up to the conditioning of `V` (orthogonal to rounding).
    pub margin: f64,
}

/// Iterations of the multiplier search.
const ITERATIONS: usize = 400;

/// A certificate that no `x != 0` satisfies `cons`, or `None`.
pub fn find(cons: &[Constraint]) -> Option<Certificate> {
    if cons.is_empty() {
        return None;
    }
    let n = cons[0].g.rows;
    let mats: Vec<Vec<f64>> = cons.iter().map(|c| c.g.mid()).collect();
    let norms: Vec<f64> = mats.iter().map(|m| m.iter().map(|v| v * v).sum::<f64>().sqrt()).collect();
    if norms.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let sign = |c: &Constraint| if c.fires { -1.0 } else { 1.0 };
    let combine = |w: &[f64]| {
        let mut t = vec![0.0; n * n];
        for ((c, m), (wj, nj)) in cons.iter().zip(&mats).zip(w.iter().zip(&norms)) {
            if *nj > 0.0 {
                for (ti, mi) in t.iter_mut().zip(m) {
                    *ti += sign(c) * wj * mi / nj;
                }
            }
        }
        t
    };
    let mut w = vec![1.0 / cons.len() as f64; cons.len()];
    let (mut best, mut best_w) = (f64::NEG_INFINITY, w.clone());
    for it in 0..ITERATIONS {
        let mut t = combine(&w);
        let v = jacobi(&mut t, n);
        let (lmin, col) = (0..n).map(|i| (t[i * n + i], i)).fold((f64::INFINITY, 0), |a, b| if b.0 < a.0 { b } else { a });
        if lmin > best {
            best = lmin;
            best_w.clone_from(&w);
        }
        // the supergradient of lambda_min: v' (sign_j G_j / |G_j|) v, v its eigenvector
        let step = 2.0 / ((it + 1) as f64).sqrt();
        for (j, (m, nj)) in mats.iter().zip(&norms).enumerate() {
            let g = if *nj > 0.0 { sign(&cons[j]) * quad(m, n, &v, col) / nj } else { 0.0 };
            w[j] *= (step * g).exp();
        }
        let total: f64 = w.iter().sum();
        w.iter_mut().for_each(|x| *x /= total);
    }
    if best <= 0.0 {
        return None;
    }
    let weights: Vec<f64> = best_w.iter().zip(&norms).map(|(w, nj)| if *nj > 0.0 && *w > 1e-12 { w / nj } else { 0.0 }).collect();
    let margin = check(cons, &weights)?;
    let multipliers = cons
        .iter()
        .zip(&weights)
        .filter(|(_, w)| **w > 0.0)
        .map(|(c, &weight)| Multiplier { path: c.path.clone(), check: c.check, fires: c.fires, weight })
        .collect();
    Some(Certificate { multipliers, margin })
}

/// `v_col' M v_col` for the eigenvector in column `col` of `v`.
fn quad(m: &[f64], n: usize, v: &[f64], col: usize) -> f64 {
    let mut s = 0.0;
    for i in 0..n {
        for j in 0..n {
            s += v[i * n + col] * m[i * n + j] * v[j * n + col];
        }
    }
    s
}

/// The rigorous check of the multipliers `weights` (of the unnormalised matrices): `Some`
/// lower bound of the smallest eigenvalue of `V' T V` when it is positive and at least `1e-9`
/// of the scale `sum w |G|` (so that an independent recomputation agrees), else `None`.
pub fn check(cons: &[Constraint], weights: &[f64]) -> Option<f64> {
    let n = cons.first()?.g.rows;
    let mut t = IMat::zeros(n, n);
    let mut scale = 0.0;
    for (c, &w) in cons.iter().zip(weights) {
        if w > 0.0 {
            let k = Interval::point(if c.fires { -w } else { w });
            t = t.add(&c.g.scale(k));
            scale += w * c.g.norm_inf_upper();
        }
    }
    let mut mid = t.mid();
    let v = IMat::from_point(n, n, &jacobi(&mut mid, n));
    let d = v.transpose().mul(&t).mul(&v);
    let mut bound = f64::INFINITY;
    for r in 0..n {
        let off = (0..n).filter(|&c| c != r).fold(Interval::point(0.0), |s, c| s + Interval::point(d.at(r, c).mag()));
        bound = bound.min((Interval::point(d.at(r, r).lo) - off).lo);
    }
    (bound.is_finite() && bound > 1e-9 * scale).then_some(bound)
}
