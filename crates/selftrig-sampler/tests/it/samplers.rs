//! Interval formulas of Proposition 1 and Theorems 1 to 3, and parameter validation.

use selftrig_sampler::{functional_interval, interval_of, Lebesgue, NuFunctions, SamplerError, Universal};

const L: f64 = 61.1945;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn h_max_table_1() {
    // nu = (0.15 * 2.8, L, 10, 1e-6): h_max = ln(1 + 0.42/1e-6)/L = 0.21158784484 s
    // (hand value from ln(420001) = 12.948012...), printed as 211.6 ms in the paper.
    let s = Universal::new([0.42, L, 10.0, 1e-6]).unwrap();
    let exact = (1.0 + 0.42 / 1e-6_f64).ln() / L;
    // 1e-15 relative: one log and one division apart.
    assert!(rel(s.h_max(), exact) < 1e-15);
    assert!((s.h_max() - 0.211_587_844_84).abs() < 1e-11);
    // Rounds to 0.2116 s.
    assert_eq!((s.h_max() * 1e4).round(), 2116.0);
}

#[test]
fn h_max_table_2() {
    // nu = (0.05 * 2.8, L, 3.3, 7.86): h_max = ln(1 + 0.14/7.86)/L = 2.8850526e-4 s.
    // The paper prints 0.288 ms (truncated; it rounds to 0.289).
    let s = Universal::new([0.14, L, 3.3, 7.86]).unwrap();
    let exact = (1.0 + 0.14 / 7.86_f64).ln() / L;
    assert!(rel(s.h_max(), exact) < 1e-15); // 1e-15 relative
    assert!((s.h_max() - 2.885_052_617e-4).abs() < 1e-12);
    assert_eq!((s.h_max() * 1e6).trunc(), 288.0);
}

#[test]
fn interval_hand_values() {
    // nu = (3, 2, 1, 1): h(2) = ln(1 + 3/3)/2 = ln(2)/2; h(0) = ln(4)/2 = ln 2.
    // Exact up to the 1-ulp accuracy of log1p: 1e-15 relative.
    let s = Universal::new([3.0, 2.0, 1.0, 1.0]).unwrap();
    assert!(rel(s.interval(2.0), core::f64::consts::LN_2 / 2.0) < 1e-15);
    assert!(rel(s.interval(0.0), core::f64::consts::LN_2) < 1e-15);
    // A negative norm is read as |r|.
    assert_eq!(s.interval(-2.0), s.interval(2.0));
    // Decreasing in r, and tends to 0.
    assert!(s.interval(10.0) < s.interval(2.0));
    assert_eq!(s.interval(f64::INFINITY), 0.0);
}

#[test]
fn interval_tiny_ratio_keeps_precision() {
    // nu0/(nu2 r + nu3) = 1e-17 at r = 1 (nu2 r + nu3 = 1e17): ln(1 + s) = s - s^2/2,
    // so h = s/nu1 to 1e-17 relative; naive ln(1 + s) would return 0. Check 1e-15.
    let s = Universal::new([1.0, 3.0, 1e17, 1.0]).unwrap();
    let ratio: f64 = 1.0 / (1e17 * 1.0 + 1.0);
    assert_eq!((1.0 + ratio).ln(), 0.0, "the naive formula loses everything");
    let h = s.interval(1.0);
    assert!(rel(h, ratio / 3.0) < 1e-15, "h = {h:e}");
    assert!(rel(h, 1e-17 / 3.0) < 1e-15);
}

#[test]
fn h_mid_and_h_min() {
    // Table 1 with the paper's ultimate bound b = 3.9633: h_mid = ln(1 + 0.42/39.633..)/L.
    let s = Universal::new([0.42, L, 10.0, 1e-6]).unwrap();
    let b = 3.9633;
    let mid = (1.0 + 0.42 / (10.0 * b + 1e-6_f64)).ln() / L;
    assert!(rel(s.h_mid(b), mid) < 1e-14); // 1e-14 relative
                                           // = 1.72262e-4 s by hand: ln(1.0105972) = 0.0105414, / 61.1945. (The paper prints
                                           // h_mid = 0.180 ms for this b; the formula as printed gives 0.172 ms.)
    assert!((s.h_mid(b) - 1.72262e-4).abs() < 1e-9);

    // (10) with the erratum: nu2 (M1 |x0| + M2 wbar) + nu3.
    // M1 = 2, |x0| = 1.5, M2 = 4, wbar = 0.25: M1 |x0| + M2 wbar = 4,
    // nu = (3, 2, 1, 1): ln(1 + 3/(4 + 1))/2 = ln(1.6)/2.
    let s = Universal::new([3.0, 2.0, 1.0, 1.0]).unwrap();
    let h_min = s.h_min(2.0, 4.0, 0.25, 1.5);
    assert!(rel(h_min, 1.6_f64.ln() / 2.0) < 1e-15); // 1e-15 relative
                                                     // The printed formula (M2 instead of M2 wbar) would give ln(1 + 3/8)/2 instead.
    assert!(rel(h_min, 1.375_f64.ln() / 2.0) > 0.1);
    assert!(h_min < s.h_max());
}

