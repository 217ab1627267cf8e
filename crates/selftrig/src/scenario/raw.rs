//! The scenario file as written: plain serde structs with spans, converted once by
//! [`super::convert`] into validated types.

use serde::Deserialize;
use std::collections::BTreeMap;
use std::ops::Range;
use toml::Spanned;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawScenario {
    pub(super) name: Option<Spanned<String>>,
    pub(super) model: Spanned<RawModel>,
    pub(super) controller: Spanned<RawController>,
    #[serde(default)]
    pub(super) disturbances: BTreeMap<String, Spanned<RawDisturbance>>,
    pub(super) simulation: Spanned<RawSimulation>,
    pub(super) initial_conditions: Spanned<RawInitial>,
    #[serde(default)]
    pub(super) strategy: Vec<Spanned<RawStrategy>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawModel {
    pub(super) states: Spanned<Vec<Spanned<String>>>,
    pub(super) inputs: Spanned<Vec<Spanned<String>>>,
    #[serde(default)]
    pub(super) disturbances: Option<Spanned<Vec<Spanned<String>>>>,
    pub(super) dynamics: Spanned<Vec<Spanned<String>>>,
    #[serde(default)]
    pub(super) parameters: BTreeMap<String, Spanned<RawParameter>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawParameter {
    pub(super) nominal: Spanned<f64>,
    pub(super) actual: Option<Spanned<f64>>,
    pub(super) range: Option<Spanned<Vec<f64>>>,
    #[serde(default)]
    pub(super) time_varying: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawController {
    pub(super) law: Spanned<Vec<Spanned<String>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawDisturbance {
    pub(super) bound: Spanned<f64>,
    #[serde(default)]
    pub(super) profile: Vec<Spanned<RawSegment>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSegment {
    pub(super) from: f64,
    pub(super) to: f64,
    pub(super) value: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSimulation {
    pub(super) horizon: Spanned<f64>,
    pub(super) state_weight: Option<Spanned<f64>>,
    pub(super) input_weight: Option<Spanned<f64>>,
    pub(super) rtol: Option<Spanned<f64>>,
    pub(super) atol: Option<Spanned<f64>>,
    pub(super) divergence_bound: Option<Spanned<f64>>,
    pub(super) zeno_floor: Option<Spanned<f64>>,
    pub(super) max_updates: Option<Spanned<i64>>,
    pub(super) max_steps: Option<Spanned<i64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawInitial {
    pub(super) max_count: Option<Spanned<i64>>,
    pub(super) points: Option<Spanned<Vec<Spanned<Vec<f64>>>>>,
    pub(super) sphere: Option<Spanned<RawSphere>>,
    pub(super) ball: Option<Spanned<RawBall>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSphere {
    pub(super) radius: f64,
    pub(super) count: i64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawBall {
    pub(super) radius: f64,
    pub(super) count: i64,
    #[serde(default)]
    pub(super) seed: u64,
}

#[derive(Deserialize, Clone)]
#[serde(untagged)]
pub(super) enum NumOrExpr {
    Num(f64),
    Expr(String),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawStrategy {
    pub(super) name: Option<Spanned<String>>,
    pub(super) kind: Spanned<String>,
    pub(super) period: Option<Spanned<f64>>,
    pub(super) rule: Option<Spanned<String>>,
    pub(super) c: Option<Spanned<f64>>,
    pub(super) delta: Option<Spanned<f64>>,
    pub(super) gamma: Option<Spanned<String>>,
    pub(super) nu: Option<Spanned<Vec<Spanned<NumOrExpr>>>>,
    #[serde(rename = "L")]
    pub(super) l: Option<Spanned<f64>>,
    #[serde(rename = "M1")]
    pub(super) m1: Option<Spanned<f64>>,
    #[serde(rename = "M2")]
    pub(super) m2: Option<Spanned<f64>>,
    pub(super) max_interval: Option<Spanned<f64>>,
    pub(super) tau_star: Option<Spanned<f64>>,
    pub(super) alpha: Option<Spanned<f64>>,
    #[serde(rename = "W")]
    pub(super) w: Option<Spanned<f64>>,
    pub(super) p: Option<Spanned<i64>>,
    pub(super) b: Option<Spanned<f64>>,
}

impl RawStrategy {
    /// Every optional key of a strategy table with its span when present, in the order they
    /// are checked against the keys a kind accepts.
    pub(super) fn present_keys(&self) -> [(&'static str, Option<Range<usize>>); 15] {
        fn span<T>(v: &Option<Spanned<T>>) -> Option<Range<usize>> {
            v.as_ref().map(|v| v.span())
        }
        [
            ("b", span(&self.b)),
            ("period", span(&self.period)),
            ("rule", span(&self.rule)),
            ("c", span(&self.c)),
            ("delta", span(&self.delta)),
            ("gamma", span(&self.gamma)),
            ("nu", span(&self.nu)),
            ("L", span(&self.l)),
            ("M1", span(&self.m1)),
            ("M2", span(&self.m2)),
            ("max_interval", span(&self.max_interval)),
            ("tau_star", span(&self.tau_star)),
            ("alpha", span(&self.alpha)),
            ("W", span(&self.w)),
            ("p", span(&self.p)),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::StrategyKind;

    /// Every key a kind accepts is a key of the strategy table, and every optional key of
    /// the table is accepted by some kind (or is `b`, which all take).
    #[test]
    fn kind_keys_are_table_keys() {
        let raw: RawStrategy = toml::from_str("kind = \"robust\"").unwrap();
        let table: Vec<&str> = raw.present_keys().iter().map(|(k, _)| *k).collect();
        for kind in StrategyKind::ALL {
            for k in kind.keys() {
                assert!(table.contains(k), "{kind}: `{k}` is not a key of [[strategy]]");
            }
        }
        for k in table {
            assert!(k == "b" || StrategyKind::ALL.iter().any(|kind| kind.keys().contains(&k)), "`{k}` applies to no kind");
        }
    }
}
