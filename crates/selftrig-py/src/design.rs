//! `design`, `tune`, `verify`, `check` and `reproduce`: the documents of the command line's
//! JSON outputs (as JSON text, which the Python half turns into dicts), computed with the GIL
//! released.

use crate::errors::{guard, scenario_error, selftrig_error};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use selftrig::design::constants::Given;
use selftrig::design::global::GridRequest;
use selftrig::design::{tune as run_tune, DelayRequest, TuneRequest};
use selftrig::scenario::{from_str, Problem};
use selftrig::verify::{self, VerifyOptions};
use std::path::{Path, PathBuf};

fn parse(py: Python<'_>, text: &str, file: &str) -> PyResult<Problem> {
    from_str(text, file).map_err(|e| scenario_error(py, &e))
}

fn json(v: &impl serde::Serialize) -> PyResult<String> {
    serde_json::to_string(v).map_err(selftrig_error)
}

/// The document of `selftrig design FILE --radius R --format json` (the library's design
/// flow, [`selftrig::design::design`]).
#[pyfunction]
#[pyo3(signature = (text, file, radius, seed=1, certificate=None, d_max=false, delay=None, losses=None))]
#[allow(clippy::too_many_arguments)]
fn design(
    py: Python<'_>,
    text: &str,
    file: &str,
    radius: f64,
    seed: u64,
    certificate: Option<PathBuf>,
    d_max: bool,
    delay: Option<f64>,
    losses: Option<u32>,
) -> PyResult<String> {
    guard(|| {
        let delays = DelayRequest { d_max, delay, losses };
        delays.check().map_err(selftrig_error)?;
        let p = parse(py, text, file)?;
        py.detach(|| selftrig::design::design(&p, radius, seed, certificate.as_deref(), &delays)).map_err(selftrig_error).and_then(|r| json(&r.json()))
    })
}

/// The document of `selftrig design FILE --global --format json` (Theorem 3's `Lhat(r)` on a
/// grid of radii: the list `radii`, else the geometric grid of `grid` radii up to
/// `radius_max`, from `radius_min`), `delta` as given or else the first robust strategy's.
#[pyfunction]
#[pyo3(signature = (text, file, radii=None, radius_max=None, radius_min=None, grid=8, delta=None, max_boxes=200_000, tol=0.05, seed=1))]
#[allow(clippy::too_many_arguments)]
fn design_global(
    py: Python<'_>,
    text: &str,
    file: &str,
    radii: Option<Vec<f64>>,
    radius_max: Option<f64>,
    radius_min: Option<f64>,
    grid: usize,
    delta: Option<f64>,
    max_boxes: usize,
    tol: f64,
    seed: u64,
) -> PyResult<String> {
    guard(|| {
        let p = parse(py, text, file)?;
        let g = GridRequest { radii, radius_max, radius_min, grid, max_boxes, tol };
        let r = py.detach(|| selftrig::design::global::design_global(&p, &g, delta, seed)).map_err(selftrig_error)?;
        json(&r)
    })
}

/// The document of `selftrig tune FILE --delta D --h-max H ... --format json`.
#[pyfunction]
#[pyo3(signature = (text, file, delta, h_max, nu0=None, l=None, m1=None, m2=None, radius=None, strategy=None, certificate=None, delay=None, losses=None))]
#[allow(clippy::too_many_arguments)]
fn tune(
    py: Python<'_>,
    text: &str,
    file: &str,
    delta: f64,
    h_max: f64,
    nu0: Option<f64>,
    l: Option<f64>,
    m1: Option<f64>,
    m2: Option<f64>,
    radius: Option<f64>,
    strategy: Option<String>,
    certificate: Option<PathBuf>,
    delay: Option<f64>,
    losses: Option<u32>,
) -> PyResult<String> {
    guard(|| {
        let p = parse(py, text, file)?;
        let req = TuneRequest {
            delta,
            h_max,
            nu0,
            given: Given { l, m1, m2 },
            radius,
            strategy: strategy.as_deref(),
            certificate: certificate.as_deref().map(Path::new),
            delay,
            losses,
        };
        let t = py.detach(|| run_tune(&p, &req)).map_err(selftrig_error)?;
        json(&t.json())
    })
}

/// The document of `selftrig verify FILE --format json`, and whether every check held.
#[pyfunction]
#[pyo3(signature = (text, file, samples=8, paths=4, seed=1, threads=None))]
fn verify_doc(py: Python<'_>, text: &str, file: &str, samples: usize, paths: usize, seed: u64, threads: Option<usize>) -> PyResult<(String, bool)> {
    guard(|| {
        let threads = crate::errors::threads(threads)?;
        let p = parse(py, text, file)?;
        let o = VerifyOptions { samples, paths, seed, threads };
        let verdicts = py.detach(|| verify::verify(&p, &o, &|| {})).map_err(selftrig_error)?;
        let ok = verdicts.iter().all(verify::StrategyOutcome::ok);
        Ok((json(&verify::json(&p, &verdicts))?, ok))
    })
}

/// What `selftrig check` prints.
#[pyfunction]
fn check_text(py: Python<'_>, text: &str, file: &str) -> PyResult<String> {
    guard(|| {
        let p = parse(py, text, file)?;
        Ok(selftrig::report::describe(&p, Path::new(file)))
    })
}

