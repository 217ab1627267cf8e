//! The rigorous part of the SOS proofs (no solver needed): eigenvalue lower bounds against
//! exact spectra, residual enclosures against exact integer arithmetic, and identities that
//! must (not) be proved.

use selftrig_sos::exact::{IPoly, Ival};
use selftrig_sos::gram::{eig_lower_bound, gram_poly, pair_classes, prove, residual_bound, Identity, MonoGram, ProofFailure};
use selftrig_sos::Poly;

/// `M D M^T` for the integer matrix `M = 3 P`, `P = [[1,2,2],[2,1,-2],[2,-2,1]] / 3`
/// orthogonal: exact float entries (dyadic `D`), exact eigenvalues `9 d_i`.
fn conjugated(d: [f64; 3]) -> Vec<Vec<f64>> {
    let m = [[1.0, 2.0, 2.0], [2.0, 1.0, -2.0], [2.0, -2.0, 1.0]];
    (0..3).map(|i| (0..3).map(|j| (0..3).map(|k| m[i][k] * d[k] * m[j][k]).sum()).collect()).collect()
}

/// The bound never exceeds the exact smallest eigenvalue, and is within `1e-12` (relative to
/// the largest) of it.
fn assert_bound(q: &[Vec<f64>], exact_min: f64, scale: f64, what: &str) {
    let b = eig_lower_bound(&q.to_vec());
    assert!(b <= exact_min, "{what}: bound {b:e} above the exact {exact_min:e}");
    assert!(b >= exact_min - 1e-12 * scale, "{what}: bound {b:e} far below the exact {exact_min:e}");
}

#[test]
fn eigenvalue_bound_against_exact_spectra() {
    // diagonal: the spectrum is the diagonal
    assert_bound(&[vec![3.0, 0.0], vec![0.0, 0.25]], 0.25, 3.0, "diagonal");
    // [[1, 2], [2, 1]]: eigenvalues 3 and -1
    assert_bound(&[vec![1.0, 2.0], vec![2.0, 1.0]], -1.0, 3.0, "indefinite 2x2");
    // conjugated diagonals: 9 d_i
    assert_bound(&conjugated([1.0, 1.0 / 1024.0, 5.0]), 9.0 / 1024.0, 45.0, "conjugated");
    assert_bound(&conjugated([2.0, 3.0, 2f64.powi(-20)]), 9.0 * 2f64.powi(-20), 27.0, "conjugated, tiny");
    // the tridiagonal (-1, 2, -1) of order 10: lambda_min = 4 sin^2(pi / 22) (the reference
    // rounded: compared with a 1e-15 allowance)
    let n: usize = 10;
    let t: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| match i.abs_diff(j) {
                    0 => 2.0,
                    1 => -1.0,
                    _ => 0.0,
                })
                .collect()
        })
        .collect();
    let exact = 4.0 * (std::f64::consts::PI / 22.0).sin().powi(2);
    let b = eig_lower_bound(&t);
    assert!(b <= exact * (1.0 + 1e-15) && b >= exact - 1e-12, "tridiagonal: {b:e} vs {exact:e}");
}

#[test]
fn matrices_with_a_negative_or_zero_eigenvalue_are_not_positive() {
    // a true negative eigenvalue of size 9 * 2^-30 (about -8.4e-9, like the solver's -5.4e-9)
    let q = conjugated([1.0, -(2f64.powi(-30)), 3.0]);
    assert!(eig_lower_bound(&q) <= -9.0 * 2f64.powi(-30));
    // singular PSD (all ones: eigenvalues 0, 0, 3): never claimed positive
    let ones = vec![vec![1.0; 3]; 3];
    assert!(eig_lower_bound(&ones) <= 0.0);
    // non-finite entries: no bound
    assert_eq!(eig_lower_bound(&vec![vec![f64::NAN]]), f64::NEG_INFINITY);
}

/// Floats with 30-bit mantissas, so that exact products and sums fit `i128` at the scale
/// `2^60` (the reference is exact integer arithmetic).
fn fixed(x: f64) -> f64 {
    (x * 2f64.powi(30)).round() / 2f64.powi(30)
}
fn scaled(x: f64) -> i128 {
    (x * 2f64.powi(30)) as i128
}

