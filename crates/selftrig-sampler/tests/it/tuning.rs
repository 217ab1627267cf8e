//! Theorem 1's tuning rule ((8)): closed forms, hand values, the paper's
//! Table 1, and a brute-force cross-check of the branch and bound.

use selftrig_sampler::{Argmax, SamplerError, TuningCheck, TuningRule, Universal};

const L: f64 = 61.1945;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// The search converged: the certified upper bound is within the requested
/// `1e-12 value` of the value (relative, stricter than `1e-12 max(1, value)`).
fn assert_converged(c: &TuningCheck) {
    assert!(c.upper >= c.value, "{c:?}");
    assert!(c.upper - c.value <= 1e-12 * c.value.abs(), "gap {:e} in {c:?}", c.upper - c.value);
}

/// Brute force: F on a dense log-spaced grid of r in [1e-9, 1e9] plus r = 0 and the limit
/// r -> inf, then golden-section refinement between the best grid point's neighbours.
/// Returns (sup, r at sup or inf).
fn brute_force(rule: &TuningRule, s: &Universal) -> (f64, f64) {
    let f = |r: f64| rule.value_at(s, r);
    const N: usize = 200_000;
    let grid = |i: usize| -> f64 {
        if i == 0 {
            0.0
        } else {
            1e-9 * 1e18_f64.powf((i - 1) as f64 / (N - 1) as f64)
        }
    };
    let (mut bi, mut bv) = (0, f(0.0));
    for i in 1..=N {
        let v = f(grid(i));
        if v > bv {
            (bi, bv) = (i, v);
        }
    }
    let limit = f(f64::INFINITY);
    if limit >= bv {
        return (limit, f64::INFINITY);
    }
    if bi == 0 || bi == N {
        return (bv, grid(bi));
    }
    // Golden section on [grid(bi - 1), grid(bi + 1)].
    let (mut a, mut b) = (grid(bi - 1), grid(bi + 1));
    let g = (5.0_f64.sqrt() - 1.0) / 2.0;
    for _ in 0..200 {
        let (c, d) = (b - g * (b - a), a + g * (b - a));
        if f(c) > f(d) {
            b = d;
        } else {
            a = c;
        }
    }
    let r = 0.5 * (a + b);
    (bv.max(f(r)), r)
}

#[test]
fn closed_form_p_equal_one_without_disturbance() {
    // wbar = 0, nu1 = L (p = 1): F(r) = L M1 r nu0/(nu2 r + nu3), increasing, with
    // sup L M1 nu0/nu2 = 3 * 2 * 0.5 / 4 = 0.75 at r -> inf (not attained).
    let s = Universal::new([0.5, 3.0, 4.0, 0.1]).unwrap();
    let rule = TuningRule::new(3.0, 2.0, 1.0, 0.75, 0.0).unwrap();
    let c = rule.check(&s);
    assert_eq!(c.argmax, Argmax::AtInfinity);
    assert!(rel(c.value, 0.75) < 1e-14, "{c:?}"); // 1e-14: a few roundings
    assert_converged(&c);
    // value <= delta exactly at the boundary (within rounding of 0.75).
    assert!(c.satisfied);
    // F is below its limit everywhere: F(1) = 3*2*0.5/4.1 = 0.7317...
    assert!(rel(rule.value_at(&s, 1.0), 3.0 / 4.1) < 1e-14);
}

#[test]
fn p_equal_one_reduces_to_notes_formula() {
    // docs/src/explanation/errata.md: with nu1 = L the rule reduces to L nu0 max(M1/nu2, M2 wbar/nu3) (F is a
    // Moebius function of r, monotone). Both branches, 1e-13 relative.
    let cases = [
        // (M1, M2, wbar, nu), expected argmax
        (2.414, 1.0, 0.6, [0.14, L, 3.3, 7.86], Argmax::AtInfinity),
        (1.0, 1.0, 0.5, [0.3, L, 1.0, 0.1], Argmax::At(0.0)),
        (1.0, 2.0, 3.0, [0.7, L, 0.5, 1.0], Argmax::At(0.0)),
    ];
    for (m1, m2, wbar, nu, arg) in cases {
        let s = Universal::new(nu).unwrap();
        let c = TuningRule::new(L, m1, m2, 1.0, wbar).unwrap().check(&s);
        let expected = L * nu[0] * f64::max(m1 / nu[2], m2 * wbar / nu[3]);
        assert!(rel(c.value, expected) < 1e-13, "{c:?} vs {expected}");
        assert_eq!(c.argmax, arg);
        assert_converged(&c);
    }
}

