//! `lyapunov`: the document and the text of `selftrig lyapunov FILE --radius R --degree N`
//! (the library's flow, `selftrig_sos::flow`), computed with the GIL released. The solver is
//! there only in a build with the cargo feature `sos`.

use crate::errors::{guard, selftrig_error};
use crate::runs::parse;
use pyo3::prelude::*;
use selftrig_sos::flow::{certificate, LyapunovError};

/// How to get a build with the solver (the message of a call without it).
pub const NO_SOLVER: &str = "this build of selftrig has no sum-of-squares solver: it was built without the cargo feature `sos`; \
     rebuild with `MATURIN_PEP517_ARGS=\"--features sos\" pip install ./crates/selftrig-py` (needs the system OpenBLAS: Debian's libopenblas-dev)";

/// Whether this build has the solver (the cargo feature `sos`).
pub const HAS_SOS: bool = cfg!(feature = "sos");

/// The JSON document of the certificate, its text report (6 digits, as the command line
/// prints it) and whether it is certified.
#[pyfunction]
#[pyo3(signature = (text, file, radius, degree=4))]
fn lyapunov(py: Python<'_>, text: &str, file: &str, radius: f64, degree: u32) -> PyResult<(String, String, bool)> {
    guard(|| {
        let p = parse(py, text, file)?;
        let cert = py.detach(|| certificate(&p, radius, degree)).map_err(|e| match e {
            LyapunovError::NoSolver => selftrig_error(NO_SOLVER),
            LyapunovError::NotPolynomial(e) => selftrig_error(format!("{file}: {e}")),
            e => selftrig_error(e),
        })?;
        let doc = serde_json::to_string(&selftrig_sos::to_json(&cert)).map_err(selftrig_error)?;
        Ok((doc, selftrig_sos::to_text(&cert, 6), cert.is_certified()))
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("HAS_SOS", HAS_SOS)?;
    m.add_function(wrap_pyfunction!(lyapunov, m)?)?;
    Ok(())
}
