//! Traffic models of periodic event-triggered control on linear loops (the abstraction of
//! ETCetera: Delimpaltadakis & Mazo): the regions of the states `x_k` by their next `depth`
//! inter-sample times, which follow which, and the extreme cycle means of the inter-sample
//! time.
//!
//! The model covers the *undisturbed nominal* loop `x' = A x + B u`, `u = K x_k` held, read
//! exactly from the expressions ([`linear::extract`]: parameters at their nominal values;
//! anything not linear is refused, naming the expression and its term; a `[network]` or
//! disturbances, which the simulator models, are refused by name), with
//! a rule that is a quadratic form `z' S z` of `z = [x; x_k]` checked at `t_k + i h`,
//! `i = 1..=kbar`. With `M_i` the map of `i` periods (`x(t_k + i h) = M_i x_k`) and
//! `N_i = [M_i; I]' S [M_i; I]`, the inter-sample time of `x_k != 0` is the first `i < kbar`
//! with `x_k' N_i x_k > 0`, else `kbar`: the regions are cones.
//!
//! Each region, transition and early transition is
//! - `reachable`: a witness state realises it (for regions and transitions, confirmed by
//!   running the library's simulator on the nominal undisturbed plant from it);
//! - `unreachable`: an S-procedure certificate ([`certificate`]) checked in interval
//!   arithmetic over enclosures of `M_i` (an interval Taylor series with its remainder);
//! - `undecided`: neither; kept in the graph (so the cycle-mean bounds stay sound) and listed.

pub mod certificate;
mod early;
pub mod imat;
pub mod karp;
pub mod linear;
pub mod maps;
mod render;
pub mod search;
pub mod timing;
mod uppaal;

use serde::Serialize;

pub use certificate::{Certificate, Multiplier};
use search::{Decision, Node};

use crate::model::{Channel, Disturbances};
use crate::scenario::{Problem, StrategyKind};
use crate::sim::ode::Tolerances;
use crate::sim::{SampleRecorder, Simulator, Status};
use crate::strategy::Strategy;

/// The deepest sequences a model is built for.
pub const MAX_DEPTH: usize = 6;

/// The abstraction built.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// Regions of `x_k` by their sequences of inter-sample times (a `petc` strategy on a
    /// linear loop).
    Petc,
    /// Cells of `x_k` with certified timing and validated transitions (an `event` or `petc`
    /// strategy with a `lebesgue` or `relative` rule, on any plant): [`timing`].
    Timing,
}

/// What to build.
#[derive(Debug, Clone)]
pub struct TrafficOptions {
    /// The abstraction; `None`: `petc` for a `petc` strategy, `timing` for an `event` one.
    pub kind: Option<Kind>,
    /// Length `L` of the sequences of inter-sample times a region is named by (1..=6;
    /// `petc` only).
    pub depth: usize,
    /// Directions sampled on the unit sphere (`petc`).
    pub samples: usize,
    /// Seed of the random half of the directions and of the refinement (`petc`).
    pub seed: u64,
    /// The partition of a `timing` abstraction; its radius is required there.
    pub radius: Option<f64>,
    /// Bisections of each orthant (`timing`).
    pub bisections: u32,
    /// The longest time searched for an `event` rule's timing \[s\].
    pub cap: f64,
}

impl Default for TrafficOptions {
    fn default() -> Self {
        TrafficOptions { kind: None, depth: 1, samples: 4000, seed: 1, radius: None, bisections: 4, cap: 1.0 }
    }
}

