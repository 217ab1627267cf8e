//! `certify`: soundness first. Enclosures against the rigid body's closed form under hold,
//! verdicts against exact references, and refutations confirmed.

#![allow(clippy::needless_range_loop)] // index loops over the three states mirror the formulas

use selftrig::certify::{certify, enclosure, CertifyOptions, Verdict};
use selftrig::seeded::SplitMix64;
use selftrig_expr::Interval;

/// The rigid body of the paper with Table 1's robust sampler and its claim (`L`, `delta`),
/// with `nu` and an optional additive disturbance on `x2dot` of bound `w`.
fn rigid_body(nu: [f64; 4], w: f64) -> selftrig::scenario::Problem {
    let (dist, plus_w, section) =
        if w > 0.0 { ("disturbances = [\"w\"]\n", " + w", format!("[disturbances.w]\nbound = {w}\n")) } else { ("", "", String::new()) };
    let text = format!(
        r#"name = "rb"
{model}
{section}
[simulation]
horizon = 1.0
rtol = 1e-10
atol = 1e-12
[initial_conditions]
points = [[1.0, 0.0, 0.0]]
[[strategy]]
name = "robust"
kind = "robust"
nu = {nu:?}
L = 61.1945
delta = 2.8
"#,
        model = rigid_body_model(dist, plus_w)
    );
    selftrig::scenario::from_str(&text, "rb.toml").unwrap()
}

/// The rigid body's `[model]` and `[controller]` (the erratum's `+ 3 x3^2`), with optional
/// disturbance declarations and a term added to `x2dot`.
fn rigid_body_model(disturbances: &str, plus_w: &str) -> String {
    format!(
        r#"[model]
states = ["x1", "x2", "x3"]
inputs = ["u1", "u2"]
{disturbances}dynamics = ["u1", "u2{plus_w}", "eta*x1*x2"]
[model.parameters.eta]
nominal = 1.0
actual = 8.0
range = [1.0, 8.2]
[controller]
law = ["-x1*x2 - 2*x2*x3 - x1 - x3", "2*x1*x2*x3 + 3*x3^2 - x2"]"#
    )
}

/// The exact deviation of the rigid body under the held input `u = kappa(x_k)` with a
/// constant disturbance `w` on `x2dot`: `x1, x2` move linearly, `x3dot = eta x1 x2` is a cubic.
fn exact_deviation(xk: [f64; 3], eta: f64, w: f64, t: f64) -> [f64; 3] {
    let [x1, x2, x3] = xk;
    let u1 = -x1 * x2 - 2.0 * x2 * x3 - x1 - x3;
    let u2 = 2.0 * x1 * x2 * x3 + 3.0 * x3 * x3 - x2 + w;
    [u1 * t, u2 * t, eta * (x1 * x2 * t + (x1 * u2 + x2 * u1) * t * t / 2.0 + u1 * u2 * t * t * t / 3.0)]
}

fn ball_point(rng: &mut SplitMix64, r: f64) -> [f64; 3] {
    loop {
        let x = [r * (2.0 * rng.uniform() - 1.0), r * (2.0 * rng.uniform() - 1.0), r * (2.0 * rng.uniform() - 1.0)];
        if x.iter().map(|v| v * v).sum::<f64>() <= r * r {
            return x;
        }
    }
}

