//! Domains and jumps: `Program::undefined_on` flags every box that reaches outside a
//! function's domain (checked against point evaluation, which gives NaN or an unbounded value
//! at a point of the box), and passes boxes inside; `Jumps` finds the `sign` and `atan2` calls
//! that may jump on a box (checked by finding two close points with distant values).

use crate::common;

use common::Rng;
use proptest::prelude::*;
use selftrig_expr::{compile, first_undefined, parse, Func, Interval, JumpKind, Jumps, Program, UndefinedKind};

/// A value of a pole in the independent check: point evaluation gives NaN, an infinity, or a
/// number this large (`tan` at the `f64` nearest to `pi/2` is about 1.6e16, not infinite).
const POLE: f64 = 1e15;

fn iv(lo: f64, hi: f64) -> Interval {
    Interval::new(lo, hi)
}

/// Points of the box: its corners' coordinates (every coordinate at its ends and its middle,
/// plus `extra` values where they lie inside), then random points.
fn samples(b: &[Interval], extra: &[f64], rng: &mut Rng, random: usize) -> Vec<Vec<f64>> {
    let mut axis: Vec<Vec<f64>> = b.iter().map(|v| vec![v.lo, v.hi, v.mid()]).collect();
    for (a, v) in axis.iter_mut().zip(b) {
        a.extend(extra.iter().copied().filter(|&e| v.contains(e)));
    }
    let mut out: Vec<Vec<f64>> = vec![Vec::new()];
    for a in &axis {
        out = out.iter().flat_map(|p| a.iter().map(move |&c| [p.as_slice(), &[c]].concat())).collect();
    }
    for _ in 0..random {
        out.push(b.iter().map(|&v| rng.point_in(v)).collect());
    }
    out
}

/// Whether point evaluation at some sampled point of the box is NaN or a pole's value.
fn bad_point(p: &Program, b: &[Interval], extra: &[f64], rng: &mut Rng) -> Option<Vec<f64>> {
    samples(b, extra, rng, 2000).into_iter().find(|z| {
        let v = p.eval(z);
        v.is_nan() || v.abs() >= POLE
    })
}

/// `(source, boxes inside the domain, boxes reaching outside, function named, kind)` over
/// the variable `x` (and `y`); `extra` points for the independent check come from the case.
struct Case {
    src: &'static str,
    inside: &'static [&'static [(f64, f64)]],
    outside: &'static [&'static [(f64, f64)]],
    function: &'static str,
    kind: UndefinedKind,
}

