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
//! Safety margins and back-off: the reported constants are `c1 (1 - e)`, `c2 (1 + e)`,
//! `c3 (1 - e3)`, `c4 (1 + e)` with `e = Options::margin`, `e3 = Options::decay_margin`. With
//! them fixed, a second solve (the back-off, Löfberg 2009) finds `V` and multipliers whose
//! Gram matrices are as far inside the PSD cone as the margins allow (per constraint, `Q - t
//! I` PSD with `t` maximised), and likewise for `c4`. With facial reduction `V` is then
//! projected onto the exact face ([`crate::inequalities`]). That `V` is proved ([`crate::gram`])
//! and checked on samples, on the reported numbers.

use crate::certificate::{check, CertStatus, Certificate, SolveInfo};
use crate::linalg::{common_null_space, is_hurwitz, min_eigenvalue};
use crate::poly::{monomials_in, sum_squares, Poly};
use crate::region::{Parts, Region};
use crate::sdp::{status_name, LinExpr, LinPoly, SdpSolution, SosProgram};
use crate::system::{PolySystem, SosError};
use clarabel::solver::SolverStatus;
use selftrig::model::Model;
use selftrig::scenario::Problem;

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
    /// Relative safety margin of the reported `c1`, `c2`, `c4` (default `1e-4`: the room the
    /// back-off needs for the rounded Gram matrices of the rigid body to stay definite).
    pub margin: f64,
    /// Relative margin of the reported `c3` below [`Options::decay`] (default `1e-2`: `c3` is
    /// chosen, not optimised, and its slack is the room the back-off needs near the origin).
    pub decay_margin: f64,
    /// Sample points of the check (default 100,000).
    pub samples: usize,
    /// Seed of the check (default 1).
    pub seed: u64,
    /// Clarabel iteration limit (default 200).
    pub max_iter: u32,
    /// Clarabel's progress output (default off).
    pub verbose: bool,
    /// The back-off solves before the proof (default on): with the reported constants fixed,
    /// maximise the distance of the Gram matrices to the boundary of the PSD cone (Löfberg
    /// 2009), so that rounding keeps them positive definite.
    pub backoff: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            decay: 1e-3,
            param_degree: 1,
            decay_power: None,
            facial_reduction: true,
            margin: 1e-4,
            decay_margin: 1e-2,
            samples: 100_000,
            seed: 1,
            max_iter: 200,
            verbose: false,
            backoff: true,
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
    matches!(s, SolverStatus::PrimalInfeasible | SolverStatus::DualInfeasible | SolverStatus::AlmostPrimalInfeasible | SolverStatus::AlmostDualInfeasible)
}

/// Whether an SOS feasibility problem `p = b^T Q b`, `Q` PSD, with `b` all monomials of
/// degree `<= ceil(deg p / 2)` is solved to full accuracy (`Ok(true)`), infeasible
/// (`Ok(false)`), or neither ([`SosError::Solver`] with the status).
pub fn is_sos(p: &Poly) -> Result<bool, SosError> {
    let n = p.nvars();
    let basis: Vec<Poly> = crate::poly::monomials(n, 0, p.degree().div_ceil(2)).into_iter().map(|e| Poly::monomial(e, 1.0)).collect();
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

/// The constants of the reported certificate (the first solve's `c2`, with the safety margin).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Constants {
    pub(crate) c1: f64,
    pub(crate) c2: f64,
    pub(crate) c3: f64,
}

