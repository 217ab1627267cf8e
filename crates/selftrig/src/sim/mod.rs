//! The sampled-data simulator: one loop that integrates the plant under sample and hold,
//! stops exactly at every sampling instant and disturbance switch, locates events on the dense
//! output, integrates the cost with the state, and returns the outcome as data.

// `!(a < b)` is used on purpose: it is true for NaN, which must count as failure.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

pub mod bernstein;
pub mod ode;

use crate::model::{Disturbances, System};
use crate::sim::ode::{Dopri5, StepOutcome, Tolerances};
use crate::sim::bernstein::{first_nonneg, max_on, quartic_range, Enclosure, Poly8};
use crate::strategy::{EventRule, SelfTrigger, Strategy};
use selftrig_expr::Interval;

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
    /// `zeno` when there are more updates than this.
    pub max_updates: u64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            horizon: 10.0,
            state_weight: 1.0,
            input_weight: 1.0,
            tolerances: Tolerances::default(),
            divergence_bound: 1e6,
            zeno_floor: 1e-12,
            max_updates: 10_000_000,
        }
    }
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    /// Reached the horizon.
    Ok,
    /// `|x|` passed the divergence bound (or became non-finite) at `t`.
    Diverged {
        /// Time [s].
        t: f64,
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
    /// `horizon / updates` (`None` for `continuous`).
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
}

/// The worst instant of a monitored event rule `|x_k - x| <= c |x|` (relative) or
/// `|x_k - x| <= delta` (Lebesgue), over the dense output of a whole run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RuleCheck {
    /// `|x_k - x|` divided by its allowed value (`c |x|` or `delta`) at the worst instant:
    /// the rule holds when this is at most 1.
    pub ratio: f64,
    /// `|x_k - x|` minus its allowed value there (state units).
    pub excess: f64,
    /// The worst instant [s].
    pub t: f64,
}

/// What a run is watched for besides its own strategy, and how its parameters vary.
#[derive(Debug, Clone, Default)]
pub struct Monitor<'a> {
    /// Check this rule at every instant (on the dense output); `relative` and `lebesgue`.
    pub rule: Option<&'a EventRule>,
    /// Time-varying actual parameters: `(from, eta)` pieces sorted by `from`, the first at 0;
    /// empty for the constant [`Simulator::actual`].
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

/// The right-hand side of `[x | J]` under a held input (or continuous control).
struct Rhs<'a, S: System> {
    system: &'a S,
    n: usize,
    m: usize,
    /// `[x | u | w | eta_actual]`.
    zp: Vec<f64>,
    /// `[x | eta_nominal]`.
    zc: Vec<f64>,
    continuous: bool,
    q: f64,
    r: f64,
}

impl<S: System> Rhs<'_, S> {
    #[inline]
    fn eval(&mut self, y: &[f64], dy: &mut [f64]) {
        let n = self.n;
        self.zp[..n].copy_from_slice(&y[..n]);
        if self.continuous {
            self.zc[..n].copy_from_slice(&y[..n]);
            self.system.control(&self.zc, &mut self.zp[n..n + self.m]);
        }
        self.system.field(&self.zp, &mut dy[..n]);
        let x2: f64 = y[..n].iter().map(|v| v * v).sum();
        let u2: f64 = self.zp[n..n + self.m].iter().map(|v| v * v).sum();
        dy[n] = self.q * x2 + self.r * u2;
    }

    /// Sample: `u = kappa(x_k)`.
    fn hold(&mut self, xk: &[f64]) {
        let n = self.n;
        self.zc[..n].copy_from_slice(xk);
        self.system.control(&self.zc, &mut self.zp[n..n + self.m]);
    }
}

/// The nominal-model prediction of a `model-prediction` strategy: its own plant copy (nominal
/// parameters, zero disturbance) and integrator, reused from sample to sample.
struct Prediction<'a, S: System> {
    rhs: Rhs<'a, S>,
    integ: Dopri5,
    /// Step size carried over from the last prediction.
    h: f64,
    y0: Vec<f64>,
}

