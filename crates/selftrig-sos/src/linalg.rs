//! Small dense linear algebra: symmetric eigenvalues by cyclic Jacobi rotations, linear
//! solves by Gaussian elimination, and the Hurwitz test by a Lyapunov equation.
//!
//! [`sym_eigen`] is not `selftrig::linalg::jacobi` (the Jacobi of the Lipschitz bounds): it
//! symmetrises its input, sorts the eigenpairs, stops at an off-diagonal mass of `1e-30`
//! (not `1e-34`) times the diagonal, forms the rotation with `sqrt(t^2 + 1)` (not `hypot`)
//! and does not zero the annihilated entry. Its eigenvectors choose the bases of the facial
//! reduction ([`common_null_space`]), so the certificates depend on them bit for bit; it
//! stays here until the two are merged with the certificates compared before and after.

/// A dense matrix, row-major, `rows x cols`.
pub type Matrix = Vec<Vec<f64>>;

/// Eigenvalues (ascending) and eigenvectors (columns of the returned matrix, in the same
/// order) of the symmetric matrix `a`, by cyclic Jacobi rotations (only the upper triangle
/// is trusted: the matrix is symmetrised first).
pub fn sym_eigen(a: &Matrix) -> (Vec<f64>, Matrix) {
    let n = a.len();
    let mut m: Matrix = (0..n).map(|i| (0..n).map(|j| 0.5 * (a[i][j] + a[j][i])).collect()).collect();
    let mut v: Matrix = (0..n).map(|i| (0..n).map(|j| f64::from(u8::from(i == j))).collect()).collect();
    for _sweep in 0..100 {
        let off: f64 = (0..n).flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j))).map(|(i, j)| m[i][j] * m[i][j]).sum();
        let diag: f64 = (0..n).map(|i| m[i][i] * m[i][i]).sum();
        if off <= 1e-30 * diag.max(1e-300) || off == 0.0 {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                if m[p][q] == 0.0 {
                    continue;
                }
                let theta = (m[q][q] - m[p][p]) / (2.0 * m[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for row in m.iter_mut() {
                    let mkp = row[p];
                    let mkq = row[q];
                    row[p] = c * mkp - s * mkq;
                    row[q] = s * mkp + c * mkq;
                }
                let (rp, rq) = (m[p].clone(), m[q].clone());
                for (k, (a, b)) in rp.iter().zip(&rq).enumerate() {
                    m[p][k] = c * a - s * b;
                    m[q][k] = s * a + c * b;
                }
                for row in v.iter_mut() {
                    let vp = row[p];
                    let vq = row[q];
                    row[p] = c * vp - s * vq;
                    row[q] = s * vp + c * vq;
                }
            }
        }
    }
    let mut idx: Vec<usize> = (0..n).collect();
    idx.sort_by(|&i, &j| m[i][i].total_cmp(&m[j][j]));
    let vals = idx.iter().map(|&i| m[i][i]).collect();
    let vecs = (0..n).map(|r| idx.iter().map(|&i| v[r][i]).collect()).collect();
    (vals, vecs)
}

/// Smallest eigenvalue of a symmetric matrix (`+inf` for an empty one).
pub fn min_eigenvalue(a: &Matrix) -> f64 {
    sym_eigen(a).0.first().copied().unwrap_or(f64::INFINITY)
}

/// Solves `a x = b` by Gaussian elimination with partial pivoting; `None` if `a` is
/// numerically singular (pivot below `1e-12` times the largest entry).
pub fn solve(a: &Matrix, b: &[f64]) -> Option<Vec<f64>> {
    let n = a.len();
    let mut m: Matrix = a
        .iter()
        .zip(b)
        .map(|(r, &bi)| {
            let mut r = r.clone();
            r.push(bi);
            r
        })
        .collect();
    let scale = a.iter().flatten().fold(0.0f64, |s, v| s.max(v.abs())).max(1e-300);
    for col in 0..n {
        let piv = (col..n).max_by(|&i, &j| m[i][col].abs().total_cmp(&m[j][col].abs()))?;
        if m[piv][col].abs() <= 1e-12 * scale {
            return None;
        }
        m.swap(col, piv);
        for r in col + 1..n {
            let f = m[r][col] / m[col][col];
            if f != 0.0 {
                let pivot_row = m[col].clone();
                for (t, &pv) in m[r][col..].iter_mut().zip(&pivot_row[col..]) {
                    *t -= f * pv;
                }
            }
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|k| m[r][k] * x[k]).sum();
        x[r] = (m[r][n] - s) / m[r][r];
    }
    Some(x)
}

/// Solves the Lyapunov equation `A^T P + P A = -Q` (Kronecker form); `None` if it has no
/// unique solution (an eigenvalue pair `l_i + l_j = 0`, e.g. a zero eigenvalue).
pub fn lyapunov_equation(a: &Matrix, q: &Matrix) -> Option<Matrix> {
    let n = a.len();
    let nn = n * n;
    let mut k = vec![vec![0.0; nn]; nn];
    let mut rhs = vec![0.0; nn];
    // unknown P[i][j] at index i*n + j; equation (i, j): sum_k A[k][i] P[k][j] + P[i][k] A[k][j]
    for i in 0..n {
        for j in 0..n {
            let row = i * n + j;
            for kk in 0..n {
                k[row][kk * n + j] += a[kk][i];
                k[row][i * n + kk] += a[kk][j];
            }
            rhs[row] = -q[i][j];
        }
    }
    let p = solve(&k, &rhs)?;
    Some((0..n).map(|i| p[i * n..(i + 1) * n].to_vec()).collect())
}

/// Whether `A` is Hurwitz: the Lyapunov equation with `Q = I` has a positive definite
/// solution (Lyapunov's theorem).
pub fn is_hurwitz(a: &Matrix) -> bool {
    let n = a.len();
    if n == 0 {
        return true;
    }
    let id: Matrix = (0..n).map(|i| (0..n).map(|j| f64::from(u8::from(i == j))).collect()).collect();
    match lyapunov_equation(a, &id) {
        Some(p) => min_eigenvalue(&p) > 1e-12 * p.iter().flatten().fold(0.0f64, |s, v| s.max(v.abs())),
        None => false,
    }
}

/// Orthonormal bases of the numerical null space of `sum_k A_k^T A_k` (the common null
/// space of the `A_k`) and of its orthogonal complement, as column lists; an eigenvalue
/// counts as zero below `tol` times the largest.
pub fn common_null_space(mats: &[Matrix], n: usize, tol: f64) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let mut g = vec![vec![0.0; n]; n];
    for a in mats {
        for i in 0..n {
            for j in 0..n {
                g[i][j] += (0..a.len()).map(|k| a[k][i] * a[k][j]).sum::<f64>();
            }
        }
    }
    let (vals, vecs) = sym_eigen(&g);
    let top = vals.iter().fold(0.0f64, |s, v| s.max(v.abs())).max(1e-300);
    let mut null = Vec::new();
    let mut range = Vec::new();
    for (k, &l) in vals.iter().enumerate() {
        let col: Vec<f64> = (0..n).map(|r| vecs[r][k]).collect();
        if l.abs() <= tol * top {
            null.push(col);
        } else {
            range.push(col);
        }
    }
    (null, range)
}
