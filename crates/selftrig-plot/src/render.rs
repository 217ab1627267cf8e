//! Layout and SVG writing.

use std::fmt::{self, Write};

use crate::geom::{self, Rect, P};
use crate::text::{self, escape, FONT_FAMILY_LIST};
use crate::ticks::{self, Tick};
use crate::{Axis, AxisKind, Chart, Figure, PlotError, Scale, Series, Style};

/// Okabe–Ito palette, reordered so that the first colours are the most distinct on white
/// (yellow last).
pub(crate) const PALETTE: [&str; 8] = ["#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000", "#F0E442"];
/// Dash patterns (stroke-dasharray, px), cycled independently of the colours.
pub(crate) const DASHES: [&str; 6] = ["", "6 3", "1.5 2.5", "8 3 2 3", "12 4", "4 2 1.5 2 1.5 2"];
/// Number of marker shapes.
const SHAPES: usize = 5;

const FS_FIG_TITLE: f64 = 15.0;
const FS_TITLE: f64 = 13.0;
const FS_LABEL: f64 = 12.0;
const FS_TICK: f64 = 10.5;
const FS_LEGEND: f64 = 10.5;
const TICK_LEN: f64 = 4.0;
const MINOR_TICK_LEN: f64 = 2.0;
const LINE_WIDTH: f64 = 1.5;
const MARKER_R: f64 = 2.4;
/// Half the side of the marker viewport; every shape fits in it.
const MARKER_BOX: f64 = 4.0;
/// Markers drawn per chart at most (all point series together).
const MARKER_BUDGET: usize = 30_000;

const AXIS_COLOUR: &str = "#222222";
const GRID_COLOUR: &str = "#dddddd";
const MINOR_GRID_COLOUR: &str = "#f0f0f0";

/// A number written with at most one decimal, without a trailing `.0`.
struct F(f64);

impl fmt::Display for F {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let r = (self.0 * 10.0).round() / 10.0;
        if r == r.trunc() && r.abs() < 1e15 {
            write!(f, "{}", r as i64)
        } else {
            write!(f, "{r:.1}")
        }
    }
}

/// Placement of the panels of a figure.
pub(crate) struct Grid {
    pub width: u32,
    pub height: u32,
    cols: usize,
    col_w: Vec<u32>,
    col_x: Vec<u32>,
    row_y: Vec<u32>,
    title_h: u32,
}

impl Grid {
    fn origin(&self, panel: usize) -> (u32, u32) {
        (self.col_x[panel % self.cols], self.row_y[panel / self.cols])
    }
}

fn figure_title(fig: &Figure) -> Option<&str> {
    fig.title.as_deref().map(str::trim).filter(|t| !t.is_empty())
}

pub(crate) fn grid(fig: &Figure) -> Grid {
    let n = fig.panels.len();
    let cols = fig.columns.max(1).min(n.max(1));
    let rows = n.div_ceil(cols);
    let mut col_w = vec![0u32; cols];
    let mut row_h = vec![0u32; rows];
    for (i, chart) in fig.panels.iter().enumerate() {
        let (w, h) = chart.drawn_size();
        col_w[i % cols] = col_w[i % cols].max(w);
        row_h[i / cols] = row_h[i / cols].max(h);
    }
    let title_h = if figure_title(fig).is_some() { Figure::TITLE_HEIGHT } else { 0 };
    let mut col_x = Vec::with_capacity(cols);
    let mut x = 0;
    for w in &col_w {
        col_x.push(x);
        x += w;
    }
    let mut row_y = Vec::with_capacity(rows);
    let mut y = title_h;
    for h in &row_h {
        row_y.push(y);
        y += h;
    }
    if n == 0 {
        x = 320;
        y = title_h + 40;
    }
    Grid { width: x, height: y, cols, col_w, col_x, row_y, title_h }
}

/// The whole document.
pub(crate) fn figure_svg(fig: &Figure) -> String {
    let g = grid(fig);
    let mut out = String::with_capacity(64 * 1024);
    let _ = write!(
        out,
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
         <svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"{w}\" height=\"{h}\" \
         viewBox=\"0 0 {w} {h}\" font-family=\"{FONT_FAMILY_LIST}\">\n\
         <rect x=\"0\" y=\"0\" width=\"{w}\" height=\"{h}\" fill=\"#ffffff\"/>\n",
        w = g.width,
        h = g.height
    );
    if let Some(t) = figure_title(fig) {
        let _ = writeln!(
            out,
            "<text x=\"{}\" y=\"{}\" font-size=\"{FS_FIG_TITLE}\" text-anchor=\"middle\" fill=\"{AXIS_COLOUR}\">{}</text>",
            F(f64::from(g.width) / 2.0),
            F((f64::from(g.title_h) + FS_FIG_TITLE * 0.72) / 2.0 + 1.0),
            escape(t)
        );
    }
    let plans = plan_figure(fig, &g);
    for (i, (chart, plan)) in fig.panels.iter().zip(&plans).enumerate() {
        let (x, y) = g.origin(i);
        let _ = writeln!(out, "<g class=\"panel\" transform=\"translate({x},{y})\">");
        draw_chart(&mut out, chart, i, plan);
        out.push_str("</g>\n");
    }
    out.push_str("</svg>\n");
    out
}

