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
//! # 1. The extended system
//!
//! With `e = x_k - x` the held loop is `xdot = f(x, kappa(x + e))`, `edot = -xdot`. The code
//! works in the equivalent coordinates `(x, y, w)`, `y = x + e = x_k`, because `y` is constant
//! along the flow: `xdot = f(x, kappa(y))`, `ydot = 0`, `wdot = 0`. The event function is
//! `phi = |e|^2 - c^2 |x|^2` (relative rule) or `|e|^2 - delta^2 w^2` (Lebesgue rule);
//! `phi < 0` at `t_k` and the event fires when `phi` reaches 0.
//!
//! The model's source strings are parsed again and expanded into polynomials: numbers,
//! variables, `+ - *`, integer powers `0..=64`, division by a constant and functions of
//! constants (`cos(0.1)`, `sqrt(k)` with `k` a parameter) are accepted; anything else is an
//! [`IsoError::NotPolynomial`] naming the expression and the offending part. Parameters take
//! their nominal values, disturbances 0, inputs the control law at `y`.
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
//! `psi' = A psi`, `psi = (psi_0, .., psi_{p-1}, psi_c)`, `A` companion-type: `psi_i' =
//! psi_{i+1}`, `psi_{p-1}' = sum d_i psi_i + d_c psi_c`, `psi_c' = 0`, started from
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
//! `l^(-alpha) min(T_psi, T_s, max_interval l^alpha)`, rounded down.
//!
//! # 3. Staying in the shell
//!
//! `d|z|/dt = z.F(z)/|z| = |z|^(alpha+1) g(z/|z|)` with `g(z) = (x - e).f`. With `m_lo <= g <=
//! m_hi` on the unit sphere part of `Omega` ([`Isochronous::radial_rate`]), comparison for
//! `|z|^(-alpha)` gives `T_s = min((1 - r_hi^(-alpha)) / (alpha m_hi), (r_lo^(-alpha) - 1) /
//! (alpha |m_lo|))` (`ln r_hi / m_hi` and `ln(1/r_lo) / |m_lo|` for `alpha = 0`; infinite for
//! a sign that does not occur). The default shell `[0.5, 2]` gives `T_s = 0.77` (normalised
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

use std::collections::btree_map::Entry;
use std::collections::BTreeMap;
use std::f64::consts::PI;

use selftrig_expr::{parse, Ast, BinOp, Program};

use crate::model::Model;
use crate::sampling::{gaussian, SplitMix64};

// ============================================================================ public API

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
    #[error("isochronous bound: invalid `{key}`: {reason}")]
    Setting {
        /// The setting.
        key: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// A model expression that does not parse, or a model whose sizes do not match.
    #[error("isochronous bound: {what} `{expr}`: {message}")]
    Model {
        /// Which expression (`dynamics[0]`, `controller[1]`).
        what: String,
        /// Its source.
        expr: String,
        /// The problem.
        message: String,
    },
    /// A model expression that is not a polynomial of the states.
    #[error("isochronous bound: {what} `{expr}` is not polynomial ({reason}); the bound needs a polynomial nominal closed loop")]
    NotPolynomial {
        /// Which expression (`dynamics[0]`, `controller[1]`).
        what: String,
        /// Its source.
        expr: String,
        /// The offending part.
        reason: String,
    },
    /// A closed loop without a homogeneity degree (identically zero or constant field).
    #[error("isochronous bound: {0}")]
    Degenerate(String),
    /// The linear program for the coefficients failed.
    #[error("isochronous bound: the linear program for the coefficients failed: {0}")]
    Lp(String),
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
        let n = model.states.len();
        let p = settings.p;
        let nv = 2 * n + 1;
        let wv = 2 * n;
        let f = nominal_closed_loop(model)?;
        let mut lo = u32::MAX;
        let mut hi = 0;
        for fi in &f {
            if let Some((a, b)) = fi.degree_range() {
                lo = lo.min(a);
                hi = hi.max(b);
            }
        }
        if lo == u32::MAX {
            return Err(IsoError::Degenerate("the nominal closed-loop field is identically zero".into()));
        }
        if hi == 0 {
            return Err(IsoError::Degenerate(
                "the nominal closed-loop field is constant: it has no homogeneity degree".into(),
            ));
        }
        let has_w = lo != hi || matches!(rule, Rule::Lebesgue { .. });
        let alpha = hi as i32 - 1;
        let fh: Vec<Poly> = f.iter().map(|fi| fi.homogenize(wv, hi)).collect();
        let phi = rule_poly(rule, n);
        let mut lie = vec![phi];
        for i in 0..p {
            let next = lie_derivative(&lie[i], &fh, n);
            lie.push(next);
        }
        // d|z|/dt = |z|^(alpha+1) g(z/|z|), g(z) = (x - e).f = (2x - y).f
        let mut rate = Poly::zero(nv);
        for (i, fi) in fh.iter().enumerate() {
            let lin = Poly::var(nv, i).scale(2.0).sub(&Poly::var(nv, n + i));
            rate = rate.add(&lin.mul(fi));
        }
        // Programs of L^i phi at e = 0 (y = x) over [x | w].
        let mut map: Vec<usize> = (0..n).chain(0..n).collect();
        map.push(n);
        let mut names: Vec<String> = (0..n).map(|i| format!("_x{i}")).collect();
        names.push("_w".into());
        let refs: Vec<&str> = names.iter().map(String::as_str).collect();
        let mut shown: Vec<String> = model.states.clone();
        let taken = |name: &str| model.field_variables().iter().any(|s| s == name);
        shown.push(if taken("w") { "w_hom".into() } else { "w".into() });
        let mut programs = Vec::new();
        let mut sources = Vec::new();
        for li in lie.iter().take(p) {
            let r = li.map_vars(n + 1, &map);
            let prog = r.to_ast(&names).compile(&refs).map_err(|e| IsoError::Degenerate(format!("internal: {e}")))?;
            programs.push(prog);
            sources.push(r.text(&shown));
        }
        let mut polys = lie.clone();
        polys.push(rate);
        let fast = FastPolys::new(&polys);
        let design = Design { n, p, has_w, alpha, rule, shell: settings.shell, fast };
        let fit = design.fit(settings)?;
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
    if !(2..=4).contains(&s.p) {
        return Err(IsoError::Order(s.p));
    }
    if s.sphere_points < 50 {
        return Err(IsoError::Setting { key: "sphere_points", reason: format!("{} is below 50", s.sphere_points) });
    }
    if !(s.max_interval > 0.0 && s.max_interval.is_finite()) {
        return Err(IsoError::Setting {
            key: "max_interval",
            reason: format!("{} is not positive and finite", s.max_interval),
        });
    }
    let [a, b] = s.shell;
    if !(a > 0.0 && a <= 1.0 && b >= 1.0 && b.is_finite() && a < b) {
        return Err(IsoError::Setting {
            key: "shell",
            reason: format!("[{a}, {b}] does not satisfy 0 < r_lo <= 1 <= r_hi, r_lo < r_hi"),
        });
    }
    match rule {
        Rule::Relative { c } if !(c > 0.0 && c.is_finite()) => {
            Err(IsoError::Setting { key: "c", reason: format!("{c} is not positive and finite") })
        }
        Rule::Lebesgue { delta } if !(delta > 0.0 && delta.is_finite()) => {
            Err(IsoError::Setting { key: "delta", reason: format!("{delta} is not positive and finite") })
        }
        _ => Ok(()),
    }
}

