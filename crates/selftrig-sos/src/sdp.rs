//! Sum-of-squares programs as semidefinite programs, solved with Clarabel.
//!
//! A polynomial `s` is SOS with basis `b` (a list of polynomials) when `s = b^T Q b` for a
//! positive semidefinite Gram matrix `Q`. A [`SosProgram`] holds scalar decision variables,
//! Gram matrices (their entries `Q_ij`, `i <= j`, are decision variables too), linear
//! equalities (coefficient matching: every coefficient of a [`LinPoly`] is zero) and linear
//! inequalities, and a linear objective to minimise. Clarabel's standard form is
//! `A z + s = b`, `s` in a product of cones: the zero cone for the equalities, the
//! nonnegative cone for the inequalities, and one `PSDTriangleConeT(d)` per Gram matrix,
//! whose slack is the upper triangle by columns with the off-diagonal entries scaled by
//! `sqrt 2`.

use std::collections::BTreeMap;
use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

use crate::linalg::Matrix;
use crate::poly::{Exponents, Poly};

/// An affine expression `constant + sum coeffs[k] z_k` in the decision variables `z`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LinExpr {
    /// The constant part.
    pub constant: f64,
    /// Coefficient per decision variable (sparse).
    pub coeffs: BTreeMap<usize, f64>,
}

impl LinExpr {
    /// The constant `c`.
    pub fn constant(c: f64) -> Self {
        LinExpr { constant: c, coeffs: BTreeMap::new() }
    }
    /// `s z_k`.
    pub fn var(k: usize, s: f64) -> Self {
        let mut e = LinExpr::default();
        e.coeffs.insert(k, s);
        e
    }
    /// `self += s * other`.
    pub fn add_scaled(&mut self, other: &LinExpr, s: f64) {
        self.constant += s * other.constant;
        for (&k, &c) in &other.coeffs {
            *self.coeffs.entry(k).or_insert(0.0) += s * c;
        }
    }
    /// The value for the decision vector `z`.
    pub fn value(&self, z: &[f64]) -> f64 {
        self.constant + self.coeffs.iter().map(|(&k, &c)| c * z[k]).sum::<f64>()
    }
}

/// A polynomial whose coefficients are affine in the decision variables.
#[derive(Debug, Clone, PartialEq)]
pub struct LinPoly {
    nvars: usize,
    /// Coefficient expression per exponent vector.
    pub terms: BTreeMap<Exponents, LinExpr>,
}

impl LinPoly {
    /// Zero in `nvars` polynomial variables.
    pub fn zero(nvars: usize) -> Self {
        LinPoly { nvars, terms: BTreeMap::new() }
    }
    /// A fixed polynomial (no decision variable).
    pub fn from_poly(p: &Poly) -> Self {
        let mut l = LinPoly::zero(p.nvars());
        for (e, c) in p.terms() {
            l.terms.insert(e.clone(), LinExpr::constant(c));
        }
        l
    }
    /// `self += s * x^e * coefficient`.
    pub fn add_term(&mut self, e: Exponents, coefficient: &LinExpr, s: f64) {
        self.terms.entry(e).or_default().add_scaled(coefficient, s);
    }
    /// `self + s * other`.
    pub fn add_scaled(&self, other: &LinPoly, s: f64) -> LinPoly {
        let mut r = self.clone();
        for (e, c) in &other.terms {
            r.add_term(e.clone(), c, s);
        }
        r
    }
    /// `self * p` for a fixed polynomial `p`.
    pub fn mul_poly(&self, p: &Poly) -> LinPoly {
        let mut r = LinPoly::zero(self.nvars);
        for (e1, c1) in &self.terms {
            for (e2, c2) in p.terms() {
                let e: Exponents = e1.iter().zip(e2).map(|(a, b)| a + b).collect();
                r.add_term(e, c1, c2);
            }
        }
        r
    }
    /// `d self / d x_i`.
    pub fn derivative(&self, i: usize) -> LinPoly {
        let mut r = LinPoly::zero(self.nvars);
        for (e, c) in &self.terms {
            if e[i] > 0 {
                let mut f = e.clone();
                f[i] -= 1;
                r.add_term(f, c, f64::from(e[i]));
            }
        }
        r
    }
    /// The fixed polynomial obtained for the decision vector `z`.
    pub fn value(&self, z: &[f64]) -> Poly {
        let mut p = Poly::zero(self.nvars);
        for (e, c) in &self.terms {
            p.add_term(e.clone(), c.value(z));
        }
        p
    }
}