// ---------------------------------------------------------------------------------------
// Data and ranges

fn ok(v: f64, scale: Scale) -> bool {
    v.is_finite() && (scale == Scale::Linear || v > 0.0)
}

fn valid_range(r: (f64, f64), scale: Scale) -> bool {
    r.0.is_finite() && r.1.is_finite() && r.0 < r.1 && (scale == Scale::Linear || r.0 > 0.0)
}

fn user_range(axis: &Axis) -> Option<(f64, f64)> {
    axis.range.filter(|&r| valid_range(r, axis.scale))
}

fn include(ext: &mut Option<(f64, f64)>, v: f64) {
    *ext = Some(match *ext {
        None => (v, v),
        Some((a, b)) => (a.min(v), b.max(v)),
    });
}

fn n_points(s: &Series) -> usize {
    s.x.len().min(s.y.len())
}

/// The x extent of the drawable points (and of the step holds they start).
fn x_extent(chart: &Chart) -> Option<(f64, f64)> {
    let (xs, ys) = (chart.x.scale, chart.y.scale);
    let mut ext = None;
    for s in &chart.series {
        let n = n_points(s);
        for i in 0..n {
            if ok(s.x[i], xs) && ok(s.y[i], ys) {
                include(&mut ext, s.x[i]);
                if s.style == Style::Steps && i + 1 < n && ok(s.x[i + 1], xs) {
                    include(&mut ext, s.x[i + 1]);
                }
            }
        }
    }
    ext
}

/// The y extent of the drawable points, restricted to those visible in `x_range` if given.
fn y_extent(chart: &Chart, x_range: Option<(f64, f64)>) -> Option<(f64, f64)> {
    let (xs, ys) = (chart.x.scale, chart.y.scale);
    let mut ext = None;
    for s in &chart.series {
        let n = n_points(s);
        for i in 0..n {
            if !(ok(s.x[i], xs) && ok(s.y[i], ys)) {
                continue;
            }
            if let Some((lo, hi)) = x_range {
                let (a, b) = if s.style == Style::Steps && i + 1 < n && ok(s.x[i + 1], xs) {
                    (s.x[i].min(s.x[i + 1]), s.x[i].max(s.x[i + 1]))
                } else {
                    (s.x[i], s.x[i])
                };
                if b < lo || a > hi {
                    continue;
                }
            }
            include(&mut ext, s.y[i]);
        }
    }
    ext
}

fn pad_linear(a: f64, b: f64, pad: f64) -> (f64, f64) {
    let span = b - a;
    let mag = a.abs().max(b.abs());
    if !(span > 1e-12 * mag && span > 0.0) {
        let c = a * 0.5 + b * 0.5;
        let d = if c == 0.0 { 1.0 } else { 0.1 * c.abs() };
        return (c - d, c + d);
    }
    let (lo, hi) = (a - pad * span, b + pad * span);
    if lo.is_finite() && hi.is_finite() {
        (lo, hi)
    } else {
        (a, b)
    }
}

fn pad_log(a: f64, b: f64, pad: f64) -> (f64, f64) {
    let (la, lb) = (a.log10(), b.log10());
    let (la, lb) = if lb - la < 1e-9 {
        (la - 0.5, lb + 0.5)
    } else {
        let d = pad * (lb - la);
        (la - d, lb + d)
    };
    let (lo, hi) = (10f64.powf(la), 10f64.powf(lb));
    if lo > 0.0 && hi.is_finite() && lo < hi {
        (lo, hi)
    } else {
        (a, b)
    }
}

/// The range drawn for `axis`: its valid user range, else the padded data extent, else
/// the default range.
fn resolve(axis: &Axis, ext: Option<(f64, f64)>, pad: f64) -> (f64, f64) {
    if let Some(r) = user_range(axis) {
        return r;
    }
    match (axis.scale, ext) {
        (Scale::Linear, None) => (0.0, 1.0),
        (Scale::Log10, None) => (1.0, 10.0),
        (Scale::Linear, Some((a, b))) => pad_linear(a, b, pad),
        (Scale::Log10, Some((a, b))) => pad_log(a, b, pad),
    }
}