// ============================================================================ polynomials

/// Coefficients whose sum cancels to within this relative amount are dropped.
const CANCEL: f64 = 1e-12;

/// A sparse multivariate polynomial with `f64` coefficients.
#[derive(Clone, Debug, PartialEq)]
struct Poly {
    nv: usize,
    terms: BTreeMap<Vec<u16>, f64>,
}

impl Poly {
    fn zero(nv: usize) -> Poly {
        Poly { nv, terms: BTreeMap::new() }
    }
    fn constant(nv: usize, c: f64) -> Poly {
        let mut p = Poly::zero(nv);
        p.add_term(vec![0; nv], c);
        p
    }
    fn var(nv: usize, i: usize) -> Poly {
        let mut e = vec![0; nv];
        e[i] = 1;
        let mut p = Poly::zero(nv);
        p.add_term(e, 1.0);
        p
    }
    fn add_term(&mut self, e: Vec<u16>, c: f64) {
        if c == 0.0 {
            return;
        }
        match self.terms.entry(e) {
            Entry::Vacant(v) => {
                v.insert(c);
            }
            Entry::Occupied(mut o) => {
                let old = *o.get();
                let s = old + c;
                if s.abs() <= CANCEL * old.abs().max(c.abs()) {
                    o.remove();
                } else {
                    *o.get_mut() = s;
                }
            }
        }
    }
    fn as_constant(&self) -> Option<f64> {
        match self.terms.len() {
            0 => Some(0.0),
            1 => {
                let (e, c) = self.terms.iter().next().expect("one term");
                e.iter().all(|&k| k == 0).then_some(*c)
            }
            _ => None,
        }
    }
    fn add(&self, o: &Poly) -> Poly {
        let mut r = self.clone();
        for (e, c) in &o.terms {
            r.add_term(e.clone(), *c);
        }
        r
    }
    fn sub(&self, o: &Poly) -> Poly {
        self.add(&o.scale(-1.0))
    }
    fn scale(&self, k: f64) -> Poly {
        let mut r = Poly::zero(self.nv);
        for (e, c) in &self.terms {
            r.add_term(e.clone(), c * k);
        }
        r
    }
    fn div_const(&self, k: f64) -> Poly {
        let mut r = Poly::zero(self.nv);
        for (e, c) in &self.terms {
            r.add_term(e.clone(), c / k);
        }
        r
    }
    fn mul(&self, o: &Poly) -> Poly {
        let mut r = Poly::zero(self.nv);
        for (ea, ca) in &self.terms {
            for (eb, cb) in &o.terms {
                let e: Vec<u16> = ea.iter().zip(eb).map(|(a, b)| a + b).collect();
                r.add_term(e, ca * cb);
            }
        }
        r
    }
    fn powi(&self, mut k: u32) -> Poly {
        let mut r = Poly::constant(self.nv, 1.0);
        let mut b = self.clone();
        while k > 0 {
            if k & 1 == 1 {
                r = r.mul(&b);
            }
            k >>= 1;
            if k > 0 {
                b = b.mul(&b);
            }
        }
        r
    }
    fn deriv(&self, i: usize) -> Poly {
        let mut r = Poly::zero(self.nv);
        for (e, c) in &self.terms {
            if e[i] > 0 {
                let mut e2 = e.clone();
                e2[i] -= 1;
                r.add_term(e2, c * f64::from(e[i]));
            }
        }
        r
    }
    /// `(lowest, highest)` total degree, `None` for the zero polynomial.
    fn degree_range(&self) -> Option<(u32, u32)> {
        let degs = self.terms.keys().map(|e| e.iter().map(|&k| u32::from(k)).sum::<u32>());
        degs.fold(None, |acc, d| match acc {
            None => Some((d, d)),
            Some((a, b)) => Some((a.min(d), b.max(d))),
        })
    }
    /// Multiplies every monomial by the power of variable `w` that makes its degree `deg`.
    fn homogenize(&self, w: usize, deg: u32) -> Poly {
        let mut r = Poly::zero(self.nv);
        for (e, c) in &self.terms {
            let d: u32 = e.iter().map(|&k| u32::from(k)).sum();
            let mut e2 = e.clone();
            e2[w] += (deg - d) as u16;
            r.add_term(e2, *c);
        }
        r
    }
    /// The polynomial in `nv` variables where variable `i` becomes variable `map[i]`.
    fn map_vars(&self, nv: usize, map: &[usize]) -> Poly {
        let mut r = Poly::zero(nv);
        for (e, c) in &self.terms {
            let mut e2 = vec![0u16; nv];
            for (i, &k) in e.iter().enumerate() {
                e2[map[i]] += k;
            }
            r.add_term(e2, *c);
        }
        r
    }
    #[cfg(test)]
    fn eval(&self, z: &[f64]) -> f64 {
        self.terms.iter().map(|(e, c)| c * e.iter().zip(z).map(|(&k, v)| v.powi(i32::from(k))).product::<f64>()).sum()
    }
    /// The monomial `c x^e` as an expression.
    fn monomial(e: &[u16], c: f64, names: &[String]) -> Ast {
        let mut m = if c == 1.0 && e.iter().any(|&k| k > 0) { None } else { Some(Ast::Num(c)) };
        for (i, &k) in e.iter().enumerate() {
            if k == 0 {
                continue;
            }
            let v = Ast::var(names[i].clone());
            let f = if k == 1 { v } else { Ast::binary(BinOp::Pow, v, Ast::Num(f64::from(k))) };
            m = Some(match m {
                None => f,
                Some(a) => Ast::binary(BinOp::Mul, a, f),
            });
        }
        m.expect("a monomial has a factor")
    }

    /// The polynomial as an expression (a balanced sum of monomials, so that the recursive
    /// tree algorithms stay shallow).
    fn to_ast(&self, names: &[String]) -> Ast {
        let monos: Vec<Ast> = self.terms.iter().map(|(e, c)| Poly::monomial(e, *c, names)).collect();
        fn balanced(v: &[Ast]) -> Ast {
            match v.len() {
                0 => Ast::Num(0.0),
                1 => v[0].clone(),
                k => Ast::binary(BinOp::Add, balanced(&v[..k / 2]), balanced(&v[k / 2..])),
            }
        }
        balanced(&monos)
    }

    /// The polynomial as text, highest degrees first: `2*x1^2 - 0.5*x1*w`.
    fn text(&self, names: &[String]) -> String {
        let mut terms: Vec<(&Vec<u16>, &f64)> = self.terms.iter().collect();
        terms.sort_by_key(|(e, _)| std::cmp::Reverse(e.iter().map(|&k| u32::from(k)).sum::<u32>()));
        let mut out = String::new();
        for (e, c) in terms {
            let m = Poly::monomial(e, *c, names).to_string();
            match (out.is_empty(), m.strip_prefix('-')) {
                (true, _) => out = m,
                (false, Some(rest)) => {
                    out.push_str(" - ");
                    out.push_str(rest);
                }
                (false, None) => {
                    out.push_str(" + ");
                    out.push_str(&m);
                }
            }
        }
        if out.is_empty() {
            out.push('0');
        }
        out
    }
}

