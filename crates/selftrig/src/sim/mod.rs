//! The sampled-data simulator: one loop that integrates the plant under sample and hold,
//! stops exactly at every sampling instant and disturbance switch, locates events on the dense
//! output, integrates the cost with the state, and returns the outcome as data.
//!
//! The loop is a small state machine, `Run`: at each sample `t_k` it takes `x_k`
//! (`Run::sample`), asks the strategy when the next sample is due (`Run::next_due`),
//! integrates to then or to the event (`Run::integrate_to`, on the `integration` module's
//! `Integration`, which the nominal prediction of the `prediction` module shares), and
//! closes the interval; `Run::finish` turns it into a [`RunResult`]. Event functions live in
//! `events`, observers and the monitor in [`observe`], typed errors in [`error`].

// `!(a < b)` is used on purpose: it is true for NaN, which must count as failure.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

pub mod bernstein;
pub mod error;
mod events;
mod integration;
pub mod network;
pub mod observe;
pub mod ode;
mod prediction;

use std::ops::ControlFlow;

use crate::model::{Disturbances, System};
use crate::sim::error::{DivergenceReason, IntervalError, PredictionError, ZenoReason};
use crate::sim::events::{norm, DynamicWatch, EventWatch};
use crate::sim::integration::{Integration, Rhs, Stop, Switches};
use crate::sim::network::{Link, NetworkModel, Packet, SamplerSite};
pub use crate::sim::observe::{DenseStep, Grid, GridRecorder, Monitor, Observer, PacketEvent, Quiet, RuleCheck, SampleRecorder, TrajectoryRecorder};
use crate::sim::observe::{Deviation, Reference};
use crate::sim::ode::Tolerances;
use crate::sim::prediction::Prediction;
use crate::strategy::{EventRule, SelfTrigger, Strategy};

/// Settings of one simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Horizon `T` [s].
    pub horizon: f64,
    /// Weight `q` of `|x|^2` in the cost.
    pub state_weight: f64,
    /// Weight `r` of `|u|^2` in the cost.
    pub input_weight: f64,
    /// Integrator tolerances.
    pub tolerances: Tolerances,
    /// `diverged` when `|x|` passes this bound.
    pub divergence_bound: f64,
    /// `zeno` when an interval is shorter than this [s].
    pub zeno_floor: f64,
    /// `zeno` when there are more updates than this; also the cap the pace check of every
    /// [`PACE_STRIDE`] updates projects against.
    pub max_updates: u64,
    /// `failed` when a run (with its nominal predictions) takes more integrator steps than
    /// this, accepted and rejected.
    pub max_steps: u64,
}

/// Updates between two pace checks of a run (see [`Settings::max_updates`]).
pub const PACE_STRIDE: u64 = 1024;

impl Default for Settings {
    fn default() -> Self {
        Settings {
            horizon: 10.0,
            state_weight: 1.0,
            input_weight: 1.0,
            tolerances: Tolerances::default(),
            divergence_bound: 1e6,
            zeno_floor: 1e-12,
            max_updates: 1_000_000,
            max_steps: 10_000_000,
        }
    }
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    /// Reached the horizon.
    Ok,
    /// `|x|` passed the divergence bound (or became non-finite) at `t`; or, with a reason,
    /// it grows at a pace that would not reach the bound within the update cap.
    Diverged {
        /// Time [s].
        t: f64,
        /// `None` when the bound was passed; else why the run was ended before.
        reason: Option<String>,
    },
    /// Intervals collapsed at `t`.
    Zeno {
        /// Time [s].
        t: f64,
        /// Which limit was hit.
        reason: String,
    },
    /// The integrator or the sampler failed at `t`.
    Failed {
        /// Time [s].
        t: f64,
        /// What failed.
        reason: String,
    },
}

impl Status {
    /// The status word: `ok`, `diverged`, `zeno`, `failed`.
    pub fn word(&self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Diverged { .. } => "diverged",
            Status::Zeno { .. } => "zeno",
            Status::Failed { .. } => "failed",
        }
    }
    /// Whether the run reached the horizon.
    pub fn is_ok(&self) -> bool {
        matches!(self, Status::Ok)
    }
}

