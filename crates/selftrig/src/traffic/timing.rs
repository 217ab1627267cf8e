//! Timing abstractions: the traffic model of an event rule on any plant (nonlinear,
//! uncertain, disturbed) as a timed automaton, in the manner of Delimpaltadakis & Mazo's
//! regions (which ETCetera builds with dReal and Flow*).
//!
//! The cells are the boxes of `certify --timing`'s partition of the ball `|x_k| <= R`
//! ([`crate::certify::timing`]), each with its certified `[tau_lo, tau_hi]`. A cell's
//! **window** is when its next sample can be:
//! - `event` (the rule watched continuously): `[tau_lo, tau_hi]`; without a `tau_hi` within the
//!   cap, the cell's successors are unknown (undecided);
//! - `petc` (the rule checked at `t_k + i h`): `[i0 h, kbar h]` with `i0 = i + 1` for the
//!   largest `i` with `i h <= tau_lo` (every check up to `tau_lo` passes, as the rule's ratio
//!   is proved below 1 on `[0, tau_lo]`), capped by the heartbeat `kbar`.
//!
//! The transitions of a cell are the cells that meet a validated enclosure of
//! `x(t_k + tau)` for `tau` in its window ([`crate::certify::reach`]): every cell the next
//! sample can fall in is listed (the converse does not hold: an over-approximation). A cell
//! whose enclosure may leave the ball, has no window, or whose enclosure fails is undecided.
//!
//! The extreme cycle means (Karp's algorithm on the strongly connected components) bound the
//! long-run average inter-sample time of every run that stays among the cells with a window:
//! the minimum over the windows' lower ends, the maximum over their upper ends, both in
//! integer multiples of the model's time unit (lower ends rounded down, upper ends up).

use rayon::prelude::*;
use selftrig_expr::Interval;
use serde::Serialize;

use super::karp;
use super::{Average, TrafficError, Transition, Undecided};
use crate::certify::field::norm;
use crate::certify::reach::Reach;
use crate::certify::timing::{cube_partition, timing_table, TimingOptions};
use crate::certify::Claim;
use crate::scenario::{NamedStrategy, Problem};
use crate::strategy::{EventRule, Strategy};

/// The most cells of a timing abstraction.
pub const MAX_CELLS: usize = 1 << 12;

/// Hulls of the enclosure of the next state per cell.
const PIECES: usize = 16;

/// The largest integer a time may be in the model's unit: UPPAAL stores a clock bound `c` as
/// `2c + strict` in 32 bits, and treats `2^30 - 1` as infinity, so constants stay below
/// `2^28`.
pub const MAX_UNITS: u64 = 1 << 28;

/// What the partition is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimingSettings {
    /// Radius `R` of the ball of `x_k`.
    pub radius: f64,
    /// Bisections of each orthant (`2^n 2^bisections` boxes before those outside the ball
    /// are dropped).
    pub bisections: u32,
    /// The longest time the timing search looks at \[s\] (an `event` rule; a `petc` rule's is
    /// its heartbeat).
    pub cap: f64,
    /// Order of the Taylor tightening of the enclosures.
    pub order: usize,
}

/// A box of the partition.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Bounds {
    /// Lower corner.
    pub lower: Vec<f64>,
    /// Upper corner.
    pub upper: Vec<f64>,
}

/// The cell's centre simulated (nominal parameters, no disturbance): its first inter-sample
/// time, which lies in the cell's window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CellWitness {
    /// The state.
    pub x: Vec<f64>,
    /// Its inter-sample time \[s\].
    pub tau: f64,
}

/// One cell.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Cell {
    /// Its index.
    pub id: usize,
    /// The box.
    pub cell: Bounds,
    /// The rule does not fire before `tau_lo` for any `x_k` in the cell \[s\].
    pub tau_lo: Option<f64>,
    /// It has fired by `tau_hi` \[s\].
    pub tau_hi: Option<f64>,
    /// When the next sample can be \[s\].
    pub window: Option<[f64; 2]>,
    /// The window in the model's time unit (`[floor, ceil]`).
    pub units: Option<[u64; 2]>,
    /// The centre simulated.
    pub witness: Option<CellWitness>,
    /// Why the cell has no timing, when it has none.
    pub left_out: Option<&'static str>,
}

