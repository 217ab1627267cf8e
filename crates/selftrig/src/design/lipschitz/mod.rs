//! The Lipschitz constant `L` of the paper's Lemma 1, with a sampled lower estimate and a
//! rigorous (outward-rounded) upper bound.
//!
//! # What is computed
//!
//! Lemma 1 bounds the deviation `g(t) = x_k - x(t)` under sample and hold by
//! `|g(t)| <= (M1 |x_k| + M2 wbar)(e^{L (t - t_k)} - 1)` with
//!
//! ```text
//! L = max over eta in D_eta of  L_{f,u}(eta) * L_{kappa,x},
//! ```
//!
//! where `L_{f,u}` is a Lipschitz constant of `f(eta, x, u, w)` with respect to `u` and
//! `L_{kappa,x}` one of the feedback `kappa` with respect to `x`. Its proof uses them as
//! `|f(eta, x, kappa(x), w) - f(eta, x, kappa(x_k), w)| <= L_{f,u} |kappa(x) - kappa(x_k)|` and
//! `|kappa(x) - kappa(x_k)| <= L_{kappa,x} |x - x_k|` along trajectories in the region. This
//! module takes, on the ball `B_R = {|x| <= R}` (Euclidean norms throughout):
//!
//! - `L_{kappa,x} = sup over x in B_R of ||dkappa/dx (x)||_2` (an `m x n` Jacobian). The
//!   controller uses the **nominal** parameters (it does not know the real plant), so they are
//!   substituted into the control law before differentiating. By the mean value inequality on
//!   the convex ball this is a Lipschitz constant of `kappa` on `B_R`.
//! - `L_{f,u} = sup of ||df/du (x, u, w, eta)||_2` (an `n x m` Jacobian) over `x in B_R`,
//!   `u in U`, `|w_i| <= wbar_i`, `eta in D_eta`, where `U` is the set of inputs the loop can
//!   apply: the interval hull of `kappa(B_R)`. Both `kappa(x_k)` and `kappa(x(s))` lie in `U`,
//!   and `U` is convex (a box), so the mean value inequality applies along the segment between
//!   them.
//! - `L = L_{f,u} * L_{kappa,x}`. Because `kappa` is evaluated with the nominal parameters,
//!   `L_{kappa,x}` does not depend on `eta`, so `max_eta L_{f,u}(eta) L_{kappa,x} =
//!   (sup_{eta,x,u,w} ||df/du||) * (sup_x ||dkappa/dx||)`: the product of the two suprema is
//!   not merely a bound of `L`, it *is* `L` (branching on `eta` per box would give the same
//!   number). The lower estimate is consistent with this: the product of the two sampled
//!   maxima.
//!
//! Jacobians are symbolic derivatives of the model's own source text
//! ([`Model::dynamics_src`], [`Model::controller_src`]) by [`selftrig_expr::Ast::derivative`],
//! compiled over `[states | inputs | disturbances | parameters]` (dynamics) and `[states]`
//! (controller, nominal parameters substituted).
//!
//! # The two estimates
//!
//! Every supremum above (and each end of the range of each `kappa_j` on the ball, for `U`) is
//! computed by the same branch and bound ([`Bound`] records the outcome):
//!
//! - **Lower estimate**: the objective at seeded sample points (the centre, the points
//!   `±R e_i` and `±R/2 e_i` on the axes, random points on the sphere and inside the ball; the
//!   other coordinates at their midpoints, at corners of their boxes, and random with their
//!   endpoints favoured), then a projected coordinate (pattern) search from the best samples,
//!   and later the objective at the centre of every box the branch and bound creates (projected
//!   into the region), with the same search restarted from the centre of the worst box at
//!   `256, 512, 1024, ...` boxes. Every value is attained at a point of the region, so it is a
//!   lower estimate of the supremum (computed in floating point, not rounded). The largest
//!   singular value of a Jacobian at a point is `sqrt(lambda_max(G))` with `G` the Gram matrix
//!   of its smaller side, by cyclic Jacobi to convergence.
//! - **Rigorous upper bound**: the bounding box `[-R, R]^n` (times the boxes of `u`, `w` and
//!   `eta` for `L_{f,u}`) is split into boxes; a box is discarded when it certainly does not
//!   meet the ball (a rounded-down lower bound of the squared distance of its closest point to
//!   the origin exceeds `R^2`). On each box, every Jacobian entry is enclosed by
//!   [`Program::eval_interval`] (outward rounded), which gives an interval matrix `[A]`, and
//!   `max over A in [A] of ||A||_2` is bounded from above as described below. The box with the
//!   largest bound is split in half along its widest side (widths measured relative to the
//!   initial box, only along variables the objective reads), until
//!   `upper - lower <= tol' * lower` or the budget of `max_boxes` boxes is spent. Boxes whose
//!   bound is below the lower estimate are set aside (their bound still counts in `upper`).
//!   The upper bound is the largest bound of all the boxes left, so it is a true bound of the
//!   supremum whatever the stopping reason.
//!
//! The two factors are each driven to the tolerance `tol' = sqrt(1 + tol) - 1`, so that the
//! product `L` reaches `(upper - lower) <= tol * lower` when both converge. The input set `U`
//! is enclosed first: each end of the range of each `kappa_j` over the ball is a maximum found
//! by the same branch and bound (objective `±kappa_j`, bounded on each box by interval
//! evaluation), to within `tol' / 2` of the width of the range attained at the samples; the
//! outer enclosure ([`LipschitzReport::u_hull`]) is the box over which the upper bound of
//! `L_{f,u}` is taken, the attained range ([`LipschitzReport::u_attained`]) the one over which
//! its lower estimate is sampled. Each search (the two norms and the `2 m` ends of the ranges of
//! `kappa`) has its own budget of `max_boxes`.
//!
//! # Numbers
//!
//! The rigid body of the paper (`examples/rigid-body.toml`), ball of radius 5, `eta` in
//! `[1, 8.2]`: `df/du` is the constant `[[1, 0], [0, 1], [0, 0]]`, so `L_{f,u} = 1`, and
//! `42.9122 <= L = L_{kappa,x} <= 43.971` (gap 2.5%, 8,336 boxes, about 40 ms in release), the
//! maximum attained on the sphere near `x = (2.565, 2.666, 3.363)`. The paper's
//! `L = 61.1945` is a valid but 43% looser bound. With `tol = 0.001` the upper bound is
//! 42.940.
//!
//! # The norm of an interval matrix
//!
//! For `[A]` with midpoint `Ac` (an `f64` matrix) and entrywise radius `Rad` (rounded up, so
//! `|A - Ac| <= Rad` entrywise for every `A` in `[A]`), two rigorous bounds are computed and
//! the smaller is used:
//!
//! 1. `||A||_2 <= ||Ac||_2 + ||Rad||_2` (the 2-norm of a nonnegative matrix dominates that of
//!    every matrix it bounds entrywise), with `||Rad||_2 <= min(||Rad||_F,
//!    sqrt(||Rad||_1 ||Rad||_inf))`;
//! 2. `||A||_2^2 = lambda_max(A^T A)` bounded over the interval Gram matrix `[A]^T [A]`.
//!
//! `lambda_max` of a symmetric `k x k` matrix `G` (exact, or any matrix of an interval Gram
//! matrix `[G]`) is bounded by an approximate diagonalisation and Ostrowski's theorem: with `V`
//! the eigenvectors of `mid([G])` computed by Jacobi (any `f64` matrix would do, the bound is
//! only *tight* when `V` is nearly orthogonal and diagonalising), `C = V^T [G] V` and
//! `P = V^T V` are enclosed in interval arithmetic; Gershgorin's theorem gives
//! `lambda_max(V^T G V) <= max_i (C_ii + sum_{j != i} |C_ij|)` and
//! `lambda_min(P) >= min_i (P_ii - sum_{j != i} |P_ij|) =: theta > 0`, and Ostrowski's theorem
//! (`lambda_i(S G S^T) = theta_i lambda_i(G)` with `theta_i in [lambda_min(S S^T),
//! lambda_max(S S^T)]`, here `S = V^T`, `G` positive semidefinite) gives
//! `lambda_max(G) <= lambda_max(V^T G V) / theta`. Every operation is
//! [`Interval`] arithmetic with outward rounding, so the result is a true upper bound. For a
//! point matrix the off-diagonal entries of `C` are of the order of the rounding errors, so the
//! bound exceeds `sigma_max(Ac)` by a few ulps; for a box of width `h` it exceeds the true
//! maximum by `O(h)`: the bound converges as boxes shrink. Vectors (`k = 1`) use the interval
//! Euclidean norm directly, which is exact up to rounding.
#![allow(clippy::needless_range_loop)] // index loops mirror the matrix formulas

