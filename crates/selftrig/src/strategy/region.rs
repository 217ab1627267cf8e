//! Region tables: certified hold intervals box by box, and the `region-table` sampler.
//!
//! A [`RegionTable`] is a list of closed boxes `[lower, upper]` of sampled states `x_k`, each
//! with `tau_lo`: a certified lower bound of the time the table's event `rule` takes to fire
//! after a sample anywhere in the box (for every parameter in its range and every admissible
//! disturbance), and optionally `tau_hi`, a time by which it has fired. It is the `"timing"`
//! object of `selftrig certify --timing --format json` and the whole content of the file
//! `certify --timing --out FILE` writes; [`RegionTable::from_json`] reads either. Beside
//! `rule` and `regions` that file may hold `left_out`: the boxes of the partition that are not
//! in the table, with why (read past: the fallback covers every point outside the boxes).
//!
//! A `region-table` strategy ([`RegionTrigger`]) holds, after a sample `x_k`, for the
//! `tau_lo` of the box that holds `x_k`, and outside every box for its `fallback` formula
//! `h(r)`, `r = |x_k|` (counted: [`RegionTrigger::interval`] says when it fell back).
//!
//! # Lookup
//!
//! [`RegionIndex`] is a bounding-volume hierarchy built once, in `O(n log n)`: the boxes are
//! split at the median of their centres along the axis on which the centres spread most (a
//! k-d tree over the centres), recursively, down to leaves of at most [`LEAF`] boxes; each
//! node keeps the bounding box of its boxes. A lookup descends into every node whose closed
//! bounding box holds the point, so it finds *every* box that holds it (the nodes' bounds
//! may overlap; that costs time, never a box). On a partition a point lies in one box or on
//! a few shared faces, and a lookup visits `O(log n)` nodes.
//!
//! # Boxes that share a face
//!
//! Boxes are closed and may share faces (a branch-and-bound partition does), so a point on a
//! face lies in several boxes. The lookup then takes the **largest** `tau_lo` of them. This is
//! sound: each box's certificate holds for every point of that closed box, so each of their
//! `tau_lo` is a valid guarantee for this very `x_k`; the largest of valid lower bounds of the
//! same event time is a valid lower bound. (Equal `tau_lo` go to the box listed first, so
//! that the choice is deterministic.)
//!
//! # Rules
//!
//! The `rule` string states the claim the table was built for; [`parse_rule`] reads exactly
//! two forms (spaces optional), which [`rule_text`] writes:
//! - `|x_k - x| <= D`: Lebesgue sampling, [`EventRule::Lebesgue`] with `delta = D`;
//! - `|x_k - x| <= C |x|`: the relative rule, [`EventRule::Relative`] with `c = C`;
//!
//! with `D`, `C` positive finite decimal numbers. An empty rule states no claim.

use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Serialize};
use std::fmt;

use super::EventRule;
use selftrig_expr::Program;

/// The most boxes of a table (checked as they are read, before more are allocated).
pub const MAX_REGIONS: usize = 1_000_000;

/// The largest table file a scenario may name, in bytes (1 GiB: a million boxes of 16
/// states at full precision).
pub const MAX_TABLE_BYTES: u64 = 1 << 30;

/// The most boxes of a leaf of [`RegionIndex`].
pub const LEAF: usize = 8;

/// A table of boxes with certified hold intervals (the `"timing"` object of
/// `certify --timing`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegionTable {
    /// The event rule the intervals are certified for ([`parse_rule`]); empty for none.
    pub rule: String,
    /// The boxes, at most [`MAX_REGIONS`].
    #[serde(deserialize_with = "bounded_regions")]
    pub regions: Vec<Region>,
}

/// One closed box `lower <= x_k <= upper` (componentwise, in state order) and its intervals.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Region {
    /// Lower corner.
    pub lower: Vec<f64>,
    /// Upper corner.
    pub upper: Vec<f64>,
    /// For every `x_k` in the box the rule does not fire before `tau_lo` \[s\].
    pub tau_lo: f64,
    /// For every `x_k` in the box the rule has fired by `tau_hi` \[s\] (`null`: not proved).
    #[serde(default)]
    pub tau_hi: Option<f64>,
}

