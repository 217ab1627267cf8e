//! `selftrig lyapunov`: a thin layer over `selftrig_sos::flow`.

use crate::args::Format;
use crate::error::{CliError, LyapunovError};
use selftrig_sos::flow::{certificate, LyapunovError as Flow};
use std::path::Path;

/// Search and print a certificate of the scenario's continuous-time closed loop over the
/// parameter box its plant runs in (`selftrig_sos::lyapunov_for`; the report says which
/// loop, `selftrig_sos::certified_loop`); an error when none is found (the message says why,
/// with the solver status), or when the build has no `sos` feature.
pub fn lyapunov(path: &Path, radius: f64, degree: u32, format: Format) -> Result<(), CliError> {
    let p = crate::input::load(path)?;
    let cert = certificate(&p, radius, degree).map_err(|e| match e {
        Flow::Radius(r) => LyapunovError::Radius(r),
        Flow::Degree(d) => LyapunovError::Degree(d),
        Flow::NotPolynomial(source) => LyapunovError::NotPolynomial { path: path.to_path_buf(), source },
        Flow::Search(e) => LyapunovError::Search(e),
        Flow::NoSolver => LyapunovError::NoSolver,
    })?;
    match format {
        Format::Table => crate::stdout::print(&selftrig_sos::to_text(&cert, 6))?,
        Format::Json => crate::stdout::println(&serde_json::to_string_pretty(&selftrig_sos::to_json(&cert))?)?,
    }
    if cert.is_certified() {
        Ok(())
    } else {
        Err(LyapunovError::NotCertified { status: cert.status.name() }.into())
    }
}