/// The outcome of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// Initial state.
    pub x0: Vec<f64>,
    /// `J = int_0^T q |x|^2 + r |u|^2 dt`, integrated with the state.
    pub cost: f64,
    /// Control updates, `t = 0` included.
    pub updates: u64,
    /// The time the run ran over the intervals it ran: `horizon / updates` for a run that
    /// ended `ok` (the last interval cut by the horizon); `t_end / updates` for a run that
    /// stopped inside an interval, `t_end / (updates - 1)` for one that stopped at a sampling
    /// instant (`None` for `continuous` and for a run that stopped at `t = 0`).
    pub mean_interval: Option<f64>,
    /// Smallest complete interval (the last one, cut by the horizon, excluded).
    pub min_interval: Option<f64>,
    /// Largest complete interval.
    pub max_interval: Option<f64>,
    /// Largest `|x_k - x(t)|` at any instant, on the dense output.
    pub max_deviation: f64,
    /// State at the end of the run.
    pub final_state: Vec<f64>,
    /// Time the run ended (the horizon when `ok`).
    pub t_end: f64,
    /// How it ended.
    pub status: Status,
    /// Time at which the largest deviation occurred.
    pub max_deviation_t: f64,
    /// The worst instant of the monitored event rule, when one was monitored
    /// ([`Monitor::rule`]).
    pub rule_check: Option<RuleCheck>,
    /// Right-hand-side evaluations.
    pub evaluations: u64,
    /// Updates whose interval a `region-table` strategy took from its fallback formula (no
    /// box of its table held `x_k`); 0 for every other strategy.
    pub fallback_updates: u64,
    /// On a network ([`Simulator::run_on_network`]): packets sent (one per update); 0
    /// without one.
    pub packets_sent: u64,
    /// Packets lost.
    pub packets_lost: u64,
    /// Packets that arrived after a newer one had been applied (discarded).
    pub packets_stale: u64,
    /// The largest delay of a packet that arrived within the horizon (applied or stale)
    /// [s]; 0 without a network.
    pub max_delay: f64,
    /// For a `dynamic` strategy, its internal variable `eta` at the end of the run (`None`
    /// for every other kind).
    pub eta: Option<f64>,
}

/// A plant, its disturbances and its parameter values, ready to simulate.
pub struct Simulator<'a, S: System> {
    /// Plant and controller.
    pub system: &'a S,
    /// Disturbance profiles.
    pub disturbances: &'a Disturbances,
    /// Parameters the plant runs with.
    pub actual: &'a [f64],
    /// Parameters the controller and samplers use.
    pub nominal: &'a [f64],
    /// Settings.
    pub settings: &'a Settings,
}

impl<S: System> Simulator<'_, S> {
    /// Simulate one run from `x0` under `strategy`.
    pub fn run<O: Observer + ?Sized>(&self, strategy: &Strategy, x0: &[f64], obs: &mut O) -> RunResult {
        self.run_monitored(strategy, x0, obs, &Monitor::default())
    }

    /// Simulate one run, also checking `monitor.rule` at every instant and letting the actual
    /// parameters follow `monitor.parameter_path`.
    pub fn run_monitored<O: Observer + ?Sized>(&self, strategy: &Strategy, x0: &[f64], obs: &mut O, monitor: &Monitor<'_>) -> RunResult {
        self.run_on_network(strategy, x0, obs, monitor, None)
    }

    /// [`Simulator::run_monitored`] with the loop closed over `network` (`Some((network,
    /// job))`, `job` the run's number, which seeds its delays and losses,
    /// [`NetworkModel::rng`]); `None`: no network, the input switches at the sampling instants.
    /// A `continuous` strategy ignores the network.
    pub fn run_on_network<O: Observer + ?Sized>(
        &self,
        strategy: &Strategy,
        x0: &[f64],
        obs: &mut O,
        monitor: &Monitor<'_>,
        network: Option<(&NetworkModel, u64)>,
    ) -> RunResult {
        let mut run = Run::new(self, strategy, x0, monitor);
        if let Some((net, job)) = network.filter(|_| strategy.is_sampled()) {
            run.connect(net, job);
        }
        let status = loop {
            if let ControlFlow::Break(status) = run.interval(obs) {
                break status;
            }
        };
        run.finish(x0, status)
    }

    /// The first time, within `(0, cap]`, at which `rule` fires along the *nominal* model
    /// (nominal parameters, no disturbance) from `xk` with `u = kappa(xk)` held; `cap` when it
    /// does not fire before. This is the interval of a `model-prediction` strategy.
    pub fn predict_event(&self, rule: &EventRule, xk: &[f64], cap: f64) -> Result<f64, PredictionError> {
        let mut pr = Prediction::new(self, rule, xk);
        pr.hold(xk);
        pr.first_event(xk, cap, self.settings.max_steps)
    }

    /// `|f_n(x_k, u_k)|`: the nominal field (nominal parameters, `w = 0`) with the input
    /// `u_k = kappa(x_k)` (the held input of `rhs`, or on a network the input of the sample
    /// just sent). `scratch` holds `[x | u | w | eta]` and then `n` entries for the field; it
    /// is allocated once per run.
    fn nominal_field_norm(&self, rhs: &Rhs<'_, S>, xk: &[f64], uk: &[f64], scratch: &mut [f64]) -> f64 {
        let d = self.system.dims();
        let (z, out) = scratch.split_at_mut(rhs.zp.len());
        z.copy_from_slice(&rhs.zp);
        z[..d.n].copy_from_slice(xk);
        z[d.n..d.n + d.m].copy_from_slice(uk);
        z[d.n + d.m..d.n + d.m + d.nw].fill(0.0);
        z[d.n + d.m + d.nw..].copy_from_slice(self.nominal);
        self.system.field(z, out);
        norm(out)
    }
}

