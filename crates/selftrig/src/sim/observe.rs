//! What watches a run: [`Observer`]s (the samples and steps of a run, for recorders), and the
//! [`Monitor`] of a rule checked at every instant, with its outcome [`RuleCheck`].

use crate::sim::bernstein::max_on;
pub use crate::sim::events::RuleCheck;
use crate::sim::events::{deviation_bound, deviation_poly, rule_check};
use crate::sim::ode::Dopri5;
use crate::strategy::EventRule;

/// What is watched on every accepted step, besides events: the largest deviation and a
/// monitored rule ([`Deviation`]), or nothing.
pub(crate) trait StepWatch {
    /// The step just accepted, restricted to `[0, theta_end]` of it.
    fn step(&mut self, integ: &Dopri5, xk: &[f64], theta_end: f64);
}

/// Nothing is watched.
pub(crate) struct Unwatched;
impl StepWatch for Unwatched {
    #[inline]
    fn step(&mut self, _: &Dopri5, _: &[f64], _: f64) {}
}

/// What a run is watched for besides its own strategy, and how its parameters vary.
#[derive(Debug, Clone, Default)]
pub struct Monitor<'a> {
    /// Check this rule at every instant (on the dense output); `relative` and `lebesgue`.
    pub rule: Option<&'a EventRule>,
    /// Time-varying actual parameters: `(from, eta)` pieces sorted by `from`, the first at 0;
    /// empty for the constant [`crate::sim::Simulator::actual`].
    pub parameter_path: &'a [(f64, Vec<f64>)],
}

/// Watches a run. Every method defaults to doing nothing.
pub trait Observer {
    /// A sample `x_k` taken at `t_k` (the input is updated here).
    fn on_sample(&mut self, _t: f64, _x: &[f64]) {}
    /// An accepted integration step ending at `t` with state `x`.
    fn on_step(&mut self, _t: f64, _x: &[f64]) {}
}

/// An observer that does nothing.
pub struct Quiet;
impl Observer for Quiet {}

/// Records the sampling instants and sampled states.
#[derive(Debug, Clone, Default)]
pub struct SampleRecorder {
    /// `(t_k, x_k)`.
    pub samples: Vec<(f64, Vec<f64>)>,
}
impl Observer for SampleRecorder {
    fn on_sample(&mut self, t: f64, x: &[f64]) {
        self.samples.push((t, x.to_vec()));
    }
}

/// Records the sampling instants and states, and the state at the end of every accepted
/// integration step (a trajectory dense enough to plot).
#[derive(Debug, Clone, Default)]
pub struct TrajectoryRecorder {
    /// `(t_k, x_k)`.
    pub samples: Vec<(f64, Vec<f64>)>,
    /// `(t, x(t))` at step ends, starting with `(0, x0)`.
    pub states: Vec<(f64, Vec<f64>)>,
}
impl Observer for TrajectoryRecorder {
    fn on_sample(&mut self, t: f64, x: &[f64]) {
        if self.states.is_empty() {
            self.states.push((t, x.to_vec()));
        }
        self.samples.push((t, x.to_vec()));
    }
    fn on_step(&mut self, t: f64, x: &[f64]) {
        self.states.push((t, x.to_vec()));
    }
}

/// The largest deviation `|x_k - x(t)|` of a sampled run, on the dense output, and the worst
/// instant of a monitored rule.
pub(crate) struct Deviation<'a> {
    /// Whether the run is sampled (a continuous run has no `x_k`).
    sampled: bool,
    /// The largest `|x_k - x(t)|^2` so far, and its time.
    pub(crate) max2: f64,
    pub(crate) t: f64,
    rule: Option<&'a EventRule>,
    /// The worst instant of `rule` so far.
    pub(crate) worst: Option<RuleCheck>,
}

impl<'a> Deviation<'a> {
    /// Nothing seen yet.
    pub(crate) fn new(sampled: bool, rule: Option<&'a EventRule>) -> Self {
        Deviation { sampled, max2: 0.0, t: 0.0, rule, worst: None }
    }
}

impl StepWatch for Deviation<'_> {
    #[inline]
    fn step(&mut self, integ: &Dopri5, xk: &[f64], theta_end: f64) {
        if !self.sampled {
            return;
        }
        // A cheap bound first: the exact maximum only when it can beat the running one.
        let below = deviation_bound(integ, xk, theta_end) < self.max2;
        if below && self.rule.is_none() {
            return;
        }
        let dev = deviation_poly(integ, xk);
        if !below {
            let (v, at) = max_on(&dev, theta_end);
            if v > self.max2 {
                self.max2 = v;
                self.t = integ.step_t0 + at * integ.step_h;
            }
        }
        if let Some(rule) = self.rule {
            let check = rule_check(rule, integ, xk, dev, theta_end);
            if check.is_some_and(|c| self.worst.is_none_or(|w| c.ratio > w.ratio)) {
                self.worst = check;
            }
        }
    }
}
