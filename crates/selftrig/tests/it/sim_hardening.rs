//! The simulator on hostile inputs: every run ends (in a time budget) with a status that says
//! what happened. Tiny tolerances and huge derivatives, a long horizon, a diverging loop under
//! the robust sampler, divergence on event steps, non-finite expressions, a huge relative
//! threshold, tolerance checks and warnings.

use crate::support;
use selftrig::scenario::Warning;
use selftrig::sim::{Quiet, RunResult, SampleRecorder, Status};
use std::sync::mpsc;
use std::time::Duration;
use support::{problem, refusal};

/// `f()` on another thread; a panic naming `what` when it takes more than `secs` seconds (a
/// hang before the fixes: the thread is left behind, the test fails).
fn within<T: Send + 'static>(secs: u64, what: &str, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(Duration::from_secs(secs)).unwrap_or_else(|_| panic!("{what}: no result within {secs} s"))
}

/// Every run of strategy `s` of the scenario `text`, in a time budget.
fn runs(text: &str, s: usize, secs: u64) -> Vec<RunResult> {
    let text = text.to_string();
    within(secs, "the runs", move || {
        let p = problem(&text);
        let sim = p.simulator();
        p.initial_conditions.iter().map(|x0| sim.run(&p.strategies[s].strategy, x0, &mut Quiet)).collect()
    })
}

/// `x' = -x + u`, `u = 0`: from `x0 = 1`, `J = int_0^T x^2 dt = (1 - e^{-2T}) / 2`.
fn decay(simulation: &str, strategy: &str) -> String {
    format!(
        r#"
[model]
states = ["x"]
inputs = ["u"]
dynamics = ["-x + u"]
[controller]
law = ["0"]
[simulation]
{simulation}
[initial_conditions]
points = [[1.0]]
[[strategy]]
{strategy}
"#
    )
}

/// `atol = 1e-300`: the initial step estimate's `(k / sk)^2` overflowed, the step became 0
/// and was accepted forever. Now the estimate is scaled and the runs end `ok` with the exact
/// cost (to 1e-8, the default `rtol` 1e-10 over a few hundred steps), for continuous control,
/// a periodic and an event-triggered strategy.
#[test]
fn tiny_atol_is_honoured_and_ends() {
    let exact = (1.0 - (-4.0f64).exp()) / 2.0;
    for strategy in ["kind = \"continuous\"", "kind = \"periodic\"\nperiod = 0.1", "kind = \"event\"\nrule = \"lebesgue\"\ndelta = 0.05"] {
        let r = &runs(&decay("horizon = 2.0\natol = 1e-300", strategy), 0, 60)[0];
        assert_eq!(r.status, Status::Ok, "{strategy}");
        assert!(((r.cost - exact) / exact).abs() < 1e-8, "{strategy}: J = {} vs {exact}", r.cost);
    }
}

/// A derivative near the largest double (`1e308 x1 x2`): the initial step was 0 and the run
/// spun. Now no step below the floor `1e-14 max(|t|, 1)` is taken: the run ends `failed` at
/// `t = 0` with a reason, under `run`, `design` (the continuous loop's `M1` estimate) and
/// `verify`.
#[test]
fn huge_derivative_ends_failed() {
    let text = r#"
[model]
states = ["x1", "x2", "x3"]
inputs = ["u1", "u2"]
dynamics = ["u1", "u2", "1e308*x1*x2"]
[controller]
law = ["-x1", "-x2"]
[simulation]
horizon = 1.0
[initial_conditions]
points = [[1.0, 1.0, 1.0]]
[[strategy]]
kind = "continuous"
[[strategy]]
name = "event"
kind = "event"
rule = "relative"
c = 0.1
"#;
    for s in 0..2 {
        let r = &runs(text, s, 60)[0];
        let Status::Failed { t, reason } = &r.status else { panic!("status {:?}", r.status) };
        assert_eq!(*t, 0.0);
        assert!(reason.contains("step size underflow") || reason.contains("is inf"), "{reason}");
        assert!(r.evaluations < 1000, "{} evaluations", r.evaluations);
    }
    let owned = text.to_string();
    within(120, "design", move || {
        let p = problem(&owned);
        let _ = selftrig::design::report(&p, 1.0, 1, None);
    });
    let owned = text.to_string();
    within(120, "verify", move || {
        let p = problem(&owned);
        let o = selftrig::verify::VerifyOptions { samples: 2, paths: 0, seed: 1, threads: Some(1) };
        let _ = selftrig::verify::verify(&p, &o, &|| {});
    });
}

