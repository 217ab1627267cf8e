//! The flow of `selftrig lyapunov` and of Python's `Scenario.lyapunov`, in one place: the
//! radius and degree checked, a model that is not polynomial refused (before any solver is
//! needed), then the search (with the cargo feature `sos`; without it, [`LyapunovError::NoSolver`]).

use crate::{Certificate, PolySystem, SosError};
use selftrig::scenario::Problem;

/// Why [`certificate`] gave none.
#[derive(Debug, thiserror::Error)]
pub enum LyapunovError {
    /// The radius is not positive and finite.
    #[error("the radius must be a positive finite number, got {0}")]
    Radius(f64),
    /// The degree is odd or below 2.
    #[error("the degree must be even and at least 2, got {0}")]
    Degree(u32),
    /// The model is not polynomial.
    #[error(transparent)]
    NotPolynomial(SosError),
    /// The search failed.
    #[error("no certificate found: {0}")]
    Search(SosError),
    /// This build has no solver (no cargo feature `sos`).
    #[error("this build has no sum-of-squares solver (the cargo feature `sos`)")]
    NoSolver,
}

/// The certificate of the scenario's continuous-time closed loop over `|x| <= radius`, `V` of
/// degree `degree` in `x` (`lyapunov_for` with the default options); a certificate whose check
/// failed is returned too (its status says so: [`Certificate::is_certified`]).
pub fn certificate(p: &Problem, radius: f64, degree: u32) -> Result<Certificate, LyapunovError> {
    if !(radius.is_finite() && radius > 0.0) {
        return Err(LyapunovError::Radius(radius));
    }
    if degree < 2 || degree % 2 == 1 {
        return Err(LyapunovError::Degree(degree));
    }
    PolySystem::from_model(&p.model).map_err(LyapunovError::NotPolynomial)?;
    search(p, radius, degree)
}

#[cfg(feature = "sos")]
fn search(p: &Problem, radius: f64, degree: u32) -> Result<Certificate, LyapunovError> {
    crate::lyapunov_for(p, radius, degree, &crate::Options::default()).map_err(LyapunovError::Search)
}

#[cfg(not(feature = "sos"))]
fn search(_: &Problem, _: f64, _: u32) -> Result<Certificate, LyapunovError> {
    Err(LyapunovError::NoSolver)
}
