//! Certified timing of an event rule: for each box of a partition of the region, `tau_lo`, a
//! time before which the rule fires for no `x_k` in the box, parameter or disturbance, and
//! `tau_hi`, a time by which it has fired for all of them (when that is proved within the
//! cap). This is the timing abstraction of event-triggered control (Delimpaltadakis & Mazo's
//! regions, which ETCetera builds with dReal and Flow*), here for the uncertain plant, by the
//! enclosures of [`super::enclosure`].
//!
//! `tau_lo`: the largest `T` (bisection on `[0, cap]`, to 1/4096 of the cap) for which the
//! enclosure of `e` on `[0, T]` proves the rule's ratio below 1. When nothing above
//! `cap / 4096` is proved, the search goes on below it: the largest `cap / 4096 / 2^k` that is
//! proved (a bisection on `k`), then a bisection between it and its double to 1/4096 of it,
//! so that the resolution is relative to the time found and a long cap costs a few probes,
//! never a zero. Times below the *floor*, the scenario's `zeno_floor` (an interval below it
//! stops a run `zeno`), are not searched. `tau_hi`: the end of the first step (steps of
//! `cap / 256`) at whose end every enclosed deviation violates the rule: `min |e| >= delta`
//! (Lebesgue), `min |e| >= c max |x_k + e|` (relative).
//!
//! # The region and the grid
//!
//! The partition is of the region ([`StateRegion`]): the ball `|x_k| <= R` (each orthant of
//! `[-R, R]^n` bisected `depth` times, the boxes that miss the ball dropped) or a box (split
//! at the origin when it holds it, each piece bisected `depth` times). With a grid
//! ([`TimingOptions::grid`], on a box only) the table's boxes are the grid's cells instead,
//! in row-major order (the first state's index slowest; [`StateRegion::cells`]), each
//! certified as a whole: the cell is split at the origin when it holds it, and a piece with
//! nothing proved is bisected, at most `depth` times; the cell's `tau_lo` is the least over
//! its pieces and its `tau_hi` the largest (none when a piece has none). A cell with a piece
//! still unproved at that depth is left out, whole.
//!
//! # The origin
//!
//! The relative rule `|x_k - x| <= c |x|` vanishes at `x_k = 0`, so no enclosure of `e`
//! proves it on a box containing the origin. When the origin is an equilibrium of the loop
//! and the plant has no disturbance, such a box gets the `tau_lo` proved in scaled
//! coordinates over the cones from the origin ([`super::origin`]): the claim is scale-free
//! there, so a `tau_lo` valid for the cone is valid for every point of the box. Otherwise (a
//! disturbance moves `x` off the origin at once, or the origin is not an equilibrium) those
//! boxes are left out.
//!
//! # What a table holds
//!
//! Every box of the table has `tau_lo >= floor > 0`, so a `region-table` strategy reads every
//! table [`timing_table`] returns ([`RegionTable::check`] is run on it). A box with nothing
//! proved above the floor is **left out** of the table ([`LeftOut`], with why): the strategy's
//! fallback covers it, and the report and the file (`left_out`) say so. When no box is left,
//! there is no table ([`TimingError::NothingProved`]).
//!
//! # Networks
//!
//! The table is of the plant without a network: the input switches at the sampling instant.
//! Delays, losses and a quantizer change when the rule fires, so a scenario with a
//! `[network]` section is refused ([`TimingError::Network`]).

use rayon::prelude::*;
use selftrig_expr::Interval;
use serde::Serialize;

use super::bnb::split_at_origin;
use super::claim::Claim;
use super::enclosure::Hold;
use super::field::{norm, Field};
use super::region::StateRegion;
use super::CertifyError;
use crate::scenario::Problem;
use crate::strategy::region::{parse_rule, rule_text, Region, RegionTable, TableError};

/// Settings of [`timing_table`] and [`timing`].
#[derive(Debug, Clone, PartialEq)]
pub struct TimingOptions {
    /// The region of `x_k` (see the [module docs](self)).
    pub region: StateRegion,
    /// The grid of cells of a box region: one count a state (see the [module docs](self)).
    pub grid: Option<Vec<usize>>,
    /// Bisections of each starting box (each halves the widest side): for the ball
    /// `2^n 2^depth` boxes before those outside it are dropped; with a grid, the most
    /// bisections of a cell's pieces.
    pub depth: u32,
    /// The longest time searched \[s\].
    pub cap: f64,
    /// Order of the Taylor tightening (see [`super::enclosure`]).
    pub order: usize,
}