/// One run in progress: the simulator loop's state between samples. Each call of
/// [`Run::interval`] takes a sample and integrates to the next; `Break` carries how the run
/// ended.
struct Run<'r, S: System> {
    sim: &'r Simulator<'r, S>,
    strategy: &'r Strategy,
    /// The plant with the actual parameters, its integrator and the sample `x_k`.
    go: Integration<'r, S>,
    /// The event rule of an `event` strategy.
    events: Option<EventWatch<'r>>,
    /// The rule of a `petc` strategy, checked at `t_k + i h` only (never searched between).
    checks: Option<EventWatch<'r>>,
    /// The rule of a `dynamic` strategy, whose `eta` is `y[n + 1]` of the integration.
    dynamic: Option<DynamicWatch<'r>>,
    /// The nominal prediction of a `model-prediction` strategy.
    prediction: Option<Prediction<'r, S>>,
    deviation: Deviation<'r>,
    /// Scratch for functional samplers: `[r | eta_nominal]`.
    nu_scratch: Vec<f64>,
    /// Scratch for `|f_n(x_k)|`: `[x | u | w | eta | f]`.
    fn_scratch: Vec<f64>,
    updates: u64,
    /// Updates whose interval came from a region table's fallback.
    fallback_updates: u64,
    min_interval: f64,
    max_interval: f64,
    /// The last sampling instant.
    t_k: f64,
    /// `(updates, |x|, t, flagged)` at the last pace check.
    pace: (u64, f64, f64, bool),
    /// `|x_0|`.
    x0_norm: f64,
    /// The network, when the loop is closed over one.
    link: Option<Link<'r>>,
    /// On a network: the input of the sample just sent, `kappa(q(x_k))`, and the arrival of
    /// its packet (`None`: lost).
    sent: (Vec<f64>, Option<f64>),
}

impl<'r, S: System> Run<'r, S> {
    fn new(sim: &'r Simulator<'r, S>, strategy: &'r Strategy, x0: &[f64], monitor: &Monitor<'r>) -> Self {
        let set = sim.settings;
        let mut rhs = Rhs::new(sim.system, x0, sim.actual, sim.nominal, !strategy.is_sampled(), set.state_weight, set.input_weight);
        // A dynamic rule's eta is integrated with the plant: y = [x | J | eta].
        let eta0: &[f64] = match strategy {
            Strategy::Dynamic(d) => {
                rhs = rhs.with_margin(&d.g, d.lambda, x0, sim.nominal);
                std::slice::from_ref(&d.eta0)
            }
            _ => &[],
        };
        let switches = Switches::new(sim.disturbances, monitor.parameter_path, set.horizon);
        switches.apply(0.0, &mut rhs);
        let mut go = Integration::new(rhs, switches, x0, eta0, set.tolerances, set.divergence_bound);
        go.rhs.hold(x0);
        go.h = go.initial_step(set.horizon);
        let fn_scratch = vec![0.0; go.rhs.zp.len() + x0.len()];
        Run {
            sim,
            strategy,
            go,
            events: match strategy {
                Strategy::Event(rule) => Some(EventWatch::new(rule, x0, sim.nominal)),
                _ => None,
            },
            checks: match strategy {
                Strategy::Petc { rule, .. } => Some(EventWatch::new(rule, x0, sim.nominal)),
                _ => None,
            },
            dynamic: match strategy {
                Strategy::Dynamic(d) => Some(DynamicWatch::new(d, x0, sim.nominal)),
                _ => None,
            },
            prediction: match strategy {
                Strategy::ModelPrediction { rule, .. } => Some(Prediction::new(sim, rule, x0)),
                _ => None,
            },
            deviation: Deviation::new(strategy.is_sampled(), monitor.rule),
            nu_scratch: [&[0.0][..], sim.nominal].concat(),
            fn_scratch,
            updates: 0,
            fallback_updates: 0,
            min_interval: f64::INFINITY,
            max_interval: f64::NEG_INFINITY,
            t_k: 0.0,
            pace: (0, norm(x0), 0.0, false),
            x0_norm: norm(x0),
            link: None,
            sent: (Vec::new(), None),
        }
    }

