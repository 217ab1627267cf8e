//! `run_figures`: the figures of `selftrig run --out DIR --figures` as plain data (JSON text:
//! titles, axes, series), which the Python half draws with matplotlib. The same library
//! functions build them as for the command line (`record_figure_runs`, `run_figures`), so the
//! figures hold the same series.

use crate::errors::{guard, selftrig_error};
use crate::runs::parse_with;
use pyo3::prelude::*;
use selftrig::report::read::{parse_summary_case, record_figure_runs, RunData};
use selftrig_plot::{figures::runs::run_figures as figures_of, Axis, Chart, Figure, Scale, Series, Style};
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::path::Path;

fn axis(a: &Axis) -> Value {
    let scale = match a.scale {
        Scale::Linear => "linear",
        Scale::Log10 => "log",
    };
    json!({ "label": a.label, "scale": scale, "range": a.range.map(|(lo, hi)| [lo, hi]) })
}

fn series(s: &Series) -> Value {
    let style = match s.style {
        Style::Line => "line",
        Style::Steps => "steps",
        Style::Points => "points",
    };
    json!({ "label": s.label, "style": style, "x": s.x, "y": s.y })
}

fn chart(c: &Chart) -> Value {
    json!({ "title": c.title, "x": axis(&c.x), "y": axis(&c.y), "series": c.series.iter().map(series).collect::<Vec<_>>(), "width": c.width, "height": c.height })
}

fn figure(stem: &str, f: &Figure) -> Value {
    json!({ "stem": stem, "title": f.title, "columns": f.columns, "panels": f.panels.iter().map(chart).collect::<Vec<_>>() })
}

/// The figures of the first `runs` initial conditions of a batch whose `summary.csv` is
/// `summary_csv` (with a `[sweep]`, of its first case), as a JSON list of figures.
#[pyfunction]
#[pyo3(signature = (text, file, summary_csv, runs=3, dt=None, threads=None, files=None))]
#[allow(clippy::too_many_arguments)]
fn run_figures(
    py: Python<'_>,
    text: &str,
    file: &str,
    summary_csv: &str,
    runs: usize,
    dt: Option<f64>,
    threads: Option<usize>,
    files: Option<BTreeMap<String, String>>,
) -> PyResult<String> {
    guard(|| {
        let threads = crate::errors::threads(threads)?;
        let p = parse_with(py, text, file, files.as_ref())?;
        let summary = parse_summary_case(summary_csv, Path::new("summary.csv"), 0, p.cases()).map_err(selftrig_error)?;
        let recorded = py.detach(|| record_figure_runs(&p, runs, dt, threads, &|_| {})).map_err(selftrig_error)?;
        let data = RunData::from_summary(&p.model.states, summary, recorded);
        let figures: Vec<Value> = figures_of(&data).iter().map(|(stem, f)| figure(stem, f)).collect();
        serde_json::to_string(&figures).map_err(selftrig_error)
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(run_figures, m)?)?;
    Ok(())
}
