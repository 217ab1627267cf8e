//! The Lyapunov search: one semidefinite program for `V` and `c2`, one for `c4`.
//!
//! Formulation (with `c1 = 1` fixed as the normalisation, `c3` fixed by
//! [`Options::decay`], objective: minimise `c2`, hence `c2/c1`):
//!
//! - `V(eta, x) = sum c_ab eta^b x^a` over `2 <= |a| <= D` and `|b| <= Options::param_degree`;
//! - each inequality `p >= 0` on `{R^2 - |x|^2 >= 0, (eta_j - a_j)(b_j - eta_j) >= 0}` is the
//!   identity `p = s0 + s_R (R^2 - |x|^2) + sum_j s_j (eta_j - a_j)(b_j - eta_j)` with SOS
//!   multipliers; their Gram bases are products of parameter monomials (half the parameter
//!   degree of `p`, rounded up; one less for `s_j`) and state monomials of degrees
//!   `1..=ceil(deg_x p / 2)` (one less for `s_R`): every term vanishes to second order at
//!   `x = 0` like `p` itself, so constant state monomials can be dropped;
//! - `p` is `V - |x|^2`, `c2 |x|^2 - V`, `-Vdot - c3 |x|^m` with `Vdot = dV/dx . f(eta, x,
//!   kappa(x), 0)`, and afterwards `t |x|^2 - |dV/dx|^2` (minimise `t`, `c4 = sqrt t`).
//!
//! Decay power: `m = 2` if the linearisation `A(eta)` at `x = 0` is Hurwitz at every corner
//! of the parameter box and at the nominal point (Lyapunov-equation test), else `m = 4`.
//!
//! Facial reduction: when `m = 4` the quadratic part of `-Vdot` is
//! `-x^T (A^T P + P A) x`, which vanishes along every `v` with `A v = 0` whatever `P`.
//! A Gram matrix of the decay constraint then has a zero diagonal entry in the direction
//! `v` of its linear block, and cannot be strictly feasible; the interior-point solver then
//! stalls (`InsufficientProgress`, `AlmostSolved`). The linear state monomials of the three
//! multipliers of the decay constraint are replaced by the linear forms `u^T x` for an
//! orthonormal basis `u` of the complement of the common null space of the `A(eta)`
//! (computed by Jacobi on `sum A^T A`).
//!
//! Safety margins: the reported constants are `c1 (1 - e)`, `c2 (1 + e)`, `c3 (1 - e)`,
//! `c4 (1 + e)` with `e = Options::margin`, to absorb the solver's residuals; the sample
//! check is then run on the reported numbers.

use crate::cert::{check, CertStatus, Certificate, SolveInfo};
use crate::linalg::{common_null_space, is_hurwitz, min_eigenvalue};
use crate::poly::{monomials_in, sum_squares, Poly};
use crate::sdp::{status_name, LinExpr, LinPoly, SdpSolution, SosProgram};
use crate::system::{PolySystem, SosError};
use clarabel::solver::SolverStatus;
use selftrig::model::Model;

/// Options of [`lyapunov`].
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// The decay constant `c3`, fixed (default `1e-3`).
    pub decay: f64,
    /// Degree of the coefficients of `V` in the parameters (default 1: affine).
    pub param_degree: u32,
    /// Decay power `m`; `None` (default) chooses it from the linearisation.
    pub decay_power: Option<u32>,
    /// Facial reduction of the decay constraint's bases (default on).
    pub facial_reduction: bool,
    /// Relative safety margin of the reported constants (default `1e-6`).
    pub margin: f64,
    /// Sample points of the check (default 100,000).
    pub samples: usize,
    /// Seed of the check (default 1).
    pub seed: u64,
    /// Clarabel iteration limit (default 200).
    pub max_iter: u32,
    /// Clarabel's progress output (default off).
    pub verbose: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            decay: 1e-3,
            param_degree: 1,
            decay_power: None,
            facial_reduction: true,
            margin: 1e-6,
            samples: 100_000,
            seed: 1,
            max_iter: 200,
            verbose: false,
        }
    }
}

/// Decay power chosen from the linearisation, and the common null space of `A(eta)` over
/// the parameter corners and the nominal point.
pub fn decay_power(sys: &PolySystem) -> (u32, Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let mats: Vec<_> = sys.corner_points().iter().map(|e| sys.linearisation(e)).collect();
    let hurwitz = mats.iter().all(is_hurwitz);
    let (null, range) = common_null_space(&mats, sys.n, 1e-10);
    (if hurwitz { 2 } else { 4 }, null, range)
}