const CASES: &[Case] = &[
    Case {
        src: "sqrt(x)",
        inside: &[&[(0.0, 4.0)], &[(1e-300, 1.0)], &[(0.0, 0.0)]],
        outside: &[&[(-1e-300, 1.0)], &[(-1.0, -0.5)]],
        function: "sqrt",
        kind: UndefinedKind::Negative,
    },
    Case { src: "x^0.5", inside: &[&[(0.0, 4.0)]], outside: &[&[(-0.25, 4.0)]], function: "sqrt", kind: UndefinedKind::Negative },
    Case {
        src: "ln(x)",
        inside: &[&[(1e-300, 1.0)], &[(0.5, 1e300)]],
        outside: &[&[(-0.5, 1.0)], &[(-2.0, -1.0)]],
        function: "ln",
        kind: UndefinedKind::Negative,
    },
    Case { src: "log(x)", inside: &[&[(1e-3, 1.0)]], outside: &[&[(0.0, 1.0)]], function: "ln", kind: UndefinedKind::Zero },
    Case { src: "log10(x)", inside: &[&[(1e-300, 1.0)]], outside: &[&[(-1e-300, 1.0)]], function: "log10", kind: UndefinedKind::Negative },
    Case { src: "log10(x)", inside: &[], outside: &[&[(0.0, 2.0)]], function: "log10", kind: UndefinedKind::Zero },
    Case {
        src: "asin(x)",
        inside: &[&[(-1.0, 1.0)], &[(0.5, 0.5)]],
        outside: &[&[(0.5, 1.0000000000000002)], &[(-1.5, -0.9)], &[(2.0, 3.0)]],
        function: "asin",
        kind: UndefinedKind::OutsideUnit,
    },
    Case { src: "acos(x)", inside: &[&[(-1.0, 1.0)]], outside: &[&[(-1.0000000000000002, 0.0)]], function: "acos", kind: UndefinedKind::OutsideUnit },
    Case { src: "x^1.5", inside: &[&[(0.0, 4.0)]], outside: &[&[(-1e-300, 1.0)], &[(-2.0, -1.0)]], function: "x^1.5", kind: UndefinedKind::Negative },
    Case { src: "x^(1/3)", inside: &[&[(0.0, 8.0)]], outside: &[&[(-8.0, 8.0)]], function: "x^0.3333333333333333", kind: UndefinedKind::Negative },
    Case { src: "x^-0.5", inside: &[&[(1e-3, 4.0)]], outside: &[&[(0.0, 1.0)]], function: "x^-0.5", kind: UndefinedKind::Zero },
    Case { src: "x^-2", inside: &[&[(0.5, 2.0)], &[(-2.0, -0.5)]], outside: &[&[(-1.0, 1.0)], &[(0.0, 1.0)]], function: "x^-2", kind: UndefinedKind::Zero },
    Case { src: "x^-3", inside: &[&[(-2.0, -0.5)]], outside: &[&[(-1.0, 0.0)]], function: "x^-3", kind: UndefinedKind::Zero },
    Case { src: "x^-1", inside: &[&[(0.5, 2.0)]], outside: &[&[(-1.0, 1.0)]], function: "x^-1", kind: UndefinedKind::Zero },
    Case { src: "1/x", inside: &[&[(0.5, 2.0)], &[(-3.0, -1e-3)]], outside: &[&[(-1.0, 1.0)], &[(0.0, 2.0)]], function: "division", kind: UndefinedKind::Zero },
    Case { src: "2/(x - 1)", inside: &[&[(1.5, 2.0)]], outside: &[&[(0.5, 1.5)]], function: "division", kind: UndefinedKind::Zero },
    Case { src: "sin(x)/x", inside: &[&[(0.1, 1.0)]], outside: &[&[(-1.0, 1.0)]], function: "division", kind: UndefinedKind::Zero },
    Case {
        src: "(x + 1)/(y*y - 1)",
        inside: &[&[(0.0, 1.0), (1.5, 2.0)]],
        outside: &[&[(0.0, 1.0), (0.5, 1.5)]],
        function: "division",
        kind: UndefinedKind::Zero,
    },
    Case {
        src: "pow(x, y)",
        inside: &[&[(0.5, 2.0), (-1.0, 1.0)], &[(-2.0, 2.0), (3.0, 3.0)]],
        outside: &[&[(-1.0, 1.0), (0.5, 0.6)]],
        function: "x^y",
        kind: UndefinedKind::Negative,
    },
    Case { src: "x^y", inside: &[&[(0.0, 1.0), (0.5, 1.0)]], outside: &[&[(0.0, 1.0), (-1.0, -0.5)]], function: "x^y", kind: UndefinedKind::Zero },
    Case { src: "tan(x)", inside: &[&[(-1.0, 1.0)], &[(2.0, 4.0)]], outside: &[&[(1.0, 2.0)], &[(-5.0, -4.0)]], function: "tan", kind: UndefinedKind::TanPole },
    Case { src: "exp(x)", inside: &[&[(0.0, 30.0)]], outside: &[&[(0.0, 800.0)]], function: "exp", kind: UndefinedKind::Overflow },
    Case { src: "x + sqrt(-1)", inside: &[], outside: &[&[(0.0, 1.0)]], function: "constant", kind: UndefinedKind::Constant },
    // Nested: the inner function's argument is the interval of a sub-expression.
    Case {
        src: "exp(sqrt(x - 1)) + y",
        inside: &[&[(1.0, 2.0), (-1.0, 1.0)]],
        outside: &[&[(0.5, 2.0), (-1.0, 1.0)]],
        function: "sqrt",
        kind: UndefinedKind::Negative,
    },
    Case { src: "sin(ln(x*y))", inside: &[&[(0.5, 2.0), (0.5, 2.0)]], outside: &[&[(0.5, 2.0), (-0.5, 2.0)]], function: "ln", kind: UndefinedKind::Negative },
    Case {
        src: "1 + asin(x/2)*cos(y)",
        inside: &[&[(-1.5, 1.5), (0.0, 1.0)], &[(1.0, 1.0), (0.0, 1.0)]],
        outside: &[&[(-2.0, 2.5), (0.0, 1.0)]],
        function: "asin",
        kind: UndefinedKind::OutsideUnit,
    },
];

