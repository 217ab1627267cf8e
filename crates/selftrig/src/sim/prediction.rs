//! The nominal-model prediction of a `model-prediction` strategy (and of
//! [`crate::sim::Simulator::predict_event`]): from `x_k`, with `u_k` held, the *nominal* plant
//! (nominal parameters, zero disturbance) is integrated until the event rule fires.

use crate::model::System;
use crate::sim::error::PredictionError;
use crate::sim::events::EventWatch;
use crate::sim::integration::{Integration, Rhs, Stop, Switches};
use crate::sim::observe::{Quiet, Unwatched};
use crate::sim::Simulator;
use crate::strategy::EventRule;

/// Its own plant copy and integrator, reused from sample to sample (the step size is carried
/// over from one prediction to the next).
pub(crate) struct Prediction<'a, S: System> {
    go: Integration<'a, S>,
    events: EventWatch<'a>,
    y0: Vec<f64>,
}

impl<'a, S: System> Prediction<'a, S> {
    /// A prediction of `rule` for `sim`'s plant, sized by `x0`.
    pub(crate) fn new(sim: &Simulator<'a, S>, rule: &'a EventRule, x0: &[f64]) -> Self {
        // The nominal plant [x | u_k | w = 0 | eta_nominal], no cost.
        let rhs = Rhs::new(sim.system, x0, sim.nominal, sim.nominal, false, 0.0, 0.0);
        let set = sim.settings;
        Prediction {
            go: Integration::new(rhs, Switches::none(sim.disturbances), x0, &[], set.tolerances, set.divergence_bound),
            events: EventWatch::new(rule, x0, sim.nominal),
            y0: vec![0.0; x0.len() + 1],
        }
    }

    /// Hold the input `u_k` of the run predicted.
    pub(crate) fn set_input(&mut self, u: &[f64]) {
        self.go.rhs.set_input(u);
    }

    /// Hold `u = kappa(x_k)` (the controller with nominal parameters).
    pub(crate) fn hold(&mut self, xk: &[f64]) {
        self.go.rhs.hold(xk);
    }

    /// Integrator steps taken by all predictions so far.
    pub(crate) fn steps(&self) -> u64 {
        self.go.steps
    }

    /// The first time, within `(0, cap]`, at which the rule fires along the nominal model
    /// from `xk` with the held input; `cap` when it does not fire before. At most `budget`
    /// integrator steps are taken (`StepError::TooManySteps` after them).
    pub(crate) fn first_event(&mut self, xk: &[f64], cap: f64, budget: u64) -> Result<f64, PredictionError> {
        let n = xk.len();
        self.go.max_steps = self.go.steps.saturating_add(budget);
        self.events.start(xk)?;
        self.y0[..n].copy_from_slice(xk);
        self.y0[n] = 0.0;
        self.go.integ.reset(0.0, &self.y0);
        self.go.xk.copy_from_slice(xk);
        if self.go.h <= 0.0 {
            self.go.h = self.go.initial_step(cap);
        }
        match self.go.integrate_to(cap, Some(&mut self.events), f64::INFINITY, &mut Unwatched, &mut Quiet) {
            Ok(Stop::Reached) => Ok(cap),
            Ok(Stop::Event { t, .. }) => Ok(t),
            Ok(Stop::Diverged { t }) => Err(PredictionError::Diverged { t }),
            Err(e) => Err(PredictionError::Step(e)),
        }
    }
}
