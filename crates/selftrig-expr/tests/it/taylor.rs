//! Interval Taylor arithmetic: series against closed forms, against symbolic
//! derivatives (random expressions, Lie derivatives of ODEs), agreement with
//! `eval_interval` at order 0, and soundness on domain edges and kinks.
//!
//! Soundness checks are rigorous where possible: a reference value is
//! enclosed by `eval_interval` of a symbolic derivative at a point (an
//! enclosure of the exact value), and the Taylor coefficient must intersect
//! it (two enclosures of one real number). Tightness checks compare widths
//! with the rounding level (`EPS = 2^-52`) or with the true range.

use crate::common;

use common::Rng;
use selftrig_expr::{compile, ode_taylor, parse, Ast, BinOp, Interval, OdeTaylor, Program, Taylor, TaylorError, TaylorProgram, MAX_ORDER};

const EPS: f64 = f64::EPSILON;

fn p(x: f64) -> Interval {
    Interval::point(x)
}

fn iv(lo: f64, hi: f64) -> Interval {
    Interval::new(lo, hi)
}

/// `a` and `b` have a common point.
fn meet(a: Interval, b: Interval) -> bool {
    a.lo <= b.hi && b.lo <= a.hi
}

// ---------------------------------------------------------------------------
// Closed forms at points.

/// `j!` as f64 (exact up to 22!, then correctly rounded products).
fn fact(j: usize) -> f64 {
    (1..=j).map(|i| i as f64).product()
}

/// Binomial coefficient `binom(c, j)` for real `c`.
fn binom(c: f64, j: usize) -> f64 {
    (0..j).map(|i| (c - i as f64) / (i as f64 + 1.0)).product()
}

/// Coefficients of tan t (odd orders 1..=15; A002430 / A036279).
const TAN: [(f64, f64); 8] =
    [(1.0, 1.0), (1.0, 3.0), (2.0, 15.0), (17.0, 315.0), (62.0, 2835.0), (1382.0, 155925.0), (21844.0, 6081075.0), (929569.0, 638512875.0)];

fn tan_coef(j: usize) -> f64 {
    if j.is_multiple_of(2) {
        0.0
    } else {
        TAN[j / 2].0 / TAN[j / 2].1
    }
}

/// The closed-form cases: name, series, exact coefficients (as f64, each
/// within a few ulps of the real number).
fn closed_forms(order: usize) -> Vec<(&'static str, Taylor, Vec<f64>)> {
    let t = Taylor::variable(p(0.0), order);
    let one = Taylor::constant(p(1.0), order);
    let one_plus_t = Taylor::variable(p(1.0), order);
    let one_minus_t = &one - &t;
    let js = 0..=order;
    let odd = |j: usize, f: &dyn Fn(usize) -> f64| if j % 2 == 1 { f(j) } else { 0.0 };
    let even = |j: usize, f: &dyn Fn(usize) -> f64| if j.is_multiple_of(2) { f(j) } else { 0.0 };
    let alt = |j: usize| if (j / 2).is_multiple_of(2) { 1.0 } else { -1.0 };
    let ln1p = |j: usize| if j == 0 { 0.0 } else { -(-1f64).powi(j as i32) / j as f64 };
    vec![
        ("exp(t)", t.exp(), js.clone().map(|j| 1.0 / fact(j)).collect()),
        ("1/(1-t)", &one / &one_minus_t, js.clone().map(|_| 1.0).collect()),
        ("recip(1-t)", one_minus_t.recip(), js.clone().map(|_| 1.0).collect()),
        ("(1+t)/(1-t)", &one_plus_t / &one_minus_t, js.clone().map(|j| if j == 0 { 1.0 } else { 2.0 }).collect()),
        ("ln(1+t)", one_plus_t.ln(), js.clone().map(ln1p).collect()),
        ("log10(1+t)", one_plus_t.log10(), js.clone().map(|j| ln1p(j) / 10f64.ln()).collect()),
        ("sin(t)", t.sin(), js.clone().map(|j| odd(j, &|j| alt(j) / fact(j))).collect()),
        ("cos(t)", t.cos(), js.clone().map(|j| even(j, &|j| alt(j) / fact(j))).collect()),
        ("sin_cos(t).1", t.sin_cos().1, js.clone().map(|j| even(j, &|j| alt(j) / fact(j))).collect()),
        ("sinh(t)", t.sinh(), js.clone().map(|j| odd(j, &fact).recip_or_zero()).collect()),
        ("cosh(t)", t.cosh(), js.clone().map(|j| even(j, &fact).recip_or_zero()).collect()),
        ("tan(t)", t.tan(), js.clone().map(tan_coef).collect()),
        ("tanh(t)", t.tanh(), js.clone().map(|j| tan_coef(j) * alt(j)).collect()),
        ("atan(t)", t.atan(), js.clone().map(|j| odd(j, &|j| alt(j) / j as f64)).collect()),
        ("atan2(t, 1)", t.atan2(&one), js.clone().map(|j| odd(j, &|j| alt(j) / j as f64)).collect()),
        ("asin(t)", t.asin(), js.clone().map(asin_coef).collect()),
        ("acos(t)", t.acos(), js.clone().map(|j| if j == 0 { std::f64::consts::FRAC_PI_2 } else { -asin_coef(j) }).collect()),
        ("sqrt(1+t)", one_plus_t.sqrt(), js.clone().map(|j| binom(0.5, j)).collect()),
        ("(1+t)^2.5", one_plus_t.pow_const(p(2.5)), js.clone().map(|j| binom(2.5, j)).collect()),
        ("(1+t)^5", one_plus_t.powi(5), js.clone().map(|j| binom(5.0, j)).collect()),
        ("(1+t)^-3", one_plus_t.powi(-3), js.clone().map(|j| binom(-3.0, j)).collect()),
        ("(1+t)^1.5 by pow", one_plus_t.pow(&Taylor::constant(p(1.5), order)), js.clone().map(|j| binom(1.5, j)).collect()),
        ("t^2 by sqr", t.sqr(), js.clone().map(|j| if j == 2 { 1.0 } else { 0.0 }).collect()),
    ]
}