impl<S: System> Prediction<'_, S> {
    /// The first time, within `(0, cap]`, at which `rule` fires along the nominal model from
    /// `xk` with the held input already in `rhs`; `cap` when it does not fire before.
    fn first_event(
        &mut self,
        rule: &EventRule,
        xk: &[f64],
        custom: &mut Option<CustomEvent<'_>>,
        cap: f64,
        bound: f64,
    ) -> Result<f64, String> {
        let n = xk.len();
        event_start(rule, xk, custom)?;
        self.y0[..n].copy_from_slice(xk);
        self.y0[n] = 0.0;
        self.integ.reset(0.0, &self.y0);
        let rhs = &mut self.rhs;
        if self.h <= 0.0 {
            self.h = self.integ.initial_step(&mut |_, y, dy| rhs.eval(y, dy), cap);
        }
        while self.integ.t < cap {
            let h_try = self.h.min(cap - self.integ.t);
            match self.integ.step(&mut |_, y, dy| rhs.eval(y, dy), h_try, Some(cap)) {
                StepOutcome::Rejected { h_next } => {
                    self.h = h_next;
                    if !(self.h > 1e-14 * self.integ.t.abs().max(1.0)) {
                        return Err(format!("the nominal prediction failed: step size underflow at {:e} s", self.integ.t));
                    }
                    continue;
                }
                StepOutcome::Accepted { h_next } => {
                    self.h = if h_try < self.h && h_next >= h_try { self.h } else { h_next };
                }
            }
            let mut g = event_fn(rule, &self.integ, xk, custom);
            if let Some(theta) = first_nonneg(&mut g, 1.0) {
                return Ok(self.integ.step_t0 + theta * self.integ.step_h);
            }
            if !(norm(&self.integ.y[..n]) <= bound) {
                return Err(format!("the nominal prediction diverged at {:e} s", self.integ.t));
            }
        }
        Ok(cap)
    }
}

/// The event function of a rule on the dense output of the current step.
enum EventFn<'a, 'b> {
    Poly(Poly8),
    Custom(&'b mut CustomEvent<'a>),
}

/// A custom `gamma` on the dense output: states from their Bernstein boxes.
struct CustomEvent<'a> {
    gamma: &'a selftrig_expr::Program,
    coeffs: Vec<[f64; 5]>,
    /// `[x | x_k | eta_nominal]` as points and as intervals.
    z: Vec<f64>,
    zi: Vec<Interval>,
    n: usize,
}

impl Enclosure for CustomEvent<'_> {
    fn upper(&mut self, a: f64, b: f64) -> f64 {
        for i in 0..self.n {
            let (lo, hi) = quartic_range(&self.coeffs[i], a, b);
            self.zi[i] = Interval::new(lo, hi);
        }
        let v = self.gamma.eval_interval(&self.zi);
        // An empty or undefined enclosure proves nothing: keep searching.
        if v.hi.is_nan() {
            f64::INFINITY
        } else {
            v.hi
        }
    }
    fn value(&mut self, theta: f64) -> f64 {
        for i in 0..self.n {
            let c = &self.coeffs[i];
            self.z[i] = c[0] + theta * (c[1] + theta * (c[2] + theta * (c[3] + theta * c[4])));
        }
        self.gamma.eval(&self.z)
    }
}

impl Enclosure for EventFn<'_, '_> {
    fn upper(&mut self, a: f64, b: f64) -> f64 {
        match self {
            EventFn::Poly(p) => p.upper(a, b),
            EventFn::Custom(c) => c.upper(a, b),
        }
    }
    fn value(&mut self, theta: f64) -> f64 {
        match self {
            EventFn::Poly(p) => p.value(theta),
            EventFn::Custom(c) => c.value(theta),
        }
    }
}

/// `sum_i s_i (a_i - p_i(theta))^2` style polynomials on the current step.
fn deviation_poly(integ: &Dopri5, xk: &[f64]) -> Poly8 {
    let mut p = Poly8::ZERO;
    for (i, &xki) in xk.iter().enumerate() {
        let mut e = integ.dense_coefficients(i);
        for (j, v) in e.iter_mut().enumerate() {
            *v = if j == 0 { xki - *v } else { -*v };
        }
        p.add_scaled_square(&e, 1.0);
    }
    p
}

