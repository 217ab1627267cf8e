//! `design` and `tune` on a continuous loop that is not stable on the region: the simulation
//! estimates `M1` and `M2` are unavailable (with the runs that diverged), and nothing is tuned
//! on them.
//!
//! The plant `xdot = x^2 + u` under `u = -x` has the closed-form solution
//! `1/x(t) = 1 + (1/x0 - 1) e^t`: from `|x0| < 1` the state decays monotonically (so the
//! overshoot `M1` is exactly 1), from `x0 > 1` it blows up at `t* = ln(x0 / (x0 - 1))`,
//! passing `|x| = B` at `t_B = ln((1 - 1/B) x0 / (x0 - 1))`.

use selftrig::design::{report, tune, DesignError, TuneRequest};
use selftrig::scenario::{from_str, Problem};

const HORIZON: f64 = 5.0;
const BOUND: f64 = 1e6;

/// The blow-up loop, with a disturbance `w` of bound `wbar` when `wbar > 0`.
fn blow_up(wbar: f64) -> Problem {
    let (dist, plus_w, bound) =
        if wbar > 0.0 { ("disturbances = [\"w\"]\n", " + w", format!("[disturbances.w]\nbound = {wbar:?}\n")) } else { ("", "", String::new()) };
    let text = format!(
        "name = \"blow-up\"\n[model]\nstates = [\"x\"]\ninputs = [\"u\"]\n{dist}dynamics = [\"x^2 + u{plus_w}\"]\n\
         [controller]\nlaw = [\"-x\"]\n{bound}[simulation]\nhorizon = {HORIZON:?}\ndivergence_bound = {BOUND:?}\n\
         [initial_conditions]\npoints = [[0.5]]\n\
         [[strategy]]\nname = \"robust\"\nkind = \"robust\"\nnu = [0.1, 1.0, 1.0, 0.1]\ndelta = 1.0\n"
    );
    from_str(&text, "blow-up.toml").unwrap_or_else(|e| panic!("{e}"))
}

/// Blow-up time `t*` of `x0 > 1`.
fn blow_up_time(x0: f64) -> f64 {
    (x0 / (x0 - 1.0)).ln()
}

#[test]
fn design_says_m1_is_unavailable_and_which_runs_diverged() {
    let p = blow_up(0.0);
    let r = report(&p, 2.0, 1, None).expect("a design report");
    let why = r.m1.estimate().expect_err("the loop diverges from x0 > 1.007 within the horizon");
    assert_eq!(why.runs, r.m1.runs);
    assert!(!why.unstable.is_empty());
    for run in &why.unstable {
        let x0 = run.x0[0];
        assert!(x0 > 1.0, "only x0 > 1 blows up, not {x0}");
        let t = match run.status {
            selftrig::sim::Status::Diverged { t, .. } => t,
            ref s => panic!("{s:?}"),
        };
        // Passed the bound between t_B and the blow-up time (closed form), to 1e-9 s.
        let t_b = ((1.0 - 1.0 / BOUND) * x0 / (x0 - 1.0)).ln();
        assert!(t >= t_b - 1e-9 && t <= blow_up_time(x0) + 1e-9, "x0 = {x0}: t = {t}, t_B = {t_b}");
    }
    // Every sampled x0 that blows up well within the horizon is listed (once per parameter
    // vector), and none that stays bounded.
    let listed = |x0: f64| why.unstable.iter().filter(|u| u.x0[0] == x0).count();
    let mut x0s = selftrig::seeded::ball_points(1, 48, 2.0, 1);
    x0s.extend(selftrig::seeded::sphere_points(1, 16, 2.0));
    let per_x0 = r.m1.runs / x0s.len();
    for x0 in x0s.iter().map(|x| x[0]) {
        // The sphere of a line is two points, sampled repeatedly.
        let times = x0s.iter().filter(|x| x[0] == x0).count();
        if x0 <= 1.0 {
            assert_eq!(listed(x0), 0, "x0 = {x0} decays");
        } else if blow_up_time(x0) < HORIZON - 0.1 {
            assert_eq!(listed(x0), per_x0 * times, "x0 = {x0} blows up at {}", blow_up_time(x0));
        }
    }
    // The JSON: no M1, said why; the robust strategy's tuning rule is not checked on it.
    let json = serde_json::to_value(r.json()).unwrap();
    assert!(json["M1"].is_null(), "{}", json["M1"]);
    assert_eq!(json["M1_kind"], "unavailable");
    assert_eq!(json["M1_unstable"].as_array().unwrap().len(), why.unstable.len());
    assert_eq!(json["M1_unstable"][0]["status"], "diverged");
    assert!(json["strategies"].as_object().unwrap().is_empty(), "{}", json["strategies"]);
    assert!(r.robust.is_empty());
    let (name, reason) = &r.skipped[0];
    assert_eq!(name, "robust");
    assert!(reason.contains("M1 is unavailable") && reason.contains("not stable on |x| <= 2"), "{reason}");
}