    /// Close the loop over `net` for run `job`: the input before the first arrival is the
    /// network's initial input (zero when not given), and no deviation is measured until
    /// then.
    fn connect(&mut self, net: &'r NetworkModel, job: u64) {
        let m = self.go.rhs.input().len();
        let u0 = net.initial_input.clone().unwrap_or_else(|| vec![0.0; m]);
        self.go.rhs.set_input(&u0);
        self.go.integ.invalidate();
        self.deviation.reference = Reference::Pending;
        self.link = Some(Link::new(net, job));
    }

    /// One sampling interval `[t_k, t_{k+1})`.
    fn interval<O: Observer + ?Sized>(&mut self, obs: &mut O) -> ControlFlow<Status> {
        let horizon = self.sim.settings.horizon;
        self.sample(obs)?;
        if let Strategy::Petc { period, heartbeat, .. } = *self.strategy {
            return self.petc_interval(period, heartbeat, obs);
        }
        let t_next = self.next_due()?;
        let fired = self.integrate_to(t_next.min(horizon), obs)?;
        if !fired && self.go.integ.t >= horizon {
            return ControlFlow::Break(Status::Ok);
        }
        self.close_interval()
    }

    /// A PETC interval: integrate to each check instant `t_k + i h`, `i = 1, 2, ...` (landing
    /// exactly on it; no event search between checks), and close the interval at the first
    /// `i` where the rule fires, `g(x(t_k + i h), x_k) > 0`, or at `i = heartbeat`. The rule is
    /// checked at the sensor against the sample it sent (on a network, quantized), like an
    /// `event` rule. A check at or after the horizon ends the run.
    fn petc_interval<O: Observer + ?Sized>(&mut self, period: f64, heartbeat: u64, obs: &mut O) -> ControlFlow<Status> {
        let horizon = self.sim.settings.horizon;
        let n = self.go.xk.len();
        self.above_floor(period, "check period")?;
        let (mut i, mut t_prev): (u64, f64) = (1, self.t_k);
        loop {
            // The i-th check instant: t_k + i h (one rounding, no accumulated sum).
            let t_check = self.t_k + i as f64 * period;
            if !(t_check > t_prev) {
                // h below the resolution of the time at t_k: no check would advance it.
                let floor = self.sim.settings.zeno_floor;
                return zeno(t_prev, ZenoReason::BelowFloor { what: "check interval", h: t_check - t_prev, floor });
            }
            t_prev = t_check;
            self.integrate_to(t_check.min(horizon), obs)?;
            if !(t_check < horizon) {
                return ControlFlow::Break(Status::Ok);
            }
            let fires = self.checks.as_mut().expect("petc rule").fires_at(&self.go.integ.y[..n], &self.go.xk);
            if fires || i >= heartbeat {
                return self.close_interval();
            }
            i += 1;
        }
    }