pub(crate) fn validate_chart(panel: usize, chart: &Chart) -> Result<(), PlotError> {
    let (w, h) = (chart.width, chart.height);
    if chart.drawn_size() != (w, h) {
        return Err(PlotError::InvalidSize { panel, width: w, height: h });
    }
    for (axis, a) in [(AxisKind::X, &chart.x), (AxisKind::Y, &chart.y)] {
        if let Some(range) = a.range {
            if !valid_range(range, a.scale) {
                return Err(PlotError::InvalidRange { panel, axis, range });
            }
        }
    }
    for (series, s) in chart.series.iter().enumerate() {
        if s.x.len() != s.y.len() {
            return Err(PlotError::LengthMismatch { panel, series, x_len: s.x.len(), y_len: s.y.len() });
        }
    }
    let finite = |s: &Series, i: usize| s.x[i].is_finite() && s.y[i].is_finite();
    let points = || chart.series.iter().flat_map(|s| (0..n_points(s)).map(move |i| (s, i)));
    if !points().any(|(s, i)| finite(s, i)) {
        return Err(PlotError::NoFiniteData { panel });
    }
    if x_extent(chart).is_none() {
        let x_ok = points().any(|(s, i)| finite(s, i) && ok(s.x[i], chart.x.scale));
        let axis = if x_ok { AxisKind::Y } else { AxisKind::X };
        return Err(PlotError::NoPositiveData { panel, axis });
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Layout

/// Data to pixels along one axis.
#[derive(Debug, Clone, Copy)]
struct Map {
    log: bool,
    t0: f64,
    t1: f64,
    p0: f64,
    p1: f64,
}

impl Map {
    fn new(scale: Scale, (lo, hi): (f64, f64), p0: f64, p1: f64) -> Self {
        let log = scale == Scale::Log10;
        let t = |v: f64| if log { v.log10() } else { v };
        Map { log, t0: t(lo), t1: t(hi), p0, p1 }
    }

    /// The pixel position of `v`; not finite for values that cannot be drawn.
    fn px(&self, v: f64) -> f64 {
        let t = if self.log { v.log10() } else { v };
        // Halves keep the arithmetic finite for ranges as wide as f64 allows.
        let frac = (t * 0.5 - self.t0 * 0.5) / (self.t1 * 0.5 - self.t0 * 0.5);
        self.p0 + frac * (self.p1 - self.p0)
    }
}

struct Layout {
    plot: Rect,
    xm: Map,
    ym: Map,
    xticks: Vec<Tick>,
    yticks: Vec<Tick>,
}

/// A tick label as drawn: with the minus sign U+2212 instead of the hyphen.
fn minus(label: &str) -> String {
    label.replace('-', "\u{2212}")
}

fn has_text(s: &str) -> bool {
    !s.trim().is_empty()
}

/// Whether the labels of `t`, centred at their positions along an axis, leave `gap` px
/// between neighbours; `size` gives a label's extent along the axis.
fn labels_fit(t: &[Tick], map: &Map, gap: f64, size: impl Fn(&str) -> f64) -> bool {
    let mut prev: Option<(f64, f64)> = None;
    let mut placed: Vec<(f64, f64)> = t.iter().filter_map(|t| t.label.as_deref().map(|l| (map.px(t.value), size(l)))).collect();
    placed.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (p, s) in placed {
        if let Some((pp, ps)) = prev {
            if p - pp < (s + ps) / 2.0 + gap {
                return false;
            }
        }
        prev = Some((p, s));
    }
    true
}

/// Margins imposed on a chart to align it with the other charts of its grid column.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Align {
    /// Left margin (px).
    left: f64,
    /// Width reserved right of the plot for a legend (0 for none).
    reserve: f64,
}

fn layout(chart: &Chart, w: f64, h: f64, xr: (f64, f64), yr: (f64, f64), left: Option<f64>, reserve_right: f64) -> Layout {
    let top = if has_text(&chart.title) { 8.0 + FS_TITLE * 1.05 + 8.0 } else { 12.0 };
    let bottom = TICK_LEN + 3.0 + FS_TICK + if has_text(&chart.x.label) { 7.0 + FS_LABEL } else { 0.0 } + 8.0;
    let plot_h = (h - top - bottom).max(20.0);
    let ym = Map::new(chart.y.scale, yr, top + plot_h, top);
    let max_y = ((plot_h / 30.0) as usize).clamp(2, 10);
    let yticks = (2..=max_y)
        .rev()
        .map(|m| ticks::ticks(chart.y.scale, yr.0, yr.1, m))
        .find(|t| labels_fit(t, &ym, 4.0, |_| FS_TICK))
        .unwrap_or_else(|| ticks::ticks(chart.y.scale, yr.0, yr.1, 2));
    let ytw = yticks.iter().filter_map(|t| t.label.as_deref()).map(|l| text::width(&minus(l), FS_TICK)).fold(0.0, f64::max);
    let natural_left = 6.0 + if has_text(&chart.y.label) { FS_LABEL * 1.05 + 6.0 } else { 0.0 } + ytw + 3.0 + TICK_LEN;
    let left = left.unwrap_or(natural_left).max(natural_left);
    let right = if reserve_right > 0.0 { reserve_right + 8.0 } else { 18.0 };
    let plot_w = (w - left - right).max(20.0);
    let xm = Map::new(chart.x.scale, xr, left, left + plot_w);
    let max_x = ((plot_w / 60.0) as usize).clamp(2, 10);
    let xticks = (2..=max_x)
        .rev()
        .map(|m| ticks::ticks(chart.x.scale, xr.0, xr.1, m))
        .find(|t| labels_fit(t, &xm, 10.0, |l| text::width(&minus(l), FS_TICK)))
        .unwrap_or_else(|| ticks::ticks(chart.x.scale, xr.0, xr.1, 2));
    Layout { plot: Rect { x: left, y: top, w: plot_w, h: plot_h }, xm, ym, xticks, yticks }
}

// ---------------------------------------------------------------------------------------
// Series geometry

#[derive(Default)]
struct Geom {
    lines: Vec<Vec<P>>,
    markers: Vec<P>,
}

/// Pixel runs of a line or step series: maximal sequences of drawable vertices.
fn runs(s: &Series, xs: Scale, ys: Scale, lay: &Layout) -> Vec<Vec<P>> {
    let n = n_points(s);
    let px = |i: usize| -> Option<f64> {
        let v = s.x[i];
        ok(v, xs).then(|| lay.xm.px(v)).filter(|p| p.is_finite())
    };
    let py = |i: usize| -> Option<f64> {
        let v = s.y[i];
        ok(v, ys).then(|| lay.ym.px(v)).filter(|p| p.is_finite())
    };
    let mut out = Vec::new();
    let mut cur: Vec<P> = Vec::new();
    let mut end = |cur: &mut Vec<P>| {
        if cur.len() >= 2 {
            out.push(std::mem::take(cur));
        } else {
            cur.clear();
        }
    };
    for i in 0..n {
        let (Some(x), Some(y)) = (px(i), py(i)) else {
            end(&mut cur);
            continue;
        };
        cur.push((x, y));
        if s.style == Style::Steps {
            match (i + 1 < n).then(|| px(i + 1)).flatten() {
                Some(x1) => cur.push((x1, y)),
                None => end(&mut cur),
            }
        }
    }
    end(&mut cur);
    out
}

fn geometry(chart: &Chart, lay: &Layout) -> Vec<Geom> {
    let (xs, ys) = (chart.x.scale, chart.y.scale);
    let clip = lay.plot.grow(LINE_WIDTH + 1.0);
    let n_point_series = chart.series.iter().filter(|s| s.style == Style::Points).count().max(1);
    let budget = (MARKER_BUDGET / n_point_series).max(2000);
    chart
        .series
        .iter()
        .map(|s| match s.style {
            Style::Line | Style::Steps => {
                let mut lines = Vec::new();
                for run in runs(s, xs, ys, lay) {
                    let run = if run.len() > geom::DECIMATE_ABOVE { geom::min_max_per_column(&run, lay.plot.x, lay.plot.w) } else { run };
                    lines.extend(geom::clip_polyline(&run, &clip, 0.25));
                }
                Geom { lines, markers: Vec::new() }
            }
            Style::Points => {
                let pts: Vec<P> = (0..n_points(s))
                    .filter(|&i| ok(s.x[i], xs) && ok(s.y[i], ys))
                    .map(|i| (lay.xm.px(s.x[i]), lay.ym.px(s.y[i])))
                    .filter(|p| p.0.is_finite() && p.1.is_finite())
                    .collect();
                let markers = geom::thin_markers(&pts, &lay.plot.grow(0.01), budget);
                Geom { lines: Vec::new(), markers }
            }
        })
        .collect()
}

// ---------------------------------------------------------------------------------------
// Legend

const LEGEND_PAD: f64 = 6.0;
const LEGEND_ROW: f64 = FS_LEGEND + 5.0;
const LEGEND_SAMPLE: f64 = 26.0;
const LEGEND_INSET: f64 = 6.0;
const LEGEND_GAP: f64 = 12.0;

struct Legend {
    entries: Vec<usize>,
    w: f64,
    h: f64,
}

fn legend(chart: &Chart) -> Option<Legend> {
    let entries: Vec<usize> = (0..chart.series.len()).filter(|&i| has_text(&chart.series[i].label)).collect();
    if entries.is_empty() {
        return None;
    }
    let tw = entries.iter().map(|&i| text::width(chart.series[i].label.trim(), FS_LEGEND)).fold(0.0, f64::max);
    Some(Legend { w: 2.0 * LEGEND_PAD + LEGEND_SAMPLE + 6.0 + tw, h: 2.0 * LEGEND_PAD - 4.0 + entries.len() as f64 * LEGEND_ROW, entries })
}

/// How much of the data the rectangle covers: segments crossing it plus markers in it.
fn covered(r: &Rect, geoms: &[Geom]) -> usize {
    let r_lines = r.grow(LINE_WIDTH);
    let r_markers = r.grow(MARKER_R);
    geoms
        .iter()
        .map(|g| {
            let l: usize = g.lines.iter().map(|l| l.windows(2).filter(|w| geom::segment_hits(w[0], w[1], &r_lines)).count()).sum();
            l + g.markers.iter().filter(|&&p| r_markers.contains(p)).count()
        })
        .sum()
}

/// The inside position covering the least data (first in order of preference on ties).
fn best_inside(plot: &Rect, lg: &Legend, geoms: &[Geom]) -> ((f64, f64), usize) {
    let l = plot.x + LEGEND_INSET;
    let r = plot.right() - LEGEND_INSET - lg.w;
    let t = plot.y + LEGEND_INSET;
    let b = plot.bottom() - LEGEND_INSET - lg.h;
    let cx = plot.x + (plot.w - lg.w) / 2.0;
    let cy = plot.y + (plot.h - lg.h) / 2.0;
    let mut best = ((r, t), usize::MAX);
    for p in [(r, t), (l, t), (r, b), (l, b), (cx, t), (cx, b), (r, cy), (l, cy)] {
        let c = covered(&Rect { x: p.0, y: p.1, w: lg.w, h: lg.h }, geoms);
        if c < best.1 {
            best = (p, c);
            if c == 0 {
                break;
            }
        }
    }
    best
}

// ---------------------------------------------------------------------------------------
// Drawing

fn colour(i: usize) -> &'static str {
    PALETTE[i % PALETTE.len()]
}

