//! The samplers' formulas written once (`selftrig_sampler::formula`) in the arithmetic of each
//! user: the proofs' intervals ([`Rounded`]) compute what `certify` computed before, bound for
//! bound, and enclose the simulator's `f64` values.

use selftrig::certify::rounded::{pt, Rounded};
use selftrig::expr::Interval;
use selftrig_sampler::formula;

/// Boxes of `r = |x_k|`: points, thin and wide, from 0.
fn boxes() -> Vec<Interval> {
    let mut out = vec![Interval::point(0.0), Interval::new(0.0, 1e-12), Interval::new(0.0, 1.5), Interval::new(1e-9, 2e-9)];
    for k in 0..40 {
        let lo = 0.013 * f64::from(k) * f64::from(k);
        out.push(Interval::new(lo, lo * (1.0 + 1e-6) + 0.01));
        out.push(Interval::point(lo));
    }
    out
}

fn same(a: Interval, b: Interval) -> bool {
    a.lo.to_bits() == b.lo.to_bits() && a.hi.to_bits() == b.hi.to_bits()
}

/// The simulator's `h` at 64 points of the box, each inside the enclosure widened by the
/// relative slack `certify` gives its hold bounds for the f64 evaluation (1e-12).
fn encloses(h: Interval, r: Interval, f: impl Fn(f64) -> f64) {
    for i in 0..=64 {
        let x = (r.lo + (r.hi - r.lo) * f64::from(i) / 64.0).min(r.hi);
        let v = f(x);
        assert!(h.lo * (1.0 - 1e-12) <= v && v <= h.hi * (1.0 + 1e-12), "{v} not in {h} at r = {x}");
    }
}

#[test]
fn universal_and_lebesgue_bound_for_bound() {
    let one = Interval::point(1.0);
    let p = Interval::point;
    for nu in [[0.42, 61.1945, 10.0, 1e-6], [0.14, 61.1945, 3.3, 7.86], [0.3, 2.0, 1e-9, 0.1]] {
        let s = selftrig_sampler::Universal::new(nu).unwrap();
        for r in boxes() {
            let [nu0, nu1, nu2, nu3] = nu;
            let old = (one + p(nu0) / (p(nu2) * r + p(nu3))).ln() / p(nu1);
            let new = formula::universal(nu.map(pt), Rounded(r)).0;
            assert!(same(old, new), "{nu:?} on {r}: {old} vs {new}");
            encloses(new, r, |x| s.interval(x));
        }
    }
    let (l, m1, m2, delta, wbar) = (61.1945, 2.414, 1.0, 2.8, 0.6);
    let s = selftrig_sampler::Lebesgue::new(l, m1, m2, delta, wbar).unwrap();
    for r in boxes() {
        let old = (one + p(delta) / (p(m1) * r + p(m2) * p(wbar))).ln() / p(l);
        let new = formula::universal([pt(delta), pt(l), pt(m1), pt(m2) * pt(wbar)], Rounded(r)).0;
        assert!(same(old, new), "Lebesgue on {r}: {old} vs {new}");
        encloses(new, r, |x| s.interval(x));
    }
}

#[test]
fn comparison_samplers_bound_for_bound() {
    let one = Interval::point(1.0);
    let p = Interval::point;
    let h = selftrig_sampler::Homogeneous::new(0.0051, 2.0).unwrap();
    let g = selftrig_sampler::IssGronwall::new(5.0, 0.079, 90.0).unwrap();
    for r in boxes() {
        let old = p(0.0051) * (one + r.sqr()).pow(p(-0.5 * 2.0));
        let new = formula::homogeneous(pt(0.0051), pt(-0.5 * 2.0), Rounded(r)).0;
        assert!(same(old, new), "homogeneous on {r}: {old} vs {new}");
        encloses(new, r, |x| h.interval(x));
        let fnorm = Interval::new(3.0, 3.5);
        let old = (one + p(5.0) * p(0.079) * r / ((one + p(0.079)) * (fnorm + p(90.0)))).ln() / p(5.0);
        let new = formula::iss_gronwall([pt(5.0), pt(0.079), pt(90.0)], Rounded(r), Rounded(fnorm)).0;
        assert!(same(old, new), "ISS-Gronwall on {r}: {old} vs {new}");
        encloses(new, r, |x| g.interval(x, 3.0));
        let v = [Interval::point(0.42), Interval::point(61.1945), p(10.0) * r, Interval::point(1e-6)];
        let old = (one + v[0] / (v[2] + v[3])).ln() / v[1];
        let new = formula::functional(v.map(Rounded)).0;
        assert!(same(old, new), "functional on {r}: {old} vs {new}");
    }
}
