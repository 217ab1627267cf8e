//! The polynomial type against the expression engine: conversion against evaluation at random
//! points, derivatives against symbolic derivatives, constant folding, and the messages of
//! non-polynomial expressions.

use crate::common;

use common::Rng;
use selftrig_expr::{parse, Poly, PolyError};

const VARS: [&str; 3] = ["x", "y", "z"];

fn lookup(s: &str) -> Option<Poly> {
    VARS.iter().position(|v| *v == s).map(|i| Poly::var(VARS.len(), i))
}

fn conv(src: &str) -> Result<Poly, PolyError> {
    Poly::from_ast(&parse(src).unwrap(), VARS.len(), &lookup)
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

/// Polynomial expressions, written in ways that need expansion and folding.
const POLYNOMIALS: &[&str] = &[
    "-x*y - 2*y*z - x - z",
    "2*x*y*z + 3*z^2 - y",
    "(x + 2*y)^2 - x*(x - 1)/4 + cos(0)*pi",
    "(x - y + z/3)^5",
    "cos(0.1)*x + sqrt(2)*y^2 - 2^3*z + exp(1)/ln(3)",
    "-(x^2 - y)^3 / sqrt(7) + min(1, 2)*max(x^0, 3)*z",
    "(x*y - z)^2*(x + 1) - 10^-2*x^4 + (1 + 2)^0.5*y",
    "x^2 - x^2 + y",
];

#[test]
fn conversion_agrees_with_evaluation_at_random_points() {
    let mut rng = Rng::new(8);
    for src in POLYNOMIALS {
        let p = conv(src).unwrap_or_else(|e| panic!("{src}: {e}"));
        let f = parse(src).unwrap().compile(&VARS).unwrap();
        for _ in 0..200 {
            let z: Vec<f64> = (0..3).map(|_| rng.uniform(-2.0, 2.0)).collect();
            let (a, b) = (p.eval(&z), f.eval(&z));
            assert!(close(a, b, 1e-12), "{src} at {z:?}: polynomial {a}, expression {b}");
        }
    }
}

#[test]
fn derivatives_agree_with_symbolic_derivatives() {
    let mut rng = Rng::new(9);
    for src in POLYNOMIALS {
        let p = conv(src).unwrap();
        for (i, v) in VARS.iter().enumerate() {
            let dp = p.derivative(i);
            let da = parse(src).unwrap().derivative(v).compile(&VARS).unwrap();
            for _ in 0..50 {
                let z: Vec<f64> = (0..3).map(|_| rng.uniform(-2.0, 2.0)).collect();
                let (a, b) = (dp.eval(&z), da.eval(&z));
                assert!(close(a, b, 1e-11), "d/d{v} {src} at {z:?}: polynomial {a}, symbolic {b}");
            }
        }
    }
}

#[test]
fn constant_sub_expressions_fold_to_numbers() {
    let p = conv("cos(0.1)*x").unwrap();
    assert_eq!(p.len(), 1);
    assert_eq!(p.coeff(&[1, 0, 0]), 0.1f64.cos());
    assert_eq!(p.degree_range(), Some((1, 1)));
    assert_eq!(conv("2^3").unwrap().as_constant(), Some(8.0));
    assert_eq!(conv("sqrt(2)*y").unwrap().coeff(&[0, 1, 0]), 2f64.sqrt());
    assert_eq!(conv("x/sqrt(2)").unwrap().coeff(&[1, 0, 0]), 1.0 / 2f64.sqrt());
    assert_eq!(conv("pi*z").unwrap().coeff(&[0, 0, 1]), std::f64::consts::PI);
    // A function of an argument that cancels to a constant is a constant too.
    assert_eq!(conv("sin((x + 1) - x)").unwrap().as_constant(), Some(1f64.sin()));
    // Identifiers the caller resolves to numbers are constants.
    let k = |s: &str| if s == "k" { Some(Poly::constant(1, 4.0)) } else { (s == "x").then(|| Poly::var(1, 0)) };
    let p = Poly::from_ast(&parse("sqrt(k)*x^k").unwrap(), 1, &k).unwrap();
    assert_eq!(p.coeff(&[4]), 2.0);
}

#[test]
fn arithmetic_degrees_and_cancellation() {
    let p = conv("(x + y)^2").unwrap();
    assert_eq!(p.coeff(&[1, 1, 0]), 2.0);
    assert_eq!((p.degree(), p.len()), (2, 3));
    assert!(conv("x - x").unwrap().is_zero());
    assert!(conv("0.1*x + 0.2*x - 0.3*x").unwrap().is_zero(), "rounding noise is dropped");
    assert_eq!(conv("x*y^2 + z").unwrap().degree_in(&[1]), 2);
    assert_eq!(conv("x*y^2 + z").unwrap().min_degree_in(&[0, 1]), 0);
    let h = conv("x^3 + y + 2").unwrap().homogenize(2, 3);
    assert_eq!(h.degree_range(), Some((3, 3)));
    assert_eq!(h.coeff(&[0, 1, 2]), 1.0);
    assert_eq!(h.coeff(&[0, 0, 3]), 2.0);
    // x -> y, y -> y, z -> x in two variables.
    let m = conv("x*y + z").unwrap().map_vars(2, &[1, 1, 0]);
    assert_eq!(m, Poly::monomial(vec![0, 2], 1.0).add(&Poly::var(2, 0)));
    let c = conv("x*y").unwrap().compose(&[Poly::var(1, 0), Poly::constant(1, 3.0), Poly::zero(1)]);
    assert_eq!(c, Poly::monomial(vec![1], 3.0));
    assert_eq!(conv("x*y").unwrap().pow(0), Poly::constant(3, 1.0));
}

#[test]
fn printing_round_trips() {
    let names: Vec<String> = VARS.iter().map(|s| s.to_string()).collect();
    let p = conv("(x - 2*y)^2 - 0.5*z").unwrap();
    assert_eq!(p.to_text(&names), "4*y^2 - 4*x*y + x^2 - 0.5*z");
    let back = Poly::from_ast(&p.to_ast(&names), 3, &lookup).unwrap();
    assert_eq!(back, p);
    assert_eq!(Poly::zero(3).to_text(&names), "0");
}

#[test]
fn non_polynomial_expressions_name_the_part_and_the_reason() {
    for (src, msg) in [
        ("x*sin(x)", "`sin(x)` applies `sin` to `x`, which is not a constant"),
        ("y + x/(y + 1)", "`x/(y + 1)` divides by `y + 1`, which is not a constant"),
        ("x/(1 - 1)", "`x/(1 - 1)` divides by 0"),
        ("x^-1", "`x^-1` has the exponent -1, not an integer in 0..=64"),
        ("2*x^0.5", "`x^0.5` has the exponent 0.5, not an integer in 0..=64"),
        ("x^65", "`x^65` has the exponent 65, not an integer in 0..=64"),
        ("x^y", "`x^y` has the exponent `y`, which is not a constant"),
        ("x + w", "unknown variable `w`"),
        ("atan2(1, x)", "`atan2(1, x)` applies `atan2` to `x`, which is not a constant"),
    ] {
        let err = conv(src).unwrap_err();
        assert_eq!(err.to_string(), msg, "{src}");
    }
    assert!(matches!(conv("abs(z)"), Err(PolyError::Function { func: "abs", .. })));
}
