//! Scenario files whose meaning was ambiguous or whose size was unbounded: names that clash
//! with derived names, mixed `nu` vectors, Unicode names, huge counts and expressions. Each
//! is refused with a message naming the key and the line (or, for Unicode names, works
//! through to every output).

use crate::support;
use selftrig::scenario::{from_str, ScenarioError, DEFAULT_MAX_INITIAL_CONDITIONS, MAX_INITIAL_CONDITIONS, MAX_PARAMETERS, MAX_STRATEGIES};
use support::{problem, refusal};

const BASE: &str = r#"name = "t"
[model]
states = ["x", "y"]
inputs = ["u"]
dynamics = ["y", "u"]
[model.parameters.a]
nominal = 1.0
[controller]
law = ["-x - 2*y"]
[simulation]
horizon = 1.0
[initial_conditions]
points = [[1.0, 0.0]]
"#;

fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).expect(needle) + 1
}

// ------------------------------------------------------------------- derived names

#[test]
fn a_state_named_like_a_sampled_state_is_refused_in_gamma() {
    // `x_k` would silently be the state x_k, not x at the last sample.
    let text = BASE
        .replace(r#"states = ["x", "y"]"#, r#"states = ["x", "x_k"]"#)
        .replace(r#"dynamics = ["y", "u"]"#, r#"dynamics = ["x_k", "u"]"#)
        .replace("-x - 2*y", "-x - 2*x_k")
        + "[[strategy]]\nkind = \"event\"\nrule = \"custom\"\ngamma = \"(x - x_k)^2 - 0.01\"\n";
    let e = refusal(&text);
    assert_eq!(e.key, "strategy[0].gamma", "{e}");
    assert_eq!(e.position.map(|p| p.0), Some(line_of(&text, "gamma =")));
    assert!(e.message.contains("a state is named `x_k`") && e.message.contains("the state `x` at the last sample"), "{e}");
    // Without a custom rule the names are harmless and accepted.
    let plain = text.replace("kind = \"event\"\nrule = \"custom\"\ngamma = \"(x - x_k)^2 - 0.01\"\n", "kind = \"continuous\"\n");
    problem(&plain);
}

#[test]
fn a_parameter_named_like_a_sampled_state_is_refused_in_gamma() {
    let text = BASE.replace("[model.parameters.a]", "[model.parameters.y_k]")
        + "[[strategy]]\nkind = \"model-prediction\"\nrule = \"custom\"\ngamma = \"abs(y - y_k) - 0.1\"\n";
    let e = refusal(&text);
    assert_eq!(e.key, "strategy[0].gamma", "{e}");
    assert!(e.message.contains("a parameter is named `y_k`"), "{e}");
}

#[test]
fn a_parameter_named_r_is_still_refused_in_functional_nu() {
    let text = BASE.replace("[model.parameters.a]", "[model.parameters.r]") + "[[strategy]]\nkind = \"robust\"\nnu = [\"1\", \"1\", \"r\", \"1\"]\n";
    let e = refusal(&text);
    assert_eq!(e.key, "strategy[0].nu");
    assert!(e.message.contains("named `r`"), "{e}");
}

#[test]
fn function_and_constant_names_are_refused_everywhere() {
    for (from, to, key) in [
        (r#"states = ["x", "y"]"#, r#"states = ["x", "pi"]"#, "model.states[1]"),
        (r#"inputs = ["u"]"#, r#"inputs = ["exp"]"#, "model.inputs[0]"),
        ("[model.parameters.a]", "[model.parameters.log]", "model.parameters.log"),
    ] {
        let e = refusal(&(BASE.replace(from, to) + "[[strategy]]\nkind = \"continuous\"\n"));
        assert_eq!(e.key, key, "{e}");
        assert!(e.message.contains("function or constant name"), "{e}");
    }
}

// ------------------------------------------------------------------- mixed nu

#[test]
fn mixed_nu_vectors_are_refused() {
    // The issue's vector: with one string, 10.0 silently became nu2(r) = 10, not 10 |x_k|.
    let text = BASE.to_string() + "[[strategy]]\nkind = \"robust\"\nnu = [0.42, \"61.1945\", 10.0, 1e-6]\n";
    let e = refusal(&text);
    assert_eq!(e.key, "strategy[0].nu");
    assert_eq!(e.position.map(|p| p.0), Some(line_of(&text, "nu =")));
    for part in ["nu0 = 0.42, nu2 = 10.0, nu3 = 1e-6", "nu1 = \"61.1945\"", "\"10*r\""] {
        assert!(e.message.contains(part), "{part} in {e}");
    }
    // All numbers and all strings are the two accepted forms.
    for nu in [r#"[0.42, 61.1945, 10.0, 1e-6]"#, r#"["0.42", "61.1945", "10*r", "1e-6"]"#] {
        problem(&format!("{BASE}[[strategy]]\nkind = \"robust\"\nnu = {nu}\n"));
    }
}

// ------------------------------------------------------------------- Unicode names

#[test]
fn unicode_names_work_through_every_output() {
    let text = BASE
        .replace(r#"states = ["x", "y"]"#, r#"states = ["θ", "ω"]"#)
        .replace(r#"dynamics = ["y", "u"]"#, r#"dynamics = ["ω", "-sin(θ) + u"]"#)
        .replace("-x - 2*y", "-θ - 2*ω")
        .replace("[model.parameters.a]", "[model.parameters.\"α\"]  # TOML quotes keys that are not ASCII")
        + "[[strategy]]\nname = \"ωθ\"\nkind = \"event\"\nrule = \"custom\"\ngamma = \"(θ - θ_k)^2 + (ω - ω_k)^2 - 0.01*α\"\n";
    let p = problem(&text);
    assert_eq!(p.model.states, ["θ", "ω"]);
    let opts = selftrig::batch::BatchOptions { threads: Some(1), record_samples: true, grid: Some(0.5), cancel: None };
    let runs = selftrig::batch::run_all(&p, &opts, &|_| ()).unwrap();
    assert!(runs[0].runs[0].status.is_ok(), "{:?}", runs[0].runs[0].status);
    // The describe text (check), the JSON and the CSV files carry the names.
    let json = serde_json::to_string(&selftrig::report::json_document(&p.name, &runs)).unwrap();
    assert!(json.contains("ωθ"), "{json}");
    let csv = selftrig::report::samples_csv(&runs[0].samples[0], &p.model.states);
    let header = csv.lines().next().unwrap();
    assert!(header.contains("θ") && header.contains("ω"), "{header}");
    let csv = selftrig::report::runs_csv(&runs, &p.model.states);
    assert!(csv.lines().next().unwrap().contains("θ"), "{csv}");
    let described = selftrig::report::describe(&p, std::path::Path::new("t.toml"));
    assert!(described.contains("θ") && described.contains("α"), "{described}");
}

#[test]
fn invalid_names_get_an_accurate_message() {
    for bad in ["1x", "x-y", "θ̇", "x y", ""] {
        let e = refusal(&(BASE.replace(r#"states = ["x", "y"]"#, &format!("states = [\"x\", \"{bad}\"]")) + "[[strategy]]\nkind = \"continuous\"\n"));
        assert_eq!(e.key, "model.states[1]", "{bad}: {e}");
        assert!(e.message.contains("a letter (of any script"), "{bad}: {e}");
        assert!(!e.message.contains("θ` is not a letter"), "{e}");
    }
}

// ------------------------------------------------------------------- sizes

/// Converts `text`. That a count is refused before any point is made is checked by the work it
/// would take otherwise: 10^12 points of the ball, 10^9 of the sphere (tens of gigabytes), so
/// a conversion that made them first would run out of memory instead of returning the refusal
/// the tests assert.
fn convert(text: &str) -> Result<(), ScenarioError> {
    from_str(text, "t.toml").map(|_| ())
}

#[test]
fn huge_counts_are_refused_before_any_point_is_made() {
    for (set, key) in [
        ("ball = { radius = 1.0, count = 1000000000000 }", "initial_conditions.ball.count"),
        ("sphere = { radius = 1.0, count = 1000000000 }", "initial_conditions.sphere.count"),
    ] {
        let text = BASE.replace("points = [[1.0, 0.0]]", set) + "[[strategy]]\nkind = \"continuous\"\n";
        let e = convert(&text).unwrap_err();
        assert_eq!(e.key, key, "{e}");
        assert_eq!(e.position.map(|p| p.0), Some(line_of(&text, "count =")));
        assert!(e.message.contains(&format!("more than the limit of {DEFAULT_MAX_INITIAL_CONDITIONS}")) && e.message.contains("max_count"), "{e}");
    }
    // The points, the sphere and the ball count together.
    let text = BASE
        .replace("points = [[1.0, 0.0]]", "points = [[1.0, 0.0]]\nmax_count = 10\nsphere = { radius = 1.0, count = 5 }\nball = { radius = 1.0, count = 5 }")
        + "[[strategy]]\nkind = \"continuous\"\n";
    let e = convert(&text).unwrap_err();
    assert_eq!(e.key, "initial_conditions.ball.count", "{e}");
    assert!(e.message.starts_with("11 initial conditions in all, more than the limit of 10"), "{e}");
    // max_count raises the limit, up to MAX_INITIAL_CONDITIONS.
    let text =
        BASE.replace("points = [[1.0, 0.0]]", "max_count = 1200000\nsphere = { radius = 1.0, count = 1100000 }") + "[[strategy]]\nkind = \"continuous\"\n";
    let p = problem(&text);
    assert_eq!(p.initial_conditions.len(), 1_100_000);
    let text = BASE.replace("points = [[1.0, 0.0]]", &format!("max_count = {}\nsphere = {{ radius = 1.0, count = 5 }}", MAX_INITIAL_CONDITIONS + 1))
        + "[[strategy]]\nkind = \"continuous\"\n";
    let e = refusal(&text);
    assert_eq!(e.key, "initial_conditions.max_count", "{e}");
}

#[test]
fn too_many_parameters_or_strategies_are_refused() {
    let mut params = String::new();
    for i in 0..=MAX_PARAMETERS {
        params += &format!("[model.parameters.p{i:02}]\nnominal = 1.0\n");
    }
    let text = BASE.replace("[model.parameters.a]\nnominal = 1.0\n", &params) + "[[strategy]]\nkind = \"continuous\"\n";
    let e = refusal(&text);
    assert_eq!(e.key, format!("model.parameters.p{MAX_PARAMETERS}"), "{e}");
    let text = BASE.to_string() + &"[[strategy]]\nkind = \"continuous\"\n".repeat(MAX_STRATEGIES + 1);
    let e = refusal(&text);
    assert_eq!(e.key, format!("strategy[{MAX_STRATEGIES}]"), "{e}");
}

#[test]
fn a_flat_expression_of_fifty_thousand_terms_is_a_short_error() {
    // The issue's input: 400 kB in one expression overflowed the stack (exit 134) and the
    // message echoed it whole.
    let long = vec!["x"; 50_000].join(" + ");
    let text = BASE.replace("-x - 2*y", &long) + "[[strategy]]\nkind = \"continuous\"\n";
    let e = std::thread::Builder::new().stack_size(2 << 20).spawn(move || refusal(&text)).unwrap().join().unwrap();
    assert_eq!(e.key, "controller.law[0]");
    assert!(e.message.contains("expression too long"), "{}", &e.message[..200.min(e.message.len())]);
    assert!(e.to_string().len() < 600, "a bounded message: {} bytes", e.to_string().len());
    // The column points at the operator that passes the limit.
    let (line, col) = e.position.unwrap();
    assert_eq!(line, line_of(BASE, "law ="));
    assert_eq!(col, "law = [\"".len() + 1 + 2000 * 4 - 2);
}

/// Any text of the file that a message quotes is an excerpt: a 6,000-character `kind` or
/// `rule` gives a message of a few hundred characters, naming the key (found by the
/// property test of mutated scenarios).
#[test]
fn long_unknown_values_are_quoted_as_excerpts() {
    let rigid = selftrig::examples::example("rigid-body").expect("built-in");
    let long = "x1*".repeat(2100) + "x1";
    for (from, key) in [("kind = \"continuous\"", "strategy[0].kind"), ("rule = \"relative\"", "strategy[1].rule")] {
        let what = from.split(" = ").next().unwrap();
        let text = rigid.replacen(from, &format!("{what} = \"{long}\""), 1);
        let e = selftrig::scenario::from_str(&text, "long.toml").expect_err("an unknown value");
        assert_eq!(e.key, key);
        let m = e.to_string();
        assert!(m.len() < 400, "{} characters: {m}", m.len());
        assert!(m.contains("(6302 characters)"), "{m}");
    }
}