/// A timing abstraction.
#[derive(Debug, Clone, Serialize)]
pub struct TimingTraffic {
    /// The strategy.
    pub strategy: String,
    /// `timing`.
    pub kind: &'static str,
    /// The checking period `h` of a `petc` rule \[s\].
    pub period: Option<f64>,
    /// Its heartbeat.
    pub heartbeat: Option<u64>,
    /// Always 1: a cell is named by its box.
    pub depth: usize,
    /// The rule.
    pub rule: String,
    /// The ball's radius.
    pub radius: f64,
    /// The time unit of `units`, the cycle means' arithmetic and the UPPAAL clock \[s\].
    pub time_unit: f64,
    /// The cells.
    pub regions: Vec<Cell>,
    /// The transitions.
    pub transitions: Vec<Transition>,
    /// What is undecided.
    pub undecided: Vec<Undecided>,
    /// The extreme cycle means over the cells with a window (a sound bound for the runs that
    /// stay among them).
    pub average: Average,
    /// What the abstraction covers.
    pub model: String,
}

/// How the rule is checked.
#[derive(Debug, Clone, Copy)]
enum Checking {
    Continuous,
    Periodic { h: f64, kbar: u64 },
}

/// Builds the timing abstraction of the strategy `name` (an `event` or `petc` strategy with a
/// `lebesgue` or `relative` rule) of `p`.
pub fn timing(p: &Problem, name: &str, strategy: &Strategy, o: &TimingSettings) -> Result<TimingTraffic, TrafficError> {
    let (checking, claim) = checking(name, strategy)?;
    let cap = match checking {
        Checking::Continuous => o.cap,
        Checking::Periodic { h, kbar } => h * kbar as f64,
    };
    let topt = TimingOptions { depth: o.bisections, cap, order: o.order, ..TimingOptions::new(o.radius) };
    let cells = o.bisections.checked_add(p.model.states.len() as u32).and_then(|e| 1u64.checked_shl(e)).unwrap_or(u64::MAX);
    if cells > MAX_CELLS as u64 {
        return Err(TrafficError::TooManyCells { cells, limit: MAX_CELLS });
    }
    if let Checking::Periodic { kbar, .. } = checking {
        if kbar > MAX_UNITS {
            return Err(TrafficError::Units { value: kbar as f64, limit: MAX_UNITS });
        }
    }
    let t = timing_table(p, claim, &topt).map_err(TrafficError::Timing)?;
    let mut regions = cells_of(&t, checking);
    let unit = time_unit(&regions, checking, cap);
    for c in &mut regions {
        c.units = match c.window {
            Some([lo, hi]) => Some(units(lo, hi, unit)?),
            None => None,
        };
        c.witness = c.window.and_then(|[_, hi]| witness(p, strategy, c, hi));
    }
    let reach = Reach::new(p, o.order);
    let beyond = Beyond::new(p.model.states.len(), o);
    let (transitions, mut undecided) = transitions(&reach, &regions, &beyond);
    undecided.extend(regions.iter().filter_map(|c| match (c.left_out, c.window) {
        (Some(why), _) => Some(Undecided::Cell { id: c.id, why: why.to_string() }),
        (None, None) => Some(Undecided::Cell { id: c.id, why: format!("no tau_hi within the cap of {cap} s: when it is sampled next is unknown") }),
        _ => None,
    }));
    undecided.sort_by_key(Undecided::id);
    let average = averages(&regions, &transitions, unit);
    let (period, heartbeat) = match checking {
        Checking::Continuous => (None, None),
        Checking::Periodic { h, kbar } => (Some(h), Some(kbar)),
    };
    Ok(TimingTraffic {
        strategy: name.to_string(),
        kind: "timing",
        period,
        heartbeat,
        depth: 1,
        rule: t.table.rule.clone(),
        radius: o.radius,
        time_unit: unit,
        regions,
        transitions,
        undecided,
        average,
        model: model_text(p, checking, o.radius, &t.origin),
    })
}

/// Whether the strategy has a rule a timing abstraction is built for (the error says why
/// not).
pub(super) fn rule_of(s: &NamedStrategy) -> Result<(), TrafficError> {
    checking(&s.name, &s.strategy).map(|_| ()).map_err(|e| match e {
        TrafficError::NoRule { name, .. } => TrafficError::NoRule { name, kind: s.kind.to_string() },
        e => e,
    })
}

/// How `strategy` checks its rule, and the rule as a claim.
fn checking(name: &str, strategy: &Strategy) -> Result<(Checking, Claim), TrafficError> {
    let (checking, rule) = match strategy {
        Strategy::Event(rule) => (Checking::Continuous, rule),
        Strategy::Petc { period, heartbeat, rule } => (Checking::Periodic { h: *period, kbar: *heartbeat }, rule),
        _ => return Err(TrafficError::NoRule { name: name.to_string(), kind: String::new() }),
    };
    let claim = match rule {
        EventRule::Lebesgue { delta } => Claim::Deviation { limit: *delta },
        EventRule::Relative { c } => Claim::Relative { c: *c },
        EventRule::Custom { .. } | EventRule::Quadratic(_) => return Err(TrafficError::TimingRule { name: name.to_string() }),
    };
    Ok((checking, claim))
}

