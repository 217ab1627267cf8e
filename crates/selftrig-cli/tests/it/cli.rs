//! The real binary: exit codes, messages, outputs.

use crate::support;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use support::{bin, kinds_path, tmpdir, KINDS};

fn example(name: &str) -> String {
    let o = bin().args(["example", name]).output().unwrap();
    assert!(o.status.success());
    String::from_utf8(o.stdout).unwrap()
}

fn run_file(dir: &Path, text: &str, extra: &[&str]) -> Output {
    let f = dir.join("scenario.toml");
    std::fs::write(&f, text).unwrap();
    bin().arg("run").arg(&f).args(extra).output().unwrap()
}

/// The scenario is rejected: exit 1, nothing on stdout, no output directory, and the message
/// contains every fragment.
fn rejected(tag: &str, text: &str, fragments: &[&str]) {
    let dir = tmpdir(tag);
    let out = dir.join("out");
    let o = run_file(&dir, text, &["--out", out.to_str().unwrap(), "--quiet"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{tag}: exit status; stderr: {err}");
    assert!(o.stdout.is_empty(), "{tag}: printed results");
    assert!(!out.exists(), "{tag}: wrote partial output");
    assert!(err.contains("scenario.toml"), "{tag}: the file is not named: {err}");
    for f in fragments {
        assert!(err.contains(f), "{tag}: `{f}` missing from: {err}");
    }
    assert!(!err.contains("panicked"), "{tag}: {err}");
}

fn base() -> String {
    example("rigid-body")
}

#[test]
fn toml_syntax_error() {
    let t = base().replace("horizon = 15.0", "horizon = = 15.0");
    let line = t.lines().position(|l| l.contains("horizon = =")).unwrap() + 1;
    rejected("syntax", &t, &[&format!("scenario.toml:{line}:")]);
}

#[test]
fn unknown_key() {
    let t = base().replace("horizon = 15.0", "horizn = 15.0");
    let line = t.lines().position(|l| l.contains("horizn")).unwrap() + 1;
    rejected("unknown-key", &t, &["horizn", &format!(":{line}:1")]);
    let t = base().replace("rule = \"relative\"", "rule = \"relative\"\nsigma = 0.1");
    rejected("unknown-key-strategy", &t, &["sigma"]);
}

#[test]
fn expression_that_does_not_parse() {
    let t = base().replace("\"eta*x1*x2\"", "\"eta*x1*\"");
    let line = t.lines().position(|l| l.contains("eta*x1*\"")).unwrap() + 1;
    let col = t.lines().nth(line - 1).unwrap().find("\"eta").unwrap() + 1 + 1 + "eta*x1*".len();
    rejected("parse", &t, &["model.dynamics[2]", &format!("scenario.toml:{line}:{col}"), "eta*x1*"]);
}

#[test]
fn unknown_variable() {
    let t = base().replace("\"eta*x1*x2\"", "\"eta*x1*x4\"");
    rejected("unknown-var", &t, &["model.dynamics[2]", "x4", "x1, x2, x3"]);
    // The controller sees states and parameters only.
    let t = base().replace("- x1 - x3\"", "- x1 - u2\"");
    rejected("controller-var", &t, &["controller.law[0]", "u2"]);
}

#[test]
fn wrong_number_of_expressions() {
    let t = base().replace("dynamics = [\"u1\", \"u2\", \"eta*x1*x2\"]", "dynamics = [\"u1\", \"u2\"]");
    rejected("count-dyn", &t, &["model.dynamics", "expected 3 expressions", "got 2"]);
    let t = base().replace("\"2*x1*x2*x3 + 3*x3^2 - x2\"]", "\"2*x1*x2*x3 + 3*x3^2 - x2\", \"0\"]");
    rejected("count-law", &t, &["controller.law", "expected 2", "got 3"]);
    let t = base().replace("nu = [0.42, 61.1945, 10.0, 1e-6]", "nu = [0.42, 61.1945, 10.0]");
    rejected("count-nu", &t, &["strategy[2].nu", "expected 4"]);
}

#[test]
fn negative_tolerance_or_horizon() {
    let t = base().replace("horizon = 15.0", "horizon = -1.0");
    rejected("horizon", &t, &["simulation.horizon", "positive", "-1"]);
    let t = base().replace("rtol = 1e-10", "rtol = -1e-10");
    let line = t.lines().position(|l| l.contains("rtol = -")).unwrap() + 1;
    rejected("rtol", &t, &["simulation.rtol", &format!(":{line}:")]);
}

#[test]
fn nu_not_positive() {
    let t = base().replace("nu = [0.42, 61.1945, 10.0, 1e-6]", "nu = [0.42, 61.1945, 0.0, 1e-6]");
    rejected("nu", &t, &["strategy[2].nu[2]", "nu2"]);
    let t = base().replace("nu = [0.42, 61.1945, 10.0, 1e-6]", "nu = [0.42, nan, 10.0, 1e-6]");
    rejected("nu-nan", &t, &["strategy[2].nu[1]", "nu1"]);
}

#[test]
fn initial_condition_of_wrong_dimension() {
    let t = base().replace("sphere = { radius = 1.0, count = 25 }", "points = [[1.0, 0.0, 0.0], [0.3, -0.2]]");
    rejected("ic-dim", &t, &["initial_conditions.points[1]", "2 components", "3 states"]);
}

#[test]
fn range_without_nominal() {
    let t = base().replace("range = [1.0, 8.2]", "range = [2.0, 8.2]");
    let line = t.lines().position(|l| l.contains("range = [2.0")).unwrap() + 1;
    rejected("range", &t, &["model.parameters.eta.range", "nominal value 1", &format!(":{line}:")]);
}

#[test]
fn missing_file() {
    let o = bin().args(["run", "no-such-file.toml"]).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("no-such-file.toml") && err.contains("cannot read"), "{err}");
}

#[test]
fn unknown_example() {
    let o = bin().args(["example", "nope"]).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("rigid-body"));
}