/// What is wrong with a table.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TableError {
    /// Not JSON of the expected form (or more than [`MAX_REGIONS`] boxes).
    #[error("line {line} column {column}: {message}")]
    Json {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What the parser says.
        message: String,
    },
    /// No box at all.
    #[error("the table has no box")]
    Empty,
    /// More boxes than [`MAX_REGIONS`].
    #[error("{count} boxes, more than the limit of {MAX_REGIONS}")]
    TooMany {
        /// How many there are.
        count: usize,
    },
    /// A corner with another number of components than the model has states.
    #[error("regions[{index}].{field} has {len} components, the model has {states} states")]
    Dimension {
        /// The box.
        index: usize,
        /// `lower` or `upper`.
        field: &'static str,
        /// Its components.
        len: usize,
        /// The model's states.
        states: usize,
    },
    /// A bound that is NaN or infinite.
    #[error("regions[{index}].{field}[{coordinate}] is {value}, not a finite number")]
    NotFinite {
        /// The box.
        index: usize,
        /// `lower` or `upper`.
        field: &'static str,
        /// The component.
        coordinate: usize,
        /// The value.
        value: f64,
    },
    /// `lower > upper` in some component.
    #[error("regions[{index}]: lower[{coordinate}] = {lower} is above upper[{coordinate}] = {upper}")]
    Inverted {
        /// The box.
        index: usize,
        /// The component.
        coordinate: usize,
        /// Its lower bound.
        lower: f64,
        /// Its upper bound.
        upper: f64,
    },
    /// `tau_lo` not positive and finite.
    #[error("regions[{index}].tau_lo = {value}: it must be a positive finite interval")]
    TauLo {
        /// The box.
        index: usize,
        /// The value.
        value: f64,
    },
    /// `tau_hi` not finite, or below `tau_lo`.
    #[error("regions[{index}].tau_hi = {value}: it must be finite and at least tau_lo = {tau_lo}")]
    TauHi {
        /// The box.
        index: usize,
        /// The value.
        value: f64,
        /// The box's `tau_lo`.
        tau_lo: f64,
    },
    /// A rule that is neither of the two forms of [`parse_rule`].
    #[error("{0}")]
    Rule(#[from] RuleError),
}

impl TableError {
    /// The box and its field an error is about (`lower`, `upper`, `tau_lo`, `tau_hi`), when it
    /// is about one.
    pub fn location(&self) -> Option<(usize, &'static str)> {
        match self {
            TableError::Dimension { index, field, .. } | TableError::NotFinite { index, field, .. } => Some((*index, field)),
            TableError::Inverted { index, .. } => Some((*index, "lower")),
            TableError::TauLo { index, .. } => Some((*index, "tau_lo")),
            TableError::TauHi { index, .. } => Some((*index, "tau_hi")),
            _ => None,
        }
    }
}

/// A `rule` string that [`parse_rule`] does not read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("the rule `{rule}` is not `|x_k - x| <= D` or `|x_k - x| <= C |x|` (D, C positive numbers)")]
pub struct RuleError {
    /// The rule (at most [`selftrig_expr::excerpt`] of it).
    pub rule: String,
}

/// The event rule of a rule string (see the [module docs](self)): `|x_k - x| <= D` is
/// Lebesgue sampling with `delta = D`, `|x_k - x| <= C |x|` the relative rule with `c = C`.
pub fn parse_rule(rule: &str) -> Result<EventRule, RuleError> {
    let bad = || RuleError { rule: selftrig_expr::excerpt(rule) };
    let s: String = rule.chars().filter(|c| !c.is_whitespace()).collect();
    let rest = s.strip_prefix("|x_k-x|<=").ok_or_else(bad)?;
    let (number, relative) = match rest.strip_suffix("|x|") {
        Some(n) => (n, true),
        None => (rest, false),
    };
    // Only a decimal number: `f64::from_str` also reads `inf` and `NaN`, refused below.
    let ok_chars = !number.is_empty() && number.chars().all(|c| c.is_ascii_digit() || matches!(c, '.' | 'e' | 'E' | '+' | '-'));
    let v: f64 = if ok_chars { number.parse().map_err(|_| bad())? } else { return Err(bad()) };
    if !(v.is_finite() && v > 0.0) {
        return Err(bad());
    }
    Ok(if relative { EventRule::Relative { c: v } } else { EventRule::Lebesgue { delta: v } })
}

