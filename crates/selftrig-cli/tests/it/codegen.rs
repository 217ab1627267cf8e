//! `selftrig codegen`: the generated C (gcc, `-std=c99 -Wall -Wextra -Werror -pedantic -O2`)
//! and Rust (a `no_std` crate built offline, warnings denied) run on random states and
//! compared with the library's own evaluation, for random scenarios (every function of the
//! expression language, every strategy kind with a formula or a table, one to four states)
//! and the built-in examples; the refusals and the files' headers.
//!
//! The tolerances, and why: `tests/support/codegen.rs`.

use crate::support::{self, bin, codegen::*, stderr, tmpdir};
use selftrig::codegen::plan::Plan;
use selftrig::codegen::{eval, Precision};
use selftrig::strategy::{SelfTrigger, Strategy};

/// The states per case in the test (the campaign, `crates/selftrig-cli/examples/codegen_campaign.rs`, runs
/// 100,000 and more).
const STATES: usize = 150;

#[test]
fn c_double_is_the_librarys_to_the_last_bit_on_random_scenarios() {
    let cases = random_cases(2026, "c");
    assert!(cases.len() >= 50, "{} cases", cases.len());
    let exe = build_c(&tmpdir("c-double"), &cases, Precision::Double);
    let ins = inputs(&cases, STATES, 7);
    let out = run(&exe, &ins, Precision::Double);
    let mut seen = Seen::default();
    let mut worst = 0;
    for (i, o) in ins.iter().zip(&out) {
        worst = worst.max(check_double(&cases[i.case], i, o, false));
        seen.note(&cases[i.case], i, o);
    }
    eprintln!("c double: {} states over {} cases; intervals through log1p/pow within {worst} ulps; {seen:?}", ins.len(), cases.len());
    assert!(seen.lookups > 0 && seen.fallbacks > 0 && seen.refused > 0 && seen.fired > 0 && seen.quiet > 0, "{seen:?}");
}

/// What the random states met: region-table lookups and fallbacks, refused functional
/// coefficients (NaN intervals), rules that fired and that did not.
#[derive(Debug, Default)]
struct Seen {
    lookups: usize,
    fallbacks: usize,
    refused: usize,
    fired: usize,
    quiet: usize,
}

impl Seen {
    fn note(&mut self, c: &Case, i: &Input, o: &(Vec<f64>, Option<bool>)) {
        match (&c.strategy().strategy, o.1) {
            (Strategy::SelfTriggered(SelfTrigger::RegionTable(t)), _) => match t.index().lookup(&i.x) {
                Some(_) => self.lookups += 1,
                None => self.fallbacks += 1,
            },
            (_, Some(true)) => self.fired += 1,
            (_, Some(false)) => self.quiet += 1,
            _ if o.0[c.nu()].is_nan() => self.refused += 1,
            _ => {}
        }
    }
}

#[test]
fn c_single_is_the_librarys_f32_evaluation() {
    let cases = random_cases(2027, "s");
    let exe = build_c(&tmpdir("c-single"), &cases, Precision::Single);
    let ins = inputs(&cases, STATES / 3, 8);
    let out = run(&exe, &ins, Precision::Single);
    for (i, o) in ins.iter().zip(&out) {
        let c = &cases[i.case];
        let plan = Plan::new(&c.problem, c.strategy()).unwrap();
        let (x, xk): (Vec<f32>, Vec<f32>) = (i.x.iter().map(|&v| v as f32).collect(), i.xk.iter().map(|&v| v as f32).collect());
        let mut want: Vec<f32> = eval::control(&plan, &x);
        want.extend(eval::interval(&plan, &x).or(eval::rule_value(&plan, &x, &xk)));
        for (j, (&w, &g)) in want.iter().zip(&o.0).enumerate() {
            let g = g as f32;
            let bound = if j == c.nu() && c.shape() == support::codegen::Shape::Sampler && interval_tol(c, false) != Tol::Bits { LOG1P_ULPS } else { 0 };
            assert!(ulps32(w, g) <= bound, "{} at x = {x:?}: value {j}: {w:e} vs {g:e}", c.label);
        }
    }
}