/// Searches a Lyapunov function of state degree `degree` (even, `>= 2`) for the closed loop
/// of `model` on `|x| <= radius` and the parameter box (see the module documentation for
/// the formulation), proves its inequalities ([`crate::inequalities`]) and checks it on samples.
///
/// Returns `Err` for a non-polynomial model, bad arguments, an infeasible program or a
/// solver failure without a point; a [`Certificate`] otherwise, whose
/// [`status`](Certificate::status) says whether it is proved.
pub fn lyapunov(model: &Model, radius: f64, degree: u32, opts: &Options) -> Result<Certificate, SosError> {
    validate(radius, degree, opts)?;
    let sys = PolySystem::from_model(model)?;
    let (m_auto, null, range) = decay_power(&sys);
    let m = opts.decay_power.unwrap_or(m_auto);
    let reduce = opts.facial_reduction && m > 2 && !null.is_empty() && !range.is_empty();
    let region = Region { sys: &sys, radius };
    let lin = if reduce { Some(range.as_slice()) } else { None };
    let e = opts.margin;
    let first = region.search_v(degree, m, opts, lin, None)?;
    let k = Constants { c1: 1.0 - e, c2: first.c2 * (1.0 + e), c3: opts.decay * (1.0 - opts.decay_margin) };
    let accurate = first.accurate;
    let first_info = first.solve.clone();
    // The back-off solve (fixed constants, Gram matrices pushed into the cone's interior);
    // without a finite point, the first solve's point is proved instead.
    let (main, backoff) = match opts.backoff.then(|| region.search_v(degree, m, opts, lin, Some(k))) {
        Some(Ok(b)) => {
            let info = b.solve.clone();
            (b, Some(info))
        }
        Some(Err(_)) | None => (first, None),
    };
    let face = if reduce { crate::inequalities::face(&null, sys.n) } else { None };
    let v = match &face {
        Some(f) => crate::inequalities::project_face(&sys, &main.v, f),
        None => main.v.clone(),
    };
    let grad = region.search_c4(&v, degree, opts);
    let c4 = grad.c4 * (1.0 + e);
    let t0 = std::time::Instant::now();
    let mut proof = crate::inequalities::prove_all(
        &region,
        &v,
        &crate::inequalities::Targets { c1: k.c1, c2: k.c2, c3: k.c3, c4, m },
        &[(&main.prog, &main.z, &main.parts), (&grad.prog, &grad.z, &grad.parts)],
        face.as_ref(),
    );
    proof.seconds = t0.elapsed().as_secs_f64();
    let cert = Certificate {
        status: CertStatus::Inaccurate,
        radius,
        degree,
        c1: k.c1,
        c2: k.c2,
        c3: k.c3,
        c4,
        decay_power: m,
        variables: sys.variables.clone(),
        np: sys.np,
        ranges: sys.ranges.clone(),
        v,
        reduced_directions: if reduce { null } else { Vec::new() },
        solve: first_info,
        solve_backoff: backoff,
        solve_c4: Some(grad.solve_min),
        solve_c4_backoff: grad.solve_backoff,
        proof: Some(proof),
        check: None,
    };
    Ok(judge(cert, model, opts, accurate && grad.accurate))
}

/// [`lyapunov`] for a scenario, over what its simulator runs: the parameter box the plant runs
/// in ([`selftrig::design::covered_model`]: each range widened to its `actual` and `[sweep]`
/// values) and, when a parameter is `time_varying`, a `V` that does not depend on the
/// parameters (`param_degree = 0`), so that its decrease holds along every path of the
/// parameters in the box. The loop certified is [`crate::certificate::certified_loop`]'s.
pub fn lyapunov_for(problem: &Problem, radius: f64, degree: u32, opts: &Options) -> Result<Certificate, SosError> {
    let model = selftrig::design::covered_model(problem);
    let varying = model.parameters.iter().any(|p| p.time_varying);
    let opts = Options { param_degree: if varying { 0 } else { opts.param_degree }, ..opts.clone() };
    lyapunov(&model, radius, degree, &opts)
}

