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
//!   `max over A in [A] of ||A||_2` is bounded from above (see `norm_bound.rs`: Gershgorin and
//!   Ostrowski on the interval Gram matrix). The box with the largest bound is split in half
//!   along its widest side (widths measured relative to the initial box, only along variables
//!   the objective reads), until
//!   `upper - lower <= tol' * lower` or the budget of `max_boxes` boxes is spent. Boxes whose
//!   bound is below the lower estimate are set aside (their bound still counts in `upper`).
//!   The upper bound is the largest bound of all the boxes left, so it is a true bound of the
//!   supremum whatever the stopping reason.
//!
//! # Before any bound: defined and continuous
//!
//! Interval enclosures clip to their functions' domains and the symbolic derivatives are the
//! classical ones, so neither says anything of a field that is undefined or jumps. Before the
//! searches, the control law is checked on the ball, and the dynamics on the plant's region
//! (`x` in the ball, `u` in the hull of `U`, `w`, `eta` in their boxes), by a bisection of the
//! region (`checks.rs`): a box on which an expression may be undefined
//! ([`selftrig_expr::Program::undefined_on`]: `sqrt` of a negative, `x^1.5` of a negative base,
//! a division by 0, ...) refuses the region with [`LipschitzError::Undefined`], one on which the
//! control law, or the dynamics in a state or an input, may jump ([`selftrig_expr::Jumps`]:
//! `sign` of an argument that can be 0, `atan2` on its branch cut) with
//! [`LipschitzError::Discontinuous`]: no finite `L` is reported for them. (The kinks of `abs`,
//! `min` and `max` are no obstacle: their derivatives' enclosures contain the generalized
//! gradient.)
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
//! # Layout
//!
//! This module holds the settings, the report and [`lipschitz`], which sets up the searches;
//! its private submodules `domain` the search region (ball and boxes) and its sample points,
//! `bnb` the branch and bound (`maximise`), `norm_bound` the rigorous bound of the 2-norm over
//! an interval matrix. The `f64` Jacobi and largest singular value are [`crate::linalg`]'s.

mod bnb;
mod checks;
mod domain;
mod norm_bound;

use std::fmt;

use selftrig_expr::{parse, Ast, ExprError, Interval, Jump, Jumps, Program, Undefined};