#[test]
fn rust_crate_builds_no_std_and_matches_the_library() {
    let mut cases = random_cases(2028, "r");
    cases.retain(|c| c.nx() <= 2);
    let dir = tmpdir("rust");
    let target = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("codegen-harness-target");
    let exe = build_rust(&dir, &cases, Precision::Double, &target);
    for c in &cases {
        let lib = std::fs::read_to_string(dir.join(&c.prefix).join("lib.rs")).unwrap();
        assert!(lib.contains("\n#![no_std]\n") && !lib.contains("std::"), "{}: not no_std", c.label);
        let toml = std::fs::read_to_string(dir.join(&c.prefix).join("Cargo.toml")).unwrap();
        assert!(toml.ends_with("[dependencies]\nlibm = \"0.2\"\n"), "{}: dependencies\n{toml}", c.label);
    }
    let ins = inputs(&cases, STATES, 9);
    let out = run(&exe, &ins, Precision::Double);
    for (i, o) in ins.iter().zip(&out) {
        check_double(&cases[i.case], i, o, true);
    }
}

/// The Rust crate in single precision builds without warnings and computes the library's
/// `f32` evaluation, within [`RUST_SINGLE`] of `1 + |value|` (`libm`'s float functions against
/// glibc's, and their propagation through the steps after them).
#[test]
fn rust_crate_in_single_precision_matches_the_f32_evaluation() {
    let mut cases = random_cases(2029, "q");
    cases.retain(|c| c.nx() == 2);
    let target = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("codegen-harness-target");
    let exe = build_rust(&tmpdir("rust-single"), &cases, Precision::Single, &target);
    let ins = inputs(&cases, STATES / 3, 13);
    let mut largest = 0.0_f64;
    for (i, o) in ins.iter().zip(run(&exe, &ins, Precision::Single)) {
        let c = &cases[i.case];
        let plan = Plan::new(&c.problem, c.strategy()).unwrap();
        let (x, xk): (Vec<f32>, Vec<f32>) = (i.x.iter().map(|&v| v as f32).collect(), i.xk.iter().map(|&v| v as f32).collect());
        let mut want: Vec<f32> = eval::control(&plan, &x);
        want.extend(eval::interval(&plan, &x).or(eval::rule_value(&plan, &x, &xk)));
        for (j, (&w, &g)) in want.iter().zip(&o.0).enumerate() {
            let (w, d) = (f64::from(w), (f64::from(w) - g).abs() / (1.0 + f64::from(w).abs()));
            assert!((w.is_nan() && g.is_nan()) || w == g || d <= RUST_SINGLE, "{} at x = {x:?}: value {j}: {w:e} vs {g:e}", c.label);
            if d.is_finite() {
                largest = largest.max(d);
            }
        }
    }
    eprintln!("rust single: {} states over {} cases, largest difference {largest:.2e} of 1 + |value|", ins.len(), cases.len());
}

/// The single-precision Rust crate's tolerance against the library's `f32` evaluation.
const RUST_SINGLE: f64 = 1e-6;

/// The built-in examples' strategies that have code, through the binary, in C and Rust.
#[test]
fn built_in_examples_through_the_binary() {
    let dir = tmpdir("examples");
    let list = support::ok(&["example".as_ref()]);
    let names: Vec<String> =
        String::from_utf8_lossy(&list.stdout).lines().filter(|l| l.starts_with("  ")).filter_map(|l| l.split_whitespace().next().map(str::to_string)).collect();
    assert!(names.iter().any(|n| n == "rigid-body"), "{names:?}");
    let mut cases = Vec::new();
    for name in &names {
        let file = support::example_file(&dir, name);
        let p = selftrig::scenario::load(&file).unwrap();
        for (i, s) in p.strategies.iter().enumerate() {
            let prefix = format!("{}_{i}", name.replace('-', "_"));
            let out = dir.join(&prefix);
            let o = bin().arg("codegen").arg(&file).args(["--strategy", &s.name, "--lang", "c", "--prefix", &prefix, "--out"]).arg(&out).output().unwrap();
            let refused = matches!(
                s.strategy,
                Strategy::Continuous | Strategy::ModelPrediction { .. } | Strategy::SelfTriggered(SelfTrigger::Isochronous(_) | SelfTrigger::IssGronwall(_))
            );
            assert_eq!(o.status.success(), !refused, "{name} `{}`: {}", s.name, stderr(&o));
            if !refused {
                cases.push(Case { label: format!("example {name}, strategy `{}`", s.name), problem: p.clone(), strategy: s.name.clone(), prefix });
            }
        }
    }
    let exe = build_c(&dir.join("build"), &cases, Precision::Double);
    let ins = inputs(&cases, 50, 10);
    for (i, o) in ins.iter().zip(run(&exe, &ins, Precision::Double)) {
        check_double(&cases[i.case], i, &o, false);
    }
}