use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::fmt;

use selftrig_expr::{parse, Ast, ExprError, Interval, Program};

use crate::model::{Disturbances, Model};
use crate::sampling::{gaussian, SplitMix64};

/// Settings of [`lipschitz`].
#[derive(Debug, Clone, PartialEq)]
pub struct LipschitzSettings {
    /// Radius `R` of the ball `|x| <= R` over which the constants hold (positive, finite).
    pub radius: f64,
    /// Relative tolerance on `L`: the search stops when `(upper - lower) <= tol * lower`
    /// (positive, finite; [`LipschitzSettings::new`] uses 0.05).
    pub tol: f64,
    /// Budget of boxes of each branch and bound (default 200,000).
    pub max_boxes: usize,
    /// Number of random sample points of the lower estimates (default 4,000), on top of the
    /// centre, axis points and corners.
    pub samples: usize,
    /// Seed of the SplitMix64 generator of the samples (default 1).
    pub seed: u64,
}

impl LipschitzSettings {
    /// Default settings on the ball of radius `radius`: `tol = 0.05`, `max_boxes = 200_000`,
    /// `samples = 4_000`, `seed = 1`.
    pub fn new(radius: f64) -> Self {
        LipschitzSettings { radius, tol: 0.05, max_boxes: 200_000, samples: 4_000, seed: 1 }
    }
}

/// A supremum bracketed by a lower estimate (attained at a point) and a rigorous upper bound.
///
/// For [`LipschitzReport::l_kx`] the point has only a state; for [`LipschitzReport::l_fu`] it
/// has a state, an input, a disturbance and parameters; for [`LipschitzReport::l`] (the
/// product) the state is that of `l_kx` and the rest that of `l_fu`. The same holds for the
/// worst box.
#[derive(Debug, Clone, PartialEq)]
pub struct Bound {
    /// Lower estimate: a value attained at the point below.
    pub lower: f64,
    /// State `x` (in the ball) where `lower` is attained.
    pub lower_at: Vec<f64>,
    /// Input `u` where it is attained (empty for `l_kx`).
    pub lower_u: Vec<f64>,
    /// Disturbance `w` where it is attained (empty for `l_kx`).
    pub lower_w: Vec<f64>,
    /// Parameters `eta` where it is attained (the nominal values for `l_kx`).
    pub lower_eta: Vec<f64>,
    /// Rigorous upper bound (outward rounded).
    pub upper: f64,
    /// State part of the box with the largest bound when the search stopped.
    pub upper_at: Vec<(f64, f64)>,
    /// Input part of that box (empty for `l_kx`).
    pub upper_u: Vec<(f64, f64)>,
    /// Disturbance part of that box (empty for `l_kx`).
    pub upper_w: Vec<(f64, f64)>,
    /// Parameter part of that box (the nominal values for `l_kx`).
    pub upper_eta: Vec<(f64, f64)>,
    /// Relative gap `(upper - lower) / lower` (0 if `upper == lower`, `inf` if `lower == 0 <
    /// upper`).
    pub gap: f64,
    /// Number of boxes evaluated.
    pub boxes: usize,
    /// Whether `upper - lower <= tol * lower` holds, with `tol` the settings' tolerance for
    /// [`LipschitzReport::l`] and [`LipschitzReport::factor_tol`] for the two factors
    /// (otherwise the box budget ran out, or a bound is infinite).
    pub converged: bool,
}

/// The result of [`lipschitz`].
#[derive(Debug, Clone, PartialEq)]
pub struct LipschitzReport {
    /// `L = max_eta L_{f,u} L_{kappa,x}` (the product of the two factors below).
    pub l: Bound,
    /// `L_{f,u} = sup ||df/du||_2` over the ball, `U`, the disturbance box and `D_eta`.
    pub l_fu: Bound,
    /// `L_{kappa,x} = sup ||dkappa/dx||_2` over the ball (nominal parameters).
    pub l_kx: Bound,
    /// Rigorous enclosure of `U`, the interval hull of `kappa(B_R)`: for each input, an
    /// interval containing `kappa_j(x)` for every `x` in the ball (branch and bound on each end,
    /// interval evaluation over the boxes covering the ball). The upper bound of `L_{f,u}` is
    /// taken over this box.
    pub u_hull: Vec<(f64, f64)>,
    /// For each input, the smallest and largest value of `kappa_j` attained at sampled points
    /// of the ball: an inner estimate of `U`, inside `u_hull`. The lower estimate of `L_{f,u}`
    /// is taken over this box, so that it is attained at inputs the loop can apply.
    pub u_attained: Vec<(f64, f64)>,
    /// Boxes used by the `2 m` range searches of `kappa`.
    pub u_boxes: usize,
    /// Tolerance each factor was driven to: `sqrt(1 + tol) - 1`.
    pub factor_tol: f64,
}

