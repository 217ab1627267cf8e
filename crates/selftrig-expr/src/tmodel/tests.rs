use super::*;
use crate::compile;

/// A deterministic point sequence in `[-1, 1]` (SplitMix64).
fn points(seed: u64, count: usize) -> Vec<f64> {
    let mut s = seed;
    (0..count)
        .map(|_| {
            s = s.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = s;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        })
        .collect()
}

/// The model of `src` over `x_i = c_i + r_i v_i` encloses the program's interval value at
/// every sampled point (the two enclosures meet), and returns the model.
fn check_encloses(src: &str, vars: &[&str], c: &[f64], r: &[f64], order: u32) -> Tm {
    let p = compile(src, vars).unwrap();
    let space = TmSpace::new(vars.len(), order, None).unwrap();
    let x: Vec<Tm> = (0..vars.len()).map(|i| space.affine(i, c[i], r[i])).collect();
    let tm = p.eval_tm(&space, &x).unwrap_or_else(|| panic!("{src}: no model"));
    let pts = points(src.len() as u64, 200 * vars.len());
    for v in pts.chunks(vars.len()) {
        let xs: Vec<Interval> = (0..vars.len()).map(|i| Interval::point(c[i]) + Interval::point(r[i]) * Interval::point(v[i])).collect();
        let exact = p.eval_interval(&xs);
        let model = tm.eval_at(v);
        assert!(!exact.intersect(model).is_empty(), "{src} at {v:?}: the model gives {model}, the program {exact}");
        assert!(space.bound(&tm).encloses(exact.intersect(model)), "{src}: the bound misses a value");
    }
    tm
}

