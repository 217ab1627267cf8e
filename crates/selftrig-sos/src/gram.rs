//! Sum-of-squares identities turned into proofs: rounding and projection of the Gram
//! matrices, a rigorous residual bound and a rigorous eigenvalue bound.
//!
//! An identity `p = s0 + sum_k g_k s_k` with `s_k = b_k^T Q_k b_k` proves `p >= 0` where every
//! `g_k >= 0` if each `Q_k` is positive semidefinite. The solver's floating-point `Q_k` satisfy
//! it only up to its residuals, and their smallest eigenvalues can be slightly negative. The
//! method (Peyrl & Parrilo 2008, "Computing sum of squares decompositions with rational
//! coefficients", Theor. Comput. Sci. 409; Löfberg 2009, "Pre- and post-processing
//! sum-of-squares programs in practice", IEEE TAC 54):
//!
//! 1. the multipliers' `Q_k` (`k >= 1`) are kept as the exact floats they are, shifted by a
//!    multiple of `I` if their rigorous eigenvalue bound is negative, and `p0 = p - sum g_k s_k`
//!    is computed in outward-rounded interval arithmetic ([`crate::exact`]);
//! 2. `Q0` is projected onto the affine set `{Q : b^T Q b = p0}` (on a monomial basis the
//!    orthogonal projection adds `r_a / N_a` to every entry `(i, j)` with `b_i b_j = x^a`, `N_a`
//!    of them: Peyrl & Parrilo, Section 4), in floating point;
//! 3. the residual `r = p0 - b^T Q0 b` is computed in interval arithmetic. Every monomial of
//!    `r` must be a product `b_i b_j` (else no matrix represents it and the proof fails); `R`
//!    with `R_ij = r_a / N_a` represents it, and `||R||_2 <= ||R||_F`, with
//!    `||R||_F^2 = sum_a r_a^2 / N_a`, is bounded above;
//! 4. `lambda_min(Q0)` is bounded below ([`eig_lower_bound`]); if it exceeds the bound of
//!    `||R||_F`, then `Q0 + R`, which represents `p0` exactly, is positive definite (Weyl), and
//!    `p >= 0` on the region is proved.
//!
//! Gram bases are monomials (or, after a change of variables `x = S y`, monomials in `y`).

use crate::exact::{div_down, dot_up, sqrt_up, IPoly, Ival};
use crate::linalg::{sym_eigen, Matrix};
use crate::poly::Exponents;
use std::collections::BTreeMap;

/// A rigorous lower bound of the smallest eigenvalue of the symmetric float matrix `q` (only
/// its upper triangle is read; `+inf` for an empty matrix, `-inf` when no bound is found).
///
/// With a floating-point eigenvector matrix `V` (Jacobi), `B = V^T Q V` and `E = V^T V - I`
/// are enclosed in interval arithmetic. Gershgorin's theorem bounds `lambda_min(B) >= beta =
/// min_i (B_ii - sum_{j != i} |B_ij|)`; Ostrowski's theorem (Horn & Johnson, Matrix Analysis,
/// Thm. 4.5.9) gives `lambda_k(B) = theta_k lambda_k(Q)` with `theta_k` in `[1 - e, 1 + e]`,
/// `e = ||E||_F < 1`: hence `lambda_min(Q) >= beta / (1 + e)` if `beta >= 0`, else
/// `>= beta / (1 - e)`.
pub fn eig_lower_bound(q: &Matrix) -> f64 {
    let n = q.len();
    if n == 0 {
        return f64::INFINITY;
    }
    if !q.iter().flatten().all(|v| v.is_finite()) {
        return f64::NEG_INFINITY;
    }
    let sym: Matrix = (0..n).map(|i| (0..n).map(|j| if i <= j { q[i][j] } else { q[j][i] }).collect()).collect();
    let (_, v) = sym_eigen(&sym);
    // QV = Q V, then B = V^T (Q V), E = V^T V - I, all enclosed.
    let dot = |a: &dyn Fn(usize) -> Ival, b: &dyn Fn(usize) -> Ival| (0..n).fold(Ival::ZERO, |s, k| s + a(k) * b(k));
    let qv: Vec<Vec<Ival>> = (0..n).map(|i| (0..n).map(|j| dot(&|k| Ival::point(sym[i][k]), &|k| Ival::point(v[k][j]))).collect()).collect();
    let mut beta = f64::INFINITY;
    let mut e2 = 0.0f64;
    for i in 0..n {
        let mut radius = 0.0f64;
        let mut diag = f64::NEG_INFINITY;
        for j in 0..n {
            let bij = dot(&|k| Ival::point(v[k][i]), &|k| qv[k][j]);
            let eij = dot(&|k| Ival::point(v[k][i]), &|k| Ival::point(v[k][j]));
            let eij = if i == j { eij - Ival::point(1.0) } else { eij };
            e2 = dot_up(&[e2, eij.mag()], &[1.0, eij.mag()]);
            if i == j {
                diag = bij.lo;
            } else {
                radius = dot_up(&[radius, bij.mag()], &[1.0, 1.0]);
            }
        }
        beta = beta.min((Ival::point(diag) - Ival::point(radius)).lo);
    }
    let e = sqrt_up(e2);
    if e.is_nan() || e >= 1.0 || !beta.is_finite() {
        return f64::NEG_INFINITY;
    }
    if beta >= 0.0 {
        div_down(beta, (Ival::point(1.0) + Ival::point(e)).hi)
    } else {
        div_down(beta, (Ival::point(1.0) - Ival::point(e)).lo)
    }
}

