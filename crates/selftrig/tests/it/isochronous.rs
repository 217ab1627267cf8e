//! The isochronous lower bound against independently computed nominal event times.
//!
//! References (all in plain `f64`, independent of the library):
//! - rigid body: with the input held, `x1`, `x2` are linear in time and `x3` is a cubic, so
//!   `phi(t)` is a polynomial; its first root is found by a fine scan and bisection, and a
//!   subset is cross-checked against a fixed-step RK4 integration (step 1e-5 s) with the
//!   crossing refined on the cubic Hermite interpolant of the step;
//! - a linear plant: the same RK4 reference.
//!
//! The defining property is `bound <= exact + 1e-9 s` (the tolerance covers the reference's
//! own error). The ratios `bound / min(exact, max_interval)` are printed (run with
//! `--nocapture`): they say how conservative the bound is.

use selftrig::model::Model;
use selftrig::seeded::SplitMix64;
use selftrig::strategy::isochronous::{ClosedLoopError, IsoError, Isochronous, IsochronousSettings, Rule};

const TOL: f64 = 1e-9;

fn rigid_model() -> Model {
    let text = selftrig::examples::example("rigid-body").expect("built-in example");
    selftrig::scenario::from_str(text, "rigid-body.toml").unwrap_or_else(|e| panic!("{e}")).model
}

/// A scenario around a model; only the model is used.
fn model_from(model_toml: &str) -> Result<Model, String> {
    let text = format!(
        r#"
name = "t"
{model_toml}
[simulation]
horizon = 1.0
[initial_conditions]
points = [[0.5, 0.5]]
[[strategy]]
name = "c"
kind = "continuous"
"#
    );
    selftrig::scenario::from_str(&text, "t.toml").map(|p| p.model).map_err(|e| e.to_string())
}

fn rigid_variant(dyn3: &str, law1: &str) -> Model {
    let text = format!(
        r#"
name = "t"
[model]
states = ["x1", "x2", "x3"]
inputs = ["u1", "u2"]
dynamics = ["u1", "u2", "{dyn3}"]
[model.parameters.eta]
nominal = 1.0
actual = 8.0
range = [1.0, 8.2]
[controller]
law = ["{law1}", "2*x1*x2*x3 + 3*x3^2 - x2"]
[simulation]
horizon = 1.0
[initial_conditions]
points = [[0.5, 0.5, 0.5]]
[[strategy]]
name = "c"
kind = "continuous"
"#
    );
    selftrig::scenario::from_str(&text, "t.toml").unwrap_or_else(|e| panic!("{e}")).model
}

