//! Typed errors of the simulator. Their text is what a run's [`crate::sim::Status`] carries as
//! its reason, so the `Display` of each variant is part of the output format.

use thiserror::Error;

/// Why the sample instant `t_k` cannot start an event-triggered interval.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum EventStartError {
    /// `x_k = 0`: `|x_k - x| <= c |x|` already holds at `t_k`.
    #[error("x_k = 0: the relative rule holds at the sample instant")]
    RelativeAtOrigin,
    /// A custom `gamma` that is not negative at `t_k`.
    #[error("gamma = {gamma} >= 0 at the sample instant")]
    GammaNonNegative {
        /// `gamma(x_k, x_k, eta)`.
        gamma: f64,
    },
    /// A quadratic rule with `z' Q z >= 0` at `t_k` (`z = [x_k; x_k]`).
    #[error("z'Qz = {value} >= 0 at the sample instant (z = [x_k; x_k], Q scaled by 1/max |Q_ij|)")]
    QuadraticNonNegative {
        /// `z' Q z / max |Q_ij|` there.
        value: f64,
    },
    /// A dynamic rule (Girard 2015) with `eta + theta g(x_k, x_k) <= 0` at `t_k`: it would
    /// update at once.
    #[error("eta + theta g = {value} <= 0 at the sample instant (eta = {eta}, g(x_k, x_k) = {g}, theta = {theta}): the dynamic rule fires at once")]
    DynamicNonPositive {
        /// `eta + theta g` there.
        value: f64,
        /// `eta(t_k)`.
        eta: f64,
        /// `g(x_k, x_k)`.
        g: f64,
        /// `theta`.
        theta: f64,
    },
}

/// Why the nominal prediction of a `model-prediction` strategy (and of
/// [`crate::sim::Simulator::predict_event`]) gave no event time.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PredictionError {
    /// The rule cannot start at the sample.
    #[error(transparent)]
    Start(#[from] EventStartError),
    /// The integrator of the prediction stopped (step size, non-finite value, step cap).
    #[error("the nominal prediction failed: {0}")]
    Step(#[from] StepError),
    /// `|x|` passed the divergence bound along the prediction.
    #[error("the nominal prediction diverged at {t:e} s")]
    Diverged {
        /// Time along the prediction [s].
        t: f64,
    },
}

/// Why a self-triggered sampler gave no interval at `x_k`.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum IntervalError {
    /// The sampler's own error (for example a `nu_i(r)` that is not positive).
    #[error("{0}")]
    Sampler(#[from] crate::strategy::IntervalError),
    /// The sampler returned NaN or a value that is not positive.
    #[error("the sampler returned the interval {h}")]
    NotPositive {
        /// The interval returned [s].
        h: f64,
    },
}

/// Why the integrator stopped inside an interval.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum StepError {
    /// The step size fell below `1e-14 max(|t|, 1)` (after rejections, or as the natural
    /// step): no step would advance the time by a meaningful amount.
    #[error("step size underflow (h = {h:e} s)")]
    StepSizeTooSmall {
        /// Time of the last accepted step [s].
        t: f64,
        /// The step size asked for [s].
        h: f64,
    },
    /// An expression of the model was not finite where the integrator evaluated it (found
    /// when the step size collapsed).
    #[error("{what} is {value} at t = {t:e} s, {at}")]
    NonFinite {
        /// Time of the last accepted step [s].
        t: f64,
        /// The expression: `f[x2] = 'x1/x3'`, `kappa[u1] = '0/0'`, or the cost integrand.
        what: String,
        /// Its value (NaN or an infinity).
        value: f64,
        /// The state it was evaluated at, as `x1 = 1, x2 = 0` (with `the sample` or `a trial
        /// state` before it when that is not the current state).
        at: String,
    },
    /// More integrator steps (accepted and rejected) than
    /// [`crate::sim::Settings::max_steps`].
    #[error("more than {max} integrator steps (simulation.max_steps)")]
    TooManySteps {
        /// Time reached [s].
        t: f64,
        /// The cap.
        max: u64,
    },
}

impl StepError {
    /// The time at which the integrator stopped [s].
    pub fn t(&self) -> f64 {
        match self {
            StepError::StepSizeTooSmall { t, .. } | StepError::NonFinite { t, .. } | StepError::TooManySteps { t, .. } => *t,
        }
    }
}

/// Why a run ended as `zeno`.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ZenoReason {
    /// The update cap of [`crate::sim::Settings::max_updates`].
    #[error("more than {max} updates")]
    TooManyUpdates {
        /// The cap.
        max: u64,
    },
    /// An interval below [`crate::sim::Settings::zeno_floor`]; `what` names it (`interval`,
    /// `predicted interval`).
    #[error("{what} {h:e} s below the floor {floor:e} s")]
    BelowFloor {
        /// Which interval.
        what: &'static str,
        /// Its length [s].
        h: f64,
        /// The floor [s].
        floor: f64,
    },
    /// At the pace of the last intervals the horizon would take more updates than the cap
    /// (checked every [`crate::sim::PACE_STRIDE`] updates, twice in a row), and `|x|` has not
    /// grown tenfold from `|x_0|`.
    #[error("at intervals of {h:e} s (the mean of the last updates) the horizon would take about {projected:.2e} updates, more than max_updates = {max}")]
    Pace {
        /// The mean interval of the last stride [s].
        h: f64,
        /// Updates projected to reach the horizon.
        projected: f64,
        /// The cap.
        max: u64,
    },
    /// The event rule cannot start at the sample.
    #[error(transparent)]
    EventStart(#[from] EventStartError),
    /// The nominal prediction failed.
    #[error(transparent)]
    Prediction(#[from] PredictionError),
}

/// Why a run ended as `diverged` before `|x|` reached the divergence bound.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DivergenceReason {
    /// `|x|` grew tenfold or more from `|x_0|` while the intervals shrank: at the pace of the
    /// last [`crate::sim::PACE_STRIDE`] updates neither the horizon nor the divergence bound
    /// is reached within the update cap (checked twice in a row).
    #[error(
        "|x| grew from {x0:e} to {x:e} in {updates} updates while the intervals shrank to {h:e} s (mean of the last updates): at this pace \
         neither the horizon (about {to_horizon:.2e} updates) nor the bound {bound:e} is reached within \
         max_updates = {max}"
    )]
    Pace {
        /// `|x_0|`.
        x0: f64,
        /// `|x|` now.
        x: f64,
        /// Updates so far.
        updates: u64,
        /// The mean interval of the last stride [s].
        h: f64,
        /// Updates projected to reach the horizon (at that interval).
        to_horizon: f64,
        /// The divergence bound.
        bound: f64,
        /// The cap.
        max: u64,
    },
}
