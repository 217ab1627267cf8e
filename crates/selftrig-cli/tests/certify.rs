//! `selftrig certify` through the binary: exit statuses, the JSON document, the timing file,
//! and refusals.

mod support;

use support::{bin, example_file, stderr, tmpdir};

#[test]
fn a_proved_claim_exits_0_with_the_json_document() {
    let dir = tmpdir("certify-proved");
    let f = example_file(&dir, "rigid-body-robustness");
    let o = bin().arg("certify").arg(&f).args(["--radius", "1.5", "--format", "json"]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(doc["scenario"], "rigid-body-robustness");
    assert_eq!(doc["radius"], 1.5);
    let s = &doc["strategies"][0];
    assert_eq!((s["name"].as_str(), s["kind"].as_str(), s["verdict"].as_str()), (Some("robust self-triggered"), Some("robust"), Some("proved")));
    assert_eq!(s["proved_fraction"], 1.0);
    assert!(s["worst_ratio"].as_f64().unwrap() <= 1.0 && s["witness"].is_null());
    for k in ["claim", "boxes", "seconds", "origin", "undecided", "undecided_volume"] {
        assert!(!s[k].is_null(), "{k}");
    }
    // the event-triggered and model-prediction strategies are listed as skipped, with reasons
    assert_eq!(doc["skipped"].as_array().unwrap().len(), 2);
}

#[test]
fn a_refuted_claim_exits_1_with_a_witness() {
    let dir = tmpdir("certify-refuted");
    let f = example_file(&dir, "rigid-body-robustness");
    let text = std::fs::read_to_string(&f).unwrap().replace("nu = [0.42,", "nu = [42.0,");
    std::fs::write(&f, text).unwrap();
    let o = bin().arg("certify").arg(&f).args(["--radius", "1.5", "--strategy", "robust self-triggered", "--max-boxes", "5000"]).output().unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("REFUTED") && out.contains("witness (simulated)"), "{out}");
    assert!(stderr(&o).contains("not every claim was proved"));
}

#[test]
fn timing_writes_a_table_a_region_table_strategy_reads() {
    let dir = tmpdir("certify-timing");
    let f = example_file(&dir, "rigid-body-robustness");
    let table = dir.join("t.json");
    let o = bin()
        .arg("certify")
        .arg(&f)
        .args(["--timing", "--radius", "1.5", "--strategy", "robust self-triggered", "--depth", "3", "--out"])
        .arg(&table)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("tau_lo: min"));
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&table).unwrap()).unwrap();
    assert!(doc["rule"].as_str().unwrap().starts_with("|x_k - x| <= 0.0457"));
    let n = doc["regions"].as_array().unwrap().len();
    assert!(n > 0 && n <= 64);
    // a scenario using it as a region-table strategy runs
    let scen = dir.join("with-table.toml");
    let text = std::fs::read_to_string(&f).unwrap();
    let head = &text[..text.find("[[strategy]]").unwrap()];
    let block = "[[strategy]]\nname = \"table\"\nkind = \"region-table\"\ntable = \"t.json\"\nfallback = 0.0001\n";
    std::fs::write(&scen, format!("{head}{block}")).unwrap();
    let o = bin().arg("run").arg(&scen).args(["--format", "json"]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn bad_options_are_refused_with_what_to_fix() {
    let dir = tmpdir("certify-bad");
    let f = example_file(&dir, "rigid-body-robustness");
    let out = dir.join("never.json");
    for (args, says) in [
        (vec!["--radius=-1"], "radius must be positive"),
        (vec!["--radius", "1", "--strategy", "nope"], "no strategy named `nope`"),
        (vec!["--timing", "--radius", "1", "--rule", "lebesgue:-2"], "--rule `lebesgue:-2`"),
        (vec!["--timing", "--radius", "1", "--rule", "lebesgue:0.1", "--depth", "40"], "give a smaller --depth"),
        (vec!["--timing", "--radius", "1", "--rule", "lebesgue:0.1", "--cap", "0"], "--cap must be"),
        (vec!["--timing", "--radius", "1"], "several strategies have a claim"),
    ] {
        let mut c = bin();
        c.arg("certify").arg(&f).args(&args);
        if args.contains(&"--timing") {
            c.arg("--out").arg(&out);
        }
        let o = c.output().unwrap();
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        assert!(stderr(&o).contains(says), "{args:?}: {}", stderr(&o));
        assert!(!out.exists(), "{args:?} wrote a file");
    }
}