#[test]
fn check_describes_the_file() {
    let dir = tmpdir("check");
    let f = dir.join("s.toml");
    std::fs::write(&f, example("rigid-body-disturbed")).unwrap();
    let o = bin().arg("check").arg(&f).output().unwrap();
    assert!(o.status.success());
    let s = String::from_utf8_lossy(&o.stdout);
    for frag in ["valid scenario `rigid-body-disturbed`", "states (3): x1, x2, x3", "wbar = 0.6", "initial conditions: 25", "h_max = 0.2885 ms"] {
        assert!(s.contains(frag), "`{frag}` missing: {s}");
    }
}

/// `run --format json` has the documented shape; summary values are consistent with runs.
#[test]
fn run_json_shape_and_csv_outputs() {
    let dir = tmpdir("json");
    let text = base().replace("count = 25", "count = 3").replace("horizon = 15.0", "horizon = 3.0");
    let out = dir.join("out");
    let o = run_file(&dir, &text, &["--format", "json", "--out", out.to_str().unwrap(), "--trajectories", "--threads", "2"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(doc["scenario"], "rigid-body");
    let strategies = doc["strategies"].as_array().unwrap();
    assert_eq!(strategies.len(), 3);
    let cont = &strategies[0];
    assert_eq!(cont["kind"], "continuous");
    assert!(cont["mean_interval"].is_null() && cont["runs"][0]["min_interval"].is_null());
    for s in strategies {
        let runs = s["runs"].as_array().unwrap();
        assert_eq!(runs.len(), 3);
        let mean_cost: f64 = runs.iter().map(|r| r["cost"].as_f64().unwrap()).sum::<f64>() / 3.0;
        assert!((s["cost_mean"].as_f64().unwrap() - mean_cost).abs() < 1e-12 * mean_cost);
        for r in runs {
            assert_eq!(r["status"], "ok");
            assert_eq!(r["x0"].as_array().unwrap().len(), 3);
            assert_eq!(r["final_state"].as_array().unwrap().len(), 3);
            if s["kind"] != "continuous" {
                let updates = r["updates"].as_u64().unwrap() as f64;
                assert!((r["mean_interval"].as_f64().unwrap() - 3.0 / updates).abs() < 1e-15);
                assert!(r["min_interval"].as_f64().unwrap() <= r["max_interval"].as_f64().unwrap());
            }
        }
    }
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert_eq!(summary.lines().count(), 4);
    let runs = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    assert_eq!(runs.lines().count(), 10);
    assert!(runs.lines().next().unwrap().starts_with("strategy,run,x1_0,x2_0,x3_0,cost"));
    let traj = std::fs::read_to_string(out.join("trajectory-event-triggered-000.csv")).unwrap();
    let updates = strategies[1]["runs"][0]["updates"].as_u64().unwrap() as usize;
    assert_eq!(traj.lines().count(), updates + 1);
    assert_eq!(traj.lines().next().unwrap(), "t,x1,x2,x3");
}

/// The same results whatever the thread count.
#[test]
fn deterministic_across_thread_counts() {
    let dir = tmpdir("threads");
    let text = base().replace("count = 25", "count = 4").replace("horizon = 15.0", "horizon = 2.0");
    let a = run_file(&dir, &text, &["--format", "json", "--threads", "1"]);
    let b = run_file(&dir, &text, &["--format", "json", "--threads", "2"]);
    assert!(a.status.success() && b.status.success());
    assert_eq!(a.stdout, b.stdout);
}

/// The golden `kinds` scenario whose `robust` strategy gives only `M2` and `delta`.
fn kinds_without_l_m1(dir: &Path) -> PathBuf {
    let text = KINDS.replace("nu = [0.3, 5.0, 4.0, 0.1]\nL = 5.0\nM1 = 1.5\n", "nu = [0.3, 5.0, 4.0, 0.1]\n");
    assert!(text.contains("nu = [0.3, 5.0, 4.0, 0.1]\nM2 = 1.0\n"));
    let f = dir.join("kinds.toml");
    std::fs::write(&f, text).unwrap();
    f
}

fn certificate(dir: &Path, radius: f64, m1: f64) -> PathBuf {
    let f = dir.join("cert.json");
    // The parameter box of the kinds scenario (`a` in [0.5, 2]), which design checks it covers.
    let cover = "\"variables\": [\"a\", \"p\", \"v\"], \"parameter_ranges\": [[0.5, 2.0]]";
    std::fs::write(&f, format!("{{\"status\": \"certified\", \"proof\": {{\"proved\": true}}, \"radius\": {radius}, \"M1\": {m1}, {cover}}}")).unwrap();
    f
}

fn json_of(cmd: &mut Command) -> serde_json::Value {
    let o = cmd.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// Where each constant of `design` comes from: the file, the certificate, the computation.
#[test]
fn design_constants_provenance() {
    let dir = tmpdir("design-provenance");
    let f = kinds_without_l_m1(&dir);
    let cert = certificate(&dir, 2.0, 1.7);
    let design = || {
        let mut c = bin();
        c.arg("design").arg(&f).args(["--radius", "1", "--format", "json"]);
        c
    };
    let doc = json_of(&mut design());
    let s = &doc["strategies"]["robust"];
    assert_eq!((s["L_source"].as_str(), s["L"].as_f64()), (Some("computed"), doc["L_upper"].as_f64()));
    assert_eq!((s["M1_source"].as_str(), s["M1"].as_f64()), (Some("simulation estimate"), doc["M1"].as_f64()));
    assert_eq!((s["M2_source"].as_str(), s["M2"].as_f64()), (Some("file"), Some(1.0)));
    assert_eq!((s["delta_source"].as_str(), s["wbar_source"].as_str()), (Some("file"), Some("file")));
    let doc = json_of(design().arg("--certificate").arg(&cert));
    let s = &doc["strategies"]["robust"];
    assert_eq!((s["M1_source"].as_str(), s["M1"].as_f64()), (Some("proven by the Lyapunov certificate"), Some(1.7)));
    assert_eq!(doc["M1_proven"].as_f64(), Some(1.7));
}

/// Where each constant of `tune` comes from: command line, file, certificate, computation.
#[test]
fn tune_constants_provenance() {
    let dir = tmpdir("tune-provenance");
    let f = kinds_without_l_m1(&dir);
    let cert = certificate(&dir, 1.0, 1.7);
    let cert = cert.to_str().unwrap();
    let tune = |extra: &[&str]| {
        let mut c = bin();
        c.arg("tune").arg(&f).args(["--delta", "1.0", "--h-max", "0.1", "--strategy", "robust", "--format", "json"]).args(extra);
        let doc = json_of(&mut c);
        doc["sources"].as_array().unwrap().iter().map(|s| s.as_str().unwrap().to_string()).collect::<Vec<_>>()
    };
    let sources = tune(&["--radius", "1"]);
    assert!(sources[0].starts_with("L = ") && sources[0].ends_with(" (computed over |x| <= 1, rigorous upper bound)"), "{sources:?}");
    assert!(sources[1].starts_with("M1 = ") && sources[1].ends_with(" (computed over |x| <= 1, simulation estimate)"), "{sources:?}");
    assert_eq!(sources[2], "M2 = 1 (file)");
    let sources = tune(&["--L", "3", "--M2", "0.5", "--certificate", cert, "--radius", "1"]);
    assert_eq!(sources, ["L = 3 (command line)", "M1 (proven by the Lyapunov certificate): 1.7", "M2 = 0.5 (command line)"]);
    let sources = tune(&["--L", "3", "--M1", "2", "--certificate", cert, "--radius", "1"]);
    assert_eq!(sources, ["L = 3 (command line)", "M1 = 2 (command line)", "M2 = 1 (file)"]);
    // Without a region, a constant that would have to be computed is an error naming its flag.
    let o = bin().arg("tune").arg(&f).args(["--delta", "1.0", "--h-max", "0.1"]).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("L is neither given (--L) nor in the robust strategy: give --radius to compute it"), "{err}");
    // A certificate on a smaller ball than the region is refused.
    let o = bin().arg("tune").arg(&f).args(["--delta", "1.0", "--h-max", "0.1", "--radius", "2", "--certificate", cert]).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("smaller than the design region |x| <= 2"), "{err}");
}

#[test]
fn dense_grid_files_with_dt() {
    let dir = tmpdir("grid");
    let out = dir.join("out");
    let kinds = kinds_path();
    let o = bin().arg("run").arg(&kinds).args(["--out", out.to_str().unwrap(), "--trajectories", "--dt", "0.05", "--quiet"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let grid = std::fs::read_to_string(out.join("grid-periodic-50-ms-000.csv")).unwrap();
    let samples = std::fs::read_to_string(out.join("trajectory-periodic-50-ms-000.csv")).unwrap();
    let rows = |s: &str| -> Vec<Vec<f64>> { s.lines().skip(1).map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect() };
    assert_eq!(grid.lines().next(), Some("t,p,v,u"));
    let (g, s) = (rows(&grid), rows(&samples));
    // 4 s in steps of 50 ms: 81 points, t = 4 included.
    assert_eq!(g.len(), 81);
    assert_eq!(g[80][0], 4.0);
    // The grid falls on the periodic sampling instants: its state is the sampled state.
    for (gj, sk) in g.iter().zip(&s) {
        assert!((gj[0] - sk[0]).abs() < 1e-12);
        assert!((gj[1] - sk[1]).abs() < 1e-9 && (gj[2] - sk[2]).abs() < 1e-9, "{gj:?} vs {sk:?}");
    }
}

#[test]
fn dt_is_checked() {
    let dir = tmpdir("dt");
    let out = dir.join("out");
    let kinds = kinds_path();
    let o = bin().arg("run").arg(&kinds).args(["--out", out.to_str().unwrap(), "--trajectories", "--dt", "0", "--quiet"]).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("dt must be a positive finite number"));
    assert!(!out.exists());
    let o = bin().arg("run").arg(&kinds).args(["--out", out.to_str().unwrap(), "--trajectories", "--dt", "1e-9", "--quiet"]).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("use a larger dt"));
    let o = bin().arg("run").arg(&kinds).args(["--dt", "0.1"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "--dt needs --trajectories");
}

/// `selftrig run` on a scenario with `[network]`: the table ends with the packet columns,
/// the JSON has the packet fields (per strategy and per run), and a bad network key is
/// refused naming the key and its line.
#[test]
fn network_scenario_reports_packets() {
    let text = example("rigid-body-network").replace("count = 25", "count = 3").replace("horizon = 15.0", "horizon = 2.0");
    let dir = tmpdir("network");
    let o = run_file(&dir, &text, &["--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table = String::from_utf8(o.stdout).unwrap();
    let header = table.lines().nth(1).unwrap();
    assert!(header.split_whitespace().rev().take(7).eq(["[ms]", "delay", "max", "stale", "lost", "sent", "ok"]), "{table}");
    let robust = table.lines().find(|l| l.starts_with("robust")).unwrap();
    let cells: Vec<&str> = robust.split_whitespace().collect();
    let (sent, lost): (u64, u64) = (cells[cells.len() - 4].parse().unwrap(), cells[cells.len() - 3].parse().unwrap());
    assert!(lost > 0 && lost < sent / 5, "{robust}");
    let o = run_file(&dir, &text, &["--quiet", "--format", "json"]);
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let s = &json["strategies"][2];
    assert_eq!(s["packets_sent"].as_u64(), Some(sent));
    assert_eq!(s["packets_lost"].as_u64(), Some(lost));
    let runs = s["runs"].as_array().unwrap();
    assert_eq!(runs.iter().map(|r| r["packets_sent"].as_u64().unwrap()).sum::<u64>(), sent);
    assert!(runs.iter().all(|r| r["packets_sent"] == r["updates"] && r["max_delay"].as_f64().unwrap() <= 2e-4));
    assert!(json["strategies"][0]["runs"][0]["packets_sent"] == 0);
    // Without the network section: none of it.
    let o = run_file(&dir, &base(), &["--quiet", "--format", "json"]);
    assert!(!String::from_utf8_lossy(&o.stdout).contains("packets"));
    let bad = text.replace("p = 0.1,", "p = 1.5,");
    let line = bad.lines().position(|l| l.contains("p = 1.5")).unwrap() + 1;
    rejected("network-p", &bad, &["network.dropout.p", &format!("scenario.toml:{line}:"), "[0, 1)"]);
}

/// The help of one option of `command`: its value placeholder and its description (clap puts
/// the description beside the option or under it), whitespace collapsed.
fn option_help(command: &str, option: &str) -> Option<String> {
    let o = bin().args([command, "--help"]).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let lines: Vec<&str> = text.lines().collect();
    let is_option = |l: &str| l.trim_start().starts_with('-');
    fn names(l: &str) -> Vec<&str> {
        l.split_whitespace().take_while(|w| w.starts_with('-') || w.starts_with('<')).map(|w| w.trim_end_matches(',')).collect()
    }
    let start = lines.iter().position(|l| is_option(l) && names(l).contains(&option))?;
    let head = names(lines[start]).join(" ");
    let mut words: Vec<&str> = lines[start].split_whitespace().skip(names(lines[start]).len()).collect();
    for l in &lines[start + 1..] {
        if l.trim().is_empty() || is_option(l) {
            break;
        }
        words.extend(l.split_whitespace());
    }
    Some(format!("{head}: {}", words.join(" ")))
}

/// An option shared by several commands has one help text (so one meaning) and one value
/// shape in every command that takes it.
#[test]
fn shared_options_have_one_shape() {
    let shared: [(&str, &[&str]); 6] = [
        ("--format", &["run", "merge", "design", "tune", "verify", "certify"]),
        ("--threads", &["run", "reproduce", "verify", "certify"]),
        ("--quiet", &["run", "reproduce", "verify", "certify"]),
        ("--seed", &["design", "verify", "certify"]),
        ("--delay", &["design", "tune", "certify"]),
        ("--losses", &["design", "tune", "certify"]),
    ];
    for (option, commands) in shared {
        let helps: Vec<String> = commands.iter().map(|c| option_help(c, option).unwrap_or_else(|| panic!("{c} has no {option}"))).collect();
        for (c, h) in commands.iter().zip(&helps) {
            assert_eq!(h, &helps[0], "{option} of {c} differs from that of {}", commands[0]);
        }
    }
}
