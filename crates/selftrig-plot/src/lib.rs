//! Line charts for selftrig, as SVG and PNG.
//!
//! A [`Figure`] is a grid of [`Chart`] panels; each chart has two [`Axis`]es (linear or
//! log10) and any number of [`Series`] drawn as lines, steps or markers. [`svg`] writes the
//! figure as a self-contained SVG document, [`png`] rasterises that same SVG document.
//!
//! ```
//! use selftrig_plot::{svg, Axis, Chart, Figure, Series};
//!
//! let t: Vec<f64> = (0..=1000).map(|i| i as f64 * 0.01).collect();
//! let x1: Vec<f64> = t.iter().map(|t| (-0.3 * t).exp() * (2.0 * t).cos()).collect();
//! let chart = Chart::new("State response", Axis::linear("time [s]"), Axis::linear("x1"))
//!     .with_series(Series::line("periodic", t.clone(), x1));
//! let doc = svg(&Figure::from(chart));
//! assert!(doc.contains("time [s]"));
//! ```
//!
//! # What is drawn
//!
//! - Axes with 1-2-5 ticks ([`ticks::linear`]), log axes with decade ticks and minor ticks
//!   at 2..9 ([`ticks::log10`]); tick labels, axis labels, the chart title, light grey grid
//!   lines at the major (and, on log axes, minor) ticks.
//! - Series in the Okabe–Ito colour-blind-safe palette, each also with its own dash pattern
//!   (lines, steps) or marker shape (points), so that series differ in greyscale too.
//! - A legend of the series with a non-empty label (empty series included). It is put in the
//!   corner of the plot area (or edge midpoint) that covers the least data; if every such
//!   place would cover data, it goes beside the plot, to the right, when that leaves the plot
//!   at least half the chart's width.
//! - In a [`Figure`], the panels of a grid column that share its width get the same left
//!   margin, and, if one of their legends goes beside the plot, the same room for legends
//!   beside (all of them then go there), so that stacked plot areas and time axes line up.
//! - Tick labels use the minus sign U+2212. Markers are drawn above the lines.
//!
//! # Data handling
//!
//! - A point with a NaN or infinite coordinate is skipped and breaks the line there; on a
//!   log axis, so does a non-positive coordinate. `x` and `y` of different lengths are cut
//!   to the shorter.
//! - Automatic ranges: the x axis spans the data exactly (so that stacked time plots share
//!   their axis); the y axis has a 5% margin (in decades on a log axis). A zero-width
//!   range (constant series, single point) is widened to ±10% of the value (±1 around 0),
//!   or ±half a decade on a log axis. A user range (`Axis::range`) is used as given when it is
//!   valid (finite, `lo < hi`, positive on a log axis) and ignored otherwise.
//! - Long series are decimated for drawing, in pixel space after mapping: lines and step
//!   series of more than 4000 points (step corners) become a min/max envelope per pixel
//!   column (first, lowest, highest and last point of each column, in order), which draws
//!   the same picture; points closer than 0.25 px are merged and lines are clipped to the plot
//!   area. Markers are drawn whole, above the lines, for points inside the plot area; they
//!   are thinned to one per half-pixel cell, coarser if needed to stay within
//!   about 30 000 markers per chart. A figure of a few million points gives an SVG of a few
//!   hundred kB.
//!
//! # Errors, and charts with nothing to draw
//!
//! Drawing never fails on data: [`svg`] always returns a document, and a chart with no
//! drawable point (no series, all points NaN/inf, or no positive value on a log axis) is drawn
//! as an empty frame with the default range (`0..1`, or `1..10` on a log axis) and the text
//! "no data". [`Figure::validate`] reports those cases as [`PlotError`]s for callers who want
//! to refuse such figures. [`png`] fails only for a bad `scale`, an image too large, or a
//! rasteriser failure.
//!
//! # PNG rasterisation: dependency choice and build cost
//!
//! The PNG is the SVG document of [`svg`], parsed by `usvg` and rendered by `resvg` /
//! `tiny-skia` (pure Rust), so both outputs show the same picture. The text is set in
//! DejaVu Sans, embedded in the crate (`fonts/DejaVuSans.ttf`, Bitstream Vera / DejaVu licence
//! in `fonts/LICENSE-DejaVu.txt`) and loaded into the font database from memory: the PNG does
//! not depend on the fonts of the machine, and the SVG asks for the same family first. The
//! same font's metrics (via `ttf-parser`, already a dependency of resvg) size the margins and
//! the legend.
//!
//! `resvg` 0.45.1 is used with `default-features = false, features = ["text"]`: no system
//! fonts, no svgz, no embedded raster images. Measured cold build of this crate
//! (`cargo build --release -p selftrig-plot`, empty `CARGO_TARGET_DIR`, this 2-core machine,
//! other builds running at the same time): **77 s**. The time is one serial chain,
//! ttf-parser 9 s, rustybuzz 22 s, usvg 33 s, resvg 5 s, this crate 8 s, so an idle machine
//! gains little. Newer releases were tried first: resvg 0.51 does not resolve from the
//! registry (its `filtra` dependency is missing), and 0.50 (skrifa/read-fonts/harfrust text
//! stack) took 132 s cold, read-fonts alone 94 s. Both also need Rust 1.85 or newer, above
//! the workspace MSRV of 1.81, which 0.45.1 (MSRV 1.67) meets. Leaving out the `text`
//! feature and drawing glyph outlines ourselves would save about 20 s (rustybuzz) at the
//! cost of our own text layout; not worth it.
//!
//! [`ticks`] is public so that tick values can be reused (e.g. for tables or other outputs).

