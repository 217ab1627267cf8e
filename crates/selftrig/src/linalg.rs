//! Small dense linear algebra in `f64` (a leaf: it uses no other module of the crate): the
//! symmetric eigenvalue problem by cyclic Jacobi rotations, Gram matrices and the largest
//! singular value. Matrices are row-major slices.
//!
//! The rigorous (interval) bounds built on these stay with their users, e.g. the induced-norm
//! bound of an interval matrix in `design::lipschitz`.
#![allow(clippy::needless_range_loop)] // index loops mirror the matrix formulas

/// Cyclic Jacobi on the symmetric `k x k` matrix `a` (row-major, overwritten by a nearly
/// diagonal matrix whose diagonal holds the eigenvalues, unsorted); returns the eigenvector
/// matrix `v` (eigenvectors as columns, in the order of the diagonal): `a_in = v a_out v^T`.
///
/// Sweeps over the pairs `p < q` in row order, with the rotation of Rutishauser
/// (`t = sgn(theta) / (|theta| + sqrt(theta^2 + 1))`, `theta = (a_qq - a_pp) / (2 a_pq)`,
/// the smaller of the two angles that annihilate `a_pq`), until the squared off-diagonal mass
/// is at most `1e-34` times the squared diagonal (or zero, or not finite), at most 64 sweeps.
///
/// ```
/// let mut a = vec![2.0, 1.0, 1.0, 2.0];
/// let v = selftrig::linalg::jacobi(&mut a, 2);
/// let mut l = [a[0], a[3]];
/// l.sort_by(f64::total_cmp);
/// assert!((l[0] - 1.0).abs() < 1e-15 && (l[1] - 3.0).abs() < 1e-15);
/// assert!((v[0].abs() - 0.5f64.sqrt()).abs() < 1e-15);
/// ```
pub fn jacobi(a: &mut [f64], k: usize) -> Vec<f64> {
    let mut v = vec![0.0; k * k];
    for i in 0..k {
        v[i * k + i] = 1.0;
    }
    for _sweep in 0..64 {
        let (off, diag) = off_and_diag(a, k);
        if off <= 1e-34 * diag || off == 0.0 || !off.is_finite() {
            break;
        }
        for p in 0..k {
            for q in p + 1..k {
                rotate(a, &mut v, k, p, q);
            }
        }
    }
    v
}

/// The squared off-diagonal and diagonal masses of `a` (sums in row order).
fn off_and_diag(a: &[f64], k: usize) -> (f64, f64) {
    let mut off = 0.0;
    let mut diag = 0.0;
    for p in 0..k {
        for q in 0..k {
            if p == q {
                diag += a[p * k + q] * a[p * k + q];
            } else {
                off += a[p * k + q] * a[p * k + q];
            }
        }
    }
    (off, diag)
}

/// One Jacobi rotation in the plane `(p, q)`: `a <- J^T a J` with `a_pq = a_qp = 0` set
/// exactly, and `v <- v J`.
fn rotate(a: &mut [f64], v: &mut [f64], k: usize, p: usize, q: usize) {
    let apq = a[p * k + q];
    if apq == 0.0 {
        return;
    }
    let theta = (a[q * k + q] - a[p * k + p]) / (2.0 * apq);
    let t = theta.signum() / (theta.abs() + theta.hypot(1.0));
    let c = 1.0 / t.hypot(1.0);
    let s = t * c;
    for r in 0..k {
        let (arp, arq) = (a[r * k + p], a[r * k + q]);
        a[r * k + p] = c * arp - s * arq;
        a[r * k + q] = s * arp + c * arq;
    }
    for r in 0..k {
        let (apr, aqr) = (a[p * k + r], a[q * k + r]);
        a[p * k + r] = c * apr - s * aqr;
        a[q * k + r] = s * apr + c * aqr;
    }
    a[p * k + q] = 0.0;
    a[q * k + p] = 0.0;
    for r in 0..k {
        let (vrp, vrq) = (v[r * k + p], v[r * k + q]);
        v[r * k + p] = c * vrp - s * vrq;
        v[r * k + q] = s * vrp + c * vrq;
    }
}

/// The largest singular value `||A||_2` of the `rows x cols` matrix `a` (row-major), as
/// `sqrt(lambda_max)` of the Gram matrix of its smaller side (scaled by a power of two against
/// overflow), by [`jacobi`]. `0` for an empty or zero matrix, `inf` if an entry is not finite.
///
/// ```
/// // [[3, 0], [4, 5]] has singular values 3 sqrt(5) and sqrt(5).
/// let s = selftrig::linalg::sigma_max(&[3.0, 0.0, 4.0, 5.0], 2, 2);
/// assert!((s - 3.0 * 5f64.sqrt()).abs() < 1e-14);
/// ```
pub fn sigma_max(a: &[f64], rows: usize, cols: usize) -> f64 {
    let amax = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if amax == 0.0 || rows == 0 || cols == 0 {
        return 0.0;
    }
    if !amax.is_finite() {
        return f64::INFINITY;
    }
    let sc = pow2_scale(amax);
    let b: Vec<f64> = a.iter().map(|v| v * sc).collect();
    let (k, by_rows) = if rows <= cols { (rows, true) } else { (cols, false) };
    if k == 1 {
        return b.iter().map(|v| v * v).sum::<f64>().sqrt() / sc;
    }
    let mut g = gram(&b, rows, cols, by_rows);
    jacobi(&mut g, k);
    let lmax = (0..k).map(|i| g[i * k + i]).fold(0.0f64, f64::max);
    lmax.sqrt() / sc
}