/// An expression as a polynomial; `lookup` resolves identifiers.
fn ast_to_poly(a: &Ast, nv: usize, lookup: &dyn Fn(&str) -> Option<Poly>) -> Result<Poly, String> {
    match a {
        Ast::Num(v) => Ok(Poly::constant(nv, *v)),
        Ast::Var { name, .. } => match lookup(name) {
            Some(p) => Ok(p),
            None if name == "pi" => Ok(Poly::constant(nv, PI)),
            None => Err(format!("unknown variable `{name}`")),
        },
        Ast::Neg(x) => Ok(ast_to_poly(x, nv, lookup)?.scale(-1.0)),
        Ast::Binary { op, lhs, rhs } => {
            let l = ast_to_poly(lhs, nv, lookup)?;
            let r = ast_to_poly(rhs, nv, lookup)?;
            match op {
                BinOp::Add => Ok(l.add(&r)),
                BinOp::Sub => Ok(l.sub(&r)),
                BinOp::Mul => Ok(l.mul(&r)),
                BinOp::Div => match r.as_constant() {
                    Some(c) if c != 0.0 && c.is_finite() => Ok(l.div_const(c)),
                    Some(_) => Err(format!("`{a}` divides by zero")),
                    None => Err(format!("`{a}` divides by `{rhs}`, which depends on the state")),
                },
                BinOp::Pow => match (l.as_constant(), r.as_constant()) {
                    (Some(b), Some(k)) => Ok(Poly::constant(nv, b.powf(k))),
                    (None, Some(k)) if k >= 0.0 && k.fract() == 0.0 && k <= 64.0 => Ok(l.powi(k as u32)),
                    (None, Some(k)) => Err(format!("`{a}` has the exponent {k}, not an integer in 0..=64")),
                    (_, None) => Err(format!("`{a}` has the exponent `{rhs}`, which depends on the state")),
                },
            }
        }
        Ast::Call { func, args, pos } => {
            let mut vals = Vec::new();
            for x in args {
                match ast_to_poly(x, nv, lookup)?.as_constant() {
                    Some(v) => vals.push(Ast::Num(v)),
                    None => return Err(format!("`{a}` applies `{}` to the state", func.name())),
                }
            }
            let call = Ast::Call { func: *func, args: vals, pos: *pos };
            let prog = call.compile(&[]).map_err(|e| format!("`{a}`: {e}"))?;
            Ok(Poly::constant(nv, prog.eval(&[])))
        }
    }
}

/// The nominal closed loop `f(x, kappa(x_k))` over `(x, y = x_k, w)` (not homogenised):
/// parameters at their nominal values, disturbances 0, input held at `kappa(y)`.
fn nominal_closed_loop(model: &Model) -> Result<Vec<Poly>, IsoError> {
    let n = model.states.len();
    let nv = 2 * n + 1;
    if model.dynamics_src.len() != n || model.controller_src.len() != model.inputs.len() {
        return Err(IsoError::Model {
            what: "model".into(),
            expr: String::new(),
            message: format!(
                "{} states, {} dynamics, {} inputs, {} control laws",
                n,
                model.dynamics_src.len(),
                model.inputs.len(),
                model.controller_src.len()
            ),
        });
    }
    let param = |name: &str| model.parameters.iter().find(|p| p.name == name).map(|p| Poly::constant(nv, p.nominal));
    let state = |name: &str| model.states.iter().position(|s| s == name);
    let convert = |what: String, src: &str, lookup: &dyn Fn(&str) -> Option<Poly>| -> Result<Poly, IsoError> {
        let ast =
            parse(src).map_err(|e| IsoError::Model { what: what.clone(), expr: src.into(), message: e.to_string() })?;
        ast_to_poly(&ast, nv, lookup).map_err(|reason| IsoError::NotPolynomial { what, expr: src.into(), reason })
    };
    let mut kappa = Vec::new();
    for (j, src) in model.controller_src.iter().enumerate() {
        let lookup = |name: &str| state(name).map(|i| Poly::var(nv, n + i)).or_else(|| param(name));
        kappa.push(convert(format!("controller[{j}]"), src, &lookup)?);
    }
    let mut f = Vec::new();
    for (i, src) in model.dynamics_src.iter().enumerate() {
        let lookup = |name: &str| {
            if let Some(k) = state(name) {
                return Some(Poly::var(nv, k));
            }
            if let Some(j) = model.inputs.iter().position(|s| s == name) {
                return Some(kappa[j].clone());
            }
            if model.disturbances.iter().any(|s| s == name) {
                return Some(Poly::zero(nv));
            }
            param(name)
        };
        f.push(convert(format!("dynamics[{i}]"), src, &lookup)?);
    }
    Ok(f)
}

/// `phi` over `(x, y, w)`: `|y - x|^2 - c^2 |x|^2` or `|y - x|^2 - delta^2 w^2`.
fn rule_poly(rule: Rule, n: usize) -> Poly {
    let nv = 2 * n + 1;
    let mut phi = Poly::zero(nv);
    for i in 0..n {
        let e = Poly::var(nv, n + i).sub(&Poly::var(nv, i));
        phi = phi.add(&e.mul(&e));
        if let Rule::Relative { c } = rule {
            phi = phi.sub(&Poly::var(nv, i).powi(2).scale(c * c));
        }
    }
    if let Rule::Lebesgue { delta } = rule {
        phi = phi.sub(&Poly::var(nv, 2 * n).powi(2).scale(delta * delta));
    }
    phi
}

/// `L_F g = sum_i dg/dx_i F_i` (`y = x_k` and `w` are constant along the flow).
fn lie_derivative(g: &Poly, f: &[Poly], n: usize) -> Poly {
    let mut r = Poly::zero(g.nv);
    for (i, fi) in f.iter().enumerate().take(n) {
        let d = g.deriv(i);
        if !d.terms.is_empty() {
            r = r.add(&d.mul(fi));
        }
    }
    r
}

/// Several polynomials flattened for fast evaluation at one point.
#[derive(Clone, Debug)]
struct FastPolys {
    nv: usize,
    maxdeg: usize,
    /// Term range of each polynomial.
    ranges: Vec<(usize, usize)>,
    coef: Vec<f64>,
    /// Factor range of each term.
    fstart: Vec<usize>,
    /// `var * (maxdeg + 1) + exponent`.
    factors: Vec<u32>,
}