fn norm_poly(integ: &Dopri5, n: usize, s: f64) -> Poly8 {
    let mut p = Poly8::ZERO;
    for i in 0..n {
        p.add_scaled_square(&integ.dense_coefficients(i), s);
    }
    p
}

/// The event function of `rule` on the current step of `integ`, for the sample `xk`.
fn event_fn<'a, 'b>(
    rule: &EventRule,
    integ: &Dopri5,
    xk: &[f64],
    custom: &'b mut Option<CustomEvent<'a>>,
) -> EventFn<'a, 'b> {
    let n = xk.len();
    match rule {
        EventRule::Relative { c } => {
            // |x_k - x|^2 - c^2 |x|^2, degree 8 on the interpolant.
            let mut p = deviation_poly(integ, xk);
            let q = norm_poly(integ, n, -c * c);
            for (pj, qj) in p.c.iter_mut().zip(q.c) {
                *pj += qj;
            }
            EventFn::Poly(p)
        }
        EventRule::Lebesgue { delta } => {
            let mut p = deviation_poly(integ, xk);
            p.c[0] -= delta * delta;
            EventFn::Poly(p)
        }
        EventRule::Custom { .. } => {
            let ce = custom.as_mut().expect("custom event state");
            for i in 0..n {
                ce.coeffs[i] = integ.dense_coefficients(i);
            }
            EventFn::Custom(ce)
        }
    }
}

/// State for a custom rule, when `rule` is one.
fn custom_state<'a>(rule: Option<&'a EventRule>, x0: &[f64], nominal: &[f64]) -> Option<CustomEvent<'a>> {
    match rule {
        Some(EventRule::Custom { gamma, .. }) => Some(CustomEvent {
            gamma,
            coeffs: vec![[0.0; 5]; x0.len()],
            z: [x0, x0, nominal].concat(),
            zi: [x0, x0, nominal].concat().into_iter().map(Interval::point).collect(),
            n: x0.len(),
        }),
        _ => None,
    }
}

/// At a sample: the rule must not hold already (`g(t_k) < 0`); a reason otherwise.
fn event_start(rule: &EventRule, xk: &[f64], custom: &mut Option<CustomEvent<'_>>) -> Result<(), String> {
    let n = xk.len();
    match rule {
        EventRule::Relative { .. } if norm(xk) == 0.0 => {
            Err("x_k = 0: the relative rule holds at the sample instant".into())
        }
        EventRule::Custom { gamma, .. } => {
            let ce = custom.as_mut().expect("custom event state");
            ce.z[..n].copy_from_slice(xk);
            ce.z[n..2 * n].copy_from_slice(xk);
            for i in 0..n {
                ce.zi[n + i] = Interval::point(xk[i]);
            }
            let g0 = gamma.eval(&ce.z);
            if g0 < 0.0 {
                Ok(())
            } else {
                Err(format!("gamma = {g0} >= 0 at the sample instant"))
            }
        }
        _ => Ok(()),
    }
}

/// The worst instant of `rule` on the current step, restricted to `[0, theta_end]`; `dev` is
/// `|x_k - x|^2` on the step.
fn rule_check(rule: &EventRule, integ: &Dopri5, xk: &[f64], dev: Poly8, theta_end: f64) -> Option<RuleCheck> {
    let n = xk.len();
    let t_of = |theta: f64| integ.step_t0 + theta * integ.step_h;
    match rule {
        EventRule::Relative { c } => {
            // max of g = |e|^2 - c^2 |x|^2, then the ratio |e| / (c |x|) at that instant.
            let mut g = dev;
            let q = norm_poly(integ, n, -c * c);
            for (gj, qj) in g.c.iter_mut().zip(q.c) {
                *gj += qj;
            }
            let (_, at) = max_on(&g, theta_end);
            let mut x = vec![0.0; n];
            integ.dense_eval(at, &mut x);
            let e: f64 = xk.iter().zip(&x).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
            let allowed = c * norm(&x);
            let ratio = if allowed > 0.0 { e / allowed } else if e > 0.0 { f64::INFINITY } else { 0.0 };
            Some(RuleCheck { ratio, excess: e - allowed, t: t_of(at) })
        }
        EventRule::Lebesgue { delta } => {
            let (v, at) = max_on(&dev, theta_end);
            let e = v.max(0.0).sqrt();
            Some(RuleCheck { ratio: e / delta, excess: e - delta, t: t_of(at) })
        }
        EventRule::Custom { .. } => None,
    }
}