#![warn(missing_docs)]

pub mod figures;
mod geom;
mod raster;
mod render;
mod text;
pub mod ticks;

use std::fmt;

/// One data series of a chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// The legend text. A series with an empty label has no legend entry.
    pub label: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates, one per abscissa.
    pub y: Vec<f64>,
    /// How the points are drawn.
    pub style: Style,
}

impl Series {
    /// A series with the given style.
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>, style: Style) -> Self {
        Series { label: label.into(), x, y, style }
    }

    /// A series drawn as a line through the points ([`Style::Line`]).
    pub fn line(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self::new(label, x, y, Style::Line)
    }

    /// A piecewise constant series ([`Style::Steps`]).
    pub fn steps(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self::new(label, x, y, Style::Steps)
    }

    /// A series drawn as markers ([`Style::Points`]).
    pub fn points(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self::new(label, x, y, Style::Points)
    }
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Style {
    /// Straight segments between consecutive points.
    #[default]
    Line,
    /// Piecewise constant: `y[i]` holds on `[x[i], x[i+1])`, with vertical jumps at the
    /// `x[i]`. The last value is a single point at the last `x`: to show it held until some
    /// end time, repeat it there.
    Steps,
    /// A marker at each point, no line.
    Points,
}

/// The mapping of an axis from data to position.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Scale {
    /// Linear.
    #[default]
    Linear,
    /// Logarithmic, base 10. Non-positive values are not drawn.
    Log10,
}

/// One axis of a chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// The axis label, with units, e.g. `"time [s]"`. Empty for none.
    pub label: String,
    /// Linear or logarithmic.
    pub scale: Scale,
    /// The range shown, `(lo, hi)`; `None` for a range fitted to the data.
    pub range: Option<(f64, f64)>,
}

impl Axis {
    /// A linear axis with an automatic range.
    pub fn linear(label: impl Into<String>) -> Self {
        Axis { label: label.into(), scale: Scale::Linear, range: None }
    }

    /// A log10 axis with an automatic range.
    pub fn log10(label: impl Into<String>) -> Self {
        Axis { label: label.into(), scale: Scale::Log10, range: None }
    }

    /// The same axis with the fixed range `lo..hi`.
    pub fn with_range(mut self, lo: f64, hi: f64) -> Self {
        self.range = Some((lo, hi));
        self
    }
}

