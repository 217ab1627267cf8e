//! Theorem 1: the universal self-triggered sampler.

use crate::error::{positive, SamplerError};

/// The universal self-triggered sampler of Theorem 1 ((9)):
///
/// ```text
/// h(r) = (1/nu1) ln(1 + nu0 / (nu2 r + nu3)),     r = |x_k| >= 0,
/// ```
///
/// with constant coefficients `nu0, nu1, nu2, nu3 > 0`. The next sampling instant is
/// `t_{k+1} = t_k + h(|x_k|)`. Whether a given choice of `nu` is covered by the theorem is
/// decided by the tuning rule, see [`TuningRule::check`](crate::TuningRule::check).
///
/// # Example
///
/// Table 1 of the paper: `nu = (0.15 delta, L, 10, 1e-6)` with `delta = 2.8`,
/// `L = 61.1945`.
///
/// ```
/// use selftrig_sampler::Universal;
///
/// let s = Universal::new([0.15 * 2.8, 61.1945, 10.0, 1e-6])?;
/// // (12): h_max = ln(1 + nu0/nu3)/nu1 = 211.6 ms.
/// assert!((s.h_max() - 0.2116).abs() < 5e-5);
/// // The interval shrinks as the state norm grows.
/// let h = s.interval(1.0);
/// assert!(h > 0.0 && h < s.h_max());
/// // Invalid coefficients are rejected.
/// assert!(Universal::new([0.42, 61.1945, -10.0, 1e-6]).is_err());
/// # Ok::<(), selftrig_sampler::SamplerError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Universal {
    nu: [f64; 4],
}

impl Universal {
    /// Builds the sampler; all four coefficients must be finite and `> 0`
    /// (errors name them `"nu0"` .. `"nu3"`).
    ///
    /// # Errors
    ///
    /// [`SamplerError::NotFinite`] for NaN or infinite, [`SamplerError::NotPositive`] for
    /// `<= 0`.
    pub fn new(nu: [f64; 4]) -> Result<Self, SamplerError> {
        const NAMES: [&str; 4] = ["nu0", "nu1", "nu2", "nu3"];
        for (name, &value) in NAMES.iter().zip(nu.iter()) {
            positive(name, value)?;
        }
        Ok(Self { nu })
    }

    /// The coefficients `[nu0, nu1, nu2, nu3]`.
    ///
    /// (The [`NuFunctions`](crate::NuFunctions) implementation has a method of the same
    /// name taking `r`; call it as `NuFunctions::nu(&s, r)`.)
    pub fn nu(&self) -> [f64; 4] {
        self.nu
    }

    /// The inter-sampling interval `h(r) = (1/nu1) ln(1 + nu0/(nu2 r + nu3))`
    /// ((9)), with `r = |x_k|`.
    ///
    /// `r` is a norm; a negative value is treated as `|r|`. No validation is done here
    /// (NaN gives NaN, `r = inf` gives 0). `ln(1 + s)` is evaluated as `log1p(s)`, so the
    /// result stays accurate when `s = nu0/(nu2 r + nu3)` is tiny.
    #[inline]
    pub fn interval(&self, r: f64) -> f64 {
        crate::formula::universal(self.nu, r.abs())
    }

    /// The largest interval, reached at `x_k = 0` ((12)):
    /// `h_max = (1/nu1) ln(1 + nu0/nu3)`.
    pub fn h_max(&self) -> f64 {
        self.interval(0.0)
    }

    /// The interval at the ultimate bound `b` ((11)):
    /// `h_mid = (1/nu1) ln(1 + nu0/(nu2 b + nu3))`. Eventually every interval lies in
    /// `[h_mid, h_max]`.
    pub fn h_mid(&self, b: f64) -> f64 {
        self.interval(b)
    }

    /// The guaranteed smallest interval ((10), with the erratum `M2 wbar` for `M2`):
    /// `h_min = (1/nu1) ln(1 + nu0/(nu2 (M1 |x0| + M2 wbar) + nu3))`, where
    /// `|xi(t)| <= M1 |xi_k| + M2 wbar` bounds the continuous-time closed loop.
    ///
    /// All arguments are expected to be non-negative; they are not validated.
    pub fn h_min(&self, m1: f64, m2: f64, wbar: f64, x0_norm: f64) -> f64 {
        self.interval(m1 * x0_norm.abs() + m2 * wbar)
    }
}
