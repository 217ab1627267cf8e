//! `selftrig codegen`: a scenario's controller and one strategy's sampler (or the rule a
//! processor checks) as code for a microcontroller, C99 or a `no_std` Rust crate.
//!
//! [`plan::Plan`] takes what the library evaluates apart (expressions as
//! [`selftrig_expr::Linear`] steps, the parameters bound to their nominal values, the
//! sampler's constants as the library rounds them); [`c`] and [`rust`] print it over the
//! shared bodies of [`emit`], one IEEE operation per statement in the library's order, so
//! that the generated code computes the library's bits wherever the math functions are the
//! same; [`eval`] evaluates the plan in `f64` (the tests check it against the library) and in
//! `f32` (what `--precision single` costs, measured at random states).

pub mod c;
mod emit;
pub mod eval;
pub mod plan;
pub mod rust;

use crate::scenario::Problem;

/// The language of the generated code.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Lang {
    /// C99: `PREFIX.h` and `PREFIX.c`.
    C,
    /// A `no_std` crate (depending on `libm` only): `Cargo.toml` and `lib.rs`.
    Rust,
}

/// The floating-point type of the generated code.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Precision {
    /// `double`, `f64`.
    Double,
    /// `float`, `f32`.
    Single,
}

/// What to generate.
#[derive(Debug, Clone)]
pub struct Request {
    /// The strategy's name.
    pub strategy: String,
    /// The language.
    pub lang: Lang,
    /// The prefix of every name (C) or the crate's name (Rust).
    pub prefix: String,
    /// The precision.
    pub precision: Precision,
    /// The text of a certificate (`selftrig certify --format json`) and its file name.
    pub certificate: Option<(String, String)>,
}

/// The generated files and what was measured.
#[derive(Debug, Clone)]
pub struct Generated {
    /// `(file name, text)`, names relative to the output directory.
    pub files: Vec<(String, String)>,
    /// In single precision: its error against double precision, measured.
    pub single: Option<SingleError>,
}

/// The error of single precision against double, measured at random states of a ball (not
/// proved).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SingleError {
    /// States sampled.
    pub states: usize,
    /// The radius of the ball.
    pub radius: f64,
    /// Where the radius comes from.
    pub radius_source: &'static str,
    /// The largest `|h_single - h_double| / h_double` (0 without a sampler).
    pub interval_relative: f64,
    /// The largest `|u_single - u_double|` over the inputs.
    pub control_absolute: f64,
    /// The largest `|u_double|` at the same states.
    pub control_max: f64,
}

impl std::fmt::Display for SingleError {
    /// The line `codegen` prints about the measured error.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "single precision, measured (not proved) at {} random states of |x| <= {} ({}): interval within a relative {:.3e} of double's, inputs within {:.3e} (|u| up to {:.3e})",
            self.states, self.radius, self.radius_source, self.interval_relative, self.control_absolute, self.control_max
        )
    }
}

/// Why nothing was generated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CodegenError {
    /// No strategy of that name.
    #[error("no strategy named `{name}`; the scenario has {}", list(.known))]
    NoStrategy {
        /// The name asked for.
        name: String,
        /// The scenario's strategies.
        known: Vec<String>,
    },
    /// A kind that needs the model online.
    #[error("strategy `{strategy}` (kind {kind}) has no code for the processor: {why}")]
    Refused {
        /// The strategy.
        strategy: String,
        /// Its kind.
        kind: &'static str,
        /// Why.
        why: &'static str,
    },
    /// A prefix that is not an identifier.
    #[error("--prefix `{0}` is not a name: letters, digits and `_`, not starting with a digit")]
    Prefix(String),
    /// The certificate file is not what `certify --format json` writes, or not of this
    /// scenario and strategy.
    #[error("certificate {file}: {why}")]
    Certificate {
        /// The file.
        file: String,
        /// Why.
        why: String,
    },
}

fn list(names: &[String]) -> String {
    if names.is_empty() {
        "none".to_string()
    } else {
        names.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", ")
    }
}

/// The files of `req` for the scenario `p`; everything is checked before anything is made.
pub fn generate(p: &Problem, req: &Request) -> Result<Generated, CodegenError> {
    let s = p.strategies.iter().find(|s| s.name == req.strategy).ok_or_else(|| CodegenError::NoStrategy {
        name: selftrig_expr::excerpt(&req.strategy),
        known: p.strategies.iter().map(|s| s.name.clone()).collect(),
    })?;
    let ok_prefix =
        req.prefix.chars().next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_') && req.prefix.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !ok_prefix {
        return Err(CodegenError::Prefix(selftrig_expr::excerpt(&req.prefix)));
    }
    let plan = plan::Plan::new(p, s)?;
    let cert = match &req.certificate {
        Some((file, text)) => Some(certificate(text, &p.name, &s.name).map_err(|why| CodegenError::Certificate { file: file.clone(), why })?),
        None => None,
    };
    let single = (req.precision == Precision::Single).then(|| measure_single(p, &plan, cert.as_ref().map(|c| c.radius)));
    let mut lines = vec![
        format!("Generated by selftrig {} (`selftrig codegen`); do not edit.", env!("CARGO_PKG_VERSION")),
        format!("Scenario `{}`, fingerprint {}.", p.name, p.fingerprint()),
        format!("Strategy `{}` (kind {}): {}.", s.name, s.kind.name(), s.strategy.describe()),
        controller(p),
    ];
    lines.push(match &single {
        None => "Precision: double (IEEE binary64), one operation per statement in the library's order.".to_string(),
        Some(e) => format!(
            "Precision: single (IEEE binary32). Measured, not proved, at {} random states of |x| <= {} ({}): the interval within a relative {:.3e} of double precision's, the inputs within {:.3e} (|u| up to {:.3e}).",
            e.states, e.radius, e.radius_source, e.interval_relative, e.control_absolute, e.control_max
        ),
    });
    if let Some(c) = &cert {
        lines.push(format!("Certificate: {}", c.text));
        if single.is_some() {
            // The proof allows the sampler a relative 1e-12 of the exact formula (certify's
            // HOLD_SLACK); binary32 intervals differ from it by far more.
            lines.push("The certificate is of the sampler in double precision: it does not cover this single-precision code, whose intervals differ from double's by the relative error above.".to_string());
        }
    }
    let files = match req.lang {
        Lang::C => c::files(&plan, &req.prefix, req.precision, &lines),
        Lang::Rust => rust::files(&plan, &req.prefix, req.precision, &lines),
    };
    Ok(Generated { files, single })
}

