//! Parameter validation errors.

use core::fmt;

/// A sampler parameter was rejected by a validating constructor or by
/// [`functional_interval`](crate::functional_interval).
///
/// Every variant carries the parameter's name (as used in the paper, e.g. `"nu2"`,
/// `"delta"`, or `"nu2 + nu3"` for a derived quantity) and the offending value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SamplerError {
    /// The parameter must be strictly positive (and finite) but is `<= 0`.
    NotPositive {
        /// Name of the parameter.
        name: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// The parameter may be zero but not negative.
    Negative {
        /// Name of the parameter.
        name: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// The parameter is NaN or infinite.
    NotFinite {
        /// Name of the parameter.
        name: &'static str,
        /// The rejected value.
        value: f64,
    },
}

impl SamplerError {
    /// Name of the rejected parameter.
    pub fn name(&self) -> &'static str {
        match *self {
            Self::NotPositive { name, .. } | Self::Negative { name, .. } | Self::NotFinite { name, .. } => name,
        }
    }

    /// The rejected value.
    pub fn value(&self) -> f64 {
        match *self {
            Self::NotPositive { value, .. } | Self::Negative { value, .. } | Self::NotFinite { value, .. } => value,
        }
    }
}

impl fmt::Display for SamplerError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotPositive { name, value } => {
                write!(f, "{name} must be positive and finite, got {value}")
            }
            Self::Negative { name, value } => {
                write!(f, "{name} must be non-negative and finite, got {value}")
            }
            Self::NotFinite { name, value } => write!(f, "{name} must be finite, got {value}"),
        }
    }
}

impl core::error::Error for SamplerError {}

/// Accepts finite `value > 0`.
pub(crate) fn positive(name: &'static str, value: f64) -> Result<f64, SamplerError> {
    if !value.is_finite() {
        Err(SamplerError::NotFinite { name, value })
    } else if value > 0.0 {
        Ok(value)
    } else {
        Err(SamplerError::NotPositive { name, value })
    }
}

/// Accepts finite `value >= 0` (`-0.0` counts as zero).
pub(crate) fn non_negative(name: &'static str, value: f64) -> Result<f64, SamplerError> {
    if !value.is_finite() {
        Err(SamplerError::NotFinite { name, value })
    } else if value >= 0.0 {
        Ok(value)
    } else {
        Err(SamplerError::Negative { name, value })
    }
}
