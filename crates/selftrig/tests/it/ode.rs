//! The integrator on problems with known solutions, in the manner of diffsol's test models:
//! the order of the method and of its dense output, a nonlinear problem, exact landing on stop
//! times, and the step-size failure status.

use selftrig::scenario::from_str;
use selftrig::sim::ode::{Dopri5, StepOutcome, Tolerances};
use selftrig::sim::{SampleRecorder, Status};

/// `y' = -y`.
fn decay(_t: f64, y: &[f64], dy: &mut [f64]) {
    dy[0] = -y[0];
}

/// `y' = y^2`: from `y(0) = 1`, `y = 1/(1 - t)`.
fn square(_t: f64, y: &[f64], dy: &mut [f64]) {
    dy[0] = y[0] * y[0];
}

/// `y(1)` error of `steps` fixed steps (no error control) of `y' = -y` from `y(0) = 1`.
fn fixed_step_error(steps: usize) -> f64 {
    let mut integ = Dopri5::new(1, Tolerances::default());
    integ.reset(0.0, &[1.0]);
    let h = 1.0 / steps as f64;
    for k in 0..steps {
        integ.step_unchecked(&mut decay, h, (k + 1) as f64 * h);
    }
    (integ.y[0] - (-1.0f64).exp()).abs()
}

/// Adaptive integration of `f` from `(0, y0)` to `t_end` as the simulator does it: landing on
/// `t_end`, keeping the natural step size. Returns the final state and the number of steps.
fn adaptive(f: &mut impl FnMut(f64, &[f64], &mut [f64]), y0: f64, t_end: f64, tol: Tolerances) -> (f64, usize) {
    let mut integ = Dopri5::new(1, tol);
    integ.reset(0.0, &[y0]);
    let mut h = integ.initial_step(f, t_end);
    let mut steps = 0;
    while integ.t < t_end {
        let h_try = h.min(t_end - integ.t);
        match integ.step(f, h_try, Some(t_end)) {
            StepOutcome::Accepted { h_next } => {
                h = if h_try < h && h_next >= h_try { h } else { h_next };
                steps += 1;
            }
            StepOutcome::Rejected { h_next } => h = h_next,
        }
        assert!(steps < 100_000, "spinning");
    }
    assert_eq!(integ.t.to_bits(), t_end.to_bits(), "lands exactly on the stop time");
    (integ.y[0], steps)
}

/// Dormand-Prince 5(4) advances with order 5: halving the step divides the global error by
/// about 2^5. Observed orders between 4.6 and 5.6 (the asymptotic range; the errors stay well
/// above rounding, 1e-16, at these step sizes).
#[test]
fn order_five_on_exponential_decay() {
    let errors: Vec<f64> = [4, 8, 16, 32].iter().map(|&n| fixed_step_error(n)).collect();
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!((4.6..5.6).contains(&order), "observed order {order} from errors {errors:?}");
    }
    assert!(errors[3] < 1e-10, "errors {errors:?}");
}