/// Points where a case's poles lie, for the independent check.
const POLES: &[f64] = &[0.0, 1.0, -1.0, std::f64::consts::FRAC_PI_2, -3.0 * std::f64::consts::FRAC_PI_2];

fn boxed(b: &[(f64, f64)]) -> Vec<Interval> {
    let mut v: Vec<Interval> = b.iter().map(|&(a, c)| iv(a, c)).collect();
    v.resize(2, iv(0.0, 0.0));
    v
}

#[test]
fn every_domain_restricted_function_is_flagged_outside_and_passes_inside() {
    let mut rng = Rng::new(11);
    for c in CASES {
        let p = compile(c.src, &["x", "y"]).unwrap_or_else(|e| panic!("{}: {e}", c.src));
        for b in c.inside {
            let b = boxed(b);
            assert_eq!(p.undefined_on(&b), None, "{} on {b:?}", c.src);
            // Inside: point evaluation is finite everywhere sampled.
            assert_eq!(bad_point(&p, &b, POLES, &mut rng), None, "{} on {b:?}", c.src);
        }
        for b in c.outside {
            let b = boxed(b);
            let u = p.undefined_on(&b).unwrap_or_else(|| panic!("{} on {b:?}: not flagged", c.src));
            assert_eq!((u.function.as_str(), u.kind), (c.function, c.kind), "{} on {b:?}: {u}", c.src);
            assert!(u.instruction < p.n_instructions());
            // The independent check: a point of the box where the expression is NaN or a pole.
            let w = bad_point(&p, &b, POLES, &mut rng);
            assert!(w.is_some(), "{} on {b:?}: flagged ({u}) but no bad point found", c.src);
        }
    }
}

#[test]
fn messages_name_the_function_and_the_interval() {
    let one = |src: &str, b: &[Interval]| compile(src, &["x", "y"]).unwrap().undefined_on(b).unwrap().to_string();
    let y = iv(1.0, 2.0);
    assert_eq!(one("sqrt(x)", &[iv(-0.5, 1.0), y]), "sqrt of [-0.5, 1]: the argument can be negative");
    assert_eq!(one("x^1.5", &[iv(-0.5, 1.0), y]), "x^1.5 of [-0.5, 1]: the base can be negative");
    assert_eq!(one("x^-2", &[iv(-0.5, 1.0), y]), "x^-2 of [-0.5, 1]: the base can be 0");
    assert_eq!(one("y/x", &[iv(-0.5, 1.0), y]), "division by [-0.5, 1]: the divisor can be 0");
    assert_eq!(one("ln(x)", &[iv(0.0, 1.0), y]), "ln of [0, 1]: the argument can be 0");
    assert_eq!(one("acos(x)", &[iv(0.0, 2.0), y]), "acos of [0, 2]: the argument can leave [-1, 1]");
    assert_eq!(one("tan(x)", &[iv(1.0, 2.0), y]), "tan of [1, 2]: the argument can reach a pole pi/2 + k*pi");
    assert_eq!(one("pow(x, y)", &[iv(-0.5, 1.0), iv(0.5, 1.0)]), "x^y of base [-0.5, 1] and exponent [0.5, 1]: the base can be negative");
    let overflow = one("exp(x)", &[iv(0.0, 800.0), y]);
    assert!(overflow.starts_with("exp can overflow: its enclosure is [0.99") && overflow.ends_with(", inf]"), "{overflow}");
    // A finite box with a point enclosure at 700 is no overflow.
    assert_eq!(compile("exp(x)", &["x"]).unwrap().undefined_on(&[iv(0.0, 700.0)]), None);
    assert!(one("sqrt(-1) + x", &[iv(0.0, 1.0), y]).starts_with("a constant sub-expression is not a finite number"));
}

#[test]
fn the_first_instruction_is_reported_and_kinds_say_whether_they_clip() {
    let p = compile("sqrt(x) + ln(x) + 1/x", &["x"]).unwrap();
    let u = p.undefined_on(&[iv(-1.0, 1.0)]).unwrap();
    assert_eq!(u.function, "sqrt");
    let u = p.undefined_on(&[iv(0.0, 1.0)]).unwrap();
    assert_eq!((u.function.as_str(), u.kind), ("ln", UndefinedKind::Zero));
    assert!(UndefinedKind::Negative.clips() && UndefinedKind::OutsideUnit.clips());
    assert!(!UndefinedKind::Zero.clips() && !UndefinedKind::TanPole.clips() && !UndefinedKind::Overflow.clips());
    // The enclosure is unchanged by the check (the same walk).
    let b = [iv(0.25, 1.0)];
    assert_eq!(p.undefined_on(&b), None);
    let e = p.eval_interval(&b);
    assert!(e.contains(p.eval(&[0.25])) && e.contains(p.eval(&[1.0])));
}