/// `asin` coefficients: `(2n)! / (4^n (n!)^2 (2n + 1))` at `j = 2n + 1`.
fn asin_coef(j: usize) -> f64 {
    if j.is_multiple_of(2) {
        return 0.0;
    }
    let n = j / 2;
    binom(2.0 * n as f64, n) / 4f64.powi(n as i32) / j as f64
}

trait RecipOrZero {
    fn recip_or_zero(self) -> f64;
}

impl RecipOrZero for f64 {
    fn recip_or_zero(self) -> f64 {
        if self == 0.0 {
            0.0
        } else {
            1.0 / self
        }
    }
}

#[test]
fn elementary_series_contain_closed_forms_at_points() {
    // Containment: the reference (an f64 within 4 ulps of the real number,
    // e.g. 1/j! by j roundings) lies in the coefficient widened by 8 ulps.
    // Tightness: width <= 16 (j + 1) ulps of the series' largest coefficient
    // (each recurrence step adds a few roundings).
    let order = 15;
    for (name, s, want) in closed_forms(order) {
        assert_eq!(s.order(), order, "{name}");
        let scale = want.iter().fold(0f64, |m, w| m.max(w.abs()));
        for (j, (&c, &w)) in s.coeffs().iter().zip(&want).enumerate() {
            let slack = 8.0 * EPS * w.abs();
            assert!(c.lo - slack <= w && w <= c.hi + slack, "{name}: coefficient {j} = {c} does not contain {w:e}");
            let limit = 16.0 * (j + 1) as f64 * EPS * scale;
            assert!(c.width() <= limit, "{name}: coefficient {j} = {c} is wider than {limit:e}");
        }
    }
}

#[test]
fn series_at_full_order_are_finite_and_tight() {
    // exp(t) to MAX_ORDER: 1/24! ~ 1.6e-24, relative width within 64 (j+1) ulps.
    let e = Taylor::variable(p(0.0), MAX_ORDER).exp();
    for j in 0..=MAX_ORDER {
        let w = 1.0 / fact(j);
        assert!(e[j].lo <= w * (1.0 + 4.0 * EPS) && w * (1.0 - 4.0 * EPS) <= e[j].hi, "{j}: {}", e[j]);
        assert!(e[j].width() <= 64.0 * (j + 1) as f64 * EPS * w, "{j}: {}", e[j]);
    }
}

// ---------------------------------------------------------------------------
// Interval inputs: every function's series on a narrow box against the
// range of the exact coefficients, from symbolic derivatives.

/// `d^j f / dx^j / j!` as compiled programs, j = 0..=order.
fn derivative_programs(src: &str, order: usize) -> Vec<Program> {
    let mut a = parse(src).unwrap();
    let mut out = Vec::new();
    for j in 0..=order {
        let scaled = Ast::binary(BinOp::Div, a.clone(), Ast::Num(fact(j)));
        out.push(scaled.compile(&["x"]).unwrap());
        a = a.derivative("x");
    }
    out
}