struct Region<'a> {
    sys: &'a PolySystem,
    radius: f64,
}

impl Region<'_> {
    fn nv(&self) -> usize {
        self.sys.np + self.sys.n
    }
    /// State part of a basis: linear part (monomials or the given linear forms), then the
    /// monomials of degree `2..=hi`.
    fn state_basis(&self, hi: u32, linear: Option<&[Vec<f64>]>) -> Vec<Poly> {
        let nv = self.nv();
        let xi = self.sys.state_idx();
        let mut b: Vec<Poly> = match linear {
            Some(forms) if hi >= 1 => forms
                .iter()
                .map(|u| {
                    let mut p = Poly::zero(nv);
                    for (k, &c) in u.iter().enumerate() {
                        p = p.add(&Poly::var(nv, self.sys.np + k).scale(c));
                    }
                    p
                })
                .collect(),
            _ if hi >= 1 => monomials_in(nv, &xi, 1, 1).into_iter().map(|e| Poly::monomial(e, 1.0)).collect(),
            _ => Vec::new(),
        };
        if hi >= 2 {
            b.extend(monomials_in(nv, &xi, 2, hi).into_iter().map(|e| Poly::monomial(e, 1.0)));
        }
        b
    }
    fn basis(&self, pdeg: i64, hi: i64, linear: Option<&[Vec<f64>]>) -> Vec<Poly> {
        if pdeg < 0 || hi < 1 {
            return Vec::new();
        }
        let nv = self.nv();
        let ps = monomials_in(nv, &self.sys.param_idx(), 0, pdeg as u32);
        let xs = self.state_basis(hi as u32, linear);
        ps.iter().flat_map(|e| xs.iter().map(move |x| x.mul(&Poly::monomial(e.clone(), 1.0)))).collect()
    }
    /// Adds `p >= 0` on the region; `p` has state degree `xdeg` and parameter degree
    /// `pdeg`.
    fn constrain(&self, prog: &mut SosProgram, name: &str, p: &LinPoly, xdeg: u32, pdeg: u32, linear: Option<&[Vec<f64>]>) {
        let nv = self.nv();
        let k = i64::from(pdeg.div_ceil(2));
        let hi = i64::from(xdeg.div_ceil(2));
        let (_, s0) = prog.new_sos(&format!("{name}.s0"), self.basis(k, hi, linear));
        let mut rest = p.add_scaled(&s0, -1.0);
        let xi = self.sys.state_idx();
        let ball = Poly::constant(nv, self.radius * self.radius).sub(&sum_squares(nv, &xi));
        let bb = self.basis(k, hi - 1, linear);
        if !bb.is_empty() {
            let (_, sr) = prog.new_sos(&format!("{name}.ball"), bb);
            rest = rest.add_scaled(&sr.mul_poly(&ball), -1.0);
        }
        for (j, r) in self.sys.ranges.iter().enumerate() {
            let bj = self.basis(k - 1, hi, linear);
            if bj.is_empty() {
                continue;
            }
            let e = Poly::var(nv, j);
            let g = e.sub(&Poly::constant(nv, r[0])).mul(&Poly::constant(nv, r[1]).sub(&e));
            let (_, sj) = prog.new_sos(&format!("{name}.{}", self.sys.variables[j]), bj);
            rest = rest.add_scaled(&sj.mul_poly(&g), -1.0);
        }
        prog.add_zero(&rest);
    }
}

fn info(prog: &SosProgram, sol: &SdpSolution) -> SolveInfo {
    SolveInfo {
        status: status_name(sol.status),
        iterations: sol.iterations,
        solve_time: sol.solve_time,
        wall_time: sol.wall_time,
        variables: prog.num_decision(),
        gram_min_eigenvalues: prog
            .grams
            .iter()
            .filter(|g| !g.basis.is_empty())
            .map(|g| {
                if !sol.z.iter().all(|v| v.is_finite()) {
                    return (g.name.clone(), f64::NAN);
                }
                let q = g.matrix(&sol.z);
                let scale = q.iter().flatten().fold(1.0f64, |s, v| s.max(v.abs()));
                (g.name.clone(), min_eigenvalue(&q) / scale)
            })
            .collect(),
    }
}

/// Tolerance on the relative smallest Gram eigenvalue (`lambda_min / max(1, max |Q_ij|)`)
/// below which a certificate counts as failed.
pub const GRAM_TOL: f64 = 1e-6;