/// `selftrig codegen FILE ARGS --out DIR` on the golden scenario of every kind.
fn codegen(dir: &std::path::Path, args: &[&str]) -> std::process::Output {
    bin().arg("codegen").arg(support::kinds_path()).args(args).arg("--out").arg(dir).output().unwrap()
}

#[test]
fn kinds_that_need_the_model_online_are_refused_and_nothing_is_written() {
    let dir = tmpdir("refused");
    let path = support::kinds_path().display().to_string();
    let cases = [
        ("continuous", "strategy `continuous` (kind continuous) has no code for the processor: it recomputes u = kappa(x(t)) at every instant: there is no sampler"),
        ("prediction", "strategy `prediction` (kind model-prediction) has no code for the processor: it needs the plant's model online: it integrates the nominal model from every sample to predict the event"),
        ("isochronous", "strategy `isochronous` (kind isochronous) has no code for the processor: it needs the plant's model online: it evaluates Lie derivatives of the homogenised nominal loop at every sample"),
        ("iss", "strategy `iss` (kind iss-gronwall) has no code for the processor: it needs the plant's model online: it evaluates the nominal vector field f_n(x_k, kappa(x_k)) at every sample"),
    ];
    for (name, why) in cases {
        let out = dir.join(name);
        let o = codegen(&out, &["--strategy", name, "--lang", "c"]);
        assert_eq!(o.status.code(), Some(1), "{name}");
        assert_eq!(stderr(&o), format!("error: {path}: {why}\n"), "{name}");
        assert!(!out.exists(), "{name}: {} was made", out.display());
    }
    let o = codegen(&dir.join("none"), &["--strategy", "robustt", "--lang", "rust"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).starts_with(&format!("error: {path}: no strategy named `robustt`; the scenario has `continuous`, `periodic 50 ms`, ")),
        "{}",
        stderr(&o)
    );
    let o = codegen(&dir.join("none"), &["--strategy", "robust", "--lang", "c", "--prefix", "9lives"]);
    assert_eq!(
        (o.status.code(), stderr(&o)),
        (Some(1), format!("error: {path}: --prefix `9lives` is not a name: letters, digits and `_`, not starting with a digit\n"))
    );
    assert!(!dir.join("none").exists());
}

/// A certificate as `certify --format json` writes it (the keys codegen reads).
fn certificate(scenario: &str, strategy: &str) -> String {
    format!(
        "{{\"scenario\": \"{scenario}\", \"radius\": 1.5, \"strategies\": [{{\"name\": \"{strategy}\", \"kind\": \"robust\", \"claim\": \"|x_k - x| <= 1 on every hold\", \"model\": \"the loop without a network\", \"verdict\": \"proved\", \"proved_fraction\": 1.0}}], \"skipped\": []}}"
    )
}