impl TimingOptions {
    /// The defaults on the ball of radius `radius`: depth [`DEFAULT_DEPTH`], a cap of 1 s,
    /// order 4.
    pub fn new(radius: f64) -> TimingOptions {
        TimingOptions { region: StateRegion::ball(radius), grid: None, depth: DEFAULT_DEPTH, cap: 1.0, order: 4 }
    }
}

/// The most boxes a timing table may have before those outside the ball are dropped (with a
/// grid: the cells times `2^depth`, the most pieces they may be split into).
pub const MAX_TIMING_BOXES: u64 = 1 << 20;

/// The depth when none is given: [`DEFAULT_DEPTH`] bisections of each starting box, or with a
/// grid [`GRID_DEPTH`] of each cell's pieces at most.
pub fn default_depth(grid: bool) -> u32 {
    if grid {
        GRID_DEPTH
    } else {
        DEFAULT_DEPTH
    }
}

/// The default depth without a grid.
pub const DEFAULT_DEPTH: u32 = 9;

/// The default depth with a grid.
pub const GRID_DEPTH: u32 = 4;

/// The bisections of `tau_lo` stop at this fraction of the interval they start from.
const RESOLUTION: f64 = 4096.0;

/// The floor when the scenario's `zeno_floor` is shorter (the enclosures' shortest steps, a
/// 4096th of the time, stay normal numbers).
pub const SHORTEST_TIME: f64 = 1e-300;

/// Why no table is made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TimingError {
    /// A region [`StateRegion::check`] refuses, or a grid [`StateRegion::cells`] refuses.
    #[error(transparent)]
    Region(#[from] CertifyError),
    /// The cap is not positive and finite.
    #[error("the cap must be a positive finite number of seconds, got {cap}")]
    Cap {
        /// The cap given.
        cap: f64,
    },
    /// The cap is below the floor: every `tau_lo` would be.
    #[error("the cap of {cap} s is below the scenario's zeno_floor of {floor} s: every tau_lo would stop a run `zeno`; give a larger cap")]
    CapBelowFloor {
        /// The cap given.
        cap: f64,
        /// The floor.
        floor: f64,
    },
    /// More boxes than [`MAX_TIMING_BOXES`].
    #[error("depth {depth} gives 2^{exponent} boxes for {states} states, more than the limit of {MAX_TIMING_BOXES}: give a smaller depth")]
    Depth {
        /// The depth given.
        depth: u32,
        /// The model's states.
        states: usize,
        /// `log2` of the boxes (for the ball `n + depth`, [`boxes_exponent`]).
        exponent: u64,
    },
    /// A grid's cells, each split up to `2^depth` pieces, more than [`MAX_TIMING_BOXES`].
    #[error("depth {depth} may split each of the {cells} cells of the grid into 2^{depth} boxes, more than the limit of {MAX_TIMING_BOXES} in all: give a smaller depth or fewer cells")]
    CellDepth {
        /// The depth given.
        depth: u32,
        /// The grid's cells.
        cells: usize,
    },
    /// The scenario has a `[network]`, which the table does not model.
    #[error(
        "the timing table is of the plant without a network, and the scenario has a [network] section (its delays, losses \
         and quantizer change when the rule fires): tabulate a copy of the scenario without [network]"
    )]
    Network,
    /// The claim's rule is not one a table can state.
    #[error("{0}")]
    Rule(#[from] crate::strategy::region::RuleError),
    /// No box has a `tau_lo` of at least the floor.
    #[error(
        "none of the {boxes} boxes has a certified tau_lo of at least {floor} s (the floor: the scenario's zeno_floor), \
         so there is no table; smaller boxes (a larger depth) or a smaller radius give tighter enclosures"
    )]
    NothingProved {
        /// The boxes of the partition in the region (or the cells of the grid).
        boxes: usize,
        /// The floor \[s\].
        floor: f64,
    },
    /// No rule to tabulate (see [`claim_for`]).
    #[error("{0}")]
    Claim(String),
    /// The worker threads asked for cannot be had.
    #[error("{0}")]
    Threads(String),
    /// The table fails the check a `region-table` strategy makes (never expected: every box
    /// is built to pass it).
    #[error("the table built fails the check of a region-table strategy: {0}")]
    Table(TableError),
}

