//! The sampling formulas of the `no_std` core, vectorised: `r` arrives as the bytes of a
//! contiguous `float64` array and the result leaves the same way, so no Python loop runs
//! (the Python half wraps them with `numpy.frombuffer`).

use crate::errors::{guard, selftrig_error};
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use selftrig::sampler::{Lebesgue, TuningRule, Universal};

/// Reads native-endian `f64`s.
fn floats(bytes: &[u8]) -> PyResult<Vec<f64>> {
    if !bytes.len().is_multiple_of(8) {
        return Err(selftrig_error("an array of float64 was expected"));
    }
    Ok(bytes.chunks_exact(8).map(|c| f64::from_ne_bytes(c.try_into().expect("8 bytes"))).collect())
}

fn to_bytes<'py>(py: Python<'py>, v: impl Iterator<Item = f64>) -> Bound<'py, PyBytes> {
    let out: Vec<u8> = v.flat_map(f64::to_ne_bytes).collect();
    PyBytes::new(py, &out)
}

/// Theorem 1's interval, eq. (9), `h = (1/nu1) ln(1 + nu0/(nu2 r + nu3))`, for every `r`.
#[pyfunction]
fn robust_interval<'py>(py: Python<'py>, r: &[u8], nu: [f64; 4]) -> PyResult<Bound<'py, PyBytes>> {
    guard(|| {
        let s = Universal::new(nu).map_err(selftrig_error)?;
        Ok(to_bytes(py, floats(r)?.into_iter().map(|r| s.interval(r))))
    })
}

/// Proposition 1's interval, eq. (7), `h = (1/L) ln(1 + delta/(M1 r + M2 wbar))`.
#[pyfunction]
#[pyo3(signature = (r, l, m1, m2, delta, wbar=0.0))]
fn lebesgue_interval<'py>(py: Python<'py>, r: &[u8], l: f64, m1: f64, m2: f64, delta: f64, wbar: f64) -> PyResult<Bound<'py, PyBytes>> {
    guard(|| {
        let s = Lebesgue::new(l, m1, m2, delta, wbar).map_err(selftrig_error)?;
        Ok(to_bytes(py, floats(r)?.into_iter().map(|r| s.interval(r))))
    })
}

/// The left-hand side of Theorem 1's tuning rule, eq. (8), at every `r`.
#[pyfunction]
#[pyo3(signature = (r, nu, l, m1, m2=0.0, wbar=0.0))]
fn tuning_rule_values<'py>(py: Python<'py>, r: &[u8], nu: [f64; 4], l: f64, m1: f64, m2: f64, wbar: f64) -> PyResult<Bound<'py, PyBytes>> {
    guard(|| {
        let s = Universal::new(nu).map_err(selftrig_error)?;
        // `delta` does not enter the left-hand side; 1 only satisfies the constructor.
        let rule = TuningRule::new(l, m1, m2, 1.0, wbar).map_err(selftrig_error)?;
        Ok(to_bytes(py, floats(r)?.into_iter().map(|r| rule.value_at(&s, r))))
    })
}

/// The supremum over `r >= 0` of the tuning rule's left-hand side (certified branch and
/// bound): `(value, upper, argmax, satisfied)`, `argmax` a float (`inf` when the supremum is
/// the limit `r -> inf`).
#[pyfunction]
#[pyo3(signature = (nu, l, m1, m2=0.0, wbar=0.0, delta=f64::INFINITY))]
fn tuning_rule_max(nu: [f64; 4], l: f64, m1: f64, m2: f64, wbar: f64, delta: f64) -> PyResult<(f64, f64, f64, bool)> {
    guard(|| {
        let s = Universal::new(nu).map_err(selftrig_error)?;
        let d = if delta.is_finite() { delta } else { f64::MAX };
        let rule = TuningRule::new(l, m1, m2, d, wbar).map_err(selftrig_error)?;
        let c = rule.check(&s);
        let at = match c.argmax {
            selftrig::sampler::tuning::Argmax::At(r) => r,
            selftrig::sampler::tuning::Argmax::AtInfinity => f64::INFINITY,
        };
        Ok((c.value, c.upper, at, c.satisfied))
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(robust_interval, m)?)?;
    m.add_function(wrap_pyfunction!(lebesgue_interval, m)?)?;
    m.add_function(wrap_pyfunction!(tuning_rule_values, m)?)?;
    m.add_function(wrap_pyfunction!(tuning_rule_max, m)?)?;
    Ok(())
}
