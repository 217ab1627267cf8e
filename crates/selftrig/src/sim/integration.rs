//! One integration of `[x | J]` (and, for a `dynamic` strategy, `[x | J | eta]`) under a held
//! input: the right-hand side, the integrator and its step size, the stops at disturbance switches and parameter changes, and the event and
//! deviation watches after every accepted step. Shared by the simulator loop ([`crate::sim`])
//! and the nominal prediction ([`crate::sim::prediction`]).

use crate::model::{Disturbances, System};
use crate::sim::error::StepError;
use crate::sim::events::{norm, EventSearch};
use crate::sim::observe::{DenseStep, Observer, StepWatch};
use crate::sim::ode::{Dopri5, StepOutcome, Tolerances};
use selftrig_expr::{Program, ProgramSet};

/// The right-hand side of `[x | J]` under a held input (or continuous control).
pub(crate) struct Rhs<'a, S: System> {
    system: &'a S,
    n: usize,
    m: usize,
    /// `[x | u | w | eta]`, `eta` the parameters the plant runs with.
    pub(crate) zp: Vec<f64>,
    /// `[x | eta_nominal]`.
    zc: Vec<f64>,
    continuous: bool,
    q: f64,
    r: f64,
    /// `r |u|^2` of the held input (constant between samples).
    ru2: f64,
    /// `f` and `kappa` as one-pass program sets, for systems of expressions
    /// ([`System::programs`]).
    sets: Option<(ProgramSet, ProgramSet)>,
    /// The internal variable of a `dynamic` strategy, `y[n + 1]`.
    margin: Option<Margin<'a>>,
}

/// `eta' = -lambda eta + g(x, x_k)` of a `dynamic` strategy (Girard 2015), integrated as the
/// last component of `y = [x | J | eta]`, with the plant's error control.
struct Margin<'a> {
    g: &'a Program,
    lambda: f64,
    /// `[x | x_k | eta_nominal]`, `x_k` the sample the trigger compares with.
    z: Vec<f64>,
}

impl<'a, S: System> Rhs<'a, S> {
    /// The plant with parameters `eta` (actual for a run, nominal for a prediction), `w = 0`,
    /// `u = 0`, the controller with `nominal`; cost weights `q`, `r`.
    pub(crate) fn new(system: &'a S, x0: &[f64], eta: &[f64], nominal: &[f64], continuous: bool, q: f64, r: f64) -> Self {
        let d = system.dims();
        Rhs {
            system,
            n: d.n,
            m: d.m,
            zp: [x0, &vec![0.0; d.m + d.nw][..], eta].concat(),
            zc: [x0, nominal].concat(),
            continuous,
            q,
            r,
            ru2: 0.0,
            sets: system.programs().map(|(f, kappa)| (ProgramSet::new(f), ProgramSet::new(kappa))),
            margin: None,
        }
    }

    /// Integrate also `eta' = -lambda eta + g(x, x_k)` as `y[n + 1]` (`g` over
    /// `[x | x_k | nominal]`); `x_k` is `x0` until [`Rhs::set_margin_sample`].
    pub(crate) fn with_margin(mut self, g: &'a Program, lambda: f64, x0: &[f64], nominal: &[f64]) -> Self {
        self.margin = Some(Margin { g, lambda, z: [x0, x0, nominal].concat() });
        self
    }

    /// The sample `x_k` the margin `g` compares with (the integrator is to be invalidated).
    pub(crate) fn set_margin_sample(&mut self, xk: &[f64]) {
        let n = self.n;
        if let Some(m) = self.margin.as_mut() {
            m.z[n..2 * n].copy_from_slice(xk);
        }
    }

    /// `[f(eta, x, u, w) | q |x|^2 + r |u|^2]` at `y = [x | J]`.
    #[inline]
    pub(crate) fn eval(&mut self, y: &[f64], dy: &mut [f64]) {
        let n = self.n;
        copy_small(&mut self.zp[..n], &y[..n]);
        let ru2 = if self.continuous {
            copy_small(&mut self.zc[..n], &y[..n]);
            self.control();
            self.input_cost()
        } else {
            self.ru2
        };
        match &self.sets {
            Some((field, _)) => field.eval_into(&self.zp, &mut dy[..n]),
            None => self.system.field(&self.zp, &mut dy[..n]),
        }
        let x2: f64 = y[..n].iter().map(|v| v * v).sum();
        dy[n] = self.q * x2 + ru2;
        if let Some(m) = self.margin.as_mut() {
            copy_small(&mut m.z[..n], &y[..n]);
            dy[n + 1] = -m.lambda * y[n + 1] + m.g.eval(&m.z);
        }
    }

