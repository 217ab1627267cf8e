//! `design --d-max`, `tune --delay` and `certify --delay` through the binary, and their
//! refusals.

use crate::support;
use support::{bin, example_file, stderr, tmpdir};

/// The paper's Table 1 tuning (`nu = (0.42, 61.1945, 10, 1e-6)`, `L = 61.1945`,
/// `delta = 2.8`) with `M1 = 1` given, so that the rule holds at `D = 0`.
fn table1_file(tag: &str) -> std::path::PathBuf {
    let dir = tmpdir(tag);
    let f = example_file(&dir, "rigid-body-robustness");
    let text = std::fs::read_to_string(&f).unwrap().replace("delta = 2.8\n", "delta = 2.8\nM1 = 1.0\n");
    assert!(text.contains("M1 = 1.0"));
    std::fs::write(&f, text).unwrap();
    f
}

/// The delay-aware rule's left-hand side at one `r` (no disturbance), written out here
/// independently of the library: `M1 r L [E e^{LD} - 1] + sigma E (e^{LD} - 1)`, with
/// `sigma = max(delta, sigma0)` the stale input's forcing (`sigma0` that of the input before
/// the first packet: zero here, so `max |kappa(x0)|` over the initial conditions).
fn rule_at(nu: [f64; 4], l: f64, m1: f64, sigma: f64, d: f64, r: f64) -> f64 {
    let h = (nu[0] / (nu[2] * r + nu[3])).ln_1p() / nu[1];
    let e = (l * h).exp();
    let g = (l * d).exp();
    m1 * r * l * (e * g - 1.0) + sigma * e * (g - 1.0)
}

#[test]
fn design_delay_json_reports_d_max_for_the_table1_tuning() {
    let f = table1_file("delay-design-json");
    let o = bin().arg("design").arg(&f).args(["--radius", "1.5", "--delay", "1e-7", "--format", "json"]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let n = &doc["strategies"]["robust self-triggered"]["network"];
    let d_max = n["d_max"].as_f64().unwrap();
    // The input before the first packet is zero (no [network]: the simulator's default): its
    // forcing is |kappa(x0)| at worst over the initial conditions (L_fu = 1), above delta.
    let sigma = n["initial_forcing"].as_f64().unwrap();
    assert!(sigma > 2.8 && sigma < 4.0, "{sigma}");
    // At r = 0 (no disturbance) the rule is sigma E(0) (e^{LD} - 1) <= delta, E(0) = 1 + nu0/nu3:
    // D = ln(1 + delta/(sigma E(0)))/L bounds d_max above; here it is the minimum (1e-9 relative).
    let d0 = (2.8 / (sigma * (1.0 + 0.42e6f64))).ln_1p() / 61.1945;
    assert!(d_max <= d0 * (1.0 + 1e-12) && d_max >= d0 * (1.0 - 1e-9), "{d_max} vs {d0}");
    // The rule holds at d_max on a grid of [0, R] (1e-12 relative).
    for i in 0..=1000 {
        let r = 1.5 * f64::from(i) / 1000.0;
        assert!(rule_at([0.42, 61.1945, 10.0, 1e-6], 61.1945, 1.0, sigma, d_max, r) <= 2.8 * (1.0 + 1e-12));
    }
    assert_eq!(n["capped"], false);
    assert_eq!(n["losses"], 0);
    // 1e-7 s is above d_max: the check at D says so, with a value the grid confirms.
    assert_eq!(n["at"]["delay"], 1e-7);
    assert_eq!(n["at"]["satisfied"], false);
    let at0 = rule_at([0.42, 61.1945, 10.0, 1e-6], 61.1945, 1.0, sigma, 1e-7, 0.0);
    assert!(n["at"]["value"].as_f64().unwrap() >= at0 * (1.0 - 1e-12));
    // Without --delay the document has no `network` key (today's bytes).
    let o = bin().arg("design").arg(&f).args(["--radius", "1.5", "--format", "json"]).output().unwrap();
    assert!(!String::from_utf8_lossy(&o.stdout).contains("network"));
}

#[test]
fn design_delay_text_and_an_unsatisfied_rule() {
    let f = table1_file("delay-design-text");
    let o = bin().arg("design").arg(&f).args(["--radius", "1.5", "--d-max"]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("delay-aware rule: d_max = 3.604408e-8 s (by the rule with these constants: a design figure, not a proof"), "{out}");
    assert!(out.contains("Lemma 1: the dynamics depend on x1, x2 directly"), "{out}");
    assert!(out.contains("before the first packet the input u0 = [0.0, 0.0]"), "{out}");
    assert!(!out.contains("at delay D"));
    // With the estimated M1 (2.585) the Table 1 tuning fails the rule on |x| <= 5 already at D = 0.
    let dir = tmpdir("delay-design-fail");
    let g = example_file(&dir, "rigid-body-robustness");
    let o = bin().arg("design").arg(&g).args(["--radius", "5", "--d-max", "--losses", "1"]).output().unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("delay-aware rule, at most 1 consecutive losses: NOT satisfied"), "{out}");
}