/// The ordered pairs `(i, j)` of a monomial basis with `b_i b_j = x^a`, per `a`.
pub fn pair_classes(basis: &[Exponents]) -> BTreeMap<Exponents, Vec<(usize, usize)>> {
    let mut m: BTreeMap<Exponents, Vec<(usize, usize)>> = BTreeMap::new();
    for (i, a) in basis.iter().enumerate() {
        for (j, b) in basis.iter().enumerate() {
            m.entry(a.iter().zip(b).map(|(x, y)| x + y).collect()).or_default().push((i, j));
        }
    }
    m
}

/// `b^T Q b` on a monomial basis, enclosed (`Q` symmetric, upper triangle read).
pub fn gram_poly(nvars: usize, basis: &[Exponents], q: &Matrix) -> IPoly {
    let mut p = IPoly::zero(nvars);
    for i in 0..basis.len() {
        for j in i..basis.len() {
            let e: Exponents = basis[i].iter().zip(&basis[j]).map(|(x, y)| x + y).collect();
            p.add_term(e, Ival::point(q[i][j]).scale(if i == j { 1.0 } else { 2.0 }));
        }
    }
    p
}

/// A residual that no symmetric matrix on the basis represents.
#[derive(Debug, Clone, PartialEq)]
pub struct Unrepresentable {
    /// The monomial of the residual that is no product of two basis monomials.
    pub exponents: Exponents,
    /// Its coefficient's enclosure (not `[0, 0]`).
    pub coefficient: Ival,
}

/// An upper bound of `||R||_F` for the least-norm symmetric `R` with `b^T R b = r`, for every
/// polynomial in the enclosure `r`: `sqrt(sum_a mag(r_a)^2 / N_a)` rounded up; `Err` with the
/// first monomial of `r` that is not a product `b_i b_j`.
pub fn residual_bound(r: &IPoly, classes: &BTreeMap<Exponents, Vec<(usize, usize)>>) -> Result<f64, Unrepresentable> {
    let mut s = 0.0;
    for (e, c) in &r.terms {
        if c.is_zero() {
            continue;
        }
        let Some(pairs) = classes.get(e) else {
            return Err(Unrepresentable { exponents: e.clone(), coefficient: *c });
        };
        let m = c.mag();
        // m^2 / N rounded up: (m * m) up, then divided by N (>= 1) rounded up via -div_down(-x).
        let sq = dot_up(&[m], &[m]);
        s = dot_up(&[s, -div_down(-sq, pairs.len() as f64)], &[1.0, 1.0]);
    }
    Ok(sqrt_up(s))
}

/// Step 2 of the module documentation: `Q += R` with `R_ij = mid(r_a) / N_a` (floating
/// point, no claim; the residual is then bounded rigorously).
pub fn project(q: &mut Matrix, r: &IPoly, classes: &BTreeMap<Exponents, Vec<(usize, usize)>>) {
    for (e, c) in &r.terms {
        if let Some(pairs) = classes.get(e) {
            let d = c.mid() / pairs.len() as f64;
            for &(i, j) in pairs {
                if i <= j {
                    // R_ij = R_ji = d for each ordered pair of the class.
                    q[i][j] += d;
                    q[j][i] = q[i][j];
                }
            }
        }
    }
}

/// A Gram matrix on a monomial basis.
#[derive(Debug, Clone, PartialEq)]
pub struct MonoGram {
    /// The basis monomials.
    pub basis: Vec<Exponents>,
    /// The (symmetric) matrix.
    pub q: Matrix,
}