#[test]
fn rounding_is_conservative_at_a_boundary() {
    // Outward rounding: `x/2` on `[-2, 2]` reaches one ulp beyond `[-1, 1]`, so the box is
    // flagged although `asin(x/2)` is defined on it (a box touching a domain's boundary through
    // arithmetic needs a margin); an exact difference that is 0 stays 0.
    let p = compile("asin(x/2)", &["x"]).unwrap();
    assert_eq!(p.undefined_on(&[iv(-2.0, 2.0)]).map(|u| u.kind), Some(UndefinedKind::OutsideUnit));
    let q = compile("sqrt(x - 1) + sqrt(3 - x)", &["x"]).unwrap();
    assert_eq!(q.undefined_on(&[iv(1.0, 3.0)]), None);
    let e = q.eval_interval(&[iv(1.0, 1.0)]);
    assert!(e.contains(2f64.sqrt()) && e.width() < 1e-15, "{e}");
}

#[test]
fn unbounded_boxes_are_not_overflows() {
    let p = compile("exp(x) - x", &["x"]).unwrap();
    assert_eq!(p.undefined_on(&[iv(0.0, f64::INFINITY)]), None);
    assert_eq!(p.undefined_on(&[Interval::ENTIRE]), None);
    let q = compile("sqrt(x)", &["x"]).unwrap();
    assert_eq!(q.undefined_on(&[Interval::ENTIRE]).map(|u| u.kind), Some(UndefinedKind::Negative));
}

#[test]
fn first_undefined_names_the_component() {
    let vars = ["x1", "x2"];
    let f: Vec<Program> = ["x2", "-x1 + sqrt(x2)", "1/x1"].iter().map(|s| compile(s, &vars).unwrap()).collect();
    let b = [iv(0.5, 1.0), iv(-1.0, 1.0)];
    let (k, u) = first_undefined(&f, &b).unwrap();
    assert_eq!((k, u.function.as_str()), (1, "sqrt"));
    assert_eq!(first_undefined(&f, &[iv(0.5, 1.0), iv(0.0, 1.0)]), None);
    let (k, u) = first_undefined(&f, &[iv(-0.5, 1.0), iv(0.0, 1.0)]).unwrap();
    assert_eq!((k, u.function.as_str()), (2, "division"));
}

// ---------------------------------------------------------------------------------------------
// Jumps.

