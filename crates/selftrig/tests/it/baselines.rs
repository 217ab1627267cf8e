//! The comparison samplers in the simulator: nominal-model prediction, homogeneous scaling and
//! ISS-Gronwall, each against an independent computation.

use crate::support;
use selftrig::examples::example;
use selftrig::scenario::Problem;
use selftrig::sim::{SampleRecorder, Status};
use support::{problem, refusal};

fn samples(p: &Problem, strategy: usize, ic: usize) -> (selftrig::sim::RunResult, Vec<(f64, Vec<f64>)>) {
    let sim = p.simulator();
    let mut rec = SampleRecorder::default();
    let r = sim.run(&p.strategies[strategy].strategy, &p.initial_conditions[ic], &mut rec);
    (r, rec.samples)
}

fn rigid_body(actual: f64, strategies: &str) -> Problem {
    let text = example("rigid-body").unwrap();
    let cut = text.find("[[strategy]]").unwrap();
    let text = text[..cut].replace("actual = 8.0", &format!("actual = {actual:?}")).replace("horizon = 15.0", "horizon = 3.0");
    problem(&format!("{text}{strategies}"))
}

/// With an exact model the prediction is the event-triggered loop: same instants (1e-9 s).
#[test]
fn prediction_is_exact_when_the_model_is() {
    let p = rigid_body(
        1.0,
        "[[strategy]]\nname = \"et\"\nkind = \"event\"\nrule = \"relative\"\nc = 0.079\n\
         [[strategy]]\nname = \"mp\"\nkind = \"model-prediction\"\nrule = \"relative\"\nc = 0.079\n",
    );
    for ic in [0, 7, 19] {
        let (ra, a) = samples(&p, 0, ic);
        let (rb, b) = samples(&p, 1, ic);
        assert_eq!(ra.status, Status::Ok);
        assert_eq!(rb.status, Status::Ok);
        assert_eq!(a.len(), b.len(), "ic {ic}: updates");
        for (s, t) in a.iter().zip(&b) {
            assert!((s.0 - t.0).abs() < 1e-9, "ic {ic}: {} vs {}", s.0, t.0);
        }
        assert!((ra.cost - rb.cost).abs() < 1e-9 * ra.cost);
    }
}

/// With the wrong model (eta = 8) the prediction departs from the event-triggered instants and
/// the rule is violated between samples: the deviation exceeds c |x| somewhere.
#[test]
fn prediction_is_wrong_when_the_model_is() {
    let p = rigid_body(
        8.0,
        "[[strategy]]\nname = \"et\"\nkind = \"event\"\nrule = \"relative\"\nc = 0.079\n\
         [[strategy]]\nname = \"mp\"\nkind = \"model-prediction\"\nrule = \"relative\"\nc = 0.079\nmax_interval = 0.5\n",
    );
    let (_, a) = samples(&p, 0, 3);
    let (rb, b) = samples(&p, 1, 3);
    assert_eq!(rb.status, Status::Ok);
    assert!(rb.max_interval.unwrap() <= 0.5 + 1e-12);
    let differ = a.iter().zip(&b).any(|(s, t)| (s.0 - t.0).abs() > 1e-6);
    assert!(differ, "the nominal prediction should not match the real event times at eta = 8");
}

/// Homogeneous and ISS-Gronwall: every interval is the formula at the sampled state.
#[test]
fn homogeneous_and_iss_gronwall_intervals_follow_their_formulas() {
    let p = rigid_body(
        8.0,
        "[[strategy]]\nkind = \"homogeneous\"\ntau_star = 0.0051\nalpha = 2\n\
         [[strategy]]\nkind = \"iss-gronwall\"\nL = 5.0\nc = 0.079\nW = 90.0\n",
    );
    let (r, s) = samples(&p, 0, 2);
    assert_eq!(r.status, Status::Ok);
    for w in s.windows(2) {
        let x2: f64 = w[0].1.iter().map(|v| v * v).sum();
        let want = 0.0051 / (1.0 + x2);
        assert!((w[1].0 - w[0].0 - want).abs() < 1e-12, "homogeneous interval");
    }
    let (r, s) = samples(&p, 1, 2);
    assert_eq!(r.status, Status::Ok);
    for w in s.windows(2) {
        let x = &w[0].1;
        let (x1, x2, x3) = (x[0], x[1], x[2]);
        // Nominal field with the held input (eta = 1, no disturbance), by hand.
        let u1 = -x1 * x2 - 2.0 * x2 * x3 - x1 - x3;
        let u2 = 2.0 * x1 * x2 * x3 + 3.0 * x3 * x3 - x2;
        let f = (u1 * u1 + u2 * u2 + (x1 * x2).powi(2)).sqrt();
        let r = (x1 * x1 + x2 * x2 + x3 * x3).sqrt();
        let want = (5.0 * 0.079 * r / (1.079 * (f + 90.0))).ln_1p() / 5.0;
        assert!((w[1].0 - w[0].0 - want).abs() < 1e-12, "iss-gronwall interval");
    }
}