#[test]
fn elementary_series_on_intervals_enclose_the_range_tightly() {
    // f(X + t) on X = [x0, x0 + 1e-3]: the coefficient j = f^(j)(x)/j! for
    // all x in X. Soundness: at 200 points x of X, the exact coefficient
    // (enclosed by eval_interval of the symbolic derivative at [x, x]) meets
    // the series' coefficient. Tightness: the width is at most `factor`
    // times the width of the sampled range plus 1e-12 of its magnitude:
    // 1.01 where the recurrence has one term per order (exp, sin, 1/x, ...:
    // the exact range), more where it sums several terms of the same box
    // (dependency), as measured (x 1.5).
    let cases = [
        ("exp(x)", 0.3, 1.01),
        ("1/x", 1.5, 1.01),
        ("ln(x)", 1.2, 1.01),
        ("log10(x)", 1.2, 1.01),
        ("sin(x)", 0.4, 1.01),
        ("cos(x)", 0.4, 1.01),
        ("tan(x)", 0.4, 1.01),
        ("asin(x)", 0.3, 1.01),
        ("acos(x)", 0.3, 1.01),
        ("atan(x)", 0.7, 27.0),
        ("sinh(x)", 0.5, 1.01),
        ("cosh(x)", 0.5, 1.01),
        ("tanh(x)", 0.5, 8.0),
        ("sqrt(x)", 1.3, 1.01),
        ("x^2.5", 1.3, 17.0),
        ("x^5", 0.8, 1.01),
        ("x^-3", 0.8, 1.01),
        ("pow(x, x)", 1.1, 290.0),
        ("atan2(x, 2 - x)", 0.6, 17.0),
        ("abs(x)", -0.6, 1.01),
        ("min(x, 1 - x)", 0.2, 1.01),
        ("max(x, 1 - x)", 0.2, 1.01),
    ];
    let order = 6;
    let mut rng = Rng::new(12);
    for (src, x0, factor) in cases {
        let f = compile(src, &["x"]).unwrap();
        let refs = derivative_programs(src, order);
        let xbox = iv(x0, x0 + 1e-3);
        let s = f.eval_taylor(&[Taylor::variable(xbox, order)], order);
        for (j, r) in refs.iter().enumerate() {
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for k in 0..200 {
                let x = if k < 2 { [xbox.lo, xbox.hi][k] } else { rng.point_in(xbox) };
                let exact = r.eval_interval(&[p(x)]);
                assert!(meet(exact, s[j]), "{src} at {x}: coefficient {j} = {} misses {exact}", s[j]);
                lo = lo.min(r.eval(&[x]));
                hi = hi.max(r.eval(&[x]));
            }
            let limit = factor * (hi - lo) + 1e-12 * hi.abs().max(lo.abs()).max(1e-300);
            assert!(s[j].width() <= limit, "{src}: coefficient {j} = {} vs range [{lo}, {hi}]", s[j]);
        }
    }
}

// ---------------------------------------------------------------------------
// Random expressions against symbolic directional derivatives.

const VARS: [&str; 3] = ["x", "y", "z"];

/// A random expression over `VARS` (a small grammar with every operation).
fn random_expr(rng: &mut Rng, depth: u32) -> String {
    if depth == 0 || rng.unit() < 0.2 {
        return match rng.next_u64() % 5 {
            0 => format!("{:.2}", rng.uniform(-2.0, 2.0)),
            k => VARS[(k as usize - 1) % 3].to_string(),
        };
    }
    let mut sub = || random_expr(rng, depth - 1);
    let (a, b) = (sub(), sub());
    const UNARY: [&str; 15] = ["sin", "cos", "tan", "asin", "acos", "atan", "sinh", "cosh", "tanh", "exp", "ln", "log10", "sqrt", "abs", "sign"];
    match rng.next_u64() % 12 {
        0 => format!("({a} + {b})"),
        1 => format!("({a} - {b})"),
        2 | 3 => format!("({a} * {b})"),
        4 => format!("({a} / {b})"),
        5 => format!("(-{a})"),
        6 => format!("({a})^{}", ["2", "3", "4", "-1", "-2", "5", "0.5", "1.5", "(1/3)", "0"][rng.next_u64() as usize % 10]),
        7 => format!("pow({a}, {b})"),
        8 => format!("{}({a}, {b})", ["min", "max", "atan2"][rng.next_u64() as usize % 3]),
        _ => format!("{}({a})", UNARY[rng.next_u64() as usize % UNARY.len()]),
    }
}

/// `sum_i v_i d g / d x_i` as a tree.
fn directional(g: &Ast, v: &[f64]) -> Ast {
    let mut acc = Ast::Num(0.0);
    for (name, &vi) in VARS.iter().zip(v) {
        let term = Ast::binary(BinOp::Mul, Ast::Num(vi), g.derivative(name));
        acc = Ast::binary(BinOp::Add, acc, term);
    }
    acc.simplify()
}

