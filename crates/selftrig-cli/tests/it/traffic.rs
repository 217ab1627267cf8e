//! `selftrig traffic` through the binary: the JSON document, the DOT graph, the text report,
//! exit statuses and refusals (exact messages).

use crate::support;
use support::{bin, stderr, tmpdir};

/// `x' = u`, `u = -x` (two copies), PETC with the relative rule c = 0.5, h = 0.1: k = 4 for
/// every x_k, so every region is decided.
const SCENARIO: &str = "name = \"int\"\n[model]\nstates = [\"x1\", \"x2\"]\ninputs = [\"u1\", \"u2\"]\ndynamics = [\"u1\", \"u2\"]\n\
    [controller]\nlaw = [\"-x1\", \"-x2\"]\n[simulation]\nhorizon = 5.0\n[initial_conditions]\npoints = [[1.0, 0.0]]\n\
    [[strategy]]\nname = \"petc\"\nkind = \"petc\"\nperiod = 0.1\nheartbeat = 6\nrule = \"relative\"\nc = 0.5\n\
    [[strategy]]\nname = \"per\"\nkind = \"periodic\"\nperiod = 0.1\n";

fn file(dir: &std::path::Path, text: &str) -> std::path::PathBuf {
    let f = dir.join("s.toml");
    std::fs::write(&f, text).unwrap();
    f
}

#[test]
fn json_document_and_exit_0() {
    let dir = tmpdir("traffic-json");
    let f = file(&dir, SCENARIO);
    let o = bin().arg("traffic").arg(&f).args(["--strategy", "petc", "--format", "json"]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        (doc["strategy"].as_str(), doc["kind"].as_str(), doc["period"].as_f64(), doc["depth"].as_u64()),
        (Some("petc"), Some("petc"), Some(0.1), Some(1))
    );
    let regions = doc["regions"].as_array().unwrap();
    assert_eq!(regions.len(), 6);
    for r in regions {
        let k = r["k"][0].as_u64().unwrap();
        assert_eq!(r["status"], if k == 4 { "reachable" } else { "unreachable" }, "{r}");
        assert_eq!(r["witness"].is_null(), k != 4);
    }
    assert_eq!(doc["transitions"][0]["from"], 3);
    assert_eq!(doc["transitions"][0]["to"], serde_json::json!([3]));
    assert!(doc["transitions"][0]["early"].is_null());
    assert_eq!(doc["undecided"], serde_json::json!([]));
    assert_eq!(doc["average"]["min"], 0.4);
    assert_eq!(doc["average"]["max_cycle"], serde_json::json!([3]));
    assert!(doc["model"].as_str().unwrap().starts_with("the nominal linear loop"));
}

#[test]
fn dot_and_text_and_out_file() {
    let dir = tmpdir("traffic-dot");
    let f = file(&dir, SCENARIO);
    let out = dir.join("g.dot");
    let o = bin().arg("traffic").arg(&f).args(["--strategy", "petc", "--format", "dot", "--depth", "2", "--out"]).arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(o.stdout.is_empty());
    let dot = std::fs::read_to_string(&out).unwrap();
    assert!(dot.starts_with("digraph traffic {") && dot.contains("k = (4,4)\\nreachable") && dot.trim_end().ends_with('}'), "{dot}");
    let o = bin().arg("traffic").arg(&f).args(["--strategy", "petc"]).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("k = [4]: reachable, witness") && text.contains("undecided: none"), "{text}");
}