/// Why no model is built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrafficError {
    /// No strategy of that name.
    #[error("no strategy named `{name}`; the scenario has: {}", names.join(", "))]
    NoStrategy {
        /// The name asked for.
        name: String,
        /// The scenario's strategies.
        names: Vec<String>,
    },
    /// A strategy that is not PETC, for a `petc` abstraction.
    #[error("strategy `{name}` is of kind `{kind}`: the `petc` abstraction is built for kind `petc` (the rule checked every period, with a heartbeat); `--kind timing` builds a timing abstraction of an `event` or `petc` rule")]
    NotPetc {
        /// The strategy.
        name: String,
        /// Its kind.
        kind: String,
    },
    /// A feature of the scenario that the model does not cover (the simulator does).
    #[error("{feature} (`{key}`) is not modelled by traffic models (they cover the undisturbed loop, sampled and applied at once): remove it to model the loop without it")]
    NotModelled {
        /// What.
        feature: &'static str,
        /// Its key.
        key: &'static str,
    },
    /// A strategy without a rule, for a `timing` abstraction.
    #[error("strategy `{name}` is of kind `{kind}`, which has no rule: traffic models are built for kinds `petc` and `event`")]
    NoRule {
        /// The strategy.
        name: String,
        /// Its kind.
        kind: String,
    },
    /// A rule the timing search does not bound.
    #[error("strategy `{name}`: a timing abstraction is built for the `lebesgue` and `relative` rules (the ones certify --timing bounds); its rule is `custom` or `quadratic`")]
    TimingRule {
        /// The strategy.
        name: String,
    },
    /// No radius for a `timing` abstraction.
    #[error("a timing abstraction needs the radius R of the region |x_k| <= R (--radius)")]
    NoRadius,
    /// Too many cells.
    #[error("{cells} cells, more than the limit of {limit} for a timing abstraction: give fewer bisections")]
    TooManyCells {
        /// The partition's boxes.
        cells: u64,
        /// The limit.
        limit: usize,
    },
    /// A time too long for the model's time unit.
    #[error("a time of {value} time units is more than the limit of {limit} (UPPAAL's clock bounds): give a shorter cap or heartbeat")]
    Units {
        /// The time in units.
        value: f64,
        /// The limit.
        limit: u64,
    },
    /// The timing table refused (radius, cap, network, nothing proved).
    #[error("{0}")]
    Timing(crate::certify::timing::TimingError),
    /// A depth outside `1..=6`.
    #[error("the depth must be 1 to {MAX_DEPTH}, got {0}")]
    Depth(usize),
    /// An expression that is not linear.
    #[error("{what} `{expr}` is not linear in {over}: {why}; the `petc` abstraction needs a linear plant and a linear law (a timing abstraction, kind `timing`, takes any plant and a lebesgue or relative rule)")]
    NotLinear {
        /// `dynamics[i]` or `controller[j]`.
        what: String,
        /// Its source.
        expr: String,
        /// The variables.
        over: String,
        /// Why.
        why: String,
    },
    /// A rule that is no quadratic form.
    #[error("{0}")]
    Rule(String),
    /// Too many sequences.
    #[error("{candidates} sequences of length {level} to decide, more than {limit}: give a smaller depth")]
    TooLarge {
        /// The level.
        level: usize,
        /// Its sequences.
        candidates: usize,
        /// The limit.
        limit: usize,
    },
}

/// The status of a region or transition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum RegionStatus {
    /// With a witness.
    Reachable,
    /// With a certificate.
    Unreachable,
    /// Neither.
    Undecided,
}

/// One region: the states `x_k != 0` whose next inter-sample times are `k` (in checks of
/// `h`). A `k` shorter than the depth is an unreachable prefix: every sequence starting with
/// it is unreachable.
#[derive(Debug, Clone, Serialize)]
pub struct Region {
    /// Its index.
    pub id: usize,
    /// The inter-sample times, in checks.
    pub k: Vec<u64>,
    /// Its status.
    pub status: RegionStatus,
    /// A unit state in it (simulated), when reachable.
    pub witness: Option<Vec<f64>>,
    /// The certificate, when unreachable.
    pub certificate: Option<Certificate>,
}

/// The regions that can follow `from` (after its first inter-sample time, or, with `early`,
/// after an update forced at check `early` before the rule fired).
#[derive(Debug, Clone, Serialize)]
pub struct Transition {
    /// The region left.
    pub from: usize,
    /// The regions that can follow (reachable or undecided).
    pub to: Vec<usize>,
    /// The check of a forced early update, or `null`.
    pub early: Option<u64>,
}

/// Something neither witnessed nor proved unreachable.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "what", rename_all = "lowercase")]
pub enum Undecided {
    /// A region.
    Region {
        /// Its id.
        id: usize,
        /// Its `k`.
        k: Vec<u64>,
    },
    /// A transition.
    Transition {
        /// From.
        from: usize,
        /// To.
        to: usize,
        /// The forced check, or `null`.
        early: Option<u64>,
    },
    /// A cell of a timing abstraction without timing or with successors not all known.
    Cell {
        /// Its id.
        id: usize,
        /// Why.
        why: String,
    },
}

impl Undecided {
    /// The region, the transition's source, or the cell.
    pub fn id(&self) -> usize {
        match self {
            Undecided::Region { id, .. } | Undecided::Cell { id, .. } => *id,
            Undecided::Transition { from, .. } => *from,
        }
    }
}