#[test]
fn random_expressions_match_symbolic_derivatives() {
    // x(t) = x0 + v t at random points: coefficient 1 of f(x(t)) is
    // D_v f(x0), coefficient 2 is D_v^2 f(x0) / 2. Rigorous: the coefficient
    // meets eval_interval of the symbolic derivative at the point. Tight:
    // the f64 value of the derivative lies within 1e-8 (relative, floor 1)
    // of the coefficient, where the coefficient is finite and narrower
    // than 1e-6 relative.
    let mut rng = Rng::new(2026);
    let (mut checked, mut tight) = (0, 0);
    for _ in 0..400 {
        let src = random_expr(&mut rng, 3);
        let ast = parse(&src).unwrap();
        let f = ast.compile(&VARS).unwrap();
        let v: Vec<f64> = (0..3).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let d1 = directional(&ast, &v);
        let d2 = Ast::binary(BinOp::Mul, Ast::Num(0.5), directional(&d1, &v));
        let refs = [d1.compile(&VARS).unwrap(), d2.compile(&VARS).unwrap()];
        for _ in 0..5 {
            let x0: Vec<f64> = (0..3).map(|_| rng.uniform(-2.0, 2.0)).collect();
            let xs: Vec<Taylor> = x0.iter().zip(&v).map(|(&x, &vi)| Taylor::affine(p(x), p(vi), 2)).collect();
            let s = f.eval_taylor(&xs, 2);
            let pt: Vec<Interval> = x0.iter().map(|&x| p(x)).collect();
            if s[0].is_empty() {
                // Outside the domain (even where f64 evaluation is finite,
                // as for NaN^0 = 1): an empty series.
                assert!(s.coeffs().iter().all(|c| c.is_empty()), "{src} at {x0:?}: {s}");
                continue;
            }
            for (j, r) in refs.iter().enumerate() {
                let exact = r.eval_interval(&pt);
                if exact.is_empty() || !r.eval(&x0).is_finite() || !f.eval(&x0).is_finite() {
                    continue;
                }
                assert!(meet(exact, s[j + 1]), "{src} at {x0:?} v {v:?}: coefficient {} = {} misses {exact}", j + 1, s[j + 1]);
                checked += 1;
                let c = s[j + 1];
                let want = r.eval(&x0);
                if c.width() <= 1e-6 * c.mag().max(1.0) {
                    let tol = 1e-8 * want.abs().max(1.0);
                    assert!(c.lo - tol <= want && want <= c.hi + tol, "{src} at {x0:?}: {c} vs {want:e}");
                    tight += 1;
                }
            }
        }
    }
    // Not vacuous: most checks have a reference, most coefficients are tight.
    assert!(checked > 2000 && tight > 1500, "checked {checked}, tight {tight}");
}

#[test]
fn order_zero_equals_eval_interval_bit_for_bit() {
    let same = |a: Interval, b: Interval| (a.is_empty() && b.is_empty()) || (a.lo.to_bits() == b.lo.to_bits() && a.hi.to_bits() == b.hi.to_bits());
    let mut rng = Rng::new(7);
    let mut fixed = vec![
        "-x*y - 2*y*z - x - z".to_string(),
        "x^4 - y^5 + z^6 + x^-2 - y^-3 + z^9 + x^0 + x^-7".to_string(),
        "pi*x^pi - 1/3*y + x^(1/3) + 2^z + 1 - x/y + 2/z - 3*x".to_string(),
        "atan2(x, y*z) + min(x - y, z) - max(2*x, y/z) + pow(x, y) + atan2(1, x)".to_string(),
        "sin(x)*y + z*cos(y) - sqrt(x*x + y^2) + exp(-z^2) + ln(x) + log10(y) + sign(z) + abs(x)".to_string(),
        "tan(x) + asin(y) + acos(z) + atan(x) + sinh(y) + cosh(z) + tanh(x) + 1/x + x/3 - 3/x".to_string(),
    ];
    fixed.extend((0..500).map(|_| random_expr(&mut rng, 4)));
    let mut tp_checked = 0;
    for src in &fixed {
        let f = compile(src, &VARS).unwrap();
        let mut tp = TaylorProgram::new(std::slice::from_ref(&f));
        let mut out = [Taylor::constant(p(0.0), 0)];
        for _ in 0..6 {
            let b: Vec<Interval> = (0..3).map(|_| rng.sub_interval(-3.0, 3.0)).collect();
            let order = (rng.next_u64() % 4) as usize;
            let xs: Vec<Taylor> = b.iter().map(|&x| Taylor::affine(x, iv(-1.0, rng.uniform(-1.0, 1.0).max(-1.0)), order)).collect();
            let want = f.eval_interval(&b);
            let got = f.eval_taylor(&xs, order);
            assert_eq!(got.order(), order);
            assert!(same(got[0], want), "{src} on {b:?}: {} vs {want}", got[0]);
            tp.eval_into(&xs, order, &mut out);
            let all_same = out[0].coeffs().iter().zip(got.coeffs()).all(|(&a, &b)| same(a, b));
            assert!(all_same && out[0].order() == order, "{src}: the reused workspace differs");
            tp_checked += 1;
        }
    }
    assert_eq!(tp_checked, fixed.len() * 6);
}

// ---------------------------------------------------------------------------
// Soundness on boxes, with domain edges and kinks.