#[test]
fn bad_baseline_parameters_are_rejected() {
    let base = example("rigid-body").unwrap();
    let cut = base.find("[[strategy]]").unwrap();
    for (strategy, frag) in [
        ("kind = \"homogeneous\"\ntau_star = 0.0\nalpha = 2", "tau_star"),
        ("kind = \"homogeneous\"\ntau_star = 0.1", "needs the key `alpha`"),
        ("kind = \"iss-gronwall\"\nL = 5.0\nc = -0.1\nW = 1", "strategy[0].c"),
        ("kind = \"iss-gronwall\"\nL = 5.0\nc = 0.1\nW = -1", "strategy[0].W"),
        ("kind = \"model-prediction\"\nrule = \"relative\"\nc = 0.1\nmax_interval = 0", "max_interval"),
        ("kind = \"model-prediction\"\nrule = \"relative\"\nc = 0.1\nperiod = 1", "does not apply"),
    ] {
        let text = format!("{}[[strategy]]\n{strategy}\n", &base[..cut]);
        let e = refusal(&text).to_string();
        assert!(e.contains(frag), "`{frag}` missing from: {e}");
    }
}

/// The `isochronous` kind: built from the file, never later than the nominal prediction
/// (its defining property; tested on 1,000 states in tests/it/isochronous.rs), and its bad
/// settings rejected.
#[test]
fn isochronous_kind_from_a_scenario() {
    let p = rigid_body(
        8.0,
        "[[strategy]]\nname = \"iso\"\nkind = \"isochronous\"\nrule = \"relative\"\nc = 0.079\np = 3\n\
         [[strategy]]\nname = \"mp\"\nkind = \"model-prediction\"\nrule = \"relative\"\nc = 0.079\n",
    );
    let (r, s) = samples(&p, 0, 4);
    assert_eq!(r.status, Status::Ok);
    assert!(s.len() > 5);
    let sim = p.simulator();
    let rule = selftrig::strategy::EventRule::Relative { c: 0.079 };
    for w in s.windows(2).take(40) {
        let exact = sim.predict_event(&rule, &w[0].1, 10.0).unwrap();
        let h = w[1].0 - w[0].0;
        assert!(h <= exact + 1e-9, "isochronous {h} > nominal prediction {exact}");
    }
    let base = example("rigid-body").unwrap();
    let cut = base.find("[[strategy]]").unwrap();
    for (strategy, frag) in [
        ("kind = \"isochronous\"\nrule = \"relative\"\nc = 0.079\np = 5", "p must be 2, 3 or 4"),
        ("kind = \"isochronous\"\nrule = \"custom\"\ngamma = \"x1 - 1\"", "does not apply to kind `isochronous`"),
        ("kind = \"isochronous\"\nc = 0.079", "needs the key `rule`"),
    ] {
        let text = format!("{}[[strategy]]\n{strategy}\n", &base[..cut]);
        let e = refusal(&text).to_string();
        assert!(e.contains(frag), "`{frag}` missing from: {e}");
    }
    // A non-polynomial plant cannot be homogenised.
    let text = base[..cut].replace("eta*x1*x2", "eta*sin(x1)*x2");
    let e = refusal(&format!("{text}[[strategy]]\nkind = \"isochronous\"\nrule = \"relative\"\nc = 0.1\n")).to_string();
    assert!(e.contains("not polynomial"), "{e}");
}

#[test]
fn parameter_named_r_is_refused_in_functional_nu() {
    let text = r#"
[model]
states = ["x"]
inputs = ["u"]
dynamics = ["-r*x + u"]
[model.parameters.r]
nominal = 1.0
[controller]
law = ["0"]
[simulation]
horizon = 1.0
[initial_conditions]
points = [[1.0]]
[[strategy]]
kind = "robust"
nu = ["1", "1", "r", "1"]
"#;
    let e = refusal(text).to_string();
    assert!(e.contains("strategy[0].nu") && e.contains("named `r`"), "{e}");
}
