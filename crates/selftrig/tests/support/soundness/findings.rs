//! The violations found: shrunk (the first few of each class), classified against the
//! classes certify is known to have, and described with their minimal scenario and witness.

use std::collections::BTreeMap;
use std::time::Instant;

use selftrig::certify::{certify, Verdict};
use selftrig::scenario::from_str;

use super::check::{check, Budget, Target, Violation, What};
use super::fuzz::{is_linear, options, Config};
use super::spec::{ClaimSpec, Spec};
use super::tally::Raw;

/// A finding: its class, whether the class is one of the known ones, and its account with the
/// (shrunk) scenario.
#[derive(Debug, Clone)]
pub struct Finding {
    pub class: &'static str,
    pub known: bool,
    pub seed: u64,
    pub shrunk: bool,
    pub toml: String,
    pub text: String,
}

/// The classes of violations certify is known to have, and the others.
pub const CLASSES: &[(&str, bool)] = &[
    ("plant or law undefined (NaN/inf) in the region", true),
    ("network quantization ignored", true),
    ("sampler = \"controller\" ignored", true),
    ("initial input before the first packet ignored", true),
    ("sign() at the origin with a relative rule", true),
    ("plant undefined in part of the region (domain terms)", true),
    ("integrator step-size failure where the field is unbounded", false),
    ("divergence within a hold", false),
    ("network (other keys)", false),
    ("unclassified", false),
];

/// The class of a violation of strategy `name` of `spec` (after shrinking, what is left is
/// needed).
pub fn classify(spec: &Spec, name: &str, v: &Violation) -> &'static str {
    let domain = ["^1.5", "sqrt(x", "ln(x", "asin(", "acos(", "1/("];
    let has = |pat: &str| spec.dynamics.iter().chain(&spec.law).flatten().any(|t| t.body.contains(pat));
    let relative = spec.strategies.iter().any(|s| s.name == name && matches!(s.claim(), Some(ClaimSpec::Relative(_))));
    let i = match v.what {
        What::NonFinite => 0,
        What::StepSize if domain.iter().any(|d| has(d)) => 5,
        What::StepSize => 6,
        What::Diverged => 7,
        What::Claim => match &spec.network {
            Some(n) if n.quant.is_some() => 1,
            Some(n) if n.controller == Some(true) => 2,
            Some(n) if n.initial_input.is_some() => 3,
            Some(_) => 8,
            None if relative && has("sign(") => 4,
            None if domain.iter().any(|d| has(d)) => 5,
            None => 9,
        },
    };
    CLASSES[i].0
}

/// Whether `class` is a known one.
pub fn known(class: &str) -> bool {
    CLASSES.iter().any(|(c, k)| *c == class && *k)
}

/// Whether the violation of `spec` still holds for strategy `name` (certify proves it and
/// the check finds one, trying `priority` first).
pub fn reproduces(spec: &Spec, name: &str, cfg: &Config, priority: &[f64]) -> Option<Violation> {
    let problem = from_str(&spec.toml(), "fuzz.toml").ok()?;
    let mut opts = options(&problem, spec.radius, cfg.max_boxes)?;
    opts.strategy = Some(name.to_string());
    let rep = certify(&problem, &opts).ok()?;
    if rep.strategies.first()?.verdict != Verdict::Proved {
        return None;
    }
    let claim = spec.strategies.iter().find(|s| s.name == name)?.claim()?;
    let named = problem.strategies.iter().find(|s| s.name == name)?;
    let target = Target { problem: &problem, strategy: named, claim, radius: spec.radius, linear: is_linear(spec) };
    check(&target, &Budget { priority: Some(priority.to_vec()), ..cfg.shrink_budget.clone() }).violation
}

/// Shrink (up to `cfg.shrink_per_class` per preliminary class, until `deadline`), classify
/// and describe the raw findings.
pub fn findings(raw: &[Raw], cfg: &Config, deadline: Instant) -> Vec<Finding> {
    let mut shrunk_per: BTreeMap<&'static str, usize> = BTreeMap::new();
    let mut out = Vec::new();
    for r in raw {
        let pre = classify(&r.spec, &r.strategy, &r.violation);
        let count = shrunk_per.entry(pre).or_insert(0);
        let (spec, v, steps) = if *count < cfg.shrink_per_class && Instant::now() < deadline {
            *count += 1;
            let prio = std::cell::RefCell::new(r.violation.x0.clone());
            let mut still = |s: &Spec| {
                let v = reproduces(s, &r.strategy, cfg, &prio.borrow());
                if let Some(v) = &v {
                    *prio.borrow_mut() = v.x0.clone();
                }
                v
            };
            let (s, v, k) = super::shrink::shrink(r.spec.clone(), &r.strategy, r.violation.clone(), deadline, &mut still);
            (s, v, Some(k))
        } else {
            (r.spec.clone(), r.violation.clone(), None)
        };
        let class = classify(&spec, &r.strategy, &v);
        out.push(describe(r, &spec, &v, steps, class));
    }
    out
}

fn describe(r: &Raw, spec: &Spec, v: &Violation, steps: Option<usize>, class: &'static str) -> Finding {
    let st = spec.strategies.iter().find(|s| s.name == r.strategy).map(|s| format!("{:?}", s.claim())).unwrap_or_default();
    let mut text = format!(
        "VIOLATION [{class}]{}: case seed {}, strategy `{}` (claim {st}) PROVED by certify on |x_k| <= {:?}\n",
        if known(class) { " (a known class)" } else { " (NOT a known class)" },
        r.seed,
        r.strategy,
        spec.radius
    );
    text += &format!("  what: {:?}, measured/allowed = {:e}", v.what, v.ratio);
    if let Some(c) = v.confirmed {
        text += &format!(" (at the tightest tolerances {c:e})");
    }
    if let Some(c) = v.closed_form {
        text += &format!(" (closed form {c:e})");
    }
    if let Some(reason) = &v.reason {
        text += &format!("; {reason}");
    }
    text += &format!("\n  run from x0 = {:?} with {} (network job {})\n", v.x0, v.combo, v.job);
    if let Some(h) = &v.hit {
        text += &format!(
            "  worst instant t = {:e} s in the hold of sample #{} (t_k = {:e} s): x_k = {:?}, deviation from {:?}, x(t) = {:?}, ratio {:e}\n",
            h.t, h.seq, h.t_k, h.x_k, h.x_ref, h.x_t, h.ratio
        );
    }
    text += &match steps {
        Some(k) => format!("  minimal scenario ({k} shrinking steps):\n"),
        None => "  scenario (not shrunk):\n".into(),
    };
    let toml = spec.toml();
    text += &toml;
    Finding { class, known: known(class), seed: r.seed, shrunk: steps.is_some(), toml, text }
}

/// The findings grouped by class, in the order of [`CLASSES`].
pub fn by_class(found: &[Finding]) -> Vec<(&'static str, Vec<&Finding>)> {
    CLASSES.iter().map(|(c, _)| (*c, found.iter().filter(|f| f.class == *c).collect::<Vec<_>>())).filter(|(_, v)| !v.is_empty()).collect()
}