/// The identity `p = s0 + sum_k g_k s_k` to prove (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct Identity {
    /// Name of the inequality (`lower`, `upper`, `decay`, `gradient`).
    pub name: String,
    /// `p`, enclosed.
    pub p: IPoly,
    /// The Gram matrix of `s0` (projected).
    pub s0: MonoGram,
    /// `(name, g_k, Gram matrix of s_k)`, each `g_k >= 0` on the region.
    pub multipliers: Vec<(String, IPoly, MonoGram)>,
}

/// Why an identity is not a proof.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProofFailure {
    /// The residual has a monomial that no product of two basis monomials gives.
    #[error("the residual has the monomial {exponents:?} (coefficient in [{lo:e}, {hi:e}]), which is no product of two basis monomials")]
    Unrepresentable {
        /// Its exponents.
        exponents: Exponents,
        /// Lower bound of its coefficient.
        lo: f64,
        /// Upper bound of its coefficient.
        hi: f64,
    },
    /// The eigenvalue bound of `Q0` does not exceed the residual bound.
    #[error("lambda_min(Q0) >= {eigenvalue:e} does not exceed the residual bound {residual:e}")]
    NotPositive {
        /// Rigorous lower bound of `lambda_min(Q0)`.
        eigenvalue: f64,
        /// Rigorous upper bound of `||R||_F`.
        residual: f64,
    },
    /// A multiplier's Gram matrix could not be shown positive semidefinite.
    #[error("multiplier {name}: no nonnegative eigenvalue bound (got {eigenvalue:e})")]
    Multiplier {
        /// The multiplier.
        name: String,
        /// Its eigenvalue bound after the shift.
        eigenvalue: f64,
    },
    /// The solver's Gram basis has no monomial counterpart of the same size.
    #[error("the Gram basis {name} has no monomial basis of the same size after the change of variables")]
    Basis {
        /// The Gram matrix.
        name: String,
    },
}

/// The outcome of [`prove`] for one inequality: the margins and whether they prove it.
#[derive(Debug, Clone, PartialEq)]
pub struct ConstraintProof {
    /// Name of the inequality.
    pub name: String,
    /// Size of `Q0`.
    pub size: usize,
    /// Rigorous lower bound of `lambda_min(Q0)` after projection.
    pub min_eigenvalue: f64,
    /// Rigorous upper bound of the residual matrix's norm (`||R||_F`); NaN if unrepresentable.
    pub residual: f64,
    /// Smallest rigorous eigenvalue bound of the multipliers' Gram matrices (after their
    /// shift; `+inf` without multipliers).
    pub multiplier_min_eigenvalue: f64,
    /// Why it is not a proof (`None`: proved).
    pub failure: Option<ProofFailure>,
}

impl ConstraintProof {
    /// Whether the inequality is proved.
    pub fn proved(&self) -> bool {
        self.failure.is_none()
    }
}

/// A multiplier's Gram matrix made provably PSD: shifted by `delta I` (`delta` twice the
/// negative part of its eigenvalue bound, then doubled) until the bound is `>= 0`.
fn psd_multiplier(name: &str, q: &Matrix) -> Result<(Matrix, f64), ProofFailure> {
    let mut q = q.clone();
    let scale = q.iter().flatten().fold(0.0f64, |s, v| s.max(v.abs())).max(f64::MIN_POSITIVE);
    let mut lam = eig_lower_bound(&q);
    let mut delta = 2.0 * (-lam).max(0.0) + 1e-15 * scale;
    for _ in 0..4 {
        if lam >= 0.0 {
            return Ok((q, lam));
        }
        if !delta.is_finite() {
            break;
        }
        for (i, row) in q.iter_mut().enumerate() {
            row[i] += delta;
        }
        lam = eig_lower_bound(&q);
        delta *= 2.0;
    }
    Err(ProofFailure::Multiplier { name: name.to_string(), eigenvalue: lam })
}

