//! The isochronous lower bound of the nominal event time (Anta & Tabuada 2012, as refined by
//! Delimpaltadakis & Mazo 2021).
//!
//! For a sample `x_k`, [`Isochronous::interval`] returns a guaranteed *lower* bound of the time
//! at which an event rule would fire along the **nominal** closed loop: parameters at their
//! nominal values, disturbances zero, input held at `u_k = kappa(x_k)`. It is the
//! self-triggered sampler of A. Anta and P. Tabuada, "Exploiting isochrony in self-triggered
//! control", IEEE TAC 57(4), 2012, with the refinements attributed to G. Delimpaltadakis and
//! M. Mazo Jr., "Isochronous partitions for region-based self-triggered control", IEEE TAC
//! 66(3), 2021 (non-negative coefficients, a constant term `d_c`, start values
//! `max(L^i phi, 0)`), computed per sample instead of per region. Neither paper was at hand
//! here, so the construction is stated and justified below on its own terms; in particular the
//! inequality is enforced on the region the trajectories visit before the event (a shell of
//! the homogenised space), not only on the unit sphere, which the argument needs.
//!
//! The equations are labelled here, not numbered after the papers: (C) the comparison
//! inequality, (K) the comparison system, (S) the stay time in the shell, (B) the bound
//! returned. The rule `phi` is the relative rule `Gamma(x, x_k)` of the robust
//! self-triggered paper's motivating example (after its eq. (5), `c = 0.79
//! sigma`).
//!
//! The code: [`closed_loop`] (section 1: polynomials, homogenisation, Lie derivatives),
//! `fit` (sections 4 and 5), `lp` (the simplex method of section 4), `first_zero` (section 6).
//!
//! # 1. The extended system
//!
//! With `e = x_k - x` the held loop is `xdot = f(x, kappa(x + e))`, `edot = -xdot`. The code
//! works in the equivalent coordinates `(x, y, w)`, `y = x + e = x_k`, because `y` is constant
//! along the flow: `xdot = f(x, kappa(y))`, `ydot = 0`, `wdot = 0`. The event function is
//! `phi = |e|^2 - c^2 |x|^2` (relative rule) or `|e|^2 - delta^2 w^2` (Lebesgue rule);
//! `phi < 0` at `t_k` and the event fires when `phi` reaches 0.
//!
//! The model's source strings are parsed again and expanded into polynomials by the one rule
//! of [`selftrig_expr::Poly::from_ast`] (constant sub-expressions such as `cos(0.1)` or
//! `sqrt(k)`, `k` a parameter, fold to numbers; integer powers `0..=64` expand; division by a
//! constant): anything else is a [`ClosedLoopError::NotPolynomial`] naming the expression and
//! the offending part ([`closed_loop::nominal_closed_loop`]). Parameters take their nominal
//! values, disturbances 0, inputs the control law at `y`.
//!
//! **Homogenisation.** Let `D` be the largest total degree of a monomial of the field. If the
//! field is not homogeneous (or the rule is Lebesgue's, whose `delta^2` has degree 0), a variable
//! `w` with `wdot = 0` is added and every monomial of degree `k` is multiplied by `w^(D - k)`.
//! The extended field `F(z)`, `z = (x, e, w)`, is then homogeneous: `F(l z) = l^(alpha+1) F(z)`
//! with `alpha = D - 1` (`alpha = 2` for the rigid body, 0 for a linear loop), and `phi` is
//! homogeneous of degree 2. The Lie derivatives `L^i phi` (`L g = grad_x g . f`) are computed
//! on the expanded polynomials, which is the same algebra as `Ast::derivative` (a unit test
//! compares them) without its expression swell; `L^i phi` is homogeneous of degree
//! `2 + i alpha`.
//!
//! **Scaling.** If `z(t)` solves `zdot = F(z)`, so does `l z(l^alpha t)`; with `phi(l z) =
//! l^2 phi(z)` the event time scales as `tau(l z) = l^(-alpha) tau(z)`. For a sample, `z =
//! (x_k, 0, 1)` (or `(x_k, 0)` without `w`), `l = |z|` (Euclidean norm of `(x, e, w)`), and
//! `tau(x_k) = l^(-alpha) tau(z / l)`: only points of the unit sphere are needed.
//!
//! # 2. The comparison argument
//!
//! Let `Omega = { z : r_lo <= |z| <= r_hi, phi(z) <= 0, w >= 0 }` (the shell of
//! [`IsochronousSettings::shell`]) and suppose that on `Omega`
//!
//! ```text
//! (C)   L^p phi(z) <= d_0 phi(z) + d_1 L phi(z) + ... + d_{p-1} L^(p-1) phi(z) + d_c.
//! ```
//!
//! Along a trajectory, `y_i(t) = L^i phi(z(t))` satisfies `y_i' = y_{i+1}` (`i < p - 1`) and,
//! while `z(t)` is in `Omega`, `y_{p-1}' <= sum d_i y_i + d_c`. The comparison system is
//! `psi' = A psi`, `psi = (psi_0, .., psi_{p-1}, psi_c)`, `A` companion-type:
//!
//! ```text
//! (K)   psi_i' = psi_{i+1} (i < p - 1),   psi_{p-1}' = sum d_i psi_i + d_c psi_c,   psi_c' = 0,
//! ```
//!
//! started from
//! `psi(0) = (phi, max(L phi, 0), .., max(L^(p-1) phi, 0), 1)` at the (normalised) sample.
//! Its right-hand side `G(psi) = A psi` is *quasi-monotone* (all off-diagonal entries of `A`
//! non-negative) because the `d_i` are non-negative (strictly, `d_0 .. d_{p-2}` are the
//! off-diagonal ones; `d_{p-1}` is on the diagonal, and we keep all non-negative). The
//! Kamke–Müller comparison theorem then says: if `y' <= G(y)`, `psi' = G(psi)` and `y(0) <=
//! psi(0)` componentwise, then `y(t) <= psi(t)` componentwise; in particular `phi(z(t)) <=
//! psi_0(t)`, as long as `z` stays in `Omega`. The start values give `y(0) <= psi(0)`: `psi_0(0)
//! = phi` and `max(v, 0) >= v`. (Any start values `>= L^i phi` would do; the exact values are
//! valid too and gave bounds 0.2 to 0.4% longer on average on the rigid body; we keep the
//! published `max(., 0)` form.)
//!
//! Let `T_psi` be the first zero of `psi_0` and `T_s` the time during which `|z(t)|` is
//! guaranteed to stay in `[r_lo, r_hi]` (section 3). Then the event time `T_ev >= min(T_psi,
//! T_s)`: otherwise, on `[0, T_ev]` we have `phi <= 0` (the event is the first zero), `w`
//! constant and non-negative, and `|z|` in the shell, so `z(t)` is in `Omega`, and `0 =
//! phi(z(T_ev)) <= psi_0(T_ev) < 0`, a contradiction. [`Isochronous::interval`] returns
//!
//! ```text
//! (B)   h(x_k) = l^(-alpha) min(T_psi, T_s, max_interval l^alpha),
//! ```
//!
//! rounded down.
//!
//! # 3. Staying in the shell
//!
//! `d|z|/dt = z.F(z)/|z| = |z|^(alpha+1) g(z/|z|)` with `g(z) = (x - e).f`. With `m_lo <= g <=
//! m_hi` on the unit sphere part of `Omega` ([`Isochronous::radial_rate`]), comparison for
//! `|z|^(-alpha)` gives
//!
//! ```text
//! (S)   T_s = min((1 - r_hi^(-alpha)) / (alpha m_hi), (r_lo^(-alpha) - 1) / (alpha |m_lo|))
//! ```
//!
//! (`ln r_hi / m_hi` and `ln(1/r_lo) / |m_lo|` for `alpha = 0`; infinite for a sign that does
//! not occur). The default shell `[0.5, 2]` gives `T_s = 0.77` (normalised
//! time) for the rigid body, above every first zero met in the tests; narrower shells give
//! smaller `d_i` but a smaller `T_s`, wider ones the converse (rigid body, mean ratio
//! bound/exact for `p = 3`: 0.957 with `[0.5, 2]`, 0.933 with `[0.8, 1.25]`, 0.910 with
//! `[0.3, 3]`; for `p = 4`: 0.985, 0.993 and 0.949).
//!
//! # 4. The linear program
//!
//! By homogeneity (C) at `z = s u`, `|u| = 1`, reads `s^(2+p alpha) L^p phi(u) <= sum d_i
//! s^(2+i alpha) L^i phi(u) + d_c`. The rows of the LP are `sphere_points` directions `u` of
//! the unit sphere part of `Omega` (one third with `e = 0`, the sampled initial states, one
//! third on the boundary `phi = 0`, one third inside; `(x, w)` Gaussian with `w >= 0`), each
//! at 6 radii of the shell (5 geometric ones and 1). Unknowns `d_0 .. d_{p-1}, d_c >= 0`.
//!
//! **Objective**: the mean, over the sampled initial states (`e = 0`, `s = 1`), of the initial
//! value of `psi_{p-1}'`, i.e. of `psi_0^(p)(0)`:
//! `d_c + d_0 mean(phi) + sum_{i>0} d_i mean(max(L^i phi, 0))`. It is the first derivative of
//! `psi_0` that the coefficients drive; making it small on the initial states delays the
//! first zero, and it rewards a large `d_0` (which multiplies `phi < 0`). On the rigid body
//! (relative rule, 300 states) it gave mean ratios bound/exact of 0.957 (`p = 3`) and 0.985
//! (`p = 4`), against 0.690 and 0.837 for `d_c + sum d_i mean|row_i|` and 0.664 and 0.978 for
//! the mean slack of all rows. The LP is solved as its dual (`p + 1` rows, one column per row
//! of the primal) by a dense two-phase simplex method, after scaling.
//!
//! # 5. Conservativeness
//!
//! The LP only sees samples. It is refined and then checked:
//! 1. **exchange rounds** (up to 4): on `2 sphere_points` fresh directions, the residual
//!    `L^p phi - sum d_i L^i phi - d_c` is maximised over the shell radius (a 33-point grid in
//!    `ln s` and a golden-section refinement) and by a local random-search ascent from the 8
//!    worst directions; every violated point becomes a row and the LP is solved again;
//! 2. **final check**: `4 sphere_points` fresh directions, the same maximisation, ascents from
//!    the 16 worst; `d_c` is increased by `1.5` times the largest violation found, plus
//!    `1e-12 max |L^p phi|` for rounding ([`Isochronous::margin`]);
//! 3. the radial rates `m_lo, m_hi` are the extremes over all samples and 16 ascents, widened
//!    by 10% of the larger magnitude.
//!
//! This is a numerical certificate, not a proof: a violation in a part of `Omega` that no
//! sample and no ascent reaches remains possible. The integration tests compare the bound
//! with exact nominal event times (closed-form and RK4) on thousands of samples.
//!
//! # 6. The first zero of `psi_0`
//!
//! In the time unit `theta = 1/omega`, `omega = max(d_i^(1/(p-i)), (d_c/kappa)^(1/p))`, and
//! with the constant state scaled to `kappa` (the mean `|phi|` of the initial samples), the
//! matrix `A~` has entries of order one. The search steps with `h = 0.5 / |A~|_inf` (halved up
//! to 30 times near a zero) and the precomputed `exp(A~ h 2^-k)`. A step is taken only if an
//! upper bound of `psi_0` on it is negative: the Taylor polynomial of order 10 with the
//! positive parts of its coefficients, plus the Lagrange remainder `|A~|^10 h^10 / 10!
//! exp(|A~| h) |u|_inf`, plus `1e-10` of the magnitudes for rounding. The time reached is
//! certified (`psi_0 < 0` up to it), so the result is a lower bound of the first zero; it is
//! multiplied by `1 - 1e-12`. Cost: a few dozen 5 x 5 products, one microsecond or so.
//!
//! # 7. Cost and behaviour
//!
//! `new` takes about 0.1 s (release build; the LP and the checks evaluate `L^p phi` at some
//! 10^5 points); `interval` a few microseconds (the `L^i phi`, `i < p`, at `e = 0` are
//! compiled [`Program`]s of the states and `w`, plus the search above).
//!
//! For the relative rule with `w`, the normalised sample tends to `(0, 0, 1)` as `x_k -> 0`,
//! where `phi` and all `L^i phi` vanish while `d_c > 0`: the bound then decays like
//! `(|x_k|^2 / d_c)^(1/p)`, and it is 0 at `x_k = 0` (the rule holds at once). Without `w`
//! (a homogeneous loop and the relative rule), `x_k = 0` gives `max_interval`. `p = 2` is very
//! conservative for thin rules (`|e| <= 0.079 |x|`): `d_c` must cover `L^2 phi` where `phi`
//! vanishes; `p = 3` or `4` is the useful range.

