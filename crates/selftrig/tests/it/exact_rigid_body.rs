//! The simulator against the exact solution of the rigid body under sample and hold.
//!
//! With `u` held constant, `x1` and `x2` are linear in time and `x3 = x3k + eta int x1 x2` is a
//! cubic, so the state, the cost `J` (a polynomial of degree 6 integrated exactly) and the
//! event times (roots of polynomials in the elapsed time) have closed forms. The reference
//! below propagates these polynomials interval by interval, in plain `f64`, independently of
//! the integrator. Tolerances: cost 1e-8 relative, event times 1e-9 s, as the issue asks.

#![allow(clippy::needless_range_loop)]

use crate::support;
use selftrig::scenario::{from_str, Problem};
use selftrig::sim::{SampleRecorder, Status};
use support::rigid_body::Exact;

fn scenario(strategy: &str, disturbed: bool, horizon: f64, q: f64, r: f64) -> Problem {
    let (dist, dyn2, dsec) = if disturbed {
        ("disturbances = [\"w\"]", "u2 + w", "[disturbances.w]\nbound = 0.6\nprofile = [{ from = 0.74, to = 0.892, value = 0.6 }]\n")
    } else {
        ("", "u2", "")
    };
    let text = format!(
        r#"
name = "exact"
[model]
states = ["x1", "x2", "x3"]
inputs = ["u1", "u2"]
{dist}
dynamics = ["u1", "{dyn2}", "eta*x1*x2"]
[model.parameters.eta]
nominal = 1.0
actual = 8.0
range = [1.0, 8.2]
[controller]
law = ["-x1*x2 - 2*x2*x3 - x1 - x3", "2*x1*x2*x3 + 3*x3^2 - x2"]
{dsec}
[simulation]
horizon = {horizon}
state_weight = {q}
input_weight = {r}
rtol = 1e-12
atol = 1e-14
[initial_conditions]
points = [[0.6, -0.5, 0.4]]
[[strategy]]
name = "s"
{strategy}
"#
    );
    from_str(&text, "exact.toml").unwrap_or_else(|e| panic!("{e}"))
}