/// An expression, its variables, and the centres and radii of their boxes.
type Case = (&'static str, &'static [&'static str], &'static [f64], &'static [f64]);

#[test]
fn models_enclose_the_functions_they_model() {
    let cases: [Case; 9] = [
        ("x*x - 2*x*y + sin(y)", &["x", "y"], &[0.3, -0.2], &[0.5, 0.4]),
        ("exp(x) * cos(y) / (2 + x)", &["x", "y"], &[0.1, 0.7], &[0.8, 0.9]),
        ("sqrt(1.5 + x) + ln(3 - y)", &["x", "y"], &[0.0, 0.5], &[1.0, 1.0]),
        ("atan(x*y) + tanh(x - y) + sinh(y)", &["x", "y"], &[-0.4, 0.2], &[0.6, 0.6]),
        ("x^3 - x^-2", &["x"], &[2.0], &[0.5]),
        ("(1 + x)^2.5 + 10^x", &["x"], &[0.5], &[0.4]),
        ("tan(x) + asin(x/2) + acos(x/3)", &["x"], &[0.1], &[0.5]),
        ("abs(x) + sign(x) + min(x, -1) + max(x, 2)", &["x"], &[0.5], &[0.25]),
        ("x1*x1^2 + x2^2*x1 + u", &["x1", "x2", "u"], &[1.0, -1.5], &[0.5, 0.5]),
    ];
    for (src, vars, c, r) in cases {
        let c3: Vec<f64> = c.iter().copied().chain([0.2]).collect();
        let r3: Vec<f64> = r.iter().copied().chain([0.1]).collect();
        for order in [1, 3, 6] {
            check_encloses(src, vars, &c3[..vars.len()], &r3[..vars.len()], order);
        }
    }
}

#[test]
fn dependence_cancels_where_intervals_do_not() {
    // (x + 1)^2 - x^2 - 2x = 1 exactly; interval evaluation on x in [-1, 1] gives width 8.
    let tm = check_encloses("(x + 1)^2 - x^2 - 2*x", &["x"], &[0.0], &[1.0], 2);
    let space = TmSpace::new(1, 2, None).unwrap();
    let b = space.bound(&tm);
    assert!(b.lo <= 1.0 && b.hi >= 1.0 && b.width() < 1e-14, "{b}");
    // exp on [-1, 1], order 8: the remainder is at most e / 9! (about 7.5e-6), the bound
    // within it of [1/e, e].
    let tm = check_encloses("exp(x)", &["x"], &[0.0], &[1.0], 8);
    let b = space_bound(1, 8, &tm);
    assert!(tm.remainder().width() <= 1.01 * 2.0 * std::f64::consts::E / 362_880.0, "{}", tm.remainder());
    assert!(b.lo <= (-1.0f64).exp() && b.hi >= 1.0f64.exp(), "{b}");
}

fn space_bound(vars: usize, order: u32, tm: &Tm) -> Interval {
    TmSpace::new(vars, order, None).unwrap().bound(tm)
}

#[test]
fn quadratic_bound_is_exact_on_one_variable() {
    // -v^2 + v on [-1, 1]: range [-2, 1/4].
    let space = TmSpace::new(1, 2, None).unwrap();
    let v = space.affine(0, 0.0, 1.0);
    let q = space.sub(&v, &space.mul(&v, &v));
    let b = space.bound(&q);
    assert!(b.hi >= 0.25 && b.hi <= 0.25 + 1e-14 && b.lo <= -2.0 && b.lo >= -2.0 - 1e-14, "{b}");
    // v^2 + 3 v: the vertex outside, range [-2, 4].
    let q = space.add(&space.mul(&v, &v), &space.scale(&v, Interval::point(3.0)));
    let b = space.bound(&q);
    assert!(b.lo <= -2.0 && b.lo >= -2.0 - 1e-14 && b.hi >= 4.0 && b.hi <= 4.0 + 1e-14, "{b}");
}

#[test]
fn time_integration_and_end_values_are_exact_on_polynomials() {
    // int_0^t (1 + 2 s v) ds = t + t^2 v; at t = 1: 1 + v.
    let space = TmSpace::new(2, 4, Some(1)).unwrap();
    let v = space.affine(0, 0.0, 1.0);
    let t = space.affine(1, 0.0, 1.0);
    let integrand = space.add_constant(&space.scale(&space.mul(&t, &v), Interval::point(2.0)), Interval::point(1.0));
    let int = space.integrate_time(&integrand).unwrap();
    for (vv, tt) in [(0.5, 0.25), (-1.0, 1.0), (0.3, 0.7)] {
        let got = int.eval_at(&[vv, tt]);
        assert!(got.contains(tt + tt * tt * vv) && got.width() < 1e-14, "{got}");
    }
    let end = space.at_time_end(&int).unwrap();
    assert!(end.eval_at(&[0.5, 0.0]).contains(1.5));
    // The time variable ranges over [0, 1]: t^1 bounded by [0, 1], not [-1, 1].
    let b = space.bound(&t);
    assert!(b.lo == 0.0 && b.hi >= 1.0 && b.hi <= 1.0 + 1e-15, "{b}");
}

#[test]
fn truncation_moves_high_terms_into_the_remainder() {
    // (1 + v)^4 at order 2: 1 + 4v + 6v^2 with 4v^3 + v^4 in the remainder, within
    // [-5, 5] (each high product at most its magnitude).
    let space = TmSpace::new(1, 2, None).unwrap();
    let a = space.affine(0, 1.0, 1.0);
    let p = space.powi(&a, 4).unwrap();
    assert_eq!(p.len(), 3);
    let r = p.remainder();
    assert!(r.lo <= -4.0 && r.hi >= 5.0 && r.width() < 10.0 + 1e-9, "{r}");
    for v in [-1.0, -0.5, 0.0, 0.5, 1.0] {
        assert!(p.eval_at(&[v]).contains((1.0f64 + v).powi(4)));
    }
}

#[test]
fn functions_refuse_off_their_smooth_domain() {
    let space = TmSpace::new(1, 3, None).unwrap();
    let x = [space.affine(0, 0.0, 1.0)];
    for src in ["ln(x)", "sqrt(x)", "1/x", "abs(x)", "sign(x)", "asin(x)", "atan2(x, 1)", "min(x, 0.5)", "x^0.5"] {
        assert!(compile(src, &["x"]).unwrap().eval_tm(&space, &x).is_none(), "{src}");
    }
    assert!(TmSpace::new(MAX_TM_VARIABLES + 1, 2, None).is_none());
    assert!(TmSpace::new(2, MAX_TM_ORDER + 1, None).is_none());
    assert!(TmSpace::new(2, 2, Some(2)).is_none());
}

#[test]
fn degrees_of_packed_monomials() {
    assert_eq!(degree(0), 0);
    assert_eq!(degree(3 << 8), 3);
    let m: Mono = (0..32).fold(0, |m, i| m | ((i as u128 % 16) << (4 * i)));
    let naive: u32 = (0..32).map(|i| exponent(m, i)).sum();
    assert_eq!(degree(m), naive);
}