/// `horizon = 1e9` under continuous control: the steps are capped by `max_steps`; the run
/// ends `failed` with the cap in its reason, early (its `t_end` far below the horizon).
#[test]
fn step_cap_ends_a_long_horizon() {
    let r = &runs(&decay("horizon = 1e9\nmax_steps = 2000", "kind = \"continuous\""), 0, 60)[0];
    let Status::Failed { t, reason } = &r.status else { panic!("status {:?}", r.status) };
    assert_eq!(reason, "more than 2000 integrator steps (simulation.max_steps)");
    assert!(*t > 0.0 && *t < 1e9 && r.t_end == *t, "t = {t}");
    // 2000 steps of 7 evaluations (first same as last: 6 new ones), plus the start.
    assert!(r.evaluations <= 6 * 2000 + 10, "{} evaluations", r.evaluations);
    // The default cap is documented as 10^7 steps; a file may raise it.
    assert_eq!(selftrig::sim::Settings::default().max_steps, 10_000_000);
    let p = problem(&decay("horizon = 1.0\nmax_steps = 1", "kind = \"continuous\""));
    assert_eq!(p.settings.max_steps, 1);
    let e = refusal(&decay("horizon = 1.0\nmax_steps = 0", "kind = \"continuous\""));
    assert_eq!(e.key, "simulation.max_steps");
}

/// `x' = x` under the robust sampler `nu = (0.42, 61.1945, 10, 1e-6)` of the rigid body:
/// `h ~ 6.9e-4 / |x|`, so `|x|` grows by about 6.9e-4 per update (`|x| = e^t` in time): the
/// bound 1e6 is 1.4e9 updates away, and the run used to crawl to the update cap. The pace
/// check ends it `diverged` (with the reason) after some 10^5 updates, with `|x|` grown.
#[test]
fn robust_crawl_is_diverging() {
    let text = r#"
[model]
states = ["x"]
inputs = ["u"]
dynamics = ["x + u"]
[controller]
law = ["0"]
[simulation]
horizon = 20.0
[initial_conditions]
points = [[1.0]]
[[strategy]]
kind = "robust"
nu = [0.42, 61.1945, 10.0, 1e-6]
"#;
    let r = &runs(text, 0, 120)[0];
    let Status::Diverged { t, reason: Some(reason) } = &r.status else { panic!("status {:?}", r.status) };
    assert!(reason.starts_with("|x| grew from 1e0 to ") && reason.contains("max_updates = 1000000"), "{reason}");
    assert!(r.updates < 200_000, "{} updates", r.updates);
    // |x| = e^t along the loop (the held input is 0): the run stopped at |x(t)| = e^t.
    let x = r.final_state[0];
    assert!(x > 10.0 && (x.ln() - t).abs() < 1e-3, "x = {x} at t = {t}");
}

/// A periodic run that cannot reach its horizon within the update cap (1e7 updates asked,
/// 1e6 allowed) ends `zeno` at the second pace check (2048 updates) instead of at the cap.
#[test]
fn update_cap_is_projected() {
    let r = &runs(&decay("horizon = 10.0", "kind = \"periodic\"\nperiod = 1e-6"), 0, 60)[0];
    let Status::Zeno { t, reason } = &r.status else { panic!("status {:?}", r.status) };
    assert_eq!(r.updates, 2048);
    assert!(reason.contains("would take about 1.00e7 updates, more than max_updates = 1000000"), "{reason}");
    assert!((t - 2048e-6).abs() < 1e-12, "t = {t}");
}