#[test]
fn functional_form_agrees_with_theorem_1() {
    let s = Universal::new([0.42, L, 10.0, 1e-6]).unwrap();
    for &r in &[0.0, 1e-9, 0.3, 1.0, 3.9633, 1e6] {
        // Theorem 2 with nu2(r) = 10 r is Theorem 1: same arithmetic, bit for bit.
        let f = functional_interval([0.42, L, 10.0 * r, 1e-6]).unwrap();
        assert_eq!(f, s.interval(r));
        assert_eq!(interval_of(&s, r).unwrap(), s.interval(r));
        assert_eq!(NuFunctions::nu(&s, r), [0.42, L, 10.0 * r, 1e-6]);
    }
    // Negative r is read as |r|.
    assert_eq!(interval_of(&s, -1.0).unwrap(), s.interval(1.0));
}

#[test]
fn functional_interval_hand_value_and_closures() {
    // nu = (3, 2, 0, 2): ln(1 + 3/2)/2 = ln(2.5)/2 (1e-15 relative); nu2 = 0 is allowed.
    let h = functional_interval([3.0, 2.0, 0.0, 2.0]).unwrap();
    assert!(rel(h, 2.5_f64.ln() / 2.0) < 1e-15);
    // nu3 = 0 is allowed too when nu2 > 0.
    let h = functional_interval([3.0, 2.0, 2.0, 0.0]).unwrap();
    assert!(rel(h, 2.5_f64.ln() / 2.0) < 1e-15);
    // Theorem 3 with every coefficient state dependent, as a closure:
    // at r = 2: nu = (1 + r, 1 + r^2, r^3, 1) = (3, 5, 8, 1): ln(1 + 3/9)/5.
    let nu = |r: f64| [1.0 + r, 1.0 + r * r, r * r * r, 1.0];
    let h = interval_of(&nu, 2.0).unwrap();
    assert!(rel(h, (4.0_f64 / 3.0).ln() / 5.0) < 1e-15);
    // At r = 0 the closure gives nu2 + nu3 = 1 > 0; a bad closure is reported.
    let bad = |r: f64| [1.0, 1.0, r, 0.0];
    assert_eq!(interval_of(&bad, 0.0), Err(SamplerError::NotPositive { name: "nu2 + nu3", value: 0.0 }));
}

#[test]
fn functional_interval_validation() {
    use SamplerError::*;
    let cases: [([f64; 4], SamplerError); 8] = [
        ([0.0, 1.0, 1.0, 1.0], NotPositive { name: "nu0", value: 0.0 }),
        ([1.0, -1.0, 1.0, 1.0], NotPositive { name: "nu1", value: -1.0 }),
        ([1.0, 1.0, -1.0, 1.0], Negative { name: "nu2", value: -1.0 }),
        ([1.0, 1.0, 1.0, -2.0], Negative { name: "nu3", value: -2.0 }),
        ([1.0, 1.0, 0.0, 0.0], NotPositive { name: "nu2 + nu3", value: 0.0 }),
        ([f64::INFINITY, 1.0, 1.0, 1.0], NotFinite { name: "nu0", value: f64::INFINITY }),
        ([1.0, 1.0, f64::NEG_INFINITY, 1.0], NotFinite { name: "nu2", value: f64::NEG_INFINITY }),
        ([1.0, 1.0, 1.0, f64::INFINITY], NotFinite { name: "nu3", value: f64::INFINITY }),
    ];
    for (nu, expected) in &cases {
        assert_eq!(functional_interval(*nu), Err(*expected), "nu = {nu:?}");
    }
    // Huge but finite values are accepted.
    assert!(functional_interval([1.0, 1.0, 1.0, 1e300]).is_ok());
    // NaN: compare by variant and name (NaN != NaN).
    match functional_interval([1.0, f64::NAN, 1.0, 1.0]) {
        Err(NotFinite { name: "nu1", value }) => assert!(value.is_nan()),
        other => panic!("unexpected {other:?}"),
    }
}

