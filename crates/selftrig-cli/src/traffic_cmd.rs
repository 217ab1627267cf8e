//! `selftrig traffic`: a thin layer over `selftrig::traffic`.

use std::path::Path;

use selftrig::traffic::{traffic as build, TrafficOptions};

use crate::args::TrafficFormat;
use crate::error::CliError;

/// Build the model, print or write it; [`CliError::Undecided`] when something is undecided
/// (exit status 1, as `certify` with a claim not proved).
pub fn traffic(path: &Path, strategy: &str, depth: usize, format: TrafficFormat, out: Option<&Path>) -> Result<(), CliError> {
    let p = crate::commands::load(path)?;
    let o = TrafficOptions { depth, ..TrafficOptions::default() };
    let t = build(&p, strategy, &o).map_err(|source| CliError::Traffic { path: path.to_path_buf(), source })?;
    let text = match format {
        TrafficFormat::Text => t.text(),
        TrafficFormat::Json => serde_json::to_string_pretty(&t)? + "\n",
        TrafficFormat::Dot => t.dot(),
    };
    match out {
        Some(f) => selftrig::report::files::write_file(f, text.as_bytes()).map_err(|e| CliError::TrafficOut(e.to_string()))?,
        None => crate::stdout::print(&text)?,
    }
    if t.decided() {
        Ok(())
    } else {
        Err(CliError::Undecided(t.undecided.len()))
    }
}
