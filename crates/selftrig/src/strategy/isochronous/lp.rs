//! The linear program of section 4 of the module documentation: `min g^T d`, `H d >= r`,
//! `d >= 0`, solved as its dual by a dense two-phase tableau simplex method.

/// Why the linear program has no solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum LpError {
    /// The maximisation has no feasible point (the minimisation of the coefficients, its dual, is
    /// unbounded or infeasible).
    #[error("infeasible")]
    Infeasible,
    /// The maximisation is unbounded (the minimisation has no feasible point).
    #[error("unbounded")]
    Unbounded,
    /// The simplex method did not finish within its iteration limit.
    #[error("iteration limit reached")]
    IterationLimit,
    /// The solution has non-finite coefficients.
    #[error("non-finite coefficients")]
    NonFinite,
}

/// Reduced costs above this are improving.
const TOL: f64 = 1e-11;

/// `min g^T d` subject to `H d >= r`, `d >= 0` (`H` given by rows), solved as the dual
/// `max r^T y`, `H^T y <= g`, `y >= 0`, after scaling of the columns and rows of `H`.
pub(super) fn lp_min(h: &[Vec<f64>], r: &[f64], g: &[f64]) -> Result<Vec<f64>, LpError> {
    let m = g.len();
    let mut sigma = vec![0.0f64; m];
    for row in h {
        for (s, v) in sigma.iter_mut().zip(row) {
            *s = s.max(v.abs());
        }
    }
    for s in sigma.iter_mut() {
        if !(*s > 0.0 && s.is_finite()) {
            *s = 1.0;
        }
    }
    let mut a = vec![Vec::with_capacity(h.len()); m];
    let mut c = Vec::with_capacity(h.len());
    for (row, &ri) in h.iter().zip(r) {
        let big = row.iter().zip(&sigma).map(|(v, s)| (v / s).abs()).fold(ri.abs(), f64::max);
        if !(big > 0.0 && big.is_finite()) {
            continue;
        }
        for (j, col) in a.iter_mut().enumerate() {
            col.push(row[j] / sigma[j] / big);
        }
        c.push(ri / big);
    }
    let gs: Vec<f64> = g.iter().zip(&sigma).map(|(v, s)| v / s).collect();
    let gmax = gs.iter().fold(0.0f64, |x, v| x.max(v.abs())).max(f64::MIN_POSITIVE);
    let b: Vec<f64> = gs.iter().map(|v| v / gmax).collect();
    let (_, pi) = simplex_max(&a, &b, &c)?;
    Ok(pi.iter().zip(&sigma).map(|(v, s)| v / s).collect())
}

/// `max c^T y` subject to `A y <= b`, `y >= 0` (`A` given by its `m` rows, `b` of any sign),
/// by the two-phase tableau simplex method (Dantzig's rule, Bland's rule after a degenerate
/// pivot, which excludes cycling). Returns `y` and the optimal multipliers `pi >= 0` of the
/// constraints, the solution of the dual `min b^T pi`, `A^T pi >= c`, `pi >= 0`.
pub(super) fn simplex_max(a: &[Vec<f64>], b: &[f64], c: &[f64]) -> Result<(Vec<f64>, Vec<f64>), LpError> {
    let mut tab = Tableau::new(a, b, c.len());
    if tab.n_art > 0 {
        tab.phase_one(b)?;
    }
    tab.phase_two(c)?;
    Ok(tab.solution())
}

/// The dense tableau: `m` constraint rows and the objective row, columns `y` (`k`), slacks
/// (`m`), artificials (`n_art`) and the right-hand side.
struct Tableau {
    t: Vec<f64>,
    basis: Vec<usize>,
    m: usize,
    k: usize,
    n_art: usize,
    /// Index of the right-hand side column.
    ncol: usize,
    /// Row width, `ncol + 1`.
    w: usize,
    max_iter: usize,
}