fn infeasible(s: SolverStatus) -> bool {
    matches!(
        s,
        SolverStatus::PrimalInfeasible
            | SolverStatus::DualInfeasible
            | SolverStatus::AlmostPrimalInfeasible
            | SolverStatus::AlmostDualInfeasible
    )
}

/// Whether an SOS feasibility problem `p = b^T Q b`, `Q` PSD, with `b` all monomials of
/// degree `<= ceil(deg p / 2)` is solved to full accuracy (`Ok(true)`), infeasible
/// (`Ok(false)`), or neither ([`SosError::Solver`] with the status).
pub fn is_sos(p: &Poly) -> Result<bool, SosError> {
    let n = p.nvars();
    let basis: Vec<Poly> = crate::poly::monomials(n, 0, p.degree().div_ceil(2))
        .into_iter()
        .map(|e| Poly::monomial(e, 1.0))
        .collect();
    let mut prog = SosProgram::new(n);
    prog.add_sos_constraint("p", &LinPoly::from_poly(p), basis);
    let sol = prog.solve(200, false);
    if sol.solved() {
        Ok(true)
    } else if infeasible(sol.status) {
        Ok(false)
    } else {
        Err(SosError::Solver(status_name(sol.status)))
    }
}

/// Searches a Lyapunov function of state degree `degree` (even, `>= 2`) for the closed loop
/// of `model` on `|x| <= radius` and the parameter box (see the module documentation for
/// the formulation), then checks it on samples.
///
/// Returns `Err` for a non-polynomial model, bad arguments, an infeasible program or a
/// solver failure without a point; a [`Certificate`] otherwise, whose
/// [`status`](Certificate::status) says whether it is certified.
pub fn lyapunov(model: &Model, radius: f64, degree: u32, opts: &Options) -> Result<Certificate, SosError> {
    validate(radius, degree, opts)?;
    let sys = PolySystem::from_model(model)?;
    let (m_auto, null, range) = decay_power(&sys);
    let m = opts.decay_power.unwrap_or(m_auto);
    let reduce = opts.facial_reduction && m > 2 && !null.is_empty() && !range.is_empty();
    let region = Region { sys: &sys, radius };
    let main = region.search_v(degree, m, opts, if reduce { Some(&range) } else { None })?;
    let (c4, solve_c4, accurate_c4) = region.search_c4(&main.v, degree, opts);
    let e = opts.margin;
    let cert = Certificate {
        status: CertStatus::Inaccurate,
        radius,
        degree,
        c1: 1.0 - e,
        c2: main.c2 * (1.0 + e),
        c3: opts.decay * (1.0 - e),
        c4: c4 * (1.0 + e),
        decay_power: m,
        variables: sys.variables.clone(),
        np: sys.np,
        ranges: sys.ranges.clone(),
        v: main.v,
        reduced_directions: if reduce { null } else { Vec::new() },
        solve: main.solve,
        solve_c4: Some(solve_c4),
        check: None,
    };
    Ok(judge(cert, model, opts, main.accurate && accurate_c4))
}

fn validate(radius: f64, degree: u32, opts: &Options) -> Result<(), SosError> {
    if !(radius.is_finite() && radius > 0.0) {
        return Err(SosError::Radius { radius });
    }
    if degree < 2 || degree % 2 != 0 {
        return Err(SosError::Degree { degree });
    }
    if !(opts.decay.is_finite() && opts.decay > 0.0) {
        return Err(SosError::Decay { decay: opts.decay });
    }
    if let Some(power) = opts.decay_power.filter(|m| *m < 2 || m % 2 == 1) {
        return Err(SosError::DecayPower { power });
    }
    Ok(())
}

/// The solution of the first program: `V`, `c2`, the solver's report and whether it solved
/// to full accuracy.
struct MainSolution {
    v: Poly,
    c2: f64,
    solve: SolveInfo,
    accurate: bool,
}

