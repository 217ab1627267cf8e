//! What of a scenario the design commands cover, and what they refuse, feature by feature.
//!
//! - Parameters: every bound and estimate is taken over the box the simulator runs the plant
//!   in ([`covered_model`]): each parameter's `range`, widened to its `actual` value and to
//!   every value `[sweep]` gives it (a swept value outside the range is valid, with a
//!   warning). `time_varying` parameters: `L` holds at every instant (it is a supremum over
//!   the box), and the estimates of `M1` and `M2` also run seeded piecewise-constant paths
//!   ([`super::estimates::parameter_paths`]).
//! - The `[network]`: the delay-aware rule of `selftrig_sampler::delay` models delays up to
//!   their bound (constant, `{ min, max }` or a profile's interval bound), at most
//!   `dropout.max_consecutive` losses in a row, and the input before the first packet
//!   ([`super::network`]); it does not model a quantizer or the controller-side sampler, which
//!   are refused ([`Unmodelled`]), nor does Theorem 3's rule of `--global` model a network.
//! - Strategy kinds: the tuning rule and the delay-aware rule are of `robust` strategies, and
//!   `tau_star` of the first strategy standing for a relative or Lebesgue rule; `petc`
//!   (periodic event-triggered control, which stands for no rule between its checks) and the
//!   quadratic rule enter none of them, so the design commands pass them by (the proofs refuse
//!   both, naming them: `docs/src/explanation/proofs.md`); so does `dynamic` (Girard's dynamic triggering,
//!   whose hold ends when `eta + theta g` falls to zero, `eta` the trigger's own state).
//! - Expressions: `L` is bounded by [`super::lipschitz`], which refuses a field that may be
//!   undefined (a restricted domain, a pole) or may jump on the region; its errors are given
//!   the scenario key of the expression ([`expression_key`]).

use super::lipschitz::LipschitzError;
use crate::model::Model;
use crate::scenario::Problem;

/// The model with each parameter's range widened to the values the simulator runs the plant
/// at: its `actual` value and every value of `[sweep]` (the proofs and estimates of `design`,
/// `tune` and `lyapunov` are taken over this box; it contains the declared range).
pub fn covered_model(problem: &Problem) -> Model {
    let mut model = problem.model.clone();
    for case in 0..problem.cases() {
        for (p, v) in model.parameters.iter_mut().zip(problem.actual_of(case)) {
            p.range = [p.range[0].min(v), p.range[1].max(v)];
        }
    }
    model
}

/// The parameters whose box [`covered_model`] widened, with the box: `(name, range)`.
pub fn widened_ranges(problem: &Problem) -> Vec<(String, [f64; 2])> {
    let covered = covered_model(problem);
    problem.model.parameters.iter().zip(&covered.parameters).filter(|(p, c)| p.range != c.range).map(|(_, c)| (c.name.clone(), c.range)).collect()
}

/// A feature of the scenario that a design command does not model, refused with its key.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Unmodelled {
    /// A quantizer of the sampled state under the delay-aware rule.
    #[error(
        "`network.quantization`: the delay-aware rule of design and tune is derived for the exact sample x_k; it does not \
         model a quantizer (certify does): remove `quantization` from a copy of the file to design for the exact sample"
    )]
    Quantizer,
    /// The controller-side sampler under the delay-aware rule.
    #[error(
        "`network.sampler`: the delay-aware rule of design and tune is derived for the sampler at the sensor (the next \
         sample at t_k + h(x_k)); with `sampler = \"controller\"` the next sample waits for the request's round trip \
         (t_k + max(h, 2D), its packet D later) or the timeout, which it does not model (certify does)"
    )]
    ControllerSampler,
    /// A `[network]` that changes the loop under Theorem 3's rule.
    #[error(
        "`network`: Theorem 3's rule (15) of design --global and tune --global is derived for the exact sample applied at \
         t_k; it does not model the [network]'s delays, losses or quantizer (design --d-max does, for constant nu)"
    )]
    GlobalNetwork,
    /// The input before the first packet lies outside the inputs the controller gives on the
    /// region, where `L_{f,u}` is bounded.
    #[error(
        "`network.initial_input`: the input before the first packet, u0 = {u0:?}, lies outside the hull {hull:?} of kappa \
         over the region, where L_fu is bounded; the delay-aware rule bounds its forcing L_fu |u0 - kappa(x_k)| only there"
    )]
    InitialInput {
        /// `u0`.
        u0: Vec<f64>,
        /// The hull of `kappa` over the region.
        hull: Vec<(f64, f64)>,
    },
}

impl Unmodelled {
    /// The scenario key of the feature.
    pub fn key(&self) -> &'static str {
        match self {
            Unmodelled::Quantizer => "network.quantization",
            Unmodelled::ControllerSampler => "network.sampler",
            Unmodelled::GlobalNetwork => "network",
            Unmodelled::InitialInput { .. } => "network.initial_input",
        }
    }
}

/// The scenario key (`model.dynamics[i]`, `controller.law[j]`) of the expression a
/// [`LipschitzError`] names, when it names one of the model's.
pub fn expression_key(model: &Model, e: &LipschitzError) -> Option<String> {
    let what = match e {
        LipschitzError::Expression { what, .. }
        | LipschitzError::NotEvaluable { what, .. }
        | LipschitzError::Undefined { what, .. }
        | LipschitzError::Discontinuous { what, .. } => what.as_str(),
        _ => return None,
    };
    let between = |prefix: &str, end: &str| what.strip_prefix(prefix).and_then(|r| r.split(end).next()).map(str::to_string);
    let state = between("dynamics of `", "`").or_else(|| between("df/du entry d(", "')"));
    if let Some(i) = state.and_then(|s| model.states.iter().position(|x| *x == s)) {
        return Some(format!("model.dynamics[{i}]"));
    }
    let input = between("control law `", "`").or_else(|| between("dkappa/dx entry d(", ")/"));
    input.and_then(|u| model.inputs.iter().position(|x| *x == u)).map(|j| format!("controller.law[{j}]"))
}

/// `` `key`: `` for a message, or nothing.
pub(crate) fn key_prefix(key: &Option<String>) -> String {
    key.as_ref().map_or_else(String::new, |k| format!("`{k}`: "))
}