    /// `u = kappa(zc)` into `zp`.
    #[inline]
    fn control(&mut self) {
        let (n, m) = (self.n, self.m);
        match &self.sets {
            Some((_, control)) => control.eval_into(&self.zc, &mut self.zp[n..n + m]),
            None => self.system.control(&self.zc, &mut self.zp[n..n + m]),
        }
    }

    fn input_cost(&self) -> f64 {
        let n = self.n;
        let u2: f64 = self.zp[n..n + self.m].iter().map(|v| v * v).sum();
        self.r * u2
    }

    /// Sample: `u = kappa(x_k)`.
    pub(crate) fn hold(&mut self, xk: &[f64]) {
        let n = self.n;
        copy_small(&mut self.zc[..n], xk);
        self.control();
        self.ru2 = self.input_cost();
    }

    /// Hold the input `u` computed elsewhere.
    pub(crate) fn set_input(&mut self, u: &[f64]) {
        let n = self.n;
        self.zp[n..n + self.m].copy_from_slice(u);
        self.ru2 = self.input_cost();
    }

    /// The first expression that is not finite at `y = [x | J]`: the law (under continuous
    /// control at `x`; else the held `u_k`, `true` then: it was evaluated at the sample),
    /// the field, the cost integrand; with its value. `None` when all are finite.
    fn first_non_finite(&mut self, y: &[f64]) -> Option<(String, f64, bool)> {
        let (n, m) = (self.n, self.m);
        let mut dy = vec![0.0; y.len()];
        self.eval(y, &mut dy);
        if dy.iter().all(|v| v.is_finite()) {
            return None;
        }
        // A law that is not finite makes the field so: it is named first.
        let u = &self.zp[n..n + m];
        if let Some(j) = u.iter().position(|v| !v.is_finite()) {
            return Some((self.system.control_label(j), u[j], !self.continuous));
        }
        if let Some(i) = dy[..n].iter().position(|v| !v.is_finite()) {
            return Some((self.system.field_label(i), dy[i], false));
        }
        if !dy[n].is_finite() {
            return Some(("the cost integrand q |x|^2 + r |u|^2".to_string(), dy[n], false));
        }
        if let Some(&v) = dy.get(n + 1).filter(|v| !v.is_finite()) {
            return Some(("eta' = -lambda eta + g of the dynamic rule (its `g`)".to_string(), v, false));
        }
        None
    }

    /// `x1 = 1, x2 = 0` for the state `x`.
    fn describe_state(&self, x: &[f64]) -> String {
        x.iter().enumerate().map(|(i, v)| format!("{} = {v:e}", self.system.state_name(i))).collect::<Vec<_>>().join(", ")
    }

    /// The held input.
    pub(crate) fn input(&self) -> &[f64] {
        &self.zp[self.n..self.n + self.m]
    }

    /// The input applied at the state `x`: the held `u_k`, or `kappa(x)` under continuous
    /// control (for observers of the dense output; allocates).
    pub(crate) fn input_at(&self, x: &[f64], u: &mut [f64]) {
        if !self.continuous {
            u.copy_from_slice(self.input());
            return;
        }
        let mut z = self.zc.clone();
        z[..self.n].copy_from_slice(x);
        match &self.sets {
            Some((_, control)) => control.eval_into(&z, u),
            None => self.system.control(&z, u),
        }
    }
}

/// `dst.copy_from_slice(src)` for the few states of a plant, as moves rather than a call to
/// `memmove` (a copy of unknown length is a library call, dearer than the copy itself).
#[inline(always)]
pub(crate) fn copy_small(dst: &mut [f64], src: &[f64]) {
    macro_rules! fixed {
        ($($n:literal)+) => {
            match src.len() {
                $($n => dst[..$n].copy_from_slice(&src[..$n]),)+
                _ => dst.copy_from_slice(src),
            }
        };
    }
    assert_eq!(dst.len(), src.len());
    fixed!(1 2 3 4 5 6 7 8)
}

/// Why [`Integration::integrate_to`] returned.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Stop {
    /// The stop time was reached.
    Reached,
    /// The event fired at `theta` of the last accepted step, at time `t` (before the limit
    /// given); the integrator is still at the end of that step.
    Event { theta: f64, t: f64 },
    /// `|x|` passed the divergence bound (or became non-finite) at `t`.
    Diverged { t: f64 },
}

/// Where the plant's inputs jump: disturbance switches and parameter-path pieces, in order.
pub(crate) struct Switches<'a> {
    times: Vec<f64>,
    next: usize,
    disturbances: &'a Disturbances,
    path: &'a [(f64, Vec<f64>)],
}