use self::bnb::{done, maximise, Optimum, Scalar};
use self::checks::{continuous, defined, Checked, Jumpy};
use self::domain::Domain;
use self::norm_bound::MatrixNorm;
use crate::model::{Disturbances, Model};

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
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LipschitzError {
    /// The radius is not positive and finite.
    #[error("the radius must be positive and finite, got {0}")]
    Radius(f64),
    /// The tolerance is not positive and finite.
    #[error("the tolerance must be positive and finite, got {0}")]
    Tolerance(f64),
    /// The model has no inputs: `L_{f,u}` and `L_{kappa,x}` are not defined.
    #[error("the model has no inputs: L = L_fu L_kappa,x of Lemma 1 is not defined")]
    NoInputs,
    /// A hand-built model whose source lists do not match its names.
    #[error("the model's `{what}` has {got} expression(s), expected {expected}")]
    ModelShape {
        /// `"dynamics_src"` or `"controller_src"`.
        what: &'static str,
        /// Expected length (states or inputs).
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// The number of disturbance bounds differs from the number of disturbance channels.
    #[error("{got} disturbance bound(s) given, but the model has {expected} disturbance channel(s)")]
    DisturbanceCount {
        /// Channels of the model.
        expected: usize,
        /// Bounds given.
        got: usize,
    },
    /// A disturbance bound is negative or not finite.
    #[error("the bound of disturbance `{name}` must be finite and >= 0, got {value}")]
    DisturbanceBound {
        /// Channel name.
        name: String,
        /// The bound given.
        value: f64,
    },
    /// A parameter range is not finite or has `lo > hi`.
    #[error("the range [{lo}, {hi}] of parameter `{name}` must be finite with lo <= hi")]
    ParameterRange {
        /// Parameter name.
        name: String,
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// An expression (or its derivative) failed to parse or compile.
    #[error("{what} `{src}`: {error}\n{}", .error.caret(.src))]
    Expression {
        /// Which expression.
        what: String,
        /// Its text.
        src: String,
        /// The parser's or compiler's error (boxed: errors stay small).
        #[source]
        error: Box<ExprError>,
    },
    /// An expression is not finite at a point, or its interval enclosure over a box is empty
    /// (the box lies outside its domain).
    #[error("{what} cannot be evaluated {at}")]
    NotEvaluable {
        /// Which expression, with its text.
        what: String,
        /// Where: the point or the box.
        at: String,
    },
    /// The dynamics or the control law may be undefined on part of the region (a function's
    /// argument leaves its domain, or reaches a pole): a bound there, from enclosures that clip
    /// to the domain, would be a bound over a plant that does not exist.
    #[error("{what} may be undefined on the region: {undefined}, {at}")]
    Undefined {
        /// Which expression, with its text.
        what: String,
        /// The function and its argument's interval on the box (boxed: errors stay small).
        undefined: Box<Undefined>,
        /// The box (`on the box x in [..], ...`).
        at: String,
    },
    /// The dynamics (in a state or an input) or the control law may jump on the region: a
    /// discontinuous field has no finite Lipschitz constant, whatever its derivative says.
    #[error("{what} may be discontinuous on the region: {jump}, {at}; a jump has no finite Lipschitz constant")]
    Discontinuous {
        /// Which expression, with its text.
        what: String,
        /// The call that may jump and its arguments' intervals on the box (boxed).
        jump: Box<Jump>,
        /// The box (`on the box x in [..], ...`).
        at: String,
    },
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
/// not usable, expressions that fail to differentiate, a control law or dynamics that may be
/// undefined or discontinuous on the region, or expressions that evaluate to NaN or infinity at
/// a sample point or to an empty enclosure over a box (the message says where).
pub fn lipschitz(model: &Model, disturbance_bounds: &[f64], s: &LipschitzSettings) -> Result<LipschitzReport, LipschitzError> {
    validate(model, disturbance_bounds, s)?;
    let (n, m) = (model.states.len(), model.inputs.len());
    let r = s.radius;
    let factor_tol = factor_tolerance(s.tol);
    let budget = s.max_boxes.max(1);
    let (kappa, dk) = controller(model)?;
    let df = plant_jacobian(model)?;
    let (field, field_jumps) = plant_field(model)?;

    // The ball alone: kappa's ranges and L_{kappa,x}.
    let ball = Domain { n, radius: r, outer: vec![(-r, r); n], inner: vec![(-r, r); n], names: model.states.clone() };
    defined(&ball, &Checked { programs: &kappa.programs, labels: &kappa.labels })?;
    continuous(&ball, &controller_jumps(model)?)?;
    let ball_seeds = ball.seeds(s.samples, s.seed);
    let u = input_set(&ball, &ball_seeds, &kappa, factor_tol, budget)?;
    let kx_obj = MatrixNorm { rows: m, cols: n, entries: &dk.programs, labels: &dk.labels };
    let okx = maximise(&ball, &kx_obj, &ball_seeds, factor_tol, 0.0, budget)?;

    // The plant: x in the ball, u in U, w in its box, eta in D_eta.
    let plant = plant_domain(model, r, &u, disturbance_bounds);
    defined(&plant, &Checked { programs: &field.programs, labels: &field.labels })?;
    continuous(&plant, &field_jumps)?;
    let plant_seeds = plant.seeds(s.samples, s.seed ^ 0x5EED_F00D);
    let fu_obj = MatrixNorm { rows: n, cols: m, entries: &df.programs, labels: &df.labels };
    let ofu = maximise(&plant, &fu_obj, &plant_seeds, factor_tol, 0.0, budget)?;

    let (l, l_fu, l_kx) = assemble(model, &okx, &ofu, factor_tol, s.tol);
    Ok(LipschitzReport { l, l_fu, l_kx, u_hull: u.hull, u_attained: u.attained, u_boxes: u.boxes, factor_tol })
}

/// `L_{f,u} L_{kappa,x}` at the single point `x = 0`, `u = kappa(0)`, `w = 0`, `eta` nominal
/// (the Jacobian norms evaluated there, in floating point): a value attained in the region of
/// every ball `B_R`, `R >= 0` (the origin is in every ball, `kappa(0)` in its input set, `w = 0`
/// in the disturbance box and the nominal parameters in `D_eta`), so a lower estimate of `L` of
/// [`lipschitz`] for every radius at once. [`crate::design::global`] uses it for the first cell
/// of its grid. The model is checked as by [`lipschitz`] (with no disturbance bounds needed).
pub fn at_origin(model: &Model) -> Result<f64, LipschitzError> {
    let zero_bounds = vec![0.0; model.disturbances.len()];
    validate(model, &zero_bounds, &LipschitzSettings::new(1.0))?;
    let (n, m) = (model.states.len(), model.inputs.len());
    let (kappa, dk) = controller(model)?;
    let df = plant_jacobian(model)?;
    let x = vec![0.0; n];
    let eval = |c: &Compiled, z: &[f64]| -> Result<Vec<f64>, LipschitzError> {
        c.programs
            .iter()
            .zip(&c.labels)
            .map(|(p, l)| {
                let v = p.eval(z);
                if v.is_finite() {
                    Ok(v)
                } else {
                    Err(LipschitzError::NotEvaluable { what: l.clone(), at: "at the origin".into() })
                }
            })
            .collect()
    };
    let u = eval(&kappa, &x)?;
    let kx = crate::linalg::sigma_max(&eval(&dk, &x)?, m, n);
    let mut z = x;
    z.extend_from_slice(&u);
    z.resize(z.len() + model.disturbances.len(), 0.0);
    z.extend(model.nominal());
    let fu = crate::linalg::sigma_max(&eval(&df, &z)?, n, m);
    Ok(fu * kx)
}

/// The checks of [`lipschitz`]'s arguments, in the order of [`LipschitzError`]'s variants.
fn validate(model: &Model, disturbance_bounds: &[f64], s: &LipschitzSettings) -> Result<(), LipschitzError> {
    if !(s.radius > 0.0 && s.radius.is_finite()) {
        return Err(LipschitzError::Radius(s.radius));
    }
    if !(s.tol > 0.0 && s.tol.is_finite()) {
        return Err(LipschitzError::Tolerance(s.tol));
    }
    let (n, m, nw) = (model.states.len(), model.inputs.len(), model.disturbances.len());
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
    Ok(())
}

/// Compiled expressions with their descriptions (for messages), in one order.
struct Compiled {
    programs: Vec<Program>,
    labels: Vec<String>,
}

/// The control law with the nominal parameters substituted (`kappa_j` over the states) and its
/// Jacobian `dkappa/dx` (`m x n`, row-major).
fn controller(model: &Model) -> Result<(Compiled, Compiled), LipschitzError> {
    let (n, m) = (model.states.len(), model.inputs.len());
    let states: Vec<&str> = model.states.iter().map(String::as_str).collect();
    let mut kappa = Compiled { programs: Vec::with_capacity(m), labels: Vec::with_capacity(m) };
    let mut dk = Compiled { programs: Vec::with_capacity(m * n), labels: Vec::with_capacity(m * n) };
    for j in 0..m {
        let (what, ast) = nominal_law(model, j)?;
        let text = ast.to_string();
        kappa.programs.push(ast.compile(&states).map_err(|error| expr_err(&what, &text, error))?);
        kappa.labels.push(format!("{what} = `{text}` (nominal parameters)"));
        for (i, x) in model.states.iter().enumerate() {
            let d = ast.derivative(x);
            let what = format!("dkappa/dx entry d({})/d({x})", model.inputs[j]);
            dk.programs.push(compile_derivative(&d, &what, &states)?);
            dk.labels.push(format!("{what} = `{d}`"));
            debug_assert_eq!(dk.programs.len(), j * n + i + 1);
        }
    }
    Ok((kappa, dk))
}

/// The control law `kappa_j` with the nominal parameters substituted, simplified, and its
/// description.
fn nominal_law(model: &Model, j: usize) -> Result<(String, Ast), LipschitzError> {
    let what = format!("control law `{}`", model.inputs[j]);
    let src = &model.controller_src[j];
    let mut ast = parse(src).map_err(|error| expr_err(&what, src, error))?;
    for p in &model.parameters {
        ast = ast.substitute(&p.name, p.nominal);
    }
    Ok((what, ast.simplify()))
}

/// The calls of the control law (nominal parameters) that may jump, over the states: `kappa`
/// must be Lipschitz in `x`.
fn controller_jumps(model: &Model) -> Result<Vec<Jumpy>, LipschitzError> {
    let states: Vec<&str> = model.states.iter().map(String::as_str).collect();
    let mut out = Vec::with_capacity(model.inputs.len());
    for j in 0..model.inputs.len() {
        let (what, ast) = nominal_law(model, j)?;
        let text = ast.to_string();
        let jumps = Jumps::new(&ast, &states).map_err(|error| expr_err(&what, &text, error))?;
        out.push(Jumpy { jumps, label: format!("{what} = `{text}` (nominal parameters)") });
    }
    Ok(out)
}

/// The dynamics `f_i` over `[states | inputs | disturbances | parameters]`, and their calls that
/// may jump in a state or an input (Lemma 1 needs `f` Lipschitz in `x` and `u`; see
/// `checks.rs`).
fn plant_field(model: &Model) -> Result<(Compiled, Vec<Jumpy>), LipschitzError> {
    let xu = model.states.len() + model.inputs.len();
    let field_vars = model.field_variables();
    let field_vars: Vec<&str> = field_vars.iter().map(String::as_str).collect();
    let mut field = Compiled { programs: Vec::new(), labels: Vec::new() };
    let mut jumpy = Vec::new();
    for (i, src) in model.dynamics_src.iter().enumerate() {
        let what = format!("dynamics of `{}`", model.states[i]);
        let ast = parse(src).map_err(|error| expr_err(&what, src, error))?;
        field.programs.push(ast.compile(&field_vars).map_err(|error| expr_err(&what, src, error))?);
        let mut jumps = Jumps::new(&ast, &field_vars).map_err(|error| expr_err(&what, src, error))?;
        jumps.retain(|s| s.used_vars().iter().any(|&v| v < xu));
        let label = format!("{what} = `{src}`");
        field.labels.push(label.clone());
        jumpy.push(Jumpy { jumps, label });
    }
    Ok((field, jumpy))
}

/// The plant's Jacobian `df/du` (`n x m`, row-major) over `[states | inputs | disturbances |
/// parameters]`.
fn plant_jacobian(model: &Model) -> Result<Compiled, LipschitzError> {
    let (n, m) = (model.states.len(), model.inputs.len());
    let field_vars = model.field_variables();
    let field_vars: Vec<&str> = field_vars.iter().map(String::as_str).collect();
    let mut df = Compiled { programs: Vec::with_capacity(n * m), labels: Vec::with_capacity(n * m) };
    for (i, src) in model.dynamics_src.iter().enumerate() {
        let what = format!("dynamics of `{}`", model.states[i]);
        let ast = parse(src).map_err(|error| expr_err(&what, src, error))?;
        for u in &model.inputs {
            let d = ast.derivative(u);
            let what = format!("df/du entry d({}')/d({u})", model.states[i]);
            df.programs.push(compile_derivative(&d, &what, &field_vars)?);
            df.labels.push(format!("{what} = `{d}`"));
        }
    }
    Ok(df)
}

/// The input set `U`: for each input, the rigorous enclosure and the attained range of
/// `kappa_j` over the ball, and the boxes used.
struct InputSet {
    hull: Vec<(f64, f64)>,
    attained: Vec<(f64, f64)>,
    boxes: usize,
}

/// Both ends of the range of each `kappa_j` over the ball by [`maximise`] (objectives
/// `±kappa_j`), each to within half the factor tolerance of the width attained at the samples,
/// so that the enclosure is at most `(1 + tol')` times as wide as the attained range.
fn input_set(ball: &Domain, seeds: &[Vec<f64>], kappa: &Compiled, factor_tol: f64, budget: usize) -> Result<InputSet, LipschitzError> {
    let m = kappa.programs.len();
    let mut u = InputSet { hull: Vec::with_capacity(m), attained: Vec::with_capacity(m), boxes: 0 };
    for (p, label) in kappa.programs.iter().zip(&kappa.labels) {
        // The scale of the absolute tolerance: the attained range at the samples.
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for z in seeds {
            let v = p.eval(z);
            if !v.is_finite() {
                return Err(LipschitzError::NotEvaluable { what: label.clone(), at: ball.describe_point(z, "at") });
            }
            lo = lo.min(v);
            hi = hi.max(v);
        }
        let abs_tol = 0.5 * factor_tol * (hi - lo).max(1e-12 * (1.0 + lo.abs().max(hi.abs())));
        let mut ends = [(0.0, 0.0); 2];
        for (e, sign) in [1.0, -1.0].into_iter().enumerate() {
            let obj = Scalar { p, sign, label };
            let o = maximise(ball, &obj, seeds, 0.0, abs_tol, budget)?;
            u.boxes += o.boxes;
            ends[e] = (o.lower, o.upper);
        }
        // ends[0]: max kappa_j (attained, bound); ends[1]: max -kappa_j.
        u.hull.push((-ends[1].1, ends[0].1));
        u.attained.push((-ends[1].0, ends[0].0));
    }
    Ok(u)
}

/// The region of `L_{f,u}`: `x` in the ball of radius `r`, `u` in `U` (bounds over the hull,
/// samples in the attained range), `w` in its box, `eta` in `D_eta`.
fn plant_domain(model: &Model, r: f64, u: &InputSet, disturbance_bounds: &[f64]) -> Domain {
    let n = model.states.len();
    let mut names: Vec<String> = model.states.clone();
    names.extend(model.inputs.iter().cloned());
    names.extend(model.disturbances.iter().cloned());
    names.extend(model.parameters.iter().map(|p| p.name.clone()));
    let mut outer = vec![(-r, r); n];
    let mut inner = outer.clone();
    outer.extend(u.hull.iter().copied());
    inner.extend(u.attained.iter().copied());
    for &b in disturbance_bounds {
        outer.push((-b, b));
        inner.push((-b, b));
    }
    for p in &model.parameters {
        outer.push((p.range[0], p.range[1]));
        inner.push((p.range[0], p.range[1]));
    }
    Domain { n, radius: r, outer, inner, names }
}

/// The bounds of the two factors and of their product `L` (tolerance `tol` for `L`).
fn assemble(model: &Model, okx: &Optimum, ofu: &Optimum, factor_tol: f64, tol: f64) -> (Bound, Bound, Bound) {
    let (n, m, nw, np) = (model.states.len(), model.inputs.len(), model.disturbances.len(), model.parameters.len());
    let nominal = model.nominal();
    let nominal_box: Vec<(f64, f64)> = nominal.iter().map(|&v| (v, v)).collect();
    let l_kx =
        make_bound(okx, factor_tol, |z| (z.to_vec(), Vec::new(), Vec::new(), nominal.clone()), |b| (b.to_vec(), Vec::new(), Vec::new(), nominal_box.clone()));
    let split = |z: &[f64]| (z[..n].to_vec(), z[n..n + m].to_vec(), z[n + m..n + m + nw].to_vec(), z[n + m + nw..n + m + nw + np].to_vec());
    let split_box = |b: &[(f64, f64)]| (b[..n].to_vec(), b[n..n + m].to_vec(), b[n + m..n + m + nw].to_vec(), b[n + m + nw..n + m + nw + np].to_vec());
    let l_fu = make_bound(ofu, factor_tol, split, split_box);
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
        converged: done(upper, lower, tol, 0.0),
    };
    (l, l_fu, l_kx)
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
    LipschitzError::Expression { what: what.to_string(), src: src.to_string(), error: Box::new(error) }
}

fn compile_derivative(d: &Ast, what: &str, vars: &[&str]) -> Result<Program, LipschitzError> {
    d.compile(vars).map_err(|error| expr_err(what, &d.to_string(), error))
}

type Parts<T> = (Vec<T>, Vec<T>, Vec<T>, Vec<T>);

fn make_bound(o: &Optimum, tol: f64, point: impl Fn(&[f64]) -> Parts<f64>, region: impl Fn(&[(f64, f64)]) -> Parts<(f64, f64)>) -> Bound {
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
        write!(f, "U (hull of kappa over the ball): {} (attained: {}; {} boxes)", fmt_box(&self.u_hull), fmt_box(&self.u_attained), self.u_boxes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn factor_tolerance_squares_below_tol() {
        for tol in [0.05, 0.01, 1e-6, 1.0] {
            let t = factor_tolerance(tol);
            assert!(t > 0.0 && (1.0 + t) * (1.0 + t) - 1.0 <= tol);
            assert!(t > 0.49 * tol / (1.0 + tol));
        }
    }
}