/// Two points of the box, closer than `1e-9` in every coordinate, where the expression's values
/// differ by more than `gap`: found by bisecting, between sampled points, on the sign of the
/// jump's argument (compiled separately from `arg`).
fn close_points_far_apart(f: &Program, arg: &Program, b: &[Interval], gap: f64, rng: &mut Rng) -> bool {
    let pts = samples(b, &[0.0, 0.2, -0.5], rng, 400);
    let side = |z: &[f64]| arg.eval(z) >= 0.0;
    for a in &pts {
        for c in &pts {
            if side(a) == side(c) {
                continue;
            }
            let (mut lo, mut hi) = (a.clone(), c.clone());
            for _ in 0..200 {
                let mid: Vec<f64> = lo.iter().zip(&hi).map(|(p, q)| 0.5 * p + 0.5 * q).collect();
                if side(&mid) == side(&lo) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let near = lo.iter().zip(&hi).all(|(p, q)| (p - q).abs() <= 1e-9);
            if near && (f.eval(&lo) - f.eval(&hi)).abs() > gap {
                return true;
            }
        }
    }
    false
}

#[test]
fn sign_and_atan2_jumps_are_found_nested_inside_other_functions() {
    let vars = ["x1", "x2"];
    // (expression, the jump's call, the side test of the independent check, a box where it
    // may jump, boxes where it may not)
    type JumpCase = (&'static str, &'static str, &'static str, [(f64, f64); 2], &'static [[(f64, f64); 2]]);
    let cases: [JumpCase; 4] = [
        (
            "x2 + exp(sin(0.5*sign(x1 - 0.2)))",
            "sign(x1 - 0.2)",
            "x1 - 0.2",
            [(0.0, 0.5), (-1.0, 1.0)],
            &[[(0.25, 1.0), (-1.0, 1.0)], [(-1.0, 0.1), (-1.0, 1.0)]],
        ),
        ("sqrt(1 + exp(atan2(x2, x1)))", "atan2(x2, x1)", "x2", [(-1.0, -0.5), (-0.1, 0.1)], &[[(0.5, 1.0), (-0.1, 0.1)], [(-1.0, 0.0), (0.1, 0.2)]]),
        ("cos(x1)*(1 + abs(x2))*(2 + sign(x1*x2))", "sign(x1*x2)", "x1*x2", [(-0.5, 0.5), (0.5, 1.0)], &[[(0.1, 0.5), (0.5, 1.0)]]),
        (
            "min(x1, 2*atan2(x2 - 1, x1 + 1))",
            "atan2(x2 - 1, x1 + 1)",
            "x2 - 1",
            [(-3.0, -2.0), (0.5, 1.5)],
            &[[(-3.0, -2.0), (1.5, 2.0)], [(0.0, 1.0), (0.5, 1.5)]],
        ),
    ];
    let mut rng = Rng::new(5);
    for (src, call, side, jumpy, calm) in cases {
        let ast = parse(src).unwrap();
        let jumps = Jumps::new(&ast, &vars).unwrap();
        let b: Vec<Interval> = jumpy.iter().map(|&(a, c)| iv(a, c)).collect();
        let j = jumps.on(&b).unwrap_or_else(|| panic!("{src} on {b:?}: no jump"));
        assert_eq!(j.call, call, "{src}");
        assert!(j.to_string().starts_with(&format!("{call} may jump: ")), "{j}");
        let f = ast.compile(&vars).unwrap();
        let arg = compile(side, &vars).unwrap();
        assert!(close_points_far_apart(&f, &arg, &b, 1e-3, &mut rng), "{src} on {b:?}: no jump found by sampling");
        for c in calm {
            let b: Vec<Interval> = c.iter().map(|&(a, c)| iv(a, c)).collect();
            assert_eq!(jumps.on(&b), None, "{src} on {b:?}");
        }
    }
}

#[test]
fn jump_kinds_and_messages() {
    let vars = ["x", "y"];
    let jumps = Jumps::new(&parse("sign(x) + atan2(y, x)").unwrap(), &vars).unwrap();
    assert_eq!(jumps.len(), 2);
    assert_eq!(jumps.sites()[0].function(), Func::Sign);
    assert_eq!(jumps.sites()[1].call(), "atan2(y, x)");
    assert!(jumps.sites()[1].uses(0) && jumps.sites()[1].uses(1) && !jumps.sites()[0].uses(1));
    let j = jumps.on(&[iv(-1.0, 1.0), iv(2.0, 3.0)]).unwrap();
    assert_eq!(j.kind, JumpKind::Sign { argument: iv(-1.0, 1.0) });
    assert_eq!(j.to_string(), "sign(x) may jump: its argument can be 0 (it lies in [-1, 1])");
    let j = jumps.sites()[1].may_jump(&[iv(-1.0, 0.0), iv(-1.0, 1.0)]).unwrap();
    assert_eq!(j.to_string(), "atan2(y, x) may jump: it can cross its branch cut y = 0, x <= 0 (y in [-1, 1], x in [-1, 0])");
    // The origin: x = 0 counts.
    assert!(jumps.sites()[1].may_jump(&[iv(0.0, 1.0), iv(0.0, 0.0)]).is_some());
    assert!(jumps.sites()[1].may_jump(&[iv(1e-300, 1.0), iv(-1.0, 1.0)]).is_none());
    // Keeping the calls that read y.
    let mut only_y = jumps.clone();
    only_y.retain(|s| s.uses(1));
    assert_eq!(only_y.len(), 1);
    assert_eq!(only_y.on(&[iv(-1.0, 1.0), iv(2.0, 3.0)]), None);
}

#[test]
fn smooth_expressions_and_constant_calls_have_no_jumps() {
    let vars = ["x1", "x2", "u"];
    for src in [
        "-x1*x2 - 2*x2*x3 - x1 - x3",
        "sin(x1)*x2 + abs(x1 - x2) + min(x1, u) - max(u, 2*x2)",
        "sqrt(x1^2 + 1) + exp(-x2^2) + atan(u) + tanh(x1*u)",
        "x1 + sign(2) + sign(-0.5)*u + atan2(1, 2)*x2",
    ] {
        let ast = parse(src).unwrap();
        let vars: Vec<&str> = if src.contains("x3") { vec!["x1", "x2", "x3"] } else { vars.to_vec() };
        let jumps = Jumps::new(&ast, &vars).unwrap();
        assert!(jumps.is_empty(), "{src}: {:?}", jumps.sites().iter().map(|s| s.call()).collect::<Vec<_>>());
        assert_eq!(jumps.on(&vec![Interval::ENTIRE; vars.len()]), None);
    }
    // The same call twice is one site; calls inside calls are sites of their own.
    let jumps = Jumps::new(&parse("sign(x1) + 2*sign(x1) + sign(x2 - sign(u))").unwrap(), &vars).unwrap();
    let calls: Vec<&str> = jumps.sites().iter().map(|s| s.call()).collect();
    assert_eq!(calls, ["sign(x1)", "sign(x2 - sign(u))", "sign(u)"]);
    // Unknown variables are the compiler's errors.
    let e = Jumps::new(&parse("sign(z)").unwrap(), &vars).unwrap_err();
    assert_eq!(e.to_string(), "unknown variable `z` at column 6");
}

// ---------------------------------------------------------------------------------------------
// The property: no flag, no NaN.

const PVARS: [&str; 2] = ["x", "y"];

/// Random expressions over `x` and `y` with every function, constant exponents that are
/// integers, halves and other fractions, and variable exponents.
fn expression() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        prop::sample::select(PVARS.to_vec()).prop_map(str::to_string),
        (-3.0f64..3.0).prop_map(|v| format!("({v})")),
        prop::sample::select(vec!["0", "1", "2", "0.5", "pi"]).prop_map(str::to_string),
    ];
    leaf.prop_recursive(5, 40, 2, |inner| {
        let funcs = vec!["sin", "cos", "tan", "asin", "acos", "atan", "sinh", "cosh", "tanh", "exp", "ln", "log10", "sqrt", "abs", "sign"];
        let exps = vec!["2", "3", "-1", "-2", "0.5", "1.5", "-0.5", "(1/3)", "2.5"];
        prop_oneof![
            (inner.clone(), prop::sample::select(vec!["+", "-", "*", "/"]), inner.clone()).prop_map(|(a, op, b)| format!("({a}){op}({b})")),
            (inner.clone(), prop::sample::select(exps)).prop_map(|(a, e)| format!("({a})^{e}")),
            (prop::sample::select(funcs), inner.clone()).prop_map(|(f, a)| format!("{f}({a})")),
            (prop::sample::select(vec!["min", "max", "atan2", "pow"]), inner.clone(), inner).prop_map(|(f, a, b)| format!("{f}({a}, {b})")),
        ]
    })
}