/// Why [`lipschitz`] could not run.
#[derive(Debug, Clone, PartialEq)]
pub enum LipschitzError {
    /// The radius is not positive and finite.
    Radius(f64),
    /// The tolerance is not positive and finite.
    Tolerance(f64),
    /// The model has no inputs: `L_{f,u}` and `L_{kappa,x}` are not defined.
    NoInputs,
    /// A hand-built model whose source lists do not match its names.
    ModelShape {
        /// `"dynamics_src"` or `"controller_src"`.
        what: &'static str,
        /// Expected length (states or inputs).
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// The number of disturbance bounds differs from the number of disturbance channels.
    DisturbanceCount {
        /// Channels of the model.
        expected: usize,
        /// Bounds given.
        got: usize,
    },
    /// A disturbance bound is negative or not finite.
    DisturbanceBound {
        /// Channel name.
        name: String,
        /// The bound given.
        value: f64,
    },
    /// A parameter range is not finite or has `lo > hi`.
    ParameterRange {
        /// Parameter name.
        name: String,
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// An expression (or its derivative) failed to parse or compile.
    Expression {
        /// Which expression.
        what: String,
        /// Its text.
        src: String,
        /// The parser's or compiler's error.
        error: ExprError,
    },
    /// An expression is not finite at a point, or its interval enclosure over a box is empty
    /// (the box lies outside its domain).
    NotEvaluable {
        /// Which expression, with its text.
        what: String,
        /// Where: the point or the box.
        at: String,
    },
}

impl fmt::Display for LipschitzError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LipschitzError::Radius(r) => write!(f, "the radius must be positive and finite, got {r}"),
            LipschitzError::Tolerance(t) => write!(f, "the tolerance must be positive and finite, got {t}"),
            LipschitzError::NoInputs => {
                write!(f, "the model has no inputs: L = L_fu L_kappa,x of Lemma 1 is not defined")
            }
            LipschitzError::ModelShape { what, expected, got } => {
                write!(f, "the model's `{what}` has {got} expression(s), expected {expected}")
            }
            LipschitzError::DisturbanceCount { expected, got } => write!(
                f,
                "{got} disturbance bound(s) given, but the model has {expected} disturbance channel(s)"
            ),
            LipschitzError::DisturbanceBound { name, value } => {
                write!(f, "the bound of disturbance `{name}` must be finite and >= 0, got {value}")
            }
            LipschitzError::ParameterRange { name, lo, hi } => {
                write!(f, "the range [{lo}, {hi}] of parameter `{name}` must be finite with lo <= hi")
            }
            LipschitzError::Expression { what, src, error } => {
                write!(f, "{what} `{src}`: {error}\n{}", error.caret(src))
            }
            LipschitzError::NotEvaluable { what, at } => write!(f, "{what} cannot be evaluated {at}"),
        }
    }
}

impl std::error::Error for LipschitzError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            LipschitzError::Expression { error, .. } => Some(error),
            _ => None,
        }
    }
}

/// The declared bounds `|w_i| <= bound_i` of a disturbance set, in channel order (the second
/// argument of [`lipschitz`]).
pub fn disturbance_bounds(d: &Disturbances) -> Vec<f64> {
    d.channels.iter().map(|c| c.bound).collect()
}