#[test]
fn every_enclosure_contains_the_exact_deviation() {
    // with a disturbance (first order) and without (Taylor orders 1 to 8)
    let with_w = rigid_body([0.42, 61.1945, 10.0, 1e-6], 0.6);
    let without = rigid_body([0.42, 61.1945, 10.0, 1e-6], 0.0);
    let mut rng = SplitMix64(7);
    let eta = [Interval::new(1.0, 8.2)];
    let mut enclosed = 0;
    for case in 0..400 {
        let (p, wbar) = if case % 2 == 0 { (&with_w, 0.6) } else { (&without, 0.0) };
        let w: Vec<Interval> = if wbar > 0.0 { vec![Interval::new(-wbar, wbar)] } else { vec![] };
        let c = ball_point(&mut rng, 3.0);
        let half = [0.3, 0.05, 0.01, 0.001][case / 2 % 4];
        let xb: Vec<Interval> = c.iter().map(|v| Interval::new(v - half, v + half)).collect();
        let t_end = [1e-4, 1e-3, 5e-3, 2e-2][case / 8 % 4];
        let order = 1 + case / 32 % 8;
        let Some(steps) = enclosure::deviation(&p.model, &xb, &eta, &w, t_end, t_end / 3.0, order) else {
            continue;
        };
        enclosed += 1;
        assert!((steps.last().unwrap().t1 - t_end).abs() <= 1e-15 * t_end.max(1.0));
        for k in 0..51 {
            let xk: [f64; 3] = std::array::from_fn(|i| xb[i].lo + (xb[i].hi - xb[i].lo) * rng.uniform());
            let e = if k == 0 { 8.2 } else { rng.uniform() * 7.2 + 1.0 };
            let wv = wbar * (2.0 * rng.uniform() - 1.0);
            let t = if k == 0 { t_end } else { t_end * rng.uniform() };
            let exact = exact_deviation(xk, e, wv, t);
            let step = steps.iter().find(|s| s.t0 <= t && t <= s.t1).unwrap();
            for i in 0..3 {
                // the exact value is computed in f64: allow its rounding (1e-12 relative)
                let tol = 1e-12 * exact[i].abs() + 1e-300;
                assert!(
                    step.range[i].lo - tol <= exact[i] && exact[i] <= step.range[i].hi + tol,
                    "case {case} (order {order}): e{i}({t}) = {} not in {:?} (x_k = {xk:?}, eta = {e}, w = {wv})",
                    exact[i],
                    step.range[i]
                );
                if k == 0 {
                    let last = steps.last().unwrap();
                    assert!(last.end[i].lo - tol <= exact[i] && exact[i] <= last.end[i].hi + tol, "case {case}: end");
                }
            }
        }
    }
    assert!(enclosed >= 300, "only {enclosed} of 400 cases enclosed");
}

/// The exact worst ratio `L |e(t)| / delta` at `x_k` over `t` in `[0, h(x_k)]` and the ends of
/// the eta range (the deviation's norm is checked on a grid of 200 instants).
fn exact_ratio(nu: [f64; 4], xk: [f64; 3], w: f64) -> f64 {
    let r = xk.iter().map(|v| v * v).sum::<f64>().sqrt();
    let h = (nu[0] / (nu[2] * r + nu[3])).ln_1p() / nu[1];
    let mut worst: f64 = 0.0;
    for eta in [1.0, 8.2] {
        for wv in [-w, 0.0, w] {
            for k in 0..=200 {
                let e = exact_deviation(xk, eta, wv, h * k as f64 / 200.0);
                worst = worst.max(61.1945 * e.iter().map(|v| v * v).sum::<f64>().sqrt() / 2.8);
            }
        }
    }
    worst
}

#[test]
fn the_papers_tunings_are_proved_and_the_exact_ratio_agrees() {
    for (nu, w, radius) in [([0.42, 61.1945, 10.0, 1e-6], 0.0, 1.5), ([0.42, 61.1945, 10.0, 1e-6], 0.0, 5.0), ([0.14, 61.1945, 3.3, 7.86], 0.6, 1.5)] {
        let p = rigid_body(nu, w);
        let rep = certify(&p, &CertifyOptions::new(radius)).unwrap();
        let s = &rep.strategies[0];
        assert_eq!(s.verdict, Verdict::Proved, "{nu:?} on R = {radius}");
        assert_eq!(s.proved_fraction, 1.0);
        let bound = s.worst_ratio.unwrap();
        // soundness: the certified bound is above the exact ratio at every sampled x_k
        let mut rng = SplitMix64(3);
        for _ in 0..3000 {
            let x = ball_point(&mut rng, radius);
            let exact = exact_ratio(nu, x, w);
            assert!(exact <= bound, "exact ratio {exact} at {x:?} above the certified bound {bound}");
        }
    }
}

#[test]
fn a_false_claim_is_never_proved_and_is_refuted_with_a_real_witness() {
    // nu0 a hundred times too large
    let nu = [42.0, 61.1945, 10.0, 1e-6];
    let p = rigid_body(nu, 0.0);
    let mut o = CertifyOptions::new(1.5);
    o.max_boxes = 20_000;
    let rep = certify(&p, &o).unwrap();
    let s = &rep.strategies[0];
    assert_eq!(s.verdict, Verdict::Refuted);
    assert!(s.proved_fraction < 1.0);
    let w = s.witness.as_ref().unwrap();
    let xk = [w.x_k[0], w.x_k[1], w.x_k[2]];
    // the closed form confirms it: the deviation at the witness's instant exceeds delta / L
    let e = exact_deviation(xk, w.parameters["eta"], 0.0, w.t);
    let ratio = 61.1945 * e.iter().map(|v| v * v).sum::<f64>().sqrt() / 2.8;
    assert!(ratio > 1.0 && (ratio - w.ratio).abs() < 1e-6 * ratio, "closed form {ratio}, witness {}", w.ratio);
}