fn gauss(rng: &mut SplitMix64) -> f64 {
    let u = rng.uniform();
    let v = rng.uniform();
    (-2.0 * (1.0 - u).ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
}

/// `count` states with uniform directions and log-uniform radii in `[r0, r1]`.
fn states(n: usize, count: usize, r0: f64, r1: f64, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = SplitMix64(seed);
    (0..count)
        .map(|_| {
            let g: Vec<f64> = (0..n).map(|_| gauss(&mut rng)).collect();
            let norm = g.iter().map(|v| v * v).sum::<f64>().sqrt();
            let r = r0 * (r1 / r0).powf(rng.uniform());
            g.iter().map(|v| v / norm * r).collect()
        })
        .collect()
}

fn norm2(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum()
}

/// `phi(x_k, x)` of the rule.
fn phi_of(rule: Rule, xk: &[f64], x: &[f64]) -> f64 {
    let e2: f64 = xk.iter().zip(x).map(|(a, b)| (a - b).powi(2)).sum();
    match rule {
        Rule::Relative { c } => e2 - c * c * norm2(x),
        Rule::Lebesgue { delta } => e2 - delta * delta,
    }
}

/// The nominal rigid body (eta = 1) with the input held at `kappa(x_k)`: the polynomial
/// solution `x(t)`.
fn rigid_solution(xk: &[f64]) -> impl Fn(f64) -> [f64; 3] {
    let [x1, x2, x3] = [xk[0], xk[1], xk[2]];
    let u1 = -x1 * x2 - 2.0 * x2 * x3 - x1 - x3;
    let u2 = 2.0 * x1 * x2 * x3 + 3.0 * x3 * x3 - x2;
    move |t: f64| [x1 + u1 * t, x2 + u2 * t, x3 + x1 * x2 * t + (x1 * u2 + x2 * u1) * t * t / 2.0 + u1 * u2 * t * t * t / 3.0]
}

/// First `t` in `(0, tmax]` with `g(t) >= 0` (`g(0) < 0`), by a scan with step `dt` and
/// bisection; `None` if there is none.
fn first_root(g: impl Fn(f64) -> f64, dt: f64, tmax: f64) -> Option<f64> {
    let mut a = 0.0;
    while a < tmax {
        let b = (a + dt).min(tmax);
        if g(b) >= 0.0 {
            let (mut lo, mut hi) = (a, b);
            for _ in 0..100 {
                let m = 0.5 * (lo + hi);
                if g(m) >= 0.0 {
                    hi = m
                } else {
                    lo = m
                }
            }
            return Some(lo);
        }
        a = b;
    }
    None
}

/// Exact nominal event time of the rigid body from `x_k`.
fn rigid_exact(xk: &[f64], rule: Rule, tmax: f64) -> Option<f64> {
    let x = rigid_solution(xk);
    let dt = 1e-4 / (1.0 + norm2(xk));
    first_root(|t| phi_of(rule, xk, &x(t)), dt, tmax)
}

/// Event time by fixed-step RK4 of `xdot = f(x)` from `x_k`, the crossing refined by
/// bisection on the cubic Hermite interpolant of the step.
fn rk4_event(f: &dyn Fn(&[f64]) -> Vec<f64>, rule: Rule, xk: &[f64], h: f64, tmax: f64) -> Option<f64> {
    let n = xk.len();
    let axpy = |x: &[f64], k: &[f64], s: f64| -> Vec<f64> { x.iter().zip(k).map(|(a, b)| a + s * b).collect() };
    let mut x = xk.to_vec();
    let mut fx = f(&x);
    let mut t = 0.0;
    while t < tmax {
        let k1 = fx.clone();
        let k2 = f(&axpy(&x, &k1, h / 2.0));
        let k3 = f(&axpy(&x, &k2, h / 2.0));
        let k4 = f(&axpy(&x, &k3, h));
        let xn: Vec<f64> = (0..n).map(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])).collect();
        let fn_ = f(&xn);
        if phi_of(rule, xk, &xn) >= 0.0 {
            let herm = |s: f64| -> Vec<f64> {
                let (h00, h10, h01, h11) =
                    (2.0 * s.powi(3) - 3.0 * s * s + 1.0, s.powi(3) - 2.0 * s * s + s, -2.0 * s.powi(3) + 3.0 * s * s, s.powi(3) - s * s);
                (0..n).map(|i| h00 * x[i] + h10 * h * fx[i] + h01 * xn[i] + h11 * h * fn_[i]).collect()
            };
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..60 {
                let m = 0.5 * (lo + hi);
                if phi_of(rule, xk, &herm(m)) >= 0.0 {
                    hi = m
                } else {
                    lo = m
                }
            }
            return Some(t + lo * h);
        }
        x = xn;
        fx = fn_;
        t += h;
    }
    None
}

fn rigid_field(xk: &[f64]) -> impl Fn(&[f64]) -> Vec<f64> {
    let [x1, x2, x3] = [xk[0], xk[1], xk[2]];
    let u1 = -x1 * x2 - 2.0 * x2 * x3 - x1 - x3;
    let u2 = 2.0 * x1 * x2 * x3 + 3.0 * x3 * x3 - x2;
    move |x: &[f64]| vec![u1, u2, x[0] * x[1]]
}

struct Stats {
    min: f64,
    mean: f64,
    max: f64,
    capped: usize,
}

/// Checks `bound <= exact + TOL` for every state; returns the ratios `bound / min(exact, cap)`.
fn check(iso: &Isochronous, xs: &[Vec<f64>], exact: &[Option<f64>], cap: f64, label: &str) -> Stats {
    let mut ratios = Vec::new();
    let mut capped = 0;
    for (x, e) in xs.iter().zip(exact) {
        let b = iso.interval(x);
        assert!(b >= 0.0 && b <= cap, "{label}: interval {b} outside [0, {cap}]");
        let reference = match e {
            Some(t) => {
                assert!(b <= t + TOL, "{label}: bound {b} > exact {t} at x_k = {x:?}");
                t.min(cap)
            }
            None => {
                capped += 1;
                cap
            }
        };
        ratios.push(b / reference);
    }
    let s = Stats {
        min: ratios.iter().copied().fold(f64::INFINITY, f64::min),
        mean: ratios.iter().sum::<f64>() / ratios.len() as f64,
        max: ratios.iter().copied().fold(0.0, f64::max),
        capped,
    };
    println!("{label}: {} states, bound/exact min {:.4} mean {:.4} max {:.4} ({} with no event before {cap} s)", xs.len(), s.min, s.mean, s.max, s.capped);
    s
}