impl FastPolys {
    fn new(polys: &[Poly]) -> FastPolys {
        let nv = polys[0].nv;
        let maxdeg = polys.iter().flat_map(|p| p.terms.keys().flatten()).map(|&k| k as usize).max().unwrap_or(0);
        let mut fp =
            FastPolys { nv, maxdeg, ranges: Vec::new(), coef: Vec::new(), fstart: vec![0], factors: Vec::new() };
        for p in polys {
            let start = fp.coef.len();
            for (e, c) in &p.terms {
                fp.coef.push(*c);
                for (v, &k) in e.iter().enumerate() {
                    if k > 0 {
                        fp.factors.push((v * (maxdeg + 1) + k as usize) as u32);
                    }
                }
                fp.fstart.push(fp.factors.len());
            }
            fp.ranges.push((start, fp.coef.len()));
        }
        fp
    }
    fn eval(&self, z: &[f64], pw: &mut Vec<f64>, out: &mut [f64]) {
        let k = self.maxdeg + 1;
        pw.resize(self.nv * k, 0.0);
        for v in 0..self.nv {
            let mut acc = 1.0;
            for j in 0..k {
                pw[v * k + j] = acc;
                acc *= z[v];
            }
        }
        for (o, &(a, b)) in out.iter_mut().zip(&self.ranges) {
            let mut s = 0.0;
            for t in a..b {
                let mut m = self.coef[t];
                for &f in &self.factors[self.fstart[t]..self.fstart[t + 1]] {
                    m *= pw[f as usize];
                }
                s += m;
            }
            *o = s;
        }
    }
}

// ============================================================================ the fit

/// Rounds of the exchange method (violated check points added to the LP).
const ROUNDS: usize = 4;
/// Radii of the LP rows per direction (geometric in the shell, with 1).
const LP_RADII: usize = 5;
/// Radii scanned per direction when maximising the residual.
const CHECK_RADII: usize = 33;
/// Safety factor on the largest violation found by the final check.
const SAFETY: f64 = 1.5;

struct Design {
    n: usize,
    p: usize,
    has_w: bool,
    alpha: i32,
    rule: Rule,
    shell: [f64; 2],
    fast: FastPolys,
}

struct Fit {
    d: Vec<f64>,
    dc: f64,
    kappa: f64,
    stay: f64,
    margin: f64,
    rate: [f64; 2],
}

/// A sampled direction on the unit sphere of `(x, e, w)` and its values
/// `L^0 phi .. L^p phi, g`.
struct Sample {
    z: Vec<f64>,
    vals: Vec<f64>,
    start: bool,
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|a| a * a).sum::<f64>().sqrt()
}

impl Design {
    fn rho(&self, z: &[f64]) -> f64 {
        match self.rule {
            Rule::Relative { c } => c * norm(&z[..self.n]),
            Rule::Lebesgue { delta } => delta * z[2 * self.n].max(0.0),
        }
    }

    /// A direction in the region `{|z| = 1, phi <= 0, w >= 0}`; `mode` 0: `e = 0`, 1: `e` on
    /// the boundary `phi = 0`, 2: `e` uniform inside.
    fn direction(&self, rng: &mut SplitMix64, mode: usize) -> Vec<f64> {
        let n = self.n;
        let mut z = vec![0.0; 2 * n + 1];
        loop {
            for v in z[..n].iter_mut() {
                *v = gaussian(rng);
            }
            z[2 * n] = if self.has_w { gaussian(rng).abs() } else { 0.0 };
            let r = (norm(&z[..n]).powi(2) + z[2 * n] * z[2 * n]).sqrt();
            if r > 1e-9 {
                for v in z[..n].iter_mut() {
                    *v /= r;
                }
                z[2 * n] /= r;
                break;
            }
        }
        let rho = self.rho(&z);
        if mode > 0 && rho > 0.0 {
            let u: Vec<f64> = (0..n).map(|_| gaussian(rng)).collect();
            let un = norm(&u).max(1e-300);
            let scale = if mode == 1 { rho } else { rho * rng.uniform().powf(1.0 / n as f64) };
            for (k, v) in u.iter().enumerate() {
                z[n + k] = v / un * scale;
            }
        }
        let r = norm(&z);
        z.iter_mut().for_each(|v| *v /= r);
        z
    }

    /// Back into the region after a perturbation.
    fn project(&self, z: &mut [f64]) {
        let n = self.n;
        z[2 * n] = if self.has_w { z[2 * n].max(0.0) } else { 0.0 };
        let rho = self.rho(z);
        let en = norm(&z[n..2 * n]);
        if en > rho {
            let k = if en > 0.0 { rho / en } else { 0.0 };
            z[n..2 * n].iter_mut().for_each(|v| *v *= k);
        }
        let r = norm(z);
        if r > 0.0 {
            z.iter_mut().for_each(|v| *v /= r);
        } else {
            z[0] = 1.0;
        }
    }

    /// `L^0 phi .. L^p phi, g` at the direction `z = (x, e, w)`.
    fn values(&self, z: &[f64], pw: &mut Vec<f64>, pt: &mut Vec<f64>, out: &mut [f64]) {
        let n = self.n;
        pt.clear();
        pt.extend_from_slice(&z[..n]);
        pt.extend((0..n).map(|i| z[i] + z[n + i]));
        pt.push(z[2 * n]);
        self.fast.eval(pt, pw, out);
    }

    fn sample(&self, rng: &mut SplitMix64, count: usize) -> Vec<Sample> {
        let (mut pw, mut pt) = (Vec::new(), Vec::new());
        (0..count)
            .map(|j| {
                let mode = j % 3;
                let z = self.direction(rng, mode);
                let mut vals = vec![0.0; self.p + 2];
                self.values(&z, &mut pw, &mut pt, &mut vals);
                Sample { z, vals, start: mode == 0 }
            })
            .collect()
    }

    /// The LP row `(s^2 v_0, s^(2+alpha) v_1, .., 1)` and its right-hand side `s^(2+p alpha) v_p`.
    fn row(&self, vals: &[f64], s: f64) -> (Vec<f64>, f64) {
        let sa = s.powi(self.alpha);
        let mut k = s * s;
        let mut a = Vec::with_capacity(self.p + 1);
        for v in &vals[..self.p] {
            a.push(k * v);
            k *= sa;
        }
        a.push(1.0);
        (a, k * vals[self.p])
    }

    fn residual(&self, vals: &[f64], s: f64, d: &[f64], dc: f64) -> f64 {
        let sa = s.powi(self.alpha);
        let mut k = s * s;
        let mut rhs = 0.0;
        for (v, di) in vals[..self.p].iter().zip(d) {
            rhs += di * k * v;
            k *= sa;
        }
        k * vals[self.p] - rhs - dc
    }

    /// `max over s in the shell` of the residual, and the maximiser.
    fn residual_max(&self, vals: &[f64], d: &[f64], dc: f64) -> (f64, f64) {
        let [a, b] = self.shell;
        let ratio = (b / a).powf(1.0 / (CHECK_RADII - 1) as f64);
        let mut best = (f64::NEG_INFINITY, a);
        let mut best_k = 0;
        for k in 0..CHECK_RADII {
            let s = if k + 1 == CHECK_RADII { b } else { a * ratio.powi(k as i32) };
            let r = self.residual(vals, s, d, dc);
            if r > best.0 || r.is_nan() {
                best = (r, s);
                best_k = k;
            }
        }
        // Golden-section refinement in log s around the best grid point.
        let lo = (a * ratio.powi(best_k as i32 - 1)).max(a).ln();
        let hi = (a * ratio.powi(best_k as i32 + 1)).min(b).ln();
        let g = 0.5 * (5f64.sqrt() - 1.0);
        let (mut l, mut h) = (lo, hi);
        for _ in 0..30 {
            let m1 = h - g * (h - l);
            let m2 = l + g * (h - l);
            if self.residual(vals, m1.exp(), d, dc) > self.residual(vals, m2.exp(), d, dc) {
                h = m2;
            } else {
                l = m1;
            }
        }
        let s = (0.5 * (l + h)).exp();
        let r = self.residual(vals, s, d, dc);
        if r > best.0 {
            best = (r, s);
        }
        best
    }

