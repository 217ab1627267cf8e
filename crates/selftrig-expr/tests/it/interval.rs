//! Interval evaluation: enclosure of point values, tightness, domains.

use crate::common;

use common::Rng;
use selftrig_expr::{compile, Interval};

/// Expression and the range the variables' boxes are drawn from.
const ENCLOSURE_CASES: &[(&str, (f64, f64))] = &[
    ("-x*y - 2*y*z - x - z", (-5.0, 5.0)),
    ("2*x*y*z + 3*z^2 - y", (-5.0, 5.0)),
    ("eta*x*y", (-5.0, 5.0)),
    ("x + y", (-5.0, 5.0)),
    ("sin(x) + cos(y)", (-10.0, 10.0)),
    ("sin(x*y) - cos(3*z)", (-4.0, 4.0)),
    ("cos(x)^2 - sin(y)^3", (-10.0, 10.0)),
    ("exp(x) - exp(-y) + exp(x*y/4)", (-5.0, 5.0)),
    ("ln(x) + sqrt(y) + log10(z)", (-1.0, 5.0)),
    ("sqrt(x^2 + y^2) - ln(1 + z^2)", (-5.0, 5.0)),
    ("x/y + 1/(1 + z^2)", (-3.0, 3.0)),
    ("(x - y)/(z + 4)", (-3.0, 3.0)),
    ("x^2 - 2*x*y + y^3 - z^4 + x^5", (-3.0, 3.0)),
    ("x^-2 + y^-3 - z^-1", (-3.0, 3.0)),
    ("x^0.5 + y^1.5 + z^(1/3)", (-1.0, 4.0)),
    ("x^y + 2^z", (0.0, 3.0)),
    ("(x - 1)^y", (-2.0, 2.0)),
    ("abs(x) - abs(y - z) + sign(x*y)", (-3.0, 3.0)),
    ("tanh(x) * atan(y) + sinh(z) - cosh(x - z)", (-4.0, 4.0)),
    ("min(x, y) + max(x, z^2) - min(y, 1)", (-3.0, 3.0)),
    ("atan2(y, x) + atan2(z, 1)", (-3.0, 3.0)),
    ("tan(x) + asin(y/3) + acos(z/3)", (-4.0, 4.0)),
    ("sin(x)^2 + cos(x)^2 - 1", (-10.0, 10.0)),
    ("pi*x - 0.1*y + sin(1)*z + 1/3", (-3.0, 3.0)),
    ("exp(sin(x)*10) / (2 + cos(y*z))", (-3.0, 3.0)),
];

#[test]
fn interval_encloses_point_values() {
    let vars = ["x", "y", "z", "eta"];
    let mut rng = Rng::new(7);
    for &(src, (lo, hi)) in ENCLOSURE_CASES {
        let p = compile(src, &vars).unwrap_or_else(|e| panic!("{src}: {e}"));
        let mut finite_points = 0;
        for _ in 0..400 {
            let boxes: Vec<Interval> = vars.iter().map(|_| rng.sub_interval(lo, hi)).collect();
            let iv = p.eval_interval(&boxes);
            for _ in 0..25 {
                let x: Vec<f64> = boxes.iter().map(|&b| rng.point_in(b)).collect();
                let v = p.eval(&x);
                if v.is_nan() {
                    continue; // outside the domain
                }
                finite_points += 1;
                assert!(iv.contains(v), "{src}: value {v} at {x:?} not in {iv} for box {boxes:?}");
            }
        }
        assert!(finite_points > 1000, "{src}: only {finite_points} points in the domain");
    }
}

/// Checks `got` encloses `[lo, hi]` and exceeds it by no more than outward
/// rounding: 8 ulps-ish, i.e. 8 * EPSILON relative.
fn assert_about(got: Interval, lo: f64, hi: f64) {
    let tol = |v: f64| 8.0 * f64::EPSILON * v.abs().max(f64::MIN_POSITIVE);
    assert!(got.lo <= lo && got.lo >= lo - tol(lo) && got.hi >= hi && got.hi <= hi + tol(hi), "{got} is not [{lo}, {hi}] up to rounding");
}

fn eval1(src: &str, lo: f64, hi: f64) -> Interval {
    compile(src, &["x"]).unwrap().eval_interval(&[Interval::new(lo, hi)])
}