/// The rule string of a relative or Lebesgue rule, which [`parse_rule`] reads back to the
/// same rule (`None` for a custom rule).
pub fn rule_text(rule: &EventRule) -> Option<String> {
    match rule {
        EventRule::Lebesgue { delta } => Some(format!("|x_k - x| <= {delta}")),
        EventRule::Relative { c } => Some(format!("|x_k - x| <= {c} |x|")),
        EventRule::Custom { .. } | EventRule::Quadratic(_) => None,
    }
}

impl RegionTable {
    /// Reads a table from JSON text: the bare object `{"rule", "regions"}` (with, optionally,
    /// `"left_out"`, not read: see the [module docs](self)), or a document
    /// with the object under a top-level key `"timing"` (its other keys ignored). Checks
    /// the form and the count of boxes, not their values ([`RegionTable::check`]).
    pub fn from_json(text: &str) -> Result<RegionTable, TableError> {
        let mut de = serde_json::Deserializer::from_str(text);
        let doc = TimingDocument::deserialize(&mut de).and_then(|d| de.end().map(|()| d));
        doc.map(|d| d.0).map_err(|e| TableError::Json { line: e.line(), column: e.column(), message: json_message(&e) })
    }

    /// Checks that the table has from 1 to [`MAX_REGIONS`] boxes, each of `states`
    /// components with finite bounds, `lower <= upper`, a positive finite `tau_lo` and, when
    /// given, a finite `tau_hi >= tau_lo`; the first error in box order.
    pub fn check(&self, states: usize) -> Result<(), TableError> {
        if self.regions.is_empty() {
            return Err(TableError::Empty);
        }
        if self.regions.len() > MAX_REGIONS {
            return Err(TableError::TooMany { count: self.regions.len() });
        }
        self.regions.iter().enumerate().try_for_each(|(i, r)| r.check(i, states))
    }

    /// The event rule of [`RegionTable::rule`] (`None` when it is empty).
    pub fn claim(&self) -> Result<Option<EventRule>, RuleError> {
        if self.rule.trim().is_empty() {
            Ok(None)
        } else {
            parse_rule(&self.rule).map(Some)
        }
    }
}

impl Region {
    /// The checks of [`RegionTable::check`] on box `index`.
    fn check(&self, index: usize, states: usize) -> Result<(), TableError> {
        for (field, v) in [("lower", &self.lower), ("upper", &self.upper)] {
            if v.len() != states {
                return Err(TableError::Dimension { index, field, len: v.len(), states });
            }
            if let Some((coordinate, &value)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                return Err(TableError::NotFinite { index, field, coordinate, value });
            }
        }
        if let Some(coordinate) = (0..states).find(|&j| self.lower[j] > self.upper[j]) {
            return Err(TableError::Inverted { index, coordinate, lower: self.lower[coordinate], upper: self.upper[coordinate] });
        }
        if !(self.tau_lo.is_finite() && self.tau_lo > 0.0) {
            return Err(TableError::TauLo { index, value: self.tau_lo });
        }
        match self.tau_hi {
            Some(value) if !(value.is_finite() && value >= self.tau_lo) => Err(TableError::TauHi { index, value, tau_lo: self.tau_lo }),
            _ => Ok(()),
        }
    }
}

/// The parser's message without its ` at line L column C` (the error gives them apart).
fn json_message(e: &serde_json::Error) -> String {
    let m = e.to_string();
    let tail = format!(" at line {} column {}", e.line(), e.column());
    m.strip_suffix(&tail).map_or(m.clone(), str::to_string)
}