/// `L = max over eta of L_{f,u} L_{kappa,x}` of Lemma 1 on the ball `|x| <= s.radius`, with
/// both factors and the input set `U`; see the [module documentation](self) for the method.
///
/// `disturbance_bounds[i]` bounds `|w_i|`: one bound per disturbance channel of the model (an
/// empty slice for a model without disturbances; [`disturbance_bounds`] reads them from a
/// scenario's [`Disturbances`]). Parameters range over their
/// [`range`](crate::model::Parameter::range).
///
/// ```
/// use selftrig::design::lipschitz::{disturbance_bounds, lipschitz, LipschitzSettings};
///
/// let text = selftrig::examples::example("rigid-body").unwrap();
/// let p = selftrig::scenario::from_str(text, "rigid-body.toml").unwrap();
/// let rep = lipschitz(&p.model, &disturbance_bounds(&p.disturbances), &LipschitzSettings::new(5.0))
///     .unwrap();
/// assert!(rep.l.converged && rep.l.lower <= rep.l.upper && rep.l.gap <= 0.05);
/// assert!(rep.l.upper < 61.1945); // the paper's value is a looser bound
/// ```
///
/// # Errors
///
/// See [`LipschitzError`]: invalid radius or tolerance, no inputs, bounds or ranges that are
/// not usable, expressions that fail to differentiate, or that evaluate to NaN or infinity at
/// a sample point or to an empty enclosure over a box (the message says where).
pub fn lipschitz(
    model: &Model,
    disturbance_bounds: &[f64],
    s: &LipschitzSettings,
) -> Result<LipschitzReport, LipschitzError> {
    if !(s.radius > 0.0 && s.radius.is_finite()) {
        return Err(LipschitzError::Radius(s.radius));
    }
    if !(s.tol > 0.0 && s.tol.is_finite()) {
        return Err(LipschitzError::Tolerance(s.tol));
    }
    let (n, m, nw, np) = (model.states.len(), model.inputs.len(), model.disturbances.len(), model.parameters.len());
    if m == 0 {
        return Err(LipschitzError::NoInputs);
    }
    if model.dynamics_src.len() != n {
        return Err(LipschitzError::ModelShape { what: "dynamics_src", expected: n, got: model.dynamics_src.len() });
    }
    if model.controller_src.len() != m {
        return Err(LipschitzError::ModelShape { what: "controller_src", expected: m, got: model.controller_src.len() });
    }
    if disturbance_bounds.len() != nw {
        return Err(LipschitzError::DisturbanceCount { expected: nw, got: disturbance_bounds.len() });
    }
    for (name, &b) in model.disturbances.iter().zip(disturbance_bounds) {
        if !(b >= 0.0 && b.is_finite()) {
            return Err(LipschitzError::DisturbanceBound { name: name.clone(), value: b });
        }
    }
    for p in &model.parameters {
        let [lo, hi] = p.range;
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            return Err(LipschitzError::ParameterRange { name: p.name.clone(), lo, hi });
        }
    }
    let r = s.radius;
    let factor_tol = factor_tolerance(s.tol);
    let budget = s.max_boxes.max(1);
    let nominal = model.nominal();

    // The controller with nominal parameters, and its Jacobian.
    let states: Vec<&str> = model.states.iter().map(String::as_str).collect();
    let mut kappa = Vec::with_capacity(m);
    let mut kappa_labels = Vec::with_capacity(m);
    let mut dk = Vec::with_capacity(m * n);
    let mut dk_labels = Vec::with_capacity(m * n);
    for (j, src) in model.controller_src.iter().enumerate() {
        let what = format!("control law `{}`", model.inputs[j]);
        let mut ast = parse(src).map_err(|error| expr_err(&what, src, error))?;
        for p in &model.parameters {
            ast = ast.substitute(&p.name, p.nominal);
        }
        let ast = ast.simplify();
        let text = ast.to_string();
        kappa.push(ast.compile(&states).map_err(|error| expr_err(&what, &text, error))?);
        kappa_labels.push(format!("{what} = `{text}` (nominal parameters)"));
        for (i, x) in model.states.iter().enumerate() {
            let d = ast.derivative(x);
            let what = format!("dkappa/dx entry d({})/d({x})", model.inputs[j]);
            dk.push(compile_derivative(&d, &what, &states)?);
            dk_labels.push(format!("{what} = `{d}`"));
            debug_assert_eq!(dk.len(), j * n + i + 1);
        }
    }

    // The plant's Jacobian with respect to the inputs.
    let field_vars = model.field_variables();
    let field_vars: Vec<&str> = field_vars.iter().map(String::as_str).collect();
    let mut df = Vec::with_capacity(n * m);
    let mut df_labels = Vec::with_capacity(n * m);
    for (i, src) in model.dynamics_src.iter().enumerate() {
        let what = format!("dynamics of `{}`", model.states[i]);
        let ast = parse(src).map_err(|error| expr_err(&what, src, error))?;
        for u in &model.inputs {
            let d = ast.derivative(u);
            let what = format!("df/du entry d({}')/d({u})", model.states[i]);
            df.push(compile_derivative(&d, &what, &field_vars)?);
            df_labels.push(format!("{what} = `{d}`"));
        }
    }

    // The ball alone: kappa's ranges and L_{kappa,x}.
    let mut names: Vec<String> = model.states.clone();
    let ball = Domain {
        n,
        radius: r,
        outer: vec![(-r, r); n],
        inner: vec![(-r, r); n],
        names: names.clone(),
    };
    let ball_seeds = ball.seeds(s.samples, s.seed);
    let mut u_hull = Vec::with_capacity(m);
    let mut u_attained = Vec::with_capacity(m);
    let mut u_boxes = 0;
    for (j, p) in kappa.iter().enumerate() {
        // The scale of the absolute tolerance: the attained range at the samples.
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for z in &ball_seeds {
            let v = p.eval(z);
            if !v.is_finite() {
                return Err(LipschitzError::NotEvaluable {
                    what: kappa_labels[j].clone(),
                    at: ball.describe_point(z, "at"),
                });
            }
            lo = lo.min(v);
            hi = hi.max(v);
        }
        // Each end to within half the factor tolerance of the attained width, so that the
        // enclosure is at most `(1 + tol')` times as wide as the attained range.
        let abs_tol = 0.5 * factor_tol * (hi - lo).max(1e-12 * (1.0 + lo.abs().max(hi.abs())));
        let mut ends = [(0.0, 0.0); 2];
        for (e, sign) in [1.0, -1.0].into_iter().enumerate() {
            let obj = Scalar { p, sign, label: &kappa_labels[j] };
            let o = maximise(&ball, &obj, &ball_seeds, 0.0, abs_tol, budget)?;
            u_boxes += o.boxes;
            ends[e] = (o.lower, o.upper);
        }
        // ends[0]: max kappa_j (attained, bound); ends[1]: max -kappa_j.
        u_hull.push((-ends[1].1, ends[0].1));
        u_attained.push((-ends[1].0, ends[0].0));
    }

    let kx_obj = MatrixNorm { rows: m, cols: n, entries: &dk, labels: &dk_labels };
    let okx = maximise(&ball, &kx_obj, &ball_seeds, factor_tol, 0.0, budget)?;

    // The plant: x in the ball, u in U, w in its box, eta in D_eta.
    names.extend(model.inputs.iter().cloned());
    names.extend(model.disturbances.iter().cloned());
    names.extend(model.parameters.iter().map(|p| p.name.clone()));
    let mut outer = vec![(-r, r); n];
    let mut inner = outer.clone();
    outer.extend(u_hull.iter().copied());
    inner.extend(u_attained.iter().copied());
    for &b in disturbance_bounds {
        outer.push((-b, b));
        inner.push((-b, b));
    }
    for p in &model.parameters {
        outer.push((p.range[0], p.range[1]));
        inner.push((p.range[0], p.range[1]));
    }
    let plant = Domain { n, radius: r, outer, inner, names };
    let plant_seeds = plant.seeds(s.samples, s.seed ^ 0x5EED_F00D);
    let fu_obj = MatrixNorm { rows: n, cols: m, entries: &df, labels: &df_labels };
    let ofu = maximise(&plant, &fu_obj, &plant_seeds, factor_tol, 0.0, budget)?;

    // Assemble.
    let nominal_box: Vec<(f64, f64)> = nominal.iter().map(|&v| (v, v)).collect();
    let l_kx = make_bound(&okx, factor_tol, |z| {
        (z.to_vec(), Vec::new(), Vec::new(), nominal.clone())
    }, |b| (b.to_vec(), Vec::new(), Vec::new(), nominal_box.clone()));
    let split = |z: &[f64]| {
        (z[..n].to_vec(), z[n..n + m].to_vec(), z[n + m..n + m + nw].to_vec(), z[n + m + nw..n + m + nw + np].to_vec())
    };
    let split_box = |b: &[(f64, f64)]| {
        (b[..n].to_vec(), b[n..n + m].to_vec(), b[n + m..n + m + nw].to_vec(), b[n + m + nw..n + m + nw + np].to_vec())
    };
    let l_fu = make_bound(&ofu, factor_tol, split, split_box);
    let lower = l_fu.lower * l_kx.lower;
    let upper = (Interval::point(l_fu.upper) * Interval::point(l_kx.upper)).hi;
    let l = Bound {
        lower,
        lower_at: l_kx.lower_at.clone(),
        lower_u: l_fu.lower_u.clone(),
        lower_w: l_fu.lower_w.clone(),
        lower_eta: l_fu.lower_eta.clone(),
        upper,
        upper_at: l_kx.upper_at.clone(),
        upper_u: l_fu.upper_u.clone(),
        upper_w: l_fu.upper_w.clone(),
        upper_eta: l_fu.upper_eta.clone(),
        gap: gap(lower, upper),
        boxes: l_fu.boxes + l_kx.boxes,
        converged: done(upper, lower, s.tol, 0.0),
    };
    Ok(LipschitzReport { l, l_fu, l_kx, u_hull, u_attained, u_boxes, factor_tol })
}

/// `sqrt(1 + tol) - 1`, nudged down so that `(1 + t)^2 <= 1 + tol` in floating point.
fn factor_tolerance(tol: f64) -> f64 {
    let mut t = (1.0 + tol).sqrt() - 1.0;
    while t > 0.0 && (1.0 + t) * (1.0 + t) - 1.0 > tol {
        t *= 1.0 - 1e-12;
    }
    t
}

fn expr_err(what: &str, src: &str, error: ExprError) -> LipschitzError {
    LipschitzError::Expression { what: what.to_string(), src: src.to_string(), error }
}

fn compile_derivative(d: &Ast, what: &str, vars: &[&str]) -> Result<Program, LipschitzError> {
    d.compile(vars).map_err(|error| expr_err(what, &d.to_string(), error))
}

type Parts<T> = (Vec<T>, Vec<T>, Vec<T>, Vec<T>);

fn make_bound(
    o: &Optimum,
    tol: f64,
    point: impl Fn(&[f64]) -> Parts<f64>,
    region: impl Fn(&[(f64, f64)]) -> Parts<(f64, f64)>,
) -> Bound {
    let (lower_at, lower_u, lower_w, lower_eta) = point(&o.arg);
    let (upper_at, upper_u, upper_w, upper_eta) = region(&o.worst);
    Bound {
        lower: o.lower,
        lower_at,
        lower_u,
        lower_w,
        lower_eta,
        upper: o.upper,
        upper_at,
        upper_u,
        upper_w,
        upper_eta,
        gap: gap(o.lower, o.upper),
        boxes: o.boxes,
        converged: done(o.upper, o.lower, tol, 0.0),
    }
}