#[test]
fn tightness() {
    // Even power of an interval containing 0 starts exactly at 0.
    let sq = eval1("x^2", -1.0, 2.0);
    assert_eq!(sq.lo, 0.0);
    assert_about(sq, 0.0, 4.0);
    // The dependency problem: x*x is evaluated as a product of two boxes.
    assert_about(eval1("x*x", -1.0, 2.0), -2.0, 4.0);
    assert_about(eval1("x^3", -2.0, 1.0), -8.0, 1.0);
    assert_about(eval1("x^4", -2.0, 1.0), 0.0, 16.0);
    assert_about(eval1("x^-2", 1.0, 2.0), 0.25, 1.0);
    assert_about(eval1("x + 1", 1.0, 2.0), 2.0, 3.0);
    assert_about(eval1("2*x - 1", 1.0, 2.0), 1.0, 3.0);
    assert_about(eval1("abs(x)", -3.0, 2.0), 0.0, 3.0);
    assert_about(eval1("exp(x)", 0.0, 1.0), 1.0, std::f64::consts::E);
    assert_about(eval1("cosh(x)", -1.0, 2.0), 1.0, 2f64.cosh());
    assert_about(eval1("min(x, 1)", 0.0, 2.0), 0.0, 1.0);
    // Exact operations stay exact.
    assert_eq!(eval1("-x", 1.0, 2.0), Interval::new(-2.0, -1.0));
    assert_eq!(eval1("abs(x)", -3.0, 2.0), Interval::new(0.0, 3.0));
    assert_eq!(eval1("0*x + 5", 1.0, 2.0), Interval::point(5.0));
    // Point boxes give narrow results.
    assert!(eval1("sin(x)*exp(x)", 0.7, 0.7).width() < 1e-14);
}

#[test]
fn periodic_functions() {
    use std::f64::consts::PI;
    assert_eq!(eval1("sin(x)", 0.0, 7.0), Interval::new(-1.0, 1.0));
    assert_eq!(eval1("cos(x)", -100.0, -90.0), Interval::new(-1.0, 1.0));
    assert_eq!(eval1("sin(x)", f64::NEG_INFINITY, 0.0), Interval::new(-1.0, 1.0));
    let s = eval1("sin(x)", 1.0, 2.0); // contains pi/2
    assert_eq!(s.hi, 1.0);
    assert_about(s, 1f64.sin(), 1.0);
    let s = eval1("sin(x)", 4.0, 5.0); // contains 3pi/2
    assert_eq!(s.lo, -1.0);
    let c = eval1("cos(x)", -0.1, 0.1);
    assert_eq!(c.hi, 1.0);
    assert_about(c, 0.1f64.cos(), 1.0);
    let c = eval1("cos(x)", 3.0, 3.5); // contains pi
    assert_eq!(c.lo, -1.0);
    // Monotone pieces.
    assert_about(eval1("sin(x)", 2.0, 3.0), 3f64.sin(), 2f64.sin());
    assert_about(eval1("cos(x)", 0.5, 1.5), 1.5f64.cos(), 0.5f64.cos());
    // tan across a pole is unbounded; between poles it is monotone.
    assert_eq!(eval1("tan(x)", 1.0, 2.0), Interval::ENTIRE);
    assert_about(eval1("tan(x)", -1.0, 1.0), -(1f64.tan()), 1f64.tan());
    // Near a multiple of pi the bound is still valid.
    let s = eval1("sin(x)", PI, PI);
    assert!(s.contains(PI.sin()) && s.width() < 1e-30);
}

#[test]
fn domains_and_empty_results() {
    // Partially outside: clipped.
    assert_about(eval1("sqrt(x)", -1.0, 4.0), 0.0, 2.0);
    assert_eq!(eval1("sqrt(x)", -1.0, 4.0).lo, 0.0);
    let l = eval1("ln(x)", -1.0, 1.0);
    assert_eq!(l.lo, f64::NEG_INFINITY);
    assert_about(Interval::new(-1.0, l.hi), -1.0, 0.0);
    assert_about(eval1("asin(x)", 0.0, 3.0), 0.0, std::f64::consts::FRAC_PI_2);
    assert_about(eval1("x^0.5", -4.0, 9.0), 0.0, 3.0);
    // Entirely outside: empty, and emptiness propagates.
    for src in ["sqrt(x)", "ln(x)", "log10(x)", "x^0.5", "sqrt(x) + 1", "0*ln(x)", "exp(sqrt(x))"] {
        let iv = eval1(src, -2.0, -1.0);
        assert!(iv.is_empty(), "{src}: {iv}");
    }
    assert!(eval1("asin(x)", 1.5, 2.0).is_empty());
    assert!(eval1("acos(x)", -3.0, -2.0).is_empty());
    assert!(eval1("min(sqrt(x), 1)", -3.0, -2.0).is_empty());
    assert!(Interval::EMPTY.hull(Interval::point(1.0)) == Interval::point(1.0));
    // A negative base with an exponent range containing integers.
    let p = compile("x^y", &["x", "y"]).unwrap();
    let iv = p.eval_interval(&[Interval::new(-2.0, -1.0), Interval::new(1.5, 2.5)]);
    assert_eq!(iv, Interval::ENTIRE);
    // A negative base with an integer exponent.
    let iv = p.eval_interval(&[Interval::new(-2.0, -1.0), Interval::point(3.0)]);
    assert_about(iv, -8.0, -1.0);
}

#[test]
fn division() {
    assert_eq!(eval1("1/x", -1.0, 1.0), Interval::ENTIRE);
    assert_eq!(eval1("1/x", 0.0, 1.0), Interval::ENTIRE);
    assert_eq!(eval1("x/x", -1.0, 1.0), Interval::ENTIRE);
    assert_about(eval1("1/x", 2.0, 4.0), 0.25, 0.5);
    assert_about(eval1("x/(x + 10)", -1.0, 1.0), -1.0 / 9.0, 1.0 / 9.0);
    let iv = eval1("1/x", 2.0, 4.0);
    assert!(!iv.lo.is_nan() && !iv.hi.is_nan());
}

