//! The judgement of one box of sampled states: the hold's bound over the box, the
//! enclosure of the deviation over it (in two phases under a delay), and the claim's ratio.

use std::sync::atomic::Ordering::Relaxed;
use std::sync::atomic::{AtomicBool, AtomicUsize};

use selftrig_expr::Interval;

use super::bnb::Outcome;
use super::claim::{self, Claim};
use super::enclosure::{Hold, Step};
use super::field::Field;
use super::network::ProvedNetwork;
use super::origin;
use super::region::StateRegion;
use super::tmhold;
use crate::scenario::NamedStrategy;

/// What every box of one strategy's search shares.
pub(crate) struct Judge<'a> {
    pub(crate) strategy: &'a NamedStrategy,
    pub(crate) field: &'a Field,
    pub(crate) claim: Claim,
    /// The region of `x_k` (a box missing it is [`Outcome::Outside`]).
    pub(crate) region: &'a StateRegion,
    pub(crate) order: usize,
    /// Disturbance and parameter boxes.
    pub(crate) w: &'a [Interval],
    pub(crate) p: &'a [Interval],
    /// The network proved against (`None`: the sample held from `t_k`, no network).
    pub(crate) net: Option<&'a ProvedNetwork>,
    /// The hold's upper bound over the whole region (for losses).
    pub(crate) h_sup: f64,
    /// Whether boxes are also tried with Taylor models, from how often they prove one.
    pub(crate) models: ModelUse,
}

/// Boxes tried with Taylor models before their yield decides whether to go on.
const MODEL_TRIALS: usize = 64;

/// The models go on while they prove at least one in this many of the boxes they are tried
/// on (each costs tens to hundreds of interval enclosures).
const MODEL_YIELD: usize = 8;

/// Whether the search tries Taylor models on the boxes the interval enclosures do not
/// prove. Updated between generations of the branch and bound only (the counts of a
/// generation do not depend on the order its boxes are judged in), so the search stays
/// deterministic.
#[derive(Debug)]
pub(crate) struct ModelUse {
    enabled: AtomicBool,
    tried: AtomicUsize,
    proved: AtomicUsize,
}

impl ModelUse {
    pub(crate) fn new() -> Self {
        ModelUse { enabled: AtomicBool::new(true), tried: AtomicUsize::new(0), proved: AtomicUsize::new(0) }
    }

    /// After a generation: stop when the models have been tried [`MODEL_TRIALS`] times and
    /// proved fewer than one box in [`MODEL_YIELD`].
    pub(crate) fn update(&self) {
        let (tried, proved) = (self.tried.load(Relaxed), self.proved.load(Relaxed));
        self.enabled.store(tried < MODEL_TRIALS || proved * MODEL_YIELD >= tried, Relaxed);
    }

    fn enabled(&self) -> bool {
        self.enabled.load(Relaxed)
    }

    fn count(&self, proved: bool) {
        self.tried.fetch_add(1, Relaxed);
        if proved {
            self.proved.fetch_add(1, Relaxed);
        }
    }
}

/// The time splits a box's hold is tried with, in order (one step over the hold; when that is
/// too wide to prove the claim, steps of a quarter, each step's range from its own start).
const TIME_SPLITS: [f64; 2] = [1.0, 4.0];

/// The largest ratio of the interval enclosures for which a box is also tried with Taylor
/// models ([`tmhold`]): they keep the dependence on where `x_k` lies in the box, and prove
/// boxes whose interval ratio is a few times over 1 (about 3 on the cube of the chains in
/// the benchmarks); a box with a larger ratio, or none, is split at once, which costs less.
const MODELS_WORTHWHILE: f64 = 8.0;

