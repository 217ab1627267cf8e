//! `[sweep]` in scenario files: the cases of lists, grids, their product and seeded samples
//! (values and order against values computed here independently), every refusal with its
//! key and line:col, the warning for values outside a parameter's range, the limits (refused
//! from the counts alone, fast), and what `selftrig check` says.

use crate::support;
use selftrig::scenario::{Warning, MAX_SWEEP_CASES};
use std::path::Path;
use std::time::{Duration, Instant};
use support::{problem, refusal};

/// Three parameters, in the model's (name) order: `eta` (range [0.5, 2], actual 1.2), `k`
/// (range [0.5, 2.5]) and `w` (time-varying).
const BASE: &str = r#"name = "t"
[model]
states = ["x", "y"]
inputs = ["u"]
dynamics = ["y", "eta*u - k*x + w"]
[model.parameters.k]
nominal = 1.0
range = [0.5, 2.5]
[model.parameters.eta]
nominal = 1.0
actual = 1.2
range = [0.5, 2.0]
[model.parameters.w]
nominal = 0.0
range = [-0.1, 0.1]
time_varying = true
[controller]
law = ["-x - 2*y"]
[simulation]
horizon = 1.0
[initial_conditions]
points = [[1.0, 0.0]]
[[strategy]]
kind = "continuous"
"#;

/// The base scenario with `[sweep]` holding `body`.
fn with_sweep(body: &str) -> String {
    format!("{BASE}[sweep]\n{body}\n")
}

/// 1-based line and column of the first `needle` after `[sweep]`.
fn at(text: &str, needle: &str) -> (usize, usize) {
    let start = text.find("[sweep]").expect("[sweep]");
    let i = start + text[start..].find(needle).expect(needle);
    let before = &text[..i];
    (before.matches('\n').count() + 1, before.rsplit('\n').next().unwrap().chars().count() + 1)
}

/// The error of `body` names `key`, points at `needle` and says `says`.
fn refused(body: &str, key: &str, needle: &str, says: &[&str]) {
    let text = with_sweep(body);
    let e = refusal(&text);
    assert_eq!(e.key, key, "{body}: {e}");
    assert_eq!(e.position, Some(at(&text, needle)), "{body}: {e}");
    for s in says {
        assert!(e.message.contains(s), "{body}: `{s}` not in: {e}");
    }
}

// ------------------------------------------------------------------- cases

#[test]
fn without_sweep_there_is_one_case_the_actual_values() {
    let p = problem(BASE);
    assert!(p.sweep.cases.is_empty() && p.sweep.parameters.is_empty());
    assert_eq!(p.cases(), 1);
    assert_eq!(p.actual_of(0), vec![1.2, 1.0, 0.0]);
    assert!(p.case_values(0).is_empty());
    assert!(p.sweep_summary().is_none());
    assert!(!selftrig::report::describe(&p, Path::new("t.toml")).contains("sweep"));
}

#[test]
fn a_list_gives_its_values_in_order() {
    let p = problem(&with_sweep("eta = [0.8, 1.0, 1.2, 1]"));
    assert_eq!(p.model.parameters[p.sweep.parameters[0]].name, "eta");
    assert_eq!(p.sweep.parameters, vec![0]);
    assert_eq!(p.sweep.cases, vec![vec![0.8], vec![1.0], vec![1.2], vec![1.0]]);
    assert_eq!((p.cases(), p.jobs()), (4, 4));
    assert!(p.warnings.is_empty(), "{:?}", p.warnings);
}