#[test]
fn interval_type() {
    let a = Interval::new(1.0, 3.0);
    let b = Interval::new(-2.0, 0.5);
    assert_eq!(a.width(), 2.0);
    // 1 - 0.3 rounds down to 0.7 in f64, so the width is rounded up; 1 - 0.1
    // rounds up to 0.9, which is kept.
    assert_eq!(Interval::new(0.3, 1.0).width(), 0.7000000000000001);
    assert_eq!(Interval::new(0.1, 1.0).width(), 0.9);
    assert_eq!(a.mid(), 2.0);
    assert!(a.contains(1.0) && a.contains(3.0) && !a.contains(3.5));
    assert_eq!(a.hull(b), Interval::new(-2.0, 3.0));
    assert!(a.intersect(b).is_empty());
    assert_about(a + b, -1.0, 3.5);
    assert_about(a - b, 0.5, 5.0);
    assert_about(a * b, -6.0, 1.5);
    assert_about(b / a, -2.0, 0.5);
    assert_eq!(-a, Interval::new(-3.0, -1.0));
    assert_about(b.sqr(), 0.0, 4.0);
    assert_eq!(b.sqr().lo, 0.0);
    assert_about(b.powi(3), -8.0, 0.125);
    assert_about(a + 1.0, 2.0, 4.0);
    assert_eq!(Interval::ENTIRE.mid(), 0.0);
    assert!(Interval::EMPTY.is_empty() && Interval::EMPTY.mid().is_nan());
    assert!(Interval::ENTIRE.encloses(a) && !a.encloses(b));
    // Outward rounding really widens inexact results.
    let t = Interval::point(0.1) + Interval::point(0.2);
    assert!(t.lo < 0.1 + 0.2 && 0.1 + 0.2 < t.hi);
    assert_eq!(format!("{:.2}", Interval::new(0.5, 1.25)), "[0.50, 1.25]");
}

#[test]
#[should_panic(expected = "lo = 2 > hi = 1")]
fn inverted_interval_panics() {
    let _ = Interval::new(2.0, 1.0);
}

#[test]
fn inexact_constants_are_enclosed() {
    // pi and the folded 1/3 are not f64 values: their enclosures are not
    // points, and they contain the real numbers.
    let p = compile("pi", &[]).unwrap().eval_interval(&[]);
    assert!(p.lo <= std::f64::consts::PI && std::f64::consts::PI < p.hi);
    let t = compile("1/3", &[]).unwrap().eval_interval(&[]);
    assert!(t.lo < 1.0 / 3.0 && 1.0 / 3.0 < t.hi && t.width() < 1e-15);
    let t = compile("3*(1/3) - 1", &[]).unwrap().eval_interval(&[]);
    assert!(t.contains(0.0));
}

/// Whether `iv` contains the exact real number `v + err` (with `err` tiny
/// compared to `v`, as produced by error-free transformations).
fn contains_exact(iv: Interval, v: f64, err: f64) -> bool {
    let lo_ok = iv.lo < v || (iv.lo == v && err >= 0.0);
    let hi_ok = iv.hi > v || (iv.hi == v && err <= 0.0);
    lo_ok && hi_ok
}

#[test]
fn arithmetic_rounding_is_outward() {
    // The exact results of +, -, *, / and sqrt are known through error-free
    // transformations (TwoSum, FMA residuals), so we can check that the
    // rounded bounds really enclose the real result, which point-evaluation
    // checks cannot detect.
    let mut rng = Rng::new(11);
    for _ in 0..20000 {
        let a = rng.uniform(-10.0, 10.0);
        let b = rng.uniform(-10.0, 10.0);
        let (pa, pb) = (Interval::point(a), Interval::point(b));

        let s = a + b;
        let bb = s - a;
        let err = (a - (s - bb)) + (b - bb);
        assert!(contains_exact(pa + pb, s, err), "{a} + {b}");
        let d = a - b;
        let bb = d - a;
        let err = (a - (d - bb)) + (-b - bb);
        assert!(contains_exact(pa - pb, d, err), "{a} - {b}");

        let p = a * b;
        assert!(contains_exact(pa * pb, p, a.mul_add(b, -p)), "{a} * {b}");

        let q = a / b;
        // a/b = q + r/b with r = a - q*b exact.
        let r = (-q).mul_add(b, a);
        assert!(contains_exact(pa / pb, q, r / b), "{a} / {b}");

        let x = a.abs();
        let sq = x.sqrt();
        // sqrt(x) = sq + (x - sq^2)/(2 sq) to first order.
        let res = (-sq).mul_add(sq, x);
        assert!(contains_exact(Interval::point(x).sqrt(), sq, res), "sqrt {x}");

        let sq2 = a * a;
        assert!(contains_exact(pa.sqr(), sq2, a.mul_add(a, -sq2)), "{a}^2");
    }
}