const C: f64 = 0.079;
const CAP: f64 = 1.0;

fn rigid_states_and_exact(count: usize, rule: Rule) -> (Vec<Vec<f64>>, Vec<Option<f64>>) {
    let xs = states(3, count, 0.05, 3.0, 11);
    let exact = xs.iter().map(|x| rigid_exact(x, rule, CAP + 1e-3)).collect();
    (xs, exact)
}

#[test]
fn rigid_body_reference_agrees_with_rk4() {
    let rule = Rule::Relative { c: C };
    let xs = states(3, 40, 0.05, 3.0, 5);
    for x in &xs {
        let poly = rigid_exact(x, rule, CAP);
        let rk = rk4_event(&rigid_field(x), rule, x, 1e-5, CAP);
        match (poly, rk) {
            (Some(a), Some(b)) => assert!((a - b).abs() < 1e-9, "x_k {x:?}: polynomial {a} vs RK4 {b}"),
            (None, None) => {}
            other => panic!("x_k {x:?}: {other:?}"),
        }
    }
}

#[test]
fn rigid_body_relative_rule_bound_is_below_the_exact_event_time() {
    let model = rigid_model();
    let rule = Rule::Relative { c: C };
    let (xs, exact) = rigid_states_and_exact(1000, rule);
    let mut means = Vec::new();
    for p in [2, 3, 4] {
        let settings = IsochronousSettings { p, max_interval: CAP, ..Default::default() };
        let t0 = std::time::Instant::now();
        let iso = Isochronous::new(&model, rule, &settings).unwrap_or_else(|e| panic!("{e}"));
        let built = t0.elapsed();
        assert_eq!(iso.alpha(), 2.0);
        assert!(iso.homogenised());
        let (d, dc) = iso.coefficients();
        assert_eq!(d.len(), p);
        assert!(d.iter().all(|v| *v >= 0.0) && dc >= 0.0);
        println!("p = {p}: d = {d:?}, d_c = {dc:.4e}, margin {:.3e}, stay {:.4}, new {built:?}", iso.margin(), iso.stay_time());
        let s = check(&iso, &xs, &exact, CAP, &format!("rigid body, relative c = {C}, p = {p}"));
        assert!(s.min > 0.0, "a zero interval");
        means.push(s.mean);
    }
    // Higher orders are less conservative here.
    assert!(means[1] > means[0] && means[2] > 0.5, "{means:?}");
}

#[test]
fn rigid_body_lebesgue_rule_bound_is_below_the_exact_event_time() {
    let model = rigid_model();
    let rule = Rule::Lebesgue { delta: 0.05 };
    let (xs, exact) = rigid_states_and_exact(300, rule);
    let settings = IsochronousSettings { p: 3, max_interval: CAP, ..Default::default() };
    let iso = Isochronous::new(&model, rule, &settings).unwrap_or_else(|e| panic!("{e}"));
    let s = check(&iso, &xs, &exact, CAP, "rigid body, Lebesgue delta = 0.05, p = 3");
    assert!(s.min > 0.0);
}

const LINEAR: &str = r#"
[model]
states = ["x1", "x2"]
inputs = ["u"]
disturbances = ["w"]
dynamics = ["x2", "-2*x1 + a*x2 + u + w"]
[model.parameters.a]
nominal = 3.0
actual = 5.0
range = [3.0, 5.0]
[controller]
law = ["x1 - (a + 2)*x2"]
[disturbances.w]
bound = 0.1
profile = [{ from = 0.0, to = 1.0, value = 0.1 }]
"#;

/// The nominal linear loop `xdot = A x + B K x_k`, `A = [[0, 1], [-2, 3]]`, `K = [1, -5]`.
fn linear_field(xk: &[f64]) -> impl Fn(&[f64]) -> Vec<f64> {
    let u = xk[0] - 5.0 * xk[1];
    move |x: &[f64]| vec![x[1], -2.0 * x[0] + 3.0 * x[1] + u]
}