fn dash_attr(i: usize) -> String {
    let d = DASHES[i % DASHES.len()];
    if d.is_empty() {
        String::new()
    } else {
        format!(" stroke-dasharray=\"{d}\"")
    }
}

/// Appends the path of marker `shape` centred at `(cx, cy)`.
fn marker(out: &mut String, shape: usize, cx: f64, cy: f64) {
    let r = MARKER_R;
    let _ = match shape % SHAPES {
        0 => write!(out, "M{} {}a{r} {r} 0 1 0 {} 0a{r} {r} 0 1 0 -{} 0z", F(cx - r), F(cy), 2.0 * r, 2.0 * r),
        1 => {
            let d = F(r * 1.8);
            write!(out, "M{} {}h{d}v{d}h-{d}z", F(cx - r * 0.9), F(cy - r * 0.9))
        }
        2 => {
            let d = F(r * 1.25);
            write!(out, "M{} {}l{d} {d}l-{d} {d}l-{d}-{d}z", F(cx), F(cy - r * 1.25))
        }
        3 => {
            let t = r * 1.3;
            write!(out, "M{} {}l{} {}h-{}z", F(cx), F(cy - t), F(0.866 * t), F(1.5 * t), F(1.732 * t))
        }
        _ => {
            let t = r * 1.3;
            write!(out, "M{} {}l{} -{}h-{}z", F(cx), F(cy + t), F(0.866 * t), F(1.5 * t), F(1.732 * t))
        }
    };
}

