//! Lyapunov certificates, their independent check on samples, and their rendering as text
//! and JSON.

use selftrig::model::{Model, System};
use selftrig::seeded::{ball_points, SplitMix64};
use serde_json::{json, Value};

use crate::gram::ProofReport;
use crate::poly::Poly;
use crate::system::PolySystem;

/// What a certificate is worth.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CertStatus {
    /// Every inequality is proved ([`crate::gram`]: rounded Gram matrices with a rigorous
    /// residual bound) and the independent sample check passed.
    Certified,
    /// The independent sample check found a violation: not a certificate.
    CheckFailed,
    /// Not proved (the solver's numbers do not survive rounding, e.g. after an inaccurate
    /// solve): the numbers are reported, not certified.
    Inaccurate,
}

impl CertStatus {
    /// `"certified"`, `"check failed"` or `"inaccurate"`.
    pub fn name(self) -> &'static str {
        match self {
            CertStatus::Certified => "certified",
            CertStatus::CheckFailed => "check failed",
            CertStatus::Inaccurate => "inaccurate",
        }
    }
}

/// One semidefinite solve.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveInfo {
    /// Clarabel's status (`Solved`, `AlmostSolved`, `InsufficientProgress`, ...).
    pub status: String,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Solver time in seconds (Clarabel's own measure).
    pub solve_time: f64,
    /// Setup and solve wall time, seconds.
    pub wall_time: f64,
    /// Number of decision variables.
    pub variables: usize,
    /// Smallest eigenvalue of each Gram matrix of the solution (Jacobi), relative to
    /// `max(1, max |Q_ij|)`, by name.
    pub gram_min_eigenvalues: Vec<(String, f64)>,
}

/// The sample check of a certificate: worst margins, each normalised by the power of `|x|`
/// on its right-hand side (so that they stay meaningful near the origin).
#[derive(Debug, Clone, PartialEq)]
pub struct CheckReport {
    /// Points evaluated.
    pub samples: usize,
    /// Seed of the SplitMix64 generator.
    pub seed: u64,
    /// `min (V - c1 |x|^2) / |x|^2`.
    pub lower: f64,
    /// `min (c2 |x|^2 - V) / |x|^2`.
    pub upper: f64,
    /// `min (-Vdot - c3 |x|^m) / |x|^m` (`Vdot` from the model's compiled expressions).
    pub decay: f64,
    /// `min (c4^2 |x|^2 - |dV/dx|^2) / |x|^2`.
    pub gradient: f64,
    /// Whether every margin is `>= 0`.
    pub passed: bool,
}

/// A Lyapunov function `V(eta, x)` with its constants, valid on `|x| <= radius` and the
/// parameter box: `c1 |x|^2 <= V <= c2 |x|^2`, `Vdot <= -c3 |x|^m`, `|dV/dx| <= c4 |x|`.
#[derive(Debug, Clone, PartialEq)]
pub struct Certificate {
    /// Status (see [`CertStatus`]).
    pub status: CertStatus,
    /// Radius `R` of the ball.
    pub radius: f64,
    /// Degree of `V` in `x`.
    pub degree: u32,
    /// Lower constant.
    pub c1: f64,
    /// Upper constant.
    pub c2: f64,
    /// Decay constant.
    pub c3: f64,
    /// Gradient constant.
    pub c4: f64,
    /// Decay power `m` (2 if the linearisation is Hurwitz on the parameter corners, else 4).
    pub decay_power: u32,
    /// Variables of `v`: parameter names, then state names.
    pub variables: Vec<String>,
    /// Number of parameters (the first variables).
    pub np: usize,
    /// Parameter ranges.
    pub ranges: Vec<[f64; 2]>,
    /// `V` over `variables`.
    pub v: Poly,
    /// Directions removed from the linear part of the decay constraint's bases (facial
    /// reduction; the common null space of the linearisation).
    pub reduced_directions: Vec<Vec<f64>>,
    /// The main solve (`c2`).
    pub solve: SolveInfo,
    /// The back-off solve (`V` with the constants fixed), when it ran and gave a point.
    pub solve_backoff: Option<SolveInfo>,
    /// The solve for `c4`.
    pub solve_c4: Option<SolveInfo>,
    /// The back-off solve of the gradient inequality.
    pub solve_c4_backoff: Option<SolveInfo>,
    /// The proof of the inequalities (`None`: not attempted).
    pub proof: Option<ProofReport>,
    /// The independent check.
    pub check: Option<CheckReport>,
}