/// The nonlinear `y' = y^2` from `y(0) = 1` to `t = 0.5`, exact value 2: with the default
/// tolerances (rtol 1e-10, atol 1e-12) the relative error is below 1e-9 (global error, a few
/// hundred steps' local errors); with rtol 1e-6, atol 1e-9 below 1e-5. The fixed-step order
/// is 5 on the nonlinear logistic equation too (within 0.5, once asymptotic).
#[test]
fn nonlinear_problems_with_known_solutions() {
    let (y, steps) = adaptive(&mut square, 1.0, 0.5, Tolerances::default());
    assert!(((y - 2.0) / 2.0).abs() < 1e-9, "y(0.5) = {y} after {steps} steps");
    let (y, _) = adaptive(&mut square, 1.0, 0.5, Tolerances { rtol: 1e-6, atol: 1e-9 });
    assert!(((y - 2.0) / 2.0).abs() < 1e-5, "y(0.5) = {y}");
    // The fixed-step order, on the logistic y' = y (1 - y), y(0) = 1/2, y = 1/(1 + e^-t), to
    // t = 2 (y^2 is too close to its pole at these step sizes for the asymptotic regime).
    let mut logistic = |_t: f64, y: &[f64], dy: &mut [f64]| dy[0] = y[0] * (1.0 - y[0]);
    let exact = 1.0 / (1.0 + (-2.0f64).exp());
    let mut error = |steps: usize| {
        let mut integ = Dopri5::new(1, Tolerances::default());
        integ.reset(0.0, &[0.5]);
        let h = 2.0 / steps as f64;
        for k in 0..steps {
            integ.step_unchecked(&mut logistic, h, (k + 1) as f64 * h);
        }
        (integ.y[0] - exact).abs()
    };
    // Pre-asymptotic below 16 steps (orders 6.9, 4.8, 4.0 from 2 to 16); then 4.69, 4.87.
    let errors: Vec<f64> = [16, 32, 64].iter().map(|&n| error(n)).collect();
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!((4.5..5.5).contains(&order), "observed order {order} from errors {errors:?}");
    }
}

/// The continuous extension is of order 4: its error at mid-step, after one step of size `h`
/// from the exact value, is `O(h^5)`, so halving `h` divides it by about 2^5 (observed
/// exponents between 4.5 and 5.6).
#[test]
fn dense_output_is_of_order_four() {
    let mid_error = |h: f64| {
        let mut integ = Dopri5::new(1, Tolerances::default());
        integ.reset(0.0, &[1.0]);
        integ.step_unchecked(&mut decay, h, h);
        let mut mid = [0.0];
        integ.dense_eval(0.5, &mut mid);
        (mid[0] - (-0.5 * h).exp()).abs()
    };
    let errors: Vec<f64> = [0.8, 0.4, 0.2].iter().map(|&h| mid_error(h)).collect();
    for w in errors.windows(2) {
        let exponent = (w[0] / w[1]).log2();
        assert!((4.5..5.6).contains(&exponent), "exponent {exponent} from errors {errors:?}");
    }
    // The ends of the interpolant are the step's own values (to rounding, 1e-15).
    let mut integ = Dopri5::new(1, Tolerances::default());
    integ.reset(0.0, &[1.0]);
    integ.step_unchecked(&mut decay, 0.3, 0.3);
    let (mut a, mut b) = ([0.0], [0.0]);
    integ.dense_eval(0.0, &mut a);
    integ.dense_eval(1.0, &mut b);
    assert_eq!(a[0], 1.0);
    assert!((b[0] - integ.y[0]).abs() < 1e-15);
}

/// Stop times are landed on exactly (bit for bit), even when `t + h` rounds past or short of
/// them: adaptive integration to 0.3 = 0.1 + 0.2 - 5.6e-17, and the sampling instants of a
/// periodic run with the period 0.1 (not a binary fraction) and its horizon.
#[test]
fn stop_times_are_landed_on_exactly() {
    for t_end in [0.3, 0.1 + 0.2, 1.0 / 3.0, 7.4] {
        adaptive(&mut decay, 1.0, t_end, Tolerances::default());
    }
    let text = r#"
[model]
states = ["x"]
inputs = ["u"]
dynamics = ["u"]
[controller]
law = ["-x"]
[simulation]
horizon = 1.05
[initial_conditions]
points = [[1.0]]
[[strategy]]
name = "periodic"
kind = "periodic"
period = 0.1
"#;
    let p = from_str(text, "periodic.toml").unwrap_or_else(|e| panic!("{e}"));
    let mut rec = SampleRecorder::default();
    let r = p.simulator().run(&p.strategies[0].strategy, &p.initial_conditions[0], &mut rec);
    assert!(r.status.is_ok());
    let mut t = 0.0;
    for (tk, _) in &rec.samples {
        assert_eq!(tk.to_bits(), f64::to_bits(t), "sample at {tk}, expected {t}");
        t += 0.1;
    }
    assert_eq!(rec.samples.len(), 11);
    assert_eq!(r.t_end.to_bits(), 1.05f64.to_bits());
    // Under `u = -x` held on [t_k, t_k + 0.1): x_{k+1} = 0.9 x_k exactly in exact arithmetic;
    // the integrator agrees to 1e-12 (rtol 1e-10 on each hold).
    let want = 0.9f64.powi(10) * (1.0 - 0.05 * 1.0);
    assert!((r.final_state[0] - want).abs() < 1e-12, "x(T) = {}, want {want}", r.final_state[0]);
}