fn write_polylines(out: &mut String, lines: &[Vec<P>]) {
    for l in lines {
        let _ = write!(out, "M{} {}L", F(l[0].0), F(l[0].1));
        for (k, p) in l[1..].iter().enumerate() {
            if k > 0 {
                out.push(' ');
            }
            let _ = write!(out, "{} {}", F(p.0), F(p.1));
        }
    }
}

fn draw_series(out: &mut String, panel: usize, i: usize, s: &Series, g: &Geom) {
    let c = colour(i);
    match s.style {
        Style::Line | Style::Steps => {
            if g.lines.is_empty() {
                return;
            }
            let join = if s.style == Style::Steps { "miter" } else { "round" };
            let _ = write!(out, "<path fill=\"none\" stroke=\"{c}\" stroke-width=\"{LINE_WIDTH}\" stroke-linejoin=\"{join}\"{} d=\"", dash_attr(i));
            write_polylines(out, &g.lines);
            out.push_str("\"/>\n");
        }
        Style::Points => {
            if g.markers.is_empty() {
                return;
            }
            if let [(x, y)] = g.markers[..] {
                // A lone point: its shape itself (a path of one moveto, below, would carry
                // no marker in resvg, and in some viewers).
                let _ = write!(out, "<path class=\"markers\" fill=\"{c}\" stroke=\"none\" d=\"");
                marker(out, i, x, y);
                out.push_str("\"/>\n");
                return;
            }
            // One <marker> drawn at every vertex of an invisible polyline: about 10 bytes
            // per point instead of a full shape outline.
            let m = MARKER_BOX;
            let _ = write!(
                out,
                "<defs><marker id=\"mk{panel}_{i}\" markerUnits=\"userSpaceOnUse\" markerWidth=\"{w}\" markerHeight=\"{w}\" refX=\"{m}\" refY=\"{m}\"><path fill=\"{c}\" d=\"",
                w = 2.0 * m
            );
            marker(out, i, m, m);
            let _ = write!(
                out,
                "\"/></marker></defs>\n<path class=\"markers\" fill=\"none\" stroke=\"none\" marker-start=\"url(#mk{panel}_{i})\" marker-mid=\"url(#mk{panel}_{i})\" marker-end=\"url(#mk{panel}_{i})\" d=\""
            );
            let (x0, y0) = g.markers[0];
            let _ = write!(out, "M{} {}", F(x0), F(y0));
            if g.markers.len() > 1 {
                out.push('L');
                for (k, &(x, y)) in g.markers[1..].iter().enumerate() {
                    if k > 0 {
                        out.push(' ');
                    }
                    let _ = write!(out, "{} {}", F(x), F(y));
                }
            }
            out.push_str("\"/>\n");
        }
    }
}