impl Certificate {
    /// Whether this is a proved certificate that passed its check.
    pub fn is_certified(&self) -> bool {
        self.status == CertStatus::Certified
    }
    /// `M1 = sqrt(c2 / c1)`, rounded up (division and `sqrt` are correctly rounded; one ulp
    /// up after each): `|x(t)| <= M1 |x(0)|` while the trajectory stays in the ball.
    pub fn m1(&self) -> f64 {
        let up = |x: f64| if x > 0.0 && x.is_finite() { f64::from_bits(x.to_bits() + 1) } else { x };
        up(up(self.c2 / self.c1).sqrt())
    }
}

/// Checks the inequalities of `cert` at `samples` seeded points: `x` uniform in the ball
/// (one in ten on the sphere `|x| = R`, one in ten scaled towards the origin by `1e-3`),
/// `eta` uniform in the box, one point in five at a corner of the box (cycled). `Vdot` is
/// computed from the model's compiled dynamics and controller (`w = 0`, controller at the
/// nominal parameters), independently of the polynomial conversion.
pub fn check(cert: &Certificate, model: &Model, samples: usize, seed: u64) -> CheckReport {
    let sys_n = model.states.len();
    let np = cert.np;
    let dims = model.dims();
    let grad: Vec<Poly> = (0..sys_n).map(|i| cert.v.derivative(np + i)).collect();
    let xs = ball_points(sys_n, samples, cert.radius, seed);
    let mut rng = SplitMix64(seed ^ 0x5EED_5EED);
    let corners = PolySystem { variables: Vec::new(), np, n: sys_n, field: Vec::new(), ranges: cert.ranges.clone(), nominal: model.nominal() }.corner_points();
    let nominal = model.nominal();
    let (mut lo, mut up, mut de, mut gr) = (f64::INFINITY, f64::INFINITY, f64::INFINITY, f64::INFINITY);
    let mut zc = vec![0.0; sys_n + np];
    let mut zf = vec![0.0; dims.n + dims.m + dims.nw + dims.np];
    let mut u = vec![0.0; dims.m];
    let mut dx = vec![0.0; sys_n];
    let m = cert.decay_power as i32;
    for (k, x0) in xs.iter().enumerate() {
        let mut x = x0.clone();
        let r0 = x.iter().map(|v| v * v).sum::<f64>().sqrt();
        if k % 10 == 3 && r0 > 0.0 {
            x.iter_mut().for_each(|v| *v *= cert.radius / r0);
        } else if k % 10 == 7 {
            x.iter_mut().for_each(|v| *v *= 1e-3);
        }
        let eta: Vec<f64> = if k % 5 == 0 && !corners.is_empty() {
            corners[(k / 5) % corners.len()].clone()
        } else {
            cert.ranges.iter().map(|r| r[0] + (r[1] - r[0]) * rng.uniform()).collect()
        };
        let r2: f64 = x.iter().map(|v| v * v).sum();
        if r2 == 0.0 {
            continue;
        }
        let mut z = eta.clone();
        z.extend_from_slice(&x);
        let v = cert.v.eval(&z);
        zc[..sys_n].copy_from_slice(&x);
        zc[sys_n..].copy_from_slice(&nominal);
        model.control(&zc, &mut u);
        zf[..sys_n].copy_from_slice(&x);
        zf[sys_n..sys_n + dims.m].copy_from_slice(&u);
        zf[sys_n + dims.m..sys_n + dims.m + dims.nw].iter_mut().for_each(|w| *w = 0.0);
        zf[sys_n + dims.m + dims.nw..].copy_from_slice(&eta);
        model.field(&zf, &mut dx);
        let g: Vec<f64> = grad.iter().map(|p| p.eval(&z)).collect();
        let vdot: f64 = g.iter().zip(&dx).map(|(a, b)| a * b).sum();
        let g2: f64 = g.iter().map(|a| a * a).sum();
        let rm = r2.sqrt().powi(m);
        lo = lo.min((v - cert.c1 * r2) / r2);
        up = up.min((cert.c2 * r2 - v) / r2);
        de = de.min((-vdot - cert.c3 * rm) / rm);
        gr = gr.min((cert.c4 * cert.c4 * r2 - g2) / r2);
    }
    let passed = [lo, up, de, gr].iter().all(|v| *v >= 0.0);
    CheckReport { samples, seed, lower: lo, upper: up, decay: de, gradient: gr, passed }
}

