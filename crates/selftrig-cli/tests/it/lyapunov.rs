//! `selftrig lyapunov` and certificates fed to `design` and `tune`. The solver tests need the
//! `sos` feature (`cargo test -p selftrig-cli --features sos`).

use crate::support;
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

/// Every function the polynomial closed loop cannot hold is refused before any solver,
/// naming the expression by its scenario key.
#[test]
fn non_polynomial_functions_are_refused_with_the_expressions_key() {
    let dir = tmpdir("nonpoly-keys");
    let f = example_file(&dir, "rigid-body");
    let text = std::fs::read_to_string(&f).unwrap();
    let dynamics = "\"eta*x1*x2\"";
    let law = "\"2*x1*x2*x3 + 3*x3^2 - x2\"";
    for (expr, in_law, what) in [
        ("eta*sin(x1)*x2", false, "sin"),
        ("eta*sqrt(x1)", false, "sqrt"),
        ("eta*x1^1.5", false, "exponent"),
        ("eta*x1/x2", false, "divides"),
        ("eta*tan(x1)", false, "tan"),
        ("eta*sign(x1)", false, "sign"),
        ("atan2(x1, x2)", false, "atan2"),
        ("abs(x3) - x2", true, "abs"),
        ("max(x3, 0) - x2", true, "max"),
    ] {
        let (from, key) = if in_law { (law, "controller.law[1]") } else { (dynamics, "model.dynamics[2]") };
        std::fs::write(&f, text.replace(from, &format!("\"{expr}\""))).unwrap();
        let o = bin().arg("lyapunov").arg(&f).args(["--radius", "1"]).output().unwrap();
        assert_eq!(o.status.code(), Some(1));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(&format!("`{key}`")) && err.contains(what) && err.contains("not polynomial"), "{expr}: {err}");
    }
}

/// A linear loop with a parameter `a`, a disturbance and a `[network]` (`extra`: more
/// TOML under `[model.parameters.a]`, e.g. `time_varying = true`, or a `[sweep]`).
#[cfg(feature = "sos")]
fn linear(dir: &std::path::Path, name: &str, extra: &str) -> std::path::PathBuf {
    let f = dir.join(name);
    let text = format!(
        "name = \"linear\"\n[model]\nstates = [\"x1\", \"x2\"]\ninputs = [\"u\"]\ndisturbances = [\"w\"]\n\
         dynamics = [\"x2\", \"-a*x1 - x2 + u + w\"]\n[model.parameters.a]\nnominal = 1.0\nrange = [0.5, 2.0]\n{extra}\
         [controller]\nlaw = [\"-x1\"]\n[disturbances.w]\nbound = 0.1\n[simulation]\nhorizon = 5.0\n\
         [initial_conditions]\npoints = [[1.0, 0.0]]\n[network]\ndelay = 1e-3\n\
         [[strategy]]\nname = \"continuous\"\nkind = \"continuous\"\n"
    );
    std::fs::write(&f, text).unwrap();
    f
}

/// `selftrig lyapunov FILE --radius 2 --degree 2 --format json`, which must succeed.
#[cfg(feature = "sos")]
fn certificate_of(f: &std::path::Path) -> serde_json::Value {
    let o = bin().arg("lyapunov").arg(f).args(["--radius", "2", "--degree", "2", "--format", "json"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// The report says which loop it certifies: continuous-time, without disturbance or network,
/// the parameters constant; with a time-varying parameter, a `V` without it, valid along every
/// path, which `design` accepts there, while a `V` that depends on it is refused.
#[cfg(feature = "sos")]
#[test]
fn time_varying_parameters_get_a_common_v_and_the_report_names_its_loop() {
    let dir = tmpdir("loop");
    let constant = linear(&dir, "constant.toml", "");
    let c = certificate_of(&constant);
    assert_eq!(c["status"], "certified");
    let loop_ = c["loop"].as_str().unwrap();
    assert!(loop_.contains("continuous-time closed loop") && loop_.contains("no disturbance (w = 0)") && loop_.contains("no [network]"), "{loop_}");
    assert!(loop_.contains("the parameters constant in their box (V depends on them)"), "{loop_}");
    let depends = |c: &serde_json::Value| c["V"].as_array().unwrap().iter().any(|t| t["exponents"][0].as_u64() != Some(0));
    assert!(depends(&c));
    let with_a = dir.join("with-a.json");
    std::fs::write(&with_a, c.to_string()).unwrap();

    let varying = linear(&dir, "varying.toml", "time_varying = true\n");
    let c = certificate_of(&varying);
    assert_eq!(c["status"], "certified");
    assert!(!depends(&c), "{}", c["V"]);
    assert!(c["loop"].as_str().unwrap().contains("varying in time in their box (V does not depend on them)"));
    let common = dir.join("common.json");
    std::fs::write(&common, c.to_string()).unwrap();
    let o = bin().arg("design").arg(&varying).args(["--radius", "2", "--format", "json", "--certificate"]).arg(&common).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = bin().arg("design").arg(&varying).args(["--radius", "2", "--certificate"]).arg(&with_a).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("`model.parameters.a.time_varying`") && err.contains("depends on a"), "{err}");
}

/// A swept value outside the range widens the box the certificate covers.
#[cfg(feature = "sos")]
#[test]
fn the_certificate_covers_the_swept_values() {
    let dir = tmpdir("sweep");
    let f = linear(&dir, "swept.toml", "[sweep]\na = [1.0, 2.5]\n");
    let c = certificate_of(&f);
    assert_eq!(c["status"], "certified");
    assert_eq!(c["parameter_ranges"][0], serde_json::json!([0.5, 2.5]));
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
/// `M1 >= 1 + sqrt 2` (docs/src/explanation/errata.md: no V can do better); fed to `design`, the paper's Table 1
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
