//! `selftrig certify`: a thin layer over `selftrig::certify`.

use std::path::Path;

use selftrig::certify::{certify as run, CertifyError, CertifyOptions};

use crate::args::Format;
use crate::error::CliError;

/// Certify and print; [`CliError::NotProved`] unless every claim is proved. The delay and
/// loss bounds are `--delay` and `--losses`, each defaulting to the scenario's `[network]`.
pub fn certify(path: &Path, o: CertifyOptions, format: Format) -> Result<(), CliError> {
    let p = crate::input::load(path)?;
    let report = run(&p, &o).map_err(|e| match e {
        e @ (CertifyError::UnboundedLosses | CertifyError::Timeout(_)) => CliError::Network(format!("{}: {e}", path.display())),
        e => CliError::Certify(e),
    })?;
    match format {
        Format::Table => crate::stdout::print(&report.text())?,
        Format::Json => crate::stdout::println(&serde_json::to_string_pretty(&report)?)?,
    }
    if report.all_proved() {
        Ok(())
    } else {
        Err(CliError::NotProved)
    }
}

/// The options of `certify --timing`.
pub struct TimingArgs {
    pub rule: Option<String>,
    /// `None`: [`selftrig::certify::timing::default_depth`].
    pub depth: Option<u32>,
    pub grid: Option<Vec<usize>>,
    pub cap: f64,
    pub out: Option<std::path::PathBuf>,
}

/// Build, print and write a timing table; refused, before anything is written, when the
/// options or the scenario do not give a table a `region-table` strategy reads.
pub fn timing(path: &Path, o: &CertifyOptions, t: &TimingArgs, format: Format) -> Result<(), CliError> {
    use selftrig::certify::timing::{default_depth, tabulate, TimingOptions};
    let p = crate::input::load(path)?;
    let depth = t.depth.unwrap_or(default_depth(t.grid.is_some()));
    let opts = TimingOptions { region: o.region.clone(), grid: t.grid.clone(), depth, cap: t.cap, order: o.order };
    let (timing, seconds) = tabulate(&p, t.rule.as_deref(), o.strategy.as_deref(), &opts, o.threads)
        .map_err(|source| CliError::TimingTable { path: path.to_path_buf(), source })?;
    if let Some(out) = &t.out {
        selftrig::report::files::write_file(out, timing.file_json()?.as_bytes()).map_err(|e| CliError::Timing(e.to_string()))?;
    }
    match format {
        Format::Json => crate::stdout::println(&serde_json::to_string_pretty(&timing.document(&p.name, &opts, seconds))?)?,
        Format::Table => crate::stdout::print(&timing.text(&p.name, &opts, seconds))?,
    }
    Ok(())
}