#[test]
fn linear_plant_bound_is_below_the_exact_event_time_and_constant_on_rays() {
    let model = model_from(LINEAR).unwrap();
    for (rule, count) in [(Rule::Relative { c: 0.1 }, 200), (Rule::Lebesgue { delta: 0.02 }, 100)] {
        let xs = states(2, count, 0.05, 3.0, 21);
        let exact: Vec<Option<f64>> = xs.iter().map(|x| rk4_event(&linear_field(x), rule, x, 1e-5, CAP + 1e-3)).collect();
        for p in [2, 3, 4] {
            let settings = IsochronousSettings { p, max_interval: CAP, ..Default::default() };
            let iso = Isochronous::new(&model, rule, &settings).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(iso.alpha(), 0.0);
            assert_eq!(iso.homogenised(), matches!(rule, Rule::Lebesgue { .. }));
            let s = check(&iso, &xs, &exact, CAP, &format!("linear plant, {rule:?}, p = {p}"));
            assert!(s.min > 0.0);
            if let Rule::Relative { .. } = rule {
                // alpha = 0 and no added variable: tau(lambda x) = tau(x).
                for x in xs.iter().take(50) {
                    let t = iso.interval(x);
                    for lam in [1e-3, 0.1, 7.0, 1e3] {
                        let y: Vec<f64> = x.iter().map(|v| v * lam).collect();
                        let ty = iso.interval(&y);
                        assert!((ty - t).abs() <= 1e-12 * t, "tau({lam} x) = {ty} vs tau(x) = {t}");
                    }
                }
                assert_eq!(iso.interval(&[0.0, 0.0]), CAP);
            }
        }
    }
}

#[test]
fn isochronous_is_clone_debug_send_sync() {
    fn check<T: Clone + std::fmt::Debug + Send + Sync>() {}
    check::<Isochronous>();
}

#[test]
fn lie_derivatives_are_shown_with_the_model_names() {
    let model = model_from(LINEAR).unwrap();
    let iso = Isochronous::new(&model, Rule::Lebesgue { delta: 0.02 }, &IsochronousSettings::default()).unwrap();
    // The disturbance is called `w`, so the homogenising variable is `w_hom`; at e = 0,
    // phi = -delta^2 w^2, L phi = 0 and L^2 phi = 2 |f|^2 with f = (x2, -x1 - 2 x2).
    assert_eq!(iso.lie_derivatives(), ["-0.0004*w_hom^2", "0", "10*x2^2 + 8*x1*x2 + 2*x1^2"]);
}

#[test]
fn interval_is_fast() {
    let model = rigid_model();
    let xs = states(3, 2000, 0.05, 3.0, 3);
    for p in [2, 3, 4] {
        let settings = IsochronousSettings { p, ..Default::default() };
        let t0 = std::time::Instant::now();
        let iso = Isochronous::new(&model, Rule::Relative { c: C }, &settings).unwrap();
        let built = t0.elapsed();
        let t0 = std::time::Instant::now();
        let total: f64 = xs.iter().map(|x| iso.interval(x)).sum();
        let per = t0.elapsed() / xs.len() as u32;
        println!("p = {p}: new {built:?}, interval {per:?} per call (this build's profile), mean {:.4}", total / xs.len() as f64);
        // Generous: debug builds are slow; release builds take a few microseconds.
        assert!(per.as_micros() < 2000, "{per:?}");
    }
}

