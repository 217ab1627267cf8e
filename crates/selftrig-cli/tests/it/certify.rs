//! `selftrig certify` through the binary: exit statuses, the JSON document, the timing file,
//! and refusals.

use crate::support;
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
        .args(["--timing", "--radius", "1.5", "--strategy", "robust self-triggered", "--bisections", "3", "--out"])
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
        (vec!["--timing", "--radius", "1", "--rule", "lebesgue:0.1", "--bisections", "40"], "give fewer --bisections"),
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

/// `selftrig certify FILE ARGS`.
fn certify_run(f: &std::path::Path, args: &[&str]) -> std::process::Output {
    bin().arg("certify").arg(f).args(args).output().unwrap()
}

/// The `tau_lo` of every box of a table file, and the count of boxes that hold the origin.
fn table_tau_lo(path: &std::path::Path) -> (Vec<f64>, usize) {
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let regions = doc["regions"].as_array().unwrap();
    let holds_origin = |r: &serde_json::Value| {
        let (lo, hi) = (r["lower"].as_array().unwrap(), r["upper"].as_array().unwrap());
        lo.iter().zip(hi).all(|(a, b)| a.as_f64().unwrap() <= 0.0 && 0.0 <= b.as_f64().unwrap())
    };
    (regions.iter().map(|r| r["tau_lo"].as_f64().unwrap()).collect(), regions.iter().filter(|r| holds_origin(r)).count())
}

/// `scenario` with its strategies replaced by a `region-table` strategy on `t.json`, 5 initial
/// conditions and a horizon of 3 s, written to `dir/with-table.toml`.
fn with_table(dir: &std::path::Path, scenario: &std::path::Path) -> std::path::PathBuf {
    let text = std::fs::read_to_string(scenario).unwrap().replace("horizon = 15.0", "horizon = 3.0").replace("count = 25", "count = 5");
    let head = &text[..text.find("[[strategy]]").unwrap()];
    let block = "[[strategy]]\nname = \"table\"\nkind = \"region-table\"\ntable = \"t.json\"\nfallback = 0.0001\n";
    let path = dir.join("with-table.toml");
    std::fs::write(&path, format!("{head}{block}")).unwrap();
    path
}

/// The relative rule vanishes at the origin: the boxes there get the tau_lo of the scaled
/// enclosure (the text says so), every tau_lo is positive, and `verify` finds a region-table
/// strategy on the file keeping `|x_k - x| <= 0.079 |x|` at every instant over the eta range.
#[test]
fn timing_of_a_relative_rule_covers_the_origin_and_verify_keeps_the_rule() {
    let dir = tmpdir("certify-timing-relative");
    let f = example_file(&dir, "rigid-body-robustness");
    let table = dir.join("t.json");
    let o = certify_run(&f, &["--timing", "--radius", "1.5", "--rule", "relative:0.079", "--bisections", "3", "--out", table.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("origin: the relative rule vanishes at x_k = 0: each of the 8 boxes containing the origin has the tau_lo"), "{out}");
    assert!(!out.contains("left out"), "{out}");
    let (tau, at_origin) = table_tau_lo(&table);
    assert_eq!((tau.len(), at_origin), (64, 8));
    assert!(tau.iter().all(|t| *t > 0.0), "{tau:?}");
    let scen = with_table(&dir, &f);
    let o = bin().arg("verify").arg(&scen).args(["--samples", "2"]).output().unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{out}{}", stderr(&o));
    assert!(out.contains("|x_k - x| <= 0.079 |x|"), "verify checks the table's rule: {out}");
}

/// With a disturbance the boxes at the origin are left out of the table: the text and the
/// file's `left_out` say so, and a region-table strategy reads the file (its fallback covers
/// them).
#[test]
fn timing_leaves_the_origin_out_under_a_disturbance_and_says_so() {
    let dir = tmpdir("certify-timing-disturbed");
    let f = example_file(&dir, "rigid-body-disturbed");
    let table = dir.join("t.json");
    let o = certify_run(&f, &["--timing", "--radius", "1.5", "--rule", "relative:0.079", "--bisections", "3", "--out", table.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("56 boxes covering |x_k| <= 1.5 (8 more left out, below)"), "{out}");
    assert!(out.contains("left out: 8 boxes are not in the table") && out.contains("8: it holds the origin"), "{out}");
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&table).unwrap()).unwrap();
    let left = doc["left_out"].as_array().unwrap();
    assert!(left.len() == 8 && left.iter().all(|l| l["why"] == "origin-disturbed"), "{left:?}");
    assert_eq!(table_tau_lo(&table).1, 0, "no box at the origin");
    let o = bin().arg("run").arg(with_table(&dir, &f)).args(["--format", "json"]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
}

/// `--cap 1e300`: the bisection's resolution (cap/4096) is above every event time; the search
/// goes on below it, so the table has every box, each tau_lo within 10% of the one of the
/// default cap (or above it), and a region-table strategy runs on it.
#[test]
fn timing_with_a_huge_cap_writes_a_table_a_region_table_strategy_reads() {
    let dir = tmpdir("certify-timing-cap");
    let f = example_file(&dir, "rigid-body-robustness");
    let (huge, one) = (dir.join("t.json"), dir.join("one.json"));
    let args = ["--timing", "--radius", "1.5", "--rule", "lebesgue:0.0457", "--bisections", "3", "--out"];
    for (cap, path) in [("1e300", &huge), ("1", &one)] {
        let o = bin().arg("certify").arg(&f).args(args).arg(path).args(["--cap", cap]).output().unwrap();
        assert!(o.status.success(), "--cap {cap}: {}", stderr(&o));
        assert!(!String::from_utf8_lossy(&o.stdout).contains("left out"));
    }
    let (a, b) = (table_tau_lo(&huge).0, table_tau_lo(&one).0);
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert!(*x > 0.0 && *x >= 0.9 * y, "tau_lo {x} with --cap 1e300 against {y} with --cap 1");
    }
    let o = bin().arg("run").arg(with_table(&dir, &f)).args(["--format", "json"]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
}

/// A radius whose boxes cannot be enclosed (here `n R^2` overflows) is refused by `certify` and
/// `certify --timing`, naming `--radius` and the reason: exit status 1, no NaN, no file.
#[test]
fn a_radius_whose_boxes_cannot_be_enclosed_is_refused() {
    let dir = tmpdir("certify-huge-radius");
    let f = example_file(&dir, "rigid-body-robustness");
    let out = dir.join("never.json");
    for args in [
        vec!["--radius", "1e300"],
        vec!["--radius", "1e300", "--format", "json"],
        vec!["--timing", "--radius", "1e300", "--rule", "lebesgue:0.1", "--out", out.to_str().unwrap()],
    ] {
        let o = certify_run(&f, &args);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        let e = stderr(&o);
        assert!(e.contains("--radius 1e300") && e.contains("n R^2") && e.contains("cannot be enclosed") && e.contains("smaller --radius"), "{args:?}: {e}");
        assert!(!String::from_utf8_lossy(&o.stdout).contains("NaN"), "{args:?}");
        assert!(!out.exists(), "{args:?} wrote a file");
    }
}

/// `certify --timing` tabulates the plant without a network: a scenario with `[network]` is
/// refused, naming it, and nothing is written.
#[test]
fn timing_refuses_a_scenario_with_a_network() {
    let dir = tmpdir("certify-timing-network");
    let f = example_file(&dir, "rigid-body-network");
    let out = dir.join("never.json");
    let o = certify_run(&f, &["--timing", "--radius", "1", "--rule", "lebesgue:0.05", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("[network] section"), "{}", stderr(&o));
    assert!(!out.exists());
}