#[test]
fn a_claim_slightly_false_somewhere_is_not_proved() {
    // Choose nu0 so that the exact worst ratio on R = 1.5 is just above 1: scale Table 1's
    // nu0 up until a sampled point violates, then certify must not prove it.
    let mut rng = SplitMix64(11);
    let pts: Vec<[f64; 3]> = (0..400).map(|_| ball_point(&mut rng, 1.5)).collect();
    let mut nu0 = 0.42;
    let worst = |nu0: f64| pts.iter().map(|x| exact_ratio([nu0, 61.1945, 10.0, 1e-6], *x, 0.0)).fold(0.0, f64::max);
    while worst(nu0) <= 1.02 {
        nu0 *= 1.05;
    }
    let p = rigid_body([nu0, 61.1945, 10.0, 1e-6], 0.0);
    let mut o = CertifyOptions::new(1.5);
    o.max_boxes = 20_000;
    let s = &certify(&p, &o).unwrap().strategies[0];
    assert_ne!(s.verdict, Verdict::Proved, "nu0 = {nu0}: exact ratio {} > 1", worst(nu0));
}

use selftrig::certify::timing::{timing, TimingOptions};
use selftrig::certify::Claim;

#[test]
fn timing_brackets_the_exact_event_time_of_the_rigid_body() {
    let p = rigid_body([0.42, 61.1945, 10.0, 1e-6], 0.0);
    let limit = 2.8 / 61.1945;
    let t = timing(&p, Claim::Deviation { limit }, &TimingOptions { depth: 6, cap: 0.5, order: 4, ..TimingOptions::new(1.5) });
    assert!(!t.regions.is_empty());
    let mut rng = SplitMix64(5);
    let norm = |e: [f64; 3]| e.iter().map(|v| v * v).sum::<f64>().sqrt();
    let mut checked = 0;
    for r in t.regions.iter().step_by(7) {
        for _ in 0..20 {
            let xk: [f64; 3] = std::array::from_fn(|i| r.lower[i] + (r.upper[i] - r.lower[i]) * rng.uniform());
            let eta = 1.0 + 7.2 * rng.uniform();
            // the rule does not fire before tau_lo: |e| < limit on a fine grid of [0, tau_lo]
            for k in 0..=100 {
                let s = r.tau_lo * k as f64 / 100.0;
                assert!(norm(exact_deviation(xk, eta, 0.0, s)) < limit * (1.0 + 1e-12), "fires before tau_lo at {xk:?}");
            }
            // it has fired by tau_hi: somewhere on [0, tau_hi] |e| reaches the limit
            if let Some(hi) = r.tau_hi {
                let fired = (0..=2000).any(|k| norm(exact_deviation(xk, eta, 0.0, hi * k as f64 / 2000.0)) >= limit * (1.0 - 1e-9));
                assert!(fired, "not fired by tau_hi = {hi} at {xk:?}, eta = {eta}");
            }
            checked += 1;
        }
    }
    assert!(checked > 1000);
}

/// `xdot = -x + u`, `u = -2 x_k`: `e(t) = -3 x_k (1 - e^{-t})`, so `|e| = D` first at
/// `t = -ln(1 - D / (3 |x_k|))` when `3 |x_k| > D`, never otherwise.
fn linear_plant() -> selftrig::scenario::Problem {
    let text = r#"name = "lin"
[model]
states = ["x"]
inputs = ["u"]
dynamics = ["-x + u"]
[controller]
law = ["-2*x"]
[simulation]
horizon = 1.0
[initial_conditions]
points = [[1.0]]
[[strategy]]
name = "p"
kind = "periodic"
period = 0.01
"#;
    selftrig::scenario::from_str(text, "lin.toml").unwrap()
}

