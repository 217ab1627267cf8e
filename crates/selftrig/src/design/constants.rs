//! The constants of Lemma 1 and the tuning rule (`L`, `M1`, `M2`, `delta`, `wbar`), each
//! with where its value came from, and the one rule that decides where they come from.
//!
//! Precedence, for `selftrig tune` ([`tune_constants`]): the command line, then the robust
//! strategy's table in the file, then (for `M1`) a Lyapunov certificate, then (for `M2`
//! without disturbance) zero, and last a computation over `|x| <= radius` by
//! [`super::report`] (`L` its rigorous upper bound, `M1`, `M2` simulation estimates). For
//! `selftrig design` ([`robust_constants`]) there is no command line: the file, then the
//! certificate (`M1`), then the computed values.

use super::{DesignError, DesignReport, DisturbanceGain, Instability};
use crate::scenario::{NamedStrategy, Problem, StrategyConstants};
use std::fmt;

/// Which constant.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConstantName {
    /// `L` of Lemma 1.
    L,
    /// `M1` of Lemma 1.
    M1,
    /// `M2` of Lemma 1.
    M2,
    /// `delta`, the bound on the perturbation.
    Delta,
    /// `wbar`, the disturbance bound `|w| <= wbar`.
    Wbar,
}

impl ConstantName {
    /// The name as written in scenario files and outputs.
    pub fn as_str(self) -> &'static str {
        match self {
            ConstantName::L => "L",
            ConstantName::M1 => "M1",
            ConstantName::M2 => "M2",
            ConstantName::Delta => "delta",
            ConstantName::Wbar => "wbar",
        }
    }
}

impl fmt::Display for ConstantName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Where a constant's value came from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Source {
    /// The scenario file: the strategy's table (`wbar`: the declared disturbance bounds).
    File,
    /// The command line.
    CommandLine,
    /// Zero, because the scenario has no disturbance (`M2` with `wbar = 0`).
    NoDisturbance,
    /// Computed over `|x| <= radius`: `L` is a rigorous upper bound, `M1` and `M2` are
    /// simulation estimates.
    Computed {
        /// The radius of the region.
        radius: f64,
    },
    /// Proven by a Lyapunov certificate (`M1 = sqrt(c2/c1)`).
    Certificate,
}

/// A constant's value and where it came from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Constant {
    /// Which constant.
    pub name: ConstantName,
    /// Its value.
    pub value: f64,
    /// Where it came from.
    pub source: Source,
}

impl Constant {
    /// A constant of the given name, value and source.
    pub fn new(name: ConstantName, value: f64, source: Source) -> Self {
        Constant { name, value, source }
    }

    /// The source in one or two words, as `selftrig design` writes it (`*_source` in its
    /// JSON): `file`, `computed` (for `M1`: `simulation estimate`), `proven by the Lyapunov
    /// certificate`, `command line`.
    pub fn source_word(&self) -> &'static str {
        match (self.source, self.name) {
            (Source::File, _) => "file",
            (Source::CommandLine, _) => "command line",
            (Source::Certificate, _) => "proven by the Lyapunov certificate",
            (Source::Computed { .. }, ConstantName::M1) => "simulation estimate",
            (Source::Computed { .. } | Source::NoDisturbance, _) => "computed",
        }
    }

    /// The constant with its value and source, as `selftrig tune` writes it, e.g.
    /// `L = 61.1945 (file)` or `M1 = 2.6 (computed over |x| <= 5, simulation estimate)`.
    pub fn describe(&self) -> String {
        let (name, v) = (self.name, self.value);
        match self.source {
            Source::File => format!("{name} = {v} (file)"),
            Source::CommandLine => format!("{name} = {v} (command line)"),
            Source::NoDisturbance => format!("{name} = {v} (no disturbance)"),
            Source::Certificate => format!("{name} (proven by the Lyapunov certificate): {v}"),
            Source::Computed { radius } => {
                let how = if name == ConstantName::L { "rigorous upper bound" } else { "simulation estimate" };
                format!("{name} = {v} (computed over |x| <= {radius}, {how})")
            }
        }
    }
}