/// A Gram matrix of a [`SosProgram`].
#[derive(Debug, Clone)]
pub struct Gram {
    /// Name (for reports).
    pub name: String,
    /// The basis `b`.
    pub basis: Vec<Poly>,
    /// Index of the decision variable of `Q_00`; entry `(i, j)`, `i <= j`, is at
    /// `offset + j (j + 1) / 2 + i`.
    pub offset: usize,
}

impl Gram {
    /// Index of the decision variable of `Q_ij`.
    pub fn index(&self, i: usize, j: usize) -> usize {
        let (i, j) = if i <= j { (i, j) } else { (j, i) };
        self.offset + j * (j + 1) / 2 + i
    }
    /// The matrix for the decision vector `z`.
    pub fn matrix(&self, z: &[f64]) -> Matrix {
        let d = self.basis.len();
        (0..d).map(|i| (0..d).map(|j| z[self.index(i, j)]).collect()).collect()
    }
}

/// A sum-of-squares program (see the module documentation).
#[derive(Debug, Clone)]
pub struct SosProgram {
    nvars: usize,
    ndec: usize,
    eqs: Vec<LinExpr>,
    ineqs: Vec<LinExpr>,
    /// The Gram matrices, in creation order.
    pub grams: Vec<Gram>,
    objective: BTreeMap<usize, f64>,
    shift: BTreeMap<usize, usize>,
}

/// Outcome of [`SosProgram::solve`].
#[derive(Debug, Clone)]
pub struct SdpSolution {
    /// Clarabel's status.
    pub status: SolverStatus,
    /// The decision vector.
    pub z: Vec<f64>,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Solve time reported by Clarabel, seconds.
    pub solve_time: f64,
    /// Wall time of setup and solve, seconds.
    pub wall_time: f64,
    /// Objective value.
    pub objective: f64,
}

impl SdpSolution {
    /// Whether the solver reached full accuracy.
    pub fn solved(&self) -> bool {
        self.status == SolverStatus::Solved
    }
}

/// Clarabel's status as text (`Solved`, `AlmostSolved`, `InsufficientProgress`, ...).
pub fn status_name(s: SolverStatus) -> String {
    format!("{s:?}")
}

impl SosProgram {
    /// A program over polynomials in `nvars` variables.
    pub fn new(nvars: usize) -> Self {
        SosProgram { nvars, ndec: 0, eqs: Vec::new(), ineqs: Vec::new(), grams: Vec::new(), objective: BTreeMap::new(), shift: BTreeMap::new() }
    }
    /// Number of polynomial variables.
    pub fn nvars(&self) -> usize {
        self.nvars
    }
    /// Number of decision variables so far.
    pub fn num_decision(&self) -> usize {
        self.ndec
    }
    /// A new free scalar decision variable (its index).
    pub fn new_var(&mut self) -> usize {
        self.ndec += 1;
        self.ndec - 1
    }
    /// A new SOS polynomial `b^T Q b` with `Q` PSD: its Gram index and its expression.
    pub fn new_sos(&mut self, name: &str, basis: Vec<Poly>) -> (usize, LinPoly) {
        let d = basis.len();
        let g = Gram { name: name.to_string(), basis, offset: self.ndec };
        self.ndec += d * (d + 1) / 2;
        let mut s = LinPoly::zero(self.nvars);
        for i in 0..d {
            for j in i..d {
                let prod = g.basis[i].mul(&g.basis[j]);
                let w = if i == j { 1.0 } else { 2.0 };
                let q = LinExpr::var(g.index(i, j), w);
                for (e, c) in prod.terms() {
                    s.add_term(e.clone(), &q, c);
                }
            }
        }
        self.grams.push(g);
        (self.grams.len() - 1, s)
    }
    /// Requires every coefficient of `p` to vanish.
    pub fn add_zero(&mut self, p: &LinPoly) {
        for c in p.terms.values() {
            if !c.coeffs.is_empty() || c.constant != 0.0 {
                self.eqs.push(c.clone());
            }
        }
    }
    /// Requires `e = 0`.
    pub fn add_eq(&mut self, e: LinExpr) {
        self.eqs.push(e);
    }
    /// Requires `e >= 0`.
    pub fn add_nonneg(&mut self, e: LinExpr) {
        self.ineqs.push(e);
    }
    /// Requires `Q - z_t I` PSD instead of `Q` PSD for the Gram matrix `g` (the back-off of
    /// Löfberg 2009: maximising `z_t` keeps the solution away from the boundary of the cone, so
    /// that its rounded Gram matrices stay positive definite).
    pub fn shift_gram(&mut self, g: usize, t: usize) {
        self.shift.insert(g, t);
    }
    /// Adds `s z_k` to the objective (minimised).
    pub fn minimise(&mut self, k: usize, s: f64) {
        *self.objective.entry(k).or_insert(0.0) += s;
    }
    /// Requires `p = s0` with `s0` SOS in the basis `basis` (no objective, no region).
    pub fn add_sos_constraint(&mut self, name: &str, p: &LinPoly, basis: Vec<Poly>) -> usize {
        let (g, s) = self.new_sos(name, basis);
        self.add_zero(&p.add_scaled(&s, -1.0));
        g
    }