/// Why a box of the partition is left out of the table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Why {
    /// It holds the origin, the rule is relative and the plant has a disturbance (which moves
    /// `x` off the origin at once: the rule may fire at once).
    OriginDisturbed,
    /// It holds the origin, the rule is relative, and the scaled enclosure does not apply (the
    /// origin is not an equilibrium of the loop, or the field's derivatives cannot be formed).
    OriginNotScaled,
    /// No `tau_lo` of at least the floor is proved (the enclosure fails, or the rule may fire
    /// sooner).
    NotProved,
    /// The controller is not defined at every point of it (a run from there fails at once).
    Undefined,
}

impl Why {
    /// The reason in words.
    pub fn describe(self) -> &'static str {
        match self {
            Why::OriginDisturbed => "it holds the origin, where the relative rule vanishes, and the disturbance moves x off it at once",
            Why::OriginNotScaled => "it holds the origin, where the relative rule vanishes, and the scaled enclosure there does not apply",
            Why::NotProved => "no tau_lo of at least the floor is proved on it",
            Why::Undefined => "the controller is not defined at every point of it",
        }
    }
}

/// A box of the partition that is not in the table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LeftOut {
    /// Lower corner.
    pub lower: Vec<f64>,
    /// Upper corner.
    pub upper: Vec<f64>,
    /// Why.
    pub why: Why,
}

/// A timing table and what it leaves out.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Timing {
    /// The table (every box with `floor <= tau_lo`).
    pub table: RegionTable,
    /// The boxes of the partition (or the grid's cells) that are not in it, in partition order.
    pub left_out: Vec<LeftOut>,
    /// How the boxes containing the origin were handled.
    pub origin: String,
    /// The shortest `tau_lo` searched \[s\]: the scenario's `zeno_floor` (at least
    /// [`SHORTEST_TIME`]).
    pub floor: f64,
}

/// The table as `certify --timing --out FILE` writes it: `{"rule", "regions"}`, and
/// `"left_out"` (the boxes not in it, with why) when there are any.
#[derive(Serialize)]
struct TableFile<'a> {
    rule: &'a str,
    regions: &'a [Region],
    #[serde(skip_serializing_if = "<[LeftOut]>::is_empty")]
    left_out: &'a [LeftOut],
}

impl Timing {
    /// The JSON of the table file (see [`RegionTable::from_json`], which reads it back).
    pub fn file_json(&self) -> serde_json::Result<String> {
        serde_json::to_string_pretty(&TableFile { rule: &self.table.rule, regions: &self.table.regions, left_out: &self.left_out })
    }
}

/// The rule a timing table is built for: `rule` (`lebesgue:D` or `relative:C`), else the claim
/// of the strategy `strategy`, else that of the only strategy with one; the message says what
/// to give otherwise.
pub fn claim_for(p: &Problem, rule: Option<&str>, strategy: Option<&str>) -> Result<Claim, String> {
    if let Some(r) = rule {
        return parse_claim(r).ok_or_else(|| format!("--rule `{r}`: expected `lebesgue:D` or `relative:C` with D, C positive numbers"));
    }
    if let Some(name) = strategy {
        // A named strategy whose claim is refused says why (a `petc` or `dynamic` strategy).
        if let Some(Err(why)) = p.strategies.iter().find(|s| s.name == name).map(Claim::of) {
            return Err(format!("strategy `{name}`: {why}; give --rule"));
        }
    }
    let with: Vec<(String, Claim)> =
        p.strategies.iter().filter(|s| strategy.is_none_or(|n| n == s.name)).filter_map(|s| Claim::of(s).ok().map(|(c, _)| (s.name.clone(), c))).collect();
    match with.as_slice() {
        [(_, c)] => Ok(*c),
        [] => Err("no strategy with a rule or a deviation claim: give --rule".into()),
        _ => Err(format!(
            "several strategies have a claim ({}): give --strategy NAME or --rule",
            with.iter().map(|(n, _)| format!("`{n}`")).collect::<Vec<_>>().join(", ")
        )),
    }
}