/// The controller's line of the header: each input's law, the nominal parameters.
fn controller(p: &Problem) -> String {
    let m = &p.model;
    let laws: Vec<String> = m.inputs.iter().zip(&m.controller_src).map(|(u, k)| format!("{u} = `{}`", selftrig_expr::excerpt(k))).collect();
    let params: Vec<String> = m.parameters.iter().map(|q| format!("{} = {}", q.name, q.nominal)).collect();
    let at = if params.is_empty() { String::new() } else { format!(", at the nominal {}", params.join(", ")) };
    format!("Controller: {}{at}; states [{}].", laws.join(", "), m.states.join(", "))
}

/// What a certificate says of one strategy.
struct CertNote {
    radius: f64,
    text: String,
}

/// The claim and region a certificate (`certify --format json`) gives for `strategy`.
fn certificate(text: &str, scenario: &str, strategy: &str) -> Result<CertNote, String> {
    let doc: serde_json::Value = serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
    let key = |v: &serde_json::Value, k: &str| v.get(k).cloned().ok_or_else(|| format!("no key `{k}` (not the output of `selftrig certify --format json`)"));
    let name = key(&doc, "scenario")?;
    if name.as_str() != Some(scenario) {
        return Err(format!("it is of scenario {name}, not `{scenario}`"));
    }
    let radius = key(&doc, "radius")?.as_f64().filter(|r| r.is_finite() && *r > 0.0).ok_or("`radius` is not a positive number")?;
    let entries = key(&doc, "strategies")?;
    let entry = entries
        .as_array()
        .and_then(|a| a.iter().find(|e| e.get("name").and_then(|n| n.as_str()) == Some(strategy)))
        .ok_or_else(|| format!("no entry for strategy `{strategy}` in `strategies`"))?;
    let field = |k: &str| key(entry, k).map(|v| v.as_str().map_or_else(|| v.to_string(), str::to_string));
    let (claim, verdict, model, fraction) = (field("claim")?, field("verdict")?, field("model")?, field("proved_fraction")?);
    let text = format!("claim `{claim}` for every x_k with |x_k| <= {radius}: {verdict} (proved fraction {fraction}; model: {model}).");
    Ok(CertNote { radius, text: text.replace(['\n', '\r'], " ") })
}

/// The states of the single-precision measurement.
const SINGLE_STATES: usize = 20_000;

/// [`SingleError`] over the ball of radius `radius` (the certificate's), else of the largest
/// initial condition.
fn measure_single(p: &Problem, plan: &plan::Plan, radius: Option<f64>) -> SingleError {
    let largest = p.initial_conditions.iter().map(|x| eval::norm(x)).fold(0.0, f64::max);
    let (radius, radius_source) = match radius {
        Some(r) => (r, "the certificate's region"),
        None if largest > 0.0 && largest.is_finite() => (largest, "the largest initial condition"),
        None => (1.0, "no certificate nor initial condition away from 0"),
    };
    let mut e = SingleError { states: SINGLE_STATES, radius, radius_source, interval_relative: 0.0, control_absolute: 0.0, control_max: 0.0 };
    for x in crate::seeded::ball_points(plan.states.len(), SINGLE_STATES, radius, 1) {
        let xs: Vec<f32> = x.iter().map(|&v| v as f32).collect();
        if let (Some(h), Some(hs)) = (eval::interval::<f64>(plan, &x), eval::interval::<f32>(plan, &xs)) {
            if h.is_finite() && h > 0.0 {
                e.interval_relative = e.interval_relative.max(gap(f64::from(hs), h) / h);
            }
        }
        for (u, us) in eval::control::<f64>(plan, &x).into_iter().zip(eval::control::<f32>(plan, &xs)) {
            if u.is_finite() {
                e.control_absolute = e.control_absolute.max(gap(f64::from(us), u));
                e.control_max = e.control_max.max(u.abs());
            }
        }
    }
    e
}

/// `|a - b|`, infinite where `a` is not finite and `b` is (never a NaN that `max` skips).
fn gap(a: f64, b: f64) -> f64 {
    let d = (a - b).abs();
    if d.is_nan() {
        f64::INFINITY
    } else {
        d
    }
}