/// One chart (panel): axes, series and its size in pixels.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart {
    /// The chart title, drawn above the plot area. Empty for none.
    pub title: String,
    /// The horizontal axis.
    pub x: Axis,
    /// The vertical axis.
    pub y: Axis,
    /// The series, drawn in order (later ones on top), coloured by their index.
    pub series: Vec<Series>,
    /// Width in SVG pixels (CSS px), margins and legend included. At least
    /// [`Chart::MIN_WIDTH`] is used.
    pub width: u32,
    /// Height in SVG pixels. At least [`Chart::MIN_HEIGHT`] is used.
    pub height: u32,
}

impl Chart {
    /// Default width, in pixels.
    pub const DEFAULT_WIDTH: u32 = 640;
    /// Default height, in pixels.
    pub const DEFAULT_HEIGHT: u32 = 400;
    /// Smallest width drawn; smaller widths are raised to it.
    pub const MIN_WIDTH: u32 = 160;
    /// Smallest height drawn; smaller heights are raised to it.
    pub const MIN_HEIGHT: u32 = 120;
    /// Largest width or height drawn; larger values are lowered to it.
    pub const MAX_SIZE: u32 = 20_000;

    /// A chart of the default size without series.
    pub fn new(title: impl Into<String>, x: Axis, y: Axis) -> Self {
        Chart { title: title.into(), x, y, series: Vec::new(), width: Self::DEFAULT_WIDTH, height: Self::DEFAULT_HEIGHT }
    }

    /// The same chart with `series` added.
    pub fn with_series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    /// The same chart with the given size in pixels.
    pub fn with_size(mut self, width: u32, height: u32) -> Self {
        self.width = width;
        self.height = height;
        self
    }

    /// The size actually drawn: `width` and `height` clamped to
    /// [`MIN_WIDTH`](Self::MIN_WIDTH)/[`MIN_HEIGHT`](Self::MIN_HEIGHT)..=[`MAX_SIZE`](Self::MAX_SIZE).
    pub fn drawn_size(&self) -> (u32, u32) {
        (self.width.clamp(Self::MIN_WIDTH, Self::MAX_SIZE), self.height.clamp(Self::MIN_HEIGHT, Self::MAX_SIZE))
    }
}

/// Several charts in one image, laid out in a grid, row by row.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// The charts, in reading order (left to right, then top to bottom).
    pub panels: Vec<Chart>,
    /// The number of grid columns (0 is taken as 1). Each column is as wide as its widest
    /// chart, each row as tall as its tallest.
    pub columns: usize,
    /// A title above the whole grid.
    pub title: Option<String>,
}

impl Figure {
    /// Height of the figure title band, in pixels, when there is a title.
    pub const TITLE_HEIGHT: u32 = 34;

    /// A figure of `panels` in `columns` columns, without title.
    pub fn new(panels: Vec<Chart>, columns: usize) -> Self {
        Figure { panels, columns, title: None }
    }

    /// The same figure with a title.
    pub fn with_title(mut self, title: impl Into<String>) -> Self {
        self.title = Some(title.into());
        self
    }

    /// The size of the SVG document in pixels (the PNG is this times the scale, rounded).
    pub fn size(&self) -> (u32, u32) {
        let g = render::grid(self);
        (g.width, g.height)
    }

    /// Checks the figure strictly: reports what drawing silently tolerates. Returns the
    /// first problem found, panel by panel:
    /// [`PlotError::EmptyFigure`], [`PlotError::InvalidSize`], [`PlotError::InvalidRange`],
    /// [`PlotError::LengthMismatch`], [`PlotError::NoFiniteData`],
    /// [`PlotError::NoPositiveData`]. Empty series are allowed as long as the chart has some
    /// drawable point.
    pub fn validate(&self) -> Result<(), PlotError> {
        if self.panels.is_empty() {
            return Err(PlotError::EmptyFigure);
        }
        for (panel, chart) in self.panels.iter().enumerate() {
            render::validate_chart(panel, chart)?;
        }
        Ok(())
    }
}