#[test]
fn headers_name_the_scenario_strategy_version_fingerprint_and_certificate() {
    let dir = tmpdir("header");
    let cert = dir.join("cert.json");
    std::fs::write(&cert, certificate("golden-kinds", "robust")).unwrap();
    let fingerprint = selftrig::scenario::load(&support::kinds_path()).unwrap().fingerprint();
    for (lang, files) in [("c", vec!["ctl.h", "ctl.c"]), ("rust", vec!["Cargo.toml", "lib.rs"])] {
        let out = dir.join(lang);
        let o = codegen(&out, &["--strategy", "robust", "--lang", lang, "--prefix", "ctl", "--certificate", cert.to_str().unwrap()]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert_eq!(support::listing(&out), {
            let mut f = files.clone();
            f.sort();
            f.iter().map(|s| s.to_string()).collect::<Vec<_>>()
        });
        for f in files {
            let text = std::fs::read_to_string(out.join(f)).unwrap();
            let head: String = text.lines().take(8).collect::<Vec<_>>().join("\n");
            for want in [
                format!("Generated by selftrig {}", env!("CARGO_PKG_VERSION")),
                format!("Scenario `golden-kinds`, fingerprint {fingerprint}."),
                "Strategy `robust` (kind robust): Theorem 1, nu = [0.3, 5.0, 4.0, 0.1]".to_string(),
                "Controller: u = `-2*p - 1.5*v - p^3/6`, at the nominal a = 1; states [p, v].".to_string(),
                "Certificate: claim `|x_k - x| <= 1 on every hold` for every x_k with |x_k| <= 1.5: proved (proved fraction 1.0; model: the loop without a network).".to_string(),
            ] {
                assert!(head.contains(&want), "{lang} {f}: no `{want}` in\n{head}");
            }
        }
    }
    // In single precision the header says the certificate does not cover the code.
    let out = dir.join("single");
    let o = codegen(&out, &["--strategy", "robust", "--lang", "c", "--precision", "single", "--certificate", cert.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let head = std::fs::read_to_string(out.join("st.h")).unwrap();
    assert!(head.contains("The certificate is of the sampler in double precision: it does not cover this single-precision code"), "{head}");
    // Another scenario's certificate, or one without the strategy, is refused.
    std::fs::write(&cert, certificate("rigid-body", "robust")).unwrap();
    let o = codegen(&dir.join("bad"), &["--strategy", "robust", "--lang", "c", "--certificate", cert.to_str().unwrap()]);
    let path = support::kinds_path().display().to_string();
    assert_eq!(stderr(&o), format!("error: {path}: certificate {}: it is of scenario \"rigid-body\", not `golden-kinds`\n", cert.display()));
    std::fs::write(&cert, certificate("golden-kinds", "other")).unwrap();
    let o = codegen(&dir.join("bad"), &["--strategy", "robust", "--lang", "c", "--certificate", cert.to_str().unwrap()]);
    assert_eq!(stderr(&o), format!("error: {path}: certificate {}: no entry for strategy `robust` in `strategies`\n", cert.display()));
    assert!(!dir.join("bad").exists());
}

#[test]
fn single_precision_reports_its_measured_error() {
    let dir = tmpdir("single");
    let o = codegen(&dir, &["--strategy", "robust", "--lang", "c", "--precision", "single"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let line = text.lines().nth(1).unwrap_or_default();
    assert!(
        line.starts_with(
            "single precision, measured (not proved) at 20000 random states of |x| <= 1 (the largest initial condition): interval within a relative "
        ),
        "{text}"
    );
    // The figure: a float's rounding of r, of the formula's three operations and of log1p,
    // a few units of 2^-24 = 6e-8.
    let rel: f64 = line.split("relative ").nth(1).and_then(|s| s.split(' ').next()).and_then(|s| s.parse().ok()).unwrap();
    assert!(rel > 0.0 && rel < 1e-6, "{rel}");
    let c = std::fs::read_to_string(dir.join("st.c")).unwrap();
    assert!(c.contains("float st_next_interval(const float x[ST_NX])") && c.contains("log1pf(") && !c.contains("const double"), "{c}");
}

/// A plant without inputs (a sampler of an autonomous system): ISO C has no array of size 0,
/// so `u` is a pointer; both languages build and compute the interval.
#[test]
fn a_plant_without_inputs_builds_in_both_languages() {
    let text = "name = \"free\"\n[model]\nstates = [\"x\", \"y\"]\ninputs = []\ndynamics = [\"y\", \"-x\"]\n[controller]\nlaw = []\n\
        [simulation]\nhorizon = 1.0\n[initial_conditions]\npoints = [[1.0, 0.0]]\n\
        [[strategy]]\nname = \"robust\"\nkind = \"robust\"\nnu = [0.3, 2.0, 4.0, 0.1]\n";
    let cases = cases_of(text, "no inputs", "free");
    let dir = tmpdir("no-inputs");
    let ins = inputs(&cases, 20, 11);
    let c = build_c(&dir.join("c"), &cases, Precision::Double);
    let target = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("codegen-harness-target");
    let r = build_rust(&dir.join("rust"), &cases, Precision::Double, &target);
    for exe in [c, r] {
        for (i, o) in ins.iter().zip(run(&exe, &ins, Precision::Double)) {
            assert_eq!(o.0.len(), 1);
            check_double(&cases[i.case], i, &o, exe.ends_with("debug/harness"));
        }
    }
}