/// The extreme cycle means of the inter-sample time [s] over a transition graph.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Average {
    /// The least cycle mean (`null` without a cycle).
    pub min: Option<f64>,
    /// A cycle attaining it (region ids).
    pub min_cycle: Vec<usize>,
    /// The largest cycle mean.
    pub max: Option<f64>,
    /// A cycle attaining it.
    pub max_cycle: Vec<usize>,
}

/// The matrices of the loop (row-major rows).
#[derive(Debug, Clone, Serialize)]
pub struct LoopMatrices {
    /// `A`.
    pub a: Vec<Vec<f64>>,
    /// `B`.
    pub b: Vec<Vec<f64>>,
    /// `K`.
    pub k: Vec<Vec<f64>>,
    /// The rule's symmetric matrix (midpoints) over `[x; x_k]`.
    pub s: Vec<Vec<f64>>,
}

/// A traffic model.
#[derive(Debug, Clone, Serialize)]
pub struct Traffic {
    /// The strategy.
    pub strategy: String,
    /// `petc`.
    pub kind: &'static str,
    /// The checking period `h` [s].
    pub period: f64,
    /// The heartbeat `kbar`.
    pub heartbeat: u64,
    /// `L`.
    pub depth: usize,
    /// The regions, ordered by `k`.
    pub regions: Vec<Region>,
    /// The transitions (reachable or undecided targets).
    pub transitions: Vec<Transition>,
    /// What is undecided.
    pub undecided: Vec<Undecided>,
    /// Over the regions and transitions not proved unreachable (a sound bound).
    pub average: Average,
    /// Over the witnessed regions and transitions only (what the loop is known to do).
    pub average_reachable: Average,
    /// What the abstraction covers.
    pub model: String,
    /// The loop.
    pub matrices: LoopMatrices,
}

impl Traffic {
    /// Nothing undecided.
    pub fn decided(&self) -> bool {
        self.undecided.is_empty()
    }

    /// The report as text.
    pub fn text(&self) -> String {
        render::text(self)
    }

    /// The regions and transitions as a Graphviz digraph.
    pub fn dot(&self) -> String {
        render::dot(self)
    }
}

/// A traffic model of either kind; its JSON is the model's (each has `"kind"`).
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum Model {
    /// Regions of a `petc` strategy on a linear loop.
    Petc(Traffic),
    /// Cells with timing.
    Timing(timing::TimingTraffic),
}

impl Model {
    /// What is undecided.
    pub fn undecided(&self) -> &[Undecided] {
        match self {
            Model::Petc(t) => &t.undecided,
            Model::Timing(t) => &t.undecided,
        }
    }

    /// Nothing undecided.
    pub fn decided(&self) -> bool {
        self.undecided().is_empty()
    }

    /// The report as text.
    pub fn text(&self) -> String {
        match self {
            Model::Petc(t) => render::text(t),
            Model::Timing(t) => render::timing_text(t),
        }
    }

    /// The Graphviz digraph.
    pub fn dot(&self) -> String {
        match self {
            Model::Petc(t) => render::dot(t),
            Model::Timing(t) => render::timing_dot(t),
        }
    }

    /// UPPAAL's XML: one timed automaton (see [`uppaal`]).
    pub fn uppaal(&self) -> String {
        match self {
            Model::Petc(t) => uppaal::petc(t),
            Model::Timing(t) => uppaal::timing(t),
        }
    }
}

/// Builds the traffic model of the strategy `name` of `p`: the abstraction `o.kind`, by
/// default `petc` for a `petc` strategy and `timing` otherwise.
pub fn build(p: &Problem, name: &str, o: &TrafficOptions) -> Result<Model, TrafficError> {
    let s = strategy(p, name)?;
    let kind = o.kind.unwrap_or(if s.kind == StrategyKind::Petc { Kind::Petc } else { Kind::Timing });
    match kind {
        Kind::Petc => traffic(p, name, o).map(Model::Petc),
        Kind::Timing => {
            timing::rule_of(s)?;
            let radius = o.radius.ok_or(TrafficError::NoRadius)?;
            let settings = timing::TimingSettings { radius, bisections: o.bisections, cap: o.cap, order: 4 };
            timing::timing(p, name, &s.strategy, &settings).map(Model::Timing)
        }
    }
}