impl Tableau {
    /// Rows with `b_i < 0` are negated and get an artificial variable.
    fn new(a: &[Vec<f64>], b: &[f64], k: usize) -> Tableau {
        let m = a.len();
        let n_art = b.iter().filter(|v| **v < 0.0).count();
        let ncol = k + m + n_art;
        let w = ncol + 1;
        let mut t = vec![0.0; (m + 1) * w];
        let mut basis = vec![0usize; m];
        let mut next_art = k + m;
        for i in 0..m {
            let sg = if b[i] < 0.0 { -1.0 } else { 1.0 };
            for j in 0..k {
                t[i * w + j] = sg * a[i][j];
            }
            t[i * w + k + i] = sg;
            t[i * w + ncol] = sg * b[i];
            if b[i] < 0.0 {
                t[i * w + next_art] = 1.0;
                basis[i] = next_art;
                next_art += 1;
            } else {
                basis[i] = k + i;
            }
        }
        Tableau { t, basis, m, k, n_art, ncol, w, max_iter: 50 * (m + k) + 1000 }
    }

    fn pivot(&mut self, r: usize, q: usize) {
        let (m, w, t) = (self.m, self.w, &mut self.t);
        let pv = t[r * w + q];
        for j in 0..w {
            t[r * w + j] /= pv;
        }
        t[r * w + q] = 1.0;
        for i in 0..=m {
            if i == r {
                continue;
            }
            let f = t[i * w + q];
            if f != 0.0 {
                for j in 0..w {
                    t[i * w + j] -= f * t[r * w + j];
                }
                t[i * w + q] = 0.0;
            }
        }
    }

    /// The entering column among the first `allowed`: the largest reduced cost (Dantzig), or
    /// the first improving one (Bland).
    fn entering(&self, allowed: usize, bland: bool) -> Option<usize> {
        let obj = &self.t[self.m * self.w..self.m * self.w + allowed];
        if bland {
            return obj.iter().position(|&v| v > TOL);
        }
        let mut best: Option<(usize, f64)> = None;
        for (j, &v) in obj.iter().enumerate() {
            let better = match best {
                None => true,
                Some((_, bv)) => v > bv,
            };
            if v > TOL && better {
                best = Some((j, v));
            }
        }
        best.map(|x| x.0)
    }

    /// The leaving row for column `q` by the ratio test (ties to the smallest basic index),
    /// and the ratio.
    fn leaving(&self, q: usize) -> Option<(usize, f64)> {
        let w = self.w;
        let mut best: Option<(usize, f64)> = None;
        for i in 0..self.m {
            let aiq = self.t[i * w + q];
            if aiq > TOL {
                let ratio = self.t[i * w + self.ncol].max(0.0) / aiq;
                let better = match best {
                    None => true,
                    Some((bi, br)) => ratio < br || (ratio == br && self.basis[i] < self.basis[bi]),
                };
                if better {
                    best = Some((i, ratio));
                }
            }
        }
        best
    }

    /// Pivots to optimality over the first `allowed` columns.
    fn run(&mut self, allowed: usize) -> Result<(), LpError> {
        let mut bland = false;
        for _ in 0..self.max_iter {
            let Some(q) = self.entering(allowed, bland) else { return Ok(()) };
            let Some((r, ratio)) = self.leaving(q) else { return Err(LpError::Unbounded) };
            bland = ratio <= TOL;
            self.pivot(r, q);
            self.basis[r] = q;
        }
        Err(LpError::IterationLimit)
    }

