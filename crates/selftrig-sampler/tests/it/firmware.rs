//! The sampler on the processor, as the book's page "On the processor" shows it (included from
//! here between the ANCHOR lines): a loop that reads the state, applies the input and sleeps
//! until the interval the sampler returns, with no allocation. The plant `x' = x + u` under
//! `u = -2 x_k` stands in for the physics; its hold has the closed form
//! `x(t_k + h) = x_k (2 - e^h)`, against which the loop is checked.

// ANCHOR: loop
use selftrig_sampler::Universal;

/// What the loop did: updates, the last state and the longest interval.
struct Log {
    updates: usize,
    x: f64,
    longest: f64,
}

/// Runs the loop for `horizon` seconds from `x0`: at each update the input `u = kappa(x_k)` and
/// the next interval `h(|x_k|)` of Theorem 1, then the plant over the hold.
fn control_loop(sampler: &Universal, x0: f64, horizon: f64) -> Log {
    let (mut t, mut x) = (0.0, x0);
    let mut log = Log { updates: 0, x, longest: 0.0 };
    while t < horizon {
        let u = -2.0 * x; // kappa(x_k), held until the next update
        let h = sampler.interval(x.abs()); // (9): (1/nu1) ln(1 + nu0 / (nu2 |x_k| + nu3))
        x = plant_over_hold(x, u, h.min(horizon - t)); // on a processor: sleep h, read the sensor
        t += h;
        log.updates += 1;
        log.longest = log.longest.max(h);
    }
    log.x = x;
    log
}
// ANCHOR_END: loop

/// `x' = x + u` with `u` held for `h` from `x`: `x e^h + u (e^h - 1)`.
fn plant_over_hold(x: f64, u: f64, h: f64) -> f64 {
    x * h.exp() + u * h.exp_m1()
}

#[test]
fn the_book_s_loop_contracts_as_the_closed_form_says() {
    // h_max = (1/nu1) ln(1 + nu0/nu3) = 0.5 ln 2 < ln 2: every hold contracts |x|.
    // ANCHOR: new
    let sampler = Universal::new([0.5, 2.0, 1.0, 0.5]).expect("every nu_i positive and finite");
    // ANCHOR_END: new
    assert!((sampler.h_max() - 0.5 * 2f64.ln()).abs() < 1e-15);
    let log = control_loop(&sampler, 1.0, 10.0);
    assert!(log.longest <= sampler.h_max() * (1.0 + 1e-15));
    // At most ceil(10 / h(1)) updates while |x| <= 1, at least 10 / h_max: every interval lies
    // in [h(1), h_max] because |x_k| <= 1 throughout.
    let (lo, hi) = ((10.0 / sampler.h_max()).floor() as usize, (10.0 / sampler.interval(1.0)).ceil() as usize);
    assert!((lo..=hi).contains(&log.updates), "{} updates, expected {lo}..={hi}", log.updates);
    // A hold of h multiplies x by 2 - e^h: by at most 2 - e^(h(1)) (the shortest interval) and
    // at least 2 - e^(h_max) = 2 - sqrt 2; the last hold, cut by the horizon, by at most 1.
    let (weakest, strongest) = (2.0 - sampler.interval(1.0).exp(), 2.0 - sampler.h_max().exp());
    assert!(log.x.abs() <= weakest.powi(lo as i32 - 1), "x = {}", log.x);
    assert!(log.x.abs() >= strongest.powi(hi as i32), "x = {}", log.x);
}

#[test]
fn the_loop_s_closed_form_is_the_integral() {
    // RK4 with 10^4 steps of x' = x + u against the closed form of one hold (tolerance 1e-12).
    let (x0, u, h) = (0.7, -1.4, 0.3);
    let n = 10_000;
    let dt = h / n as f64;
    let mut x = x0;
    for _ in 0..n {
        let f = |x: f64| x + u;
        let (k1, k2) = (f(x), f(x + 0.5 * dt * f(x)));
        let k3 = f(x + 0.5 * dt * k2);
        let k4 = f(x + dt * k3);
        x += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    assert!((x - plant_over_hold(x0, u, h)).abs() < 1e-12);
}