/// The strategy `name` of `p`.
fn strategy<'a>(p: &'a Problem, name: &str) -> Result<&'a crate::scenario::NamedStrategy, TrafficError> {
    p.strategies
        .iter()
        .find(|s| s.name == name)
        .ok_or_else(|| TrafficError::NoStrategy { name: name.to_string(), names: p.strategies.iter().map(|s| s.name.clone()).collect() })
}

/// Builds the `petc` traffic model (regions on a linear loop) of the strategy `name` of `p`.
pub fn traffic(p: &Problem, name: &str, o: &TrafficOptions) -> Result<Traffic, TrafficError> {
    let s = strategy(p, name)?;
    let Strategy::Petc { period, heartbeat, rule } = &s.strategy else {
        return Err(TrafficError::NotPetc { name: name.to_string(), kind: s.kind.to_string() });
    };
    debug_assert_eq!(s.kind, StrategyKind::Petc);
    if o.depth == 0 || o.depth > MAX_DEPTH {
        return Err(TrafficError::Depth(o.depth));
    }
    if p.network.is_some() {
        return Err(TrafficError::NotModelled { feature: "a network (delay, loss, quantization, sampler site)", key: "network" });
    }
    if !p.model.disturbances.is_empty() {
        return Err(TrafficError::NotModelled { feature: "a disturbance", key: "model.disturbances" });
    }
    let lp = linear::extract(&p.model, rule)?;
    let maps = maps::Maps::new(&lp, *period, *heartbeat);
    let levels = o.depth + 1;
    let sampled = search::sample(&maps, levels, o.samples.max(16), o.seed);
    let confirm = |k: &[u64], x: &[f64]| simulated(p, &s.strategy, *period, k, x);
    let explored = search::explore(&maps, &sampled, levels, o.depth, &confirm)?;
    let regions = regions(&explored, o.depth);
    let mut undecided = Vec::new();
    for r in regions.iter().filter(|r| r.status == RegionStatus::Undecided) {
        undecided.push(Undecided::Region { id: r.id, k: r.k.clone() });
    }
    let (mut transitions, edges) = graph(&regions, &explored[o.depth], &mut undecided);
    transitions.extend(early::early(&maps, &sampled, &regions, o.seed, &mut undecided));
    let average = averages(&regions, &edges, *period, false);
    let average_reachable = averages(&regions, &edges, *period, true);
    Ok(Traffic {
        strategy: name.to_string(),
        kind: "petc",
        period: *period,
        heartbeat: *heartbeat,
        depth: o.depth,
        regions,
        transitions,
        undecided,
        average,
        average_reachable,
        model: model_text(p, *period, *heartbeat, &rule.describe_check()),
        matrices: matrices(&lp),
    })
}

/// The sentence of what the abstraction covers.
fn model_text(p: &Problem, h: f64, kbar: u64, rule: &str) -> String {
    let params: Vec<String> = p.model.parameters.iter().map(|q| format!("{} = {}", q.name, q.nominal)).collect();
    let mut out = format!(
        "the nominal linear loop x' = A x + B u, u = K x_k held, {}; the rule {rule} checked at t_k + i h exactly (h = {h} s, i = 1..{kbar}); states x_k != 0 (the regions are cones)",
        if params.is_empty() { "no parameters".to_string() } else { format!("parameters at their nominal values ({})", params.join(", ")) },
    );
    if p.model.parameters.iter().any(|q| q.actual != q.nominal) {
        out += "; not the plant with the actual parameter values";
    }
    out
}

fn matrices(lp: &linear::LinearLoop) -> LoopMatrices {
    let rows = |v: &[f64], c: usize| v.chunks(c.max(1)).map(<[f64]>::to_vec).collect();
    LoopMatrices { a: rows(&lp.a, lp.n), b: rows(&lp.b, lp.m), k: rows(&lp.k, lp.n), s: rows(&lp.s.mid(), 2 * lp.n) }
}

/// The sampling instants of the simulator on the nominal undisturbed plant from `x` up to
/// `horizon` (tight tolerances); `None` when the run fails.
fn sampled(p: &Problem, strategy: &Strategy, x: &[f64], horizon: f64) -> Option<Vec<f64>> {
    let mut settings = p.settings.clone();
    settings.horizon = horizon;
    settings.tolerances = Tolerances { rtol: 1e-12, atol: 1e-14 };
    let channels = p.disturbances.channels.iter().map(|c| Channel { bound: c.bound, segments: Vec::new() }).collect();
    let disturbances = Disturbances { channels };
    let sim = Simulator { system: &p.model, disturbances: &disturbances, actual: &p.nominal, nominal: &p.nominal, settings: &settings };
    let mut rec = SampleRecorder::default();
    let r = sim.run(strategy, x, &mut rec);
    (r.status == Status::Ok).then(|| rec.samples.into_iter().map(|s| s.0).collect())
}

