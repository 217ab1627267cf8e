//! The figures of a user's own run (`selftrig run FILE --out DIR --figures` and
//! `selftrig plot DIR`), in the style of `selftrig reproduce`'s: for each recorded initial
//! condition, the state response of every strategy on the grid of the dense output and the
//! inter-sampling times on a log axis; and one summary figure of every strategy's mean cost
//! (relative to continuous control's) against its mean inter-sampling time.
//!
//! Both commands build the figures from a [`RunData`] (the run's summary, samples and grids),
//! so that they draw the same figures from the same run.

use super::interval_series;
use crate::{Axis, Chart, Figure, Series};
use selftrig::report::read::{RunData, SummaryRow};

/// The `kind` of continuous control in `summary.csv`: the reference of the cost ratio.
pub const CONTINUOUS: &str = "continuous";

/// `(file stem, figure)` of a run: for each run `i` recorded in `d` (`III` its three-digit
/// index, as in the trajectory files' names), `figure-response-III` and, when some strategy
/// samples, `figure-intervals-III`; then `figure-summary`.
pub fn run_figures(d: &RunData) -> Vec<(String, Figure)> {
    let runs = d.traces.iter().map(Vec::len).min().unwrap_or(0);
    let mut out = Vec::new();
    for i in 0..runs {
        out.push((format!("figure-response-{i:03}"), response(d, i)));
        if d.summary.iter().any(|r| r.kind != CONTINUOUS) {
            out.push((format!("figure-intervals-{i:03}"), intervals(d, i)));
        }
    }
    out.push(("figure-summary".into(), summary(d)));
    out
}

/// The most state panels of a response figure (the first states; the title says so), so that
/// its PNG stays within the rasteriser's limits whatever the number of states.
pub const MAX_STATE_PANELS: usize = 24;

/// The most components of `x0` written in a title.
const X0_SHOWN: usize = 6;

/// The initial condition of run `i`: the first sample of its first strategy that has one
/// (its first [`X0_SHOWN`] components).
fn x0_text(d: &RunData, i: usize) -> String {
    let x0 = d.traces.iter().find_map(|t| t.get(i).and_then(|t| t.samples.first()));
    match x0 {
        Some((_, x)) => {
            let mut parts: Vec<String> = x.iter().take(X0_SHOWN).map(|v| format!("{v:.3}")).collect();
            if x.len() > X0_SHOWN {
                parts.push("...".into());
            }
            parts.join(", ")
        }
        None => "?".into(),
    }
}

/// `x_j(t)` on the grid of every strategy's run `i`, one panel per state (at most
/// [`MAX_STATE_PANELS`], in two columns above eight).
fn response(d: &RunData, i: usize) -> Figure {
    let n = d.states.len().max(1);
    let shown = d.states.len().min(MAX_STATE_PANELS);
    let (columns, height) = match shown {
        0..=4 => (1, 300),
        5..=8 => (1, 220),
        _ => (2, 220),
    };
    let panels = d
        .states
        .iter()
        .take(shown)
        .enumerate()
        .map(|(j, s)| Chart {
            title: format!("{s}(t)"),
            x: Axis::linear("time [s]"),
            y: Axis::linear(s.clone()),
            series: d
                .summary
                .iter()
                .zip(&d.traces)
                .map(|(row, t)| {
                    let g = &t[i].grid;
                    Series::line(row.name.clone(), g.t.clone(), g.x.chunks_exact(n).map(|x| x[j]).collect())
                })
                .collect(),
            width: 900,
            height,
        })
        .collect();
    let part = match shown < d.states.len() {
        true => format!(" (the first {shown} of {} states)", d.states.len()),
        false => String::new(),
    };
    Figure { panels, columns, title: Some(format!("Run {i:03}: response from x0 = ({}){part}", x0_text(d, i))) }
}

