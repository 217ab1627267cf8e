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
        }
    }
}