/// The paper's printed `- 3 x3^2` controller under the relative event rule: every step of a
/// runaway loop ends in an event, and the divergence check used to be skipped on those, so
/// the runs ended `zeno` with `|x|` up to 4e8. Now each run that does not end `ok` ends
/// `diverged`: at the bound, `|x|` just past 1e6 at the event where it is detected, or
/// earlier by the pace check when the events crowd so that the update cap would come first.
#[test]
fn divergence_is_checked_on_event_steps() {
    let text = r#"
[model]
states = ["x1", "x2", "x3"]
inputs = ["u1", "u2"]
dynamics = ["u1", "u2", "8*x1*x2"]
[controller]
law = ["-x1*x2 - 2*x2*x3 - x1 - x3", "2*x1*x2*x3 - 3*x3^2 - x2"]
[simulation]
horizon = 15.0
[initial_conditions]
sphere = { radius = 1.0, count = 6 }
[[strategy]]
kind = "event"
rule = "relative"
c = 0.079
"#;
    let all = runs(text, 0, 300);
    let mut diverged = 0;
    for r in &all {
        match &r.status {
            Status::Ok => {}
            Status::Diverged { reason, .. } => {
                diverged += 1;
                let x = r.final_state.iter().map(|v| v * v).sum::<f64>().sqrt();
                match reason {
                    // At the bound: just past it, at the event where it is detected.
                    None => assert!(x > 1e6 && x < 2e6, "|x| = {x:e} at the end"),
                    // Or earlier, by the pace check: grown tenfold from |x0| = 1.
                    Some(why) => assert!(x >= 10.0 && why.starts_with("|x| grew from 1e0"), "|x| = {x:e}: {why}"),
                }
            }
            other => panic!("status {other:?}"),
        }
    }
    assert!(diverged >= 4, "{diverged} of {} diverged", all.len());
}

/// NaN or an infinity in the law or the dynamics names the expression, the value, the time
/// and the state instead of "step size underflow".
#[test]
fn non_finite_expressions_are_named() {
    let text = |dynamics: &str, law: &str, strategy: &str| {
        format!(
            r#"
[model]
states = ["x1", "x2", "x3"]
inputs = ["u"]
dynamics = [{dynamics}]
[controller]
law = ["{law}"]
[simulation]
horizon = 1.0
[initial_conditions]
points = [[1.0, 2.0, 0.0]]
[[strategy]]
{strategy}
"#
        )
    };
    let cases = [
        // A law of 0/0, sampled: evaluated at the sample.
        (
            text("\"u\", \"-x2\", \"-x3\"", "0/0", "kind = \"periodic\"\nperiod = 0.1"),
            "kappa[u] = '0/0' is NaN at t = 0e0 s, the sample x1 = 1e0, x2 = 2e0, x3 = 0e0",
        ),
        // The same law under continuous control: at the state.
        (text("\"u\", \"-x2\", \"-x3\"", "0/0", "kind = \"continuous\""), "kappa[u] = '0/0' is NaN at t = 0e0 s, x1 = 1e0, x2 = 2e0, x3 = 0e0"),
        // A division by a state that is 0.
        (text("\"u\", \"x1/x3\", \"-x3\"", "-x1", "kind = \"continuous\""), "f[x2] = 'x1/x3' is inf at t = 0e0 s, x1 = 1e0, x2 = 2e0, x3 = 0e0"),
    ];
    for (t, want) in cases {
        let r = &runs(&t, 0, 60)[0];
        let Status::Failed { reason, .. } = &r.status else { panic!("status {:?}", r.status) };
        assert_eq!(reason, want);
    }
    // A square root leaving its domain during a step (`x' = -sqrt(x)` reaches 0 at t = 2
    // from x = 1): the trial state is named.
    let r = &runs(
        "[model]\nstates = [\"x\"]\ninputs = []\ndynamics = [\"-sqrt(x)\"]\n[controller]\nlaw = []\n[simulation]\nhorizon = 3.0\n\
         [initial_conditions]\npoints = [[1.0]]\n[[strategy]]\nkind = \"continuous\"\n",
        0,
        60,
    )[0];
    let Status::Failed { t, reason } = &r.status else { panic!("status {:?}", r.status) };
    assert!(reason.starts_with("f[x] = '-sqrt(x)' is NaN at t = ") && reason.contains("a trial state x = -"), "{reason}");
    assert!((t - 2.0).abs() < 1e-3, "t = {t}");
}