/// The inter-sampling times of every sampled strategy's run `i` ([`interval_series`]).
fn intervals(d: &RunData, i: usize) -> Figure {
    let series = d
        .summary
        .iter()
        .zip(&d.traces)
        .filter(|(row, _)| row.kind != CONTINUOUS)
        .map(|(row, t)| {
            let (x, y) = interval_series(&t[i].samples);
            Series::steps(row.name.clone(), x, y)
        })
        .collect();
    let chart = Chart {
        title: "inter-sampling times t_{k+1} - t_k".into(),
        x: Axis::linear("time [s]"),
        y: Axis::log10("inter-sampling time [ms]"),
        series,
        width: 900,
        height: 480,
    };
    Figure { panels: vec![chart], columns: 1, title: Some(format!("Run {i:03}: inter-sampling times from x0 = ({})", x0_text(d, i))) }
}

/// The reference of the cost ratio: the first continuous strategy with a positive finite mean
/// cost, as `(index, name, cost)`.
pub fn reference(summary: &[SummaryRow]) -> Option<(usize, &str, f64)> {
    let (i, r) = summary.iter().enumerate().find(|(_, r)| r.kind == CONTINUOUS)?;
    r.cost_mean.filter(|c| c.is_finite() && *c > 0.0).map(|c| (i, r.name.as_str(), c))
}

/// The summary's points, `(name, mean interval [ms], J / J_reference or J)`, and the names of
/// the strategies that have no point (no mean interval or no mean cost).
pub fn summary_points(summary: &[SummaryRow]) -> (Vec<(String, f64, f64)>, Vec<String>) {
    let reference = reference(summary);
    let (mut points, mut left_out) = (Vec::new(), Vec::new());
    for (_, r) in summary.iter().enumerate().filter(|(i, _)| reference.map(|r| r.0) != Some(*i)) {
        let y = r.cost_mean.map(|c| reference.map_or(c, |(_, _, j)| c / j));
        match (r.mean_interval, y) {
            (Some(h), Some(y)) if h.is_finite() && h > 0.0 && y.is_finite() => points.push((r.name.clone(), h * 1e3, y)),
            _ => left_out.push(r.name.clone()),
        }
    }
    (points, left_out)
}

/// Mean cost (relative to continuous control's, where there is one) against mean interval,
/// one marker per strategy; continuous control as the line `J / J_c = 1`.
fn summary(d: &RunData) -> Figure {
    let reference = reference(&d.summary);
    let (points, left_out) = summary_points(&d.summary);
    let lo = points.iter().map(|p| p.1).fold(f64::INFINITY, f64::min) / 2.0;
    let hi = points.iter().map(|p| p.1).fold(0.0, f64::max) * 2.0;
    let mut x = Axis::log10("mean inter-sampling time [ms]");
    let mut series = Vec::new();
    if !points.is_empty() {
        x = x.with_range(lo, hi);
        if let Some((_, name, _)) = reference {
            series.push(Series::line(format!("{name} (reference)"), vec![lo, hi], vec![1.0, 1.0]));
        }
    }
    series.extend(points.into_iter().map(|(name, h, y)| Series::points(name, vec![h], vec![y])));
    let (y, what) = match reference {
        Some((_, name, _)) => (format!("J / J({name}) [-]"), "mean cost relative to continuous control".to_string()),
        None => ("J [-]".to_string(), "mean cost J (no continuous strategy: raw cost)".to_string()),
    };
    let title = match left_out.is_empty() {
        true => format!("{what}, per strategy"),
        false => format!("{what}; not shown (no mean): {}", left_out.join(", ")),
    };
    let runs = d.summary.iter().map(|r| r.runs).max().unwrap_or(0);
    let chart = Chart { title, x, y: Axis::linear(y), series, width: 900, height: 480 };
    Figure { panels: vec![chart], columns: 1, title: Some(format!("Summary over {runs} initial conditions: cost against mean inter-sampling time")) }
}