    /// Sample at `t_k`: `x_k`, and `u_k = kappa(x_k)` held.
    fn sample<O: Observer + ?Sized>(&mut self, obs: &mut O) -> ControlFlow<Status> {
        let n = self.go.xk.len();
        integration::copy_small(&mut self.go.xk, &self.go.integ.y[..n]);
        self.updates += 1;
        if let Some(eta) = self.eta() {
            obs.on_eta(self.t_k, eta);
        }
        obs.on_sample(self.t_k, &self.go.xk);
        let max = self.sim.settings.max_updates;
        if self.updates > max {
            return zeno(self.t_k, ZenoReason::TooManyUpdates { max });
        }
        if self.link.is_some() {
            self.transmit(obs);
        } else if self.strategy.is_sampled() {
            self.go.rhs.hold(&self.go.xk);
            self.go.integ.invalidate();
        }
        if self.dynamic.is_some() {
            // g compares with the sample the sensor took (on a network, quantized and sent).
            self.go.rhs.set_margin_sample(&self.go.xk);
            self.go.integ.invalidate();
        }
        ControlFlow::Continue(())
    }

    /// `eta` of a `dynamic` strategy now, `y[n + 1]`; `None` for other kinds.
    fn eta(&self) -> Option<f64> {
        self.dynamic.as_ref().map(|_| self.go.integ.y[self.go.xk.len() + 1])
    }

    /// On a network: quantize `x_k` (what the sampler, the controller and the event rule
    /// see), send it with `kappa(q(x_k))`, and apply what arrives at `t_k` (a packet without
    /// delay, or an older one arriving now).
    fn transmit<O: Observer + ?Sized>(&mut self, obs: &mut O) {
        let Some(link) = self.link.as_mut() else { return };
        let y = self.go.xk.clone();
        link.net.quantize(&y, &mut self.go.xk);
        // kappa(q(x_k)) without touching the held input.
        let held = self.go.rhs.input().to_vec();
        self.go.rhs.hold(&self.go.xk);
        self.sent.0.clear();
        self.sent.0.extend_from_slice(self.go.rhs.input());
        self.go.rhs.set_input(&held);
        let seq = link.next_seq();
        self.sent.1 = link.send(self.t_k, &self.go.xk, &self.sent.0, self.sim.settings.horizon);
        obs.on_packet(&PacketEvent::Sent { seq, t: self.t_k, arrival: self.sent.1 });
        self.deliver(self.t_k, obs);
    }

    /// Apply the newest packet arriving at or before `t` (see [`Link::deliver`]).
    fn deliver<O: Observer + ?Sized>(&mut self, t: f64, obs: &mut O) {
        let Some(link) = self.link.as_mut() else { return };
        let mut seen = |p: &Packet, stale: bool| {
            let event = if stale { PacketEvent::Stale { seq: p.seq, t: p.arrival } } else { PacketEvent::Applied { seq: p.seq, t: p.arrival, u: p.u.clone() } };
            obs.on_packet(&event);
        };
        if let Some(Packet { x, u, .. }) = link.deliver(t, &mut seen) {
            self.go.rhs.set_input(&u);
            self.go.integ.invalidate();
            self.deviation.reference = Reference::Applied(x);
        }
    }

    /// When the next sample is due: `t_k + h_k` for computed intervals (self-triggered and
    /// predicted, above the Zeno floor) and periodic sampling, `+inf` for event rules (whose
    /// `g(t_k) < 0` is checked here) and continuous control.
    fn next_due(&mut self) -> ControlFlow<Status, f64> {
        let (t_k, horizon) = (self.t_k, self.sim.settings.horizon);
        let t_next = match self.strategy {
            Strategy::Periodic { period } => t_k + period,
            Strategy::SelfTriggered(s) => match self.self_triggered(s) {
                Ok(h) => t_k + self.above_floor(h, "interval")?,
                Err(e) => return ControlFlow::Break(Status::Failed { t: t_k, reason: e.to_string() }),
            },
            Strategy::ModelPrediction { max_interval, .. } => {
                let budget = self.step_budget();
                let pr = self.prediction.as_mut().expect("prediction state");
                // On a network the held input may be an older one: the prediction is of u_k.
                pr.set_input(if self.link.is_some() { &self.sent.0 } else { self.go.rhs.input() });
                match pr.first_event(&self.go.xk, max_interval.min(horizon - t_k), budget) {
                    Ok(h) => t_k + self.above_floor(h, "predicted interval")?,
                    Err(e @ PredictionError::Step(_)) => return ControlFlow::Break(Status::Failed { t: t_k, reason: e.to_string() }),
                    Err(e) => return zeno(t_k, e.into()),
                }
            }
            _ => f64::INFINITY,
        };
        let t_next = match self.link.as_mut() {
            Some(link) if link.net.sampler == SamplerSite::Controller && t_next.is_finite() => link.controller_next(t_k, t_next - t_k, self.sent.1),
            _ => t_next,
        };
        // Event rules: g(t_k) < 0 is required (the rule fires when g rises through zero).
        if let Some(Err(e)) = self.events.as_mut().map(|ev| ev.start(&self.go.xk)) {
            return zeno(t_k, e.into());
        }
        // The dynamic rule: eta + theta g(t_k) > 0 is required (it fires when it falls to zero).
        let eta = self.eta();
        if let Some(Err(e)) = self.dynamic.as_mut().zip(eta).map(|(d, eta)| d.start(&self.go.xk, eta)) {
            return zeno(t_k, e.into());
        }
        ControlFlow::Continue(t_next)
    }

