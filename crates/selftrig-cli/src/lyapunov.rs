//! `selftrig lyapunov`: a thin layer over `selftrig_sos`.

use crate::args::Format;
use crate::error::{CliError, LyapunovError};
use std::path::Path;

/// Search and print a certificate of the scenario's continuous-time closed loop over the
/// parameter box its plant runs in (`selftrig_sos::lyapunov_for`; the report says which
/// loop, `selftrig_sos::certified_loop`); an error when none is found (the message says why,
/// with the solver status), or when the build has no `sos` feature.
pub fn lyapunov(path: &Path, radius: f64, degree: u32, format: Format) -> Result<(), CliError> {
    let p = crate::input::load(path)?;
    if !(radius.is_finite() && radius > 0.0) {
        return Err(LyapunovError::Radius(radius).into());
    }
    if degree < 2 || degree % 2 == 1 {
        return Err(LyapunovError::Degree(degree).into());
    }
    // A non-polynomial model is refused before any solver is needed.
    selftrig_sos::PolySystem::from_model(&p.model).map_err(|source| LyapunovError::NotPolynomial { path: path.to_path_buf(), source })?;
    search(&p, radius, degree, format)
}

#[cfg(feature = "sos")]
fn search(p: &selftrig::scenario::Problem, radius: f64, degree: u32, format: Format) -> Result<(), CliError> {
    let opts = selftrig_sos::Options::default();
    let cert = selftrig_sos::lyapunov_for(p, radius, degree, &opts).map_err(LyapunovError::Search)?;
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

#[cfg(not(feature = "sos"))]
fn search(_: &selftrig::scenario::Problem, _: f64, _: u32, _: Format) -> Result<(), CliError> {
    Err(LyapunovError::NoSolver.into())
}