/// A huge relative threshold `c = 1e300`: `c^2` overflowed to infinity and the event fired
/// spuriously at 5e-18 s. `|x_k - x| <= c |x|` holds all along: one update, no event. The
/// same for a huge Lebesgue `delta`.
#[test]
fn huge_thresholds_do_not_fire() {
    for rule in ["rule = \"relative\"\nc = 1e300", "rule = \"relative\"\nc = 1e160", "rule = \"lebesgue\"\ndelta = 1e300"] {
        let mut rec = SampleRecorder::default();
        let p = problem(&decay("horizon = 2.0", &format!("kind = \"event\"\n{rule}")));
        let r = p.simulator().run(&p.strategies[0].strategy, &p.initial_conditions[0], &mut rec);
        assert_eq!(r.status, Status::Ok, "{rule}");
        assert_eq!(r.updates, 1, "{rule}: samples at {:?}", rec.samples.iter().map(|s| s.0).collect::<Vec<_>>());
    }
    // A moderate c > 1 still fires where |x_k - x| = c |x|: x = e^-t, x_k = 1, so
    // 1 - e^-t = 2 e^-t at t = ln 3.
    let mut rec = SampleRecorder::default();
    let p = problem(&decay("horizon = 2.0", "kind = \"event\"\nrule = \"relative\"\nc = 2.0"));
    p.simulator().run(&p.strategies[0].strategy, &p.initial_conditions[0], &mut rec);
    assert!((rec.samples[1].0 - 3.0f64.ln()).abs() < 1e-8, "event at {}", rec.samples[1].0);
}

/// Tolerances double precision cannot honour are refused at their key and position; loose
/// ones are accepted with a warning.
#[test]
fn tolerances_are_checked() {
    for (sim, key, words) in [
        ("rtol = 1e-15", "simulation.rtol", "below 1e-14"),
        ("rtol = 1.0", "simulation.rtol", "below 1"),
        ("atol = 1e-310", "simulation.atol", "smallest normal double"),
        ("atol = 0.0", "simulation.atol", "positive"),
    ] {
        let e = refusal(&decay(&format!("horizon = 1.0\n{sim}"), "kind = \"continuous\""));
        assert_eq!(e.key, key, "{sim}");
        assert_eq!(e.position, Some((10, 8)), "{sim}: {e}");
        assert!(e.message.contains(words), "{sim}: {e}");
    }
    assert!(problem(&decay("horizon = 1.0\nrtol = 1e-14\natol = 1e-300", "kind = \"continuous\"")).warnings.is_empty());
}

/// `rtol = 0.1` corrupts continuous control's cost (here by more than 1 %, against the exact
/// `(1 - e^{-2T}) / 2`) while a periodic strategy keeps it: the file is accepted with a
/// warning at the key.
#[test]
fn loose_tolerance_warns() {
    let text = decay("horizon = 2.0\nrtol = 0.1\natol = 1e-12", "kind = \"continuous\"");
    let p = problem(&text);
    assert_eq!(p.warnings.len(), 1);
    let Warning::LooseTolerance { key, value, position, .. } = &p.warnings[0] else { panic!("not a loose tolerance: {:?}", p.warnings[0]) };
    assert_eq!((key.as_str(), *value, *position), ("simulation.rtol", 0.1, Some((10, 8))));
    assert!(p.warnings[0].to_string().starts_with("t.toml:10:8: `simulation.rtol` = 1e-1 is above 1e-4"), "{}", p.warnings[0]);
    let exact = (1.0 - (-4.0f64).exp()) / 2.0;
    let r = p.simulator().run(&p.strategies[0].strategy, &p.initial_conditions[0], &mut Quiet);
    assert!(((r.cost - exact) / exact).abs() > 1e-2, "J = {} vs {exact}: the warning would not be needed", r.cost);
    assert!(problem(&decay("horizon = 2.0", "kind = \"continuous\"")).warnings.is_empty());
}