impl From<Chart> for Figure {
    /// A figure of a single chart.
    fn from(chart: Chart) -> Self {
        Figure::new(vec![chart], 1)
    }
}

/// Which axis of a chart.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum AxisKind {
    /// The horizontal axis.
    X,
    /// The vertical axis.
    Y,
}

impl fmt::Display for AxisKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            AxisKind::X => "x",
            AxisKind::Y => "y",
        })
    }
}

/// What can go wrong: data problems found by [`Figure::validate`], rasterisation problems
/// returned by [`png`]. Panels and series are numbered from 0.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    /// The figure has no panel.
    #[error("the figure has no panel")]
    EmptyFigure,
    /// A chart's width or height is outside the drawable limits (it would be clamped).
    #[error("panel {panel}: size {width}x{height} is outside {}x{}..={m}x{m}", Chart::MIN_WIDTH, Chart::MIN_HEIGHT, m = Chart::MAX_SIZE)]
    InvalidSize {
        /// The panel.
        panel: usize,
        /// The width asked for.
        width: u32,
        /// The height asked for.
        height: u32,
    },
    /// A fixed axis range is not finite, not increasing, or not positive on a log axis
    /// (drawing ignores it and fits the data).
    #[error("panel {panel}: {axis} range {}..{} is not a valid range for its scale", .range.0, .range.1)]
    InvalidRange {
        /// The panel.
        panel: usize,
        /// The axis.
        axis: AxisKind,
        /// The range given.
        range: (f64, f64),
    },
    /// A series has `x` and `y` of different lengths (drawing uses the shorter).
    #[error("panel {panel}, series {series}: {x_len} x values but {y_len} y values")]
    LengthMismatch {
        /// The panel.
        panel: usize,
        /// The series.
        series: usize,
        /// `x.len()`.
        x_len: usize,
        /// `y.len()`.
        y_len: usize,
    },
    /// A chart has no point with finite coordinates (no series, all empty, or all NaN/inf).
    #[error("panel {panel}: no point with finite coordinates to draw")]
    NoFiniteData {
        /// The panel.
        panel: usize,
    },
    /// A chart has finite points, but none with a positive coordinate on its log axis.
    #[error("panel {panel}: no positive {axis} value to draw on the logarithmic {axis} axis")]
    NoPositiveData {
        /// The panel.
        panel: usize,
        /// The log axis.
        axis: AxisKind,
    },
    /// The PNG scale factor is not finite and positive.
    #[error("PNG scale {0} is not a finite positive number")]
    InvalidScale(f32),
    /// The PNG would be too large (more than 20 000 px on a side or 10^8 pixels).
    #[error("PNG of {width}x{height} pixels is too large")]
    ImageTooLarge {
        /// Width in pixels.
        width: u64,
        /// Height in pixels.
        height: u64,
    },
    /// The rasteriser could not parse or render the SVG (a bug in this crate).
    #[error("rendering the SVG failed: {0}")]
    Render(String),
    /// PNG encoding failed.
    #[error("encoding the PNG failed: {0}")]
    Encode(String),
}

/// The figure as a standalone SVG 1.1 document (UTF-8, sizes in px). Never fails: see the
/// crate documentation for how bad data is drawn.
pub fn svg(fig: &Figure) -> String {
    render::figure_svg(fig)
}

/// The figure as a PNG image: the document of [`svg`] rasterised at `scale` pixels per SVG
/// pixel (e.g. 2.0 for a 1280 px wide image of a 640 px figure). The image is
/// `round(width * scale)` x `round(height * scale)` pixels (see [`Figure::size`]), opaque,
/// RGBA 8-bit.
pub fn png(fig: &Figure, scale: f32) -> Result<Vec<u8>, PlotError> {
    let pixmap = raster::render(fig, scale)?;
    pixmap.encode_png().map_err(|e| PlotError::Encode(e.to_string()))
}