#[test]
fn random_boxes_are_sound_and_never_panic() {
    // Boxes of random widths, some crossing domain edges (ln, sqrt, asin of
    // intervals reaching outside) and kinks. At sampled points of the box,
    // wherever the symbolic derivative is defined, its enclosure meets the
    // box's coefficient; an empty coefficient only where order 0 is empty.
    let mut rng = Rng::new(99);
    let (mut checked, mut entire) = (0usize, 0usize);
    for _ in 0..300 {
        let src = random_expr(&mut rng, 3);
        let ast = parse(&src).unwrap();
        let f = ast.compile(&VARS).unwrap();
        let v: Vec<f64> = (0..3).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let d1 = directional(&ast, &v).compile(&VARS).unwrap();
        for _ in 0..4 {
            let b: Vec<Interval> = (0..3).map(|_| rng.sub_interval(-2.0, 2.0)).collect();
            let xs: Vec<Taylor> = b.iter().zip(&v).map(|(&x, &vi)| Taylor::affine(x, p(vi), 3)).collect();
            let s = f.eval_taylor(&xs, 3);
            for j in 1..=3 {
                assert!(!s[j].is_empty() || s[0].is_empty(), "{src} on {b:?}: empty coefficient {j} of {s}");
                entire += usize::from(s[j] == Interval::ENTIRE);
            }
            for _ in 0..20 {
                let x: Vec<f64> = b.iter().map(|&bi| rng.point_in(bi)).collect();
                let pt: Vec<Interval> = x.iter().map(|&xi| p(xi)).collect();
                let (v0, v1) = (f.eval_interval(&pt), d1.eval_interval(&pt));
                if !v0.is_empty() && f.eval(&x).is_finite() {
                    assert!(meet(v0, s[0]), "{src} at {x:?}: value {v0} outside {}", s[0]);
                }
                if !v1.is_empty() && d1.eval(&x).is_finite() && f.eval(&x).is_finite() {
                    assert!(meet(v1, s[1]), "{src} at {x:?} in {b:?}: slope {v1} outside {}", s[1]);
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 10_000, "checked {checked}, entire {entire}");
}

#[test]
fn domain_edges_give_entire_or_empty_series() {
    let order = 4;
    let x = |lo: f64, hi: f64| Taylor::variable(iv(lo, hi), order);
    let all = |s: &Taylor, want: Interval| s.coeffs()[1..].iter().all(|c| *c == want);
    let e = Interval::ENTIRE;
    // ln([-1, 1]) = [-inf, 0] (Interval's convention), the rest unbounded.
    let l = x(-1.0, 1.0).ln();
    assert!(l[0].lo == f64::NEG_INFINITY && l[0].hi >= 0.0 && l[0].hi < 1e-300, "{l}");
    assert!(all(&l, e), "{l}");
    // Entirely outside the domain: an empty series.
    for s in [x(-2.0, -1.0).ln(), x(-2.0, -1.0).sqrt(), x(1.5, 2.0).asin(), x(-3.0, -2.0).acos(), x(-2.0, -1.0).log10()] {
        assert!(s.coeffs().iter().all(|c| c.is_empty()), "{s}");
    }
    // Touching or crossing the edge.
    for s in [
        x(-1.0, 4.0).sqrt(),
        x(0.0, 1.0).sqrt(),
        x(0.0, 1.0).ln(),
        x(0.5, 2.0).asin(),
        x(-2.0, 0.5).acos(),
        x(-1.0, 1.0).recip(),
        x(0.0, 1.0).pow_const(p(2.5)),
        x(-1.0, 1.0).pow(&Taylor::constant(p(2.0), order)),
        x(-1.0, 1.0).atan2(&x(-2.0, -1.0)),
        &Taylor::constant(p(1.0), order) / &x(-1.0, 1.0),
    ] {
        assert!(all(&s, e), "{s}");
        assert!(!s[0].is_empty());
    }
    // Integer powers of bases containing 0 stay finite and tight:
    // (x0 + t)^4 with x0 in [-1, 1] has t^3 coefficient 4 x0 in [-4, 4].
    let q = x(-1.0, 1.0).powi(4);
    assert!(q.coeffs().iter().all(|c| c.lo.is_finite() && c.hi.is_finite()), "{q}");
    assert!(q[3].encloses(iv(-4.0, 4.0)) && q[3].width() < 8.0 + 1e-12, "{q}");
    assert!(q[4].contains(1.0) && q[4].width() < 1e-15, "{q}");
    // tan over a pole: order 0 entire, tan' = 1 + tan^2 >= 1.
    let t = x(1.0, 2.0).tan();
    assert_eq!(t[0], e);
    assert!(t[1].lo >= 1.0 - 1e-15 && t[1].hi == f64::INFINITY, "{t}");
    // Division by a divisor containing 0 in compiled programs too.
    let f = compile("ln(x) + sqrt(y) / x", &["x", "y"]).unwrap();
    let s = f.eval_taylor(&[x(-1.0, 1.0), x(-1.0, 0.0)], order);
    assert!(all(&s, e), "{s}");
}

#[test]
fn kinks_give_the_branch_or_the_entire_line() {
    let order = 3;
    let x = |lo: f64, hi: f64| Taylor::variable(iv(lo, hi), order);
    let e = Interval::ENTIRE;
    // abs: the branch's series away from 0.
    let a = x(1.0, 2.0).abs();
    assert_eq!((a[0], a[1], a[2]), (iv(1.0, 2.0), p(1.0), p(0.0)));
    let a = x(-2.0, -1.0).abs();
    assert_eq!((a[0], a[1]), (iv(1.0, 2.0), p(-1.0)));
    let a = x(-1.0, 2.0).abs();
    assert_eq!((a[0], a[1], a[3]), (iv(0.0, 2.0), e, e));
    assert_eq!(x(0.0, 2.0).abs()[1], e);
    // sign: constant away from 0.
    let s = x(0.5, 2.0).sign();
    assert_eq!((s[0], s[1], s[2]), (p(1.0), p(0.0), p(0.0)));
    assert_eq!(x(-0.5, 2.0).sign()[1], e);
    // min/max: the operand smaller/larger on the whole box.
    let (u, w) = (x(0.0, 1.0), &Taylor::constant(p(3.0), order) - &x(0.0, 0.5).sqr());
    assert_eq!(u.min(&w).coeffs()[1..], u.coeffs()[1..]);
    assert_eq!(u.max(&w).coeffs()[1..], w.coeffs()[1..]);
    assert_eq!(w.min(&u).coeffs()[1..], u.coeffs()[1..]);
    let v = x(0.5, 2.0);
    assert_eq!(u.min(&v)[1], e);
    assert_eq!(u.max(&v)[2], e);
    // atan2 on its branch cut: entire.
    let cut = x(-0.5, 0.5).atan2(&x(-2.0, -1.0));
    assert_eq!(cut[1], e);
    let right = x(-0.5, 0.5).atan2(&x(1.0, 2.0));
    assert!(right[1].lo.is_finite() && right[1].hi.is_finite(), "{right}");
}

// ---------------------------------------------------------------------------
// ODE coefficients.

fn programs(srcs: &[&str], vars: &[&str]) -> Vec<Program> {
    srcs.iter().map(|s| compile(s, vars).unwrap()).collect()
}

#[test]
fn linear_ode_coefficients_are_powers_over_factorials() {
    // x' = a x: x_j = a^j x0 / j!, on boxes of x0 and a: every coefficient
    // encloses the exact range [lo, hi] (a, x0 > 0: monotone) and is at most
    // 1e-13 relatively wider.
    let f = programs(&["a*x"], &["x", "a"]);
    let (xb, ab) = (iv(1.0, 1.5), iv(2.0, 2.25));
    let c = ode_taylor(&f, 1, &[xb], &[ab], MAX_ORDER);
    assert_eq!(c.len(), MAX_ORDER + 1);
    for (j, cj) in c.iter().enumerate() {
        let lo = ab.lo.powi(j as i32) * xb.lo / fact(j);
        let hi = ab.hi.powi(j as i32) * xb.hi / fact(j);
        let slack = 64.0 * (j + 1) as f64 * EPS;
        assert!(cj[0].lo <= lo * (1.0 + slack) && hi * (1.0 - slack) <= cj[0].hi, "{j}: {} vs [{lo}, {hi}]", cj[0]);
        assert!(cj[0].width() <= (hi - lo) * (1.0 + 1e-13) + slack * hi, "{j}: {}", cj[0]);
    }
}

#[test]
fn quadratic_ode_coefficients_are_powers() {
    // x' = x^2: x(t) = x0 / (1 - x0 t), x_j = x0^(j+1).
    let f = programs(&["x^2"], &["x"]);
    for x0 in [0.5, -0.75, 1.25] {
        let c = ode_taylor(&f, 1, &[p(x0)], &[], 12);
        for (j, cj) in c.iter().enumerate() {
            let want = x0.powi(j as i32 + 1);
            let tol = 16.0 * (j + 1) as f64 * EPS * want.abs();
            assert!(cj[0].lo - tol <= want && want <= cj[0].hi + tol, "{x0} {j}: {}", cj[0]);
            assert!(cj[0].width() <= 2.0 * tol, "{x0} {j}: {}", cj[0]);
        }
    }
}

#[test]
fn harmonic_oscillator_gives_cosine_and_sine() {
    // x1' = x2, x2' = -x1 from (1, 0): x1 = cos t, x2 = -sin t; with the
    // frequency as a constant w: x1' = w x2, x2' = -w x1 from (1, 0) gives
    // cos(w t), -sin(w t).
    let f = programs(&["w*x2", "-w*x1"], &["x1", "x2", "w"]);
    let c = ode_taylor(&f, 2, &[p(1.0), p(0.0)], &[p(2.0)], 16);
    for (j, cj) in c.iter().enumerate() {
        let mag = 2f64.powi(j as i32) / fact(j);
        let sgn = if (j / 2) % 2 == 0 { 1.0 } else { -1.0 };
        let (cos_j, sin_j) = if j % 2 == 0 { (sgn * mag, 0.0) } else { (0.0, sgn * mag) };
        let tol = 8.0 * (j + 1) as f64 * EPS * mag;
        for (got, want) in [(cj[0], cos_j), (cj[1], -sin_j)] {
            assert!(got.lo - tol <= want && want <= got.hi + tol && got.width() <= 2.0 * tol, "{j}: {got} vs {want:e}");
        }
    }
}

/// `L_F g = sum_m dg/dx_m F_m`.
fn lie(g: &Ast, field: &[Ast], vars: &[&str]) -> Ast {
    let mut acc = Ast::Num(0.0);
    for (v, fm) in vars.iter().zip(field) {
        acc = Ast::binary(BinOp::Add, acc, Ast::binary(BinOp::Mul, g.derivative(v), fm.clone()));
    }
    acc.simplify()
}

#[test]
fn polynomial_system_matches_lie_derivatives() {
    // x_j = (L_F^j x)(x0) / j! for a 3-state polynomial system with a
    // parameter. At points: the coefficient meets eval_interval of the Lie
    // derivative (rigorous) and is within 1e-12 relatively of its f64
    // value. On a box: contains the values at 100 sampled points.
    let vars = ["x1", "x2", "x3", "c"];
    let srcs = ["x2*x3 - x1", "x1^2 - 2*x3 + c", "x1*x2*x3 - c*x2^3"];
    let f = programs(&srcs, &vars);
    let field: Vec<Ast> = srcs.iter().map(|s| parse(s).unwrap()).collect();
    let order = 6;
    let mut refs: Vec<Vec<Program>> = Vec::new();
    for i in 0..3 {
        let mut g = Ast::var(vars[i]);
        let mut row = Vec::new();
        for j in 0..=order {
            row.push(Ast::binary(BinOp::Div, g.clone(), Ast::Num(fact(j))).compile(&vars).unwrap());
            g = lie(&g, &field, &vars[..3]);
        }
        refs.push(row);
    }
    let mut ode = OdeTaylor::new(&f, 3, 1).unwrap();
    let mut rng = Rng::new(5);
    for _ in 0..50 {
        let x: Vec<f64> = (0..4).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let pt: Vec<Interval> = x.iter().map(|&v| p(v)).collect();
        ode.compute(&pt[..3], &pt[3..], order).unwrap();
        for (i, row) in refs.iter().enumerate() {
            for (j, r) in row.iter().enumerate() {
                let got = ode.coefficient(j)[i];
                assert!(meet(got, r.eval_interval(&pt)), "state {i} coefficient {j} at {x:?}: {got}");
                let want = r.eval(&x);
                assert!((got.mid() - want).abs() <= 1e-12 * want.abs().max(1.0), "{i} {j}: {got} vs {want:e}");
            }
        }
    }
    let b = [iv(-0.5, -0.25), iv(0.25, 0.5), iv(0.5, 0.75), iv(0.9, 1.1)];
    let flat = ode.compute(&b[..3], &b[3..], order).unwrap().to_vec();
    for _ in 0..100 {
        let x: Vec<f64> = b.iter().map(|&bi| rng.point_in(bi)).collect();
        let pt: Vec<Interval> = x.iter().map(|&v| p(v)).collect();
        for (i, row) in refs.iter().enumerate() {
            for (j, r) in row.iter().enumerate() {
                assert!(meet(flat[j * 3 + i], r.eval_interval(&pt)), "box: state {i} coefficient {j} at {x:?}");
            }
        }
    }
}

#[test]
fn rigid_body_field_with_constant_inputs() {
    // x' = (u1, u2, eta x1 x2) with u, eta constant: x1 = x10 + u1 t,
    // x2 = x20 + u2 t, x3' = eta (x10 + u1 t)(x20 + u2 t), so
    // x3_1 = eta x10 x20, x3_2 = eta (x10 u2 + u1 x20) / 2,
    // x3_3 = eta u1 u2 / 3, x3_j = 0 beyond.
    let vars = ["x1", "x2", "x3", "u1", "u2", "eta"];
    let f = programs(&["u1", "u2", "eta*x1*x2"], &vars);
    let (x0, c) = ([0.5, -1.0, 2.0], [0.25, -0.5, 3.0]);
    let pts = |v: &[f64]| v.iter().map(|&a| p(a)).collect::<Vec<_>>();
    let coef = ode_taylor(&f, 3, &pts(&x0), &pts(&c), 8);
    let want3 = [x0[2], c[2] * x0[0] * x0[1], c[2] * (x0[0] * c[1] + c[0] * x0[1]) / 2.0, c[2] * c[0] * c[1] / 3.0];
    for (j, cj) in coef.iter().enumerate() {
        let w1 = [x0[0], c[0]].get(j).copied().unwrap_or(0.0);
        let w2 = [x0[1], c[1]].get(j).copied().unwrap_or(0.0);
        let w3 = want3.get(j).copied().unwrap_or(0.0);
        for (got, want) in [(cj[0], w1), (cj[1], w2), (cj[2], w3)] {
            assert!(got.contains(want) && got.width() <= 1e-14, "{j}: {got} vs {want}");
        }
    }
}

#[test]
fn ode_inputs_are_checked() {
    let f = programs(&["a*x"], &["x", "a"]);
    assert_eq!(OdeTaylor::new(&f, 2, 1).unwrap_err(), TaylorError::FieldSize { expected: 2, got: 1 });
    assert_eq!(OdeTaylor::new(&f, 1, 0).unwrap_err(), TaylorError::ProgramInputs { index: 0, inputs: 2, available: 1 });
    let mut ode = OdeTaylor::new(&f, 1, 1).unwrap();
    let err = ode.compute(&[p(1.0)], &[p(1.0)], MAX_ORDER + 1).unwrap_err();
    assert_eq!(err, TaylorError::OrderTooLarge { order: 25 });
    assert_eq!(err.to_string(), "Taylor order 25 is above the maximum 24");
    let err = ode.compute(&[p(1.0), p(2.0)], &[p(1.0)], 3).unwrap_err();
    assert_eq!(err.to_string(), "the initial box has 2 intervals, 1 expected");
    // Order 0 is the box itself; the workspace is reused across orders.
    assert_eq!(ode.compute(&[iv(1.0, 2.0)], &[p(3.0)], 0).unwrap(), &[iv(1.0, 2.0)]);
    let c5 = ode.compute(&[p(1.0)], &[p(3.0)], 5).unwrap().to_vec();
    assert!(c5[5].contains(243.0 / 120.0));
    assert!(ode.compute(&[p(1.0)], &[p(3.0)], 2).unwrap()[2].contains(4.5));
}

#[test]
fn ode_over_an_enclosure_bounds_the_remainder() {
    // x' = -x^2 + sin(x): with x0 the a-priori box E, coefficient 3 encloses
    // x'''(s)/3! along every solution staying in E; check at points of E
    // against the exact third derivative (Lie derivatives).
    let src = "-x^2 + sin(x)";
    let f = programs(&[src], &["x"]);
    let field = [parse(src).unwrap()];
    let mut g = Ast::var("x");
    for _ in 0..3 {
        g = lie(&g, &field, &["x"]);
    }
    let third = Ast::binary(BinOp::Div, g, Ast::Num(6.0)).compile(&["x"]).unwrap();
    let e = iv(0.2, 0.9);
    let c = ode_taylor(&f, 1, &[e], &[], 3);
    let mut rng = Rng::new(1);
    for _ in 0..500 {
        let x = rng.point_in(e);
        assert!(meet(c[3][0], third.eval_interval(&[p(x)])), "{x}: {}", c[3][0]);
    }
}

#[test]
fn orders_truncate_and_polynomials_evaluate() {
    let a = Taylor::variable(p(1.0), 5);
    let b = Taylor::constant(p(2.0), 3);
    assert_eq!((&a * &b).order(), 3);
    assert_eq!((a.clone() - b.clone()).order(), 3);
    // eval_taylor: the order is limited by the inputs read and MAX_ORDER,
    // not by unused ones. x y on (1 + t, 3 + t) is 3 + 4 t + t^2.
    let f = compile("x*y", &["x", "y", "z"]).unwrap();
    let s = f.eval_taylor(&[a.clone(), Taylor::variable(p(3.0), 4), Taylor::constant(p(0.0), 0)], 10);
    assert_eq!(s.order(), 4);
    for (j, want) in [3.0, 4.0, 1.0, 0.0, 0.0].into_iter().enumerate() {
        assert!(s[j].contains(want) && s[j].width() < 1e-14, "{s}");
    }
    let long = Taylor::variable(p(1.0), MAX_ORDER);
    let full = f.eval_taylor(&[long.clone(), long.clone(), long], 100);
    assert_eq!(full.order(), MAX_ORDER);
    // Several programs in one evaluator, outputs reused across calls.
    let ps = [compile("x + y", &["x", "y"]).unwrap(), compile("exp(x)*y", &["x", "y"]).unwrap()];
    let mut tp = TaylorProgram::new(&ps);
    assert_eq!(tp.n_inputs(), 2);
    let mut out = vec![Taylor::constant(p(0.0), 0); 2];
    let xs = [Taylor::variable(p(0.0), 6), Taylor::constant(p(2.0), 6)];
    assert_eq!(tp.eval_into(&xs, 6, &mut out), 6);
    assert!(out[0][1].contains(1.0) && out[0][2] == p(0.0));
    assert!(out[1][3].contains(2.0 / 6.0) && out[1][3].width() < 1e-14, "{}", out[1]);
    assert_eq!(tp.eval_into(&xs, 2, &mut out), 2);
    assert_eq!(out[1].order(), 2);
    // Horner: (1 + t)^2 on t in [0, 0.5] is [1, 2.25] (positive terms: exact up to rounding).
    let v = a.sqr().eval_polynomial(iv(0.0, 0.5));
    assert!(v.encloses(iv(1.0, 2.25)) && v.width() < 1.25 + 1e-12, "{v}");
    assert_eq!(Taylor::variable(p(1.0), 2).to_string(), "[1, 1] + [1, 1] t + [0, 0] t^2");
    assert_eq!(Taylor::new(vec![p(1.0), p(2.0)]).coeffs(), &[p(1.0), p(2.0)]);
}

#[test]
#[should_panic(expected = "Taylor order 25 is above the maximum 24")]
fn constructors_reject_orders_above_the_maximum() {
    let _ = Taylor::constant(p(1.0), MAX_ORDER + 1);
}
