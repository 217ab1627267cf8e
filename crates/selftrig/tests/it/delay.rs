//! `certify --delay D --losses M` against an exact reference: the scalar loop `x' = u`,
//! `u = -lambda x_applied` under the robust sampler's claim `|x_k - x(t)| <= limit`
//! (`limit = delta / L`). Over one hold with the previous sample `x_{k-1}` in force for the
//! first `D` seconds (the claim's premise: `|x_{k-1} - x_k| <= limit`) and `x_k` until
//! `h(x_k) + M h(0) + D`, the deviation is linear in time and largest at the end:
//! `lambda (|x_k| + limit) D + lambda |x_k| (h(x_k) + M h(0))` (signs aligned). So the claim
//! holds on `|x_k| <= R` exactly when that is at most `limit` for every `|x_k| <= R`.

use selftrig::certify::{certify, CertifyOptions, Verdict};
use selftrig_sampler::Universal;

const LAMBDA: f64 = 2.0;
const DELTA: f64 = 1.0;
/// `h(1) = 0.5 ln(1 + 0.443/2) = 0.100` s, `h(0) = 0.183` s.
const NU: [f64; 4] = [0.443, 2.0, 1.0, 1.0];
const RADIUS: f64 = 1.0;

fn scalar_loop() -> selftrig::scenario::Problem {
    let text = format!(
        r#"name = "scalar"
[model]
states = ["x"]
inputs = ["u"]
dynamics = ["u"]
[controller]
law = ["-{LAMBDA:?}*x"]
[simulation]
horizon = 1.0
[initial_conditions]
points = [[1.0]]
[[strategy]]
name = "robust"
kind = "robust"
nu = {NU:?}
L = {LAMBDA:?}
delta = {DELTA:?}
"#
    );
    selftrig::scenario::from_str(&text, "scalar.toml").unwrap()
}

/// The largest delay for which the exact single-hold deviation keeps the claim on
/// `|x_k| <= R` with at most `losses` losses (minimum over a fine grid of `|x_k|`, and the
/// expression is smooth: the grid's minimum is within 1e-6 of the true one).
fn exact_tolerance(losses: u32, radius: f64) -> f64 {
    let s = Universal::new(NU).unwrap();
    let limit = DELTA / LAMBDA;
    (0..=100_000)
        .map(|i| {
            let r = radius * f64::from(i) / 100_000.0;
            let held = s.interval(r) + f64::from(losses) * s.h_max();
            (limit - LAMBDA * r * held) / (LAMBDA * (r + limit))
        })
        .fold(f64::INFINITY, f64::min)
}

fn options(delay: f64, losses: u32) -> CertifyOptions {
    options_on(delay, losses, RADIUS)
}

fn options_on(delay: f64, losses: u32, radius: f64) -> CertifyOptions {
    CertifyOptions { delay: Some(delay), losses: Some(losses), max_boxes: 4000, threads: Some(1), ..CertifyOptions::new(radius) }
}

#[test]
fn a_delay_above_the_exact_tolerance_is_never_proved() {
    let p = scalar_loop();
    for (losses, radius) in [(0, RADIUS), (1, 0.7)] {
        let exact = exact_tolerance(losses, radius);
        assert!(exact > 0.0, "the claim holds without delay");
        for factor in [1.001, 1.2, 2.0] {
            let r = certify(&p, &options_on(factor * exact, losses, radius)).unwrap();
            assert_ne!(r.strategies[0].verdict, Verdict::Proved, "proved at {factor} x the exact tolerance {exact} ({losses} losses)");
        }
    }
    // One loss on |x_k| <= 1: the exact deviation exceeds the claim even without delay.
    assert!(exact_tolerance(1, RADIUS) < 0.0);
    let r = certify(&p, &options(0.0, 1)).unwrap();
    assert_ne!(r.strategies[0].verdict, Verdict::Proved);
}

#[test]
fn a_delay_within_the_tolerance_is_proved() {
    let p = scalar_loop();
    let exact = exact_tolerance(0, RADIUS);
    // Each packet must arrive before the next sample: exact is about h(R) = 0.1 s here.
    let s = Universal::new(NU).unwrap();
    assert!(0.95 * exact < s.interval(RADIUS));
    // Two phases (the hull of both inputs on [0, D], then kappa(x_k) from e(D)): measured,
    // bisection proves up to 0.9996 of the exact tolerance; 0.95 of it is proved here.
    let r = certify(&p, &options(0.95 * exact, 0)).unwrap();
    let c = &r.strategies[0];
    assert_eq!(c.verdict, Verdict::Proved, "{c:?}");
    assert!(c.worst_ratio.unwrap() <= 1.0);
    let n = r.network.unwrap();
    assert_eq!((n.delay, n.losses), (0.95 * exact, 0));
    // A delay above the shortest hold h(R) is not proved, even where the claim would hold.
    let r = certify(&p, &options(1.05 * s.interval(RADIUS), 0)).unwrap();
    assert_ne!(r.strategies[0].verdict, Verdict::Proved);
    // One loss and a delay on |x_k| <= 0.7, where the exact deviation keeps the claim up to
    // exact_tolerance(1, 0.7) = 0.0338 s (measured: proved up to 0.9999 of it).
    let exact1 = exact_tolerance(1, 0.7);
    for d in [0.0, 0.95 * exact1] {
        let r = certify(&p, &options_on(d, 1, 0.7)).unwrap();
        assert_eq!(r.strategies[0].verdict, Verdict::Proved, "{d}: {:?}", r.strategies[0]);
    }
}

#[test]
fn no_network_is_todays_report() {
    let p = scalar_loop();
    let plain = certify(&p, &CertifyOptions { threads: Some(1), max_boxes: 4000, ..CertifyOptions::new(RADIUS) }).unwrap();
    assert_eq!(plain.network, None);
    let json = serde_json::to_string(&plain).unwrap();
    assert!(!json.contains("\"network\""), "{json}");
}

#[test]
fn bad_network_options_are_refused() {
    let p = scalar_loop();
    for d in [-1e-3, f64::NAN, f64::INFINITY] {
        let e = certify(&p, &options(d, 0)).unwrap_err();
        assert!(e.to_string().contains("delay"), "{e}");
    }
    assert!(certify(&p, &options(0.0, u32::MAX)).unwrap_err().to_string().contains("losses"));
}