/// Whether the simulator, on the nominal undisturbed plant from `x`, updates after exactly
/// `k[0], k[1], ...` checks.
pub fn simulated(p: &Problem, strategy: &Strategy, h: f64, k: &[u64], x: &[f64]) -> bool {
    let total: u64 = k.iter().sum();
    let Some(t) = sampled(p, strategy, x, (total as f64 + 0.5) * h) else { return false };
    t.len() > k.len() && t.windows(2).zip(k).all(|(w, &ki)| ((w[1] - w[0]) - ki as f64 * h).abs() <= 1e-9 * h * ki as f64)
}

/// The first inter-sample time of the simulator from `x` (nominal, undisturbed), when there
/// is one before `horizon`.
pub fn first_interval(p: &Problem, strategy: &Strategy, x: &[f64], horizon: f64) -> Option<f64> {
    let t = sampled(p, strategy, x, horizon)?;
    (t.len() >= 2).then(|| t[1] - t[0])
}

/// The regions: the sequences of length `depth`, and the unreachable shorter prefixes, by `k`.
fn regions(explored: &[Vec<Node>], depth: usize) -> Vec<Region> {
    let mut nodes: Vec<&Node> = explored[..depth - 1].iter().flatten().filter(|n| !n.decision.possible()).collect();
    nodes.extend(&explored[depth - 1]);
    nodes.sort_by(|a, b| a.k.cmp(&b.k));
    nodes
        .into_iter()
        .enumerate()
        .map(|(id, n)| {
            let (status, witness, certificate) = match &n.decision {
                Decision::Reachable(x) => (RegionStatus::Reachable, Some(x.clone()), None),
                Decision::Unreachable(c) => (RegionStatus::Unreachable, None, Some(c.clone())),
                Decision::Undecided => (RegionStatus::Undecided, None, None),
            };
            Region { id, k: n.k.clone(), status, witness, certificate }
        })
        .collect()
}

/// A graph edge: `(from, to, witnessed)`.
type Edge = (usize, usize, bool);

/// The transitions from the sequences of length `depth + 1`: `k -> k[1..]` when `k` is not
/// proved unreachable (and its suffix is a region not proved unreachable).
fn graph(regions: &[Region], longer: &[Node], undecided: &mut Vec<Undecided>) -> (Vec<Transition>, Vec<Edge>) {
    let id = |k: &[u64]| regions.iter().find(|r| r.k == k && r.status != RegionStatus::Unreachable).map(|r| r.id);
    let mut edges = Vec::new();
    for n in longer.iter().filter(|n| n.decision.possible()) {
        let (Some(from), Some(to)) = (id(&n.k[..n.k.len() - 1]), id(&n.k[1..])) else { continue };
        let seen = matches!(n.decision, Decision::Reachable(_));
        if !seen {
            undecided.push(Undecided::Transition { from, to, early: None });
        }
        edges.push((from, to, seen));
    }
    let mut transitions: Vec<Transition> = Vec::new();
    for &(from, to, _) in &edges {
        match transitions.iter_mut().find(|t| t.from == from) {
            Some(t) => t.to.push(to),
            None => transitions.push(Transition { from, to: vec![to], early: None }),
        }
    }
    (transitions, edges)
}

/// Karp's extreme cycle means over the edges (all, or the witnessed ones), in seconds.
fn averages(regions: &[Region], edges: &[Edge], h: f64, witnessed_only: bool) -> Average {
    let mut succ = vec![Vec::new(); regions.len()];
    for &(f, t, seen) in edges {
        if seen || !witnessed_only {
            succ[f].push(t);
        }
    }
    let w: Vec<i64> = regions.iter().map(|r| r.k[0] as i64).collect();
    let mean = |c: &karp::CycleMean| c.num as f64 / c.den as f64 * h;
    let lo = karp::min_cycle_mean(&succ, &w);
    let hi = karp::max_cycle_mean(&succ, &w);
    Average {
        min: lo.as_ref().map(mean),
        min_cycle: lo.map(|c| c.cycle).unwrap_or_default(),
        max: hi.as_ref().map(mean),
        max_cycle: hi.map(|c| c.cycle).unwrap_or_default(),
    }
}
