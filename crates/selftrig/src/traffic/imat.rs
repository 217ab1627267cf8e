//! Interval matrices (outward-rounded [`Interval`] entries, row-major) and the enclosure of a
//! matrix exponential: every real matrix the computation stands for lies inside.

use selftrig_expr::Interval;

/// A `rows x cols` interval matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct IMat {
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// Entries, row-major.
    pub a: Vec<Interval>,
}

impl IMat {
    /// The zero matrix.
    pub fn zeros(rows: usize, cols: usize) -> IMat {
        IMat { rows, cols, a: vec![Interval::point(0.0); rows * cols] }
    }

    /// The identity.
    pub fn identity(n: usize) -> IMat {
        let mut m = IMat::zeros(n, n);
        for i in 0..n {
            m.a[i * n + i] = Interval::point(1.0);
        }
        m
    }

    /// The point matrix of the row-major `a`.
    pub fn from_point(rows: usize, cols: usize, a: &[f64]) -> IMat {
        IMat { rows, cols, a: a.iter().map(|&v| Interval::point(v)).collect() }
    }

    /// Entry `(i, j)`.
    pub fn at(&self, i: usize, j: usize) -> Interval {
        self.a[i * self.cols + j]
    }

    /// The product `self * o`, each entry an outward-rounded sum of products.
    pub fn mul(&self, o: &IMat) -> IMat {
        assert_eq!(self.cols, o.rows, "matrix sizes");
        let mut out = IMat::zeros(self.rows, o.cols);
        for i in 0..self.rows {
            for j in 0..o.cols {
                let mut s = Interval::point(0.0);
                for k in 0..self.cols {
                    s = s + self.at(i, k) * o.at(k, j);
                }
                out.a[i * o.cols + j] = s;
            }
        }
        out
    }

    /// `self + o`.
    pub fn add(&self, o: &IMat) -> IMat {
        IMat { rows: self.rows, cols: self.cols, a: self.a.iter().zip(&o.a).map(|(x, y)| *x + *y).collect() }
    }

    /// Every entry times the interval `k`.
    pub fn scale(&self, k: Interval) -> IMat {
        IMat { rows: self.rows, cols: self.cols, a: self.a.iter().map(|x| *x * k).collect() }
    }

    /// The transpose.
    pub fn transpose(&self) -> IMat {
        let mut out = IMat::zeros(self.cols, self.rows);
        for i in 0..self.rows {
            for j in 0..self.cols {
                out.a[j * self.rows + i] = self.at(i, j);
            }
        }
        out
    }

    /// The symmetric part `(A + A') / 2` of a square matrix.
    pub fn sym(&self) -> IMat {
        let n = self.rows;
        let mut out = IMat::zeros(n, n);
        for i in 0..n {
            for j in 0..n {
                out.a[i * n + j] = (self.at(i, j) + self.at(j, i)) * 0.5;
            }
        }
        out
    }

    /// The block of `r x c` entries from `(r0, c0)`.
    pub fn block(&self, r0: usize, c0: usize, r: usize, c: usize) -> IMat {
        let mut out = IMat::zeros(r, c);
        for i in 0..r {
            for j in 0..c {
                out.a[i * c + j] = self.at(r0 + i, c0 + j);
            }
        }
        out
    }

    /// The midpoints, row-major.
    pub fn mid(&self) -> Vec<f64> {
        self.a.iter().map(|x| x.mid()).collect()
    }

    /// An upper bound of the infinity norm (largest row sum of magnitudes), rounded up.
    pub fn norm_inf_upper(&self) -> f64 {
        (0..self.rows).map(|i| (0..self.cols).fold(Interval::point(0.0), |s, j| s + Interval::point(self.at(i, j).mag())).hi).fold(0.0, f64::max)
    }
}

/// Degree of the Taylor polynomial of [`expm`].
const TAYLOR_DEGREE: u32 = 20;

/// An enclosure of `exp(F t)` for the point matrix `F` (`n x n`) and `t >= 0`: scaling and
/// squaring, `exp(X) = exp(X / 2^s)^(2^s)` with `|X / 2^s|_inf <= 1/4`, the Taylor polynomial
/// of degree 20 of the scaled matrix in interval arithmetic, plus every entry widened by the
/// remainder bound `rho^21 / 21! / (1 - rho / 22)` (`rho` the scaled norm: every entry of a
/// matrix is at most its infinity norm), then `s` interval squarings.
pub fn expm(f: &IMat, t: f64) -> IMat {
    let n = f.rows;
    let ft = f.scale(Interval::point(t));
    let mut s = 0;
    let mut x = ft;
    while x.norm_inf_upper() > 0.25 {
        x = x.scale(Interval::point(0.5));
        s += 1;
    }
    let rho = Interval::point(x.norm_inf_upper());
    let mut sum = IMat::identity(n);
    let mut term = IMat::identity(n);
    for k in 1..=TAYLOR_DEGREE {
        term = term.mul(&x).scale(Interval::point(1.0) / f64::from(k));
        sum = sum.add(&term);
    }
    let mut fact = Interval::point(1.0);
    for k in 1..=TAYLOR_DEGREE + 1 {
        fact = fact * f64::from(k);
    }
    let tail = rho.powi(TAYLOR_DEGREE as i32 + 1) / fact / (Interval::point(1.0) - rho / f64::from(TAYLOR_DEGREE + 2));
    let r = tail.hi;
    for e in &mut sum.a {
        *e = *e + Interval::new(-r, r);
    }
    for _ in 0..s {
        sum = sum.mul(&sum);
    }
    sum
}