#[test]
fn timing_on_a_linear_plant_is_sound_and_tight() {
    let p = linear_plant();
    let d = 0.1;
    let t = timing(&p, Claim::Deviation { limit: d }, &TimingOptions { depth: 6, cap: 5.0, order: 4, ..TimingOptions::new(2.0) });
    let exact = |x: f64| if 3.0 * x.abs() > d { -(1.0 - d / (3.0 * x.abs())).ln() } else { f64::INFINITY };
    let mut ratios = Vec::new();
    for r in &t.regions {
        let (lo, hi) = (r.lower[0], r.upper[0]);
        // the exact minimum and maximum over the box are at its ends (|x_k| largest, smallest)
        let far = lo.abs().max(hi.abs());
        let near = if lo <= 0.0 && hi >= 0.0 { 0.0 } else { lo.abs().min(hi.abs()) };
        let (t_min, t_max) = (exact(far), exact(near));
        assert!(r.tau_lo <= t_min, "tau_lo {} above the exact minimum {t_min} on [{lo}, {hi}]", r.tau_lo);
        if let Some(h) = r.tau_hi {
            assert!(h >= t_max, "tau_hi {h} below the exact maximum {t_max} on [{lo}, {hi}]");
        }
        if t_min.is_finite() && t_min < 5.0 {
            ratios.push(r.tau_lo / t_min);
        }
    }
    let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
    eprintln!("linear plant: mean tau_lo / exact minimum over {} boxes = {mean:.3}", ratios.len());
    assert!(mean >= 0.5, "mean tau_lo / exact minimum = {mean}");
}

/// The rigid body under a homogeneous sampler that stands for the relative rule
/// `|x_k - x| <= 0.079 |x|` (`tau_star`, `alpha = 2`).
fn relative_rigid_body(tau_star: f64) -> selftrig::scenario::Problem {
    let text = format!(
        r#"name = "rb-rel"
{}
[simulation]
horizon = 1.0
[initial_conditions]
points = [[1.0, 0.0, 0.0]]
[[strategy]]
name = "h"
kind = "homogeneous"
tau_star = {tau_star:?}
alpha = 2.0
rule = "relative"
c = 0.079
"#,
        rigid_body_model("", "")
    );
    selftrig::scenario::from_str(&text, "rel.toml").unwrap()
}

/// The exact worst `|e(t)| / (0.079 |x_k + e(t)|)` over `[0, h(x_k)]` (200 instants) and the
/// ends of the eta range.
fn exact_relative_ratio(tau_star: f64, xk: [f64; 3]) -> f64 {
    let r2: f64 = xk.iter().map(|v| v * v).sum();
    let h = tau_star / (1.0 + r2);
    let mut worst: f64 = 0.0;
    for eta in [1.0, 8.2] {
        for k in 1..=200 {
            let e = exact_deviation(xk, eta, 0.0, h * k as f64 / 200.0);
            let x: Vec<f64> = (0..3).map(|i| xk[i] + e[i]).collect();
            let n = |v: &[f64]| v.iter().map(|a| a * a).sum::<f64>().sqrt();
            worst = worst.max(n(&e) / (0.079 * n(&x)));
        }
    }
    worst
}

#[test]
fn relative_claims_are_proved_at_the_origin_by_scaling_and_only_when_true() {
    // tau_star = 2 ms: proved on the whole ball, the origin included, and the certified bound
    // is above the exact ratio everywhere, down to |x_k| = 1e-6
    let p = relative_rigid_body(0.002);
    let s = &certify(&p, &CertifyOptions::new(1.5)).unwrap().strategies[0];
    assert_eq!(s.verdict, Verdict::Proved, "{}", s.origin);
    let bound = s.worst_ratio.unwrap();
    let mut rng = SplitMix64(9);
    for k in 0..2000 {
        let scale = [1.5, 0.1, 1e-3, 1e-6][k % 4];
        let x = ball_point(&mut rng, scale);
        let exact = exact_relative_ratio(0.002, x);
        assert!(exact <= bound, "exact {exact} above the certified {bound} at {x:?}");
    }
    // A tau_star that violates the rule near the origin (the linearisation alone breaks it):
    // never proved.
    let mut tau = 0.002;
    let near: Vec<[f64; 3]> = (0..200).map(|_| ball_point(&mut rng, 1e-4)).collect();
    while near.iter().map(|x| exact_relative_ratio(tau, *x)).fold(0.0, f64::max) <= 1.02 {
        tau *= 1.1;
    }
    let p = relative_rigid_body(tau);
    let mut o = CertifyOptions::new(1.5);
    o.max_boxes = 20_000;
    let s = &certify(&p, &o).unwrap().strategies[0];
    assert_ne!(s.verdict, Verdict::Proved, "tau_star = {tau} violates near the origin");
}