/// `lebesgue:D` or `relative:C`.
fn parse_claim(r: &str) -> Option<Claim> {
    let (kind, v) = r.split_once(':')?;
    let v: f64 = v.trim().parse().ok().filter(|v: &f64| v.is_finite() && *v > 0.0)?;
    match kind.trim() {
        "lebesgue" => Some(Claim::Deviation { limit: v }),
        "relative" => Some(Claim::Relative { c: v }),
        _ => None,
    }
}

/// The document of `certify --timing --format json`.
#[derive(Debug, Serialize)]
pub struct TimingDocument<'a> {
    /// The scenario's name.
    pub scenario: &'a str,
    /// The region: `radius`, or `lower` and `upper`.
    #[serde(flatten)]
    pub region: &'a StateRegion,
    /// The grid's counts (absent without a grid).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub grid: Option<&'a [usize]>,
    /// How long the table took \[s\].
    pub seconds: f64,
    /// The table.
    pub timing: &'a RegionTable,
    /// The shortest `tau_lo` searched \[s\].
    pub floor: f64,
    /// How the origin's boxes were handled.
    pub origin: &'a str,
    /// The boxes left out.
    pub left_out: &'a [LeftOut],
}

impl Timing {
    /// The JSON document of the table for the scenario `scenario` built with the options `o`
    /// in `seconds`.
    pub fn document<'a>(&'a self, scenario: &'a str, o: &'a TimingOptions, seconds: f64) -> TimingDocument<'a> {
        TimingDocument {
            scenario,
            region: &o.region,
            grid: o.grid.as_deref(),
            seconds,
            timing: &self.table,
            floor: self.floor,
            origin: &self.origin,
            left_out: &self.left_out,
        }
    }
}

/// The table of `certify --timing` as the command line and Python build it: the options
/// checked ([`check`]), the rule chosen ([`claim_for`]), the table built on `threads` workers
/// ([`timing_table`]); with the seconds the table took.
pub fn tabulate(p: &Problem, rule: Option<&str>, strategy: Option<&str>, o: &TimingOptions, threads: Option<usize>) -> Result<(Timing, f64), TimingError> {
    check(p, o)?;
    let claim = claim_for(p, rule, strategy).map_err(TimingError::Claim)?;
    let pool = crate::batch::thread_pool(threads).map_err(|e| TimingError::Threads(e.to_string()))?;
    let start = std::time::Instant::now();
    let t = pool.install(|| timing_table(p, claim, o))?;
    Ok((t, start.elapsed().as_secs_f64()))
}

/// Checks the options of [`timing_table`] on `problem`: the region ([`StateRegion::check`]),
/// the grid ([`StateRegion::cells`]), the cap (positive, finite, at least the floor), the
/// depth (at most [`MAX_TIMING_BOXES`] boxes) and no `[network]`.
pub fn check(problem: &Problem, o: &TimingOptions) -> Result<(), TimingError> {
    let states = problem.model.states.len();
    o.region.check(&problem.model.states)?;
    let cells = match &o.grid {
        Some(g) => Some(o.region.cells(g, &problem.model.states).map_err(CertifyError::Region)?.len()),
        None => None,
    };
    if !(o.cap.is_finite() && o.cap > 0.0) {
        return Err(TimingError::Cap { cap: o.cap });
    }
    let floor = floor_of(problem);
    if o.cap < floor {
        return Err(TimingError::CapBelowFloor { cap: o.cap, floor });
    }
    match cells {
        Some(cells) if cells as u64 > MAX_TIMING_BOXES.checked_shr(o.depth).unwrap_or(0) => {
            return Err(TimingError::CellDepth { depth: o.depth, cells });
        }
        Some(_) => {}
        None => {
            let exponent = u64::from(o.depth) + o.region.start_exponent(states);
            if exponent > u64::from(MAX_TIMING_BOXES.trailing_zeros()) {
                return Err(TimingError::Depth { depth: o.depth, states, exponent });
            }
        }
    }
    if problem.network.is_some() {
        return Err(TimingError::Network);
    }
    Ok(())
}