fn gap(lower: f64, upper: f64) -> f64 {
    if upper == lower {
        0.0
    } else if lower > 0.0 {
        (upper - lower) / lower
    } else {
        f64::INFINITY
    }
}

/// The stopping test `upper - lower <= max(rel * lower, abs)`.
fn done(upper: f64, lower: f64, rel: f64, abs: f64) -> bool {
    upper - lower <= (rel * lower).max(abs)
}

fn fmt_vec(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x:.4}")).collect();
    format!("({})", parts.join(", "))
}

fn fmt_box(v: &[(f64, f64)]) -> String {
    let parts: Vec<String> = v.iter().map(|(a, b)| format!("[{a:.4}, {b:.4}]")).collect();
    parts.join(" x ")
}

impl fmt::Display for Bound {
    /// `lower .. upper (gap, boxes, status)` and where.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{:.6} <= sup <= {:.6} (gap {:.3}%, {} boxes, {})",
            self.lower,
            self.upper,
            100.0 * self.gap,
            self.boxes,
            if self.converged { "converged" } else { "box budget exhausted before the tolerance" }
        )?;
        write!(f, "\n    lower attained at x = {}", fmt_vec(&self.lower_at))?;
        if !self.lower_u.is_empty() {
            write!(f, ", u = {}", fmt_vec(&self.lower_u))?;
        }
        if !self.lower_w.is_empty() {
            write!(f, ", w = {}", fmt_vec(&self.lower_w))?;
        }
        if !self.lower_eta.is_empty() {
            write!(f, ", eta = {}", fmt_vec(&self.lower_eta))?;
        }
        write!(f, "\n    worst box x in {}", fmt_box(&self.upper_at))?;
        if !self.upper_u.is_empty() {
            write!(f, ", u in {}", fmt_box(&self.upper_u))?;
        }
        if !self.upper_w.is_empty() {
            write!(f, ", w in {}", fmt_box(&self.upper_w))?;
        }
        if !self.upper_eta.is_empty() {
            write!(f, ", eta in {}", fmt_box(&self.upper_eta))?;
        }
        Ok(())
    }
}

impl fmt::Display for LipschitzReport {
    /// A few lines: `L`, its two factors, and `U`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "L = L_fu * L_kx: {}", self.l)?;
        writeln!(f, "L_fu (tolerance {:.4}): {}", self.factor_tol, self.l_fu)?;
        writeln!(f, "L_kx (tolerance {:.4}): {}", self.factor_tol, self.l_kx)?;
        write!(
            f,
            "U (hull of kappa over the ball): {} (attained: {}; {} boxes)",
            fmt_box(&self.u_hull),
            fmt_box(&self.u_attained),
            self.u_boxes
        )
    }
}

// ---------------------------------------------------------------- the region

/// The search region: the first `n` coordinates in the ball of radius `radius`, each
/// coordinate in `outer[i]` (boxes) or `inner[i]` (points; inside `outer[i]`).
struct Domain {
    n: usize,
    radius: f64,
    outer: Vec<(f64, f64)>,
    inner: Vec<(f64, f64)>,
    names: Vec<String>,
}

impl Domain {
    fn dim(&self) -> usize {
        self.outer.len()
    }

    /// Clamps `z` into the inner box and its first `n` coordinates into the ball.
    fn project(&self, z: &mut [f64]) {
        for (v, &(lo, hi)) in z.iter_mut().zip(&self.inner) {
            *v = v.clamp(lo, hi);
        }
        let r2 = self.radius * self.radius;
        let mut norm2: f64 = z[..self.n].iter().map(|v| v * v).sum();
        let mut shrink = 1.0;
        while norm2 > r2 {
            let k = self.radius / norm2.sqrt() * shrink;
            for v in &mut z[..self.n] {
                *v *= k;
            }
            norm2 = z[..self.n].iter().map(|v| v * v).sum();
            shrink *= 1.0 - 4.0 * f64::EPSILON;
        }
    }

    /// Whether the box (its first `n` coordinates) may meet the ball: a rounded-down lower
    /// bound of the squared distance of its closest point to the origin is at most the
    /// rounded-up `R^2`. A box for which this is false certainly misses the ball.
    fn meets_ball(&self, b: &[Interval]) -> bool {
        let mut d2 = Interval::point(0.0);
        for iv in &b[..self.n] {
            d2 = d2 + Interval::point(iv.mig()).sqr();
        }
        d2.lo <= Interval::point(self.radius).sqr().hi
    }

    fn describe_point(&self, z: &[f64], prep: &str) -> String {
        let parts: Vec<String> = self.names.iter().zip(z).map(|(n, v)| format!("{n} = {v}")).collect();
        format!("{prep} {}", parts.join(", "))
    }

    fn describe_box(&self, b: &[Interval]) -> String {
        let parts: Vec<String> =
            self.names.iter().zip(b).map(|(n, v)| format!("{n} in [{}, {}]", v.lo, v.hi)).collect();
        format!("on the box {}", parts.join(", "))
    }

    /// Seeded sample points of the region (all inside it).
    fn seeds(&self, count: usize, seed: u64) -> Vec<Vec<f64>> {
        let (n, d, r) = (self.n, self.dim(), self.radius);
        let mut rng = SplitMix64(seed);
        let mid: Vec<f64> = self.inner.iter().map(|&(a, b)| 0.5 * a + 0.5 * b).collect();
        let mut out = Vec::new();
        // Special states: the centre and points on the axes.
        let mut xs: Vec<Vec<f64>> = vec![vec![0.0; n]];
        for i in 0..n {
            for v in [r, -r, 0.5 * r, -0.5 * r] {
                let mut x = vec![0.0; n];
                x[i] = v;
                xs.push(x);
            }
        }
        // Corners of the other coordinates (at most 64 of them).
        let free: Vec<usize> = (n..d).filter(|&i| self.inner[i].0 < self.inner[i].1).take(6).collect();
        let mut others: Vec<Vec<f64>> = vec![mid[n..].to_vec()];
        for c in 0..(1usize << free.len()) {
            let mut o = mid[n..].to_vec();
            for (k, &i) in free.iter().enumerate() {
                o[i - n] = if (c >> k) & 1 == 1 { self.inner[i].1 } else { self.inner[i].0 };
            }
            others.push(o);
        }
        for x in &xs {
            for o in &others {
                let mut z = x.clone();
                z.extend_from_slice(o);
                out.push(z);
            }
        }
        // Random points: half on the sphere, half inside the ball.
        for k in 0..count {
            let mut z = vec![0.0; d];
            if n > 0 {
                let mut g: Vec<f64> = (0..n).map(|_| gaussian(&mut rng)).collect();
                let norm = g.iter().map(|v| v * v).sum::<f64>().sqrt();
                if norm == 0.0 {
                    g[0] = 1.0;
                }
                let norm = norm.max(f64::MIN_POSITIVE);
                let rad = if k % 2 == 0 { r } else { r * rng.uniform().powf(1.0 / n as f64) };
                for i in 0..n {
                    z[i] = rad * g[i] / norm;
                }
            }
            for i in n..d {
                let (a, b) = self.inner[i];
                let t = rng.uniform();
                z[i] = if t < 0.25 {
                    a
                } else if t < 0.5 {
                    b
                } else {
                    a + (b - a) * rng.uniform()
                };
            }
            out.push(z);
        }
        for z in &mut out {
            self.project(z);
        }
        out
    }
}

