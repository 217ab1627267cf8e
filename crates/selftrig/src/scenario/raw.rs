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
    pub(super) sweep: Option<Spanned<RawSweep>>,
    #[serde(default)]
    pub(super) strategy: Vec<Spanned<RawStrategy>>,
    pub(super) network: Option<Spanned<RawNetwork>>,
}

/// `[network]` as written.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawNetwork {
    pub(super) delay: Option<Spanned<RawDelay>>,
    pub(super) dropout: Option<Spanned<RawDropout>>,
    pub(super) quantization: Option<Spanned<RawQuantization>>,
    pub(super) sampler: Option<Spanned<String>>,
    pub(super) timeout: Option<Spanned<f64>>,
    pub(super) initial_input: Option<Spanned<Vec<f64>>>,
    pub(super) seed: Option<Spanned<i64>>,
}

/// `network.dropout = { p, max_consecutive }`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawDropout {
    pub(super) p: Option<Spanned<f64>>,
    pub(super) max_consecutive: Option<Spanned<i64>>,
}

/// `network.quantization = { step }` or `{ ratio }`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawQuantization {
    pub(super) step: Option<Spanned<f64>>,
    pub(super) ratio: Option<Spanned<f64>>,
}

/// `network.delay`: a number, an expression of `t`, or a table (`{ min, max }`, its keys
/// kept with their spans, checked by [`super::network`]).
pub(super) enum RawDelay {
    Num(f64),
    Expr(String),
    Table(Vec<(Spanned<String>, Spanned<f64>)>),
}