    /// A self-triggered interval `h(x_k)`.
    fn self_triggered(&mut self, s: &SelfTrigger) -> Result<f64, IntervalError> {
        let fn_norm = if s.needs_nominal_field() {
            let uk = if self.link.is_some() { &self.sent.0[..] } else { self.go.rhs.input() };
            self.sim.nominal_field_norm(&self.go.rhs, &self.go.xk, uk, &mut self.fn_scratch)
        } else {
            0.0
        };
        let h = match s {
            SelfTrigger::RegionTable(t) => {
                let (h, fell_back) = t.interval(&self.go.xk, &mut self.nu_scratch);
                self.fallback_updates += u64::from(fell_back);
                // A fallback formula may also be infinite somewhere: no interval either.
                if h.is_infinite() {
                    return Err(IntervalError::NotPositive { h });
                }
                h
            }
            _ => s.interval(&self.go.xk, &mut self.nu_scratch, fn_norm).map_err(IntervalError::Sampler)?,
        };
        if h.is_nan() || h <= 0.0 {
            return Err(IntervalError::NotPositive { h });
        }
        Ok(h)
    }

    /// `h`, when it is not below the Zeno floor.
    fn above_floor(&self, h: f64, what: &'static str) -> ControlFlow<Status, f64> {
        let floor = self.sim.settings.zeno_floor;
        if h < floor {
            return zeno(self.t_k, ZenoReason::BelowFloor { what, h, floor });
        }
        ControlFlow::Continue(h)
    }

    /// Integrate to `t_stop` (or to the event), watching the deviation, landing on every
    /// packet arrival before `t_stop` to apply it; whether an event ended the interval.
    fn integrate_to<O: Observer + ?Sized>(&mut self, t_stop: f64, obs: &mut O) -> ControlFlow<Status, bool> {
        loop {
            let arrival = self.link.as_ref().map_or(f64::INFINITY, Link::next_arrival);
            if !(arrival < t_stop) {
                return self.integrate_piece(t_stop, obs);
            }
            if self.integrate_piece(arrival, obs)? {
                return ControlFlow::Continue(true);
            }
            self.deliver(arrival, obs);
        }
    }

    /// [`Run::integrate_to`] without arrivals.
    fn integrate_piece<O: Observer + ?Sized>(&mut self, t_stop: f64, obs: &mut O) -> ControlFlow<Status, bool> {
        let horizon = self.sim.settings.horizon;
        self.go.max_steps = self.go.steps.saturating_add(self.step_budget());
        let stop = match self.dynamic.as_mut() {
            Some(d) => self.go.integrate_to(t_stop, Some(d), horizon, &mut self.deviation, obs),
            None => self.go.integrate_to(t_stop, self.events.as_mut(), horizon, &mut self.deviation, obs),
        };
        match stop {
            Ok(Stop::Reached) => ControlFlow::Continue(false),
            Ok(Stop::Event { theta, t }) => {
                self.go.redo_to(theta, t);
                // Divergence is checked on the step up to the event too.
                if self.go.diverged() {
                    return ControlFlow::Break(Status::Diverged { t, reason: None });
                }
                self.go.report_step(obs);
                ControlFlow::Continue(true)
            }
            Ok(Stop::Diverged { t }) => ControlFlow::Break(Status::Diverged { t, reason: None }),
            Err(e) => ControlFlow::Break(Status::Failed { t: e.t(), reason: e.to_string() }),
        }
    }

    /// Integrator steps left for this run, its nominal predictions included.
    fn step_budget(&self) -> u64 {
        let used = self.go.steps + self.prediction.as_ref().map_or(0, |p| p.steps());
        self.sim.settings.max_steps.saturating_sub(used)
    }

