//! A traffic model as UPPAAL's XML (the flat system format, `flat-1_2.dtd`): one template
//! `Traffic` with one clock `c` counted in the model's time unit (`h` for `petc`, the
//! `time_unit` of a timing abstraction), instantiated once as `loop`.
//!
//! - A committed location `start` with an edge to every region (any `x_k` can be the first).
//! - One location per region not proved unreachable (`R<id>`) or per cell (`C<id>`), with the
//!   invariant `c <= hi`: the next sample is at the latest at `hi`.
//! - One edge per transition, guarded by when the sample happens and resetting `c`: `c == k`
//!   for a region of `k` checks, `c >= lo` for a cell of window `[lo, hi]` (in units: `lo`
//!   rounded down, `hi` up). A forced early update of a `petc` region at check `i` is an edge
//!   guarded by `c == i` that sets `forced = i` (0 on the rule's own edges), so that a query
//!   can tell them apart.
//!
//! A timing abstraction's location `unknown` holds what it does not decide: every cell listed
//! in `undecided` (no window, a next state that may leave the cells, an enclosure that fails)
//! has an edge to it (guarded by its window's start, if any), and it has an edge to every
//! cell, so that the automaton over-approximates every run (a cell without a window has no
//! invariant).

use std::fmt::Write;

use super::timing::TimingTraffic;
use super::{RegionStatus, Traffic, Undecided};

/// An edge: target, guard, forced check.
struct Edge {
    from: String,
    to: String,
    guard: String,
    forced: Option<u64>,
}

/// The automaton before it is written.
struct Automaton {
    comment: String,
    /// The largest value `forced` takes (0: no forced updates).
    forced_max: u64,
    /// `(name, invariant bound)`.
    locations: Vec<(String, Option<u64>)>,
    edges: Vec<Edge>,
}

/// The XML of a `petc` traffic model.
pub fn petc(t: &Traffic) -> String {
    let live: Vec<&super::Region> = t.regions.iter().filter(|r| r.status != RegionStatus::Unreachable).collect();
    let name = |id: usize| format!("R{id}");
    let k0 = |id: usize| t.regions[id].k[0];
    let mut edges = Vec::new();
    for tr in &t.transitions {
        for &to in &tr.to {
            let (guard, forced) = match tr.early {
                None => (format!("c == {}", k0(tr.from)), None),
                Some(i) => (format!("c == {i}"), Some(i)),
            };
            edges.push(Edge { from: name(tr.from), to: name(to), guard, forced });
        }
    }
    write(&Automaton {
        comment: format!(
            "selftrig traffic model of strategy `{}` (petc): the clock c counts checks of h = {} s; region R<id> samples after k[0] checks",
            t.strategy, t.period
        ),
        forced_max: t.heartbeat,
        locations: live.iter().map(|r| (name(r.id), Some(r.k[0]))).collect(),
        edges,
    })
}

/// The XML of a timing abstraction.
pub fn timing(t: &TimingTraffic) -> String {
    let name = |id: usize| format!("C{id}");
    let lo = |id: usize| t.regions[id].units.map_or(0, |u| u[0]);
    let mut edges = Vec::new();
    for tr in &t.transitions {
        for &to in &tr.to {
            edges.push(Edge { from: name(tr.from), to: name(to), guard: format!("c >= {}", lo(tr.from)), forced: None });
        }
    }
    // What the abstraction does not know goes through `unknown`, which may go anywhere.
    let mut unsure: Vec<usize> = t.undecided.iter().map(Undecided::id).collect();
    unsure.dedup();
    for id in unsure {
        edges.push(Edge { from: name(id), to: UNKNOWN.into(), guard: format!("c >= {}", lo(id)), forced: None });
    }
    for c in &t.regions {
        edges.push(Edge { from: UNKNOWN.into(), to: name(c.id), guard: String::new(), forced: None });
    }
    let mut locations: Vec<(String, Option<u64>)> = t.regions.iter().map(|c| (name(c.id), c.units.map(|u| u[1]))).collect();
    locations.push((UNKNOWN.into(), None));
    write(&Automaton {
        comment: format!(
            "selftrig timing abstraction of strategy `{}` (rule {}): the clock c counts units of {} s; cell C<id> samples in its window",
            t.strategy, t.rule, t.time_unit
        ),
        forced_max: 0,
        locations,
        edges,
    })
}

/// The location of a timing abstraction's undecided behaviour.
const UNKNOWN: &str = "unknown";

/// `<`, `>` and `&` escaped.
fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

fn write(a: &Automaton) -> String {
    let mut x = String::from("<?xml version=\"1.0\" encoding=\"utf-8\"?>\n");
    x += "<!DOCTYPE nta PUBLIC '-//Uppaal Team//DTD Flat System 1.1//EN' 'http://www.it.uu.se/research/group/darts/uppaal/flat-1_2.dtd'>\n<nta>\n";
    let _ = writeln!(x, "  <declaration>// {}</declaration>", escape(&a.comment.replace('\n', " ")));
    x += "  <template>\n    <name>Traffic</name>\n";
    let _ = writeln!(x, "    <declaration>clock c;\nint[0,{}] forced;</declaration>", a.forced_max);
    x += "    <location id=\"start\">\n      <name>start</name>\n      <committed/>\n    </location>\n";
    for (name, bound) in &a.locations {
        let _ = write!(x, "    <location id=\"{name}\">\n      <name>{name}</name>\n");
        if let Some(b) = bound {
            let _ = writeln!(x, "      <label kind=\"invariant\">{}</label>", escape(&format!("c <= {b}")));
        }
        x += "    </location>\n";
    }
    x += "    <init ref=\"start\"/>\n";
    for (name, _) in a.locations.iter().filter(|(n, _)| n != UNKNOWN) {
        x += &transition("start", name, None, "c = 0, forced = 0");
    }
    for e in &a.edges {
        let guard = (!e.guard.is_empty()).then_some(e.guard.as_str());
        x += &transition(&e.from, &e.to, guard, &format!("c = 0, forced = {}", e.forced.unwrap_or(0)));
    }
    x += "  </template>\n  <system>loop = Traffic();\nsystem loop;</system>\n</nta>\n";
    x
}

fn transition(from: &str, to: &str, guard: Option<&str>, assignment: &str) -> String {
    let mut x = format!("    <transition>\n      <source ref=\"{from}\"/>\n      <target ref=\"{to}\"/>\n");
    if let Some(g) = guard {
        let _ = writeln!(x, "      <label kind=\"guard\">{}</label>", escape(g));
    }
    let _ = writeln!(x, "      <label kind=\"assignment\">{}</label>", escape(assignment));
    x + "    </transition>\n"
}