/// `x' = x^2` from `x = 1` blows up at `t = 1`: with a divergence bound out of reach, the
/// step size collapses and the run ends `failed` with the step-size reason, at a time just
/// before 1 (within 1e-6), instead of spinning.
#[test]
fn step_size_collapse_ends_the_run_as_failed() {
    let text = r#"
[model]
states = ["x"]
inputs = []
dynamics = ["x^2"]
[controller]
law = []
[simulation]
horizon = 2.0
divergence_bound = 1e300
[initial_conditions]
points = [[1.0]]
[[strategy]]
name = "continuous"
kind = "continuous"
"#;
    let p = from_str(text, "blow-up.toml").unwrap_or_else(|e| panic!("{e}"));
    let r = p.simulator().run(&p.strategies[0].strategy, &p.initial_conditions[0], &mut selftrig::sim::Quiet);
    match &r.status {
        Status::Failed { t, reason } => {
            assert!(reason.starts_with("step size underflow (h = "), "reason: {reason}");
            assert!((t - 1.0).abs() < 1e-6 && *t < 1.0, "t = {t}");
        }
        other => panic!("expected a step-size failure, got {other:?}"),
    }
    assert!(r.evaluations < 100_000, "{} evaluations", r.evaluations);
}

/// `atol = 1e-300` with a component at 0 whose derivative is 1 (the cost `J` at the start of
/// every run): `(k / sk)^2 = 1e600` overflowed and the initial step became 0. Now the norms
/// are scaled: the estimate is the `HINIT` value `min(100 h0, h1)` with `h0 = 0.01 |y| / |f|`
/// in the scaled norm: here `|y| = 1/1e-10`, `|f| = 1/1e-300`, so `h0 = 1e-292` and the
/// estimate `100 h0 = 1e-290` (`h1` is about `1e-60`); and integration from it reaches
/// `y(1) = (e^-1, 1)` to 1e-9 in a few dozen steps.
#[test]
fn initial_step_survives_overflowing_scales() {
    let mut f = |_t: f64, y: &[f64], dy: &mut [f64]| {
        dy[0] = -y[0];
        dy[1] = 1.0;
    };
    let tol = Tolerances { rtol: 1e-10, atol: 1e-300 };
    let mut integ = Dopri5::new(2, tol);
    integ.reset(0.0, &[1.0, 0.0]);
    let h = integ.initial_step(&mut f, 1.0);
    assert!((1e-291..=1e-289).contains(&h), "h = {h:e}");
    // Integrate as the simulator does (the step grows tenfold per accepted step).
    let mut steps = 0;
    let mut h = h;
    while integ.t < 1.0 {
        let h_try = h.min(1.0 - integ.t);
        match integ.step(&mut f, h_try, Some(1.0)) {
            StepOutcome::Accepted { h_next } => h = if h_try < h && h_next >= h_try { h } else { h_next },
            StepOutcome::Rejected { h_next } => h = h_next,
        }
        steps += 1;
        assert!(steps < 10_000, "spinning at t = {}", integ.t);
    }
    assert!((integ.y[0] - (-1.0f64).exp()).abs() < 1e-9 && (integ.y[1] - 1.0).abs() < 1e-9, "y = {:?}", integ.y);
}