fn draw_text(out: &mut String, x: f64, y: f64, size: f64, anchor: &str, s: &str) {
    let _ =
        writeln!(out, "<text x=\"{}\" y=\"{}\" font-size=\"{size}\" text-anchor=\"{anchor}\" fill=\"{AXIS_COLOUR}\">{}</text>", F(x), F(y), escape(s.trim()));
}

fn draw_legend(out: &mut String, chart: &Chart, lg: &Legend, (x, y): (f64, f64)) {
    let _ = writeln!(
        out,
        "<g class=\"legend\"><rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" rx=\"2\" fill=\"#ffffff\" fill-opacity=\"0.9\" stroke=\"#bbbbbb\" stroke-width=\"0.8\"/>",
        F(x),
        F(y),
        F(lg.w),
        F(lg.h)
    );
    for (row, &i) in lg.entries.iter().enumerate() {
        let s = &chart.series[i];
        let cy = y + LEGEND_PAD - 2.0 + (row as f64 + 0.5) * LEGEND_ROW;
        let x0 = x + LEGEND_PAD;
        match s.style {
            Style::Line | Style::Steps => {
                let _ = writeln!(
                    out,
                    "<path fill=\"none\" stroke=\"{}\" stroke-width=\"{LINE_WIDTH}\"{} d=\"M{} {}h{LEGEND_SAMPLE}\"/>",
                    colour(i),
                    dash_attr(i),
                    F(x0),
                    F(cy)
                );
            }
            Style::Points => {
                let _ = write!(out, "<path fill=\"{}\" stroke=\"none\" d=\"", colour(i));
                marker(out, i, x0 + LEGEND_SAMPLE / 2.0, cy);
                out.push_str("\"/>\n");
            }
        }
        let _ = writeln!(
            out,
            "<text x=\"{}\" y=\"{}\" font-size=\"{FS_LEGEND}\" fill=\"{AXIS_COLOUR}\">{}</text>",
            F(x0 + LEGEND_SAMPLE + 6.0),
            F(cy + FS_LEGEND * 0.36),
            escape(s.label.trim())
        );
    }
    out.push_str("</g>\n");
}