#[test]
fn universal_rejects_bad_coefficients() {
    use SamplerError::*;
    let good = [0.42, L, 10.0, 1e-6];
    let names = ["nu0", "nu1", "nu2", "nu3"];
    for i in 0..4 {
        for bad in [0.0, -1.0, -0.0] {
            let mut nu = good;
            nu[i] = bad;
            assert_eq!(Universal::new(nu), Err(NotPositive { name: names[i], value: bad }));
        }
        for bad in [f64::INFINITY, f64::NEG_INFINITY] {
            let mut nu = good;
            nu[i] = bad;
            assert_eq!(Universal::new(nu), Err(NotFinite { name: names[i], value: bad }));
        }
        let mut nu = good;
        nu[i] = f64::NAN;
        let err = Universal::new(nu).unwrap_err();
        assert!(matches!(err, NotFinite { .. }) && err.name() == names[i] && err.value().is_nan());
    }
    assert_eq!(Universal::new(good).unwrap().nu(), good);
}

#[test]
fn error_display_messages() {
    let e = Universal::new([0.42, L, -1.0, 1e-6]).unwrap_err();
    assert_eq!(e.to_string(), "nu2 must be positive and finite, got -1");
    let e = Lebesgue::new(L, 1.0, -0.5, 2.8, 0.0).unwrap_err();
    assert_eq!(e.to_string(), "m2 must be non-negative and finite, got -0.5");
    let e = Lebesgue::new(L, 1.0, 1.0, 2.8, f64::NAN).unwrap_err();
    assert_eq!(e.to_string(), "wbar must be finite, got NaN");
    let e = Universal::new([f64::INFINITY, L, 1.0, 1.0]).unwrap_err();
    assert_eq!(e.to_string(), "nu0 must be finite, got inf");
    let e = functional_interval([1.0, 1.0, 0.0, 0.0]).unwrap_err();
    assert_eq!(e.to_string(), "nu2 + nu3 must be positive and finite, got 0");
    // It is a std error.
    let boxed: Box<dyn std::error::Error> = Box::new(e);
    assert!(boxed.to_string().contains("nu2 + nu3"));
}

#[test]
fn lebesgue_interval_hand_values() {
    // L = 2, M1 = 1, M2 = 2, delta = 3, wbar = 0.5: M1 r + M2 wbar = r + 1.
    // h(2) = ln(1 + 3/3)/2 = ln(2)/2, h(0) = ln(4)/2 (1e-15 relative).
    let s = Lebesgue::new(2.0, 1.0, 2.0, 3.0, 0.5).unwrap();
    assert!(rel(s.interval(2.0), core::f64::consts::LN_2 / 2.0) < 1e-15);
    assert!(rel(s.interval(0.0), core::f64::consts::LN_2) < 1e-15);
    assert_eq!(s.interval(-2.0), s.interval(2.0));
    // Tiny ratio: delta/(M1 r + M2 wbar) = 3/(3e18 + 1) ~ 1e-18, h = 1e-18/2 (1e-15 rel).
    assert!(rel(s.interval(3e18), 1e-18 / 2.0) < 1e-15);
    assert_eq!((s.l(), s.m1(), s.m2(), s.delta(), s.wbar()), (2.0, 1.0, 2.0, 3.0, 0.5));
}

#[test]
fn lebesgue_is_infinite_without_disturbance_at_the_origin() {
    let s = Lebesgue::new(L, 2.414, 1.0, 2.8, 0.0).unwrap();
    assert_eq!(s.interval(0.0), f64::INFINITY);
    assert_eq!(s.interval(-0.0), f64::INFINITY);
    // Finite as soon as r > 0: ln(1 + 2.8/2.414)/L (1e-15 relative).
    assert!(rel(s.interval(1.0), (1.0 + 2.8 / 2.414_f64).ln() / L) < 1e-15);
    // Also with M2 = 0 and wbar > 0.
    let s = Lebesgue::new(L, 2.414, 0.0, 2.8, 0.6).unwrap();
    assert_eq!(s.interval(0.0), f64::INFINITY);
    // No Theorem 1 equivalent (nu3 = M2 wbar = 0).
    assert_eq!(s.as_universal(), None);
}