// ---------------------------------------------------------------- objectives

/// A function maximised by [`maximise`]. Errors carry the index of the failing expression.
trait Objective {
    /// The value at a point (`Err(entry)` if an entry is not finite).
    fn value(&self, z: &[f64]) -> Result<f64, usize>;
    /// A rigorous upper bound on a box (`Err(entry)` if an enclosure is empty).
    fn upper(&self, b: &[Interval]) -> Result<f64, usize>;
    /// Whether the objective reads coordinate `i`.
    fn uses(&self, i: usize) -> bool;
    /// Description of entry `e`.
    fn label(&self, e: usize) -> String;
}

/// `sign * p(z)`.
struct Scalar<'a> {
    p: &'a Program,
    sign: f64,
    label: &'a str,
}

impl Objective for Scalar<'_> {
    fn value(&self, z: &[f64]) -> Result<f64, usize> {
        let v = self.sign * self.p.eval(z);
        if v.is_finite() {
            Ok(v)
        } else {
            Err(0)
        }
    }
    fn upper(&self, b: &[Interval]) -> Result<f64, usize> {
        let iv = self.p.eval_interval(b);
        if iv.is_empty() {
            return Err(0);
        }
        Ok(if self.sign > 0.0 { iv.hi } else { -iv.lo })
    }
    fn uses(&self, i: usize) -> bool {
        self.p.uses(i)
    }
    fn label(&self, _: usize) -> String {
        self.label.to_string()
    }
}

/// `||A(z)||_2` for a `rows x cols` matrix of expressions (row-major).
struct MatrixNorm<'a> {
    rows: usize,
    cols: usize,
    entries: &'a [Program],
    labels: &'a [String],
}

impl Objective for MatrixNorm<'_> {
    fn value(&self, z: &[f64]) -> Result<f64, usize> {
        let mut a = Vec::with_capacity(self.entries.len());
        for (e, p) in self.entries.iter().enumerate() {
            let v = p.eval(z);
            if !v.is_finite() {
                return Err(e);
            }
            a.push(v);
        }
        Ok(sigma_max(&a, self.rows, self.cols))
    }
    fn upper(&self, b: &[Interval]) -> Result<f64, usize> {
        let mut a = Vec::with_capacity(self.entries.len());
        for (e, p) in self.entries.iter().enumerate() {
            let v = p.eval_interval(b);
            if v.is_empty() {
                return Err(e);
            }
            a.push(v);
        }
        Ok(norm_upper(&a, self.rows, self.cols))
    }
    fn uses(&self, i: usize) -> bool {
        self.entries.iter().any(|p| p.uses(i))
    }
    fn label(&self, e: usize) -> String {
        self.labels[e].clone()
    }
}

// ---------------------------------------------------------------- branch and bound

struct Optimum {
    lower: f64,
    arg: Vec<f64>,
    upper: f64,
    worst: Vec<(f64, f64)>,
    boxes: usize,
}

struct Node {
    ub: f64,
    b: Vec<Interval>,
}

impl PartialEq for Node {
    fn eq(&self, o: &Self) -> bool {
        self.ub.total_cmp(&o.ub) == Ordering::Equal
    }
}
impl Eq for Node {}
impl PartialOrd for Node {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Node {
    fn cmp(&self, o: &Self) -> Ordering {
        self.ub.total_cmp(&o.ub)
    }
}

/// The search state shared by the sampling, the ascent and the boxes.
struct Search<'a> {
    dom: &'a Domain,
    obj: &'a dyn Objective,
    best: f64,
    arg: Vec<f64>,
}

impl Search<'_> {
    fn eval(&mut self, z: &[f64]) -> Result<f64, LipschitzError> {
        let v = self.obj.value(z).map_err(|e| LipschitzError::NotEvaluable {
            what: self.obj.label(e),
            at: self.dom.describe_point(z, "at"),
        })?;
        if v > self.best {
            self.best = v;
            self.arg = z.to_vec();
        }
        Ok(v)
    }

    fn upper(&self, b: &[Interval]) -> Result<f64, LipschitzError> {
        let u = self.obj.upper(b).map_err(|e| LipschitzError::NotEvaluable {
            what: format!("{} (empty enclosure)", self.obj.label(e)),
            at: self.dom.describe_box(b),
        })?;
        // A NaN bound (never produced by non-empty enclosures) counts as unbounded.
        Ok(if u.is_nan() { f64::INFINITY } else { u })
    }

    /// Projected coordinate search from `z` (pattern search with halving steps).
    fn ascent(&mut self, mut z: Vec<f64>) -> Result<(), LipschitzError> {
        let dom = self.dom;
        dom.project(&mut z);
        let mut f = self.eval(&z)?;
        let coords: Vec<usize> =
            (0..dom.dim()).filter(|&i| self.obj.uses(i) && dom.inner[i].0 < dom.inner[i].1).collect();
        if coords.is_empty() {
            return Ok(());
        }
        let mut step: Vec<f64> = coords.iter().map(|&i| 0.25 * (dom.inner[i].1 - dom.inner[i].0)).collect();
        let floor: Vec<f64> = step.iter().map(|s| s * 1e-9).collect();
        let mut evals = 0;
        while evals < 4000 && step.iter().zip(&floor).any(|(s, fl)| s > fl) {
            let mut improved = false;
            for (k, &i) in coords.iter().enumerate() {
                for dir in [1.0, -1.0] {
                    let mut y = z.clone();
                    y[i] += dir * step[k];
                    dom.project(&mut y);
                    evals += 1;
                    let g = self.eval(&y)?;
                    if g > f {
                        f = g;
                        z = y;
                        improved = true;
                        break;
                    }
                }
            }
            if !improved {
                for s in &mut step {
                    *s *= 0.5;
                }
            }
        }
        Ok(())
    }

    fn centre(&self, b: &[Interval]) -> Vec<f64> {
        let mut z: Vec<f64> = b.iter().map(|iv| iv.mid()).collect();
        self.dom.project(&mut z);
        z
    }
}