/// The paper's Section 6: `tables` (both tables' CSV and Markdown text and their printed
/// form), `baselines` (the comparison samplers' constants) and, with `out`, every file of
/// `selftrig reproduce --out DIR` written there (tables, scenarios, figures as SVG and PNG).
#[pyfunction]
#[pyo3(signature = (out=None, threads=None))]
fn reproduce<'py>(py: Python<'py>, out: Option<PathBuf>, threads: Option<usize>) -> PyResult<Bound<'py, PyDict>> {
    guard(|| {
        let r = py.detach(|| selftrig::reproduce::reproduce(threads, &|| {})).map_err(selftrig_error)?;
        if let Some(dir) = &out {
            let mut files = r.files();
            let figures = selftrig_plot::figures::reproduction(&r);
            files.extend(py.detach(|| selftrig_plot::figures::files(&figures)).map_err(selftrig_error)?);
            selftrig::report::files::write_all(dir, &files).map_err(selftrig_error)?;
        }
        let d = PyDict::new(py);
        for (key, t) in [("table1", &r.table1), ("table2", &r.table2)] {
            let e = PyDict::new(py);
            e.set_item("csv", t.csv())?;
            e.set_item("markdown", t.markdown())?;
            e.set_item("text", t.text())?;
            e.set_item("scenario", &t.scenario)?;
            d.set_item(key, e)?;
        }
        d.set_item("baselines", r.baselines.describe())?;
        Ok(d)
    })
}

/// The document and text of `selftrig tune FILE --global --delta D --h-max H` (Theorem 3's
/// functional `nu(r)` on the grid, as `design_global` takes it): `(json, text)`.
#[pyfunction]
#[pyo3(signature = (text, file, delta, h_max, nu0=None, strategy=None, radii=None, radius_max=None, radius_min=None, grid=8, max_boxes=200_000, tol=0.05))]
#[allow(clippy::too_many_arguments)]
fn tune_global(
    py: Python<'_>,
    text: &str,
    file: &str,
    delta: f64,
    h_max: f64,
    nu0: Option<f64>,
    strategy: Option<String>,
    radii: Option<Vec<f64>>,
    radius_max: Option<f64>,
    radius_min: Option<f64>,
    grid: usize,
    max_boxes: usize,
    tol: f64,
) -> PyResult<(String, String)> {
    guard(|| {
        let p = parse(py, text, file)?;
        let g = GridRequest { radii, radius_max, radius_min, grid, max_boxes, tol };
        let t = py.detach(|| selftrig::design::global::tune_global_flow(&p, &g, delta, h_max, nu0, strategy.as_deref())).map_err(selftrig_error)?;
        let name = strategy.as_deref().unwrap_or(selftrig::design::global::TUNED_NAME);
        Ok((json(&t.document(name))?, t.text(name)))
    })
}

/// The files of `selftrig codegen FILE --strategy NAME --lang L --prefix P --precision Q
/// [--certificate CERT]`, by name, and the line it prints on the single-precision error
/// (empty in double precision): `(files, note)`. `certificate` is `(file name, text)`; with
/// `out` the files are also written there, all or nothing, as the command line writes them.
#[pyfunction]
#[pyo3(signature = (text, file, strategy, lang, prefix, precision, certificate=None, out=None))]
#[allow(clippy::too_many_arguments)]
fn codegen(
    py: Python<'_>,
    text: &str,
    file: &str,
    strategy: String,
    lang: &str,
    prefix: String,
    precision: &str,
    certificate: Option<(String, String)>,
    out: Option<PathBuf>,
) -> PyResult<(Vec<(String, String)>, String)> {
    use selftrig::codegen::{generate, Lang, Precision, Request};
    guard(|| {
        let lang = match lang {
            "c" => Lang::C,
            "rust" => Lang::Rust,
            other => return Err(pyo3::exceptions::PyValueError::new_err(format!("lang: expected \"c\" or \"rust\", got {other:?}"))),
        };
        let precision = match precision {
            "double" => Precision::Double,
            "single" => Precision::Single,
            other => return Err(pyo3::exceptions::PyValueError::new_err(format!("precision: expected \"double\" or \"single\", got {other:?}"))),
        };
        let p = parse(py, text, file)?;
        let req = Request { strategy, lang, prefix, precision, certificate };
        let g = py.detach(|| generate(&p, &req)).map_err(selftrig_error)?;
        if let Some(dir) = out {
            let bytes: Vec<(String, Vec<u8>)> = g.files.iter().map(|(n, t)| (n.clone(), t.clone().into_bytes())).collect();
            selftrig::report::files::write_all(&dir, &bytes).map_err(selftrig_error)?;
        }
        let note = g.single.as_ref().map(|e| e.to_string()).unwrap_or_default();
        Ok((g.files, note))
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(tune_global, m)?)?;
    m.add_function(wrap_pyfunction!(codegen, m)?)?;
    m.add_function(wrap_pyfunction!(design, m)?)?;
    m.add_function(wrap_pyfunction!(design_global, m)?)?;
    m.add_function(wrap_pyfunction!(tune, m)?)?;
    m.add_function(wrap_pyfunction!(verify_doc, m)?)?;
    m.add_function(wrap_pyfunction!(check_text, m)?)?;
    m.add_function(wrap_pyfunction!(reproduce, m)?)?;
    Ok(())
}