#[test]
fn residual_enclosure_contains_the_exact_residual() {
    // basis [x^2, x y, y^2] in two variables; p and Q with non-dyadic (rounded) entries
    let basis = vec![vec![2, 0], vec![1, 1], vec![0, 2]];
    let q: Vec<Vec<f64>> = [[1.1, 0.3, -0.7], [0.3, 2.9, 0.1], [-0.7, 0.1, 3.3]].iter().map(|r| r.iter().map(|&v| fixed(v / 3.0)).collect()).collect();
    let mut p = Poly::zero(2);
    for (e, c) in [([4, 0], 0.37), ([3, 1], 0.21), ([2, 2], 1.7), ([1, 3], -0.05), ([0, 4], 1.13)] {
        p.add_term(e.to_vec(), fixed(c / 7.0));
    }
    let r = IPoly::from_poly(&p).add_scaled(&gram_poly(2, &basis, &q), -1.0);
    // exact: r_a * 2^60 = p_a 2^30 * 2^30 - sum_{b_i b_j = x^a} Q_ij 2^30 * 2^30
    let classes = pair_classes(&basis);
    let mut exact_norm2 = 0.0;
    for (e, pairs) in &classes {
        let mut v = scaled(p.coeff(e)) << 30;
        for &(i, j) in pairs {
            v -= scaled(q[i][j]) << 30;
        }
        let c = r.terms.get(e).copied().unwrap_or(Ival::ZERO);
        let two60 = 2f64.powi(60);
        assert!(((c.lo * two60).floor() as i128) <= v && ((c.hi * two60).ceil() as i128) >= v, "{e:?}: {c:?} vs {v}");
        let vf = v as f64 / two60;
        exact_norm2 += vf * vf / pairs.len() as f64;
    }
    let bound = residual_bound(&r, &classes).unwrap();
    assert!(bound >= exact_norm2.sqrt() * (1.0 - 1e-12), "{bound:e} vs {:e}", exact_norm2.sqrt());
    // a monomial that no product of two basis monomials gives is refused
    let mut odd = r.clone();
    odd.add_term(vec![3, 0], Ival::point(1e-300));
    assert!(residual_bound(&odd, &classes).is_err());
}

fn sos_identity(p: &Poly, q: Vec<Vec<f64>>) -> Identity {
    Identity { name: "test".into(), p: IPoly::from_poly(p), s0: MonoGram { basis: vec![vec![2, 0], vec![1, 1], vec![0, 2]], q }, multipliers: Vec::new() }
}

#[test]
fn a_perturbed_gram_matrix_of_a_true_sos_is_proved() {
    // p = (x^2 - x y)^2 + 2 (x y + y^2)^2 + x^2 y^2 + y^4: Gram diag-dominant, PD
    let x = Poly::var(2, 0);
    let y = Poly::var(2, 1);
    let p = x.pow(2).sub(&x.mul(&y)).pow(2).add(&x.mul(&y).add(&y.pow(2)).pow(2).scale(2.0)).add(&x.pow(2).mul(&y.pow(2))).add(&y.pow(4));
    // the exact Gram: [[1, -1, 0], [-1, 4, 2], [0, 2, 3]], perturbed as a solver would
    let q = vec![vec![1.0 + 3e-9, -1.0 - 1e-9, 2e-9], vec![-1.0 - 1e-9, 4.0, 2.0 + 5e-10], vec![2e-9, 2.0 + 5e-10, 3.0 - 4e-9]];
    let out = prove(&sos_identity(&p, q));
    assert!(out.proved(), "{out:?}");
    assert!(out.residual < 1e-12 && out.min_eigenvalue > 0.1, "{out:?}");
}

#[test]
fn a_false_inequality_is_never_proved() {
    // (x^2 - y^2)^2 - 1e-6 x^2 y^2 is -1e-6 at x = y = 1: no Gram matrix can prove it, and the
    // Gram matrix of (x^2 - y^2)^2 (singular) fails
    let x = Poly::var(2, 0);
    let y = Poly::var(2, 1);
    let p = x.pow(2).sub(&y.pow(2)).pow(2).sub(&x.pow(2).mul(&y.pow(2)).scale(1e-6));
    assert!(p.eval(&[1.0, 1.0]) < 0.0);
    let q = vec![vec![1.0, 0.0, -1.0], vec![0.0, 0.0, 0.0], vec![-1.0, 0.0, 1.0]];
    let out = prove(&sos_identity(&p, q));
    assert!(matches!(out.failure, Some(ProofFailure::NotPositive { .. })), "{out:?}");
    // a residual monomial outside the basis' products: refused, not rounded away
    let p3 = x.pow(4).add(&y.pow(4)).add(&x.pow(3).scale(1e-15));
    let id = sos_identity(&p3, vec![vec![1.0, 0.0, 0.0], vec![0.0, 0.0, 0.0], vec![0.0, 0.0, 1.0]]);
    assert!(matches!(prove(&id).failure, Some(ProofFailure::Unrepresentable { .. })));
}

#[test]
fn tight_intervals_are_exact_when_the_float_operation_is() {
    let a = Ival::point(0.1);
    assert!((a - a).is_zero());
    assert_eq!(Ival::point(3.0) * Ival::point(0.5), Ival::point(1.5));
    // 0.1 + 0.2 is inexact: the enclosure has width one ulp and contains both roundings
    let s = Ival::point(0.1) + Ival::point(0.2);
    assert!(s.lo < s.hi && s.contains(0.1 + 0.2));
    // the float 1/3 times 3 is exactly 1 - 2^-54, which rounds to 1: enclosed by [1 - 2^-53, 1]
    let t = Ival::point(1.0 / 3.0) * Ival::point(3.0);
    assert!(t.lo < 1.0 && t.hi >= 1.0 - 2f64.powi(-54));
}