/// `regions`, read one box at a time and refused past [`MAX_REGIONS`] (before more memory
/// is taken than that many boxes need).
fn bounded_regions<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Region>, D::Error> {
    struct Bounded;
    impl<'de> Visitor<'de> for Bounded {
        type Value = Vec<Region>;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            write!(f, "a list of at most {MAX_REGIONS} boxes")
        }
        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<Region>, A::Error> {
            let mut out = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(4096));
            while let Some(r) = seq.next_element::<Region>()? {
                if out.len() == MAX_REGIONS {
                    return Err(de::Error::custom(format_args!("more than {MAX_REGIONS} boxes (the limit)")));
                }
                out.push(r);
            }
            Ok(out)
        }
    }
    d.deserialize_seq(Bounded)
}

/// A table as [`RegionTable::from_json`] reads it: bare, or under `"timing"`. One pass over
/// the text (nothing buffered): the keys of the document are only known at its end.
struct TimingDocument(RegionTable);

impl<'de> Deserialize<'de> for TimingDocument {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_map(DocumentVisitor)
    }
}

struct DocumentVisitor;

/// `regions` through [`bounded_regions`].
struct Regions(Vec<Region>);

impl<'de> Deserialize<'de> for Regions {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        bounded_regions(d).map(Regions)
    }
}

impl<'de> Visitor<'de> for DocumentVisitor {
    type Value = TimingDocument;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("an object {\"rule\", \"regions\"} or a document with such an object under \"timing\"")
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<TimingDocument, A::Error> {
        let (mut timing, mut rule, mut regions, mut other) = (None::<RegionTable>, None::<String>, None::<Regions>, None::<String>);
        let mut left_out = false;
        while let Some(key) = map.next_key::<String>()? {
            match key.as_str() {
                "timing" if timing.is_some() => return Err(de::Error::duplicate_field("timing")),
                "timing" => timing = Some(map.next_value()?),
                "rule" if rule.is_some() => return Err(de::Error::duplicate_field("rule")),
                "rule" => rule = Some(map.next_value()?),
                "regions" if regions.is_some() => return Err(de::Error::duplicate_field("regions")),
                "regions" => regions = Some(map.next_value()?),
                // The boxes `certify --timing` left out, with why: for the reader; the
                // fallback covers every point outside the boxes anyway.
                "left_out" if left_out => return Err(de::Error::duplicate_field("left_out")),
                "left_out" => {
                    left_out = true;
                    map.next_value::<de::IgnoredAny>()?;
                }
                _ => {
                    other.get_or_insert(selftrig_expr::excerpt(&key));
                    map.next_value::<de::IgnoredAny>()?;
                }
            }
        }
        match (timing, rule, regions) {
            (Some(t), None, None) => Ok(TimingDocument(t)),
            (Some(_), _, _) => Err(de::Error::custom("both a `timing` object and a top-level `rule` or `regions`")),
            (None, Some(rule), Some(Regions(regions))) => match other {
                Some(k) => Err(de::Error::custom(format_args!("unknown key `{k}` of a table (it has `rule` and `regions`)"))),
                None => Ok(TimingDocument(RegionTable { rule, regions })),
            },
            (None, None, _) => Err(de::Error::missing_field("rule")),
            (None, Some(_), None) => Err(de::Error::missing_field("regions")),
        }
    }
}

/// The node of a [`RegionIndex`]: boxes `start..end` of the index's order, and its children
/// (`None` for a leaf).
#[derive(Debug, Clone, Copy)]
struct Node {
    start: u32,
    end: u32,
    children: Option<(u32, u32)>,
}

/// The lookup structure of a table (see the [module docs](self)): box bounds stored flat, in
/// the tree's order.
#[derive(Debug, Clone)]
pub struct RegionIndex {
    dim: usize,
    lower: Vec<f64>,
    upper: Vec<f64>,
    tau: Vec<f64>,
    /// The box's index in the table.
    id: Vec<u32>,
    nodes: Vec<Node>,
    node_lower: Vec<f64>,
    node_upper: Vec<f64>,
}

/// The deepest stack a lookup needs: each child holds at most half (rounded up) of its
/// parent's boxes, so with at most `2^32` boxes the tree is at most 33 levels deep and a
/// depth-first walk keeps at most one pending sibling per level.
const STACK: usize = 64;

