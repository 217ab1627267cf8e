//! The figures of selftrig's results: Figures 1-6 of `selftrig reproduce`, built from the
//! library's traces, the figures of a user's own run ([`runs`]: `selftrig run --figures`,
//! `selftrig plot`), and their SVG and PNG files. (The rest of this crate is generic line
//! charts; this module is where they meet the library's results, for the command line and
//! the Python package alike.)

pub mod runs;

use crate::{png, svg, Axis, Chart, Figure, PlotError, Scale, Series, Style};
use selftrig::reproduce::{Reproduction, Trace};

/// A figure that could not be rendered.
#[derive(Debug, thiserror::Error)]
#[error("figure {stem}: {source}")]
pub struct FigureError {
    /// The figure's file stem.
    pub stem: String,
    /// Why.
    pub source: PlotError,
}

/// `(file name, contents)`: `STEM.svg` and `STEM.png` (at twice the nominal size) of each
/// figure.
pub fn files(figures: &[(String, Figure)]) -> Result<Vec<(String, Vec<u8>)>, FigureError> {
    let mut out = Vec::new();
    for (stem, fig) in figures {
        let bitmap = png(fig, 2.0).map_err(|source| FigureError { stem: stem.clone(), source })?;
        out.push((format!("{stem}.svg"), svg(fig).into_bytes()));
        out.push((format!("{stem}.png"), bitmap));
    }
    Ok(out)
}

fn response(title: &str, traces: &[Trace], states: &[&str]) -> Figure {
    let panels = states
        .iter()
        .enumerate()
        .map(|(i, s)| Chart {
            title: format!("{s}(t)"),
            x: Axis { label: "time [s]".into(), scale: Scale::Linear, range: None },
            y: Axis { label: format!("{s} [-]"), scale: Scale::Linear, range: None },
            series: traces
                .iter()
                .map(|t| Series {
                    label: t.name.clone(),
                    x: t.data.states.iter().map(|p| p.0).collect(),
                    y: t.data.states.iter().map(|p| p.1[i]).collect(),
                    style: Style::Line,
                })
                .collect(),
            width: 900,
            height: 300,
        })
        .collect();
    Figure { panels, columns: 1, title: Some(title.to_string()) }
}

/// The inter-sampling times of `samples` as drawn: `x = t_k`, `y = (t_{k+1} - t_k)` in ms,
/// one point per pair of consecutive samples (the time from the last sample to the horizon is
/// not drawn: no sample ends it).
pub fn interval_series(samples: &[(f64, Vec<f64>)]) -> (Vec<f64>, Vec<f64>) {
    let x = samples.windows(2).map(|w| w[0].0).collect();
    let y = samples.windows(2).map(|w| (w[1].0 - w[0].0) * 1e3).collect();
    (x, y)
}

fn intervals(title: &str, traces: &[Trace]) -> Figure {
    let series = traces
        .iter()
        .filter(|t| t.data.samples.len() > 1)
        .map(|t| {
            let (x, y) = interval_series(&t.data.samples);
            Series { label: t.name.clone(), x, y, style: Style::Steps }
        })
        .collect();
    let chart = Chart {
        title: "inter-sampling times t_{k+1} - t_k".into(),
        x: Axis { label: "time [s]".into(), scale: Scale::Linear, range: None },
        y: Axis { label: "inter-sampling time [ms]".into(), scale: Scale::Log10, range: None },
        series,
        width: 900,
        height: 480,
    };
    Figure { panels: vec![chart], columns: 1, title: Some(title.to_string()) }
}

/// `(file stem, figure)` of Figures 1–6.
pub fn reproduction(r: &Reproduction) -> Vec<(String, Figure)> {
    let st = ["x1", "x2", "x3"];
    let x0 = r.figure_x0.iter().map(|v| format!("{v:.3}")).collect::<Vec<_>>().join(", ");
    vec![
        ("fig1-motivating-eta1".into(), response(&format!("Figure 1: response with eta = eta_n = 1, x0 = ({x0})"), &r.motivating[0], &st)),
        ("fig2-motivating-eta8".into(), response(&format!("Figure 2: response with eta = eta_r = 8 (design eta_n = 1), x0 = ({x0})"), &r.motivating[1], &st)),
        ("fig3-response-w0".into(), response(&format!("Figure 3: response with w = 0, eta = 8, x0 = ({x0})"), &r.traces_w0, &st)),
        ("fig4-intervals-w0".into(), intervals(&format!("Figure 4: inter-sampling times with w = 0, eta = 8, x0 = ({x0})"), &r.traces_w0)),
        ("fig5-response-w06".into(), response(&format!("Figure 5: response with w = 0.6 on [7.4, 8.92) s, eta = 8, x0 = ({x0})"), &r.traces_w06, &st)),
        ("fig6-intervals-w06".into(), intervals(&format!("Figure 6: inter-sampling times with w = 0.6 on [7.4, 8.92) s, eta = 8, x0 = ({x0})"), &r.traces_w06)),
    ]
}