/// The closed loop `cert` is a certificate of, in words: the continuous-time loop with the
/// control law applied at every instant, without disturbance, and the parameters constant in
/// their box, or (when `V` does not depend on them) also varying in time in it.
pub fn certified_loop(cert: &Certificate) -> String {
    let depends = cert.v.terms().any(|(e, _)| e[..cert.np].iter().any(|&k| k > 0));
    let parameters = match (cert.np, depends) {
        (0, _) => "",
        (_, true) => "; the parameters constant in their box (V depends on them)",
        (_, false) => "; the parameters constant or varying in time in their box (V does not depend on them)",
    };
    format!(
        "the continuous-time closed loop xdot = f(eta, x, kappa(x), 0): kappa at the nominal parameters applied at every \
         instant (no sampling, no [network]), no disturbance (w = 0){parameters}"
    )
}

fn solve_json(s: &SolveInfo) -> Value {
    json!({
        "status": s.status,
        "iterations": s.iterations,
        "solve_time": s.solve_time,
        "wall_time": s.wall_time,
        "decision_variables": s.variables,
        "gram_min_eigenvalues": s.gram_min_eigenvalues.iter()
            .map(|(n, v)| json!({"gram": n, "min_eigenvalue": v})).collect::<Vec<_>>(),
    })
}

fn num(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        json!(format!("{x}"))
    }
}

fn proof_json(p: &ProofReport) -> Value {
    json!({
        "method": ProofReport::METHOD,
        "proved": p.proved(),
        "seconds": p.seconds,
        "change_of_variables": p.change_of_variables,
        "constraints": p.constraints.iter().map(|c| json!({
            "name": c.name,
            "proved": c.proved(),
            "gram_size": c.size,
            "min_eigenvalue_lower_bound": num(c.min_eigenvalue),
            "residual_norm_bound": num(c.residual),
            "multiplier_min_eigenvalue_lower_bound": num(c.multiplier_min_eigenvalue),
            "failure": c.failure.as_ref().map(ToString::to_string),
        })).collect::<Vec<_>>(),
    })
}

/// The certificate as one JSON document: `status`, `radius`, `degree`, `c1`..`c4`,
/// `decay_power`, `M1`, `loop` ([`certified_loop`]), `variables` (parameter names first, then state names), `V` (terms
/// `{"coefficient", "exponents"}` over `variables`, full precision), `parameter_ranges`,
/// `reduced_directions`, `solver`, `solver_backoff`, `solver_c4` and `solver_c4_backoff`
/// (status, iterations, times, Gram eigenvalues), `proof` (`method`, `proved`, `seconds`,
/// `change_of_variables` and per inequality `name`, `proved`, `gram_size`,
/// `min_eigenvalue_lower_bound`, `residual_norm_bound`,
/// `multiplier_min_eigenvalue_lower_bound`, `failure`; non-finite numbers as strings) and
/// `check` (worst margins, samples, seed, passed).
pub fn to_json(cert: &Certificate) -> Value {
    let terms: Vec<Value> = cert.v.terms().map(|(e, c)| json!({"coefficient": c, "exponents": e})).collect();
    json!({
        "status": cert.status.name(),
        "radius": cert.radius,
        "degree": cert.degree,
        "c1": cert.c1,
        "c2": cert.c2,
        "c3": cert.c3,
        "c4": cert.c4,
        "decay_power": cert.decay_power,
        "M1": cert.m1(),
        "loop": certified_loop(cert),
        "variables": cert.variables,
        "parameter_ranges": cert.ranges,
        "V": terms,
        "reduced_directions": cert.reduced_directions,
        "solver": solve_json(&cert.solve),
        "solver_backoff": cert.solve_backoff.as_ref().map(solve_json),
        "solver_c4": cert.solve_c4.as_ref().map(solve_json),
        "solver_c4_backoff": cert.solve_c4_backoff.as_ref().map(solve_json),
        "proof": cert.proof.as_ref().map(proof_json),
        "check": cert.check.as_ref().map(|c| json!({
            "samples": c.samples, "seed": c.seed, "passed": c.passed,
            "lower_margin": c.lower, "upper_margin": c.upper,
            "decay_margin": c.decay, "gradient_margin": c.gradient,
        })),
    })
}