/// Everything decided about a chart before writing it.
struct Plan {
    w: f64,
    lay: Layout,
    geoms: Vec<Geom>,
    legend: Option<Legend>,
    legend_at: Option<(f64, f64)>,
    /// The width reserved right of the plot for the legend (0 when it is inside).
    reserve: f64,
    no_data: bool,
}

/// Lays out `chart`: on its own (`align` `None`), or with the margins of its column.
fn plan(chart: &Chart, align: Option<Align>) -> Plan {
    let (w, h) = chart.drawn_size();
    let (w, h) = (f64::from(w), f64::from(h));
    let x_ext = x_extent(chart);
    let xr = resolve(&chart.x, x_ext, 0.0);
    let yr = resolve(&chart.y, y_extent(chart, user_range(&chart.x)), 0.05);
    let legend = legend(chart);
    let left = align.map(|a| a.left);
    let reserve = align.map_or(0.0, |a| a.reserve);

    let mut lay = layout(chart, w, h, xr, yr, left, reserve);
    let mut geoms = geometry(chart, &lay);
    let mut legend_at = None;
    let mut reserve_used = reserve;
    if let Some(lg) = &legend {
        if reserve > 0.0 && lg.w + LEGEND_GAP <= reserve + 0.5 {
            // The column reserves room beside the plot: use it.
            legend_at = Some((lay.plot.right() + LEGEND_GAP, lay.plot.y));
        } else {
            let (pos, hits) = best_inside(&lay.plot, lg, &geoms);
            legend_at = Some(pos);
            if hits > 0 && align.is_none() {
                let beside = layout(chart, w, h, xr, yr, left, lg.w + LEGEND_GAP);
                if beside.plot.w >= 0.5 * w {
                    legend_at = Some((beside.plot.right() + LEGEND_GAP, beside.plot.y));
                    reserve_used = lg.w + LEGEND_GAP;
                    lay = beside;
                    geoms = geometry(chart, &lay);
                }
            }
        }
    }
    Plan { w, lay, geoms, legend, legend_at, reserve: reserve_used, no_data: x_ext.is_none() }
}

/// Plans every panel, then aligns the panels of each grid column that have the column's
/// width: same left margin, same room for a legend beside the plot, so that their plot areas
/// (and time axes) line up.
fn plan_figure(fig: &Figure, g: &Grid) -> Vec<Plan> {
    let mut plans: Vec<Plan> = fig.panels.iter().map(|c| plan(c, None)).collect();
    for col in 0..g.cols {
        let members: Vec<usize> = (col..fig.panels.len()).step_by(g.cols).filter(|&i| fig.panels[i].drawn_size().0 == g.col_w[col]).collect();
        if members.len() < 2 {
            continue;
        }
        let left = members.iter().map(|&i| plans[i].lay.plot.x).fold(0.0, f64::max);
        let any_beside = members.iter().any(|&i| plans[i].reserve > 0.0);
        // When one legend goes beside, make room for the widest legend of the column so that
        // all of them go beside.
        let reserve = if any_beside { members.iter().filter_map(|&i| plans[i].legend.as_ref().map(|lg| lg.w + LEGEND_GAP)).fold(0.0, f64::max) } else { 0.0 };
        // Do not squeeze any member's plot below half its width.
        let reserve = if members.iter().all(|&i| plans[i].w - left - reserve - 8.0 >= 0.5 * plans[i].w) { reserve } else { 0.0 };
        let align = Align { left, reserve };
        for &i in &members {
            if plans[i].lay.plot.x != left || plans[i].reserve != reserve {
                plans[i] = plan(&fig.panels[i], Some(align));
            }
        }
    }
    plans
}

