//! The strategy kinds of a scenario file: their names and the keys each accepts.

use serde::{Serialize, Serializer};
use std::fmt;
use std::str::FromStr;

/// The `kind` of a `[[strategy]]` table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum StrategyKind {
    /// `continuous`: the ideal loop `u = kappa(x(t))`.
    Continuous,
    /// `periodic`: a fixed period.
    Periodic,
    /// `event`: event-triggered by a rule.
    Event,
    /// `petc`: periodic event-triggered control, the rule checked every `period`.
    Petc,
    /// `dynamic`: Girard's dynamic event triggering, an internal variable `eta` with the rule.
    Dynamic,
    /// `robust`: the robust self-triggered sampler of Theorem 1 (or Theorems 2–3 with
    /// functional `nu`).
    Robust,
    /// `lebesgue-stc`: the self-triggered Lebesgue sampler of Proposition 1.
    LebesgueStc,
    /// `model-prediction`: an event rule predicted on the nominal model.
    ModelPrediction,
    /// `homogeneous`: Anta & Tabuada 2010.
    Homogeneous,
    /// `iss-gronwall`: a reconstruction of Tiberi & Johansson 2013.
    IssGronwall,
    /// `isochronous`: Anta & Tabuada 2012's isochronous lower bound.
    Isochronous,
    /// `region-table`: the certified `tau_lo` of the box of a table holding `x_k`
    /// ([`crate::strategy::region`]), a fallback formula outside the table.
    RegionTable,
}

impl StrategyKind {
    /// Every kind, in the order the documentation and error messages list them.
    pub const ALL: [StrategyKind; 12] = [
        StrategyKind::Continuous,
        StrategyKind::Periodic,
        StrategyKind::Event,
        StrategyKind::Petc,
        StrategyKind::Dynamic,
        StrategyKind::Robust,
        StrategyKind::LebesgueStc,
        StrategyKind::ModelPrediction,
        StrategyKind::Homogeneous,
        StrategyKind::IssGronwall,
        StrategyKind::Isochronous,
        StrategyKind::RegionTable,
    ];

    /// The name written in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            StrategyKind::Continuous => "continuous",
            StrategyKind::Periodic => "periodic",
            StrategyKind::Event => "event",
            StrategyKind::Petc => "petc",
            StrategyKind::Dynamic => "dynamic",
            StrategyKind::Robust => "robust",
            StrategyKind::LebesgueStc => "lebesgue-stc",
            StrategyKind::ModelPrediction => "model-prediction",
            StrategyKind::Homogeneous => "homogeneous",
            StrategyKind::IssGronwall => "iss-gronwall",
            StrategyKind::Isochronous => "isochronous",
            StrategyKind::RegionTable => "region-table",
        }
    }

    /// The keys this kind accepts, besides `name`, `kind` and `b` (every kind takes `b`).
    pub fn keys(self) -> &'static [&'static str] {
        match self {
            StrategyKind::Continuous => &[],
            StrategyKind::Periodic => &["period"],
            StrategyKind::Event => &["rule", "c", "delta", "gamma", "Q"],
            StrategyKind::Petc => &["period", "heartbeat", "rule", "c", "delta", "gamma", "Q"],
            StrategyKind::Dynamic => &["g", "lambda", "theta", "eta0"],
            StrategyKind::Robust => &["nu", "L", "M1", "M2", "delta"],
            StrategyKind::LebesgueStc => &["L", "M1", "M2", "delta"],
            StrategyKind::ModelPrediction => &["rule", "c", "delta", "gamma", "max_interval"],
            StrategyKind::Homogeneous => &["tau_star", "alpha", "rule", "c", "delta"],
            StrategyKind::IssGronwall => &["L", "c", "W"],
            StrategyKind::Isochronous => &["rule", "c", "delta", "p", "max_interval"],
            StrategyKind::RegionTable => &["table", "regions", "rule", "fallback"],
        }
    }
}

impl fmt::Display for StrategyKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A `kind` that names no [`StrategyKind`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown kind `{name}`; expected one of {}", StrategyKind::ALL.map(StrategyKind::name).join(", "))]
pub struct UnknownKind {
    /// The name as written (at most [`selftrig_expr::excerpt`] of it).
    pub name: String,
}

impl FromStr for StrategyKind {
    type Err = UnknownKind;

    fn from_str(s: &str) -> Result<Self, UnknownKind> {
        StrategyKind::ALL.into_iter().find(|k| k.name() == s).ok_or_else(|| UnknownKind { name: selftrig_expr::excerpt(s) })
    }
}

/// Serialised as its name, as in scenario files.
impl Serialize for StrategyKind {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for k in StrategyKind::ALL {
            assert_eq!(k.name().parse::<StrategyKind>(), Ok(k));
            assert_eq!(k.to_string(), k.name());
            assert_eq!(serde_json::to_string(&k).unwrap(), format!("\"{}\"", k.name()));
        }
    }

    #[test]
    fn unknown_kind_lists_every_kind() {
        let e = "robustt".parse::<StrategyKind>().unwrap_err();
        assert_eq!(
            e.to_string(),
            "unknown kind `robustt`; expected one of continuous, periodic, event, petc, dynamic, robust, lebesgue-stc, \
             model-prediction, homogeneous, iss-gronwall, isochronous, region-table"
        );
    }

    #[test]
    fn keys_do_not_repeat() {
        for k in StrategyKind::ALL {
            let keys = k.keys();
            for (i, a) in keys.iter().enumerate() {
                assert!(!keys[i + 1..].contains(a), "{k}: {a} twice");
            }
        }
    }
}
