//! The figures of a user's own run (`figures::runs`) on hand-made data: each series is the
//! data it claims to be, exactly.

use selftrig::report::read::{RunData, SummaryRow, Trace};
use selftrig::sim::Grid;
use selftrig_plot::figures::runs::{run_figures, summary_points, MAX_STATE_PANELS};
use selftrig_plot::figures::{files, interval_series};
use selftrig_plot::{Chart, Figure, Scale, Style};

fn row(name: &str, kind: &str, cost: Option<f64>, interval: Option<f64>) -> SummaryRow {
    SummaryRow { name: name.into(), kind: kind.into(), cost_mean: cost, mean_interval: interval, runs: 2 }
}

/// Samples at irregular instants (so that the intervals differ) and a grid of two states.
fn trace(seed: f64) -> Trace {
    let mut t = 0.0;
    let mut samples = Vec::new();
    for k in 0..40 {
        samples.push((t, vec![seed + t, 1.0 - t]));
        t += 1e-3 * (1.0 + (k as f64 * 0.7 + seed).sin().abs()) / 3.0;
    }
    let gt: Vec<f64> = (0..=50).map(|j| j as f64 * 0.002).collect();
    let x = gt.iter().flat_map(|t| [seed * (-t).exp(), (3.0 * t).cos()]).collect();
    let u = gt.iter().map(|t| -t).collect();
    Trace { samples, grid: Grid { t: gt, x, u } }
}

fn data(summary: Vec<SummaryRow>) -> RunData {
    let traces = (0..summary.len()).map(|s| vec![trace(s as f64 + 0.5), trace(s as f64 + 1.5)]).collect();
    RunData { states: vec!["p".into(), "v".into()], summary, traces }
}

fn three() -> RunData {
    data(vec![
        row("continuous", "continuous", Some(2.0), None),
        row("periodic", "periodic", Some(2.5), Some(5e-3)),
        row("robust, tight", "robust", Some(3.0), Some(4e-4)),
    ])
}

fn find<'a>(figs: &'a [(String, Figure)], stem: &str) -> &'a Figure {
    &figs.iter().find(|(s, _)| s == stem).unwrap_or_else(|| panic!("no {stem}")).1
}

fn summary_chart(d: &RunData) -> Chart {
    find(&run_figures(d), "figure-summary").panels[0].clone()
}

#[test]
fn one_response_and_one_interval_figure_per_run_and_a_summary() {
    let figs = run_figures(&three());
    let stems: Vec<&str> = figs.iter().map(|(s, _)| s.as_str()).collect();
    assert_eq!(stems, ["figure-response-000", "figure-intervals-000", "figure-response-001", "figure-intervals-001", "figure-summary"]);
    for (stem, f) in &figs {
        f.validate().unwrap_or_else(|e| panic!("{stem}: {e}"));
    }
}

#[test]
fn the_interval_series_are_the_differences_of_the_sampling_instants() {
    let d = three();
    let figs = run_figures(&d);
    let chart = &find(&figs, "figure-intervals-001").panels[0];
    assert_eq!(chart.y.scale, Scale::Log10);
    // Continuous control has no intervals; the two sampled strategies, in order.
    let labels: Vec<&str> = chart.series.iter().map(|s| s.label.as_str()).collect();
    assert_eq!(labels, ["periodic", "robust, tight"]);
    for (series, s) in chart.series.iter().zip(1..) {
        let t: Vec<f64> = d.traces[s][1].samples.iter().map(|p| p.0).collect();
        assert_eq!(series.style, Style::Steps);
        assert_eq!(series.x, t[..t.len() - 1]);
        let want: Vec<f64> = t.windows(2).map(|w| (w[1] - w[0]) * 1e3).collect();
        assert_eq!(series.y, want, "intervals in ms, exactly");
        assert_eq!(series.y.len(), 39);
        // Not a constant series: the check above compares varying intervals.
        assert!(series.y.iter().any(|&h| h != series.y[0]));
    }
}

#[test]
fn the_response_is_the_grid_of_every_strategy() {
    let d = three();
    let f = find(&run_figures(&d), "figure-response-000").clone();
    assert_eq!(f.panels.len(), 2, "one panel per state");
    assert!(f.title.as_deref().unwrap().contains("x0 = (0.500, 1.000)"), "{:?}", f.title);
    for (j, panel) in f.panels.iter().enumerate() {
        assert_eq!(panel.series.len(), 3);
        for (s, series) in panel.series.iter().enumerate() {
            let g = &d.traces[s][0].grid;
            assert_eq!(series.x, g.t);
            let col: Vec<f64> = (0..g.t.len()).map(|k| g.x[2 * k + j]).collect();
            assert_eq!(series.y, col);
        }
    }
}

