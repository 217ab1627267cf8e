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
    /// A sample `x_k` taken at `t_k` (the input is updated here; on a network, `x_k` is the
    /// state measured, before quantization, and the input is updated when its packet arrives,
    /// [`PacketEvent::Applied`]).
    fn on_sample(&mut self, _t: f64, _x: &[f64]) {}
    /// For a `dynamic` strategy: its internal variable `eta` at the sampling instant `t`,
    /// reported just before [`Observer::on_sample`] of that instant.
    fn on_eta(&mut self, _t: f64, _eta: f64) {}
    /// An accepted integration step ending at `t` with state `x`.
    fn on_step(&mut self, _t: f64, _x: &[f64]) {}
    /// The dense output of that step (called just before [`Observer::on_step`]).
    fn on_dense(&mut self, _step: &DenseStep<'_>) {}
    /// On a network: a packet was sent, applied or discarded.
    fn on_packet(&mut self, _event: &PacketEvent) {}
}

/// What happened to a packet of a run over a network ([`Observer::on_packet`]); packets are
/// numbered from 0, one per sampling instant.
#[derive(Debug, Clone, PartialEq)]
pub enum PacketEvent {
    /// Packet `seq` was sent at `t` (the sampling instant); `arrival` is `None` when it is
    /// lost.
    Sent {
        /// Its number.
        seq: u64,
        /// The sampling instant [s].
        t: f64,
        /// When it arrives [s], `None` when lost.
        arrival: Option<f64>,
    },
    /// Packet `seq` arrived at `t` and its input `u` was applied.
    Applied {
        /// Its number.
        seq: u64,
        /// The arrival [s].
        t: f64,
        /// The input applied from `t` on.
        u: Vec<f64>,
    },
    /// Packet `seq` arrived at `t` after a newer one had been applied: discarded.
    Stale {
        /// Its number.
        seq: u64,
        /// The arrival [s].
        t: f64,
    },
}

/// One accepted step as an observer sees it: the state `x(t)` for `t` in `[t0, t1]` from the
/// integrator's continuous extension (order 4, the interpolant the event search works on),
/// and the input applied during the step.
pub struct DenseStep<'s> {
    /// Start of the step [s].
    pub t0: f64,
    /// End of the step [s] (exactly the stop time when the step landed on one).
    pub t1: f64,
    integ: &'s Dopri5,
    input: &'s dyn Fn(&[f64], &mut [f64]),
}

impl<'s> DenseStep<'s> {
    pub(crate) fn new(integ: &'s Dopri5, input: &'s dyn Fn(&[f64], &mut [f64])) -> Self {
        DenseStep { t0: integ.step_t0, t1: integ.t, integ, input }
    }

    /// `x(t)` into `out` (its length: the number of states), `t` in `[t0, t1]`.
    pub fn state(&self, t: f64, out: &mut [f64]) {
        let theta = ((t - self.t0) / self.integ.step_h).clamp(0.0, 1.0);
        self.integ.dense_eval(theta, out);
    }

    /// The input `u` applied at the state `x` during this step: the held `u_k`, or
    /// `kappa(x)` under continuous control.
    pub fn input(&self, x: &[f64], u: &mut [f64]) {
        (self.input)(x, u)
    }
}

/// The state and input of one run on a uniform time grid, row-major.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Grid {
    /// `t_j = j dt`.
    pub t: Vec<f64>,
    /// `x(t_j)`, `n` values a row.
    pub x: Vec<f64>,
    /// `u(t_j)`, `m` values a row.
    pub u: Vec<f64>,
}

/// Records the samples `(t_k, x_k)` and the state and input on the grid `t_j = j dt`,
/// `j = 0..=J`, `J = floor(T/dt)` (`T/dt` within `1e-9` of an integer counts as that integer,
/// so that the horizon is on the grid), from the dense output, not re-simulated: a grid point
/// in `[t0, t1)` of a step takes that step's interpolant and input (at a sampling instant,
/// the new input); the horizon, the last step's end. A run that stops early has the points
/// up to its end.
#[derive(Debug, Clone)]
pub struct GridRecorder {
    dt: f64,
    horizon: f64,
    count: usize,
    /// Scratch for one grid point's state and input.
    x: Vec<f64>,
    u: Vec<f64>,
    /// `(t_k, x_k)`.
    pub samples: Vec<(f64, Vec<f64>)>,
    /// The grid values so far.
    pub grid: Grid,
}

impl GridRecorder {
    /// The number of grid points on `[0, horizon]` with step `dt`.
    pub fn points(dt: f64, horizon: f64) -> usize {
        let ratio = horizon / dt;
        let j = if (ratio - ratio.round()).abs() <= 1e-9 * ratio.max(1.0) { ratio.round() } else { ratio.floor() };
        j as usize + 1
    }

    /// A recorder for a system of `n` states and `m` inputs.
    pub fn new(dt: f64, horizon: f64, n: usize, m: usize) -> Self {
        let count = Self::points(dt, horizon);
        GridRecorder { dt, horizon, count, x: vec![0.0; n], u: vec![0.0; m], samples: Vec::new(), grid: Grid::default() }
    }
}

impl Observer for GridRecorder {
    fn on_sample(&mut self, t: f64, x: &[f64]) {
        self.samples.push((t, x.to_vec()));
    }
    fn on_dense(&mut self, step: &DenseStep<'_>) {
        let last = step.t1 >= self.horizon;
        while self.grid.t.len() < self.count {
            let t = (self.grid.t.len() as f64 * self.dt).min(self.horizon);
            if !(t < step.t1 || (last && t <= step.t1)) {
                break;
            }
            step.state(t, &mut self.x);
            step.input(&self.x, &mut self.u);
            self.grid.t.push(t);
            self.grid.x.extend_from_slice(&self.x);
            self.grid.u.extend_from_slice(&self.u);
        }
    }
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

/// What the deviation of a run is measured against.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Reference {
    /// The sample `x_k` the integration holds (without a network).
    Sample,
    /// Nothing yet: on a network, before the first packet arrived.
    Pending,
    /// On a network, the (quantized) sample of the packet last applied.
    Applied(Vec<f64>),
}

/// The largest deviation `|x_k - x(t)|` of a sampled run, on the dense output, and the worst
/// instant of a monitored rule; on a network `x_k` is the sample last applied
/// ([`Reference`]).
pub(crate) struct Deviation<'a> {
    /// Whether the run is sampled (a continuous run has no `x_k`).
    sampled: bool,
    /// What `x_k` is.
    pub(crate) reference: Reference,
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
        Deviation { sampled, reference: Reference::Sample, max2: 0.0, t: 0.0, rule, worst: None }
    }
}

impl StepWatch for Deviation<'_> {
    #[inline]
    fn step(&mut self, integ: &Dopri5, xk: &[f64], theta_end: f64) {
        if !self.sampled {
            return;
        }
        let xk = match &self.reference {
            Reference::Sample => xk,
            Reference::Pending => return,
            Reference::Applied(x) => &x[..],
        };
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