    /// A complete interval `[t_k, t_{k+1})`: checked against the Zeno floor and counted.
    fn close_interval(&mut self) -> ControlFlow<Status> {
        let t_new = self.go.integ.t;
        let h = t_new - self.t_k;
        let floor = self.sim.settings.zeno_floor;
        if h < floor {
            return zeno(t_new, ZenoReason::BelowFloor { what: "interval", h, floor });
        }
        self.min_interval = self.min_interval.min(h);
        self.max_interval = self.max_interval.max(h);
        self.t_k = t_new;
        #[allow(clippy::manual_is_multiple_of)] // `is_multiple_of` needs Rust 1.87; the MSRV is 1.81
        if self.updates % PACE_STRIDE == 0 {
            self.check_pace()?;
        }
        ControlFlow::Continue(())
    }

    /// The pace check, every [`PACE_STRIDE`] updates: the run is ended early when, at the
    /// pace of the last stride, it would reach neither the horizon (at the stride's mean
    /// interval `h`) nor the divergence bound (`|x|` growing linearly in updates, as under a
    /// sampler whose intervals shrink like `1/|x|`) within `max_updates`, at this check and
    /// the one before: `diverged` with the reason when `|x|` has grown tenfold from
    /// `|x_0| > 0`, else `zeno`. Either way the run could not have ended `ok` unless its
    /// intervals grew again by orders of magnitude.
    fn check_pace(&mut self) -> ControlFlow<Status> {
        let set = self.sim.settings;
        let n = self.go.xk.len();
        let (u, r, t) = (self.updates, norm(&self.go.integ.y[..n]), self.t_k);
        let (u0, r0, t0, flagged_before) = self.pace;
        let stride = (u - u0) as f64;
        let h = (t - t0) / stride;
        let max = set.max_updates as f64;
        let to_horizon = u as f64 + (set.horizon - t) / h;
        let slope = (r - r0) / stride;
        let to_bound = if slope > 0.0 { u as f64 + (set.divergence_bound - r) / slope } else { f64::INFINITY };
        let flagged = to_horizon > max && to_bound > max;
        self.pace = (u, r, t, flagged);
        if !(flagged && flagged_before) {
            return ControlFlow::Continue(());
        }
        let (max, x0) = (set.max_updates, self.x0_norm);
        if x0 > 0.0 && r >= 10.0 * x0 {
            let reason = DivergenceReason::Pace { x0, x: r, updates: u, h, to_horizon, bound: set.divergence_bound, max };
            return ControlFlow::Break(Status::Diverged { t, reason: Some(reason.to_string()) });
        }
        zeno(t, ZenoReason::Pace { h, projected: to_horizon, max })
    }

    /// The outcome of the run from `x0`, ended by `status`.
    fn finish(self, x0: &[f64], status: Status) -> RunResult {
        let n = x0.len();
        let integ = &self.go.integ;
        let sampled = self.strategy.is_sampled();
        let finite = |v: f64| if v.is_finite() && sampled { Some(v) } else { None };
        // The intervals the run spent time in: one per update, but for a run that ended at a
        // sampling instant (stopped there), whose last update began no interval.
        let intervals = self.updates - u64::from(self.updates > 0 && integ.t == self.t_k);
        RunResult {
            x0: x0.to_vec(),
            cost: integ.y[n],
            updates: self.updates,
            mean_interval: (sampled && intervals > 0).then(|| integ.t / intervals as f64),
            min_interval: finite(self.min_interval),
            max_interval: finite(self.max_interval),
            max_deviation: self.deviation.max2.sqrt(),
            max_deviation_t: self.deviation.t,
            rule_check: self.deviation.worst,
            final_state: integ.y[..n].to_vec(),
            t_end: integ.t,
            status,
            evaluations: integ.evaluations,
            fallback_updates: self.fallback_updates,
            packets_sent: self.link.as_ref().map_or(0, |l| l.sent),
            packets_lost: self.link.as_ref().map_or(0, |l| l.lost),
            packets_stale: self.link.as_ref().map_or(0, |l| l.stale),
            max_delay: self.link.as_ref().map_or(0.0, |l| l.max_delay),
            eta: self.eta(),
        }
    }
}

/// The run ends as `zeno` at `t`.
fn zeno<T>(t: f64, reason: ZenoReason) -> ControlFlow<Status, T> {
    ControlFlow::Break(Status::Zeno { t, reason: reason.to_string() })
}
