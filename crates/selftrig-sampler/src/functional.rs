//! Theorems 2 and 3: the sampler with state-dependent coefficients.

use crate::error::{non_negative, positive, SamplerError};
use crate::Universal;

/// The interval of Theorems 2 and 3 ((14), (16)) for coefficients
/// already evaluated at `r = |x_k|`:
///
/// ```text
/// h = (1/nu1) ln(1 + nu0 / (nu2 + nu3)),    nu = [nu0(r), nu1(r), nu2(r), nu3(r)].
/// ```
///
/// So `nu2 = 10 r` reproduces Theorem 1 with `nu2 = 10`.
///
/// Validation: all four finite; `nu0 > 0`, `nu1 > 0` ([`SamplerError::NotPositive`]);
/// `nu2 >= 0`, `nu3 >= 0` ([`SamplerError::Negative`]); and `nu2 + nu3 > 0`
/// (`NotPositive` named `"nu2 + nu3"`).
///
/// # Errors
///
/// The first violated condition above, as a [`SamplerError`].
///
/// ```
/// use selftrig_sampler::functional_interval;
///
/// let r = 0.5;
/// let h = functional_interval([0.42, 61.1945, 10.0 * r, 1e-6])?;
/// assert!((h - (1.0 + 0.42 / (5.0 + 1e-6_f64)).ln() / 61.1945).abs() < 1e-15);
/// assert!(functional_interval([0.42, 61.1945, 0.0, 0.0]).is_err());
/// # Ok::<(), selftrig_sampler::SamplerError>(())
/// ```
pub fn functional_interval(nu: [f64; 4]) -> Result<f64, SamplerError> {
    let [nu0, nu1, nu2, nu3] = nu;
    positive("nu0", nu0)?;
    positive("nu1", nu1)?;
    non_negative("nu2", nu2)?;
    non_negative("nu3", nu3)?;
    let den = nu2 + nu3;
    if den <= 0.0 {
        return Err(SamplerError::NotPositive { name: "nu2 + nu3", value: den });
    }
    // The same arithmetic as `Universal::interval` (both are `formula::hold`), so both forms
    // agree bit for bit.
    Ok(crate::formula::functional(nu))
}

/// State-dependent coefficients `r -> [nu0(r), nu1(r), nu2(r), nu3(r)]` of Theorems 2
/// and 3, where `nu2(r)` already includes the dependence on `r` (for Theorem 1 it is
/// `nu2 r`).
///
/// Implemented for [`Universal`] and for every closure `Fn(f64) -> [f64; 4]`.
pub trait NuFunctions {
    /// The coefficients at `r = |x_k| >= 0`.
    fn nu(&self, r: f64) -> [f64; 4];
}

/// Theorem 1 as a special case: `nu(r) = [nu0, nu1, nu2 r, nu3]`.
impl NuFunctions for Universal {
    fn nu(&self, r: f64) -> [f64; 4] {
        let [nu0, nu1, nu2, nu3] = Universal::nu(self);
        [nu0, nu1, nu2 * r, nu3]
    }
}

impl<F: Fn(f64) -> [f64; 4]> NuFunctions for F {
    fn nu(&self, r: f64) -> [f64; 4] {
        self(r)
    }
}

/// The interval `(1/nu1(r)) ln(1 + nu0(r)/(nu2(r) + nu3(r)))` at `r = |x_k|`
/// ((16)), validated as in [`functional_interval`]. A negative `r` is treated
/// as `|r|`.
///
/// # Errors
///
/// As [`functional_interval`], for the coefficients returned by `f.nu(|r|)`.
///
/// ```
/// use selftrig_sampler::{interval_of, Universal};
///
/// // Theorem 2 with a non-linear nu2(r) = r + r^3.
/// let h = interval_of(&|r: f64| [0.3, 2.0, r + r * r * r, 0.1], 1.0)?;
/// assert!((h - (1.0 + 0.3 / 2.1_f64).ln() / 2.0).abs() < 1e-15);
/// // Theorem 1 through the same interface.
/// let s = Universal::new([0.3, 2.0, 1.0, 0.1])?;
/// assert_eq!(interval_of(&s, 1.0)?, s.interval(1.0));
/// # Ok::<(), selftrig_sampler::SamplerError>(())
/// ```
pub fn interval_of<F: NuFunctions + ?Sized>(f: &F, r: f64) -> Result<f64, SamplerError> {
    functional_interval(f.nu(r.abs()))
}