fn norm(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

impl<S: System> Simulator<'_, S> {
    /// Simulate one run from `x0` under `strategy`.
    pub fn run(&self, strategy: &Strategy, x0: &[f64], obs: &mut dyn Observer) -> RunResult {
        self.run_monitored(strategy, x0, obs, &Monitor::default())
    }

    /// Simulate one run, also checking `monitor.rule` at every instant and letting the actual
    /// parameters follow `monitor.parameter_path`.
    pub fn run_monitored(&self, strategy: &Strategy, x0: &[f64], obs: &mut dyn Observer, monitor: &Monitor<'_>) -> RunResult {
        let d = self.system.dims();
        let (n, m, nw) = (d.n, d.m, d.nw);
        let set = self.settings;
        let horizon = set.horizon;
        let mut rhs = Rhs {
            system: self.system,
            n,
            m,
            zp: [x0, &vec![0.0; m + nw][..], self.actual].concat(),
            zc: [x0, self.nominal].concat(),
            continuous: !strategy.is_sampled(),
            q: set.state_weight,
            r: set.input_weight,
        };
        self.disturbances.value_at(0.0, &mut rhs.zp[n + m..n + m + nw]);
        let path = monitor.parameter_path;
        let eta_at = |t: f64| path.iter().rev().find(|p| p.0 <= t).map(|p| &p.1[..]);
        if let Some(eta) = eta_at(0.0) {
            rhs.zp[n + m + nw..].copy_from_slice(eta);
        }
        let mut switches: Vec<f64> = self.disturbances.switch_times();
        switches.extend(path.iter().map(|p| p.0));
        switches.retain(|&s| s > 0.0 && s < horizon);
        switches.sort_by(f64::total_cmp);
        switches.dedup();
        let mut worst_rule: Option<RuleCheck> = None;
        let mut max_dev_t = 0.0;
        let mut si = 0;

        let mut integ = Dopri5::new(n + 1, set.tolerances);
        let y0: Vec<f64> = x0.iter().copied().chain([0.0]).collect();
        integ.reset(0.0, &y0);
        let mut xk = x0.to_vec();
        rhs.hold(&xk);
        let mut h = integ.initial_step(&mut |_, y, dy| rhs.eval(y, dy), horizon);

        // Scratch for functional samplers: [r | eta_nominal].
        let mut nu_scratch: Vec<f64> = [&[0.0][..], self.nominal].concat();
        let rule = match strategy {
            Strategy::Event(r) | Strategy::ModelPrediction { rule: r, .. } => Some(r),
            _ => None,
        };
        let mut custom = custom_state(rule, x0, self.nominal);
        // Model prediction: the nominal plant [x | u_k | w = 0 | eta_nominal] and its integrator.
        let mut pred = match strategy {
            Strategy::ModelPrediction { .. } => Some(Prediction {
                rhs: Rhs {
                    system: self.system,
                    n,
                    m,
                    zp: [x0, &vec![0.0; m + nw][..], self.nominal].concat(),
                    zc: [x0, self.nominal].concat(),
                    continuous: false,
                    q: 0.0,
                    r: 0.0,
                },
                integ: Dopri5::new(n + 1, set.tolerances),
                h: 0.0,
                y0: vec![0.0; n + 1],
            }),
            _ => None,
        };
        let needs_fn = matches!(strategy, Strategy::SelfTriggered(s) if s.needs_nominal_field());
        let mut fn_scratch = vec![0.0; rhs.zp.len() + n];

        let mut updates: u64 = 0;
        let (mut min_iv, mut max_iv) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut max_dev2 = 0.0f64;
        let mut t_k = 0.0;
        let status = 'run: loop {
            // ---- sample at t_k: x_k, u_k = kappa(x_k) ----
            xk.copy_from_slice(&integ.y[..n]);
            updates += 1;
            obs.on_sample(t_k, &xk);
            if updates > set.max_updates {
                break 'run Status::Zeno { t: t_k, reason: format!("more than {} updates", set.max_updates) };
            }
            if strategy.is_sampled() {
                rhs.hold(&xk);
                integ.invalidate();
            }
            // ---- when is the next sample due? ----
            // Self-triggered intervals, with the word used if one is below the Zeno floor.
            let computed = match strategy {
                Strategy::SelfTriggered(s) => {
                    let fn_norm = if needs_fn { self.nominal_field_norm(&rhs, &xk, &mut fn_scratch) } else { 0.0 };
                    let hk = self.next_interval(s, &xk, &mut nu_scratch, fn_norm);
                    Some((hk.map_err(|reason| Status::Failed { t: t_k, reason }), "interval"))
                }
                Strategy::ModelPrediction { rule, max_interval } => {
                    let pr = pred.as_mut().expect("prediction state");
                    pr.rhs.zp[n..n + m].copy_from_slice(&rhs.zp[n..n + m]);
                    let hk = pr.first_event(rule, &xk, &mut custom, max_interval.min(horizon - t_k), set.divergence_bound);
                    Some((hk.map_err(|reason| Status::Zeno { t: t_k, reason }), "predicted interval"))
                }
                _ => None,
            };
            let t_next = match (strategy, computed) {
                (Strategy::Periodic { period }, _) => t_k + period,
                (_, None) => f64::INFINITY,
                (_, Some((Err(status), _))) => break 'run status,
                (_, Some((Ok(hk), what))) if hk < set.zeno_floor => {
                    break 'run Status::Zeno {
                        t: t_k,
                        reason: format!("{what} {hk:e} s below the floor {:e} s", set.zeno_floor),
                    }
                }
                (_, Some((Ok(hk), _))) => t_k + hk,
            };
            // Event rules: g(t_k) < 0 is required (the rule fires when g rises through zero).
            if let Strategy::Event(rule) = strategy {
                if let Err(reason) = event_start(rule, &xk, &mut custom) {
                    break 'run Status::Zeno { t: t_k, reason };
                }
            }
            let t_stop = t_next.min(horizon);

            // ---- integrate [t_k, t_stop], stopping at switches, watching the event ----
            let mut fired = false;
            while integ.t < t_stop {
                let seg_end = if si < switches.len() { switches[si].min(t_stop) } else { t_stop };
                let h_try = h.min(seg_end - integ.t);
                match integ.step(&mut |_, y, dy| rhs.eval(y, dy), h_try, Some(seg_end)) {
                    StepOutcome::Rejected { h_next } => {
                        h = h_next;
                        if !(h > 1e-14 * integ.t.abs().max(1.0)) {
                            break 'run Status::Failed {
                                t: integ.t,
                                reason: format!("step size underflow (h = {h:e} s)"),
                            };
                        }
                        continue;
                    }
                    StepOutcome::Accepted { h_next } => {
                        // A step cut short by a stop keeps the natural step size unless it
                        // asks for a smaller one.
                        h = if h_try < h && h_next >= h_try { h } else { h_next };
                    }
                }
                // Event search on the dense output of this step.
                let mut theta_end = 1.0;
                if let Strategy::Event(rule) = strategy {
                    let mut g = event_fn(rule, &integ, &xk, &mut custom);
                    if let Some(theta) = first_nonneg(&mut g, 1.0) {
                        theta_end = theta;
                        fired = true;
                    }
                }
                if strategy.is_sampled() {
                    let dev = deviation_poly(&integ, &xk);
                    let (v, at) = max_on(&dev, theta_end);
                    if v > max_dev2 {
                        max_dev2 = v;
                        max_dev_t = integ.step_t0 + at * integ.step_h;
                    }
                    if let Some(rule) = monitor.rule {
                        let check = rule_check(rule, &integ, &xk, dev, theta_end);
                        if check.is_some_and(|c| worst_rule.is_none_or(|w| c.ratio > w.ratio)) {
                            worst_rule = check;
                        }
                    }
                }
                if fired {
                    let t_ev = integ.step_t0 + theta_end * integ.step_h;
                    if t_ev >= horizon {
                        // The event falls at or past the horizon: the run ends there.
                        fired = false;
                    } else {
                        integ.redo_to(&mut |_, y, dy| rhs.eval(y, dy), theta_end, t_ev);
                    }
                    if fired {
                        obs.on_step(integ.t, &integ.y[..n]);
                        break;
                    }
                }
                let xn = norm(&integ.y[..n]);
                if !(xn <= set.divergence_bound) {
                    break 'run Status::Diverged { t: integ.t };
                }
                obs.on_step(integ.t, &integ.y[..n]);
                while si < switches.len() && switches[si] <= integ.t {
                    si += 1;
                    self.disturbances.value_at(integ.t, &mut rhs.zp[n + m..n + m + nw]);
                    if let Some(eta) = eta_at(integ.t) {
                        rhs.zp[n + m + nw..].copy_from_slice(eta);
                    }
                    integ.invalidate();
                }
            }
            if !fired && integ.t >= horizon {
                break 'run Status::Ok;
            }
            // ---- a complete interval [t_k, t_{k+1}) ----
            let t_new = integ.t;
            let hk = t_new - t_k;
            if hk < set.zeno_floor {
                break 'run Status::Zeno {
                    t: t_new,
                    reason: format!("interval {hk:e} s below the floor {:e} s", set.zeno_floor),
                };
            }
            min_iv = min_iv.min(hk);
            max_iv = max_iv.max(hk);
            t_k = t_new;
        };

        let sampled = strategy.is_sampled();
        let finite = |v: f64| if v.is_finite() && sampled { Some(v) } else { None };
        RunResult {
            x0: x0.to_vec(),
            cost: integ.y[n],
            updates,
            mean_interval: if sampled { Some(horizon / updates as f64) } else { None },
            min_interval: finite(min_iv),
            max_interval: finite(max_iv),
            max_deviation: max_dev2.sqrt(),
            max_deviation_t: max_dev_t,
            rule_check: worst_rule,
            final_state: integ.y[..n].to_vec(),
            t_end: integ.t,
            status,
            evaluations: integ.evaluations,
        }
    }

    /// The first time, within `(0, cap]`, at which `rule` fires along the *nominal* model
    /// (nominal parameters, no disturbance) from `xk` with `u = kappa(xk)` held; `cap` when it
    /// does not fire before. This is the interval of a `model-prediction` strategy.
    pub fn predict_event(&self, rule: &EventRule, xk: &[f64], cap: f64) -> Result<f64, String> {
        let d = self.system.dims();
        let mut custom = custom_state(Some(rule), xk, self.nominal);
        let mut pr = Prediction {
            rhs: Rhs {
                system: self.system,
                n: d.n,
                m: d.m,
                zp: [xk, &vec![0.0; d.m + d.nw][..], self.nominal].concat(),
                zc: [xk, self.nominal].concat(),
                continuous: false,
                q: 0.0,
                r: 0.0,
            },
            integ: Dopri5::new(d.n + 1, self.settings.tolerances),
            h: 0.0,
            y0: vec![0.0; d.n + 1],
        };
        pr.rhs.hold(xk);
        pr.first_event(rule, xk, &mut custom, cap, self.settings.divergence_bound)
    }

    /// `|f_n(x_k, kappa(x_k))|`: the nominal field (nominal parameters, `w = 0`) with the held
    /// input of `rhs`. `scratch` holds `[x | u | w | eta]` and then `n` entries for the field;
    /// it is allocated once per run.
    fn nominal_field_norm(&self, rhs: &Rhs<'_, S>, xk: &[f64], scratch: &mut [f64]) -> f64 {
        let d = self.system.dims();
        let (z, out) = scratch.split_at_mut(rhs.zp.len());
        z.copy_from_slice(&rhs.zp);
        z[..d.n].copy_from_slice(xk);
        z[d.n + d.m..d.n + d.m + d.nw].fill(0.0);
        z[d.n + d.m + d.nw..].copy_from_slice(self.nominal);
        self.system.field(z, out);
        norm(out)
    }

    fn next_interval(&self, s: &SelfTrigger, xk: &[f64], scratch: &mut [f64], fn_norm: f64) -> Result<f64, String> {
        let hk = s.interval(xk, scratch, fn_norm).map_err(|e| e.to_string())?;
        if hk.is_nan() || hk <= 0.0 {
            return Err(format!("the sampler returned the interval {hk}"));
        }
        Ok(hk)
    }
}