/// The constants of one robust strategy's tuning rule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Constants {
    /// `L`.
    pub l: Constant,
    /// `M1`.
    pub m1: Constant,
    /// `M2`.
    pub m2: Constant,
    /// `wbar` (from the file).
    pub wbar: Constant,
    /// `delta`, when given.
    pub delta: Option<Constant>,
}

impl Constants {
    /// `L, M1, M2, wbar` and `delta` when given, in this order.
    pub fn list(&self) -> Vec<Constant> {
        [self.l, self.m1, self.m2, self.wbar].into_iter().chain(self.delta).collect()
    }
}

/// The constants of `selftrig design` for one robust strategy: the file's values, else `M1`
/// of the certificate (`m1_proven`), else the computed `L` upper bound, `M1` and `M2`
/// estimates of the region `|x| <= radius`. [`DesignError::UnstableLoop`] when an estimate
/// it needs is unavailable (the continuous loop is not stable on the region).
pub fn robust_constants(given: &StrategyConstants, computed: &Computed, m1_proven: Option<f64>, wbar: f64) -> Result<Constants, DesignError> {
    use ConstantName::*;
    let source = Source::Computed { radius: computed.radius };
    let pick = |name, given: Option<f64>, value: &Result<f64, Instability>, source| match given {
        Some(v) => Ok(Constant::new(name, v, Source::File)),
        None => computed.available(name, value).map(|v| Constant::new(name, v, source)),
    };
    let m1 = match (given.m1, m1_proven) {
        (None, Some(v)) => Constant::new(M1, v, Source::Certificate),
        _ => pick(M1, given.m1, &computed.m1, source)?,
    };
    let (m2_value, m2_source) = match &computed.m2 {
        Some(m2) => (m2.clone(), source),
        None => (Ok(0.0), Source::NoDisturbance),
    };
    Ok(Constants {
        l: pick(L, given.l, &Ok(computed.l), source)?,
        m1,
        m2: pick(M2, given.m2, &m2_value, m2_source)?,
        wbar: Constant::new(Wbar, wbar, Source::File),
        delta: given.delta.map(|d| Constant::new(Delta, d, Source::File)),
    })
}

/// The computed values a constant falls back on, over `|x| <= radius`.
#[derive(Debug, Clone, PartialEq)]
pub struct Computed {
    /// The region's radius.
    pub radius: f64,
    /// `L`: the rigorous upper bound.
    pub l: f64,
    /// `M1`: the simulation estimate, or why it is unavailable.
    pub m1: Result<f64, Instability>,
    /// `M2`: the simulation estimate, or why it is unavailable (`None` without disturbance).
    pub m2: Option<Result<f64, Instability>>,
}

impl Computed {
    /// The computed values of a design report.
    pub fn of(r: &DesignReport) -> Self {
        Computed { radius: r.radius, l: r.lipschitz.l.upper, m1: r.m1.estimate(), m2: r.m2.as_ref().map(DisturbanceGain::estimate) }
    }

    /// An estimate's value, or [`DesignError::UnstableLoop`] naming the constant.
    fn available(&self, name: ConstantName, value: &Result<f64, Instability>) -> Result<f64, DesignError> {
        value.clone().map_err(|instability| DesignError::UnstableLoop { name, radius: self.radius, instability })
    }
}

/// Constants given on the command line of `selftrig tune`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Given {
    /// `--L`.
    pub l: Option<f64>,
    /// `--M1`.
    pub m1: Option<f64>,
    /// `--M2`.
    pub m2: Option<f64>,
}