#[test]
fn a_grid_has_evenly_spaced_values_ends_included() {
    let p = problem(&with_sweep("k = { from = 0.5, to = 2.0, count = 4 }"));
    assert_eq!(p.sweep.parameters, vec![1]);
    assert_eq!(p.sweep.cases, vec![vec![0.5], vec![1.0], vec![1.5], vec![2.0]]);
    // Values that are not exact in binary: within one rounding of 0.1 + 0.1 i; the last is
    // `to` itself.
    let p = problem(&with_sweep("k = { from = 0.1, to = 0.7, count = 7 }"));
    assert_eq!(p.sweep.cases.len(), 7);
    for (i, c) in p.sweep.cases.iter().enumerate() {
        let exact = 0.1 + 0.1 * i as f64;
        assert!((c[0] - exact).abs() <= 2e-16 * exact.max(1.0), "value {i}: {} vs {exact}", c[0]);
    }
    assert_eq!(p.sweep.cases[6], vec![0.7]);
    // `from` and `to` default to the parameter's range [0.5, 2.5].
    assert_eq!(problem(&with_sweep("k = { count = 3 }")).sweep.cases, vec![vec![0.5], vec![1.5], vec![2.5]]);
    assert_eq!(problem(&with_sweep("k = { to = 1.5, count = 2 }")).sweep.cases, vec![vec![0.5], vec![1.5]]);
    // One value is `from`; `from = to` repeats it.
    assert_eq!(problem(&with_sweep("k = { from = 0.7, to = 2.0, count = 1 }")).sweep.cases, vec![vec![0.7]]);
    assert_eq!(problem(&with_sweep("k = { from = 1, to = 1, count = 3 }")).sweep.cases, vec![vec![1.0]; 3]);
}

#[test]
fn a_product_is_in_the_models_order_first_axis_slowest() {
    // `k` is written first, but `eta` comes first among the model's parameters.
    let p = problem(&with_sweep("k = { from = 0.5, to = 2.0, count = 4 }\neta = [0.8, 1.2]"));
    assert_eq!(p.sweep.parameters, vec![0, 1]);
    let mut expected = Vec::new();
    for eta in [0.8, 1.2] {
        for k in [0.5, 1.0, 1.5, 2.0] {
            expected.push(vec![eta, k]);
        }
    }
    assert_eq!(p.sweep.cases, expected);
    assert_eq!((p.cases(), p.jobs()), (8, 8));
    // Each case's plant values: the swept ones replaced, `w` at its actual value.
    assert_eq!(p.actual_of(5), vec![1.2, 1.0, 0.0]);
    assert_eq!(p.case_values(5), vec![("eta".to_string(), 1.2), ("k".to_string(), 1.0)]);
    assert_eq!(p.actual_of(0), vec![0.8, 0.5, 0.0]);
    // The simulator of a case uses its values: the closed loop x'' = -eta(x + 2x') - kx of
    // case 0 and of case 7 differ.
    let (a0, a7) = (p.actual_of(0), p.actual_of(7));
    let run = |a: &[f64]| p.simulator_with(a).run(&p.strategies[0].strategy, &p.initial_conditions[0], &mut selftrig::sim::Quiet).cost;
    assert_ne!(run(&a0), run(&a7));
    assert_eq!(run(&p.actual_of(7)), run(&[1.2, 2.0, 0.0]));
}

/// SplitMix64, written out here as the reference of the samples.
fn splitmix(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / 9_007_199_254_740_992.0
}

#[test]
fn samples_are_seeded_uniform_in_the_box() {
    let body = "samples = 100\nseed = 7\neta = { from = 0.6, to = 1.5 }\nk = {}";
    let p = problem(&with_sweep(body));
    assert_eq!(p.sweep.parameters, vec![0, 1]);
    assert_eq!(p.sweep.cases.len(), 100);
    for c in &p.sweep.cases {
        assert!((0.6..1.5).contains(&c[0]) && (0.5..2.5).contains(&c[1]), "{c:?} outside the box");
    }
    // Case by case, axis by axis in the model's order: from + (to - from) u.
    let mut s = 7u64;
    for c in &p.sweep.cases {
        let eta = 0.6 + (1.5 - 0.6) * splitmix(&mut s);
        let k = 0.5 + (2.5 - 0.5) * splitmix(&mut s);
        assert_eq!(c, &vec![eta, k]);
    }
    // The same seed gives the same cases, another seed others; no seed is seed 0.
    assert_eq!(problem(&with_sweep(body)).sweep, p.sweep);
    assert_ne!(problem(&with_sweep(&body.replace("seed = 7", "seed = 8"))).sweep.cases, p.sweep.cases);
    let unseeded = problem(&with_sweep(&body.replace("seed = 7\n", "")));
    assert_eq!(unseeded.sweep, problem(&with_sweep(&body.replace("seed = 7", "seed = 0"))).sweep);
    assert_ne!(unseeded.sweep.cases, p.sweep.cases);
    // The spread is that of uniform numbers: the mean of 100 draws of eta is within 4
    // standard deviations (0.9 / sqrt(12 * 100) = 0.026) of 1.05.
    let mean = p.sweep.cases.iter().map(|c| c[0]).sum::<f64>() / 100.0;
    assert!((mean - 1.05).abs() < 4.0 * 0.026, "mean {mean}");
}