/// A bounded box: each side inside `[-3, 3]`, sometimes a point, sometimes narrow.
fn a_box() -> impl Strategy<Value = Vec<(f64, f64)>> {
    let side = (-3.0f64..3.0, prop::sample::select(vec![0.0, 1e-6, 0.01, 0.3, 1.0, 3.0])).prop_map(|(a, w)| (a, (a + w).min(3.0)));
    prop::collection::vec(side, 2)
}

#[test]
fn where_nothing_is_flagged_point_evaluation_is_finite() {
    use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
    let config = Config { cases: 3000, failure_persistence: None, ..Config::default() };
    let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &[11; 32]);
    let mut runner = TestRunner::new_with_rng(config, rng);
    let clean = std::cell::Cell::new(0usize);
    let result = runner.run(&(expression(), a_box(), any::<u64>()), |(src, b, seed)| {
        let p = compile(&src, &PVARS).expect("generated expressions compile");
        let b: Vec<Interval> = b.iter().map(|&(lo, hi)| iv(lo, hi)).collect();
        if p.undefined_on(&b).is_some() {
            return Ok(());
        }
        clean.set(clean.get() + 1);
        let mut rng = Rng::new(seed);
        let enclosure = p.eval_interval(&b);
        for z in samples(&b, &[0.0, 1.0, -1.0], &mut rng, 40) {
            let v = p.eval(&z);
            prop_assert!(v.is_finite(), "{} = {} at {:?} in {:?}", src, v, z, b);
            prop_assert!(enclosure.contains(v), "{} = {} at {:?} not in {}", src, v, z, enclosure);
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    // Enough boxes passed the check for the property to say something.
    eprintln!("{} of 3000 cases were defined on their box", clean.get());
    assert!(clean.get() >= 600, "only {} of 3000 cases were defined on their box", clean.get());
}