#[test]
fn non_polynomial_models_and_bad_settings_are_rejected() {
    let rule = Rule::Relative { c: C };
    let s = IsochronousSettings::default();
    let err = Isochronous::new(&rigid_variant("eta*sin(x1)*x2", "-x1*x2 - 2*x2*x3 - x1 - x3"), rule, &s).unwrap_err();
    assert!(matches!(err, IsoError::ClosedLoop(ClosedLoopError::NotPolynomial { .. })), "{err:?}");
    let msg = err.to_string();
    assert!(msg.contains("dynamics[2]") && msg.contains("eta*sin(x1)*x2") && msg.contains("not polynomial") && msg.contains("sin"), "{msg}");
    let err = Isochronous::new(&rigid_variant("eta*x1*x2", "-x1/x2"), rule, &s).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("controller[0]") && msg.contains("divides by `x2`"), "{msg}");
    // eta is a parameter: x2^eta = x2^1 at the nominal value, which is polynomial.
    assert!(Isochronous::new(&rigid_variant("x1*x2^eta", "-x1*x2 - 2*x2*x3 - x1 - x3"), rule, &s).is_ok());
    // Functions of parameters only are constants.
    assert!(Isochronous::new(&rigid_variant("cos(0*eta)*x1*x2", "-x1*x2 - 2*x2*x3 - x1 - x3"), rule, &s).is_ok());
    for p in [0, 1, 5] {
        let err = Isochronous::new(&rigid_model(), rule, &IsochronousSettings { p, ..Default::default() }).unwrap_err();
        assert_eq!(err, IsoError::Order(p));
        assert!(err.to_string().contains(&format!("p = {p} is not supported")), "{err}");
    }
    let err = Isochronous::new(&rigid_model(), Rule::Relative { c: -1.0 }, &s).unwrap_err();
    assert!(err.to_string().contains("`c`"), "{err}");
    let err = Isochronous::new(&rigid_model(), rule, &IsochronousSettings { shell: [1.5, 2.0], ..Default::default() }).unwrap_err();
    assert!(err.to_string().contains("`shell`"), "{err}");
}

/// The certificate is sampled: check other seeds (slow in debug builds; run with
/// `cargo test --release -- --ignored`).
#[test]
#[ignore]
fn rigid_body_bound_holds_for_other_seeds() {
    let model = rigid_model();
    let rule = Rule::Relative { c: C };
    let (xs, exact) = rigid_states_and_exact(1000, rule);
    for seed in 1..=12 {
        for p in [3, 4] {
            let settings = IsochronousSettings { p, seed, max_interval: CAP, ..Default::default() };
            let iso = Isochronous::new(&model, rule, &settings).unwrap_or_else(|e| panic!("{e}"));
            check(&iso, &xs, &exact, CAP, &format!("seed {seed}, p = {p}"));
        }
    }
    let rule = Rule::Lebesgue { delta: 0.05 };
    let (xs, exact) = rigid_states_and_exact(1000, rule);
    for seed in 1..=6 {
        for p in [2, 3, 4] {
            let settings = IsochronousSettings { p, seed, max_interval: CAP, ..Default::default() };
            let iso = Isochronous::new(&model, rule, &settings).unwrap_or_else(|e| panic!("{e}"));
            check(&iso, &xs, &exact, CAP, &format!("Lebesgue, seed {seed}, p = {p}"));
        }
    }
}

/// A loop with constant sub-expressions (`cos(0.1)*x1`, `2^3`): polynomial for design and the
/// isochronous bound alike, by the one rule of `selftrig_expr::Poly::from_ast`. The same model
/// is certified by `lyapunov` in `selftrig-sos/tests/it/sos.rs`.
const FOLDED: &str = r#"
[model]
states = ["x1", "x2"]
inputs = ["u"]
dynamics = ["x2", "-cos(0.1)*x1 + x1^3/6 + u"]
[controller]
law = ["-x1 - 2*x2 - x1^3/2^3*4/3"]
"#;

#[test]
fn constant_sub_expressions_are_polynomial_for_design_and_the_isochronous_bound() {
    let model = model_from(FOLDED).unwrap();
    // With the input held, x1^3/6 and the law's -x1_k^3/6 do not cancel: degree 3.
    assert_eq!(selftrig::design::homogeneity_alpha(&model).unwrap(), 2.0);
    let iso = Isochronous::new(&model, Rule::Relative { c: 0.1 }, &IsochronousSettings::default()).unwrap();
    assert_eq!(iso.alpha(), 2.0);
    assert!(iso.homogenised());
    let h = iso.interval(&[0.5, -0.2]);
    assert!(h > 0.0 && h < 1.0, "{h}");
    // A function of the state is still refused, naming the part.
    let bad = model_from(&FOLDED.replace("-cos(0.1)*x1", "-cos(x1)")).unwrap();
    let msg = selftrig::design::homogeneity_alpha(&bad).unwrap_err().to_string();
    assert!(msg.contains("dynamics[1]") && msg.contains("`cos(x1)` applies `cos` to `x1`"), "{msg}");
}
