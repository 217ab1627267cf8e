//! `selftrig traffic`: a thin layer over `selftrig::traffic`.

use std::path::Path;

use selftrig::traffic::{build, Kind, TrafficOptions};

use crate::args::{TrafficFormat, TrafficKind};
use crate::error::CliError;

/// The library's options from the flags.
pub fn options(kind: Option<TrafficKind>, depth: usize, radius: Option<f64>, bisections: u32, cap: f64) -> TrafficOptions {
    let kind = kind.map(|k| match k {
        TrafficKind::Petc => Kind::Petc,
        TrafficKind::Timing => Kind::Timing,
    });
    TrafficOptions { kind, depth, radius, bisections, cap, ..TrafficOptions::default() }
}

/// Build the model, print or write it; [`CliError::Undecided`] when something is undecided
/// (exit status 1, as `certify` with a claim not proved).
pub fn traffic(path: &Path, strategy: &str, o: &TrafficOptions, format: TrafficFormat, out: Option<&Path>) -> Result<(), CliError> {
    let p = crate::input::load(path)?;
    let t = build(&p, strategy, o).map_err(|source| CliError::Traffic { path: path.to_path_buf(), source })?;
    let text = match format {
        TrafficFormat::Text => t.text(),
        TrafficFormat::Json => serde_json::to_string_pretty(&t)? + "\n",
        TrafficFormat::Dot => t.dot(),
        TrafficFormat::Uppaal => t.uppaal(),
    };
    match out {
        Some(f) => selftrig::report::files::write_file(f, text.as_bytes()).map_err(|e| CliError::TrafficOut(e.to_string()))?,
        None => crate::stdout::print(&text)?,
    }
    if t.decided() {
        Ok(())
    } else {
        Err(CliError::Undecided(t.undecided().len()))
    }
}