// ------------------------------------------------------------------- refusals

#[test]
fn an_axis_must_be_a_parameter_that_does_not_vary_in_time() {
    refused("zeta = [1.0]", "sweep.zeta", "zeta", &["not a parameter", "eta, k, w"]);
    refused("eta = [1.0]\nw = [0.0]", "sweep.w", "w =", &["time_varying = true", "constant", "verify"]);
    let none = BASE.replace("dynamics = [\"y\", \"eta*u - k*x + w\"]", "dynamics = [\"y\", \"u\"]");
    let none = none[..none.find("[model.parameters.k]").unwrap()].to_string() + &none[none.find("[controller]").unwrap()..];
    let text = format!("{none}[sweep]\neta = [1.0]\n");
    let e = refusal(&text);
    assert_eq!((e.key.as_str(), e.position), ("sweep.eta", Some(at(&text, "eta ="))), "{e}");
    assert!(e.message.contains("the model has no parameters"), "{e}");
}

#[test]
fn lists_need_finite_numbers() {
    refused("eta = []", "sweep.eta", "[]", &["empty list"]);
    refused("eta = [1.0, nan]", "sweep.eta[1]", "nan", &["finite"]);
    refused("eta = [inf]", "sweep.eta[0]", "inf", &["finite"]);
    refused("eta = [1.0, \"a\"]", "sweep.eta[1]", "\"a\"", &["expected a number, got a string"]);
    refused("eta = [[1.0]]", "sweep.eta[0]", "[1.0]", &["expected a number, got a list"]);
}

#[test]
fn grids_need_a_count_of_at_least_one_and_finite_ordered_ends() {
    refused("k = { count = 0 }", "sweep.k.count", "0 }", &["at least 1"]);
    refused("k = { count = 2.5 }", "sweep.k.count", "2.5", &["integer"]);
    refused("k = { from = 1.0 }", "sweep.k", "{ from", &["needs `count`", "samples"]);
    refused("k = { from = 2.0, to = 1.0, count = 2 }", "sweep.k.from", "2.0", &["from = 2 is above to = 1"]);
    refused("k = { from = 3.0, count = 2 }", "sweep.k.from", "3.0", &["from = 3 is above to = 2.5 (the top of the parameter's range)"]);
    refused("k = { from = -inf, count = 2 }", "sweep.k.from", "-inf", &["finite"]);
    refused("k = { to = nan, count = 2 }", "sweep.k.to", "nan", &["finite"]);
    refused("k = { from = \"a\", count = 2 }", "sweep.k.from", "\"a\"", &["expected a number, got a string"]);
    refused("k = { from = -1e308, to = 1e308, count = 2 }", "sweep.k.to", "1e308, count", &["to - from = 1e308 - (-1e308) overflows"]);
    refused("k = { from = 1.0, cout = 3 }", "sweep.k.cout", "cout", &["unknown key `cout`", "`from`, `to` and `count`"]);
}

#[test]
fn values_of_the_wrong_type_say_what_is_expected() {
    let expected = ["a list of numbers", "a table with `from`, `to` and `count`"];
    refused("eta = \"fast\"", "sweep.eta", "\"fast\"", &[&expected[..], &["got a string"]].concat());
    refused("eta = 1.0", "sweep.eta", "1.0", &["got a number", "`[x]`"]);
    refused("eta = true", "sweep.eta", "true", &["got a boolean"]);
    // A date is refused by the TOML reader itself, at its line and column.
    let text = with_sweep("eta = 1979-05-27");
    assert_eq!(refusal(&text).position, Some(at(&text, "1979")));
}