    /// Phase 1: maximise `-sum(artificials)`, then drive the basic artificials (at zero) out
    /// of the basis.
    fn phase_one(&mut self, b: &[f64]) -> Result<(), LpError> {
        let (m, k, w) = (self.m, self.k, self.w);
        for i in 0..m {
            if self.basis[i] >= k + m {
                for j in 0..w {
                    self.t[m * w + j] += self.t[i * w + j];
                }
            }
        }
        for j in k + m..self.ncol {
            self.t[m * w + j] = 0.0;
        }
        self.run(self.ncol)?;
        let infeas = self.t[m * w + self.ncol];
        let scale = b.iter().fold(1.0f64, |x, v| x.max(v.abs()));
        if infeas > 1e-9 * scale {
            return Err(LpError::Infeasible);
        }
        for i in 0..m {
            if self.basis[i] >= k + m {
                if let Some(q) = (0..k + m).find(|&j| self.t[i * w + j].abs() > 1e-9) {
                    self.pivot(i, q);
                    self.basis[i] = q;
                }
            }
        }
        Ok(())
    }

    /// Phase 2: the objective row for `c` in the current basis, then optimality without the
    /// artificials.
    fn phase_two(&mut self, c: &[f64]) -> Result<(), LpError> {
        let (m, k, w) = (self.m, self.k, self.w);
        let cost = |j: usize| if j < k { c[j] } else { 0.0 };
        for j in 0..w {
            let mut r = if j < self.ncol { cost(j) } else { 0.0 };
            for i in 0..m {
                r -= cost(self.basis[i]) * self.t[i * w + j];
            }
            self.t[m * w + j] = r;
        }
        self.run(k + m)
    }

    /// `y` and the multipliers `pi` of the constraints.
    fn solution(&self) -> (Vec<f64>, Vec<f64>) {
        let (m, k, w) = (self.m, self.k, self.w);
        let mut y = vec![0.0; k];
        for i in 0..m {
            if self.basis[i] < k {
                y[self.basis[i]] = self.t[i * w + self.ncol].max(0.0);
            }
        }
        let pi = (0..m).map(|i| (-self.t[m * w + k + i]).max(0.0)).collect();
        (y, pi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * (1.0 + b.abs())
    }

    #[test]
    fn simplex_solves_a_textbook_problem_with_its_duals() {
        // max 3 y1 + 5 y2, y1 <= 4, 2 y2 <= 12, 3 y1 + 2 y2 <= 18: y = (2, 6), z = 36,
        // dual (0, 3/2, 1).
        let a = vec![vec![1.0, 0.0], vec![0.0, 2.0], vec![3.0, 2.0]];
        let (y, pi) = simplex_max(&a, &[4.0, 12.0, 18.0], &[3.0, 5.0]).unwrap();
        assert!(close(y[0], 2.0, 1e-12) && close(y[1], 6.0, 1e-12), "{y:?}");
        assert!(close(pi[0], 0.0, 1e-12) && close(pi[1], 1.5, 1e-12) && close(pi[2], 1.0, 1e-12), "{pi:?}");
    }

    #[test]
    fn lp_min_finds_the_known_optimum() {
        // min x1 + x2, x1 + 2 x2 >= 4, 3 x1 + x2 >= 6: x = (8/5, 6/5).
        let h = vec![vec![1.0, 2.0], vec![3.0, 1.0]];
        let x = lp_min(&h, &[4.0, 6.0], &[1.0, 1.0]).unwrap();
        assert!(close(x[0], 1.6, 1e-12) && close(x[1], 1.2, 1e-12), "{x:?}");
        // A negative cost (phase 1 in the dual): min -x1 + 2 x2, -x1 + x2 >= -2, x2 >= 1,
        // x1 + x2 >= 0: x = (3, 1), value -1.
        let h = vec![vec![-1.0, 1.0], vec![0.0, 1.0], vec![1.0, 1.0]];
        let x = lp_min(&h, &[-2.0, 1.0, 0.0], &[-1.0, 2.0]).unwrap();
        assert!(close(x[0], 3.0, 1e-12) && close(x[1], 1.0, 1e-12), "{x:?}");
        // Unbounded primal (min -x1 with x1 unconstrained above) = infeasible dual.
        assert_eq!(lp_min(&[vec![1.0, 0.0]], &[1.0], &[-1.0, 0.0]), Err(LpError::Infeasible));
    }
}