impl Region<'_> {
    /// The first program: `V` with `V - |x|^2 >= 0`, `c2 |x|^2 - V >= 0` and `-Vdot - c3
    /// |x|^m >= 0` on the region, minimising `c2`.
    fn search_v(&self, degree: u32, m: u32, opts: &Options, range: Option<&[Vec<f64>]>) -> Result<MainSolution, SosError> {
        let sys = self.sys;
        let nv = self.nv();
        let (pidx, xidx) = (sys.param_idx(), sys.state_idx());
        let mut prog = SosProgram::new(nv);
        let mut v = LinPoly::zero(nv);
        for a in monomials_in(nv, &xidx, 2, degree) {
            for b in monomials_in(nv, &pidx, 0, opts.param_degree) {
                let e: Vec<u32> = a.iter().zip(&b).map(|(x, y)| x + y).collect();
                let k = prog.new_var();
                v.add_term(e, &LinExpr::var(k, 1.0), 1.0);
            }
        }
        let c2 = prog.new_var();
        prog.minimise(c2, 1.0);
        let xx = sum_squares(nv, &xidx);
        // lower: V - |x|^2
        let lower = v.add_scaled(&LinPoly::from_poly(&xx), -1.0);
        self.constrain(&mut prog, "lower", &lower, degree, opts.param_degree, None);
        // upper: c2 |x|^2 - V
        let mut upper = v.add_scaled(&v, -2.0);
        for (e, c) in xx.terms() {
            upper.add_term(e.clone(), &LinExpr::var(c2, 1.0), c);
        }
        self.constrain(&mut prog, "upper", &upper, degree, opts.param_degree, None);
        // decay: -Vdot - c3 |x|^m
        let mut vdot = LinPoly::zero(nv);
        for (i, f) in sys.field.iter().enumerate() {
            vdot = vdot.add_scaled(&v.derivative(sys.np + i).mul_poly(f), 1.0);
        }
        let fx = sys.field.iter().map(|f| f.degree_in(&xidx)).max().unwrap_or(1);
        let fp = sys.field.iter().map(|f| f.degree_in(&pidx)).max().unwrap_or(0);
        let decay_x = (degree - 1 + fx).max(m);
        let decay = LinPoly::zero(nv)
            .add_scaled(&vdot, -1.0)
            .add_scaled(&LinPoly::from_poly(&xx.pow(m / 2).scale(opts.decay)), -1.0);
        self.constrain(&mut prog, "decay", &decay, decay_x, opts.param_degree + fp, range);
        let sol = prog.solve(opts.max_iter, opts.verbose);
        if infeasible(sol.status) {
            return Err(SosError::Infeasible(status_name(sol.status)));
        }
        if !sol.z.iter().all(|x| x.is_finite()) {
            return Err(SosError::Solver(status_name(sol.status)));
        }
        let vp = v.value(&sol.z);
        let vp = vp.prune(vp.max_abs_coeff() * 1e-14);
        Ok(MainSolution { v: vp, c2: sol.z[c2], solve: info(&prog, &sol), accurate: sol.solved() })
    }

    /// The second program: `c4 = sqrt t`, `t` minimal with `t |x|^2 - |dV/dx|^2 >= 0`; NaN
    /// without a finite solution. Returns `c4`, the solver's report and whether it solved.
    fn search_c4(&self, vp: &Poly, degree: u32, opts: &Options) -> (f64, SolveInfo, bool) {
        let nv = self.nv();
        let xidx = self.sys.state_idx();
        let xx = sum_squares(nv, &xidx);
        let mut g2 = Poly::zero(nv);
        for &i in &xidx {
            let d = vp.derivative(i);
            g2 = g2.add(&d.mul(&d));
        }
        let mut p4 = SosProgram::new(nv);
        let t = p4.new_var();
        p4.minimise(t, 1.0);
        let mut q4 = LinPoly::from_poly(&g2.scale(-1.0));
        for (e, c) in xx.terms() {
            q4.add_term(e.clone(), &LinExpr::var(t, 1.0), c);
        }
        self.constrain(&mut p4, "gradient", &q4, 2 * degree - 2, 2 * opts.param_degree, None);
        let s4 = p4.solve(opts.max_iter, opts.verbose);
        let c4 = if s4.z.get(t).is_some_and(|x| x.is_finite()) { s4.z[t].max(0.0).sqrt() } else { f64::NAN };
        (c4, info(&p4, &s4), s4.solved())
    }
}

/// Runs the sample check and sets the status: certified when both programs solved, the check
/// passed and every Gram matrix is PSD within [`GRAM_TOL`].
fn judge(mut cert: Certificate, model: &Model, opts: &Options, accurate: bool) -> Certificate {
    let report = check(&cert, model, opts.samples, opts.seed);
    let gram_ok = cert
        .solve
        .gram_min_eigenvalues
        .iter()
        .chain(cert.solve_c4.iter().flat_map(|s| s.gram_min_eigenvalues.iter()))
        .all(|(_, l)| *l >= -GRAM_TOL);
    cert.status = if !accurate {
        CertStatus::Inaccurate
    } else if report.passed && gram_ok {
        CertStatus::Certified
    } else {
        CertStatus::CheckFailed
    };
    cert.check = Some(report);
    cert
}