#[test]
fn tune_delay_meets_the_rule() {
    let f = table1_file("delay-tune");
    let o = bin()
        .arg("tune")
        .arg(&f)
        .args(["--delta", "2.8", "--h-max", "0.01", "--nu0", "0.42", "--M1", "1", "--delay", "1e-4", "--radius", "1.5", "--format", "json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let nu: Vec<f64> = doc["nu"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    let nu = [nu[0], nu[1], nu[2], nu[3]];
    let sigma = doc["network"]["initial_forcing"].as_f64().unwrap().max(2.8);
    for i in 0..=3000 {
        let r = 1.5 * f64::from(i) / 3000.0;
        assert!(rule_at(nu, 61.1945, 1.0, sigma, 1e-4, r) <= 2.8 * (1.0 + 1e-12), "r = {r}");
    }
    // The smallest nu2: 1e-6 less breaks the rule somewhere on the grid.
    let less = [nu[0], nu[1], nu[2] * (1.0 - 1e-6), nu[3]];
    assert!((0..=3000).any(|i| rule_at(less, 61.1945, 1.0, sigma, 1e-4, 1.5 * f64::from(i) / 3000.0) > 2.8));
    assert_eq!(doc["network"]["delay"], 1e-4);
    assert!(doc["network"]["h_at_radius"].as_f64().unwrap() >= 1e-4);
    // Without --radius the delay-aware tuning is refused.
    let o = bin().arg("tune").arg(&f).args(["--delta", "2.8", "--h-max", "0.01", "--delay", "1e-4"]).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("--delay and --losses need --radius"), "{}", stderr(&o));
}

#[test]
fn certify_delay_states_the_network_and_proves_a_small_delay() {
    let dir = tmpdir("delay-certify");
    let f = example_file(&dir, "rigid-body-robustness");
    let args = ["--radius", "1.5", "--strategy", "robust self-triggered", "--max-boxes", "20000", "--format", "json"];
    let o = bin().arg("certify").arg(&f).args(args).args(["--delay", "2e-4", "--losses", "0"]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(doc["network"]["delay"], 2e-4);
    assert_eq!(doc["network"]["losses"], 0);
    assert_eq!(doc["strategies"][0]["verdict"], "proved");
    // Above the shortest hold on the region (h(1.5) = 0.451 ms) nothing is proved (measured:
    // proved up to 0.4256 ms, the hold's lower bound over the boxes at the boundary).
    let o = bin().arg("certify").arg(&f).args(args).args(["--delay", "4.6e-4"]).output().unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let text = bin().arg("certify").arg(&f).args(&args[..6]).args(["--delay", "2e-4"]).output().unwrap();
    let out = String::from_utf8_lossy(&text.stdout);
    assert!(out.contains("network: delays up to 0.0002 s, the sampler at the sensor, the initial input zero until the first packet"), "{out}");
    assert!(out.contains("model: network: delays up to 0.0002 s"), "every verdict names its model: {out}");
}

#[test]
fn bad_delays_are_refused() {
    let f = table1_file("delay-refusals");
    for d in ["-1e-3", "nan", "inf"] {
        for cmd in [vec!["design", "--radius", "1.5"], vec!["certify", "--radius", "1.5"], vec!["tune", "--delta", "2.8", "--h-max", "0.01", "--radius", "1.5"]]
        {
            let o = bin().arg(cmd[0]).arg(&f).args(&cmd[1..]).arg(format!("--delay={d}")).output().unwrap();
            assert_eq!(o.status.code(), Some(1), "{cmd:?} {d}: {}", stderr(&o));
            assert!(stderr(&o).contains("--delay must be a non-negative finite number"), "{cmd:?} {d}: {}", stderr(&o));
        }
    }
    // --delay and --timing do not go together.
    let o = bin().arg("certify").arg(&f).args(["--radius", "1.5", "--timing", "--delay", "1e-3"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(stderr(&o).trim(), "error: --delay and --losses cannot be used with --timing");
}

#[test]
fn certify_takes_the_scenarios_network_bounds_unless_given() {
    let dir = tmpdir("delay-certify-network");
    let f = example_file(&dir, "rigid-body-network");
    let json = |extra: &[&str]| {
        let o = bin().arg("certify").arg(&f).args(["--radius", "1.5", "--format", "json"]).args(extra).output().unwrap();
        let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{e}: {}", stderr(&o)));
        (o.status.code(), doc)
    };
    // The file's bounds: delays up to 0.2 ms, at most 2 losses in a row. Two losses keep the
    // input for two more h_max = 211.6 ms: nothing is proved.
    let (code, doc) = json(&[]);
    assert_eq!(code, Some(1));
    assert_eq!(doc["network"]["delay"].as_f64(), Some(0.0002));
    assert_eq!(doc["network"]["losses"].as_u64(), Some(2));
    // The command line wins: without losses the 0.2 ms delay is proved (below h(R) = 0.45 ms).
    let (code, doc) = json(&["--losses", "0"]);
    assert_eq!(code, Some(0), "{doc}");
    assert_eq!(doc["network"]["delay"].as_f64(), Some(0.0002));
    // Random losses without a cap have no bound to certify for: refused, naming the key.
    let text = std::fs::read_to_string(&f).unwrap().replace("dropout = { p = 0.1, max_consecutive = 2 }", "dropout = { p = 0.1 }");
    std::fs::write(&f, text).unwrap();
    let o = bin().arg("certify").arg(&f).args(["--radius", "1.5"]).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("max_consecutive") && stderr(&o).contains("--losses"), "{}", stderr(&o));
    assert!(o.stdout.is_empty());
}

#[test]
fn design_takes_the_networks_losses_unless_given_and_refuses_uncapped_ones() {
    let dir = tmpdir("delay-design-network");
    let f = example_file(&dir, "rigid-body-network");
    let losses_of = |extra: &[&str]| {
        let o = bin().arg("design").arg(&f).args(["--radius", "1.5", "--format", "json"]).args(extra).output().unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        doc["strategies"]["robust self-triggered"]["network"]["losses"].as_u64()
    };
    // The file's max_consecutive = 2 without flags; --losses 0 overrides it.
    assert_eq!(losses_of(&[]), Some(2));
    assert_eq!(losses_of(&["--losses", "0"]), Some(0));
    // Random losses without a cap: refused, naming the key and the flag, nothing printed.
    let text = std::fs::read_to_string(&f).unwrap().replace("dropout = { p = 0.1, max_consecutive = 2 }", "dropout = { p = 0.1 }");
    std::fs::write(&f, text).unwrap();
    let o = bin().arg("design").arg(&f).args(["--radius", "1.5"]).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("max_consecutive") && stderr(&o).contains("--losses"), "{}", stderr(&o));
    assert!(o.stdout.is_empty());
    assert_eq!(losses_of(&["--losses", "1"]), Some(1));
}