/// A power of two `s` with `s * amax` in `[0.5, 1)` (exact scaling).
fn pow2_scale(amax: f64) -> f64 {
    let e = amax.log2().floor() as i32 + 1;
    2f64.powi(-e.clamp(-1000, 1000))
}

/// The Gram matrix `A A^T` (`by_rows`, `rows x rows`) or `A^T A` (`cols x cols`) of the
/// `rows x cols` matrix `a`, row-major; each entry a sum in index order.
pub fn gram(a: &[f64], rows: usize, cols: usize, by_rows: bool) -> Vec<f64> {
    let (k, l) = if by_rows { (rows, cols) } else { (cols, rows) };
    let at = |i: usize, t: usize| if by_rows { a[i * cols + t] } else { a[t * cols + i] };
    let mut g = vec![0.0; k * k];
    for i in 0..k {
        for j in 0..k {
            g[i * k + j] = (0..l).map(|t| at(i, t) * at(j, t)).sum();
        }
    }
    g
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Uniform numbers in `[0, 1)` from a 64-bit linear congruential generator (test data only).
    struct Lcg(u64);

    impl Lcg {
        fn uniform(&mut self) -> f64 {
            self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    fn closed_form_2x2_sym_max(a: f64, b: f64, d: f64) -> f64 {
        0.5 * (a + d) + (0.25 * (a - d) * (a - d) + b * b).sqrt()
    }

    #[test]
    fn sigma_max_matches_closed_form() {
        let mut rng = Lcg(7);
        for _ in 0..500 {
            let a: Vec<f64> = (0..6).map(|_| 4.0 * rng.uniform() - 2.0).collect();
            // 2 x 3: A A^T is 2 x 2.
            let g = gram(&a, 2, 3, true);
            let exact = closed_form_2x2_sym_max(g[0], g[1], g[3]).sqrt();
            let s = sigma_max(&a, 2, 3);
            assert!((s - exact).abs() <= 1e-13 * exact, "{s} vs {exact}");
            // The transpose has the same norm.
            let at = vec![a[0], a[3], a[1], a[4], a[2], a[5]];
            assert!((sigma_max(&at, 3, 2) - exact).abs() <= 1e-13 * exact);
        }
    }

    #[test]
    fn sigma_max_by_power_iteration_4x4() {
        let mut rng = Lcg(3);
        for _ in 0..100 {
            let a: Vec<f64> = (0..16).map(|_| 2.0 * rng.uniform() - 1.0).collect();
            let g = gram(&a, 4, 4, false);
            let mut x = vec![1.0, 0.3, -0.2, 0.7];
            let mut lam = 0.0;
            for _ in 0..5000 {
                let y: Vec<f64> = (0..4).map(|i| (0..4).map(|j| g[i * 4 + j] * x[j]).sum()).collect();
                let nrm = y.iter().map(|v: &f64| v * v).sum::<f64>().sqrt();
                lam = nrm / x.iter().map(|v| v * v).sum::<f64>().sqrt();
                x = y.iter().map(|v| v / nrm).collect();
            }
            let s = sigma_max(&a, 4, 4);
            assert!((s - lam.sqrt()).abs() <= 1e-8 * s, "{s} vs {}", lam.sqrt());
        }
    }

    #[test]
    fn jacobi_diagonalises_with_orthogonal_vectors() {
        let mut rng = Lcg(11);
        for k in 1..6 {
            let b: Vec<f64> = (0..k * k).map(|_| 2.0 * rng.uniform() - 1.0).collect();
            let a0 = gram(&b, k, k, true);
            let mut a = a0.clone();
            let v = jacobi(&mut a, k);
            for i in 0..k {
                for j in 0..k {
                    // V^T V = I and V diag(a) V^T = a0.
                    let vtv: f64 = (0..k).map(|r| v[r * k + i] * v[r * k + j]).sum();
                    assert!((vtv - f64::from(u8::from(i == j))).abs() < 1e-14);
                    let rec: f64 = (0..k).map(|r| v[i * k + r] * a[r * k + r] * v[j * k + r]).sum();
                    assert!((rec - a0[i * k + j]).abs() < 1e-13, "k = {k}");
                    if i != j {
                        assert!(a[i * k + j].abs() < 1e-15);
                    }
                }
            }
        }
    }

    #[test]
    fn sigma_max_of_zero_empty_and_unbounded() {
        assert_eq!(sigma_max(&[0.0; 4], 2, 2), 0.0);
        assert_eq!(sigma_max(&[], 0, 3), 0.0);
        assert_eq!(sigma_max(&[1.0, f64::INFINITY], 1, 2), f64::INFINITY);
    }
}