fn simulate(p: &Problem) -> (selftrig::sim::RunResult, Vec<(f64, Vec<f64>)>) {
    let sim = p.simulator();
    let mut rec = SampleRecorder::default();
    let r = sim.run(&p.strategies[0].strategy, &p.initial_conditions[0], &mut rec);
    (r, rec.samples)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn periodic_cost_matches_closed_form() {
    for (disturbed, q, r) in [(false, 1.0, 1.0), (true, 2.0, 0.5)] {
        let period = 0.037;
        let horizon = 2.0;
        let p = scenario(&format!("kind = \"periodic\"\nperiod = {period}"), disturbed, horizon, q, r);
        let (res, samples) = simulate(&p);
        assert_eq!(res.status, Status::Ok);
        let ex = Exact { eta: 8.0, w: disturbed.then_some((0.74, 0.892, 0.6)), q, r };
        let (mut t, mut x, mut cost): (f64, [f64; 3], f64) = (0.0, [0.6, -0.5, 0.4], 0.0);
        let mut k = 0;
        while t < horizon {
            let t_next = ((k + 1) as f64 * period).min(horizon);
            let (xn, c) = ex.advance(t, x, Exact::control(&x), t_next - t);
            x = xn;
            cost += c;
            t = t_next;
            k += 1;
        }
        // Sample times: k * period, to rounding of the accumulated sum.
        assert_eq!(samples.len(), k);
        for (j, (ts, _)) in samples.iter().enumerate() {
            assert!((ts - j as f64 * period).abs() < 1e-12);
        }
        assert!(rel(res.cost, cost) < 1e-8, "cost {} vs exact {cost}", res.cost);
        for i in 0..3 {
            assert!((res.final_state[i] - x[i]).abs() < 1e-8, "state {i}");
        }
    }
}

#[test]
fn robust_sampler_cost_and_instants_match_closed_form() {
    let nu: [f64; 4] = [0.42, 61.1945, 10.0, 1e-6];
    let horizon = 1.0;
    let p = scenario(&format!("kind = \"robust\"\nnu = {nu:?}"), true, horizon, 1.0, 1.0);
    let (res, samples) = simulate(&p);
    assert_eq!(res.status, Status::Ok);
    let ex = Exact { eta: 8.0, w: Some((0.74, 0.892, 0.6)), q: 1.0, r: 1.0 };
    let (mut t, mut x, mut cost): (f64, [f64; 3], f64) = (0.0, [0.6, -0.5, 0.4], 0.0);
    let mut times = Vec::new();
    while t < horizon {
        times.push(t);
        let r = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
        let h = (nu[0] / (nu[2] * r + nu[3])).ln_1p() / nu[1];
        let t_next = (t + h).min(horizon);
        let (xn, c) = ex.advance(t, x, Exact::control(&x), t_next - t);
        x = xn;
        cost += c;
        t = t_next;
    }
    assert_eq!(samples.len(), times.len());
    for (s, t) in samples.iter().zip(&times) {
        assert!((s.0 - t).abs() < 1e-9, "instant {} vs {t}", s.0);
    }
    assert!(rel(res.cost, cost) < 1e-8, "cost {} vs exact {cost}", res.cost);
    assert_eq!(res.updates as usize, times.len());
}

/// First root in `(0, hmax]` of `g`, which is negative at 0: scan then bisect.
fn first_root(g: impl Fn(f64) -> f64, hmax: f64) -> Option<f64> {
    let n = 200_000;
    let mut a = 0.0;
    for i in 1..=n {
        let b = hmax * i as f64 / n as f64;
        if g(b) >= 0.0 {
            let (mut lo, mut hi) = (a, b);
            for _ in 0..200 {
                let m = 0.5 * (lo + hi);
                if g(m) >= 0.0 {
                    hi = m;
                } else {
                    lo = m;
                }
            }
            return Some(hi);
        }
        a = b;
    }
    None
}

fn check_event_rule(strategy: &str, g: impl Fn(&[f64; 3], &[f64; 3]) -> f64) {
    let horizon = 1.5;
    let p = scenario(strategy, false, horizon, 1.0, 1.0);
    let (res, samples) = simulate(&p);
    assert_eq!(res.status, Status::Ok);
    let ex = Exact { eta: 8.0, w: None, q: 1.0, r: 1.0 };
    let (mut t, mut x, mut cost): (f64, [f64; 3], f64) = (0.0, [0.6, -0.5, 0.4], 0.0);
    let mut times = vec![0.0];
    loop {
        let u = Exact::control(&x);
        let pc = ex.pieces(&x, u, 0.0);
        let xk = x;
        let at = |s: f64| [pc[0].eval(s), pc[1].eval(s), pc[2].eval(s)];
        let hit = first_root(|s| g(&xk, &at(s)), horizon - t);
        match hit {
            Some(h) if t + h < horizon => {
                let (xn, c) = ex.advance(t, x, u, h);
                x = xn;
                cost += c;
                t += h;
                times.push(t);
            }
            _ => {
                let (xn, c) = ex.advance(t, x, u, horizon - t);
                x = xn;
                cost += c;
                break;
            }
        }
    }
    assert!(times.len() > 5, "too few events to test: {}", times.len());
    assert_eq!(samples.len(), times.len(), "number of events");
    for (s, t) in samples.iter().zip(&times) {
        assert!((s.0 - t).abs() < 1e-9, "event at {} vs exact {t}", s.0);
    }
    assert!(rel(res.cost, cost) < 1e-8, "cost {} vs exact {cost}", res.cost);
    for i in 0..3 {
        assert!((res.final_state[i] - x[i]).abs() < 1e-8, "final state {i}");
    }
}

#[test]
fn lebesgue_event_times_match_closed_form() {
    check_event_rule("kind = \"event\"\nrule = \"lebesgue\"\ndelta = 0.05", |xk, x| {
        let e2: f64 = (0..3).map(|i| (xk[i] - x[i]).powi(2)).sum();
        e2 - 0.05 * 0.05
    });
}

#[test]
fn relative_event_times_match_closed_form() {
    check_event_rule("kind = \"event\"\nrule = \"relative\"\nc = 0.079", |xk, x| {
        let e2: f64 = (0..3).map(|i| (xk[i] - x[i]).powi(2)).sum();
        let x2: f64 = x.iter().map(|v| v * v).sum();
        e2 - 0.079 * 0.079 * x2
    });
}

#[test]
fn custom_event_times_match_closed_form() {
    // gamma = |x1_k - x1| + |x3 - x3_k| - 0.03: rises through zero.
    check_event_rule("kind = \"event\"\nrule = \"custom\"\ngamma = \"abs(x1_k - x1) + abs(x3 - x3_k) - 0.03\"", |xk, x| {
        (xk[0] - x[0]).abs() + (x[2] - xk[2]).abs() - 0.03
    });
}

/// The grid of `GridRecorder` (the dense output at `t_j = j dt`) against the closed form
/// between samples: states and inputs to 1e-8 (the run's tolerances are rtol 1e-12, atol
/// 1e-14; the interpolant is of order 4). The input at `t_j` is that of the hold containing
/// `t_j`, the new one at a sampling instant.
#[test]
fn dense_grid_matches_closed_form_between_samples() {
    use selftrig::sim::GridRecorder;
    let nu: [f64; 4] = [0.42, 61.1945, 10.0, 1e-6];
    let (horizon, dt) = (1.0, 0.01);
    let p = scenario(&format!("kind = \"robust\"\nnu = {nu:?}"), true, horizon, 1.0, 1.0);
    let sim = p.simulator();
    let mut rec = GridRecorder::new(dt, horizon, 3, 2);
    let res = sim.run(&p.strategies[0].strategy, &p.initial_conditions[0], &mut rec);
    assert_eq!(res.status, Status::Ok);
    let g = &rec.grid;
    assert_eq!(g.t.len(), 101, "0, 0.01, ..., 1.0");
    assert_eq!((g.t[0], g.t[100]), (0.0, 1.0));
    // The exact samples.
    let ex = Exact { eta: 8.0, w: Some((0.74, 0.892, 0.6)), q: 1.0, r: 1.0 };
    let (mut t, mut x): (f64, [f64; 3]) = (0.0, [0.6, -0.5, 0.4]);
    let mut holds = Vec::new();
    while t < horizon {
        let r = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
        let h = (nu[0] / (nu[2] * r + nu[3])).ln_1p() / nu[1];
        holds.push((t, x));
        let t_next = (t + h).min(horizon);
        x = ex.advance(t, x, Exact::control(&x), t_next - t).0;
        t = t_next;
    }
    for (j, &tj) in g.t.iter().enumerate() {
        assert_eq!(tj, (j as f64 * dt).min(horizon));
        let &(tk, xk) = holds.iter().rev().find(|(tk, _)| *tk <= tj).unwrap();
        let u = Exact::control(&xk);
        let xe = ex.advance(tk, xk, u, tj - tk).0;
        for i in 0..3 {
            assert!((g.x[3 * j + i] - xe[i]).abs() < 1e-8, "x{} at t = {tj}: {} vs {}", i + 1, g.x[3 * j + i], xe[i]);
        }
        for i in 0..2 {
            assert!((g.u[2 * j + i] - u[i]).abs() < 1e-8, "u{} at t = {tj}", i + 1);
        }
    }
    assert_eq!(rec.samples.len(), holds.len());
}

/// Under continuous control the grid's input is `kappa(x(t_j))` of the grid's own state.
#[test]
fn dense_grid_of_continuous_control_applies_kappa_of_the_state() {
    use selftrig::sim::GridRecorder;
    let p = scenario("kind = \"continuous\"", false, 1.0, 1.0, 1.0);
    let mut rec = GridRecorder::new(0.03, 1.0, 3, 2);
    let res = p.simulator().run(&p.strategies[0].strategy, &p.initial_conditions[0], &mut rec);
    assert_eq!(res.status, Status::Ok);
    let g = &rec.grid;
    assert_eq!(g.t.len(), 34, "0, 0.03, ..., 0.99: 1.0 is not on the grid");
    for j in 0..g.t.len() {
        let x = [g.x[3 * j], g.x[3 * j + 1], g.x[3 * j + 2]];
        let u = Exact::control(&x);
        assert!((g.u[2 * j] - u[0]).abs() < 1e-12 && (g.u[2 * j + 1] - u[1]).abs() < 1e-12);
    }
}