/// A damped oscillator `x1' = x2`, `x2' = -x1 - 0.5 x2 + u` with `u = -x1_k - x2_k` held: the
/// deviation is `e(t) = (e^{At} - I) x_k + (int_0^t e^{As} ds) b u`, computed here by the
/// exponential series (60 terms, `|A t| <= 6`: terms below 1e-30 of the sum).
fn oscillator_deviation(xk: [f64; 2], t: f64) -> [f64; 2] {
    let a = [[0.0, 1.0], [-1.0, -0.5]];
    let u = -xk[0] - xk[1];
    // sum_k A^k t^k / k! and sum_k A^k t^(k+1) / (k+1)!
    let mut term = [[1.0, 0.0], [0.0, 1.0]];
    let mut exp = [[0.0; 2]; 2];
    let mut int = [[0.0; 2]; 2];
    for k in 0..60 {
        for i in 0..2 {
            for j in 0..2 {
                exp[i][j] += term[i][j];
                int[i][j] += term[i][j] * t / (k + 1) as f64;
            }
        }
        let mut next = [[0.0; 2]; 2];
        for i in 0..2 {
            for j in 0..2 {
                next[i][j] = (a[i][0] * term[0][j] + a[i][1] * term[1][j]) * t / (k + 1) as f64;
            }
        }
        term = next;
    }
    std::array::from_fn(|i| exp[i][0] * xk[0] + exp[i][1] * xk[1] - xk[i] + int[i][1] * u)
}

#[test]
fn timing_on_a_linear_oscillator_brackets_the_exact_event_times() {
    let text = r#"name = "osc"
[model]
states = ["x1", "x2"]
inputs = ["u"]
dynamics = ["x2", "-x1 - 0.5*x2 + u"]
[controller]
law = ["-x1 - x2"]
[simulation]
horizon = 1.0
[initial_conditions]
points = [[1.0, 0.0]]
[[strategy]]
name = "p"
kind = "periodic"
period = 0.01
"#;
    let p = selftrig::scenario::from_str(text, "osc.toml").unwrap();
    let d = 0.1;
    let t = timing(&p, Claim::Deviation { limit: d }, &TimingOptions { depth: 6, cap: 3.0, order: 4, ..TimingOptions::new(2.0) });
    let norm = |e: [f64; 2]| e.iter().map(|v| v * v).sum::<f64>().sqrt();
    // the exact first time |e| reaches d, on a grid of 3000 steps refined by bisection
    let first_event = |x: [f64; 2]| -> f64 {
        let n = 3000;
        for k in 1..=n {
            let (t0, t1) = (3.0 * (k - 1) as f64 / n as f64, 3.0 * k as f64 / n as f64);
            if norm(oscillator_deviation(x, t1)) >= d {
                let (mut lo, mut hi) = (t0, t1);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if norm(oscillator_deviation(x, mid)) >= d {
                        hi = mid
                    } else {
                        lo = mid
                    }
                }
                return hi;
            }
        }
        f64::INFINITY
    };
    let mut rng = SplitMix64(21);
    let mut ratios = Vec::new();
    for r in &t.regions {
        let mut min_event = f64::INFINITY;
        for k in 0..25 {
            let x: [f64; 2] = if k < 4 {
                [if k & 1 == 0 { r.lower[0] } else { r.upper[0] }, if k & 2 == 0 { r.lower[1] } else { r.upper[1] }]
            } else {
                std::array::from_fn(|i| r.lower[i] + (r.upper[i] - r.lower[i]) * rng.uniform())
            };
            let te = first_event(x);
            assert!(r.tau_lo <= te * (1.0 + 1e-9), "tau_lo {} after the exact event {te} at {x:?}", r.tau_lo);
            if let Some(h) = r.tau_hi {
                assert!(h >= te * (1.0 - 1e-9), "tau_hi {h} before the exact event {te} at {x:?}");
            }
            min_event = min_event.min(te);
        }
        if min_event < 3.0 {
            ratios.push(r.tau_lo / min_event);
        }
    }
    let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
    eprintln!("oscillator: mean tau_lo / sampled exact minimum over {} boxes = {mean:.3}", ratios.len());
    assert!(mean >= 0.5, "mean tau_lo / exact minimum = {mean}");
}