#[test]
fn lebesgue_as_universal_agrees() {
    let s = Lebesgue::new(L, 2.414, 1.5, 2.8, 0.6).unwrap();
    let u = s.as_universal().unwrap();
    // Coefficient matching nu = (delta, L, M1, M2 wbar).
    assert_eq!(u.nu(), [2.8, L, 2.414, 1.5 * 0.6]);
    for &r in &[0.0, 0.1, 1.0, 5.0, 1e9] {
        // Same arithmetic: equal to the last bit (allow 1e-15 relative anyway).
        assert!(rel(u.interval(r), s.interval(r)) <= 1e-15, "r = {r}");
    }
}

#[test]
fn lebesgue_rejects_bad_parameters() {
    use SamplerError::*;
    assert_eq!(Lebesgue::new(0.0, 1.0, 1.0, 1.0, 1.0), Err(NotPositive { name: "l", value: 0.0 }));
    assert_eq!(Lebesgue::new(1.0, -1.0, 1.0, 1.0, 1.0), Err(NotPositive { name: "m1", value: -1.0 }));
    assert_eq!(Lebesgue::new(1.0, 1.0, 1.0, 0.0, 1.0), Err(NotPositive { name: "delta", value: 0.0 }));
    assert_eq!(Lebesgue::new(1.0, 1.0, 1.0, 1.0, -1.0), Err(Negative { name: "wbar", value: -1.0 }));
    assert_eq!(Lebesgue::new(1.0, 1.0, f64::INFINITY, 1.0, 1.0), Err(NotFinite { name: "m2", value: f64::INFINITY }));
    // Zero is fine for m2 and wbar.
    assert!(Lebesgue::new(1.0, 1.0, 0.0, 1.0, 0.0).is_ok());
}

/// The samplers, now written once in `formula`, compute what their f64 code computed before,
/// bit for bit (the simulator's outputs depend on these bits).
#[test]
fn samplers_keep_their_arithmetic_bit_for_bit() {
    use selftrig_sampler::{Homogeneous, IssGronwall};
    let nus = [[0.42, L, 10.0, 1e-6], [0.14, L, 3.3, 7.86], [0.3, 2.0, 1e-9, 0.1], [7.0, 0.3, 5.0, 1e3]];
    let rs: [f64; 9] = [0.0, 1e-300, 1e-9, 0.37, 1.0, 2.5, 1e3, 1e150, -0.8];
    for nu in nus {
        let s = Universal::new(nu).unwrap();
        let [nu0, nu1, nu2, nu3] = nu;
        for r in rs {
            let old = libm::log1p(nu0 / (nu2 * r.abs() + nu3)) * (1.0 / nu1);
            assert_eq!(s.interval(r).to_bits(), old.to_bits(), "{nu:?} at {r}");
            let f = [nu0, nu1, nu2 * r.abs(), nu3];
            let old = libm::log1p(f[0] / (f[2] + f[3])) * (1.0 / f[1]);
            assert_eq!(functional_interval(f).unwrap().to_bits(), old.to_bits(), "{f:?}");
        }
    }
    let leb = Lebesgue::new(L, 2.414, 1.0, 2.8, 0.6).unwrap();
    let h = Homogeneous::new(0.0051, 2.0).unwrap();
    let g = IssGronwall::new(5.0, 0.079, 90.0).unwrap();
    for r in rs {
        let old = libm::log1p(2.8 / (2.414 * r.abs() + 1.0 * 0.6)) * (1.0 / L);
        assert_eq!(leb.interval(r).to_bits(), old.to_bits(), "Lebesgue at {r}");
        let old = 0.0051 * libm::pow(1.0 + r * r, -0.5 * 2.0);
        assert_eq!(h.interval(r).to_bits(), old.to_bits(), "homogeneous at {r}");
        for fnorm in [0.0, 3.0, 1e6] {
            let old = libm::log1p(5.0 * 0.079 * r.abs() / ((1.0 + 0.079) * (fnorm + 90.0))) / 5.0;
            assert_eq!(g.interval(r, fnorm).to_bits(), old.to_bits(), "ISS-Gronwall at {r}, {fnorm}");
        }
    }
    let no_w = Lebesgue::new(L, 2.414, 1.0, 2.8, 0.0).unwrap();
    assert_eq!(no_w.interval(0.0), f64::INFINITY);
    assert_eq!(IssGronwall::new(5.0, 0.079, 0.0).unwrap().interval(0.0, 0.0), f64::INFINITY);
}