impl<'a> Switches<'a> {
    /// The jumps of `disturbances` and `path` inside `(0, horizon)`.
    pub(crate) fn new(disturbances: &'a Disturbances, path: &'a [(f64, Vec<f64>)], horizon: f64) -> Self {
        let mut times: Vec<f64> = disturbances.switch_times();
        times.extend(path.iter().map(|p| p.0));
        times.retain(|&s| s > 0.0 && s < horizon);
        times.sort_by(f64::total_cmp);
        times.dedup();
        Switches { times, next: 0, disturbances, path }
    }

    /// None (the nominal prediction: `w = 0`, constant parameters).
    pub(crate) fn none(disturbances: &'a Disturbances) -> Self {
        Switches { times: Vec::new(), next: 0, disturbances, path: &[] }
    }

    /// Write `w(t)` and the path's parameters at `t` into `zp = [x | u | w | eta]`.
    pub(crate) fn apply<S: System>(&self, t: f64, rhs: &mut Rhs<'_, S>) {
        let d = rhs.system.dims();
        let (n, m, nw) = (d.n, d.m, d.nw);
        self.disturbances.value_at(t, &mut rhs.zp[n + m..n + m + nw]);
        if let Some(eta) = self.path.iter().rev().find(|p| p.0 <= t).map(|p| &p.1[..]) {
            rhs.zp[n + m + nw..].copy_from_slice(eta);
        }
    }

    #[inline]
    fn segment_end(&self, t_stop: f64) -> f64 {
        if self.next < self.times.len() {
            self.times[self.next].min(t_stop)
        } else {
            t_stop
        }
    }
}

/// The integrator of one plant, its step size, and the sample `x_k` it holds.
pub(crate) struct Integration<'a, S: System> {
    pub(crate) rhs: Rhs<'a, S>,
    pub(crate) integ: Dopri5,
    /// The natural step size, carried from interval to interval.
    pub(crate) h: f64,
    pub(crate) switches: Switches<'a>,
    /// The last sample `x_k`.
    pub(crate) xk: Vec<f64>,
    divergence_bound: f64,
    /// Integrator steps attempted (accepted and rejected) so far.
    pub(crate) steps: u64,
    /// [`StepError::TooManySteps`] past this many steps.
    pub(crate) max_steps: u64,
}

impl<'a, S: System> Integration<'a, S> {
    /// An integration of `[x | J | extra]` for `rhs`, started at `(0, [x0 | 0 | extra])`
    /// (`extra`: `[eta0]` for a `dynamic` strategy's margin, else empty); the step size is to
    /// be set (`h = 0`).
    pub(crate) fn new(rhs: Rhs<'a, S>, switches: Switches<'a>, x0: &[f64], extra: &[f64], tol: Tolerances, divergence_bound: f64) -> Self {
        let n = x0.len();
        let mut integ = Dopri5::new(n + 1 + extra.len(), tol);
        let y0: Vec<f64> = x0.iter().copied().chain([0.0]).chain(extra.iter().copied()).collect();
        integ.reset(0.0, &y0);
        Integration { rhs, integ, h: 0.0, switches, xk: x0.to_vec(), divergence_bound, steps: 0, max_steps: u64::MAX }
    }

    /// Hairer's initial step size from the current state, at most `h_max`.
    pub(crate) fn initial_step(&mut self, h_max: f64) -> f64 {
        let rhs = &mut self.rhs;
        self.integ.initial_step(&mut |_, y, dy| rhs.eval(y, dy), h_max)
    }

    /// Integrate to `t_stop`, landing exactly on it and on every switch before it. After
    /// every accepted step `events` is searched on the dense output (an event at or after
    /// `event_limit` does not count), `watch` sees the step up to the event, and `obs` sees
    /// the step's end unless it is an event's.
    pub(crate) fn integrate_to<E: EventSearch, W: StepWatch, O: Observer + ?Sized>(
        &mut self,
        t_stop: f64,
        mut events: Option<&mut E>,
        event_limit: f64,
        watch: &mut W,
        obs: &mut O,
    ) -> Result<Stop, StepError> {
        while self.integ.t < t_stop {
            let seg_end = self.switches.segment_end(t_stop);
            self.step_to(seg_end)?;
            // Event search on the dense output of this step.
            let fired = events.as_deref_mut().and_then(|ev| ev.first_event(&self.integ, &self.xk));
            watch.step(&self.integ, &self.xk, fired.unwrap_or(1.0));
            if let Some(theta) = fired {
                let t = self.integ.step_t0 + theta * self.integ.step_h;
                if t < event_limit {
                    return Ok(Stop::Event { theta, t });
                }
            }
            if self.diverged() {
                return Ok(Stop::Diverged { t: self.integ.t });
            }
            self.report_step(obs);
            self.pass_switches();
        }
        Ok(Stop::Reached)
    }