    /// Local random-search ascent of `obj` from `z`, inside the region.
    fn ascend(&self, z: &[f64], rng: &mut SplitMix64, iters: usize, obj: &dyn Fn(&[f64]) -> f64) -> (Vec<f64>, f64) {
        let mut best = z.to_vec();
        let mut fb = obj(&best);
        let mut sigma = 0.05;
        let mut cand = vec![0.0; z.len()];
        for _ in 0..iters {
            for (c, b) in cand.iter_mut().zip(&best) {
                *c = b + sigma * gaussian(rng);
            }
            self.project(&mut cand);
            let fc = obj(&cand);
            if fc > fb {
                best.copy_from_slice(&cand);
                fb = fc;
                sigma = (sigma * 1.5).min(0.3);
            } else {
                sigma = (sigma * 0.85).max(1e-6);
            }
        }
        (best, fb)
    }

    fn vals_of(&self, z: &[f64]) -> Vec<f64> {
        let (mut pw, mut pt) = (Vec::new(), Vec::new());
        let mut vals = vec![0.0; self.p + 2];
        self.values(z, &mut pw, &mut pt, &mut vals);
        vals
    }

    /// Largest residual over `set` (each maximised over the shell) and over local ascents
    /// from its `starts` worst members; returns the violated points `(vals, s, residual)`.
    fn check(
        &self,
        set: &[Sample],
        d: &[f64],
        dc: f64,
        rng: &mut SplitMix64,
        starts: usize,
    ) -> (f64, Vec<(Vec<f64>, f64, f64)>) {
        let mut scored: Vec<(f64, f64, usize)> = set
            .iter()
            .enumerate()
            .map(|(j, smp)| {
                let (r, s) = self.residual_max(&smp.vals, d, dc);
                (r, s, j)
            })
            .collect();
        scored.sort_by(|a, b| b.0.total_cmp(&a.0));
        let mut worst = scored.first().map_or(f64::NEG_INFINITY, |x| x.0);
        let mut violated: Vec<(Vec<f64>, f64, f64)> =
            scored.iter().filter(|x| x.0 > 0.0).map(|x| (set[x.2].vals.clone(), x.1, x.0)).collect();
        let obj = |z: &[f64]| self.residual_max(&self.vals_of(z), d, dc).0;
        for x in scored.iter().take(starts) {
            let (z, r) = self.ascend(&set[x.2].z, rng, 60, &obj);
            if r > worst {
                worst = r;
            }
            if r > 0.0 {
                let vals = self.vals_of(&z);
                let s = self.residual_max(&vals, d, dc).1;
                violated.push((vals, s, r));
            }
        }
        (worst, violated)
    }

    fn lp_radii(&self) -> Vec<f64> {
        let [a, b] = self.shell;
        let mut r: Vec<f64> =
            (0..LP_RADII).map(|k| (a.ln() + (b / a).ln() * k as f64 / (LP_RADII - 1) as f64).exp()).collect();
        r.push(1.0);
        r.sort_by(f64::total_cmp);
        r.dedup_by(|x, y| (*x - *y).abs() < 1e-12);
        r
    }

    fn fit(&self, settings: &IsochronousSettings) -> Result<Fit, IsoError> {
        let p = self.p;
        let mut rng = SplitMix64(settings.seed);
        let npts = settings.sphere_points;
        let lp_set = self.sample(&mut rng, npts);
        let mut rows = Vec::new();
        let mut rhs = Vec::new();
        for smp in &lp_set {
            for s in self.lp_radii() {
                let (a, r) = self.row(&smp.vals, s);
                rows.push(a);
                rhs.push(r);
            }
        }
        let starts: Vec<&Sample> = lp_set.iter().filter(|s| s.start).collect();
        // Objective: the mean, over the sampled initial states, of the initial value of
        // psi_{p-1}' in the comparison system (see the module documentation).
        let mut obj = vec![0.0; p + 1];
        obj[p] = 1.0;
        for smp in &starts {
            for (i, (o, v)) in obj.iter_mut().zip(&smp.vals[..p]).enumerate() {
                *o += if i == 0 { *v } else { v.max(0.0) } / starts.len() as f64;
            }
        }
        let mut sol = lp_min(&rows, &rhs, &obj)?;
        for _ in 0..ROUNDS {
            let set = self.sample(&mut rng, 2 * npts);
            let (worst, violated) = self.check(&set, &sol[..p], sol[p], &mut rng, 8);
            if worst <= 0.0 {
                break;
            }
            for (vals, s, _) in violated {
                let (a, r) = self.row(&vals, s);
                rows.push(a);
                rhs.push(r);
            }
            sol = lp_min(&rows, &rhs, &obj)?;
        }
        let d: Vec<f64> = sol[..p].iter().map(|&v| if v > 0.0 { v } else { 0.0 }).collect();
        let mut dc = if sol[p] > 0.0 { sol[p] } else { 0.0 };
        // Final check on fresh samples.
        let set = self.sample(&mut rng, 4 * npts);
        let (worst, _) = self.check(&set, &d, dc, &mut rng, 16);
        let scale = set.iter().chain(&lp_set).map(|s| s.vals[p].abs()).fold(0.0, f64::max);
        let margin = SAFETY * worst.max(0.0) + 1e-12 * scale;
        dc += margin;
        // Radial rate g on the unit sphere.
        let g = p + 1;
        let all = || set.iter().chain(&lp_set);
        let mut hi = all().map(|s| s.vals[g]).fold(f64::NEG_INFINITY, f64::max);
        let mut lo = all().map(|s| s.vals[g]).fold(f64::INFINITY, f64::min);
        let mut by: Vec<&Sample> = all().collect();
        by.sort_by(|a, b| b.vals[g].total_cmp(&a.vals[g]));
        let up = |z: &[f64]| self.vals_of(z)[g];
        let down = |z: &[f64]| -self.vals_of(z)[g];
        for smp in by.iter().take(8) {
            hi = hi.max(self.ascend(&smp.z, &mut rng, 60, &up).1);
        }
        for smp in by.iter().rev().take(8) {
            lo = lo.min(-self.ascend(&smp.z, &mut rng, 60, &down).1);
        }
        let spread = 0.1 * hi.abs().max(lo.abs());
        let rate = [lo - spread, hi + spread];
        let stay = stay_time(self.alpha, self.shell, rate);
        let kappa = {
            let m = starts.iter().map(|s| s.vals[0].abs()).sum::<f64>() / starts.len().max(1) as f64;
            if m > 0.0 && m.is_finite() {
                m
            } else {
                1.0
            }
        };
        if !(d.iter().all(|v| v.is_finite()) && dc.is_finite()) {
            return Err(IsoError::Lp("non-finite coefficients".into()));
        }
        Ok(Fit { d, dc, kappa, stay, margin, rate })
    }
}