impl<'de> Deserialize<'de> for RawDelay {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = RawDelay;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number of seconds, an expression of `t`, or a table `{ min, max }`")
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<RawDelay, E> {
                Ok(RawDelay::Num(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<RawDelay, E> {
                Ok(RawDelay::Num(v as f64))
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<RawDelay, E> {
                Ok(RawDelay::Num(v))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<RawDelay, E> {
                Ok(RawDelay::Expr(v.to_string()))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<RawDelay, A::Error> {
                let mut out = Vec::new();
                while let Some(k) = map.next_key::<Spanned<String>>()? {
                    out.push((k, map.next_value::<Spanned<f64>>()?));
                }
                Ok(RawDelay::Table(out))
            }
        }
        d.deserialize_any(V)
    }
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
    /// A piecewise-linear table of `nu_i(r)` (Theorem 3's `nu` on a grid of radii).
    Table(RawNuTable),
}

/// `{ r = [...], value = [...] }`: see [`crate::strategy::NuTable`].
#[derive(Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub(super) struct RawNuTable {
    pub(super) r: Vec<f64>,
    pub(super) value: Vec<f64>,
}

/// A row of a matrix key, each entry with its span.
pub(super) type Row = Vec<Spanned<f64>>;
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
    /// The matrix of `rule = "quadratic"`: rows of numbers, each row and entry with its span.
    #[serde(rename = "Q")]
    pub(super) q: Option<Spanned<Vec<Spanned<Row>>>>,
    pub(super) heartbeat: Option<Spanned<i64>>,
    /// The static margin of `kind = "dynamic"`, an expression as `gamma`.
    pub(super) g: Option<Spanned<String>>,
    pub(super) lambda: Option<Spanned<f64>>,
    pub(super) theta: Option<Spanned<f64>>,
    pub(super) eta0: Option<Spanned<f64>>,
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
    pub(super) table: Option<Spanned<String>>,
    pub(super) regions: Option<Spanned<Vec<Spanned<RawRegion>>>>,
    pub(super) fallback: Option<Spanned<NumOrExpr>>,
}

/// One box of an inline `regions` list of a `region-table` strategy.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawRegion {
    pub(super) lower: Spanned<Vec<f64>>,
    pub(super) upper: Spanned<Vec<f64>>,
    pub(super) tau_lo: Spanned<f64>,
    pub(super) tau_hi: Option<Spanned<f64>>,
}

impl RawStrategy {
    /// Every optional key of a strategy table with its span when present, in the order they
    /// are checked against the keys a kind accepts.
    pub(super) fn present_keys(&self) -> [(&'static str, Option<Range<usize>>); 24] {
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
            ("Q", span(&self.q)),
            ("heartbeat", span(&self.heartbeat)),
            ("g", span(&self.g)),
            ("lambda", span(&self.lambda)),
            ("theta", span(&self.theta)),
            ("eta0", span(&self.eta0)),
            ("nu", span(&self.nu)),
            ("L", span(&self.l)),
            ("M1", span(&self.m1)),
            ("M2", span(&self.m2)),
            ("max_interval", span(&self.max_interval)),
            ("tau_star", span(&self.tau_star)),
            ("alpha", span(&self.alpha)),
            ("W", span(&self.w)),
            ("p", span(&self.p)),
            ("table", span(&self.table)),
            ("regions", span(&self.regions)),
            ("fallback", span(&self.fallback)),
        ]
    }
}

/// `[sweep]` as written: its keys in file order, each with its value. The keys are
/// `samples`, `seed` and parameter names, so the table is read by hand (no derived struct);
/// values of any type are kept, for [`super::sweep`] to refuse with the key's name.
pub(super) struct RawSweep {
    pub(super) entries: Vec<(Spanned<String>, Spanned<SweepValue>)>,
}

/// A value of `[sweep]`: a number (`samples`, `seed`), a list of values, an axis table
/// (`from`, `to`, `count`), or something else (what it is, for the message).
pub(super) enum SweepValue {
    Int(i64),
    Float(f64),
    List(Vec<Spanned<SweepItem>>),
    Table(Vec<(Spanned<String>, Spanned<SweepItem>)>),
    Other(&'static str),
}

/// An element of a list of `[sweep]` or a value of an axis table: a number, or something
/// else (not read further: nothing of `[sweep]` nests deeper).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum SweepItem {
    Int(i64),
    Float(f64),
    Other(&'static str),
}

impl SweepItem {
    /// The number, integer or not.
    pub(super) fn number(self) -> Option<f64> {
        match self {
            SweepItem::Int(i) => Some(i as f64),
            SweepItem::Float(x) => Some(x),
            SweepItem::Other(_) => None,
        }
    }
}

/// The visitor of [`SweepValue`] and [`SweepItem`]: `nest` says whether lists and tables are
/// read (a value of `[sweep]`) or only named (an item).
struct SweepVisitor {
    nest: bool,
}

impl<'de> serde::de::Visitor<'de> for SweepVisitor {
    type Value = SweepValue;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("any TOML value")
    }
    fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<SweepValue, E> {
        Ok(SweepValue::Int(v))
    }
    fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<SweepValue, E> {
        Ok(i64::try_from(v).map_or(SweepValue::Float(v as f64), SweepValue::Int))
    }
    fn visit_i128<E: serde::de::Error>(self, v: i128) -> Result<SweepValue, E> {
        // Beyond 64 bits (what the integers of [sweep] are read into): refused with the range.
        match v < 0 {
            true => Err(E::custom(format!("integer {v} is out of range: at least {}", i64::MIN))),
            false => Err(E::custom(format!("integer {v} is out of range: at most {}", i64::MAX))),
        }
    }
    fn visit_u128<E: serde::de::Error>(self, v: u128) -> Result<SweepValue, E> {
        Err(E::custom(format!("integer {v} is out of range: at most {}", i64::MAX)))
    }
    fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<SweepValue, E> {
        Ok(SweepValue::Float(v))
    }
    fn visit_bool<E: serde::de::Error>(self, _: bool) -> Result<SweepValue, E> {
        Ok(SweepValue::Other("a boolean"))
    }
    fn visit_str<E: serde::de::Error>(self, _: &str) -> Result<SweepValue, E> {
        Ok(SweepValue::Other("a string"))
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<SweepValue, A::Error> {
        if !self.nest {
            while seq.next_element::<serde::de::IgnoredAny>()?.is_some() {}
            return Ok(SweepValue::Other("a list"));
        }
        let mut out = Vec::new();
        while let Some(v) = seq.next_element::<Spanned<SweepItem>>()? {
            out.push(v);
        }
        Ok(SweepValue::List(out))
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<SweepValue, A::Error> {
        if !self.nest {
            while map.next_entry::<serde::de::IgnoredAny, serde::de::IgnoredAny>()?.is_some() {}
            return Ok(SweepValue::Other("a table"));
        }
        let mut out = Vec::new();
        while let Some(k) = map.next_key::<Spanned<String>>()? {
            out.push((k, map.next_value::<Spanned<SweepItem>>()?));
        }
        Ok(SweepValue::Table(out))
    }
}

impl<'de> Deserialize<'de> for SweepValue {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(SweepVisitor { nest: true })
    }
}

impl<'de> Deserialize<'de> for SweepItem {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Ok(match d.deserialize_any(SweepVisitor { nest: false })? {
            SweepValue::Int(i) => SweepItem::Int(i),
            SweepValue::Float(x) => SweepItem::Float(x),
            SweepValue::Other(what) => SweepItem::Other(what),
            SweepValue::List(_) => SweepItem::Other("a list"),
            SweepValue::Table(_) => SweepItem::Other("a table"),
        })
    }
}

impl<'de> Deserialize<'de> for RawSweep {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Entries;
        impl<'de> serde::de::Visitor<'de> for Entries {
            type Value = RawSweep;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a table `[sweep]`")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<RawSweep, A::Error> {
                let mut entries = Vec::new();
                while let Some(k) = map.next_key::<Spanned<String>>()? {
                    entries.push((k, map.next_value::<Spanned<SweepValue>>()?));
                }
                Ok(RawSweep { entries })
            }
        }
        d.deserialize_map(Entries)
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