fn validate(radius: f64, degree: u32, opts: &Options) -> Result<(), SosError> {
    if !(radius.is_finite() && radius > 0.0) {
        return Err(SosError::Radius { radius });
    }
    if degree < 2 || !degree.is_multiple_of(2) {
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

/// The solution of the first program (or of its back-off): `V`, `c2`, the solver's report,
/// whether it solved to full accuracy, and the program with its point (for the proof).
pub(crate) struct MainSolution {
    pub(crate) v: Poly,
    pub(crate) c2: f64,
    pub(crate) solve: SolveInfo,
    pub(crate) accurate: bool,
    pub(crate) prog: SosProgram,
    pub(crate) z: Vec<f64>,
    pub(crate) parts: Vec<(String, Parts)>,
}

/// The gradient programs: `c4` (before the margin), both solves' reports, whether the first
/// solved, and the program and point that the proof uses.
pub(crate) struct GradSolution {
    pub(crate) c4: f64,
    pub(crate) solve_min: SolveInfo,
    pub(crate) solve_backoff: Option<SolveInfo>,
    pub(crate) accurate: bool,
    pub(crate) prog: SosProgram,
    pub(crate) z: Vec<f64>,
    pub(crate) parts: Vec<(String, Parts)>,
}

/// The back-off: one `t` with `Q - t I` PSD for every Gram matrix, `0 <= t <= 1`, maximise
/// `t` (a sum of per-constraint `t_c` would let one constraint sit on the boundary; the
/// decay's `c3 |x|^m` slack, which bounds `t`, is widened by [`Options::decay_margin`]).
fn add_backoff(prog: &mut SosProgram, parts: &[(String, Parts)]) {
    let t = prog.new_var();
    for (_, grams) in parts {
        for &(g, _) in grams {
            prog.shift_gram(g, t);
        }
    }
    prog.minimise(t, -1.0);
    prog.add_nonneg(LinExpr::var(t, 1.0));
    let mut cap = LinExpr::constant(1.0);
    cap.add_scaled(&LinExpr::var(t, 1.0), -1.0);
    prog.add_nonneg(cap);
}

impl Region<'_> {
    /// The first program: `V` with `V - |x|^2 >= 0`, `c2 |x|^2 - V >= 0` and `-Vdot - c3
    /// |x|^m >= 0` on the region, minimising `c2`; with `fixed`, the back-off: the constants
    /// fixed, the Gram matrices' distance `t` to the cone's boundary maximised.
    fn search_v(&self, degree: u32, m: u32, opts: &Options, range: Option<&[Vec<f64>]>, fixed: Option<Constants>) -> Result<MainSolution, SosError> {
        self.search_v_with(degree, m, opts, range, fixed, None)
    }

    /// [`Self::search_v`], or with `V` given (`vfix`, then only the multipliers are searched).
    fn search_v_with(
        &self,
        degree: u32,
        m: u32,
        opts: &Options,
        range: Option<&[Vec<f64>]>,
        fixed: Option<Constants>,
        vfix: Option<&Poly>,
    ) -> Result<MainSolution, SosError> {
        let sys = self.sys;
        let nv = self.nv();
        let (pidx, xidx) = (sys.param_idx(), sys.state_idx());
        let mut prog = SosProgram::new(nv);
        let mut v = LinPoly::zero(nv);
        match vfix {
            Some(p) => v = LinPoly::from_poly(p),
            None => {
                for a in monomials_in(nv, &xidx, 2, degree) {
                    for b in monomials_in(nv, &pidx, 0, opts.param_degree) {
                        let e: Vec<u32> = a.iter().zip(&b).map(|(x, y)| x + y).collect();
                        let k = prog.new_var();
                        v.add_term(e, &LinExpr::var(k, 1.0), 1.0);
                    }
                }
            }
        }
        let c2 = prog.new_var();
        let (c1v, c3v) = match fixed {
            Some(k) => {
                prog.add_eq(LinExpr { constant: -k.c2, coeffs: [(c2, 1.0)].into_iter().collect() });
                (k.c1, k.c3)
            }
            None => {
                prog.minimise(c2, 1.0);
                (1.0, opts.decay)
            }
        };
        let xx = sum_squares(nv, &xidx);
        let mut parts = Vec::new();
        // lower: V - c1 |x|^2
        let lower = v.add_scaled(&LinPoly::from_poly(&xx), -c1v);
        parts.push(("lower".to_string(), self.constrain(&mut prog, "lower", &lower, degree, opts.param_degree, None)));
        // upper: c2 |x|^2 - V
        let mut upper = v.add_scaled(&v, -2.0);
        for (e, c) in xx.terms() {
            upper.add_term(e.clone(), &LinExpr::var(c2, 1.0), c);
        }
        parts.push(("upper".to_string(), self.constrain(&mut prog, "upper", &upper, degree, opts.param_degree, None)));
        // decay: -Vdot - c3 |x|^m
        let mut vdot = LinPoly::zero(nv);
        for (i, f) in sys.field.iter().enumerate() {
            vdot = vdot.add_scaled(&v.derivative(sys.np + i).mul_poly(f), 1.0);
        }
        let fx = sys.field.iter().map(|f| f.degree_in(&xidx)).max().unwrap_or(1);
        let fp = sys.field.iter().map(|f| f.degree_in(&pidx)).max().unwrap_or(0);
        let decay_x = (degree - 1 + fx).max(m);
        let decay = LinPoly::zero(nv).add_scaled(&vdot, -1.0).add_scaled(&LinPoly::from_poly(&xx.pow(m / 2).scale(c3v)), -1.0);
        parts.push(("decay".to_string(), self.constrain(&mut prog, "decay", &decay, decay_x, opts.param_degree + fp, range)));
        if fixed.is_some() {
            add_backoff(&mut prog, &parts);
        }
        let sol = prog.solve(opts.max_iter, opts.verbose);
        if infeasible(sol.status) {
            return Err(SosError::Infeasible(status_name(sol.status)));
        }
        if !sol.z.iter().all(|x| x.is_finite()) {
            return Err(SosError::Solver(status_name(sol.status)));
        }
        let vp = v.value(&sol.z);
        let vp = vp.prune(vp.max_abs_coeff() * 1e-14);
        let solve = info(&prog, &sol);
        Ok(MainSolution { v: vp, c2: sol.z[c2], solve, accurate: sol.solved(), prog, z: sol.z, parts })
    }

    /// The program for `t |x|^2 - |dV/dx|^2 >= 0`: minimising `t` (`fixed = None`), or the
    /// back-off at the fixed `t`.
    fn gradient_program(&self, vp: &Poly, degree: u32, opts: &Options, fixed: Option<f64>) -> (SosProgram, usize, Vec<(String, Parts)>) {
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
        match fixed {
            Some(tf) => {
                p4.add_eq(LinExpr { constant: -tf, coeffs: [(t, 1.0)].into_iter().collect() });
            }
            None => p4.minimise(t, 1.0),
        }
        let mut q4 = LinPoly::from_poly(&g2.scale(-1.0));
        for (e, c) in xx.terms() {
            q4.add_term(e.clone(), &LinExpr::var(t, 1.0), c);
        }
        let parts = vec![("gradient".to_string(), self.constrain(&mut p4, "gradient", &q4, 2 * degree - 2, 2 * opts.param_degree, None))];
        if fixed.is_some() {
            add_backoff(&mut p4, &parts);
        }
        (p4, t, parts)
    }

    /// `c4 = sqrt t`, `t` minimal (NaN without a finite solution), then the back-off at
    /// `t (1 + margin)^2` for the proof (when [`Options::backoff`]).
    fn search_c4(&self, vp: &Poly, degree: u32, opts: &Options) -> GradSolution {
        let (p4, t, parts) = self.gradient_program(vp, degree, opts, None);
        let s4 = p4.solve(opts.max_iter, opts.verbose);
        let c4 = if s4.z.get(t).is_some_and(|x| x.is_finite()) { s4.z[t].max(0.0).sqrt() } else { f64::NAN };
        let first = GradSolution { c4, solve_min: info(&p4, &s4), solve_backoff: None, accurate: s4.solved(), prog: p4, z: s4.z, parts };
        if !opts.backoff || !c4.is_finite() {
            return first;
        }
        let tf = c4 * (1.0 + opts.margin);
        let (pb, _, parts) = self.gradient_program(vp, degree, opts, Some(tf * tf));
        let sb = pb.solve(opts.max_iter, opts.verbose);
        if !sb.z.iter().all(|x| x.is_finite()) {
            return first;
        }
        GradSolution { solve_backoff: Some(info(&pb, &sb)), prog: pb, z: sb.z, parts, ..first }
    }
}

/// Proves the inequalities of a given certificate (its `V`, constants, radius, degree and
/// decay power, e.g. a certificate edited by hand) for `model`: the multipliers are searched
/// with `V` and the constants fixed (the back-off programs), then the proof of
/// [`crate::inequalities`] runs on exactly that `V`; no projection of `V` is made. `Err` when a
/// program has no finite point (then nothing is proved either).
pub fn prove_certificate(model: &Model, cert: &Certificate, opts: &Options) -> Result<crate::gram::ProofReport, SosError> {
    let sys = PolySystem::from_model(model)?;
    let (_, null, range) = decay_power(&sys);
    let reduce = opts.facial_reduction && cert.decay_power > 2 && !null.is_empty() && !range.is_empty();
    let region = Region { sys: &sys, radius: cert.radius };
    let lin = if reduce { Some(range.as_slice()) } else { None };
    let k = Constants { c1: cert.c1, c2: cert.c2, c3: cert.c3 };
    let main = region.search_v_with(cert.degree, cert.decay_power, opts, lin, Some(k), Some(&cert.v))?;
    let (pg, _, gparts) = region.gradient_program(&cert.v, cert.degree, opts, Some(cert.c4 * cert.c4));
    let sg = pg.solve(opts.max_iter, opts.verbose);
    if !sg.z.iter().all(|x| x.is_finite()) {
        return Err(SosError::Solver(status_name(sg.status)));
    }
    let face = if reduce { crate::inequalities::face(&null, sys.n) } else { None };
    let t0 = std::time::Instant::now();
    let targets = crate::inequalities::Targets { c1: cert.c1, c2: cert.c2, c3: cert.c3, c4: cert.c4, m: cert.decay_power };
    let mut proof = crate::inequalities::prove_all(&region, &cert.v, &targets, &[(&main.prog, &main.z, &main.parts), (&pg, &sg.z, &gparts)], face.as_ref());
    proof.seconds = t0.elapsed().as_secs_f64();
    Ok(proof)
}

/// Runs the sample check and sets the status: `check failed` when a sample violates an
/// inequality, else `certified` when the proof holds for every inequality, else
/// `inaccurate`. (`accurate`, whether the minimising solves reached full accuracy, is
/// reported in the solver lines; a proof does not depend on it.)
fn judge(mut cert: Certificate, model: &Model, opts: &Options, _accurate: bool) -> Certificate {
    let report = check(&cert, model, opts.samples, opts.seed);
    let proved = cert.proof.as_ref().is_some_and(|p| p.proved());
    cert.status = if !report.passed {
        CertStatus::CheckFailed
    } else if proved {
        CertStatus::Certified
    } else {
        CertStatus::Inaccurate
    };
    cert.check = Some(report);
    cert
}