/// `L`, `M1`, `M2` and `wbar` of `selftrig tune`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TuneConstants {
    /// `L`.
    pub l: Constant,
    /// `M1`.
    pub m1: Constant,
    /// `M2`.
    pub m2: Constant,
    /// `wbar` of the file.
    pub wbar: f64,
}

/// Decide `L`, `M1`, `M2` for `selftrig tune`: the command line (`given`), then the
/// strategy's table, then `M1` of a certificate (`m1_proven`), then `M2 = 0` without
/// disturbance, then the design report over `|x| <= radius` (seed 1, computed once and only
/// when needed; without `radius`, [`DesignError::ConstantNeeded`]).
pub fn tune_constants(
    problem: &Problem,
    strategy: Option<&NamedStrategy>,
    given: &Given,
    radius: Option<f64>,
    m1_proven: Option<f64>,
) -> Result<TuneConstants, DesignError> {
    use ConstantName::*;
    let file = strategy.map_or(StrategyConstants::default(), |s| s.constants);
    let wbar = problem.disturbances.wbar();
    let mut computed: Option<Computed> = None;
    let mut resolve = |name: ConstantName, flag: Option<f64>, file: Option<f64>, fallback: Option<Constant>| -> Result<Constant, DesignError> {
        if let Some(v) = flag {
            return Ok(Constant::new(name, v, Source::CommandLine));
        }
        if let Some(v) = file {
            return Ok(Constant::new(name, v, Source::File));
        }
        if let Some(c) = fallback {
            return Ok(c);
        }
        let radius = radius.ok_or(DesignError::ConstantNeeded { name })?;
        if computed.is_none() {
            computed = Some(Computed::of(&super::report(problem, radius, 1, None)?));
        }
        let c = computed.as_ref().expect("computed");
        // An estimate of an unstable loop is refused: nothing is tuned on it.
        let value = match name {
            L => c.l,
            M1 => c.available(M1, &c.m1)?,
            _ => c.m2.as_ref().map_or(Ok(0.0), |m2| c.available(M2, m2))?,
        };
        Ok(Constant::new(name, value, Source::Computed { radius }))
    };
    let l = resolve(L, given.l, file.l, None)?;
    let m1 = resolve(M1, given.m1, file.m1, m1_proven.map(|v| Constant::new(M1, v, Source::Certificate)))?;
    let no_disturbance = (wbar == 0.0).then(|| Constant::new(M2, 0.0, Source::NoDisturbance));
    let m2 = resolve(M2, given.m2, file.m2, no_disturbance)?;
    Ok(TuneConstants { l, m1, m2, wbar })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn words_and_descriptions() {
        let c = |name, source| Constant::new(name, 1.5, source);
        let computed = Source::Computed { radius: 5.0 };
        assert_eq!(c(ConstantName::L, computed).source_word(), "computed");
        assert_eq!(c(ConstantName::M1, computed).source_word(), "simulation estimate");
        assert_eq!(c(ConstantName::M2, Source::NoDisturbance).source_word(), "computed");
        assert_eq!(c(ConstantName::M1, Source::Certificate).source_word(), "proven by the Lyapunov certificate");
        assert_eq!(c(ConstantName::L, computed).describe(), "L = 1.5 (computed over |x| <= 5, rigorous upper bound)");
        assert_eq!(c(ConstantName::M2, computed).describe(), "M2 = 1.5 (computed over |x| <= 5, simulation estimate)");
        assert_eq!(c(ConstantName::M1, Source::Certificate).describe(), "M1 (proven by the Lyapunov certificate): 1.5");
        assert_eq!(c(ConstantName::M1, Source::CommandLine).describe(), "M1 = 1.5 (command line)");
        assert_eq!(Constant::new(ConstantName::M2, 0.0, Source::NoDisturbance).describe(), "M2 = 0 (no disturbance)");
    }

    #[test]
    fn design_precedence() {
        let computed = Computed { radius: 2.0, l: 3.0, m1: Ok(4.0), m2: None };
        let given = StrategyConstants { l: Some(5.0), m1: None, m2: None, delta: Some(1.0) };
        let c = robust_constants(&given, &computed, None, 0.0).unwrap();
        assert_eq!((c.l.value, c.l.source), (5.0, Source::File));
        assert_eq!((c.m1.value, c.m1.source), (4.0, Source::Computed { radius: 2.0 }));
        assert_eq!((c.m2.value, c.m2.source), (0.0, Source::NoDisturbance));
        assert_eq!(c.delta.map(|d| d.source), Some(Source::File));
        let c = robust_constants(&given, &computed, Some(1.2), 0.0).unwrap();
        assert_eq!((c.m1.value, c.m1.source), (1.2, Source::Certificate));
        let given = StrategyConstants { m1: Some(1.0), ..given };
        assert_eq!(robust_constants(&given, &computed, Some(1.2), 0.0).unwrap().m1.source, Source::File);
    }

    /// A scalar loop with a robust strategy that gives `given` (TOML lines).
    fn problem(given: &str, disturbed: bool) -> Problem {
        let dist = if disturbed { "disturbances = [\"w\"]\n" } else { "" };
        let dynamics = if disturbed { "u + w" } else { "u" };
        let bound = if disturbed { "[disturbances.w]\nbound = 0.1\n" } else { "" };
        let text = format!(
            "[model]\nstates = [\"x\"]\ninputs = [\"u\"]\n{dist}dynamics = [\"{dynamics}\"]\n[controller]\nlaw = [\"-x\"]\n{bound}\
             [simulation]\nhorizon = 1.0\n[initial_conditions]\npoints = [[1.0]]\n\
             [[strategy]]\nname = \"r\"\nkind = \"robust\"\nnu = [0.1, 1.0, 1.0, 0.1]\n{given}"
        );
        crate::scenario::from_str(&text, "t.toml").unwrap_or_else(|e| panic!("{e}"))
    }

    #[test]
    fn tune_precedence() {
        let p = problem("L = 2.0\nM1 = 1.5\n", false);
        let s = p.strategies.first();
        let none = Given::default();
        let c = tune_constants(&p, s, &none, None, Some(1.2)).unwrap();
        assert_eq!((c.l.value, c.l.source), (2.0, Source::File));
        assert_eq!((c.m1.value, c.m1.source), (1.5, Source::File), "the file before the certificate");
        assert_eq!((c.m2.value, c.m2.source), (0.0, Source::NoDisturbance));
        let flags = Given { l: Some(3.0), m1: Some(1.1), m2: Some(0.5) };
        let c = tune_constants(&p, s, &flags, None, Some(1.2)).unwrap();
        assert_eq!([c.l.source, c.m1.source, c.m2.source], [Source::CommandLine; 3]);
        assert_eq!([c.l.value, c.m1.value, c.m2.value], [3.0, 1.1, 0.5]);
        let p = problem("L = 2.0\n", true);
        let s = p.strategies.first();
        let c = tune_constants(&p, s, &Given { m2: Some(0.4), ..none }, None, Some(1.2)).unwrap();
        assert_eq!((c.m1.value, c.m1.source), (1.2, Source::Certificate));
        // With a disturbance, M2 has to be computed: without a region that is an error.
        assert!(matches!(tune_constants(&p, s, &none, None, Some(1.2)), Err(DesignError::ConstantNeeded { name: ConstantName::M2 })));
        assert!(matches!(tune_constants(&p, s, &none, None, None), Err(DesignError::ConstantNeeded { name: ConstantName::M1 })));
        let c = tune_constants(&p, s, &none, Some(1.0), None).unwrap();
        assert_eq!((c.m1.source, c.m2.source), (Source::Computed { radius: 1.0 }, Source::Computed { radius: 1.0 }));
        assert!(c.m1.value >= 1.0 && c.m2.value > 0.0);
    }
}