/// Maximises `obj` over `dom`: lower estimate and rigorous upper bound, stopping when
/// `upper - lower <= max(rel * lower, abs)` or after `budget` boxes.
fn maximise(
    dom: &Domain,
    obj: &dyn Objective,
    seeds: &[Vec<f64>],
    rel: f64,
    abs: f64,
    budget: usize,
) -> Result<Optimum, LipschitzError> {
    let d = dom.dim();
    let mut s = Search { dom, obj, best: f64::NEG_INFINITY, arg: Vec::new() };
    // Samples, then the ascent from the best few.
    let mut vals = Vec::with_capacity(seeds.len());
    for (k, z) in seeds.iter().enumerate() {
        vals.push((s.eval(z)?, k));
    }
    vals.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut starts: Vec<usize> = Vec::new();
    for &(_, k) in &vals {
        if starts.len() >= 6 {
            break;
        }
        if !starts.iter().any(|&j| seeds[j] == seeds[k]) {
            starts.push(k);
        }
    }
    for k in starts {
        s.ascent(seeds[k].clone())?;
    }

    // Branch and bound.
    let scale: Vec<f64> = dom.outer.iter().map(|&(a, b)| b - a).collect();
    let splittable: Vec<usize> = (0..d).filter(|&i| obj.uses(i) && scale[i] > 0.0).collect();
    let root: Vec<Interval> = dom.outer.iter().map(|&(a, b)| Interval::new(a, b)).collect();
    let mut boxes = 1;
    let root_ub = s.upper(&root)?;
    let c = s.centre(&root);
    s.eval(&c)?;
    let mut heap = BinaryHeap::new();
    heap.push(Node { ub: root_ub, b: root });
    // Boxes set aside (bound below the lower estimate, or not splittable): the largest bound.
    let mut aside: Option<Node> = None;
    let mut next_ascent = 256;
    loop {
        let top_ub = heap.peek().map_or(f64::NEG_INFINITY, |n| n.ub);
        let aside_ub = aside.as_ref().map_or(f64::NEG_INFINITY, |n| n.ub);
        let ub = top_ub.max(aside_ub);
        if done(ub, s.best, rel, abs) || boxes >= budget || heap.is_empty() {
            break;
        }
        let node = heap.pop().expect("non-empty heap");
        if node.ub <= s.best {
            set_aside(&mut aside, node);
            continue;
        }
        // Widest side (relative to the initial box) among the coordinates the objective reads.
        let mut pick = None;
        let mut widest = 0.0;
        for &i in &splittable {
            let iv = node.b[i];
            let mid = 0.5 * iv.lo + 0.5 * iv.hi;
            if !(iv.lo < mid && mid < iv.hi) {
                continue;
            }
            let w = (iv.hi - iv.lo) / scale[i];
            if w > widest {
                widest = w;
                pick = Some((i, mid));
            }
        }
        let Some((i, mid)) = pick else {
            set_aside(&mut aside, node);
            continue;
        };
        for half in 0..2 {
            let mut b = node.b.clone();
            b[i] = if half == 0 { Interval::new(b[i].lo, mid) } else { Interval::new(mid, b[i].hi) };
            if !dom.meets_ball(&b) {
                continue;
            }
            boxes += 1;
            let ub = s.upper(&b)?;
            let c = s.centre(&b);
            s.eval(&c)?;
            let child = Node { ub, b };
            if child.ub <= s.best {
                set_aside(&mut aside, child);
            } else {
                heap.push(child);
            }
        }
        if boxes >= next_ascent {
            next_ascent *= 2;
            if let Some(top) = heap.peek() {
                let c = s.centre(&top.b);
                s.ascent(c)?;
            }
        }
    }
    let worst = match (heap.peek(), &aside) {
        (Some(t), Some(a)) => {
            if t.ub >= a.ub {
                t
            } else {
                a
            }
        }
        (Some(t), None) => t,
        (None, Some(a)) => a,
        (None, None) => unreachable!("the root box is either in the heap or set aside"),
    };
    Ok(Optimum {
        lower: s.best,
        arg: s.arg,
        upper: worst.ub,
        worst: worst.b.iter().map(|iv| (iv.lo, iv.hi)).collect(),
        boxes,
    })
}

fn set_aside(aside: &mut Option<Node>, node: Node) {
    let replace = match aside {
        Some(a) => node.ub > a.ub,
        None => true,
    };
    if replace {
        *aside = Some(node);
    }
}

// ---------------------------------------------------------------- small dense linear algebra

