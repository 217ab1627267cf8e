//! `selftrig traffic` through the binary: the JSON document, the DOT graph, the text report,
//! exit statuses and refusals (exact messages).

mod support;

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
    assert_eq!((doc["strategy"].as_str(), doc["kind"].as_str(), doc["period"].as_f64(), doc["depth"].as_u64()), (Some("petc"), Some("petc"), Some(0.1), Some(1)));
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
        format!("error: {shown}: strategy `per` is of kind `periodic`: traffic models are built for kind `petc` only (the rule checked every period, with a heartbeat)")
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
        format!("error: {}: dynamics[1] `x1*u2` is not linear in the states and inputs: it has a term of degree 2, `x1*u2`; traffic models need a linear plant and a linear law", f2.display())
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
