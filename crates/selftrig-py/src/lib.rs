//! `selftrig._selftrig`: the native half of the Python package. The Python half
//! (`python/selftrig/`) gives the public API; these functions take and return plain data
//! (TOML text, JSON text, bytes of `float64` arrays), so the two halves meet at a narrow,
//! testable line.
//!
//! Every entry point runs inside [`guard`]: a Rust panic becomes `selftrig.SelftrigError`, so
//! none reaches (or aborts) the user's Python kernel.

mod certify;
mod design;
mod errors;
mod figures;
mod lyapunov;
mod runs;
mod sampler;
mod shards;
mod traffic;

use pyo3::prelude::*;

pub use errors::guard;

/// The native module.
#[pymodule]
fn _selftrig(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("SelftrigError", py.get_type::<errors::SelftrigError>())?;
    m.add("ScenarioError", errors::scenario_error_type(py)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    runs::register(m)?;
    certify::register(m)?;
    design::register(m)?;
    figures::register(m)?;
    lyapunov::register(m)?;
    sampler::register(m)?;
    shards::register(m)?;
    traffic::register(m)?;
    Ok(())
}
