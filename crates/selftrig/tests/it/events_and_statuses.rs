//! Event location that a per-step sign check would miss, and the `zeno`, `diverged` and
//! `failed` statuses.

use crate::support;
use selftrig::scenario::Problem;
use selftrig::sim::{Observer, RunResult, SampleRecorder, Status};
use support::problem;

#[derive(Default)]
struct Steps {
    samples: Vec<f64>,
    steps: Vec<f64>,
}
impl Observer for Steps {
    fn on_sample(&mut self, t: f64, _x: &[f64]) {
        self.samples.push(t);
    }
    fn on_step(&mut self, t: f64, _x: &[f64]) {
        self.steps.push(t);
    }
}

fn run(p: &Problem, obs: &mut dyn Observer) -> RunResult {
    p.simulator().run(&p.strategies[0].strategy, &p.initial_conditions[0], obs)
}

/// A harmonic oscillator: from `|x| = 1`, the chord `|x_k - x(t)| = 2 sin(t/2)` rises to 2 at
/// `t = pi` and falls again. With `delta` just below 2 the Lebesgue event function is positive
/// only in a window of a few milliseconds around `pi`, much shorter than the integrator's
/// steps at this tolerance, so both crossings fall inside one accepted step.
#[test]
fn lebesgue_event_inside_one_step_is_found() {
    let delta = 1.99999;
    let text = |strategy: &str| {
        format!(
            r#"
[model]
states = ["p", "v"]
inputs = []
dynamics = ["v", "-p"]
[controller]
law = []
[simulation]
horizon = 4.0
rtol = 1e-6
atol = 1e-9
[initial_conditions]
points = [[1.0, 0.0]]
[[strategy]]
{strategy}
"#
        )
    };
    let exact = 2.0 * (delta / 2.0f64).asin();
    let window_end = 2.0 * std::f64::consts::PI - exact;
    // The plant does not depend on the input, so the continuous run takes the very steps the
    // event-triggered run takes before its event. None of them ends inside the window where
    // g >= 0: a per-step sign check would miss the event.
    let mut free = Steps::default();
    run(&problem(&text("kind = \"continuous\"")), &mut free);
    assert!(!free.steps.iter().any(|&t| t > exact && t < window_end), "a step ended inside the window: the test would not be testing anything");
    let p = problem(&text(&format!("kind = \"event\"\nrule = \"lebesgue\"\ndelta = {delta}")));
    let mut obs = Steps::default();
    let r = run(&p, &mut obs);
    assert_eq!(r.status, Status::Ok);
    assert!(obs.samples.len() >= 2, "the event was missed: samples {:?}", obs.samples);
    // Exact chord time, to the accuracy of the interpolant: an error `e` in g = |x_k - x|^2
    // moves the crossing by e / g'(t), with g' = 2 sin t small near pi; e <= 10 rtol.
    let tol = 10.0 * 1e-6 / (2.0 * exact.sin());
    assert!((obs.samples[1] - exact).abs() < tol, "event at {} vs {exact} (tol {tol:e})", obs.samples[1]);
}

/// A custom rule whose `gamma` is positive only while `x` passes a narrow band, on a plant
/// that the integrator crosses in one huge step (`x' = 1` is integrated exactly), and a
/// grazing `gamma` that touches zero without changing sign.
#[test]
fn custom_bump_and_graze_are_found() {
    for (gamma, expect, tol) in [
        // `- x_k^2` silences the rule after the first event (x_k = 0 before it).
        ("1e-6 - (x - 3.5)^2 - x_k^2", 3.5 - 1e-3, 1e-9),
        ("-(x - 3.5)^2 - x_k^2", 3.5, 1e-6),
    ] {
        let p = problem(&format!(
            r#"
[model]
states = ["x"]
inputs = ["u"]
dynamics = ["u"]
[controller]
law = ["1"]
[simulation]
horizon = 10.0
rtol = 1e-8
atol = 1e-10
[initial_conditions]
points = [[0.0]]
[[strategy]]
kind = "event"
rule = "custom"
gamma = "{gamma}"
"#
        ));
        let mut obs = Steps::default();
        let r = run(&p, &mut obs);
        assert_eq!(r.status, Status::Ok);
        assert!(obs.samples.len() >= 2, "`{gamma}`: event missed");
        assert!((obs.samples[1] - expect).abs() < tol, "`{gamma}`: event at {} vs {expect}", obs.samples[1]);
    }
}

/// `gamma` stays below zero (the band is never reached): no event, proved on every step.
#[test]
fn custom_near_miss_does_not_fire() {
    let p = problem(
        r#"
[model]
states = ["x"]
inputs = ["u"]
dynamics = ["u"]
[controller]
law = ["1"]
[simulation]
horizon = 10.0
[initial_conditions]
points = [[0.0]]
[[strategy]]
kind = "event"
rule = "custom"
gamma = "-1e-6 - (x - 3.5)^2"
"#,
    );
    let mut rec = SampleRecorder::default();
    let r = run(&p, &mut rec);
    assert_eq!(r.status, Status::Ok);
    assert_eq!(rec.samples.len(), 1);
    assert_eq!(r.updates, 1);
    assert_eq!(r.min_interval, None);
}