/// The timing table of `claim`'s rule on `problem`'s plant (parameters in their ranges,
/// disturbances in their bounds), checked: the options ([`check`]), and the table itself is
/// one a `region-table` strategy reads ([`crate::strategy::region`]), with the boxes it
/// leaves out.
pub fn timing_table(problem: &Problem, claim: Claim, o: &TimingOptions) -> Result<Timing, TimingError> {
    check(problem, o)?;
    parse_rule(&rule_text(&claim.rule()).unwrap_or_default())?;
    let t = build(problem, claim, o);
    if t.table.regions.is_empty() {
        return Err(TimingError::NothingProved { boxes: t.left_out.len(), floor: t.floor });
    }
    t.table.check(problem.model.states.len()).map_err(TimingError::Table)?;
    t.table.claim().map_err(|e| TimingError::Table(e.into()))?;
    Ok(t)
}

/// The table of [`timing_table`] without its checks (the boxes it leaves out dropped): for
/// callers whose problem has no `[network]` and whose options [`check`] accepts.
pub fn timing(problem: &Problem, claim: Claim, o: &TimingOptions) -> RegionTable {
    build(problem, claim, o).table
}

/// `n + depth`: a table has `2^(n + depth)` boxes before those outside the ball are dropped.
pub fn boxes_exponent(depth: &u32, states: &usize) -> u64 {
    u64::from(*depth) + *states as u64
}

/// The floor of `problem` (see the [module docs](self)).
fn floor_of(problem: &Problem) -> f64 {
    problem.settings.zeno_floor.max(SHORTEST_TIME)
}

/// What every box's search needs.
struct Context<'a> {
    field: &'a Field,
    claim: Claim,
    w: Vec<Interval>,
    p: Vec<Interval>,
    order: usize,
    cap: f64,
    floor: f64,
    /// No disturbance.
    still: bool,
}

/// The table and the boxes left out.
fn build(problem: &Problem, claim: Claim, o: &TimingOptions) -> Timing {
    let field = Field::new(&problem.model);
    let w = super::disturbance_box(problem);
    let p = super::parameter_box(problem);
    let still = w.iter().all(|v| v.lo == 0.0 && v.hi == 0.0);
    let cx = Context { field: &field, claim, w, p, order: o.order, cap: o.cap, floor: floor_of(problem), still };
    let boxes = match &o.grid {
        Some(g) => o.region.cells(g, &problem.model.states).unwrap_or_default(),
        None => partition(field.n, o),
    };
    let judged: Vec<Result<Region, LeftOut>> = match o.grid {
        Some(_) => boxes.par_iter().map(|b| cell(&cx, b, o.depth)).collect(),
        None => boxes.par_iter().map(|b| region(&cx, b)).collect(),
    };
    let (mut regions, mut left_out) = (Vec::new(), Vec::new());
    for r in judged {
        match r {
            Ok(r) => regions.push(r),
            Err(l) => left_out.push(l),
        }
    }
    let origin = origin_note(&cx, &boxes, &left_out);
    Timing { table: RegionTable { rule: rule_text(&claim.rule()).unwrap_or_default(), regions }, left_out, origin, floor: cx.floor }
}

/// The boxes of the partition that meet the region: its starting boxes bisected `depth`
/// times.
fn partition(n: usize, o: &TimingOptions) -> Vec<Vec<Interval>> {
    let mut boxes = o.region.start(n);
    for _ in 0..o.depth {
        boxes = boxes.iter().flat_map(|b| super::bnb::bisect(b)).collect();
    }
    boxes.retain(|b| !o.region.misses(b));
    boxes
}

/// The partition of the cube `[-radius, radius]^n`: each orthant bisected `depth` times (the
/// widest side each time); a table's boxes are those of it that meet the ball.
pub(crate) fn cube_partition(n: usize, radius: f64, depth: u32) -> Vec<Vec<Interval>> {
    let mut boxes = super::bnb::orthants(n, radius);
    for _ in 0..depth {
        boxes = boxes.iter().flat_map(|b| super::bnb::bisect(b)).collect();
    }
    boxes
}

/// Whether the relative rule's box `b` holds the origin (where it is proved by scaling).
fn at_origin(claim: Claim, b: &[Interval]) -> bool {
    matches!(claim, Claim::Relative { .. }) && b.iter().all(|v| v.contains(0.0))
}