impl RegionIndex {
    /// The index of a table, whose boxes are checked first ([`RegionTable::check`] with
    /// `states` components).
    pub fn new(table: &RegionTable, states: usize) -> Result<RegionIndex, TableError> {
        table.check(states)?;
        let n = table.regions.len();
        let dim = states;
        let centre = |i: u32, a: usize| {
            let r = &table.regions[i as usize];
            0.5 * r.lower[a] + 0.5 * r.upper[a]
        };
        let mut order: Vec<u32> = (0..n as u32).collect();
        let mut nodes = vec![Node { start: 0, end: n as u32, children: None }];
        let mut todo = vec![0usize];
        while let Some(k) = todo.pop() {
            let (s, e) = (nodes[k].start as usize, nodes[k].end as usize);
            // (Without components, every box holds every point: one leaf.)
            if e - s <= LEAF || dim == 0 {
                continue;
            }
            let axis = widest_axis(&order[s..e], dim, centre);
            let mid = (e - s) / 2;
            order[s..e].select_nth_unstable_by(mid, |&a, &b| centre(a, axis).total_cmp(&centre(b, axis)));
            let m = (s + mid) as u32;
            let (l, r) = (nodes.len(), nodes.len() + 1);
            nodes.push(Node { start: s as u32, end: m, children: None });
            nodes.push(Node { start: m, end: e as u32, children: None });
            nodes[k].children = Some((l as u32, r as u32));
            todo.extend([l, r]);
        }
        let mut ix = RegionIndex {
            dim,
            lower: Vec::with_capacity(n * dim),
            upper: Vec::with_capacity(n * dim),
            tau: Vec::with_capacity(n),
            id: order,
            nodes,
            node_lower: Vec::new(),
            node_upper: Vec::new(),
        };
        for &i in &ix.id {
            let r = &table.regions[i as usize];
            ix.lower.extend_from_slice(&r.lower);
            ix.upper.extend_from_slice(&r.upper);
            ix.tau.push(r.tau_lo);
        }
        ix.bound_nodes();
        Ok(ix)
    }

    /// Every node's bounding box, from its boxes (children are built after their parents, so
    /// in reverse order each node's children are done first).
    fn bound_nodes(&mut self) {
        let d = self.dim;
        let mut lo = vec![f64::INFINITY; self.nodes.len() * d];
        let mut hi = vec![f64::NEG_INFINITY; self.nodes.len() * d];
        for k in (0..self.nodes.len()).rev() {
            let node = self.nodes[k];
            for a in 0..d {
                let (l, h) = match node.children {
                    None => (node.start as usize..node.end as usize)
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), j| (l.min(self.lower[j * d + a]), h.max(self.upper[j * d + a]))),
                    Some((b, c)) => {
                        let (b, c) = (b as usize * d + a, c as usize * d + a);
                        (lo[b].min(lo[c]), hi[b].max(hi[c]))
                    }
                };
                lo[k * d + a] = l;
                hi[k * d + a] = h;
            }
        }
        self.node_lower = lo;
        self.node_upper = hi;
    }

    /// The box of the table that holds `x` with the largest `tau_lo` (the first listed among
    /// equal ones), as its index in the table and its `tau_lo`; `None` when no box holds `x`
    /// (a NaN component is in no box). Boxes are closed.
    pub fn lookup(&self, x: &[f64]) -> Option<(usize, f64)> {
        let d = self.dim;
        if x.len() != d {
            return None;
        }
        let inside = |lo: &[f64], hi: &[f64]| (0..d).all(|a| lo[a] <= x[a] && x[a] <= hi[a]);
        let mut best: Option<(u32, f64)> = None;
        let mut stack = [0u32; STACK];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let k = stack[top] as usize;
            if !inside(&self.node_lower[k * d..(k + 1) * d], &self.node_upper[k * d..(k + 1) * d]) {
                continue;
            }
            let node = self.nodes[k];
            let Some((b, c)) = node.children else {
                for j in node.start as usize..node.end as usize {
                    if inside(&self.lower[j * d..(j + 1) * d], &self.upper[j * d..(j + 1) * d]) {
                        let (id, tau) = (self.id[j], self.tau[j]);
                        let better = match best {
                            None => true,
                            Some((bi, bt)) => tau > bt || (tau == bt && id < bi),
                        };
                        if better {
                            best = Some((id, tau));
                        }
                    }
                }
                continue;
            };
            stack[top] = c;
            stack[top + 1] = b;
            top += 2;
        }
        best.map(|(i, t)| (i as usize, t))
    }

    /// The bounding box of all boxes: `(lower, upper)`.
    pub fn bounds(&self) -> (&[f64], &[f64]) {
        (&self.node_lower[..self.dim], &self.node_upper[..self.dim])
    }

    /// The number of boxes.
    pub fn len(&self) -> usize {
        self.tau.len()
    }

    /// Whether there is no box (never, for an index [`RegionIndex::new`] built).
    pub fn is_empty(&self) -> bool {
        self.tau.is_empty()
    }
}