/// The time a trajectory from `|z| = 1` stays in the shell `[a, b]` when
/// `d|z|/dt = |z|^(alpha+1) g`, `g` in `[lo, hi]`.
fn stay_time(alpha: i32, [a, b]: [f64; 2], [lo, hi]: [f64; 2]) -> f64 {
    let al = f64::from(alpha);
    let up = if hi <= 0.0 {
        f64::INFINITY
    } else if alpha == 0 {
        b.ln() / hi
    } else {
        (1.0 - b.powf(-al)) / (al * hi)
    };
    let down = if lo >= 0.0 {
        f64::INFINITY
    } else if alpha == 0 {
        (1.0 / a).ln() / -lo
    } else {
        (a.powf(-al) - 1.0) / (al * -lo)
    };
    up.min(down)
}

// ============================================================================ linear program

/// Failures of the simplex method.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum LpError {
    Infeasible,
    Unbounded,
    IterationLimit,
}

impl std::fmt::Display for LpError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            LpError::Infeasible => "infeasible",
            LpError::Unbounded => "unbounded",
            LpError::IterationLimit => "iteration limit reached",
        })
    }
}

/// `min g^T d` subject to `H d >= r`, `d >= 0` (`H` given by rows), solved as the dual
/// `max r^T y`, `H^T y <= g`, `y >= 0`, after scaling of the columns and rows of `H`.
fn lp_min(h: &[Vec<f64>], r: &[f64], g: &[f64]) -> Result<Vec<f64>, IsoError> {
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
    let (_, pi) = simplex_max(&a, &b, &c).map_err(|e| IsoError::Lp(e.to_string()))?;
    Ok(pi.iter().zip(&sigma).map(|(v, s)| v / s).collect())
}

/// `max c^T y` subject to `A y <= b`, `y >= 0` (`A` given by its `m` rows, `b` of any sign),
/// by the two-phase tableau simplex method (Dantzig's rule, Bland's rule after a degenerate
/// pivot, which excludes cycling). Returns `y` and the optimal multipliers `pi >= 0` of the
/// constraints, the solution of the dual `min b^T pi`, `A^T pi >= c`, `pi >= 0`.
fn simplex_max(a: &[Vec<f64>], b: &[f64], c: &[f64]) -> Result<(Vec<f64>, Vec<f64>), LpError> {
    const TOL: f64 = 1e-11;
    let m = a.len();
    let k = c.len();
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
    let max_iter = 50 * (m + k) + 1000;
    let pivot = |t: &mut [f64], r: usize, q: usize| {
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
    };
    let run = |t: &mut [f64], basis: &mut [usize], allowed: usize| -> Result<(), LpError> {
        let mut bland = false;
        for _ in 0..max_iter {
            let obj = &t[m * w..m * w + allowed];
            let q = if bland {
                obj.iter().position(|&v| v > TOL)
            } else {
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
            };
            let Some(q) = q else { return Ok(()) };
            let mut best: Option<(usize, f64)> = None;
            for i in 0..m {
                let aiq = t[i * w + q];
                if aiq > TOL {
                    let ratio = t[i * w + ncol].max(0.0) / aiq;
                    let better = match best {
                        None => true,
                        Some((bi, br)) => ratio < br || (ratio == br && basis[i] < basis[bi]),
                    };
                    if better {
                        best = Some((i, ratio));
                    }
                }
            }
            let Some((r, ratio)) = best else { return Err(LpError::Unbounded) };
            bland = ratio <= TOL;
            pivot(t, r, q);
            basis[r] = q;
        }
        Err(LpError::IterationLimit)
    };
    if n_art > 0 {
        // Phase 1: maximise -sum(artificials).
        for i in 0..m {
            if basis[i] >= k + m {
                for j in 0..w {
                    t[m * w + j] += t[i * w + j];
                }
            }
        }
        for j in k + m..ncol {
            t[m * w + j] = 0.0;
        }
        run(&mut t, &mut basis, ncol)?;
        let infeas = t[m * w + ncol];
        let scale = b.iter().fold(1.0f64, |x, v| x.max(v.abs()));
        if infeas > 1e-9 * scale {
            return Err(LpError::Infeasible);
        }
        // Drive basic artificials (at zero) out of the basis.
        for i in 0..m {
            if basis[i] >= k + m {
                if let Some(q) = (0..k + m).find(|&j| t[i * w + j].abs() > 1e-9) {
                    pivot(&mut t, i, q);
                    basis[i] = q;
                }
            }
        }
    }
    // Phase 2.
    let cost = |j: usize| if j < k { c[j] } else { 0.0 };
    for j in 0..w {
        let mut r = if j < ncol { cost(j) } else { 0.0 };
        for i in 0..m {
            r -= cost(basis[i]) * t[i * w + j];
        }
        t[m * w + j] = r;
    }
    run(&mut t, &mut basis, k + m)?;
    let mut y = vec![0.0; k];
    for i in 0..m {
        if basis[i] < k {
            y[basis[i]] = t[i * w + ncol].max(0.0);
        }
    }
    let pi = (0..m).map(|i| (-t[m * w + k + i]).max(0.0)).collect();
    Ok((y, pi))
}

// ============================================================================ first zero

/// Largest comparison system: `p = 4` plus the constant state.
const MAXM: usize = 5;
/// Order of the Taylor enclosure of `psi_0` on a step.
const TAYLOR_Q: usize = 10;
/// Step halvings before the search stops at a zero.
const HALVINGS: usize = 30;
/// Cap on the steps of one search (the result is then the time reached, still a bound).
const MAX_STEPS: usize = 200_000;

type Mat = [[f64; MAXM]; MAXM];

fn mat_vec(a: &Mat, u: &[f64; MAXM], m: usize) -> [f64; MAXM] {
    let mut r = [0.0; MAXM];
    for i in 0..m {
        let mut s = 0.0;
        for j in 0..m {
            s += a[i][j] * u[j];
        }
        r[i] = s;
    }
    r
}

/// The first zero of `psi_0` for `psi' = A psi`, `A` the companion-type matrix of the
/// comparison system, in time units `theta` and with the constant state scaled to `kappa`.
#[derive(Debug, Clone)]
struct FirstZero {
    m: usize,
    theta: f64,
    kappa: f64,
    norm: f64,
    h: f64,
    /// `exp(a h 2^-k)`, `k = 0..=HALVINGS`.
    steps: Vec<Mat>,
    /// `e_0^T a^j`, `j < TAYLOR_Q`.
    rows: [[f64; MAXM]; TAYLOR_Q],
}