/// The box `b` with its intervals, or why it is left out.
fn region(cx: &Context<'_>, b: &[Interval]) -> Result<Region, LeftOut> {
    let out = |why| LeftOut { lower: b.iter().map(|v| v.lo).collect(), upper: b.iter().map(|v| v.hi).collect(), why };
    // Interval evaluation clips kappa to its domain: a box where it is undefined is no box of
    // a run (the plant's own domain is checked by every step of the enclosure).
    if cx.field.control_undefined(b).is_some() {
        return Err(out(Why::Undefined));
    }
    let (tau_lo, tau_hi) = if at_origin(cx.claim, b) {
        if !cx.still {
            return Err(out(Why::OriginDisturbed));
        }
        if let Err(Some(_)) = super::origin::ratio_at_origin(cx.field, cx.claim, b, cx.floor, &cx.p) {
            return Err(out(Why::OriginNotScaled));
        }
        // (The rule cannot be proved to fire at x_k = 0, where x stays: no tau_hi.)
        let holds = |t: f64| matches!(super::origin::ratio_at_origin(cx.field, cx.claim, b, t, &cx.p), Ok(r) if r < 1.0);
        (tau_lo(holds, cx.cap, cx.floor), None)
    } else {
        let hold = Hold::new(cx.field, b.to_vec(), &cx.w, &cx.p, cx.order);
        let by_models = |t: f64| matches!(super::tmhold::hold_ratio(cx.field, cx.claim, b, t, (&cx.w, &cx.p), cx.order, None), Some((r, _)) if r < 1.0);
        let lo = tau_lo(|t| holds_until(&hold, cx.claim, t) || by_models(t), cx.cap, cx.floor);
        (lo, if lo >= cx.floor { tau_hi(&hold, cx.claim, cx.cap) } else { None })
    };
    if tau_lo.is_nan() || tau_lo < cx.floor {
        return Err(out(Why::NotProved));
    }
    Ok(Region { lower: b.iter().map(|v| v.lo).collect(), upper: b.iter().map(|v| v.hi).collect(), tau_lo, tau_hi })
}

/// The grid's cell `b` certified whole (see the [module docs](self)): its pieces judged by
/// [`region`], those with nothing proved bisected up to `depth` times, then the piece with
/// the least `tau_lo` bisected while it is above that depth ([`refine`]); the cell left out
/// with the first piece's reason that stays.
fn cell(cx: &Context<'_>, b: &[Interval], depth: u32) -> Result<Region, LeftOut> {
    let mut todo: Vec<(Vec<Interval>, u32)> = split_at_origin(b).into_iter().map(|p| (p, 0)).collect();
    let mut pieces: Vec<(Region, u32)> = Vec::new();
    while let Some((piece, level)) = todo.pop() {
        match region(cx, &piece) {
            Ok(r) => pieces.push((r, level)),
            Err(l) if level < depth && matches!(l.why, Why::NotProved | Why::Undefined) => {
                todo.extend(super::bnb::bisect(&piece).into_iter().map(|p| (p, level + 1)));
            }
            Err(l) => return Err(LeftOut { lower: b.iter().map(|v| v.lo).collect(), upper: b.iter().map(|v| v.hi).collect(), why: l.why }),
        }
    }
    refine(cx, &mut pieces, depth);
    let lo = pieces.iter().map(|(r, _)| r.tau_lo).fold(f64::INFINITY, f64::min);
    let hi = pieces.iter().try_fold(0.0f64, |acc, (r, _)| r.tau_hi.map(|h| acc.max(h)));
    Ok(Region { lower: b.iter().map(|v| v.lo).collect(), upper: b.iter().map(|v| v.hi).collect(), tau_lo: lo, tau_hi: hi })
}