/// The cells of the table and of what it leaves out, in the partition's order, with their
/// windows.
fn cells_of(t: &crate::certify::timing::Timing, checking: Checking) -> Vec<Cell> {
    let mut cells: Vec<Cell> = t
        .table
        .regions
        .iter()
        .map(|r| Cell {
            id: 0,
            cell: Bounds { lower: r.lower.clone(), upper: r.upper.clone() },
            tau_lo: Some(r.tau_lo),
            // A petc sample is at a check, after the continuous rule has fired: not tau_hi.
            tau_hi: if let Checking::Periodic { .. } = checking { None } else { r.tau_hi },
            window: window(r.tau_lo, r.tau_hi, checking),
            units: None,
            witness: None,
            left_out: None,
        })
        .collect();
    cells.extend(t.left_out.iter().map(|l| Cell {
        id: 0,
        cell: Bounds { lower: l.lower.clone(), upper: l.upper.clone() },
        tau_lo: None,
        tau_hi: None,
        window: None,
        units: None,
        witness: None,
        left_out: Some(l.why.describe()),
    }));
    cells.sort_by(|a, b| a.cell.lower.partial_cmp(&b.cell.lower).unwrap_or(std::cmp::Ordering::Equal));
    cells.iter_mut().enumerate().for_each(|(i, c)| c.id = i);
    cells
}

/// The window of a cell with `[tau_lo, tau_hi]` (see the module docs).
fn window(tau_lo: f64, tau_hi: Option<f64>, checking: Checking) -> Option<[f64; 2]> {
    match checking {
        Checking::Continuous => tau_hi.map(|hi| [tau_lo, hi]),
        Checking::Periodic { h, kbar } => {
            let mut passed = (tau_lo / h).floor().min(kbar as f64) as u64;
            // Every check at i h <= tau_lo passes: the largest such i, with room for rounding.
            while passed > 0 && passed as f64 * h * (1.0 + 1e-12) > tau_lo {
                passed -= 1;
            }
            let first = (passed + 1).min(kbar);
            Some([first as f64 * h, kbar as f64 * h])
        }
    }
}

/// The model's time unit: `h` for a `petc` rule; otherwise a power of ten a thousandth of the
/// shortest window's start or less, and large enough that the cap is at most [`MAX_UNITS`].
fn time_unit(cells: &[Cell], checking: Checking, cap: f64) -> f64 {
    if let Checking::Periodic { h, .. } = checking {
        return h;
    }
    let shortest = cells.iter().filter_map(|c| c.window.map(|w| w[0])).fold(cap, f64::min);
    let by_shortest = 10f64.powi((shortest / 1000.0).log10().floor() as i32);
    let by_cap = 10f64.powi((cap / MAX_UNITS as f64).log10().ceil() as i32);
    by_shortest.max(by_cap)
}

/// `[lo, hi]` in units: `lo` rounded down, `hi` up (so that the integers bound the window);
/// refused past [`MAX_UNITS`] (never clamped, which would cut the window).
fn units(lo: f64, hi: f64, unit: f64) -> Result<[u64; 2], TrafficError> {
    let top = hi / unit;
    if top.is_nan() || top > MAX_UNITS as f64 - 2.0 {
        return Err(TrafficError::Units { value: hi / unit, limit: MAX_UNITS });
    }
    let mut a = (lo / unit).floor().max(0.0) as u64;
    while a > 0 && a as f64 * unit > lo {
        a -= 1;
    }
    let mut b = (hi / unit).ceil() as u64;
    while (b as f64) * unit < hi {
        b += 1;
    }
    Ok([a, b.max(a)])
}

/// The first inter-sample time of the cell's centre (nominal, undisturbed), simulated to a
/// little past `hi`.
fn witness(p: &Problem, strategy: &Strategy, c: &Cell, hi: f64) -> Option<CellWitness> {
    let x: Vec<f64> = c.cell.lower.iter().zip(&c.cell.upper).map(|(a, b)| 0.5 * (a + b)).collect();
    let tau = super::first_interval(p, strategy, &x, hi * 1.5 + 1e-9)?;
    Some(CellWitness { x, tau })
}

/// What the cells do not cover: the outside of the cube `[-R, R]^n` and the boxes of its
/// partition that do not meet the ball (the cells are the others).
struct Beyond {
    radius: f64,
    dropped: Vec<Vec<Interval>>,
}

impl Beyond {
    fn new(n: usize, o: &TimingSettings) -> Self {
        let mut dropped = cube_partition(n, o.radius, o.bisections);
        dropped.retain(|b| norm(b).lo > o.radius);
        Beyond { radius: o.radius, dropped }
    }