#[test]
fn paper_table_1() {
    // nu = (0.15 delta, L, 10, 1e-6), delta = 2.8, wbar = 0, nu1 = L:
    // value = L M1 nu0/nu2 = 61.1945 * 0.42/10 = 2.570169 for M1 = 1.
    let s = Universal::new([0.15 * 2.8, L, 10.0, 1e-6]).unwrap();
    let c = TuningRule::new(L, 1.0, 1.0, 2.8, 0.0).unwrap().check(&s);
    assert!(rel(c.value, L * 0.42 / 10.0) < 1e-13, "{c:?}"); // 1e-13 relative
    assert!((c.value - 2.570).abs() < 5e-4);
    assert_eq!(c.argmax, Argmax::AtInfinity);
    assert!(c.satisfied);
    assert_converged(&c);

    // With the smallest true overshoot gain M1 = 2.414 (docs/src/explanation/errata.md): 6.2045 > 2.8.
    let c = TuningRule::new(L, 2.414, 1.0, 2.8, 0.0).unwrap().check(&s);
    assert!(rel(c.value, L * 0.42 * 2.414 / 10.0) < 1e-13);
    assert!(!c.satisfied);

    // The threshold is M1 = 2.8 * 10/(0.42 L) = 1.0894 ("needs M1 <= 1.09").
    assert!(TuningRule::new(L, 1.089, 1.0, 2.8, 0.0).unwrap().check(&s).satisfied);
    assert!(!TuningRule::new(L, 1.09, 1.0, 2.8, 0.0).unwrap().check(&s).satisfied);
}

#[test]
fn maximum_at_r_zero_with_disturbance() {
    // p = L/nu1 = 1/2, M1 = M2 = 1, wbar = 2, nu = (1, 2, 1, 1):
    // F(r) = (r + 2)(sqrt(1 + 1/(r + 1)) - 1), F(0) = 2 (sqrt 2 - 1) = 0.828427...,
    // F(1) = 3 (sqrt 1.5 - 1) = 0.674235, limit A p = L M1 nu0/nu2 * p = 0.5.
    let s = Universal::new([1.0, 2.0, 1.0, 1.0]).unwrap();
    let rule = TuningRule::new(1.0, 1.0, 1.0, 0.8, 2.0).unwrap();
    let c = rule.check(&s);
    let f0 = 2.0 * (2.0_f64.sqrt() - 1.0);
    assert!(rel(c.value, f0) < 1e-14, "{c:?}"); // 1e-14 relative
    assert_eq!(c.argmax, Argmax::At(0.0));
    assert!(!c.satisfied); // 0.828 > 0.8
    assert_converged(&c);
    assert!(rel(rule.value_at(&s, 1.0), 3.0 * (1.5_f64.sqrt() - 1.0)) < 1e-14);
    assert!(rel(rule.value_at(&s, f64::INFINITY), 0.5) < 1e-15);
    let (brute, r) = brute_force(&rule, &s);
    assert_eq!(r, 0.0);
    assert!(rel(c.value, brute) < 1e-12);
}

#[test]
fn interior_maximum_closed_form() {
    // p = L/nu1 = 2, wbar = 0, L = 2, M1 = 1, nu = (10, 1, 1, 1). With u = 1/(r + 1):
    // r s = 10 (1 - u), g1(s) = 2 + s = 2 + 10 u, so
    // F = L M1 r s g1(s) = 20 (1 - u)(2 + 10 u) = 20 (2 + 8 u - 10 u^2),
    // maximal at u = 0.4, i.e. r = 1.5, with F = 72; F(0) = 0 and F(inf) = 40.
    let s = Universal::new([10.0, 1.0, 1.0, 1.0]).unwrap();
    let rule = TuningRule::new(2.0, 1.0, 0.0, 100.0, 0.0).unwrap();
    let c = rule.check(&s);
    assert!(rel(c.value, 72.0) < 1e-13, "{c:?}"); // 1e-13 relative
    assert_converged(&c);
    match c.argmax {
        // F''(1.5) = -10.24, so a value within 1e-12 pins r to ~1e-5.
        Argmax::At(r) => assert!((r - 1.5).abs() < 1e-4, "r = {r}"),
        other => panic!("argmax {other:?}"),
    }
    assert!(c.satisfied);
    assert!(rel(rule.value_at(&s, f64::INFINITY), 40.0) < 1e-15);
    assert_eq!(rule.value_at(&s, 0.0), 0.0);
}

#[test]
fn interior_maximum_against_brute_force() {
    // p = 1.6, wbar > 0 with B = L (M2 wbar - M1 nu3/nu2) < 0: an interior maximum.
    let s = Universal::new([5.0, 2.5, 2.0, 1.5]).unwrap();
    let rule = TuningRule::new(4.0, 1.5, 0.5, 1.0, 0.2).unwrap();
    let c = rule.check(&s);
    let (brute, r_brute) = brute_force(&rule, &s);
    assert!(r_brute > 0.0 && r_brute.is_finite(), "not interior: {r_brute}");
    // 1e-9 relative as required; in fact both agree to ~1e-13.
    assert!(rel(c.value, brute) < 1e-9, "{c:?} vs {brute}");
    assert!(c.value >= brute * (1.0 - 1e-12) && c.upper >= brute * (1.0 - 1e-14));
    assert_converged(&c);
    match c.argmax {
        Argmax::At(r) => assert!((r - r_brute).abs() < 1e-3 * r_brute.max(1.0), "{r} vs {r_brute}"),
        other => panic!("argmax {other:?}"),
    }
}

