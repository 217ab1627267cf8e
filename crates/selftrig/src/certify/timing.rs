//! Certified timing of an event rule: for each box of a partition of the region, `tau_lo`, a
//! time before which the rule fires for no `x_k` in the box, parameter or disturbance, and
//! `tau_hi`, a time by which it has fired for all of them (when that is proved within the
//! cap). This is the timing abstraction of event-triggered control (Delimpaltadakis & Mazo's
//! regions, which ETCetera builds with dReal and Flow*), here for the uncertain plant, by the
//! enclosures of [`super::enclosure`].
//!
//! `tau_lo`: the largest `T` (bisection on `[0, cap]`, to 1/4096 of the cap) for which the
//! enclosure of `e` on `[0, T]` proves the rule's ratio below 1. `tau_hi`: the end of the
//! first step (steps of `cap / 256`) at whose end every enclosed deviation violates the rule:
//! `min |e| >= delta` (Lebesgue), `min |e| >= c max |x_k + e|` (relative).

use rayon::prelude::*;
use selftrig_expr::Interval;

use super::claim::Claim;
use super::enclosure::Hold;
use super::field::{norm, Field};
use crate::scenario::Problem;
use crate::strategy::region::{rule_text, Region, RegionTable};

/// Settings of [`timing`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimingOptions {
    /// Radius of the region.
    pub radius: f64,
    /// Bisections of each orthant of the cube (each halves the widest side): `2^n 2^depth`
    /// boxes before those outside the ball are dropped.
    pub depth: u32,
    /// The longest time searched \[s\].
    pub cap: f64,
    /// Order of the Taylor tightening (see [`super::enclosure`]).
    pub order: usize,
}

/// The most boxes a timing table may have before those outside the ball are dropped.
pub const MAX_TIMING_BOXES: u64 = 1 << 20;

/// The timing table of `claim`'s rule on `problem`'s plant (parameters in their ranges,
/// disturbances in their bounds): the table a `region-table` strategy reads
/// ([`crate::strategy::region`]).
pub fn timing(problem: &Problem, claim: Claim, o: &TimingOptions) -> RegionTable {
    let field = Field::new(&problem.model);
    let w: Vec<Interval> = problem.disturbances.channels.iter().map(|c| Interval::new(-c.bound, c.bound)).collect();
    let p: Vec<Interval> = problem.model.parameters.iter().map(|q| Interval::new(q.range[0], q.range[1])).collect();
    let mut boxes = super::bnb::orthants(field.n, o.radius);
    for _ in 0..o.depth {
        boxes = boxes.iter().flat_map(|b| super::bnb::bisect(b)).collect();
    }
    boxes.retain(|b| norm(b).lo <= o.radius);
    let regions = boxes
        .par_iter()
        .map(|b| {
            let hold = Hold::new(&field, b.clone(), &w, &p, o.order);
            Region {
                lower: b.iter().map(|v| v.lo).collect(),
                upper: b.iter().map(|v| v.hi).collect(),
                tau_lo: tau_lo(&hold, claim, o.cap),
                tau_hi: tau_hi(&hold, claim, o.cap),
            }
        })
        .collect();
    RegionTable { rule: rule_text(&claim.rule()).unwrap_or_default(), regions }
}

/// Whether the enclosure on `[0, t]` keeps the rule's ratio below 1.
fn holds_until(hold: &Hold<'_>, claim: Claim, t: f64) -> bool {
    if t <= 0.0 {
        return true;
    }
    let mut ok = true;
    let steps = hold.steps(t, t / 4.0, |s| {
        ok = claim.ratio(&hold.x, &s.range) < 1.0;
        ok
    });
    steps.is_some() && ok
}

/// `tau_lo` by bisection (see the module documentation).
fn tau_lo(hold: &Hold<'_>, claim: Claim, cap: f64) -> f64 {
    if holds_until(hold, claim, cap) {
        return cap;
    }
    let (mut lo, mut hi) = (0.0, cap);
    while hi - lo > cap / 4096.0 {
        let mid = 0.5 * (lo + hi);
        if holds_until(hold, claim, mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// `tau_hi`: the end of the first step at whose end the rule has certainly fired.
fn tau_hi(hold: &Hold<'_>, claim: Claim, cap: f64) -> Option<f64> {
    let mut fired = None;
    hold.steps(cap, cap / 256.0, |s| {
        let low = norm(&s.end).lo;
        let done = match claim {
            Claim::Deviation { limit } => low >= limit,
            Claim::Relative { c } => {
                let xe: Vec<Interval> = hold.x.iter().zip(&s.end).map(|(a, b)| *a + *b).collect();
                low >= (Interval::point(c) * Interval::point(norm(&xe).hi)).hi
            }
        };
        if done {
            fired = Some(s.t1);
        }
        !done
    })?;
    fired
}
