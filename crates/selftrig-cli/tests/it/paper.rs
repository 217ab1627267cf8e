//! The paper's experiments and claims through the real binary: `reproduce`, `verify`,
//! `design`, `tune`.

use crate::support;
use support::{bin, example_file, tmpdir};

/// One row of a reproduced table CSV.
struct Col {
    name: String,
    j: f64,
    mean: Option<f64>,
}

fn read_table(path: &std::path::Path) -> Vec<Col> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let idx = |k: &str| head.iter().position(|h| *h == k).unwrap();
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            Col { name: f[idx("strategy")].to_string(), j: f[idx("J_avg")].parse().unwrap(), mean: f[idx("mean_interval_s")].parse().ok() }
        })
        .collect()
}

/// `reproduce` writes both tables and all figures, and the paper's qualitative result holds
/// with our 25 points.
#[test]
fn reproduce_writes_everything_and_the_paper_result_holds() {
    let dir = tmpdir("reproduce");
    let out = dir.join("out");
    let o = bin().args(["reproduce", "--quiet", "--out"]).arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("Table 1 (w = 0)") && stdout.contains("Table 2") && stdout.contains("tau_star"));
    for f in ["table1.md", "table2.md", "table1.csv", "table2.csv", "baselines.md"] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    for stem in ["fig1-motivating-eta1", "fig2-motivating-eta8", "fig3-response-w0", "fig4-intervals-w0", "fig5-response-w06", "fig6-intervals-w06"] {
        let svg = std::fs::read_to_string(out.join(format!("{stem}.svg"))).unwrap();
        assert!(svg.contains("time [s]"), "{stem}: axis label");
        let png = std::fs::read(out.join(format!("{stem}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{stem}: PNG signature");
    }
    assert!(std::fs::read_to_string(out.join("fig4-intervals-w0.svg")).unwrap().contains("inter-sampling time [ms]"));

    let t1 = read_table(&out.join("table1.csv"));
    let t2 = read_table(&out.join("table2.csv"));
    let col = |t: &[Col], n: &str| t.iter().find(|c| c.name == n).map(|c| (c.j, c.mean)).unwrap();
    assert_eq!(t1.len(), 8, "seven columns and the certified table");
    // Table 1: the nominal-prediction sampler has the largest mean interval, and a cost at
    // least 15% above continuous control at eta = 8.
    let (j_cont1, _) = col(&t1, "continuous");
    let (j_np, mean_np) = col(&t1, "AT2012 nominal prediction");
    let largest = t1.iter().filter_map(|c| c.mean).fold(0.0, f64::max);
    assert_eq!(mean_np.unwrap(), largest, "nominal prediction should have the largest mean interval");
    assert!(j_np >= 1.15 * j_cont1, "J = {j_np} vs continuous {j_cont1}");
    // The proposed sampler's cost is within 2% of continuous in both tables.
    for t in [&t1, &t2] {
        let (jc, _) = col(t, "continuous");
        let (jr, _) = col(t, "proposed (robust)");
        assert!((jr / jc - 1.0).abs() <= 0.02, "robust J {jr} vs continuous {jc}");
    }
    // Its mean interval in Table 2 is within 5% of the paper's 0.2678 ms.
    let (_, mean_r2) = col(&t2, "proposed (robust)");
    assert!((mean_r2.unwrap() / 0.2678e-3 - 1.0).abs() <= 0.05, "mean {:?}", mean_r2);
    certified_table_keeps_the_claim_with_fewer_updates(&out, &t1);
}

/// Table 1's certified table (issue #12): at least 3 times the proposed sampler's mean
/// interval, and `verify` finds `L |x_k - x| <= delta` kept at every instant, at the corners
/// of the `eta` range and seeded interior points, from the reproduced `table1.toml` (its
/// table file beside it).
fn certified_table_keeps_the_claim_with_fewer_updates(out: &std::path::Path, t1: &[Col]) {
    let mean = |n: &str| t1.iter().find(|c| c.name == n).and_then(|c| c.mean).unwrap();
    let factor = mean("certified table") / mean("proposed (robust)");
    assert!(factor >= 3.0, "certified table: {factor} times the proposed sampler's mean interval");
    let text = std::fs::read_to_string(out.join("table1.toml")).unwrap();
    let head = &text[..text.find("[[strategy]]").unwrap()];
    let block = &text[text.find("[[strategy]]\nname = \"certified table\"").unwrap()..];
    let only = out.join("certified.toml");
    std::fs::write(&only, format!("{head}{block}")).unwrap();
    let o = bin().arg("verify").arg(&only).args(["--format", "json", "--quiet", "--samples", "2"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let s = &doc["strategies"][0];
    assert_eq!((s["ok"].as_bool(), s["held"].as_u64()), (Some(true), Some(25 * 4)), "{s}");
    assert!(s["worst"]["ratio"].as_f64().unwrap() <= 1.0);
}

/// `verify` on the rigid body: the nominal self-triggered sampler violates its own event rule
/// at eta = 8 (and away from the nominal value), the event-triggered loop cannot, and the
/// robust sampler holds for every eta in [1, 8.2]; exit status 1 because a check fails.
#[test]
fn verify_shows_the_papers_section_4() {
    let dir = tmpdir("verify");
    let f = example_file(&dir, "rigid-body-robustness");
    let o = bin().arg("verify").arg(&f).args(["--format", "json", "--quiet", "--samples", "4"]).output().unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", String::from_utf8_lossy(&o.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(doc["ok"], false);
    let by = |n: &str| doc["strategies"].as_array().unwrap().iter().find(|s| s["name"] == n).unwrap().clone();
    let et = by("event-triggered");
    assert_eq!(et["ok"], true);
    assert_eq!(et["held"], et["runs"]);
    assert!(et["worst"]["ratio"].as_f64().unwrap() <= 1.0 + 1e-9);
    let np = by("nominal self-triggered");
    assert_eq!(np["ok"], false);
    // It holds at the nominal eta = 1 only (25 initial conditions), and fails elsewhere.
    assert_eq!(np["held"], 25);
    assert!(np["worst"]["ratio"].as_f64().unwrap() > 1.5);
    assert!(np["worst"]["parameters"].as_str().unwrap().contains("eta = 8.2"));
    let rb = by("robust self-triggered");
    assert_eq!(rb["ok"], true);
    assert_eq!(rb["held"].as_u64().unwrap(), 25 * 6, "2 corners + 4 interior points");
    assert!(rb["worst"]["ratio"].as_f64().unwrap() < 1.0);
}

/// A time-varying parameter adds seeded piecewise-constant paths; the robust sampler still
/// holds along them.
#[test]
fn verify_time_varying_paths() {
    let dir = tmpdir("verify-tv");
    let f = example_file(&dir, "rigid-body-robustness");
    let text = std::fs::read_to_string(&f).unwrap().replace("range = [1.0, 8.2]", "range = [1.0, 8.2]\ntime_varying = true").replace("count = 25", "count = 4");
    std::fs::write(&f, text).unwrap();
    let o = bin().arg("verify").arg(&f).args(["--format", "json", "--quiet", "--samples", "1", "--paths", "3"]).output().unwrap();
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let rb = doc["strategies"].as_array().unwrap().iter().find(|s| s["name"] == "robust self-triggered").unwrap().clone();
    assert_eq!(rb["runs"].as_u64().unwrap(), 4 * (2 + 1 + 3));
    assert_eq!(rb["ok"], true);
    let text = String::from_utf8_lossy(&bin().arg("verify").arg(&f).args(["--quiet", "--samples", "1", "--paths", "3"]).output().unwrap().stdout).to_string();
    assert!(text.contains("3 seeded time-varying paths"), "{text}");
}

/// `design` on the rigid body with R = 5: both bounds of L, tighter than the paper's 61.1945;
/// the tuning rule of the paper's Table 1 nu is not met with the true M1.
#[test]
fn design_rigid_body() {
    let dir = tmpdir("design");
    let f = example_file(&dir, "rigid-body-robustness");
    let o = bin().arg("design").arg(&f).args(["--radius", "5", "--format", "json"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let d: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let (lo, hi) = (d["L_lower"].as_f64().unwrap(), d["L_upper"].as_f64().unwrap());
    assert!(lo <= hi && (hi - lo) <= 0.05 * lo, "L in [{lo}, {hi}]");
    assert!(hi < 61.1945, "our L bound should be tighter than the paper's");
    // docs/src/explanation/errata.md: the overshoot from the ball of radius 5 is about 2.6.
    let m1 = d["M1"].as_f64().unwrap();
    assert!(m1 > 2.0 && m1 < 3.5, "M1 = {m1}");
    assert!(d["tau_star"].as_f64().unwrap() > 0.0);
    let s = &d["strategies"]["robust self-triggered"];
    assert!((s["h_max"].as_f64().unwrap() - 0.2116).abs() < 5e-5);
    assert_eq!(s["satisfied"], false);
    assert!(s["tuning_value"].as_f64().unwrap() > 2.8);
    let text = bin().arg("design").arg(&f).args(["--radius", "5"]).output().unwrap();
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(text.contains("upper bound") && text.contains("lower estimate") && text.contains("NOT satisfied"), "{text}");
}

/// `tune` with the paper's request returns nu3 close to 1e-6 and nu2 at most 10, and a block
/// that runs.
#[test]
fn tune_paper_request() {
    let dir = tmpdir("tune");
    let f = example_file(&dir, "rigid-body-robustness");
    let o = bin()
        .arg("tune")
        .arg(&f)
        .args(["--delta", "2.8", "--h-max", "0.2116", "--nu0", "0.42", "--M1", "1", "--L", "61.1945", "--format", "json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let t: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let nu: Vec<f64> = t["nu"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    assert!((nu[3] / 1e-6 - 1.0).abs() < 0.01, "nu3 = {}", nu[3]);
    assert!(nu[2] <= 10.0, "nu2 = {}", nu[2]);
    assert_eq!(t["satisfied"], true);
    assert!(t["tuning_upper"].as_f64().unwrap() <= 2.8);
    // The printed block is a valid strategy.
    let block = t["strategy_block"].as_str().unwrap();
    let base = std::fs::read_to_string(&f).unwrap();
    let cut = base.find("[[strategy]]").unwrap();
    let scen = dir.join("tuned.toml");
    std::fs::write(&scen, format!("{}{block}", &base[..cut]).replace("count = 25", "count = 2").replace("horizon = 15.0", "horizon = 1.0")).unwrap();
    let r = bin().arg("run").arg(&scen).arg("--quiet").output().unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
}

#[test]
fn tune_refuses_an_infeasible_request() {
    let dir = tmpdir("tune-inf");
    let f = example_file(&dir, "rigid-body-disturbed");
    let o = bin().arg("tune").arg(&f).args(["--delta", "2.8", "--h-max", "0.2116", "--L", "61.1945", "--M1", "2.6", "--M2", "1"]).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("no nu meets the request") && err.contains("h_max must be below"), "{err}");
}

#[test]
fn design_and_tune_reject_nonsense() {
    let dir = tmpdir("nonsense");
    let f = example_file(&dir, "rigid-body");
    for (args, frag) in [
        (vec!["design", "--radius", "0"], "radius"),
        (vec!["design", "--radius=-3"], "radius"),
        (vec!["tune", "--delta", "0", "--h-max", "0.1", "--L", "1", "--M1", "1"], "--delta"),
        (vec!["tune", "--delta", "1", "--h-max=-0.1", "--L", "1", "--M1", "1"], "--h-max"),
        (vec!["tune", "--delta", "1", "--h-max", "0.1"], "--radius"),
        (vec!["tune", "--delta", "1", "--h-max", "0.1", "--L", "1", "--M1", "1", "--strategy", "nope"], "no robust strategy named"),
    ] {
        let mut c = bin();
        c.arg(args[0]).arg(&f).args(&args[1..]);
        let o = c.output().unwrap();
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(frag), "{args:?}: {err}");
    }
}

/// `lebesgue-stc` with Proposition 1's constants from `design` (L >= 43.97, M1 about 2.6 on
/// the ball of radius 5) keeps `|x_k - x| <= delta` for every eta; with a far too small `L`
/// the deviation passes `delta`.
#[test]
fn verify_lebesgue_stc() {
    let dir = tmpdir("verify-leb");
    let f = example_file(&dir, "rigid-body-robustness");
    let base = std::fs::read_to_string(&f).unwrap();
    let cut = base.find("[[strategy]]").unwrap();
    let text = format!(
        "{}[[strategy]]\nname = \"true\"\nkind = \"lebesgue-stc\"\nL = 43.98\nM1 = 2.6\ndelta = 0.05\n\n\
         [[strategy]]\nname = \"optimistic\"\nkind = \"lebesgue-stc\"\nL = 2.0\nM1 = 1.0\ndelta = 0.05\n",
        &base[..cut]
    )
    .replace("count = 25", "count = 6");
    std::fs::write(&f, text).unwrap();
    let o = bin().arg("verify").arg(&f).args(["--format", "json", "--quiet", "--samples", "2"]).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let s = doc["strategies"].as_array().unwrap();
    assert_eq!(s[0]["ok"], true, "{}", s[0]);
    assert!(s[0]["worst"]["ratio"].as_f64().unwrap() < 1.0);
    assert_eq!(s[1]["ok"], false);
    assert!(s[1]["worst"]["ratio"].as_f64().unwrap() > 1.0);
}