    /// Solves with Clarabel (`max_iter` iterations, the supernodal `faer` sparse LDL, default
    /// tolerances otherwise).
    pub fn solve(&self, max_iter: u32, verbose: bool) -> SdpSolution {
        let start = Instant::now();
        let n = self.ndec;
        let mut trip: Vec<(usize, usize, f64)> = Vec::new();
        let mut b = Vec::new();
        let mut cones = Vec::new();
        let mut row = 0;
        for e in &self.eqs {
            for (&k, &c) in &e.coeffs {
                trip.push((row, k, c));
            }
            b.push(-e.constant);
            row += 1;
        }
        if !self.eqs.is_empty() {
            cones.push(SupportedConeT::ZeroConeT(self.eqs.len()));
        }
        for e in &self.ineqs {
            for (&k, &c) in &e.coeffs {
                trip.push((row, k, -c));
            }
            b.push(e.constant);
            row += 1;
        }
        if !self.ineqs.is_empty() {
            cones.push(SupportedConeT::NonnegativeConeT(self.ineqs.len()));
        }
        let sqrt2 = std::f64::consts::SQRT_2;
        for (gi, g) in self.grams.iter().enumerate() {
            let d = g.basis.len();
            let shift = self.shift.get(&gi).copied();
            if d == 0 {
                continue;
            }
            for j in 0..d {
                for i in 0..=j {
                    let w = if i == j { 1.0 } else { sqrt2 };
                    trip.push((row, g.index(i, j), -w));
                    if let (Some(t), true) = (shift, i == j) {
                        // slack s_jj = Q_jj - t
                        trip.push((row, t, 1.0));
                    }
                    b.push(0.0);
                    row += 1;
                }
            }
            cones.push(SupportedConeT::PSDTriangleConeT(d));
        }
        let a = csc(row, n, trip);
        let p = CscMatrix::zeros((n, n));
        let mut q = vec![0.0; n];
        for (&k, &c) in &self.objective {
            q[k] += c;
        }
        let settings = DefaultSettingsBuilder::default()
            .verbose(verbose)
            .max_iter(max_iter)
            .direct_solve_method("faer".to_string())
            .build()
            .expect("valid Clarabel settings");
        let mut solver = match DefaultSolver::new(&p, &q, &a, &b, &cones, settings) {
            Ok(s) => s,
            Err(_) => {
                return SdpSolution {
                    status: SolverStatus::NumericalError,
                    z: vec![f64::NAN; n],
                    iterations: 0,
                    solve_time: 0.0,
                    wall_time: start.elapsed().as_secs_f64(),
                    objective: f64::NAN,
                }
            }
        };
        solver.solve();
        SdpSolution {
            status: solver.solution.status,
            z: solver.solution.x.clone(),
            iterations: solver.solution.iterations,
            solve_time: solver.solution.solve_time,
            wall_time: start.elapsed().as_secs_f64(),
            objective: solver.solution.obj_val,
        }
    }
}

fn csc(m: usize, n: usize, mut trip: Vec<(usize, usize, f64)>) -> CscMatrix<f64> {
    trip.sort_by_key(|t| (t.1, t.0));
    let mut colptr = vec![0usize; n + 1];
    let mut rowval = Vec::with_capacity(trip.len());
    let mut nzval: Vec<f64> = Vec::with_capacity(trip.len());
    let mut last: Option<(usize, usize)> = None;
    for (r, c, v) in trip {
        if last == Some((r, c)) {
            *nzval.last_mut().expect("entry") += v;
            continue;
        }
        last = Some((r, c));
        rowval.push(r);
        nzval.push(v);
        colptr[c + 1] += 1;
    }
    for c in 0..n {
        colptr[c + 1] += colptr[c];
    }
    CscMatrix::new(m, n, colptr, rowval, nzval)
}