impl Judge<'_> {
    /// The outcome of the box `b` of `x_k`.
    pub(crate) fn judge(&self, b: &[Interval]) -> Outcome {
        if self.region.misses(b) {
            return Outcome::Outside;
        }
        let cell = self.net.and_then(|n| n.cell(b));
        let sample: Vec<Interval> = match &cell {
            Some(c) => b.iter().zip(c).map(|(x, q)| *x + *q).collect(),
            None => b.to_vec(),
        };
        let t = match self.hold_extent(&sample) {
            Ok(t) => t,
            Err(why) => return Outcome::open_because(why),
        };
        let at_origin = b.iter().all(|v| v.contains(0.0));
        if let (Claim::Relative { .. }, true) = (self.claim, at_origin) {
            return self.at_origin(b, t);
        }
        if let Some(why) = self.field.control_undefined(&sample) {
            return Outcome::open_because(why);
        }
        let hold = Hold::with_input(self.field, b.to_vec(), self.field.control(&sample), self.w, self.p, self.order);
        let stale = match self.net.filter(|n| n.delay > 0.0).map(|n| n.stale_input(self.field, self.claim, b, &hold.u).map(|u| (u, n.delay))) {
            Some(Ok((u, d))) => Some((Hold::with_input(self.field, b.to_vec(), u, self.w, self.p, 1), d)),
            Some(Err(why)) => return Outcome::open_because(why),
            None => None,
        };
        let mut best = f64::INFINITY;
        for pieces in TIME_SPLITS {
            let r = match &stale {
                Some((first, d)) => self.two_phase_ratio(first, &hold, b, cell.as_deref(), (*d, t), t / pieces),
                None => self.worst_ratio(&hold, b, cell.as_deref(), t, t / pieces),
            };
            if r <= 1.0 {
                return Outcome::Proved(r);
            }
            best = best.min(r);
        }
        let mut hint = None;
        if self.net.is_none() && best <= MODELS_WORTHWHILE && self.models.enabled() {
            let tried = tmhold::hold_ratio(self.field, self.claim, b, t, (self.w, self.p), self.order, self.region.radius());
            self.models.count(matches!(tried, Some((r, _)) if r <= 1.0));
            match tried {
                Some((r, _)) if r <= 1.0 => return Outcome::Proved(r),
                Some((r, axis)) => (best, hint) = (best.min(r), axis),
                None => {}
            }
        }
        let undefined = || stale.as_ref().and_then(|(first, _)| first.undefined()).or_else(|| hold.undefined());
        match hint {
            Some(axis) if best.is_finite() => Outcome::Split(best, axis),
            _ => Outcome::Open(best, if best.is_finite() { None } else { undefined() }),
        }
    }

    /// The longest time the input of a sample in the box `sample` (of `q(x_k)`) may stay in
    /// force, or why it has no bound.
    fn hold_extent(&self, sample: &[Interval]) -> Result<f64, String> {
        let s = &self.strategy.strategy;
        let h = match claim::hold_upper(s, self.field, sample) {
            Ok(h) if h.is_finite() => h,
            Ok(_) => return Err("the sampler's hold is not bounded on the box".into()),
            Err(why) => return Err(why),
        };
        let Some(net) = self.net else { return Ok(h) };
        if !net.in_order(claim::hold_lower(s, self.field, sample)) {
            return Err(format!("a hold on the box may be shorter than the delay bound {} s (a packet could arrive after the next sample)", net.delay));
        }
        let t = net.extent(h, self.h_sup);
        if t.is_finite() {
            Ok(t)
        } else {
            Err("the holds under losses are not bounded".into())
        }
    }

    /// A relative claim on a box containing the origin, by scaling ([`origin`]).
    fn at_origin(&self, b: &[Interval], t: f64) -> Outcome {
        if let Some(net) = self.net {
            let why = match (net.quantizer.is_some(), net.delay > 0.0) {
                (true, _) => "a relative claim at the origin under a quantizer is not modelled (the quantizer's error need not vanish with x_k)",
                _ => "a relative claim at the origin under a delay is not modelled (the scaled enclosure holds the input fixed)",
            };
            return Outcome::open_because(why);
        }
        if !self.w.iter().all(|v| v.lo == 0.0 && v.hi == 0.0) {
            return Outcome::open_because("a relative claim at the origin with a disturbance does not vanish there");
        }
        match origin::ratio_at_origin(self.field, self.claim, b, t, self.p) {
            Ok(r) if r <= 1.0 => Outcome::Proved(r),
            Ok(r) => Outcome::Open(r, None),
            Err(why) => Outcome::Open(f64::INFINITY, why),
        }
    }

    /// The largest ratio bound over the steps of an enclosure on `[0, t]` (NaN or `inf` when
    /// there is none), stopping at the first step above 1.
    fn worst_ratio(&self, hold: &Hold<'_>, b: &[Interval], q: Option<&[Interval]>, t: f64, max_step: f64) -> f64 {
        let mut worst: f64 = 0.0;
        let steps = hold.steps(t, max_step, |step| {
            let r = self.claim.ratio_from(b, &step.range, q);
            worst = if r.is_nan() { f64::NAN } else { worst.max(r) };
            worst <= 1.0
        });
        if steps.is_some() {
            worst
        } else {
            f64::INFINITY
        }
    }

    /// [`worst_ratio`](Self::worst_ratio) over a hold in two phases: `first` on `[0, d]`, then
    /// `then` from the enclosure of `e(d)` to `t` (`times = (d, t)`).
    fn two_phase_ratio(&self, first: &Hold<'_>, then: &Hold<'_>, b: &[Interval], q: Option<&[Interval]>, times: (f64, f64), max_step: f64) -> f64 {
        let (d, t) = times;
        let worst = std::cell::Cell::new(0.0f64);
        let judge = |step: &Step| {
            let r = self.claim.ratio_from(b, &step.range, q);
            worst.set(if r.is_nan() { f64::NAN } else { worst.get().max(r) });
            worst.get() <= 1.0
        };
        let Some(phase1) = first.steps(d, max_step, judge) else { return f64::INFINITY };
        match phase1.last() {
            // Every step of the first phase is within the claim, up to d.
            Some(last) if worst.get() <= 1.0 && last.t1 >= d => match then.steps_from(last.end.clone(), d, t, max_step, judge) {
                Some(_) => worst.get(),
                None => f64::INFINITY,
            },
            _ if worst.get().is_nan() => f64::NAN,
            _ => worst.get().max(1.0 + f64::EPSILON),
        }
    }
}