#[test]
fn samples_take_ranges_only() {
    refused("samples = 5\nk = { count = 3 }", "sweep.k.count", "count", &["does not apply with `samples`"]);
    refused("samples = 5\neta = [1.0]", "sweep.eta", "[1.0]", &["cannot be sampled", "from` and `to`"]);
    refused("samples = 5\neta = { from = 1.0, step = 0.1 }", "sweep.eta.step", "step", &["unknown key `step`", "with `samples`"]);
    refused("samples = 0\neta = {}", "sweep.samples", "0", &["at least 1"]);
    refused("samples = 2.5\neta = {}", "sweep.samples", "2.5", &["integer"]);
    refused("samples = 5\nseed = -1\neta = {}", "sweep.seed", "-1", &["at least 0"]);
    refused("samples = 5", "sweep.samples", "5", &["names no parameter"]);
    refused("seed = 3", "sweep.seed", "3", &["names no parameter"]);
    refused("seed = 3\neta = [1.0]", "sweep.seed", "3", &["only with `samples`"]);
}

#[test]
fn an_empty_sweep_is_refused() {
    let text = with_sweep("");
    let e = refusal(&text);
    assert_eq!(e.key, "sweep", "{e}");
    assert_eq!(e.position.map(|p| p.0), Some(at(&text, "[sweep]").0), "{e}");
    assert!(e.message.contains("names no parameter"), "{e}");
}

#[test]
fn parameters_named_samples_or_seed_cannot_be_swept() {
    for name in ["samples", "seed"] {
        let base = BASE.replace("[model.parameters.k]", &format!("[model.parameters.{name}]")).replace("k*x", &format!("{name}*x"));
        problem(&base);
        let text = format!("{base}[sweep]\n{name} = [1.0, 2.0]\n");
        let e = refusal(&text);
        assert_eq!((e.key.as_str(), e.position), (format!("sweep.{name}").as_str(), Some(at(&text, "[1.0"))), "{e}");
        assert!(e.message.contains(&format!("a parameter named `{name}` cannot be swept")), "{e}");
    }
}

// ------------------------------------------------------------------- limits

#[test]
fn too_many_cases_are_refused_from_the_counts_fast() {
    // (body, key, the text just before the value the error points at)
    for (body, key, before) in [
        ("eta = { count = 10000 }\nk = { count = 1000 }", "sweep.k.count", "k = { count = "),
        ("eta = { count = 9223372036854775807 }\nk = { count = 2 }", "sweep.eta.count", "eta = { count = "),
        ("samples = 10000000\neta = {}", "sweep.samples", "samples = "),
    ] {
        let text = with_sweep(body);
        let t = Instant::now();
        let e = refusal(&text);
        assert!(t.elapsed() < Duration::from_millis(500), "{body}: {:?}", t.elapsed());
        assert!(e.message.contains(&format!("more than the limit of {MAX_SWEEP_CASES}")), "{e}");
        let (l, c) = at(&text, before);
        assert_eq!((e.key.as_str(), e.position), (key, Some((l, c + before.len()))), "{e}");
    }
    let e = refusal(&with_sweep("eta = { count = 10000 }\nk = { count = 1000 }"));
    assert!(e.message.contains("eta: 10000 x k: 1000") && e.message.contains("10000000 cases"), "{e}");
    // The limit itself is accepted (1000 x 1000 cases).
    let p = problem(&with_sweep("eta = { count = 1000 }\nk = { count = 1000 }"));
    assert_eq!(p.sweep.cases.len(), MAX_SWEEP_CASES);
    assert_eq!(p.sweep.cases[1000], vec![0.5 + 1.5 / 999.0, 0.5]);
    assert!(refusal(&with_sweep("eta = { count = 1000 }\nk = { count = 1001 }")).message.contains("1001000 cases"));
}