fn proof_text(s: &mut String, p: &ProofReport) {
    s.push_str(&format!("proof ({:.3} s): {}; {}\n", p.seconds, if p.proved() { "proved" } else { "NOT proved" }, ProofReport::METHOD));
    for c in &p.constraints {
        s.push_str(&format!(
            "  {}: {}, Gram size {}, lambda_min >= {:.3e}, residual <= {:.3e}, multipliers' lambda_min >= {:.3e}{}\n",
            c.name,
            if c.proved() { "proved" } else { "not proved" },
            c.size,
            c.min_eigenvalue,
            c.residual,
            c.multiplier_min_eigenvalue,
            c.failure.as_ref().map(|f| format!(" ({f})")).unwrap_or_default()
        ));
    }
}

/// The certificate as text: status, `V` with `digits` significant digits, the constants,
/// `m`, `M1`, solver status, iterations and times, the proof's margins per inequality, and
/// the check.
pub fn to_text(cert: &Certificate, digits: usize) -> String {
    let mut s = String::new();
    let line = |s: &mut String, t: String| {
        s.push_str(&t);
        s.push('\n');
    };
    line(&mut s, format!("status: {}", cert.status.name()));
    line(&mut s, format!("loop: {}", certified_loop(cert)));
    line(
        &mut s,
        format!(
            "region: |x| <= {}{}",
            cert.radius,
            cert.ranges.iter().zip(&cert.variables).map(|(r, n)| format!(", {n} in [{}, {}]", r[0], r[1])).collect::<String>()
        ),
    );
    let shown = cert.v.prune(cert.v.max_abs_coeff() * 1e-9);
    line(&mut s, format!("V = {}", crate::poly::text(&shown, &cert.variables, digits)));
    line(
        &mut s,
        format!(
            "c1 = {:.6}  c2 = {:.6}  c3 = {:.6e}  c4 = {:.6}  m = {}  M1 = sqrt(c2/c1) = {:.4}",
            cert.c1,
            cert.c2,
            cert.c3,
            cert.c4,
            cert.decay_power,
            cert.m1()
        ),
    );
    if !cert.reduced_directions.is_empty() {
        let d: Vec<String> =
            cert.reduced_directions.iter().map(|v| format!("({})", v.iter().map(|a| format!("{a:.4}")).collect::<Vec<_>>().join(", "))).collect();
        line(&mut s, format!("facial reduction along: {}", d.join(", ")));
    }
    let solve_line = |what: &str, x: &SolveInfo| {
        let worst = x.gram_min_eigenvalues.iter().map(|g| g.1).fold(f64::INFINITY, f64::min);
        format!(
            "{what}: {} in {} iterations, {:.3} s (wall {:.3} s), {} variables, min relative Gram eigenvalue {:.3e}",
            x.status, x.iterations, x.solve_time, x.wall_time, x.variables, worst
        )
    };
    line(&mut s, solve_line("solver", &cert.solve));
    for (what, x) in [("solver (back-off)", &cert.solve_backoff), ("solver (c4)", &cert.solve_c4), ("solver (c4, back-off)", &cert.solve_c4_backoff)] {
        if let Some(x) = x {
            line(&mut s, solve_line(what, x));
        }
    }
    if let Some(p) = &cert.proof {
        proof_text(&mut s, p);
    }
    if let Some(c) = &cert.check {
        line(
            &mut s,
            format!(
                "check ({} samples, seed {}): {}; worst normalised margins: lower {:.3e}, upper {:.3e}, decay {:.3e}, gradient {:.3e}",
                c.samples,
                c.seed,
                if c.passed { "passed" } else { "FAILED" },
                c.lower,
                c.upper,
                c.decay,
                c.gradient
            ),
        );
    }
    s
}
