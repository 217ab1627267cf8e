//! [`Warning`]: what a valid scenario file may get wrong without being refused. The command
//! line prints each as `warning: ...` on stderr before running, and `check` lists them.

use std::fmt;

/// A warning about a valid scenario.
#[derive(Debug, Clone, PartialEq)]
pub enum Warning {
    /// A tolerance looser than [`LOOSE_TOLERANCE`]: continuous control (and long steps between
    /// events) is integrated to about that accuracy, while sampled strategies, whose steps
    /// the sampling instants keep short, are much less affected, so comparisons between
    /// them can flip.
    LooseTolerance {
        /// The file.
        file: String,
        /// 1-based line and column of the value.
        position: Option<(usize, usize)>,
        /// `simulation.rtol` or `simulation.atol`.
        key: String,
        /// The value given.
        value: f64,
    },
    /// A value of `[sweep]` outside the parameter's declared `range`: valid, but `verify`
    /// covers only the range (the proofs and designs widen it to the swept values).
    SweepOutsideRange {
        /// The file.
        file: String,
        /// 1-based line and column of the value.
        position: Option<(usize, usize)>,
        /// The key of the value: `sweep.eta[2]`, `sweep.eta.from`.
        key: String,
        /// The parameter.
        parameter: String,
        /// The first value of the axis outside the range.
        value: f64,
        /// The parameter's range `[lo, hi]`.
        range: [f64; 2],
        /// How many more values (or bounds) of the axis lie outside the range.
        others: usize,
    },
}

/// A number for messages: as Rust writes it between 1e-4 and 1e15 (and 0), in scientific
/// notation outside (so that 1e300 is not written with 301 digits).
pub(super) fn short(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-4..=1e15).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// The tolerance above which [`Warning::LooseTolerance`] is given.
pub const LOOSE_TOLERANCE: f64 = 1e-4;

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Warning::LooseTolerance { file, position, key, value } => {
                write!(f, "{file}")?;
                if let Some((l, c)) = position {
                    write!(f, ":{l}:{c}")?;
                }
                write!(
                    f,
                    ": `{key}` = {value:e} is above {LOOSE_TOLERANCE:e}: continuous control and long steps are \
                     integrated only to about this accuracy (its cost can be off by far more than the digits shown), \
                     while sampled strategies, whose steps the sampling instants keep short, are much less affected"
                )
            }
            Warning::SweepOutsideRange { file, position, key, parameter, value, range, others } => {
                write!(f, "{file}")?;
                if let Some((l, c)) = position {
                    write!(f, ":{l}:{c}")?;
                }
                let more = match others {
                    0 => String::new(),
                    1 => " (and 1 more value of this axis)".to_string(),
                    n => format!(" (and {n} more values of this axis)"),
                };
                write!(
                    f,
                    ": `{key}` = {} is outside the range [{}, {}] of the parameter `{parameter}`{more}: `verify` covers \
                     only the range (`design`, `tune`, `certify` and `lyapunov` widen it to the swept values); widen \
                     `range` in [model.parameters.{parameter}] if the value is meant",
                    short(*value),
                    short(range[0]),
                    short(range[1])
                )
            }
        }
    }
}