pub mod closed_loop;
mod first_zero;
mod fit;
mod lp;

use selftrig_expr::Program;

use crate::model::Model;
pub use closed_loop::{nominal_closed_loop, ClosedLoopError};
use closed_loop::{Extended, FastPolys};
use first_zero::{FirstZero, MAXM};
use fit::Fitter;
pub use lp::LpError;

/// The event rule whose firing time is bounded; `e = x_k - x`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rule {
    /// Tabuada's relative rule: fire when `|e|^2 - c^2 |x|^2` reaches zero.
    Relative {
        /// The relative threshold `c > 0`.
        c: f64,
    },
    /// Lebesgue (send-on-delta) sampling: fire when `|e|^2 - delta^2` reaches zero.
    Lebesgue {
        /// The threshold `delta > 0`.
        delta: f64,
    },
}

/// Settings of [`Isochronous::new`].
#[derive(Debug, Clone, PartialEq)]
pub struct IsochronousSettings {
    /// Order `p` of the comparison system (2, 3 or 4; default 3).
    pub p: usize,
    /// Number of sample directions of the linear program (default 2000, at least 50).
    pub sphere_points: usize,
    /// Seed of the sample directions (default `0x5eed`).
    pub seed: u64,
    /// Cap on every interval, in seconds (default 1).
    pub max_interval: f64,
    /// Radii `[r_lo, r_hi]`, `r_lo <= 1 <= r_hi`, of the shell of the homogenised space on
    /// which the comparison inequality is enforced (default `[0.5, 2]`).
    pub shell: [f64; 2],
}