/// Proves (or not) one identity, by the steps of the module documentation (two projection
/// rounds, then the rigorous bounds).
pub fn prove(id: &Identity) -> ConstraintProof {
    let mut out = ConstraintProof {
        name: id.name.clone(),
        size: id.s0.basis.len(),
        min_eigenvalue: f64::NAN,
        residual: f64::NAN,
        multiplier_min_eigenvalue: f64::INFINITY,
        failure: None,
    };
    let nv = id.p.nvars();
    let mut p0 = id.p.clone();
    for (name, g, gram) in &id.multipliers {
        match psd_multiplier(name, &gram.q) {
            Ok((q, lam)) => {
                out.multiplier_min_eigenvalue = out.multiplier_min_eigenvalue.min(lam);
                p0 = p0.add_scaled(&g.mul(&gram_poly(nv, &gram.basis, &q)), -1.0);
            }
            Err(f) => {
                out.failure = Some(f);
                return out;
            }
        }
    }
    let classes = pair_classes(&id.s0.basis);
    let mut q0 = id.s0.q.clone();
    let residual = |q: &Matrix| p0.add_scaled(&gram_poly(nv, &id.s0.basis, q), -1.0);
    for _ in 0..2 {
        let r = residual(&q0);
        project(&mut q0, &r, &classes);
    }
    match residual_bound(&residual(&q0), &classes) {
        Err(u) => out.failure = Some(ProofFailure::Unrepresentable { exponents: u.exponents, lo: u.coefficient.lo, hi: u.coefficient.hi }),
        Ok(rho) => {
            out.residual = rho;
            out.min_eigenvalue = eig_lower_bound(&q0);
            if out.min_eigenvalue.is_nan() || rho.is_nan() || out.min_eigenvalue <= rho {
                out.failure = Some(ProofFailure::NotPositive { eigenvalue: out.min_eigenvalue, residual: rho });
            }
        }
    }
    out
}

/// A Gram matrix on polynomial basis elements `basis` (`x`-polynomials, or after the change
/// of variables `x = S y` of the variables `offset..`), rewritten on the monomial basis they
/// span: each `b_i` (substituted) is expanded, coefficients below `1e-12` of its largest are
/// dropped (the solver's linear forms are orthogonal to the null directions only up to
/// rounding), `b = K m`, and `Q' = K^T Q K`. `None` when the monomials are not as many as the
/// basis elements (no square `K`). Floating point: the result is a candidate, not a claim.
pub fn to_monomials(basis: &[crate::poly::Poly], q: &Matrix, subst: Option<(&Matrix, usize)>) -> Option<MonoGram> {
    let rows: Vec<BTreeMap<Exponents, f64>> = basis
        .iter()
        .map(|b| {
            let ip = IPoly::from_poly(b);
            let ip = match subst {
                Some((s, off)) => ip.substitute(s, off),
                None => ip,
            };
            let top = ip.terms.values().fold(0.0f64, |m, c| m.max(c.mid().abs()));
            ip.terms.iter().filter(|(_, c)| c.mid().abs() > 1e-12 * top).map(|(e, c)| (e.clone(), c.mid())).collect()
        })
        .collect();
    let mut mono: Vec<Exponents> = rows.iter().flat_map(|r| r.keys().cloned()).collect();
    mono.sort();
    mono.dedup();
    if mono.len() != basis.len() {
        return None;
    }
    let d = mono.len();
    let k: Matrix = rows.iter().map(|r| mono.iter().map(|e| r.get(e).copied().unwrap_or(0.0)).collect()).collect();
    let kq: Matrix = (0..d).map(|a| (0..d).map(|j| (0..d).map(|i| k[i][a] * q[i][j]).sum()).collect()).collect();
    let out: Matrix = (0..d).map(|a| (0..d).map(|b| (0..d).map(|j| kq[a][j] * k[j][b]).sum()).collect()).collect();
    let sym = (0..d).map(|a| (0..d).map(|b| 0.5 * (out[a][b] + out[b][a])).collect()).collect();
    Some(MonoGram { basis: mono, q: sym })
}

/// The proof of a certificate: one [`ConstraintProof`] per inequality.
#[derive(Debug, Clone, PartialEq)]
pub struct ProofReport {
    /// The inequalities (`lower`, `upper`, `decay`, `gradient`).
    pub constraints: Vec<ConstraintProof>,
    /// Wall time of the proof step, seconds.
    pub seconds: f64,
    /// The exact change of variables `x = S y` of the decay inequality (facial reduction).
    pub change_of_variables: Option<Matrix>,
}

impl ProofReport {
    /// How the proof is obtained (for the text and JSON).
    pub const METHOD: &'static str = "rounded Gram matrices (projection onto the coefficient equations, Peyrl-Parrilo), residual bound: interval residual, ||R||_F < rigorous lambda_min lower bound (Weyl)";
    /// Whether every inequality is proved.
    pub fn proved(&self) -> bool {
        !self.constraints.is_empty() && self.constraints.iter().all(ConstraintProof::proved)
    }
}
