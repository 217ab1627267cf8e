//! The report of a traffic model as text and as a Graphviz digraph.

use super::timing::TimingTraffic;
use super::{Average, RegionStatus, Traffic, Undecided};

fn status(s: RegionStatus) -> &'static str {
    match s {
        RegionStatus::Reachable => "reachable",
        RegionStatus::Unreachable => "unreachable",
        RegionStatus::Undecided => "undecided",
    }
}

fn cycle(c: &[usize]) -> String {
    let mut v: Vec<String> = c.iter().map(|i| i.to_string()).collect();
    if let Some(f) = c.first() {
        v.push(f.to_string());
    }
    v.join(" -> ")
}

fn average(a: &Average) -> String {
    match (a.min, a.max) {
        (Some(lo), Some(hi)) => format!("min {lo:.6} s (cycle {}), max {hi:.6} s (cycle {})", cycle(&a.min_cycle), cycle(&a.max_cycle)),
        _ => "no cycle".to_string(),
    }
}

/// The text report.
pub fn text(t: &Traffic) -> String {
    let mut out = format!("traffic `{}` [petc]: period h = {} s, heartbeat {}, depth {}\n", t.strategy, t.period, t.heartbeat, t.depth);
    out += &format!("model: {}\n", t.model);
    out += &format!("A = {:?}, B = {:?}, K = {:?}\n", t.matrices.a, t.matrices.b, t.matrices.k);
    out += "regions (k: inter-sample times in checks of h):\n";
    for r in &t.regions {
        let why = match (&r.witness, &r.certificate) {
            (Some(w), _) => format!(", witness x_k = {w:?} (simulated)"),
            (_, Some(c)) => format!(", S-procedure certificate: {} multipliers, lambda_min >= {:.3e}", c.multipliers.len(), c.margin),
            _ => String::new(),
        };
        let prefix = if r.k.len() < t.depth { " (every sequence starting so)" } else { "" };
        out += &format!("  {:>3}  k = {:?}{prefix}: {}{why}\n", r.id, r.k, status(r.status));
    }
    out += "transitions:\n";
    for tr in &t.transitions {
        let to: Vec<String> = tr.to.iter().map(|i| i.to_string()).collect();
        match tr.early {
            None => out += &format!("  {} -> {}\n", tr.from, to.join(", ")),
            Some(i) => out += &format!("  {} -> {} (update forced at check {i})\n", tr.from, to.join(", ")),
        }
    }
    out += &undecided(&t.undecided);
    out += &format!("average inter-sample time (sound: every edge not proved unreachable): {}\n", average(&t.average));
    out += &format!("average inter-sample time over witnessed edges only: {}\n", average(&t.average_reachable));
    out
}

/// The Graphviz digraph: regions (unreachable ones grey, undecided dashed), transitions
/// (early ones dashed, labelled with the forced check).
pub fn dot(t: &Traffic) -> String {
    let mut out = format!("digraph traffic {{\n  label=\"{} (petc, h = {} s, depth {})\";\n", t.strategy.replace('"', "\\\""), t.period, t.depth);
    for r in &t.regions {
        let style = match r.status {
            RegionStatus::Reachable => "",
            RegionStatus::Unreachable => ", color=gray, fontcolor=gray",
            RegionStatus::Undecided => ", style=dashed",
        };
        let k: Vec<String> = r.k.iter().map(|v| v.to_string()).collect();
        out += &format!("  r{} [label=\"{}: k = ({})\\n{}\"{style}];\n", r.id, r.id, k.join(","), status(r.status));
    }
    for tr in &t.transitions {
        for to in &tr.to {
            match tr.early {
                None => out += &format!("  r{} -> r{};\n", tr.from, to),
                Some(i) => out += &format!("  r{} -> r{} [style=dashed, label=\"early {i}\"];\n", tr.from, to),
            }
        }
    }
    out += "}\n";
    out
}

/// The list of what is undecided.
fn undecided(u: &[Undecided]) -> String {
    if u.is_empty() {
        return "undecided: none\n".into();
    }
    let mut out = format!("undecided: {} (kept in the graph)\n", u.len());
    for x in u {
        out += &format!("  {}\n", serde_json::to_string(x).unwrap_or_default());
    }
    out
}

fn interval(lower: &[f64], upper: &[f64]) -> String {
    let v: Vec<String> = lower.iter().zip(upper).map(|(a, b)| format!("[{a}, {b}]")).collect();
    v.join(" x ")
}

fn opt(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v:.6}"))
}

/// The text report of a timing abstraction.
pub fn timing_text(t: &TimingTraffic) -> String {
    let checked = match (t.period, t.heartbeat) {
        (Some(h), Some(k)) => format!("petc, h = {h} s, heartbeat {k}"),
        _ => "event".to_string(),
    };
    let mut out = format!(
        "traffic `{}` [timing]: rule {} ({checked}), {} cells of |x_k| <= {}, time unit {} s\n",
        t.strategy,
        t.rule,
        t.regions.len(),
        t.radius,
        t.time_unit
    );
    out += &format!("model: {}\n", t.model);
    out += "cells (tau_lo, tau_hi: certified; window: when the next sample can be; witness: the centre simulated):\n";
    for c in &t.regions {
        let w = c.window.map_or("no window".to_string(), |[a, b]| format!("window [{a:.6}, {b:.6}]"));
        let wit = c.witness.as_ref().map_or(String::new(), |w| format!(", witness tau {:.6}", w.tau));
        let why = c.left_out.map_or(String::new(), |w| format!(", left out: {w}"));
        out += &format!("  {:>4}  {}: tau_lo {}, tau_hi {}, {w}{wit}{why}\n", c.id, interval(&c.cell.lower, &c.cell.upper), opt(c.tau_lo), opt(c.tau_hi));
    }
    out += "transitions (the cells the next sample can fall in):\n";
    for tr in &t.transitions {
        let to: Vec<String> = tr.to.iter().map(|i| i.to_string()).collect();
        out += &format!("  {} -> {}\n", tr.from, to.join(", "));
    }
    out += &undecided(&t.undecided);
    out += &format!("average inter-sample time (runs that stay among the cells with a window): {}\n", average(&t.average));
    out
}

/// The Graphviz digraph of a timing abstraction: cells labelled with their windows (cells
/// without one dashed).
pub fn timing_dot(t: &TimingTraffic) -> String {
    let mut out = format!("digraph traffic {{\n  label=\"{} (timing, rule {})\";\n", t.strategy.replace('"', "\\\""), t.rule);
    for c in &t.regions {
        let (label, style) = match c.window {
            Some([a, b]) => (format!("[{a:.4}, {b:.4}]"), ""),
            None => ("no window".to_string(), ", style=dashed"),
        };
        out += &format!("  c{} [label=\"{}: {}\"{style}];\n", c.id, c.id, label);
    }
    for tr in &t.transitions {
        for to in &tr.to {
            out += &format!("  c{} -> c{};\n", tr.from, to);
        }
    }
    out += "}\n";
    out
}
