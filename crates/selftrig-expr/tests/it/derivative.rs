//! Symbolic derivatives against finite differences, exact symbolic cases,
//! and the Display round trip.

use crate::common;

use common::Rng;
use selftrig_expr::{compile, parse, Ast};

/// Expressions and the sampling range of their variables (where they are
/// smooth).
const CASES: &[(&str, (f64, f64))] = &[
    ("-x*y - 2*y*z - x - z", (-3.0, 3.0)),
    ("2*x*y*z + 3*z^2 - y", (-3.0, 3.0)),
    ("x^3 - 4*x^2*y + y^-2", (0.5, 2.0)),
    ("sin(x)*cos(y) + tan(z/2)", (-2.0, 2.0)),
    ("exp(x*y) - ln(z) + log10(x + 3)", (0.2, 2.0)),
    ("sqrt(x^2 + y^2 + 1) / (1 + z^2)", (-3.0, 3.0)),
    ("asin(x/3) + acos(y/3) + atan(z)", (-2.0, 2.0)),
    ("sinh(x) * cosh(y) - tanh(x*z)", (-2.0, 2.0)),
    ("x^y + 2^z + z^0.5", (0.3, 2.0)),
    ("pow(x, y*z)", (0.3, 2.0)),
    ("abs(x)*y + sign(y)*z", (0.2, 2.0)),
    ("atan2(y, x) * z", (0.2, 2.0)),
    ("min(x, y^2) + max(z, 1 - x)", (-2.0, 2.0)),
    ("x/(y*z) - (x - y)/(x + y + 10)", (0.5, 2.0)),
    ("pi*x^pi - 1/3*y", (0.5, 2.0)),
];

/// Central difference of `f` along coordinate `i`.
fn central_difference(f: &selftrig_expr::Program, x: &[f64], i: usize) -> f64 {
    let h = 1e-5 * x[i].abs().max(1.0);
    let (mut xp, mut xm) = (x.to_vec(), x.to_vec());
    xp[i] += h;
    xm[i] -= h;
    (f.eval(&xp) - f.eval(&xm)) / (xp[i] - xm[i])
}

#[test]
fn derivatives_match_central_differences() {
    let vars = ["x", "y", "z"];
    let mut rng = Rng::new(3);
    for &(src, (lo, hi)) in CASES {
        let ast = parse(src).unwrap();
        let f = ast.compile(&vars).unwrap();
        for (i, v) in vars.iter().enumerate() {
            let d = ast.derivative(v);
            let df = d.compile(&vars).unwrap_or_else(|e| panic!("d/d{v} {src} = {d}: {e}"));
            let mut checked = 0;
            for _ in 0..300 {
                let x: Vec<f64> = vars.iter().map(|_| rng.uniform(lo, hi)).collect();
                // Skip points next to the kinks of min/max/abs/sign.
                if src.contains("min") && ((x[0] - x[1] * x[1]).abs() < 1e-3 || (x[2] - 1.0 + x[0]).abs() < 1e-3) {
                    continue;
                }
                let (got, fd) = (df.eval(&x), central_difference(&f, &x, i));
                // Tolerance: 1e-6 relative, with an absolute floor of 1e-6.
                assert!((got - fd).abs() <= 1e-6 * fd.abs().max(1.0), "d/d{v} of {src} = {d} at {x:?}: {got} vs finite difference {fd}");
                checked += 1;
            }
            assert!(checked > 250, "{src}: {checked}");
        }
    }
}

fn d(src: &str, var: &str) -> String {
    parse(src).unwrap().derivative(var).to_string()
}