#[test]
fn cases_times_initial_conditions_stay_within_the_initial_condition_limit() {
    let ics = BASE.replace("points = [[1.0, 0.0]]", "sphere = { radius = 1.0, count = 1000 }");
    let text = format!("{ics}[sweep]\neta = {{ count = 2000 }}\n");
    let e = refusal(&text);
    assert_eq!((e.key.as_str(), e.position), ("sweep", Some((at(&text, "[sweep]").0, 1))), "{e}");
    for s in ["2000 parameter cases x 1000 initial conditions = 2000000 runs", "limit of 1000000", "max_count = N", "10000000"] {
        assert!(e.message.contains(s), "`{s}` not in: {e}");
    }
    // Raised, it is accepted.
    let raised = text.replace("[initial_conditions]\n", "[initial_conditions]\nmax_count = 2000000\n");
    assert_eq!(problem(&raised).jobs(), 2_000_000);
    // At the largest limit the message says it cannot be raised; with samples it names them.
    let top = ics.replace("[initial_conditions]\n", "[initial_conditions]\nmax_count = 10000000\n").replace("count = 1000 }", "count = 100000 }");
    let text = format!("{top}[sweep]\nsamples = 101\neta = {{}}\n");
    let e = refusal(&text);
    assert_eq!((e.key.as_str(), e.position), ("sweep.samples", Some(at(&text, "101"))), "{e}");
    assert!(e.message.contains("10100000 runs") && e.message.contains("at its largest"), "{e}");
}

// ------------------------------------------------------------------- warning and check

#[test]
fn values_outside_the_range_warn_naming_the_parameter_value_and_range() {
    let text = with_sweep("eta = [1.0, 0.4, 2.5, 3.0]");
    let p = problem(&text);
    assert_eq!(p.sweep.cases.len(), 4);
    assert_eq!(p.warnings.len(), 1, "{:?}", p.warnings);
    let Warning::SweepOutsideRange { key, parameter, value, range, others, position, .. } = &p.warnings[0] else { panic!("{:?}", p.warnings[0]) };
    assert_eq!((key.as_str(), parameter.as_str(), *value, *range, *others), ("sweep.eta[1]", "eta", 0.4, [0.5, 2.0], 2));
    assert_eq!(*position, Some(at(&text, "0.4")));
    let (l, c) = at(&text, "0.4");
    let shown = p.warnings[0].to_string();
    assert!(
        shown.starts_with(&format!(
            "t.toml:{l}:{c}: `sweep.eta[1]` = 0.4 is outside the range [0.5, 2] of the parameter `eta` (and 2 more values of this axis)"
        )),
        "{shown}"
    );
    // A grid's `from`, a sample's `to`; a grid of one value does not reach `to`.
    let p = problem(&with_sweep("k = { from = 0.1, count = 3 }"));
    assert!(
        matches!(&p.warnings[..], [Warning::SweepOutsideRange { key, value, others: 0, .. }] if key == "sweep.k.from" && *value == 0.1),
        "{:?}",
        p.warnings
    );
    let p = problem(&with_sweep("samples = 3\nk = { to = 3.0 }"));
    assert!(matches!(&p.warnings[..], [Warning::SweepOutsideRange { key, value, .. }] if key == "sweep.k.to" && *value == 3.0), "{:?}", p.warnings);
    assert!(problem(&with_sweep("k = { from = 1.0, to = 9.0, count = 1 }")).warnings.is_empty());
    // Huge values are written in scientific notation.
    let p = problem(&with_sweep("k = { from = 1e300, to = 1e301, count = 3 }"));
    assert!(
        p.warnings[0].to_string().contains("`sweep.k.from` = 1e300 is outside the range [0.5, 2.5] of the parameter `k` (and 1 more value"),
        "{}",
        p.warnings[0]
    );
    assert!(problem(&with_sweep("eta = [0.5, 2.0]\nk = {count = 5}")).warnings.is_empty());
}

#[test]
fn check_says_the_sweep() {
    let says = |body: &str| {
        let p = problem(&with_sweep(body));
        let d = selftrig::report::describe(&p, Path::new("t.toml"));
        d.lines().find(|l| l.trim_start().starts_with("sweep:")).unwrap_or_else(|| panic!("no sweep line in:\n{d}")).trim().to_string()
    };
    assert_eq!(says("eta = [0.8, 1.0, 1.2]\nk = { from = 0.5, to = 2.0, count = 4 }"), "sweep: 12 cases (eta: 3 values, k: 4 values)");
    assert_eq!(says("k = { count = 1 }"), "sweep: 1 case (k: 1 value)");
    assert_eq!(says("samples = 100\nseed = 7\nk = {}\neta = { from = 0.6 }"), "sweep: 100 seeded samples (seed 7) of eta, k");
    assert_eq!(says("samples = 1\neta = {}"), "sweep: 1 seeded sample (seed 0) of eta");
}