/// Deterministic pseudo-random numbers in [0, 1).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Log-uniform in [lo, hi].
    fn log_uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo * (hi / lo).powf(self.next())
    }
}

#[test]
fn random_designs_against_brute_force() {
    let mut rng = Lcg(12345);
    for case in 0..150 {
        let l = rng.log_uniform(0.1, 100.0);
        let nu1 = l / rng.log_uniform(0.05, 8.0); // p in [0.05, 8]
        let nu = [rng.log_uniform(1e-3, 10.0), nu1, rng.log_uniform(1e-2, 100.0), rng.log_uniform(1e-4, 10.0)];
        let m1 = rng.log_uniform(0.5, 20.0);
        let m2 = rng.log_uniform(0.1, 10.0);
        let wbar = if case % 3 == 0 { 0.0 } else { rng.log_uniform(1e-3, 1.0) };
        let s = Universal::new(nu).unwrap();
        let rule = TuningRule::new(l, m1, m2, 1.0, wbar).unwrap();
        let c = rule.check(&s);
        let (brute, r) = brute_force(&rule, &s);
        // The brute force is a lower bound of the sup; the search must match it to 1e-9
        // and never be beaten by more than its 1e-12 tolerance.
        assert!(rel(c.value, brute) < 1e-9, "case {case}: {c:?} vs {brute} at {r}");
        assert!(c.value >= brute * (1.0 - 1e-12), "case {case}: {c:?} vs {brute}");
        assert!(c.upper >= brute * (1.0 - 1e-14), "case {case}: {c:?} vs {brute}");
        assert_converged(&c);
        // The reported argmax carries the reported value (1e-12 relative).
        let at = match c.argmax {
            Argmax::At(ra) => ra,
            Argmax::AtInfinity => f64::INFINITY,
        };
        assert!(rel(rule.value_at(&s, at), c.value) < 1e-12, "case {case}: {c:?}");
    }
}

#[test]
fn extreme_table_1_scales_converge() {
    // nu3 = 1e-6 makes X = nu0/nu3 = 4.2e5; also try p != 1 and a disturbance.
    for (nu1, wbar) in [(L, 0.0), (L / 1.5, 0.0), (L * 3.0, 0.6), (L / 4.0, 0.6)] {
        let s = Universal::new([0.42, nu1, 10.0, 1e-6]).unwrap();
        let rule = TuningRule::new(L, 2.414, 1.0, 2.8, wbar).unwrap();
        let c = rule.check(&s);
        let (brute, _) = brute_force(&rule, &s);
        assert!(rel(c.value, brute) < 1e-9, "{c:?} vs {brute}");
        assert_converged(&c);
    }
}

#[test]
fn overflow_is_reported_as_not_satisfied() {
    // p = 200 and X = 1e6: (1 + X)^p overflows; the rule cannot hold.
    let s = Universal::new([1.0, 0.01, 1.0, 1e-6]).unwrap();
    let c = TuningRule::new(2.0, 1.0, 1.0, 1.0, 0.5).unwrap().check(&s);
    assert_eq!(c.value, f64::INFINITY);
    assert!(!c.satisfied);
}

#[test]
fn tuning_rule_validation() {
    use SamplerError::*;
    assert_eq!(TuningRule::new(-1.0, 1.0, 1.0, 1.0, 0.0), Err(NotPositive { name: "l", value: -1.0 }));
    assert_eq!(TuningRule::new(1.0, 0.0, 1.0, 1.0, 0.0), Err(NotPositive { name: "m1", value: 0.0 }));
    assert_eq!(TuningRule::new(1.0, 1.0, -1.0, 1.0, 0.0), Err(Negative { name: "m2", value: -1.0 }));
    assert_eq!(TuningRule::new(1.0, 1.0, 1.0, f64::INFINITY, 0.0), Err(NotFinite { name: "delta", value: f64::INFINITY }));
    assert_eq!(TuningRule::new(1.0, 1.0, 1.0, 1.0, -0.1), Err(Negative { name: "wbar", value: -0.1 }));
    let r = TuningRule::new(1.0, 2.0, 3.0, 4.0, 5.0).unwrap();
    assert_eq!((r.l(), r.m1(), r.m2(), r.delta(), r.wbar()), (1.0, 2.0, 3.0, 4.0, 5.0));
}
