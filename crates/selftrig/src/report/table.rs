//! The comparison table of `selftrig run` as aligned text.

use super::Summary;

fn fmt_opt_ms(v: Option<f64>) -> String {
    v.map_or_else(|| "-".to_string(), |x| format!("{:.4}", x * 1e3))
}

/// A mean, or `-` when no run ended `ok`.
fn fmt_mean(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "-".to_string(), |x| format!("{x:.digits$}"))
}

/// The line under the table when some run did not end `ok`: what the means are over.
pub const MEANS_NOTE: &str = "J mean, mean h, updates: means over the runs that ended ok (column ok; - if none); min h, max h, max |x_k-x|: over all runs";

/// The cells of one strategy's row (with the column `fallback` when `with_fallback`, the
/// packet columns when `with_packets`).
fn row(s: &Summary, with_fallback: bool, with_packets: bool) -> Vec<String> {
    let sampled = s.sampled;
    let mut cells = vec![s.name.clone(), s.kind.clone()];
    cells.extend(s.parameters.iter().map(|(_, v)| v.to_string()));
    cells.extend([
        fmt_mean(s.cost_mean, 6),
        fmt_opt_ms(s.mean_interval),
        fmt_opt_ms(s.min_interval),
        fmt_opt_ms(s.max_interval),
        if sampled { fmt_mean(s.updates_mean, 1) } else { "-".into() },
        if sampled { format!("{:.3e}", s.max_deviation) } else { "-".into() },
        format!("{}/{}", s.ok, s.runs),
    ]);
    if with_fallback {
        cells.push(s.fallback_updates.map_or_else(|| "-".to_string(), |f| f.to_string()));
    }
    if with_packets {
        match s.packets.filter(|_| s.sampled) {
            Some(p) => cells.extend([p.sent.to_string(), p.lost.to_string(), p.stale.to_string(), format!("{:.4}", p.max_delay * 1e3)]),
            None => cells.extend(["-", "-", "-", "-"].map(String::from)),
        }
    }
    cells
}

/// The comparison table as aligned text: name and kind left-aligned, numbers right-aligned,
/// columns two spaces apart, the swept parameters' values after the kind (one row per
/// strategy and case); [`MEANS_NOTE`] under it when some run did not end `ok`. With a
/// `region-table` strategy, a last column `fallback`: its updates, over all runs, whose
/// interval came from the fallback formula (`-` for the other strategies). On a network,
/// last columns `sent`, `lost`, `stale` (packets over all runs) and `max delay [ms]` (`-`
/// for `continuous`, which has no packets).
pub fn table(scenario: &str, summaries: &[Summary]) -> String {
    let with_fallback = summaries.iter().any(|s| s.fallback_updates.is_some());
    let with_packets = summaries.iter().any(|s| s.packets.is_some());
    let mut header = vec!["strategy", "kind"];
    header.extend(summaries.first().map_or(&[][..], |s| &s.parameters[..]).iter().map(|(n, _)| n.as_str()));
    header.extend(["J mean", "mean h [ms]", "min h [ms]", "max h [ms]", "updates", "max |x_k-x|", "ok"]);
    if with_fallback {
        header.push("fallback");
    }
    if with_packets {
        header.extend(["sent", "lost", "stale", "max delay [ms]"]);
    }
    let rows: Vec<Vec<String>> = summaries.iter().map(|s| row(s, with_fallback, with_packets)).collect();
    let mut w: Vec<usize> = header.iter().map(|h| h.chars().count()).collect();
    for r in &rows {
        for (i, c) in r.iter().enumerate() {
            w[i] = w[i].max(c.chars().count());
        }
    }
    let line = |cells: Vec<String>| -> String {
        cells
            .iter()
            .enumerate()
            .map(|(i, c)| if i < 2 { format!("{c:<w$}", w = w[i]) } else { format!("{c:>w$}", w = w[i]) })
            .collect::<Vec<_>>()
            .join("  ")
            .trim_end()
            .to_string()
    };
    let mut out = format!("scenario: {scenario}\n");
    out += &line(header.iter().map(|s| s.to_string()).collect());
    out.push('\n');
    out += &"-".repeat(w.iter().sum::<usize>() + 2 * (w.len() - 1));
    out.push('\n');
    for r in rows {
        out += &line(r);
        out.push('\n');
    }
    if !summaries.iter().all(Summary::all_ok) {
        out += MEANS_NOTE;
        out.push('\n');
    }
    out
}