#[test]
fn bad_inputs_are_refused_with_their_messages() {
    let dir = tmpdir("traffic-bad");
    let f = file(&dir, SCENARIO);
    let run = |args: &[&str]| bin().arg("traffic").arg(&f).args(args).output().unwrap();
    let shown = f.display().to_string();
    let o = run(&["--strategy", "nope"]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(stderr(&o).trim(), format!("error: {shown}: no strategy named `nope`; the scenario has: petc, per"));
    let o = run(&["--strategy", "per"]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        stderr(&o).trim(),
        format!("error: {shown}: strategy `per` is of kind `periodic`, which has no rule: traffic models are built for kinds `petc` and `event`")
    );
    let o = run(&["--strategy", "per", "--kind", "petc"]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        stderr(&o).trim(),
        format!("error: {shown}: strategy `per` is of kind `periodic`: the `petc` abstraction is built for kind `petc` (the rule checked every period, with a heartbeat); `--kind timing` builds a timing abstraction of an `event` or `petc` rule")
    );
    for d in ["0", "7"] {
        let o = run(&["--strategy", "petc", "--depth", d]);
        assert_eq!(o.status.code(), Some(1));
        assert_eq!(stderr(&o).trim(), format!("error: {shown}: --depth must be 1 to 6, got {d}"));
    }
    let nonlinear = SCENARIO.replace("dynamics = [\"u1\", \"u2\"]", "dynamics = [\"u1\", \"x1*u2\"]");
    let f2 = dir.join("n.toml");
    std::fs::write(&f2, nonlinear).unwrap();
    let o = bin().arg("traffic").arg(&f2).args(["--strategy", "petc"]).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        stderr(&o).trim(),
        format!("error: {}: dynamics[1] `x1*u2` is not linear in the states and inputs: it has a term of degree 2, `x1*u2`; the `petc` abstraction needs a linear plant and a linear law (a timing abstraction, kind `timing`, takes any plant and a lebesgue or relative rule)", f2.display())
    );
    let o = bin().arg("traffic").arg(&f).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "a missing --strategy is a usage error");
}

/// `--out FILE` is all or nothing: on a full disk (the test hook fails writes after 100
/// bytes) the command fails naming the file, an earlier file of that name is left as it was,
/// and no partial file stays beside it.
#[test]
fn out_on_a_full_disk_leaves_the_earlier_file() {
    let dir = tmpdir("traffic-full");
    let f = file(&dir, SCENARIO);
    let out = dir.join("model.json");
    std::fs::write(&out, "earlier").unwrap();
    let o = bin()
        .arg("traffic")
        .arg(&f)
        .args(["--strategy", "petc", "--format", "json", "--out"])
        .arg(&out)
        .env("SELFTRIG_FAULT_FAIL_AFTER", "100")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains(&format!("cannot write {}", out.display())), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "earlier");
    let names: Vec<String> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert_eq!(names.len(), 2, "only the scenario and the earlier file: {names:?}");
    let o = bin().arg("traffic").arg(&f).args(["--strategy", "petc", "--format", "json", "--out"]).arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(doc["kind"], "petc");
}

/// `certify --timing --strategy NAME` for a `petc` strategy names why it has no claim to
/// certify, instead of proving anything.
#[test]
fn certify_timing_of_a_petc_strategy_is_refused_by_name() {
    let dir = tmpdir("traffic-certify");
    let f = file(&dir, SCENARIO);
    let o = bin().arg("certify").arg(&f).args(["--timing", "--radius", "1", "--strategy", "petc"]).output().unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("strategy `petc`: kind `petc` is not certified"), "{}", stderr(&o));
    assert!(stderr(&o).ends_with("; give --rule\n"), "{}", stderr(&o));
}

/// `x' = x + u`, `u = -3 x`, the Lebesgue rule watched (`ev`), checked every 10 ms with a
/// heartbeat of 10 (`pe`), and a custom rule (`cu`).
const SCALAR: &str = "name = \"scalar\"\n[model]\nstates = [\"x\"]\ninputs = [\"u\"]\ndynamics = [\"x + u\"]\n\
    [controller]\nlaw = [\"-3*x\"]\n[simulation]\nhorizon = 1.0\n[initial_conditions]\npoints = [[1.0]]\n\
    [[strategy]]\nname = \"ev\"\nkind = \"event\"\nrule = \"lebesgue\"\ndelta = 0.05\n\
    [[strategy]]\nname = \"pe\"\nkind = \"petc\"\nperiod = 0.01\nheartbeat = 10\nrule = \"lebesgue\"\ndelta = 0.05\n\
    [[strategy]]\nname = \"cu\"\nkind = \"event\"\nrule = \"custom\"\ngamma = \"(x - x_k)^2 - 0.01\"\n";

/// The children of `node` named `name`.
fn children<'a>(node: roxmltree::Node<'a, 'a>, name: &str) -> Vec<roxmltree::Node<'a, 'a>> {
    node.children().filter(|c| c.has_tag_name(name)).collect()
}