const UNSTABLE: &str = r#"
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
"#;

#[test]
fn divergence_is_a_status() {
    let p = problem(&format!("{UNSTABLE}[[strategy]]\nkind = \"continuous\"\n"));
    let r = run(&p, &mut SampleRecorder::default());
    // |x| = e^t passes 1e6 at t = ln 1e6 = 13.8155; checked at step ends.
    let Status::Diverged { t, .. } = r.status else { panic!("status {:?}", r.status) };
    assert!(t >= 1e6f64.ln() && t < 1e6f64.ln() + 1.0, "t = {t}");
}

#[test]
fn paper_controller_sign_diverges() {
    // docs/src/explanation/errata.md: with the printed `- 3 x3^2` the loop diverges from (1, 2, 3) for eta = 1,
    // |x| passing 1e6 at t = 4.4 s.
    let p = problem(
        r#"
[model]
states = ["x1", "x2", "x3"]
inputs = ["u1", "u2"]
dynamics = ["u1", "u2", "x1*x2"]
[controller]
law = ["-x1*x2 - 2*x2*x3 - x1 - x3", "2*x1*x2*x3 - 3*x3^2 - x2"]
[simulation]
horizon = 15.0
[initial_conditions]
points = [[1.0, 2.0, 3.0]]
[[strategy]]
kind = "continuous"
"#,
    );
    let r = run(&p, &mut SampleRecorder::default());
    let Status::Diverged { t, .. } = r.status else { panic!("status {:?}", r.status) };
    assert!((t - 4.4).abs() < 0.05, "t = {t}");
}

#[test]
fn zeno_by_interval_floor() {
    // nu0(r) = 1e-20: every interval is about 1e-20 s, below the 1e-12 s floor.
    let p = problem(&format!("{}[[strategy]]\nkind = \"robust\"\nnu = [\"1e-20\", \"1\", \"r\", \"1\"]\n", UNSTABLE.replace("x + u", "-x + u")));
    let r = run(&p, &mut SampleRecorder::default());
    let Status::Zeno { t, reason } = &r.status else { panic!("status {:?}", r.status) };
    assert_eq!(*t, 0.0);
    assert!(reason.contains("below the floor"), "{reason}");
}

#[test]
fn zeno_by_update_cap() {
    let text = UNSTABLE.replace("x + u", "-x + u").replace("horizon = 20.0", "horizon = 20.0\nmax_updates = 100");
    let p = problem(&format!("{text}[[strategy]]\nkind = \"periodic\"\nperiod = 0.01\n"));
    let r = run(&p, &mut SampleRecorder::default());
    let Status::Zeno { t, reason } = &r.status else { panic!("status {:?}", r.status) };
    assert!(reason.contains("more than 100 updates"), "{reason}");
    // The 101st update is at t = 100 * 0.01 = 1 s.
    assert!((t - 1.0).abs() < 1e-9, "t = {t}");
}

#[test]
fn functional_sampler_error_is_a_status() {
    // nu2(r) + nu3(r) = r - 2 is negative near the origin: the sampler refuses.
    let p = problem(&format!("{}[[strategy]]\nkind = \"robust\"\nnu = [\"1\", \"1\", \"r\", \"-2\"]\n", UNSTABLE.replace("x + u", "-x + u")));
    let r = run(&p, &mut SampleRecorder::default());
    let Status::Failed { reason, .. } = &r.status else { panic!("status {:?}", r.status) };
    assert!(reason.contains("nu3"), "{reason}");
}

/// Theorem 1 through the functional form: `nu2 = "10*r"` gives back the constant sampler.
#[test]
fn functional_form_reduces_to_theorem_1() {
    let base = UNSTABLE.replace("x + u", "-x + u").replace("horizon = 20.0", "horizon = 2.0");
    let a = problem(&format!("{base}[[strategy]]\nkind = \"robust\"\nnu = [0.42, 61.1945, 10.0, 1e-6]\n"));
    let b = problem(&format!("{base}[[strategy]]\nkind = \"robust\"\nnu = [\"0.42\", \"61.1945\", \"10*r\", \"1e-6\"]\n"));
    let (mut ra, mut rb) = (SampleRecorder::default(), SampleRecorder::default());
    let (x, y) = (run(&a, &mut ra), run(&b, &mut rb));
    assert_eq!(x.updates, y.updates);
    for (s, t) in ra.samples.iter().zip(&rb.samples) {
        assert!((s.0 - t.0).abs() <= 1e-12 * s.0.max(1.0));
    }
    assert!((x.cost - y.cost).abs() <= 1e-12 * x.cost);
}