fn draw_chart(out: &mut String, chart: &Chart, id: usize, plan: &Plan) {
    let Plan { w, lay, geoms, legend: lg, legend_at, no_data, .. } = plan;
    let w = *w;
    let p = lay.plot;

    // Grid.
    let mut major = String::new();
    let mut minor = String::new();
    for t in &lay.xticks {
        let x = lay.xm.px(t.value);
        if x > p.x + 0.5 && x < p.right() - 0.5 {
            let g = if t.is_major() { &mut major } else { &mut minor };
            let _ = write!(g, "M{} {}V{}", F(x), F(p.y), F(p.bottom()));
        }
    }
    for t in &lay.yticks {
        let y = lay.ym.px(t.value);
        if y > p.y + 0.5 && y < p.bottom() - 0.5 {
            let g = if t.is_major() { &mut major } else { &mut minor };
            let _ = write!(g, "M{} {}H{}", F(p.x), F(y), F(p.right()));
        }
    }
    if !minor.is_empty() {
        let _ = writeln!(out, "<path fill=\"none\" stroke=\"{MINOR_GRID_COLOUR}\" stroke-width=\"0.7\" d=\"{minor}\"/>");
    }
    if !major.is_empty() {
        let _ = writeln!(out, "<path fill=\"none\" stroke=\"{GRID_COLOUR}\" stroke-width=\"0.8\" d=\"{major}\"/>");
    }

    // Series, clipped to the plot area.
    let _ = writeln!(
        out,
        "<clipPath id=\"plot{id}\"><rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"/></clipPath>\n<g clip-path=\"url(#plot{id})\">",
        F(p.x),
        F(p.y),
        F(p.w),
        F(p.h)
    );
    for (i, (s, g)) in chart.series.iter().zip(geoms).enumerate() {
        if s.style != Style::Points {
            draw_series(out, id, i, s, g);
        }
    }
    out.push_str("</g>\n");
    // Markers: only those centred in the plot area were kept; they are not clipped, so a
    // marker on the edge is drawn whole, and they go above the lines.
    for (i, (s, g)) in chart.series.iter().zip(geoms).enumerate() {
        if s.style == Style::Points {
            draw_series(out, id, i, s, g);
        }
    }

    // Frame and ticks.
    let _ = writeln!(
        out,
        "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"{AXIS_COLOUR}\" stroke-width=\"0.9\"/>",
        F(p.x),
        F(p.y),
        F(p.w),
        F(p.h)
    );
    let mut marks = String::new();
    for t in &lay.xticks {
        let x = lay.xm.px(t.value);
        let len = if t.is_major() { TICK_LEN } else { MINOR_TICK_LEN };
        let _ = write!(marks, "M{} {}v{len}", F(x), F(p.bottom()));
    }
    for t in &lay.yticks {
        let y = lay.ym.px(t.value);
        let len = if t.is_major() { TICK_LEN } else { MINOR_TICK_LEN };
        let _ = write!(marks, "M{} {}h-{len}", F(p.x), F(y));
    }
    if !marks.is_empty() {
        let _ = writeln!(out, "<path fill=\"none\" stroke=\"{AXIS_COLOUR}\" stroke-width=\"0.8\" d=\"{marks}\"/>");
    }

    // Tick labels.
    let label_y = p.bottom() + TICK_LEN + 3.0 + FS_TICK * 0.76;
    for t in &lay.xticks {
        if let Some(l) = &t.label {
            let l = minus(l);
            let half = text::width(&l, FS_TICK) / 2.0;
            let x = lay.xm.px(t.value).clamp(half + 2.0, (w - half - 2.0).max(half + 2.0));
            draw_text(out, x, label_y, FS_TICK, "middle", &l);
        }
    }
    for t in &lay.yticks {
        if let Some(l) = &t.label {
            let y = lay.ym.px(t.value) + FS_TICK * 0.36;
            draw_text(out, p.x - TICK_LEN - 3.0, y, FS_TICK, "end", &minus(l));
        }
    }

    // Axis labels and title.
    if has_text(&chart.x.label) {
        let y = p.bottom() + TICK_LEN + 3.0 + FS_TICK + 7.0 + FS_LABEL * 0.76;
        draw_text(out, p.x + p.w / 2.0, y, FS_LABEL, "middle", &chart.x.label);
    }
    if has_text(&chart.y.label) {
        let _ = writeln!(
            out,
            "<text transform=\"translate({},{}) rotate(-90)\" font-size=\"{FS_LABEL}\" text-anchor=\"middle\" fill=\"{AXIS_COLOUR}\">{}</text>",
            F(6.0 + FS_LABEL * 0.78),
            F(p.y + p.h / 2.0),
            escape(chart.y.label.trim())
        );
    }
    if has_text(&chart.title) {
        draw_text(out, p.x + p.w / 2.0, 8.0 + FS_TITLE * 0.76, FS_TITLE, "middle", &chart.title);
    }
    if *no_data {
        let _ = writeln!(
            out,
            "<text x=\"{}\" y=\"{}\" font-size=\"{FS_LABEL}\" text-anchor=\"middle\" fill=\"#888888\">no data</text>",
            F(p.x + p.w / 2.0),
            F(p.y + p.h / 2.0 + FS_LABEL * 0.36)
        );
    }
    if let (Some(lg), Some(at)) = (lg, legend_at) {
        draw_legend(out, chart, lg, *at);
    }
}