/// Bisects the piece with the least `tau_lo` (the cell's) while it is less than `depth`
/// bisections deep and its halves are proved, at most `2^depth` times: the cell's `tau_lo`
/// can only rise (each half's is at least as good a bound on less), and nears the least
/// first event time over the cell where it is (a corner, most often).
fn refine(cx: &Context<'_>, pieces: &mut Vec<(Region, u32)>, depth: u32) {
    for _ in 0..1usize << depth.min(16) {
        let Some(k) = (0..pieces.len()).min_by(|&a, &b| pieces[a].0.tau_lo.total_cmp(&pieces[b].0.tau_lo)) else { return };
        let (least, level) = (&pieces[k].0, pieces[k].1);
        if level >= depth {
            return;
        }
        let bounds: Vec<Interval> = least.lower.iter().zip(&least.upper).map(|(l, u)| Interval::new(*l, *u)).collect();
        let halves: Result<Vec<Region>, LeftOut> = super::bnb::bisect(&bounds).iter().map(|h| region(cx, h)).collect();
        match halves {
            Ok(h) => {
                pieces.swap_remove(k);
                pieces.extend(h.into_iter().map(|r| (r, level + 1)));
            }
            // A half not proved: the piece stays as it is, refined no further.
            Err(_) => pieces[k].1 = depth,
        }
    }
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

/// `tau_lo`: the longest time `holds` is proved for (see the module documentation); 0 when
/// none of at least `floor` is.
fn tau_lo(holds: impl Fn(f64) -> bool, cap: f64, floor: f64) -> f64 {
    if holds(cap) {
        return cap;
    }
    let lo = bisect(&holds, 0.0, cap, cap / RESOLUTION);
    if lo > 0.0 {
        return lo;
    }
    match below_resolution(&holds, cap / RESOLUTION, floor) {
        Some(t) => bisect(&holds, t, 2.0 * t, t / RESOLUTION),
        None => 0.0,
    }
}

/// The bisection of `[lo, hi]` (`holds(lo)` known or `lo = 0`, `holds(hi)` refused) down to
/// `resolution`: the last time proved.
fn bisect(holds: &impl Fn(f64) -> bool, mut lo: f64, mut hi: f64, resolution: f64) -> f64 {
    while hi - lo > resolution {
        let mid = 0.5 * (lo + hi);
        if holds(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// The largest `top / 2^k` (`k >= 1`, at least `floor`) that `holds` proves, by a bisection on
/// `k` (`holds(top)` refused); `None` when not even the smallest is proved.
fn below_resolution(holds: &impl Fn(f64) -> bool, top: f64, floor: f64) -> Option<f64> {
    // Two factors, each a normal power of two, so that every product is exact.
    let at = |k: i32| top * 0.5f64.powi(k / 2) * 0.5f64.powi(k - k / 2);
    let mut deepest = (top.log2() - floor.log2()).floor() as i32;
    while deepest > 0 && at(deepest) < floor {
        deepest -= 1;
    }
    if deepest < 1 || !holds(at(deepest)) {
        return None;
    }
    let (mut refused, mut proved) = (0, deepest);
    while proved - refused > 1 {
        let mid = refused + (proved - refused) / 2;
        if holds(at(mid)) {
            proved = mid;
        } else {
            refused = mid;
        }
    }
    Some(at(proved))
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

/// How the boxes containing the origin were handled, for the report.
fn origin_note(cx: &Context<'_>, boxes: &[Vec<Interval>], left_out: &[LeftOut]) -> String {
    let Claim::Relative { .. } = cx.claim else {
        return "the Lebesgue rule does not vanish at the origin: the boxes containing it are enclosed like any other".into();
    };
    let at: Vec<&Vec<Interval>> = boxes.iter().filter(|b| at_origin(cx.claim, b)).collect();
    if at.is_empty() {
        return "the relative rule vanishes at x_k = 0, which the region does not hold: no box is at the origin".into();
    }
    let out = left_out.iter().filter(|l| l.lower.iter().zip(&l.upper).all(|(a, b)| *a <= 0.0 && 0.0 <= *b)).count();
    let head = "the relative rule vanishes at x_k = 0";
    let why = if !cx.still {
        "the plant has a disturbance, which moves x off the origin at once (the rule may fire at once)".to_string()
    } else {
        match at.first().map(|b| super::origin::ratio_at_origin(cx.field, cx.claim, b, cx.floor, &cx.p)) {
            Some(Err(Some(reason))) => reason,
            _ if out == 0 => {
                return format!(
                    "{head}: each of the {} boxes containing the origin has the tau_lo proved in scaled coordinates x_k = s z over the \
                     cones from the origin (an equilibrium without disturbance), valid at every point of the box",
                    at.len()
                )
            }
            _ => format!("the scaled enclosure over the cones from the origin proves no tau_lo of at least {} s on some", cx.floor),
        }
    };
    format!("{head}: {why}: {out} of the {} boxes containing the origin are left out of the table (a region-table strategy's fallback covers them)", at.len())
}