#[test]
fn exact_symbolic_derivatives() {
    assert_eq!(d("x^3", "x"), "3*x^2");
    assert_eq!(d("x^2", "x"), "2*x");
    assert_eq!(d("x^2 + 3*x + 1", "x"), "2*x + 3");
    assert_eq!(d("sin(x)", "x"), "cos(x)");
    assert_eq!(d("cos(x)", "x"), "-sin(x)");
    assert_eq!(d("exp(2*x)", "x"), "2*exp(2*x)");
    assert_eq!(d("ln(x)", "x"), "1/x");
    assert_eq!(d("x*y", "x"), "y");
    assert_eq!(d("x*y", "y"), "x");
    assert_eq!(d("y", "x"), "0");
    assert_eq!(d("pi*x", "x"), "pi");
    assert_eq!(d("x^-1", "x"), "-x^-2");
    assert_eq!(d("x^0.5", "x"), "0.5*x^-0.5");
    assert_eq!(d("-x1*x2 - 2*x2*x3 - x1 - x3", "x2"), "-x1 - 2*x3");
    assert_eq!(d("2*x1*x2*x3 + 3*x3^2 - x2", "x3"), "2*x1*x2 + 6*x3");
    assert_eq!(d("eta*x1*x2", "x1"), "eta*x2");
    assert_eq!(d("u2 + w", "w"), "1");
    assert_eq!(d("abs(x)", "x"), "sign(x)");
    assert_eq!(d("sqrt(x)", "x"), "1/(2*sqrt(x))");
    assert_eq!(d("log10(x)", "x"), "1/(x*ln(10))");
    // The value of d/dx x^3 at 2 is 12.
    let p = parse("x^3").unwrap().derivative("x").compile(&["x"]).unwrap();
    assert_eq!(p.eval(&[2.0]), 12.0);
}

/// Trees exercising every node kind and precedence combination.
fn round_trip_sources() -> Vec<String> {
    let mut v: Vec<String> = CASES.iter().map(|c| c.0.to_string()).collect();
    v.extend(
        [
            "-x^2",
            "(-x)^2",
            "2^3^2*x",
            "(x^y)^z",
            "x - (y - z)",
            "x - (y + z)",
            "x/(y/z)",
            "x/(y*z)",
            "-(x*y)",
            "x*-y",
            "x^-y^z",
            "--x",
            "-(x - y)",
            "-(-x)^2",
            "1e-7*x + 1e300*y",
            "0.1*x - 123456.789*y",
            "x^(1/3)",
            "-0.5*x",
            "x - -0.5",
            "sign(-x)*abs(x - y)",
            "atan2(-y, -(x + 1))",
            "min(-x, max(y, z))",
            "5e-324 + x",
            "-(x + y)*z^-(x - 1)",
        ]
        .iter()
        .map(|s| s.to_string()),
    );
    // Derivatives produce trees with shapes the parser would not.
    let more: Vec<String> = v
        .iter()
        .flat_map(|s| {
            let a = parse(s).unwrap();
            ["x", "y"].map(|var| a.derivative(var).to_string())
        })
        .collect();
    v.extend(more);
    v
}

#[test]
fn display_round_trip_evaluates_identically() {
    let vars = ["x", "y", "z"];
    let mut rng = Rng::new(5);
    for src in round_trip_sources() {
        let ast: Ast = parse(&src).unwrap();
        let printed = ast.to_string();
        let back = parse(&printed).unwrap_or_else(|e| panic!("{src} printed as {printed}: {e}"));
        // Printing is a fixed point after one round.
        assert_eq!(back.to_string(), printed, "{src}");
        let (p, q) = (ast.compile(&vars).unwrap(), back.compile(&vars).unwrap());
        for _ in 0..50 {
            let x: Vec<f64> = vars.iter().map(|_| rng.uniform(0.2, 2.0)).collect();
            let (a, b) = (p.eval(&x), q.eval(&x));
            assert!(a == b || (a.is_nan() && b.is_nan()), "{src} -> {printed}: {a} vs {b}");
        }
    }
}

#[test]
fn simplify_preserves_values() {
    let vars = ["x", "y", "z"];
    let mut rng = Rng::new(9);
    for src in round_trip_sources() {
        let ast = parse(&src).unwrap();
        let (p, q) = (ast.compile(&vars).unwrap(), ast.simplify().compile(&vars).unwrap());
        for _ in 0..50 {
            let x: Vec<f64> = vars.iter().map(|_| rng.uniform(0.2, 2.0)).collect();
            let (a, b) = (p.eval(&x), q.eval(&x));
            assert!((a - b).abs() <= 1e-12 * a.abs().max(1.0), "{src} vs {}: {a} vs {b}", ast.simplify());
        }
    }
}

#[test]
fn compile_convenience_matches_parse_then_compile() {
    let src = "sin(x)^2 + y";
    let a = compile(src, &["x", "y"]).unwrap();
    let b = parse(src).unwrap().compile(&["x", "y"]).unwrap();
    assert_eq!(a.eval(&[0.3, 0.4]), b.eval(&[0.3, 0.4]));
}