/// The axis along which the centres of `boxes` spread most.
fn widest_axis(boxes: &[u32], dim: usize, centre: impl Fn(u32, usize) -> f64) -> usize {
    let mut best = (0, f64::NEG_INFINITY);
    for a in 0..dim {
        let (lo, hi) = boxes.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &i| {
            let c = centre(i, a);
            (lo.min(c), hi.max(c))
        });
        if hi - lo > best.1 {
            best = (a, hi - lo);
        }
    }
    best.0
}

/// The `region-table` sampler: the certified `tau_lo` of the box that holds `x_k`, else the
/// fallback `h(r)`, `r = |x_k|`.
#[derive(Debug, Clone)]
pub struct RegionTrigger {
    /// The table.
    pub table: RegionTable,
    /// Where it came from: the file as the scenario names it, or `inline`.
    pub origin: String,
    index: RegionIndex,
    claim: Option<EventRule>,
    fallback: Program,
    fallback_source: String,
}

impl RegionTrigger {
    /// The sampler of `table` (checked with `states` components, its rule parsed), with the
    /// fallback `fallback` over `[r | nominal parameters]` (its text `fallback_source`).
    pub fn new(table: RegionTable, states: usize, fallback: Program, fallback_source: String, origin: String) -> Result<RegionTrigger, TableError> {
        let index = RegionIndex::new(&table, states)?;
        let claim = table.claim()?;
        Ok(RegionTrigger { table, origin, index, claim, fallback, fallback_source })
    }

    /// The interval after the sample `x_k`, and whether it is the fallback's (no box holds
    /// `x_k`). `scratch` holds `[r | nominal parameters]` (its first entry is overwritten).
    pub fn interval(&self, xk: &[f64], scratch: &mut [f64]) -> (f64, bool) {
        match self.index.lookup(xk) {
            Some((_, tau)) => (tau, false),
            None => {
                scratch[0] = xk.iter().map(|v| v * v).sum::<f64>().sqrt();
                (self.fallback.eval(scratch), true)
            }
        }
    }

    /// The lookup structure.
    pub fn index(&self) -> &RegionIndex {
        &self.index
    }

    /// The event rule the table was certified for (its `rule`), `None` when it states none.
    pub fn claim(&self) -> Option<&EventRule> {
        self.claim.as_ref()
    }

    /// The fallback formula, over `[r | nominal parameters]`.
    pub fn fallback(&self) -> &Program {
        &self.fallback
    }

    /// The fallback's text.
    pub fn fallback_source(&self) -> &str {
        &self.fallback_source
    }

    /// A one-line description: origin, box count, covered bounding box, rule, fallback.
    pub fn describe(&self) -> String {
        let (lo, hi) = self.index.bounds();
        let hull: Vec<String> = lo.iter().zip(hi).map(|(l, h)| format!("[{l}, {h}]")).collect();
        let rule = if self.table.rule.trim().is_empty() { "no rule".to_string() } else { format!("rule `{}`", selftrig_expr::excerpt(&self.table.rule)) };
        format!(
            "region table ({}): {} boxes covering {}, {rule}; outside, fallback h = `{}`",
            self.origin,
            self.index.len(),
            hull.join(" x "),
            self.fallback_source
        )
    }
}