/// The text of the `label` of `kind` under `node`.
fn label(node: roxmltree::Node<'_, '_>, kind: &str) -> Option<String> {
    children(node, "label").into_iter().find(|l| l.attribute("kind") == Some(kind)).and_then(|l| l.text().map(str::to_string))
}

/// The UPPAAL document of `args` with the JSON document of the same model: well-formed XML
/// with one template, `clock c`, a committed `start` with an edge to every location, one
/// location per region (invariant) and one edge per transition target (guard), as the JSON
/// says.
fn uppaal_matches_json(
    f: &std::path::Path,
    args: &[&str],
    location: impl Fn(&serde_json::Value) -> Option<u64>,
    guard: impl Fn(&serde_json::Value, &serde_json::Value) -> String,
) {
    let xml = bin().arg("traffic").arg(f).args(args).args(["--format", "uppaal"]).output().unwrap();
    let json = bin().arg("traffic").arg(f).args(args).args(["--format", "json"]).output().unwrap();
    assert_eq!(xml.status.code(), json.status.code());
    let doc: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    let text = String::from_utf8(xml.stdout).unwrap();
    let opts = roxmltree::ParsingOptions { allow_dtd: true, ..roxmltree::ParsingOptions::default() };
    let x = roxmltree::Document::parse_with_options(&text, opts).unwrap_or_else(|e| panic!("{e}\n{text}"));
    let nta = x.root_element();
    assert_eq!(nta.tag_name().name(), "nta");
    let templates = children(nta, "template");
    assert_eq!(templates.len(), 1);
    let t = templates[0];
    assert_eq!(children(t, "name")[0].text(), Some("Traffic"));
    assert!(children(t, "declaration")[0].text().unwrap().contains("clock c;"));
    assert_eq!(children(nta, "system")[0].text(), Some("loop = Traffic();\nsystem loop;"));
    let locations = children(t, "location");
    assert_eq!(children(t, "init")[0].attribute("ref"), Some("start"));
    assert!(!children(locations[0], "committed").is_empty() && locations[0].attribute("id") == Some("start"));
    let mut want: Vec<(String, Option<String>)> = Vec::new();
    let prefix = if doc["kind"] == "petc" { "R" } else { "C" };
    for r in doc["regions"].as_array().unwrap() {
        if r["status"] == "unreachable" {
            continue;
        }
        want.push((format!("{prefix}{}", r["id"]), location(r).map(|b| format!("c <= {b}"))));
    }
    let timing = doc["kind"] == "timing";
    if timing {
        want.push(("unknown".into(), None));
    }
    let got: Vec<(String, Option<String>)> = locations[1..].iter().map(|l| (l.attribute("id").unwrap().to_string(), label(*l, "invariant"))).collect();
    assert_eq!(got, want);
    let edges: Vec<(String, String, Option<String>)> = children(t, "transition")
        .iter()
        .map(|e| {
            (
                children(*e, "source")[0].attribute("ref").unwrap().to_string(),
                children(*e, "target")[0].attribute("ref").unwrap().to_string(),
                label(*e, "guard"),
            )
        })
        .collect();
    let cells: Vec<String> = want.iter().map(|(n, _)| n.clone()).filter(|n| n != "unknown").collect();
    let mut expected: Vec<(String, String, Option<String>)> = cells.iter().map(|n| ("start".to_string(), n.clone(), None)).collect();
    for tr in doc["transitions"].as_array().unwrap() {
        for to in tr["to"].as_array().unwrap() {
            let from = &doc["regions"][tr["from"].as_u64().unwrap() as usize];
            expected.push((format!("{prefix}{}", tr["from"]), format!("{prefix}{to}"), Some(guard(from, tr))));
        }
    }
    if timing {
        // Every undecided cell may go to `unknown`, which may go to every cell.
        let mut ids: Vec<u64> = doc["undecided"].as_array().unwrap().iter().map(|u| u["id"].as_u64().unwrap()).collect();
        ids.dedup();
        for id in ids {
            let lo = doc["regions"][id as usize]["units"][0].as_u64().unwrap_or(0);
            expected.push((format!("C{id}"), "unknown".into(), Some(format!("c >= {lo}"))));
        }
        expected.extend(cells.iter().map(|n| ("unknown".to_string(), n.clone(), None)));
    }
    assert_eq!(edges, expected);
}

