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
}

/// Why the nominal prediction of a `model-prediction` strategy (and of
/// [`crate::sim::Simulator::predict_event`]) gave no event time.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum PredictionError {
    /// The rule cannot start at the sample.
    #[error(transparent)]
    Start(#[from] EventStartError),
    /// The integrator's step size fell below `1e-14 max(|t|, 1)`.
    #[error("the nominal prediction failed: step size underflow at {t:e} s")]
    StepSizeTooSmall {
        /// Time along the prediction [s].
        t: f64,
    },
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
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum StepError {
    /// The step size fell below `1e-14 max(|t|, 1)` after rejections.
    #[error("step size underflow (h = {h:e} s)")]
    StepSizeTooSmall {
        /// Time of the last accepted step [s].
        t: f64,
        /// The step size asked for [s].
        h: f64,
    },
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
    /// The event rule cannot start at the sample.
    #[error(transparent)]
    EventStart(#[from] EventStartError),
    /// The nominal prediction failed.
    #[error(transparent)]
    Prediction(#[from] PredictionError),
}