impl FirstZero {
    fn new(d: &[f64], dc: f64, kappa: f64) -> FirstZero {
        let p = d.len();
        let m = p + 1;
        let mut omega = 0.0f64;
        for (i, &di) in d.iter().enumerate() {
            omega = omega.max(di.powf(1.0 / (p - i) as f64));
        }
        omega = omega.max((dc / kappa).powf(1.0 / p as f64));
        let theta = if omega > 0.0 && omega.is_finite() { 1.0 / omega } else { 1.0 };
        let mut a: Mat = [[0.0; MAXM]; MAXM];
        for (i, row) in a.iter_mut().enumerate().take(p - 1) {
            row[i + 1] = 1.0;
        }
        for (i, &di) in d.iter().enumerate() {
            a[p - 1][i] = di * theta.powi((p - i) as i32);
        }
        a[p - 1][p] = theta.powi(p as i32) * dc / kappa;
        let norm = a.iter().take(m).map(|r| r.iter().take(m).map(|v| v.abs()).sum::<f64>()).fold(0.0, f64::max);
        let h = 0.5 / norm;
        let steps = (0..=HALVINGS).map(|k| expm(&a, m, h * 0.5f64.powi(k as i32))).collect();
        let mut rows = [[0.0; MAXM]; TAYLOR_Q];
        rows[0][0] = 1.0;
        for j in 1..TAYLOR_Q {
            for c in 0..m {
                rows[j][c] = (0..m).map(|l| rows[j - 1][l] * a[l][c]).sum();
            }
        }
        FirstZero { m, theta, kappa, norm, h, steps, rows }
    }

    /// Whether `psi_0 < 0` is certain on `[0, len]` from the scaled state `u`.
    fn certify(&self, u: &[f64; MAXM], len: f64) -> bool {
        let m = self.m;
        let unorm = u[..m].iter().fold(0.0f64, |x, v| x.max(v.abs()));
        let mut upper = 0.0;
        let mut mag = 0.0;
        let mut lp = 1.0;
        for (j, row) in self.rows.iter().enumerate() {
            let cj: f64 = (0..m).map(|l| row[l] * u[l]).sum();
            let term = cj * lp;
            upper += if j == 0 { term } else { term.max(0.0) };
            mag += term.abs();
            lp *= len / (j + 1) as f64;
        }
        let nl = self.norm * len;
        let rem = unorm * self.norm.powi(TAYLOR_Q as i32) * lp * nl.exp();
        upper + rem + 1e-10 * (mag + unorm) < 0.0
    }

    /// A lower bound of the first zero of `psi_0` (unscaled time), or `cap` if there is
    /// none before `cap`. `psi` holds `psi_0 .. psi_{p-1}` at time 0, `psi_0 < 0`.
    fn first_zero(&self, psi: &[f64], cap: f64) -> f64 {
        let m = self.m;
        let p = m - 1;
        let mut u = [0.0; MAXM];
        let mut th = 1.0;
        for i in 0..p {
            u[i] = psi[i] * th;
            th *= self.theta;
        }
        u[p] = self.kappa;
        let cap_tau = cap / self.theta;
        let mut t = 0.0;
        let mut k = 0usize;
        let mut steps = 0;
        while t < cap_tau && steps < MAX_STEPS {
            steps += 1;
            let len = self.h * 0.5f64.powi(k as i32);
            if t + len >= cap_tau {
                let rest = cap_tau - t;
                if self.certify(&u, rest) {
                    return cap;
                }
                if k == HALVINGS {
                    break;
                }
                k += 1;
                continue;
            }
            if self.certify(&u, len) {
                u = mat_vec(&self.steps[k], &u, m);
                t += len;
                k = k.saturating_sub(1);
            } else if k == HALVINGS {
                break;
            } else {
                k += 1;
            }
        }
        (t * self.theta * (1.0 - 1e-12)).min(cap)
    }
}

/// `exp(a s)` by its Taylor series (`|a s| <= 1/2` here).
fn expm(a: &Mat, m: usize, s: f64) -> Mat {
    let mut r: Mat = [[0.0; MAXM]; MAXM];
    for j in 0..m {
        let mut e = [0.0; MAXM];
        e[j] = 1.0;
        let col = expm_vec(a, m, s, &e);
        for i in 0..m {
            r[i][j] = col[i];
        }
    }
    r
}

