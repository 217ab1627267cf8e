//! `selftrig lyapunov` and certificates fed to `design` and `tune`. The solver tests need the
//! `sos` feature (`cargo test -p selftrig-cli --features sos`).

mod support;

use support::{bin, example_file, tmpdir};

#[test]
fn non_polynomial_scenario_is_refused() {
    let dir = tmpdir("nonpoly");
    let f = example_file(&dir, "rigid-body");
    let text = std::fs::read_to_string(&f).unwrap().replace("\"eta*x1*x2\"", "\"eta*sin(x1)*x2\"");
    std::fs::write(&f, text).unwrap();
    let o = bin().arg("lyapunov").arg(&f).args(["--radius", "1"]).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("sin") && err.contains("polynomial"), "{err}");
}

#[test]
fn bad_requests_are_refused() {
    let dir = tmpdir("bad");
    let f = example_file(&dir, "rigid-body");
    for (args, frag) in [(vec!["--radius", "0"], "--radius"), (vec!["--radius", "1", "--degree", "3"], "--degree")] {
        let o = bin().arg("lyapunov").arg(&f).args(&args).output().unwrap();
        assert_eq!(o.status.code(), Some(1));
        assert!(String::from_utf8_lossy(&o.stderr).contains(frag));
    }
    // A certificate that is not one is refused by design.
    let bogus = dir.join("bogus.json");
    std::fs::write(&bogus, r#"{"status": "inaccurate", "radius": 5, "M1": 2}"#).unwrap();
    let o = bin().arg("design").arg(&f).args(["--radius", "5", "--certificate"]).arg(&bogus).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not `certified`"));
    // `certified` without a proof (what a sampled-only certificate looked like) is refused too.
    std::fs::write(&bogus, r#"{"status": "certified", "radius": 5, "M1": 2}"#).unwrap();
    let o = bin().arg("design").arg(&f).args(["--radius", "5", "--certificate"]).arg(&bogus).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no proof"));
}

#[cfg(not(feature = "sos"))]
#[test]
fn without_the_feature_the_command_says_how_to_get_it() {
    let dir = tmpdir("nofeature");
    let f = example_file(&dir, "rigid-body");
    let o = bin().arg("lyapunov").arg(&f).args(["--radius", "1"]).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--features sos"));
}

/// The rigid body, eta in [1, 8.2], R = 5: a proved certificate whose independent check passes,
/// `M1 >= 1 + sqrt 2` (NOTES.md: no V can do better); fed to `design`, the paper's Table 1
/// `nu` fail the tuning rule, and `design` says which `nu2` would satisfy it; `tune` uses it.
#[cfg(feature = "sos")]
#[test]
fn rigid_body_certificate_feeds_design_and_tune() {
    let dir = tmpdir("rigid");
    let f = example_file(&dir, "rigid-body-robustness");
    let o = bin().arg("lyapunov").arg(&f).args(["--radius", "5", "--degree", "4", "--format", "json"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let c: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(c["status"], "certified");
    assert_eq!(c["check"]["passed"], true);
    assert_eq!(c["proof"]["proved"], true);
    let names: Vec<&str> = c["proof"]["constraints"].as_array().unwrap().iter().map(|k| k["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["lower", "upper", "decay", "gradient"]);
    for k in c["proof"]["constraints"].as_array().unwrap() {
        assert!(k["min_eigenvalue_lower_bound"].as_f64().unwrap() > k["residual_norm_bound"].as_f64().unwrap(), "{k}");
    }
    for k in ["c1", "c2", "c3", "c4", "decay_power", "M1", "radius"] {
        assert!(c[k].is_number(), "{k}");
    }
    assert_eq!(c["variables"][0], "eta");
    assert!(!c["V"].as_array().unwrap().is_empty());
    let m1 = c["M1"].as_f64().unwrap();
    assert!(m1 >= 1.0 + 2f64.sqrt() - 1e-9, "M1 = {m1}");
    let cert = dir.join("cert.json");
    std::fs::write(&cert, &o.stdout).unwrap();

    let o = bin().arg("design").arg(&f).args(["--radius", "5", "--format", "json", "--certificate"]).arg(&cert).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let d: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!((d["M1_proven"].as_f64().unwrap() - m1).abs() < 1e-12);
    let s = &d["strategies"]["robust self-triggered"];
    assert_eq!(s["M1_source"], "proven by the Lyapunov certificate");
    assert_eq!(s["satisfied"], false);
    // With nu1 = L the rule is L nu0 M1 / nu2 <= delta: nu2 >= L nu0 M1 / delta.
    let need = s["nu2_required"].as_f64().unwrap();
    let want = 61.1945 * 0.42 * m1 / 2.8;
    assert!((need / want - 1.0).abs() < 1e-6, "nu2 {need} vs {want}");

    let o = bin()
        .arg("tune")
        .arg(&f)
        .args(["--delta", "2.8", "--h-max", "0.2116", "--nu0", "0.42", "--radius", "5", "--format", "json", "--certificate"])
        .arg(&cert)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let t: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!((t["M1"].as_f64().unwrap() - m1).abs() < 1e-12);
    assert!((t["nu"][2].as_f64().unwrap() / want - 1.0).abs() < 1e-6);
}