/// Cyclic Jacobi on the symmetric `k x k` matrix `a` (row-major, overwritten by a nearly
/// diagonal matrix); returns the eigenvector matrix `v` (columns), `a_in = v a_out v^T`.
fn jacobi(a: &mut [f64], k: usize) -> Vec<f64> {
    let mut v = vec![0.0; k * k];
    for i in 0..k {
        v[i * k + i] = 1.0;
    }
    for _sweep in 0..64 {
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
        if off <= 1e-34 * diag || off == 0.0 || !off.is_finite() {
            break;
        }
        for p in 0..k {
            for q in p + 1..k {
                let apq = a[p * k + q];
                if apq == 0.0 {
                    continue;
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
        }
    }
    v
}

/// The largest singular value of the `rows x cols` matrix `a` (row-major), as
/// `sqrt(lambda_max)` of the Gram matrix of its smaller side (scaled by a power of two against
/// overflow), by Jacobi.
pub(crate) fn sigma_max(a: &[f64], rows: usize, cols: usize) -> f64 {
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

/// `A A^T` (`by_rows`) or `A^T A`, in `f64`.
fn gram(a: &[f64], rows: usize, cols: usize, by_rows: bool) -> Vec<f64> {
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

/// `[A] [A]^T` (`by_rows`) or `[A]^T [A]`, in interval arithmetic (squares on the diagonal).
fn gram_interval(a: &[Interval], rows: usize, cols: usize, by_rows: bool) -> Vec<Interval> {
    let (k, l) = if by_rows { (rows, cols) } else { (cols, rows) };
    let at = |i: usize, t: usize| if by_rows { a[i * cols + t] } else { a[t * cols + i] };
    let mut g = vec![Interval::point(0.0); k * k];
    for i in 0..k {
        for j in i..k {
            let mut s = Interval::point(0.0);
            for t in 0..l {
                s = s + if i == j { at(i, t).sqr() } else { at(i, t) * at(j, t) };
            }
            g[i * k + j] = s;
            g[j * k + i] = s;
        }
    }
    g
}

/// A rigorous upper bound of `lambda_max(G)` for every symmetric positive semidefinite `G` in
/// the interval matrix `[g]` (`k x k`), from the approximate eigenvectors `v` (Gershgorin on
/// `V^T [g] V` and Ostrowski's theorem with `lambda_min(V^T V) >= theta`); `None` if `theta`
/// cannot be certified positive.
fn lambda_max_upper(g: &[Interval], v: &[f64], theta: f64, k: usize) -> Option<f64> {
    if theta.is_nan() || theta <= 0.0 {
        return None;
    }
    // T = [g] V, C = V^T T.
    let mut t = vec![Interval::point(0.0); k * k];
    for i in 0..k {
        for j in 0..k {
            let mut s = Interval::point(0.0);
            for l in 0..k {
                s = s + g[i * k + l] * v[l * k + j];
            }
            t[i * k + j] = s;
        }
    }
    let mut lam = f64::NEG_INFINITY;
    for i in 0..k {
        let mut row = Interval::point(0.0);
        for j in 0..k {
            let mut c = Interval::point(0.0);
            for l in 0..k {
                c = c + t[l * k + j] * v[l * k + i];
            }
            row = row + if i == j { c } else { Interval::point(c.mag()) };
        }
        lam = lam.max(row.hi);
    }
    if !lam.is_finite() {
        return None;
    }
    Some((Interval::point(lam.max(0.0)) / Interval::point(theta)).hi)
}

/// A rigorous lower bound of `lambda_min(V^T V)` by Gershgorin (may be `<= 0`).
fn theta_lower(v: &[f64], k: usize) -> f64 {
    let mut theta = f64::INFINITY;
    for i in 0..k {
        let mut diag = Interval::point(0.0);
        let mut off = Interval::point(0.0);
        for j in 0..k {
            let mut p = Interval::point(0.0);
            for l in 0..k {
                p = p + Interval::point(v[l * k + i]) * v[l * k + j];
            }
            if i == j {
                diag = p;
            } else {
                off = off + Interval::point(p.mag());
            }
        }
        theta = theta.min((diag - Interval::point(off.hi)).lo);
    }
    theta
}

/// A rigorous upper bound of `max over A in [a] of ||A||_2` for the `rows x cols` interval
/// matrix `[a]` (row-major); see the module documentation. `inf` if an entry is unbounded.
fn norm_upper(a: &[Interval], rows: usize, cols: usize) -> f64 {
    if rows == 0 || cols == 0 {
        return 0.0;
    }
    if a.iter().any(|iv| !(iv.lo.is_finite() && iv.hi.is_finite())) {
        return f64::INFINITY;
    }
    // Frobenius norm: exact up to rounding for vectors, a fallback otherwise.
    let frob = a.iter().fold(Interval::point(0.0), |s, iv| s + iv.sqr()).sqrt().hi;
    let (k, by_rows) = if rows <= cols { (rows, true) } else { (cols, false) };
    if k == 1 {
        return frob;
    }
    let mut best = frob;
    // Midpoint and radius.
    let ac: Vec<f64> = a.iter().map(|iv| iv.mid()).collect();
    let rad: Vec<f64> = a
        .iter()
        .zip(&ac)
        .map(|(iv, &c)| {
            let up = (Interval::point(iv.hi) - Interval::point(c)).hi;
            let down = (Interval::point(c) - Interval::point(iv.lo)).hi;
            up.max(down).max(0.0)
        })
        .collect();
    // Approximate eigenvectors of the Gram matrix of the midpoint.
    let mut gm = gram(&ac, rows, cols, by_rows);
    if gm.iter().any(|v| !v.is_finite()) {
        return best;
    }
    let v = jacobi(&mut gm, k);
    let theta = theta_lower(&v, k);
    // Bound 1: ||Ac|| + ||Rad||.
    let ac_iv: Vec<Interval> = ac.iter().map(|&c| Interval::point(c)).collect();
    let gc = gram_interval(&ac_iv, rows, cols, by_rows);
    if let Some(l) = lambda_max_upper(&gc, &v, theta, k) {
        let s_ac = Interval::point(l).sqrt().hi;
        let r_iv: Vec<Interval> = rad.iter().map(|&r| Interval::point(r)).collect();
        let r_frob = r_iv.iter().fold(Interval::point(0.0), |s, r| s + r.sqr()).sqrt().hi;
        let mut r1 = 0.0f64; // max column sum
        for j in 0..cols {
            r1 = r1.max((0..rows).fold(Interval::point(0.0), |s, i| s + r_iv[i * cols + j]).hi);
        }
        let mut rinf = 0.0f64; // max row sum
        for i in 0..rows {
            rinf = rinf.max((0..cols).fold(Interval::point(0.0), |s, j| s + r_iv[i * cols + j]).hi);
        }
        let r_mix = (Interval::point(r1) * Interval::point(rinf)).sqrt().hi;
        let bound = (Interval::point(s_ac) + Interval::point(r_frob.min(r_mix))).hi;
        best = best.min(bound);
    }
    // Bound 2: lambda_max over the interval Gram matrix.
    let g = gram_interval(a, rows, cols, by_rows);
    if let Some(l) = lambda_max_upper(&g, &v, theta, k) {
        best = best.min(Interval::point(l).sqrt().hi);
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn closed_form_2x2_sym_max(a: f64, b: f64, d: f64) -> f64 {
        0.5 * (a + d) + (0.25 * (a - d) * (a - d) + b * b).sqrt()
    }

    #[test]
    fn factor_tolerance_squares_below_tol() {
        for tol in [0.05, 0.01, 1e-6, 1.0] {
            let t = factor_tolerance(tol);
            assert!(t > 0.0 && (1.0 + t) * (1.0 + t) - 1.0 <= tol);
            assert!(t > 0.49 * tol / (1.0 + tol));
        }
    }

    #[test]
    fn sigma_max_matches_closed_form() {
        let mut rng = SplitMix64(7);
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
        let mut rng = SplitMix64(3);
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
    fn norm_upper_is_tight_on_points() {
        let mut rng = SplitMix64(11);
        for _ in 0..500 {
            let (rows, cols) = (2 + (rng.next_u64() % 3) as usize, 2 + (rng.next_u64() % 3) as usize);
            let a: Vec<f64> = (0..rows * cols).map(|_| 10.0 * rng.uniform() - 5.0).collect();
            let iv: Vec<Interval> = a.iter().map(|&v| Interval::point(v)).collect();
            let s = sigma_max(&a, rows, cols);
            let u = norm_upper(&iv, rows, cols);
            assert!(u >= s && u <= s * (1.0 + 1e-13), "{u} vs {s}");
        }
    }

    #[test]
    fn norm_upper_bounds_and_converges_on_boxes() {
        let mut rng = SplitMix64(5);
        for _ in 0..200 {
            let (rows, cols) = (3, 2);
            let c: Vec<f64> = (0..6).map(|_| 4.0 * rng.uniform() - 2.0).collect();
            let s0 = sigma_max(&c, rows, cols);
            for h in [1.0, 0.1, 1e-3, 1e-6] {
                let iv: Vec<Interval> = c.iter().map(|&v| Interval::new(v - h, v + h)).collect();
                let u = norm_upper(&iv, rows, cols);
                for _ in 0..50 {
                    let a: Vec<f64> = c.iter().map(|&v| v + h * (2.0 * rng.uniform() - 1.0)).collect();
                    assert!(sigma_max(&a, rows, cols) <= u);
                }
                // ||A|| <= ||Ac|| + ||Rad||_F = s0 + h sqrt(6).
                assert!(u <= s0 + h * 6f64.sqrt() * (1.0 + 1e-12) + 1e-14, "h = {h}: {u} vs {s0}");
            }
        }
    }

    #[test]
    fn norm_upper_of_unbounded_is_infinite() {
        let iv = vec![Interval::ENTIRE, Interval::point(1.0), Interval::point(0.0), Interval::point(2.0)];
        assert_eq!(norm_upper(&iv, 2, 2), f64::INFINITY);
    }

    #[test]
    fn meets_ball_is_conservative() {
        let dom = Domain { n: 2, radius: 1.0, outer: vec![(-1.0, 1.0); 2], inner: vec![(-1.0, 1.0); 2], names: vec![] };
        let b = |a: f64, c: f64, d: f64, e: f64| vec![Interval::new(a, c), Interval::new(d, e)];
        assert!(dom.meets_ball(&b(0.5, 1.0, 0.5, 1.0)));
        assert!(!dom.meets_ball(&b(0.75, 1.0, 0.75, 1.0)));
        // Touching exactly: (0.6, 0.8) is on the circle.
        assert!(dom.meets_ball(&b(0.6, 1.0, 0.8, 1.0)));
    }
}