/// `exp(a s) u` by its Taylor series.
fn expm_vec(a: &Mat, m: usize, s: f64, u: &[f64; MAXM]) -> [f64; MAXM] {
    let mut acc = *u;
    let mut term = *u;
    let un = u[..m].iter().fold(0.0f64, |x, v| x.max(v.abs()));
    for j in 1..60 {
        let next = mat_vec(a, &term, m);
        for i in 0..m {
            term[i] = next[i] * s / j as f64;
            acc[i] += term[i];
        }
        let tn = term[..m].iter().fold(0.0f64, |x, v| x.max(v.abs()));
        if tn <= 1e-18 * un || tn == 0.0 {
            break;
        }
    }
    acc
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
        let err = lp_min(&[vec![1.0, 0.0]], &[1.0], &[-1.0, 0.0]).unwrap_err();
        assert!(err.to_string().contains("infeasible"), "{err}");
    }

    /// First root of `g` on `(0, tmax]` by a fine scan and bisection.
    fn root(g: impl Fn(f64) -> f64, tmax: f64) -> Option<f64> {
        let n = 100_000;
        let mut a = 0.0;
        for i in 1..=n {
            let b = tmax * i as f64 / n as f64;
            if g(b) >= 0.0 {
                let (mut lo, mut hi) = (a, b);
                for _ in 0..200 {
                    let m = 0.5 * (lo + hi);
                    if g(m) >= 0.0 {
                        hi = m
                    } else {
                        lo = m
                    }
                }
                return Some(lo);
            }
            a = b;
        }
        None
    }

    #[test]
    fn first_zero_matches_the_closed_form_for_p2() {
        // psi0'' = d0 psi0 + dc, psi0(0) = phi, psi0'(0) = v:
        // psi0 = -dc/d0 + (phi + dc/d0) cosh(k t) + (v/k) sinh(k t), k = sqrt(d0).
        for &(d0, dc, phi, v, kappa) in &[
            (4.0, 1.0, -0.5, 0.8, 0.5),
            (0.25, 3.0, -0.01, 0.0, 0.01),
            (900.0, 50.0, -2e-3, 0.1, 1.0),
            (1e-3, 1e-2, -1.0, 0.0, 1.0),
        ] {
            let k: f64 = f64::sqrt(d0);
            let exact = |t: f64| -dc / d0 + (phi + dc / d0) * (k * t).cosh() + v / k * (k * t).sinh();
            let tz = root(exact, 100.0).unwrap();
            let fz = FirstZero::new(&[d0, 0.0], dc, kappa);
            let b = fz.first_zero(&[phi, v], 1e6);
            assert!(b <= tz && b >= tz * (1.0 - 1e-6), "d0 {d0}: bound {b} vs exact {tz}");
        }
        // No zero when psi0 starts below the equilibrium -dc/d0 and turns down: the cap.
        let fz = FirstZero::new(&[4.0, 0.0], 1.0, 1.0);
        assert_eq!(fz.first_zero(&[-1.0, 0.1], 3.0), 3.0);
        // The cap also applies before a zero.
        let fz = FirstZero::new(&[4.0, 0.0], 1.0, 1.0);
        assert_eq!(fz.first_zero(&[-0.5, 0.3], 0.01), 0.01);
    }

    #[test]
    fn first_zero_matches_polynomials_and_exponentials_for_p3_p4() {
        // All d_i = 0: psi0 is the polynomial phi + v1 t + v2 t^2/2 (+ v3 t^3/6) + dc t^p/p!.
        let fz = FirstZero::new(&[0.0, 0.0, 0.0], 6.0, 1.0);
        let g = |t: f64| -1.0 + 0.5 * t + 0.25 * t * t / 2.0 + 6.0 * t * t * t / 6.0;
        let tz = root(g, 10.0).unwrap();
        let b = fz.first_zero(&[-1.0, 0.5, 0.25], 1e3);
        assert!(b <= tz && b >= tz * (1.0 - 1e-6), "bound {b} vs {tz}");
        // psi0'''' = 16 psi0 (d0 = 16, roots +-2, +-2i), from (phi, 0, 0, 0):
        // psi0 = phi (cosh 2t + cos 2t)/2 never reaches 0; with dc = 16: psi0 + 1 = (phi + 1)(cosh + cos)/2.
        let fz = FirstZero::new(&[16.0, 0.0, 0.0, 0.0], 16.0, 1.0);
        let phi = -0.5;
        let g = |t: f64| -1.0 + (phi + 1.0) * ((2.0 * t).cosh() + (2.0 * t).cos()) / 2.0;
        let tz = root(g, 10.0).unwrap();
        let b = fz.first_zero(&[phi, 0.0, 0.0, 0.0], 1e3);
        assert!(b <= tz && b >= tz * (1.0 - 1e-6), "bound {b} vs {tz}");
        let fz = FirstZero::new(&[16.0, 0.0, 0.0, 0.0], 0.0, 1.0);
        assert_eq!(fz.first_zero(&[phi, 0.0, 0.0, 0.0], 5.0), 5.0);
    }

    fn lookup_xy<'a>(names: &'a [&'a str]) -> impl Fn(&str) -> Option<Poly> + 'a {
        move |s| names.iter().position(|n| *n == s).map(|i| Poly::var(names.len(), i))
    }

    #[test]
    fn polynomials_from_expressions() {
        let names = ["x", "y", "w"];
        let f = lookup_xy(&names);
        let p = ast_to_poly(&parse("(x + 2*y)^2 - x*(x - 1)/4 + cos(0)*pi").unwrap(), 3, &f).unwrap();
        for z in [[0.3f64, -1.2, 0.0], [2.0, 0.5, 7.0]] {
            let [x, y, _] = z;
            let want = (x + 2.0 * y).powi(2) - x * (x - 1.0) / 4.0 + PI;
            assert!(close(p.eval(&z), want, 1e-14));
        }
        assert_eq!(p.degree_range(), Some((0, 2)));
        let h = p.homogenize(2, 2);
        assert_eq!(h.degree_range(), Some((2, 2)));
        assert!(close(h.eval(&[0.3, -1.2, 1.0]), p.eval(&[0.3, -1.2, 0.0]), 1e-14));
        for (src, part) in [
            ("sin(x)", "`sin(x)` applies `sin` to the state"),
            ("x^-1", "exponent -1"),
            ("x/y", "divides by `y`"),
            ("x^y", "exponent `y`"),
            ("x^0.5", "exponent 0.5"),
        ] {
            let err = ast_to_poly(&parse(src).unwrap(), 3, &f).unwrap_err();
            assert!(err.contains(part), "{src}: {err}");
        }
    }

    #[test]
    fn lie_derivatives_agree_with_symbolic_derivatives_of_the_expression_crate() {
        // Rigid body, relative rule, compared with Ast::derivative on the printed polynomials.
        let n = 3;
        let nv = 2 * n + 1;
        let names: Vec<String> = ["x1", "x2", "x3", "y1", "y2", "y3", "w"].iter().map(|s| s.to_string()).collect();
        let refs: Vec<&str> = names.iter().map(String::as_str).collect();
        let f = lookup_xy(&refs);
        let u1 = ast_to_poly(&parse("-y1*y2 - 2*y2*y3 - y1 - y3").unwrap(), nv, &f).unwrap();
        let u2 = ast_to_poly(&parse("2*y1*y2*y3 + 3*y3^2 - y2").unwrap(), nv, &f).unwrap();
        let x3 = ast_to_poly(&parse("x1*x2").unwrap(), nv, &f).unwrap();
        let fh: Vec<Poly> = [u1, u2, x3].iter().map(|p| p.homogenize(6, 3)).collect();
        let phi = rule_poly(Rule::Relative { c: 0.079 }, n);
        let l1 = lie_derivative(&phi, &fh, n);
        let l2 = lie_derivative(&l1, &fh, n);
        let fa: Vec<Ast> = fh.iter().map(|p| p.to_ast(&names)).collect();
        let lie_ast = |g: &Ast| {
            let mut acc = Ast::Num(0.0);
            for (i, fi) in fa.iter().enumerate() {
                acc = Ast::binary(BinOp::Add, acc, Ast::binary(BinOp::Mul, g.derivative(&names[i]), fi.clone()));
            }
            acc.simplify()
        };
        let a1 = lie_ast(&phi.to_ast(&names));
        let a2 = lie_ast(&a1);
        let p1 = a1.compile(&refs).unwrap();
        let p2 = a2.compile(&refs).unwrap();
        let mut rng = SplitMix64(3);
        for _ in 0..50 {
            let z: Vec<f64> = (0..nv).map(|_| 2.0 * rng.uniform() - 1.0).collect();
            assert!(close(l1.eval(&z), p1.eval(&z), 1e-12));
            assert!(close(l2.eval(&z), p2.eval(&z), 1e-11));
        }
        assert_eq!(l2.degree_range(), Some((6, 6)));
        // The fast evaluator agrees.
        let fast = FastPolys::new(&[phi.clone(), l1.clone(), l2.clone()]);
        let (mut pw, mut out) = (Vec::new(), [0.0; 3]);
        let z = [0.1, -0.4, 0.3, 0.2, -0.5, 0.35, 0.6];
        fast.eval(&z, &mut pw, &mut out);
        assert!(
            close(out[0], phi.eval(&z), 1e-14)
                && close(out[1], l1.eval(&z), 1e-14)
                && close(out[2], l2.eval(&z), 1e-14)
        );
    }

    #[test]
    fn stay_time_solves_the_radial_bound() {
        // alpha = 2, g <= 0.5: s^-2 >= 1 - t, s = 2 at t = 3/4.
        assert!(close(stay_time(2, [0.5, 2.0], [-1.0, 0.5]), 0.75, 1e-15));
        // Shrinking: s^-2 <= 1 + 2 t: s = 1/2 at t = 3/2 with g >= -1... the min of both.
        assert!(close(stay_time(2, [0.5, 2.0], [-1.0, 0.0]), 1.5, 1e-15));
        assert!(close(stay_time(0, [0.5, 2.0], [-1.0, 2.0]), 2f64.ln() / 2.0, 1e-15));
        assert_eq!(stay_time(1, [0.5, 2.0], [0.0, 0.0]), f64::INFINITY);
    }
}