#[test]
fn uppaal_export_is_well_formed_and_has_the_models_guards() {
    let dir = tmpdir("traffic-uppaal");
    let f = file(&dir, SCENARIO);
    let k0 = |r: &serde_json::Value| r["k"][0].as_u64();
    let petc_guard = |r: &serde_json::Value, tr: &serde_json::Value| match tr["early"].as_u64() {
        Some(i) => format!("c == {i}"),
        None => format!("c == {}", r["k"][0]),
    };
    uppaal_matches_json(&f, &["--strategy", "petc"], k0, petc_guard);
    uppaal_matches_json(&f, &["--strategy", "petc", "--depth", "2"], k0, petc_guard);
    let g = file(&dir, SCALAR);
    let hi = |r: &serde_json::Value| r["units"][1].as_u64();
    let timing_guard = |r: &serde_json::Value, _: &serde_json::Value| format!("c >= {}", r["units"][0]);
    uppaal_matches_json(&g, &["--strategy", "ev", "--radius", "2", "--bisections", "2"], hi, timing_guard);
    uppaal_matches_json(&g, &["--strategy", "pe", "--kind", "timing", "--radius", "2", "--bisections", "2"], hi, timing_guard);
}

#[test]
fn timing_abstraction_through_the_binary() {
    let dir = tmpdir("traffic-timing");
    let f = file(&dir, SCALAR);
    let run = |args: &[&str]| bin().arg("traffic").arg(&f).args(args).output().unwrap();
    let o = run(&["--strategy", "pe", "--kind", "timing", "--radius", "1", "--bisections", "2", "--format", "json"]);
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        (doc["kind"].as_str(), doc["period"].as_f64(), doc["heartbeat"].as_u64(), doc["time_unit"].as_f64()),
        (Some("timing"), Some(0.01), Some(10), Some(0.01))
    );
    let cells = doc["regions"].as_array().unwrap();
    assert_eq!(cells.len(), 8);
    for c in cells {
        // x_k - x(t) = 2 x_k (e^t - 1): the exact first check where |.| > 0.05 is after
        // ln(1 + 0.025 / |x_k|); the window starts at or before it, ends at the heartbeat.
        let far = c["cell"]["lower"][0].as_f64().unwrap().abs().max(c["cell"]["upper"][0].as_f64().unwrap().abs());
        let exact = ((1.0 + 0.025 / far).ln() / 0.01).floor() + 1.0;
        assert!(c["units"][0].as_u64().unwrap() as f64 <= exact && c["units"][1] == 10, "{c}");
    }
    assert_eq!(o.status.code(), if doc["undecided"].as_array().unwrap().is_empty() { Some(0) } else { Some(1) });
    let shown = f.display().to_string();
    let refused = |args: &[&str], message: &str| {
        let o = run(args);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        assert_eq!(stderr(&o).trim(), format!("error: {shown}: {message}"), "{args:?}");
    };
    refused(&["--strategy", "ev"], "a timing abstraction needs the radius R of the region |x_k| <= R (--radius)");
    refused(&["--strategy", "cu", "--radius", "1"], "strategy `cu`: a timing abstraction is built for the `lebesgue` and `relative` rules (the ones certify --timing bounds); its rule is `custom` or `quadratic`");
    refused(
        &["--strategy", "ev", "--radius", "1", "--bisections", "12"],
        "8192 cells, more than the limit of 4096 for a timing abstraction: give fewer bisections",
    );
    let long = SCALAR.replace("heartbeat = 10", "heartbeat = 268435457");
    let f3 = dir.join("long.toml");
    std::fs::write(&f3, long).unwrap();
    let o = bin().arg("traffic").arg(&f3).args(["--strategy", "pe", "--radius", "1", "--kind", "timing"]).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        stderr(&o).trim(),
        format!(
            "error: {}: a time of 268435457 time units is more than the limit of 268435456 (UPPAAL's clock bounds): give a shorter cap or heartbeat",
            f3.display()
        )
    );
    refused(&["--strategy", "ev", "--kind", "petc"], "strategy `ev` is of kind `event`: the `petc` abstraction is built for kind `petc` (the rule checked every period, with a heartbeat); `--kind timing` builds a timing abstraction of an `event` or `petc` rule");
    let o = run(&["--strategy", "ev", "--radius=-1"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("radius"), "{}", stderr(&o));
}