    /// Whether the box `b` may hold a point outside every cell.
    fn meets(&self, b: &[Interval]) -> bool {
        b.iter().any(|v| v.lo < -self.radius || v.hi > self.radius) || self.dropped.iter().any(|d| meets(b, d))
    }
}

/// Whether two boxes meet (closed).
fn meets(a: &[Interval], b: &[Interval]) -> bool {
    a.iter().zip(b).all(|(x, y)| x.lo <= y.hi && y.lo <= x.hi)
}

/// The transitions of every cell with a window, and what is undecided about them.
fn transitions(reach: &Reach, cells: &[Cell], beyond: &Beyond) -> (Vec<Transition>, Vec<Undecided>) {
    let boxes: Vec<Vec<Interval>> = cells.iter().map(|c| c.cell.lower.iter().zip(&c.cell.upper).map(|(a, b)| Interval::new(*a, *b)).collect()).collect();
    let next: Vec<(usize, Option<Targets>)> = cells
        .par_iter()
        .filter_map(|c| c.window.map(|w| (c.id, w)))
        .map(|(id, [lo, hi])| (id, reach.next_states(&boxes[id], lo, hi, PIECES).map(|n| targets(&n, &boxes, beyond))))
        .collect();
    let (mut out, mut undecided) = (Vec::new(), Vec::new());
    for (from, t) in next {
        match t {
            None => {
                // Nothing is known of where it goes: every cell may follow (so that the cycle
                // means still bound the runs that stay among the cells).
                undecided.push(Undecided::Cell { id: from, why: "the enclosure of the next state fails: every cell is listed as next".into() });
                out.push(Transition { from, to: (0..cells.len()).collect(), early: None });
            }
            Some((to, leaves)) => {
                if leaves {
                    undecided
                        .push(Undecided::Cell { id: from, why: format!("the next state may leave the cells (the partition of |x| <= {})", beyond.radius) });
                }
                out.push(Transition { from, to, early: None });
            }
        }
    }
    (out, undecided)
}

/// The cells next, and whether the next state may leave the cells.
type Targets = (Vec<usize>, bool);

/// The cells that meet one of the boxes `next`, and whether one of them may leave the cells.
fn targets(next: &[Vec<Interval>], cells: &[Vec<Interval>], beyond: &Beyond) -> Targets {
    let to = (0..cells.len()).filter(|&j| next.iter().any(|n| meets(n, &cells[j]))).collect();
    (to, next.iter().any(|n| beyond.meets(n)))
}

/// Karp's extreme cycle means over the cells with a window.
fn averages(cells: &[Cell], transitions: &[Transition], unit: f64) -> Average {
    let mut succ = vec![Vec::new(); cells.len()];
    for t in transitions {
        succ[t.from] = t.to.iter().copied().filter(|&j| cells[j].units.is_some()).collect();
    }
    let lo: Vec<i64> = cells.iter().map(|c| c.units.map_or(0, |u| u[0] as i64)).collect();
    let hi: Vec<i64> = cells.iter().map(|c| c.units.map_or(0, |u| u[1] as i64)).collect();
    let mean = |c: &karp::CycleMean| c.num as f64 / c.den as f64 * unit;
    let min = karp::min_cycle_mean_by_components(&succ, &lo);
    let max = karp::max_cycle_mean_by_components(&succ, &hi);
    // Two roundings: the bounds moved outward by a few ulps.
    Average {
        min: min.as_ref().map(|c| mean(c) * (1.0 - 4.0 * f64::EPSILON)),
        min_cycle: min.map(|c| c.cycle).unwrap_or_default(),
        max: max.as_ref().map(|c| mean(c) * (1.0 + 4.0 * f64::EPSILON)),
        max_cycle: max.map(|c| c.cycle).unwrap_or_default(),
    }
}

/// The sentence of what the abstraction covers.
fn model_text(p: &Problem, checking: Checking, radius: f64, origin: &str) -> String {
    let checked = match checking {
        Checking::Continuous => "watched continuously".to_string(),
        Checking::Periodic { h, kbar } => format!("checked at t_k + i h (h = {h} s, i = 1..{kbar})"),
    };
    let params = if p.model.parameters.is_empty() { "no parameters" } else { "every parameter in its range" };
    let dist = if p.disturbances.channels.is_empty() { "no disturbance" } else { "every disturbance in its bounds" };
    format!(
        "the plant as the scenario gives it ({params}, {dist}), the rule {checked}; cells: the boxes of the partition of |x_k| <= {radius}; \
         transitions: the cells a validated enclosure of the next sample meets (an over-approximation); {origin}"
    )
}