impl Default for IsochronousSettings {
    fn default() -> Self {
        IsochronousSettings { p: 3, sphere_points: 2000, seed: 0x5eed, max_interval: 1.0, shell: [0.5, 2.0] }
    }
}

/// Why an isochronous bound cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IsoError {
    /// `p` outside `2..=4`.
    #[error("isochronous bound: p = {0} is not supported (use 2, 3 or 4)")]
    Order(usize),
    /// A setting or a rule threshold out of range.
    #[error("isochronous bound: invalid `{key}`: {value} {requirement}")]
    Setting {
        /// The setting.
        key: &'static str,
        /// Its value, as written.
        value: String,
        /// What it must satisfy.
        requirement: &'static str,
    },
    /// The nominal closed loop is not a polynomial vector field (or the model's sizes do not
    /// match).
    #[error("isochronous bound: {0}; the bound needs a polynomial nominal closed loop")]
    ClosedLoop(#[from] ClosedLoopError),
    /// The nominal closed-loop field is identically zero.
    #[error("isochronous bound: the nominal closed-loop field is identically zero")]
    ZeroField,
    /// The nominal closed-loop field is constant: it has no homogeneity degree.
    #[error("isochronous bound: the nominal closed-loop field is constant: it has no homogeneity degree")]
    ConstantField,
    /// The linear program for the coefficients failed.
    #[error("isochronous bound: the linear program for the coefficients failed: {0}")]
    Lp(#[from] LpError),
}

/// The isochronous lower bound of the nominal event time, precomputed for one model and
/// rule. See the module documentation.
///
/// # Example
///
/// ```
/// use selftrig::strategy::isochronous::{Isochronous, IsochronousSettings, Rule};
///
/// let text = selftrig::examples::example("rigid-body").unwrap();
/// let model = selftrig::scenario::from_str(text, "rigid-body.toml").unwrap().model;
/// let settings = IsochronousSettings { p: 3, ..Default::default() };
/// let iso = Isochronous::new(&model, Rule::Relative { c: 0.079 }, &settings).unwrap();
/// assert_eq!(iso.alpha(), 2.0); // x3' = eta x1 x2 with u1, u2 cubic: degree 3 = alpha + 1
/// let h = iso.interval(&[1.0, 2.0, 3.0]);
/// assert!(h > 0.0 && h < 0.02, "{h}");
/// ```
#[derive(Debug, Clone)]
pub struct Isochronous {
    n: usize,
    p: usize,
    has_w: bool,
    alpha: i32,
    d: Vec<f64>,
    dc: f64,
    /// `L^i phi` at `e = 0`, over `[x | w]`, `i < p`.
    programs: Vec<Program>,
    sources: Vec<String>,
    stay: f64,
    max_interval: f64,
    margin: f64,
    rate: [f64; 2],
    solver: FirstZero,
}

impl Isochronous {
    /// Precomputes the bound for `model` (nominal parameters, no disturbance, input held).
    pub fn new(model: &Model, rule: Rule, settings: &IsochronousSettings) -> Result<Self, IsoError> {
        check_settings(rule, settings)?;
        let p = settings.p;
        let ext = Extended::new(model, rule, p)?;
        let (programs, sources) = ext.programs(model, p);
        let mut polys = ext.lie.clone();
        polys.push(ext.rate.clone());
        let (n, has_w, alpha) = (ext.n, ext.has_w, ext.alpha);
        let fitter = Fitter { n, p, has_w, alpha, rule, shell: settings.shell, fast: FastPolys::new(&polys) };
        let fit = fitter.fit(settings)?;
        let solver = FirstZero::new(&fit.d, fit.dc, fit.kappa);
        Ok(Isochronous {
            n,
            p,
            has_w,
            alpha,
            d: fit.d,
            dc: fit.dc,
            programs,
            sources,
            stay: fit.stay,
            max_interval: settings.max_interval,
            margin: fit.margin,
            rate: fit.rate,
            solver,
        })
    }

    /// A lower bound of the nominal event time from the sample `x_k`, capped by
    /// `max_interval`; 0 when the rule already holds at `x_k` (or `x_k` is not finite).
    ///
    /// # Panics
    ///
    /// If `xk.len()` is not the number of states.
    pub fn interval(&self, xk: &[f64]) -> f64 {
        assert_eq!(xk.len(), self.n, "Isochronous::interval: {} states given, {} expected", xk.len(), self.n);
        let r2: f64 = xk.iter().map(|v| v * v).sum();
        let lam2 = if self.has_w { r2 + 1.0 } else { r2 };
        if !lam2.is_finite() {
            return 0.0;
        }
        if lam2 == 0.0 {
            return self.max_interval;
        }
        let lam = lam2.sqrt();
        let mut stack = [0.0f64; 32];
        let mut heap = Vec::new();
        let pt: &mut [f64] = if self.n < 32 {
            &mut stack[..self.n + 1]
        } else {
            heap.resize(self.n + 1, 0.0);
            &mut heap
        };
        for (q, v) in pt.iter_mut().zip(xk) {
            *q = v / lam;
        }
        pt[self.n] = if self.has_w { 1.0 / lam } else { 0.0 };
        let mut psi = [0.0f64; MAXM];
        for (i, prog) in self.programs.iter().enumerate() {
            let v = prog.eval(pt);
            psi[i] = if i == 0 { v } else { v.max(0.0) };
        }
        if psi[..self.p].iter().any(|v| !v.is_finite()) || psi[0] >= 0.0 {
            return 0.0;
        }
        // (B): the first zero of psi_0 at the normalised sample, capped by T_s of (S).
        let lam_a = lam.powi(self.alpha);
        let cap = (self.max_interval * lam_a).min(self.stay);
        let t = self.solver.first_zero(&psi[..self.p], cap);
        ((t / lam_a) * (1.0 - 1e-12)).min(self.max_interval)
    }

    /// The coefficients `(d_0 .. d_{p-1}, d_c)` of the comparison inequality
    /// `L^p phi <= sum d_i L^i phi + d_c`, valid at radius 1 (`d_c` includes the margin; the
    /// LP enforces the radius-scaled form on the whole shell, see the module documentation).
    pub fn coefficients(&self) -> (&[f64], f64) {
        (&self.d, self.dc)
    }

    /// The homogeneity degree `alpha` of the (homogenised) extended closed loop.
    pub fn alpha(&self) -> f64 {
        self.alpha as f64
    }

    /// The order `p`.
    pub fn order(&self) -> usize {
        self.p
    }

    /// Whether a homogenising variable `w` was added.
    pub fn homogenised(&self) -> bool {
        self.has_w
    }

    /// The time (in the normalised coordinates) during which a trajectory started on the unit
    /// sphere is guaranteed to stay in the shell where the inequality was enforced.
    pub fn stay_time(&self) -> f64 {
        self.stay
    }

    /// The margin added to `d_c` after the check of the inequality on fresh samples.
    pub fn margin(&self) -> f64 {
        self.margin
    }

    /// Bounds `[m_lo, m_hi]` of the radial rate `g` (see the module documentation).
    pub fn radial_rate(&self) -> [f64; 2] {
        self.rate
    }

    /// `L^i phi` at `e = 0`, `i < p`, as expressions of the states and `w` (`w = 1` gives
    /// the non-homogenised model).
    pub fn lie_derivatives(&self) -> &[String] {
        &self.sources
    }
}

fn check_settings(rule: Rule, s: &IsochronousSettings) -> Result<(), IsoError> {
    let bad = |key, value: String, requirement| Err(IsoError::Setting { key, value, requirement });
    if !(2..=4).contains(&s.p) {
        return Err(IsoError::Order(s.p));
    }
    if s.sphere_points < 50 {
        return bad("sphere_points", s.sphere_points.to_string(), "is below 50");
    }
    if !(s.max_interval > 0.0 && s.max_interval.is_finite()) {
        return bad("max_interval", s.max_interval.to_string(), "is not positive and finite");
    }
    let [a, b] = s.shell;
    if !(a > 0.0 && a <= 1.0 && b >= 1.0 && b.is_finite() && a < b) {
        return bad("shell", format!("[{a}, {b}]"), "does not satisfy 0 < r_lo <= 1 <= r_hi, r_lo < r_hi");
    }
    match rule {
        Rule::Relative { c } if !(c > 0.0 && c.is_finite()) => bad("c", c.to_string(), "is not positive and finite"),
        Rule::Lebesgue { delta } if !(delta > 0.0 && delta.is_finite()) => bad("delta", delta.to_string(), "is not positive and finite"),
        _ => Ok(()),
    }
}