#[test]
fn on_a_stable_region_m1_is_the_closed_form_overshoot() {
    let r = report(&blow_up(0.0), 0.5, 1, None).expect("a design report");
    assert!(r.m1.unstable.is_empty());
    // |x(t)| decays monotonically from |x0| < 1: sup |x(t)| / |x0| = 1.
    let m1 = r.m1.estimate().expect("stable");
    assert!((m1 - 1.0).abs() <= 1e-12, "M1 = {m1}");
    let json = serde_json::to_value(r.json()).unwrap();
    assert_eq!(json["M1_kind"], "estimate");
    assert_eq!(json["M1_unstable"].as_array().map(Vec::len), Some(0));
    assert_eq!(r.robust.len(), 1);
}

#[test]
fn tune_refuses_an_estimate_of_an_unstable_loop() {
    let p = blow_up(0.0);
    let req = TuneRequest { delta: 1.0, h_max: 0.1, radius: Some(2.0), ..TuneRequest::default() };
    let e = tune(&p, &req).expect_err("M1 would be the estimate of a diverging loop");
    let text = e.to_string();
    assert!(text.contains("M1 cannot be estimated over |x| <= 2: the continuous loop is not stable there"), "{text}");
    assert!(text.contains("diverged at t = "), "{text}");
    match e {
        DesignError::UnstableLoop { name, radius, instability } => {
            assert_eq!((name.as_str(), radius), ("M1", 2.0));
            assert!(instability.unstable.iter().all(|u| u.x0[0] > 1.0));
        }
        other => panic!("{other:?}"),
    }
    // With M1 given nothing rests on the estimate: the tuning is made.
    let given = selftrig::design::constants::Given { m1: Some(1.0), ..Default::default() };
    let t = tune(&p, &TuneRequest { given, ..req }).expect("M1 given");
    assert_eq!(t.constants.m1.value, 1.0);
    // On a region where the loop is stable, the estimate is used.
    let t = tune(&p, &TuneRequest { radius: Some(0.5), ..req }).expect("stable on |x| <= 0.5");
    assert!((t.constants.m1.value - 1.0).abs() <= 1e-12);
}

/// `M2` is estimated from the origin under constant disturbances at `+-wbar`: with
/// `wbar = 1`, `xdot = x^2 - x + 1 >= 3/4` has no equilibrium and blows up (within
/// `int dx / (x^2 - x + 1) = 2 pi / sqrt(3) < 5` s), while under `w = -1` the state settles at
/// `(1 - sqrt(5)) / 2`.
#[test]
fn m2_of_a_loop_that_diverges_under_the_disturbance_bound_is_unavailable() {
    let p = blow_up(1.0);
    let r = report(&p, 0.5, 1, None).expect("a design report");
    assert!(r.m1.estimate().is_ok());
    let gain = r.m2.as_ref().expect("a disturbance");
    let why = gain.estimate().expect_err("diverges under w = +1");
    assert!(why.unstable.iter().all(|u| u.w == [1.0] && u.status.word() == "diverged"), "{why}");
    assert_eq!(why.unstable.len() * 2, gain.runs, "every run under +1 diverges, none under -1");
    let json = serde_json::to_value(r.json()).unwrap();
    assert!(json["M2"].is_null());
    assert_eq!(json["M2_unstable"][0]["w"], serde_json::json!([1.0]));
    assert!(r.skipped[0].1.contains("M2 is unavailable"), "{:?}", r.skipped);
    let req = TuneRequest { delta: 1.0, h_max: 0.1, radius: Some(0.5), ..TuneRequest::default() };
    match tune(&p, &req) {
        Err(DesignError::UnstableLoop { name, .. }) => assert_eq!(name.as_str(), "M2"),
        other => panic!("{other:?}"),
    }
}
