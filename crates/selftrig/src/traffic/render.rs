//! The report of a traffic model as text and as a Graphviz digraph.

use super::{Average, RegionStatus, Traffic};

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
    if t.undecided.is_empty() {
        out += "undecided: none\n";
    } else {
        out += &format!("undecided: {} (kept in the graph)\n", t.undecided.len());
        for u in &t.undecided {
            out += &format!("  {}\n", serde_json::to_string(u).unwrap_or_default());
        }
    }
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