    /// One accepted step towards `seg_end` (landing on it when reached), after as many
    /// rejected ones as needed. Every step advances the time: `t + h > t` for one that does
    /// not land on `seg_end`, and after a rejection `h > 1e-14 max(|t|, 1)` (else
    /// [`StepError::StepSizeTooSmall`], or [`StepError::NonFinite`] when an expression of the
    /// model is not finite there); at most `max_steps` are taken.
    #[inline]
    fn step_to(&mut self, seg_end: f64) -> Result<(), StepError> {
        // The natural step (NaN included) must advance the time unless it lands.
        if !(self.h >= seg_end - self.integ.t) && !(self.integ.t + self.h > self.integ.t) {
            return Err(self.step_failure());
        }
        let rhs = &mut self.rhs;
        loop {
            self.steps += 1;
            if self.steps > self.max_steps {
                return Err(StepError::TooManySteps { t: self.integ.t, max: self.max_steps });
            }
            let h_try = self.h.min(seg_end - self.integ.t);
            match self.integ.step(&mut |_, y, dy| rhs.eval(y, dy), h_try, Some(seg_end)) {
                StepOutcome::Rejected { h_next } => {
                    self.h = h_next;
                    if !(self.h > 1e-14 * self.integ.t.abs().max(1.0)) {
                        return Err(self.step_failure());
                    }
                }
                StepOutcome::Accepted { h_next } => {
                    // A step cut short by a stop keeps the natural step size unless it
                    // asks for a smaller one.
                    self.h = if h_try < self.h && h_next >= h_try { self.h } else { h_next };
                    return Ok(());
                }
            }
        }
    }

    /// Why the step size collapsed at the current time: an expression that is not finite at
    /// the current state, or at a stage point of the last trial step; else the step size.
    #[cold]
    fn step_failure(&mut self) -> StepError {
        let (t, n) = (self.integ.t, self.xk.len());
        let y = self.integ.y.clone();
        let found = match self.rhs.first_non_finite(&y) {
            Some(f) => Some((f, y, "")),
            None => self.integ.trial_stages().into_iter().find_map(|(point, value)| {
                let suspect = point.iter().all(|v| v.is_finite()) && value.iter().any(|v| !v.is_finite());
                if suspect {
                    self.rhs.first_non_finite(&point).map(|f| (f, point, "a trial state "))
                } else {
                    None
                }
            }),
        };
        match found {
            Some(((what, value, at_sample), state, which)) => {
                let at = if at_sample {
                    format!("the sample {}", self.rhs.describe_state(&self.xk))
                } else {
                    format!("{which}{}", self.rhs.describe_state(&state[..n]))
                };
                StepError::NonFinite { t, what, value, at }
            }
            None => StepError::StepSizeTooSmall { t, h: self.h },
        }
    }

    /// Apply every switch at or before the current time; the right-hand side changed there.
    fn pass_switches(&mut self) {
        while self.switches.next < self.switches.times.len() && self.switches.times[self.switches.next] <= self.integ.t {
            self.switches.next += 1;
            self.switches.apply(self.integ.t, &mut self.rhs);
            self.integ.invalidate();
        }
    }

    /// Go back to the start of the last accepted step and integrate, without error control,
    /// to the event at `theta`, landing at exactly `t`.
    /// Shows the last accepted step to `obs`: its dense output, then its end.
    pub(crate) fn report_step<O: Observer + ?Sized>(&self, obs: &mut O) {
        let n = self.xk.len();
        let rhs = &self.rhs;
        let input = |x: &[f64], u: &mut [f64]| rhs.input_at(x, u);
        obs.on_dense(&DenseStep::new(&self.integ, &input));
        obs.on_step(self.integ.t, &self.integ.y[..n]);
    }

    /// Whether `|x|` is past the divergence bound (or not finite) at the current time.
    pub(crate) fn diverged(&self) -> bool {
        !(norm(&self.integ.y[..self.xk.len()]) <= self.divergence_bound)
    }

    pub(crate) fn redo_to(&mut self, theta: f64, t: f64) {
        let rhs = &mut self.rhs;
        self.integ.redo_to(&mut |_, y, dy| rhs.eval(y, dy), theta, t);
    }
}