#[test]
fn the_summary_is_the_cost_relative_to_continuous_against_the_mean_interval() {
    let d = three();
    let (points, left_out) = summary_points(&d.summary);
    assert!(left_out.is_empty());
    assert_eq!(points, vec![("periodic".to_string(), 5.0, 1.25), ("robust, tight".to_string(), 0.4, 1.5)]);
    let chart = summary_chart(&d);
    assert_eq!(chart.x.scale, Scale::Log10);
    assert_eq!(chart.x.range, Some((0.2, 10.0)));
    assert_eq!(chart.y.label, "J / J(continuous) [-]");
    // The reference line J / J_c = 1 across the axis, then one marker per sampled strategy.
    assert_eq!(chart.series[0].label, "continuous (reference)");
    assert_eq!((chart.series[0].x.clone(), chart.series[0].y.clone()), (vec![0.2, 10.0], vec![1.0, 1.0]));
    assert_eq!(chart.series[1].style, Style::Points);
    assert_eq!((chart.series[2].x.clone(), chart.series[2].y.clone()), (vec![0.4], vec![1.5]));
}

#[test]
fn without_continuous_control_the_raw_cost_is_drawn_and_said() {
    let d = data(vec![row("periodic", "periodic", Some(2.5), Some(5e-3)), row("robust", "robust", Some(3.0), Some(4e-4))]);
    let (points, _) = summary_points(&d.summary);
    assert_eq!(points[1], ("robust".to_string(), 0.4, 3.0));
    let chart = summary_chart(&d);
    assert_eq!(chart.y.label, "J [-]");
    assert!(chart.title.contains("no continuous strategy: raw cost"), "{}", chart.title);
    assert_eq!(chart.series.len(), 2, "no reference line");
}

#[test]
fn strategies_without_a_mean_are_named_not_drawn() {
    let d = data(vec![
        row("continuous", "continuous", Some(2.0), None),
        row("robust", "robust", Some(3.0), Some(4e-4)),
        row("none ok", "event", None, None),
        row("diverged", "event", Some(f64::INFINITY), Some(1e-3)),
    ]);
    let (points, left_out) = summary_points(&d.summary);
    assert_eq!(points.len(), 1);
    assert_eq!(left_out, ["none ok", "diverged"]);
    let chart = summary_chart(&d);
    assert!(chart.title.ends_with("not shown (no mean): none ok, diverged"), "{}", chart.title);
}

#[test]
fn continuous_control_alone_has_no_interval_figure() {
    let d = data(vec![row("continuous", "continuous", Some(2.0), None)]);
    let stems: Vec<String> = run_figures(&d).into_iter().map(|f| f.0).collect();
    assert_eq!(stems, ["figure-response-000", "figure-response-001", "figure-summary"]);
}

#[test]
fn the_files_are_svg_and_png_of_every_figure() {
    let d = data(vec![row("continuous", "continuous", Some(2.0), None), row("robust", "robust", Some(3.0), Some(4e-4))]);
    let out = files(&run_figures(&d)).unwrap();
    assert_eq!(out.len(), 2 * 5);
    for (name, bytes) in &out {
        if name.ends_with(".png") {
            assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{name}");
        } else {
            let text = std::str::from_utf8(bytes).unwrap();
            assert!(text.contains("<svg") && text.trim_end().ends_with("</svg>"), "{name}");
        }
        assert!(bytes.len() > 1000, "{name}: {} bytes", bytes.len());
    }
}

#[test]
fn interval_series_of_one_sample_is_empty() {
    assert_eq!(interval_series(&[(0.0, vec![1.0])]), (vec![], vec![]));
    assert_eq!(interval_series(&[(0.0, vec![]), (0.25, vec![]), (1.0, vec![])]), (vec![0.0, 0.25], vec![250.0, 750.0]));
}

#[test]
fn many_states_give_a_bounded_figure_that_says_what_it_shows() {
    // 60 states: the first 24 in two columns, a PNG within the rasteriser's limits.
    let n = 60;
    let states: Vec<String> = (0..n).map(|j| format!("x{j}")).collect();
    let gt: Vec<f64> = (0..=20).map(|j| j as f64 * 0.05).collect();
    let grid = Grid { x: gt.iter().flat_map(|t| (0..n).map(move |j| t * j as f64)).collect(), u: vec![], t: gt.clone() };
    let samples = vec![(0.0, vec![0.25; n]), (0.5, vec![0.0; n])];
    let d = RunData { states, summary: vec![row("robust", "robust", Some(1.0), Some(0.5))], traces: vec![vec![Trace { samples, grid }]] };
    let figs = run_figures(&d);
    let f = find(&figs, "figure-response-000");
    assert_eq!(f.panels.len(), MAX_STATE_PANELS);
    assert_eq!(f.columns, 2);
    assert_eq!(f.title.as_deref(), Some("Run 000: response from x0 = (0.250, 0.250, 0.250, 0.250, 0.250, 0.250, ...) (the first 24 of 60 states)"));
    // Panel 23 is state x23, from its grid column.
    assert_eq!(f.panels[23].series[0].y, gt.iter().map(|t| t * 23.0).collect::<Vec<_>>());
    let out = files(&figs[..1]).unwrap();
    assert_eq!(&out[1].1[..8], b"\x89PNG\r\n\x1a\n");
}
