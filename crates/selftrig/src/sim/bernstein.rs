//! Polynomials on one integration step, their Bernstein enclosures, and the two searches the
//! simulator runs on the dense output of every accepted step:
//!
//! - [`first_nonneg`]: the first `theta` in `(0, theta_end]` at which an event function `g`
//!   reaches zero from below;
//! - [`max_on`]: the largest value of a polynomial over `[0, theta_end]` (the largest deviation
//!   `|x_k - x(t)|^2`, which is a polynomial of degree 8 in `theta` on the interpolant).
//!
//! **Why no crossing is missed.** A sign check at the ends of a step misses two crossings inside
//! one step and a graze (a touch of zero without sign change). Instead, both searches are
//! branch and bound over subintervals of the step, driven by an *upper bound* of `g` on each
//! subinterval. For polynomial rules (`relative`, `lebesgue`) the bound is the largest Bernstein
//! coefficient of `g` on the subinterval, which bounds the polynomial from above (convex-hull
//! property) and converges to its maximum quadratically as the subinterval shrinks; for custom
//! rules it is the interval evaluation of the expression over the Bernstein box of the states
//! (outward-rounded in `selftrig-expr`). A subinterval is discarded only when its upper bound is
//! negative, that is, when `g < 0` is *proved* on it; the search goes depth-first, left half
//! first, so the first subinterval of width `THETA_TOL` that cannot be discarded holds the first
//! time `g` reaches zero on the interpolant, to within `THETA_TOL` of the step. A graze that
//! comes within the enclosure's resolution of zero fires; one that stays below is proved absent.
#![allow(clippy::needless_range_loop)] // index loops mirror the formulas

/// Width, as a fraction of the step, at which the event search stops refining.
pub const THETA_TOL: f64 = 1e-14;

/// An enclosure oracle for a function `g` of `theta` on one step.
pub trait Enclosure {
    /// An upper bound of `g` on `[a, b]`.
    fn upper(&mut self, a: f64, b: f64) -> f64;
    /// The value `g(theta)`.
    fn value(&mut self, theta: f64) -> f64;
    /// Whether [`Enclosure::upper`] on any `[a, b]` ending at `b` is surely not negative, known
    /// from a cheaper computation than the bound itself (a point value far enough above zero
    /// that rounding cannot bring the computed bound below it). `false` when unknown.
    #[inline]
    fn surely_not_negative(&mut self, _a: f64, _b: f64) -> bool {
        false
    }
}

/// A polynomial of degree at most 8 in `theta`, monomial coefficients.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Poly8 {
    /// `c[j]` multiplies `theta^j`.
    pub c: [f64; 9],
}

const BINOM: [[f64; 9]; 9] = binomials();

/// `C(k, j) / C(8, j)`: monomial to Bernstein coefficients of degree 8 (the quotients computed
/// once, rounded as at run time).
const TO_BERNSTEIN8: [[f64; 9]; 9] = to_bernstein8();

const fn to_bernstein8() -> [[f64; 9]; 9] {
    let mut t = [[0.0; 9]; 9];
    let mut k = 0;
    while k < 9 {
        let mut j = 0;
        while j <= k {
            t[k][j] = BINOM[k][j] / BINOM[8][j];
            j += 1;
        }
        k += 1;
    }
    t
}

const fn binomials() -> [[f64; 9]; 9] {
    let mut b = [[0.0; 9]; 9];
    let mut n = 0;
    while n < 9 {
        b[n][0] = 1.0;
        let mut k = 1;
        while k <= n {
            b[n][k] = b[n - 1][k - 1] + if k < n { b[n - 1][k] } else { 0.0 };
            k += 1;
        }
        n += 1;
    }
    b
}

impl Poly8 {
    /// The zero polynomial.
    pub const ZERO: Poly8 = Poly8 { c: [0.0; 9] };

    /// Horner evaluation.
    #[inline]
    pub fn eval(&self, theta: f64) -> f64 {
        let mut v = self.c[8];
        for j in (0..8).rev() {
            v = v * theta + self.c[j];
        }
        v
    }

    /// Add `s * p(theta)^2` for a quartic `p`, and `s * q(theta) * p(theta)` style products.
    #[inline]
    pub fn add_scaled_square(&mut self, p: &[f64; 5], s: f64) {
        for i in 0..5 {
            let pi = s * p[i];
            for j in 0..5 {
                self.c[i + j] += pi * p[j];
            }
        }
    }

    /// Bernstein coefficients of `p(a + (b - a) s)`, `s` in `[0, 1]`, degree 8.
    pub fn bernstein(&self, a: f64, b: f64) -> [f64; 9] {
        // Taylor shift to `a` (repeated synthetic division), then scale by `w^j`.
        let mut q = self.c;
        for i in 0..8 {
            for j in (i..8).rev() {
                q[j] += a * q[j + 1];
            }
        }
        let w = b - a;
        let mut wj = 1.0;
        for qj in q.iter_mut() {
            *qj *= wj;
            wj *= w;
        }
        // Monomial to Bernstein: b_k = sum_{j<=k} C(k,j)/C(8,j) q_j.
        let mut out = [0.0; 9];
        for (k, o) in out.iter_mut().enumerate() {
            let mut s = 0.0;
            for j in 0..=k {
                s += TO_BERNSTEIN8[k][j] * q[j];
            }
            *o = s;
        }
        out
    }

    /// The rounding pad of [`Poly8::range`]: `64 eps sum |c_j|`.
    #[inline]
    pub fn pad(&self) -> f64 {
        64.0 * f64::EPSILON * self.c.iter().map(|c| c.abs()).sum::<f64>()
    }

    /// An enclosure `[lo, hi]` of the polynomial on `[a, b]` (within `[0, 1]`), padded for
    /// rounding by `64 eps sum |c_j|`: the size of the rounding errors of evaluating the
    /// polynomial, so values within that of zero count as zero.
    pub fn range(&self, a: f64, b: f64) -> (f64, f64) {
        self.range_with_pad(a, b, self.pad())
    }

    /// The upper end of [`Poly8::range_with_pad`], alone.
    #[inline]
    pub fn upper_with_pad(&self, a: f64, b: f64, pad: f64) -> f64 {
        let mut hi = f64::NEG_INFINITY;
        for v in self.bernstein(a, b) {
            hi = hi.max(v);
        }
        hi + pad
    }

    /// [`Poly8::range`] with its pad ([`Poly8::pad`]) computed once by the caller.
    #[inline]
    pub fn range_with_pad(&self, a: f64, b: f64, pad: f64) -> (f64, f64) {
        let bc = self.bernstein(a, b);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in bc {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        (lo - pad, hi + pad)
    }
}

impl Enclosure for Poly8 {
    fn upper(&mut self, a: f64, b: f64) -> f64 {
        self.range(a, b).1
    }
    fn value(&mut self, theta: f64) -> f64 {
        self.eval(theta)
    }
}

/// Range of a quartic (dense output of one component) on `[a, b]`, from its Bernstein
/// coefficients, padded for rounding.
pub fn quartic_range(c: &[f64; 5], a: f64, b: f64) -> (f64, f64) {
    let mut q = *c;
    for i in 0..4 {
        for j in (i..4).rev() {
            q[j] += a * q[j + 1];
        }
    }
    let w = b - a;
    let mut wj = 1.0;
    for qj in q.iter_mut() {
        *qj *= wj;
        wj *= w;
    }
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for k in 0..5 {
        let mut s = 0.0;
        for j in 0..=k {
            s += BINOM[k][j] / BINOM[4][j] * q[j];
        }
        lo = lo.min(s);
        hi = hi.max(s);
    }
    let pad = 64.0 * f64::EPSILON * c.iter().map(|v| v.abs()).sum::<f64>();
    (lo - pad, hi + pad)
}

/// Capacity of the explicit search stacks (depth-first; the depth is at most ~50, so the
/// stack never fills).
const STACK: usize = 64;

/// The first `theta` in `(0, theta_end]` with `g(theta) >= 0`, given that `g(0) < 0`, or `None`
/// when `g < 0` is proved on the whole interval. See the module doc for the guarantee.
///
/// A subinterval whose bound is known not to be negative from
/// [`Enclosure::surely_not_negative`] is refined without computing the bound: the same
/// subintervals are visited and the same decisions taken, at a fraction of the cost.
pub fn first_nonneg<E: Enclosure>(g: &mut E, theta_end: f64) -> Option<f64> {
    // The common case, first: g < 0 proved on the whole step.
    if g.upper(0.0, theta_end) < 0.0 {
        return None;
    }
    let tol = THETA_TOL.max(f64::EPSILON * theta_end);
    // (a, b, whether the bound on every subinterval ending at b is surely not negative,
    // whether that was checked at b): a right half ends where its parent does and inherits
    // the parent's answer.
    let mut stack = [(0.0f64, 0.0f64, false, false); STACK];
    let mut len = 0;
    let (mut a, mut b, mut sure) = (0.0, theta_end, g.surely_not_negative(0.0, theta_end));
    loop {
        // Here g < 0 is not proved on [a, b].
        if b - a <= tol || len + 2 > STACK {
            return Some(settle(g, a, b, theta_end));
        }
        let m = 0.5 * (a + b);
        stack[len] = (m, b, sure, true);
        stack[len + 1] = (a, m, false, false);
        len += 2;
        // Depth-first, left half first: the next subinterval not proved negative.
        loop {
            if len == 0 {
                return None;
            }
            len -= 1;
            let checked;
            (a, b, sure, checked) = stack[len];
            if !checked {
                sure = g.surely_not_negative(a, b);
            }
            if sure || !(g.upper(a, b) < 0.0) {
                break;
            }
        }
    }
}

/// The event time in a subinterval `[a, b]` of width `THETA_TOL` on which `g < 0` is not
/// proved, while it is proved left of `a`.
fn settle<E: Enclosure>(g: &mut E, a: f64, b: f64, theta_end: f64) -> f64 {
    if g.value(b) >= 0.0 {
        return b;
    }
    // g comes within the enclosure's rounding pad of zero here. A true crossing just after
    // is located by bisection; otherwise this is a graze, which fires at the middle.
    let c = (b + 1e-6 * theta_end).min(theta_end);
    if c > b && g.value(c) >= 0.0 {
        return bisect(g, b, c, 80);
    }
    0.5 * (a + b)
}

/// Bisection of `[lo, hi]` with `g(lo) < 0 <= g(hi)` for at most `rounds` halvings, to
/// adjacent doubles; the right end. Two halvings a round: the midpoint's value and those of
/// both possible next midpoints are independent, so they are computed side by side (the
/// same points and decisions as one halving at a time).
fn bisect<E: Enclosure>(g: &mut E, mut lo: f64, mut hi: f64, rounds: usize) -> f64 {
    let mut done = 0;
    while done < rounds {
        let m = 0.5 * (lo + hi);
        if m <= lo || m >= hi {
            break;
        }
        let (left, right) = (0.5 * (lo + m), 0.5 * (m + hi));
        let (vm, vl, vr) = (g.value(m), g.value(left), g.value(right));
        let (next, v) = if vm >= 0.0 {
            hi = m;
            (left, vl)
        } else {
            lo = m;
            (right, vr)
        };
        done += 1;
        if done == rounds || next <= lo || next >= hi {
            break;
        }
        if v >= 0.0 {
            hi = next;
        } else {
            lo = next;
        }
        done += 1;
    }
    hi
}

/// The maximum of `p` on `[0, theta_end]`, to relative accuracy about `1e-12` (or the
/// rounding level of the polynomial), and a `theta` where it is attained. The value is never
/// below a point value.
pub fn max_on(p: &Poly8, theta_end: f64) -> (f64, f64) {
    let (v0, v1) = (p.eval(0.0), p.eval(theta_end));
    let (mut best, mut at) = if v1 >= v0 { (v1, theta_end) } else { (v0, 0.0) };
    let scale = 128.0 * f64::EPSILON * p.c.iter().map(|c| c.abs()).sum::<f64>();
    let pad = p.pad();
    let beats = |hi: f64, best: f64| !(hi <= best + 1e-12 * best.abs() + scale);
    // The common case, first: the maximum is at an end of the step.
    if !beats(p.upper_with_pad(0.0, theta_end, pad), best) {
        return (best, at);
    }
    let mut stack = [(0.0f64, 0.0f64); STACK];
    let mut len = 0;
    let (mut a, mut b) = (0.0, theta_end);
    loop {
        // Here the bound on [a, b] beats `best`.
        let m = 0.5 * (a + b);
        let vm = p.eval(m);
        if vm > best {
            best = vm;
            at = m;
        }
        if !(b - a <= 1e-9 * theta_end || len + 2 > STACK) {
            stack[len] = (m, b);
            stack[len + 1] = (a, m);
            len += 2;
        }
        loop {
            if len == 0 {
                return (best, at);
            }
            len -= 1;
            (a, b) = stack[len];
            if beats(p.upper_with_pad(a, b, pad), best) {
                break;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn from_roots(roots: &[f64], lead: f64) -> Poly8 {
        let mut c = [0.0; 9];
        c[0] = lead;
        for (deg, &r) in roots.iter().enumerate() {
            for j in (0..=deg + 1).rev() {
                let prev = if j > 0 { c[j - 1] } else { 0.0 };
                c[j] = prev - r * c[j];
            }
        }
        Poly8 { c }
    }

    #[test]
    fn bernstein_encloses_and_matches_endpoints() {
        let p = from_roots(&[0.1, 0.35, 0.36, 0.9], -2.0);
        let (a, b) = (0.2, 0.7);
        let bc = p.bernstein(a, b);
        // End coefficients equal the end values (to rounding, 1e-14 absolute).
        assert!((bc[0] - p.eval(a)).abs() < 1e-14);
        assert!((bc[8] - p.eval(b)).abs() < 1e-14);
        let (lo, hi) = p.range(a, b);
        for i in 0..=1000 {
            let v = p.eval(a + (b - a) * i as f64 / 1000.0);
            assert!(lo <= v && v <= hi);
        }
    }

    #[test]
    fn two_crossings_inside_one_step_are_found() {
        // g < 0 at both ends, positive only on (0.40, 0.41): a per-step sign check misses it.
        let mut g = from_roots(&[0.40, 0.41], -1.0);
        assert!(g.eval(0.0) < 0.0 && g.eval(1.0) < 0.0);
        let t = first_nonneg(&mut g, 1.0).expect("event missed");
        assert!((t - 0.40).abs() < 1e-12, "t = {t}");
    }

    #[test]
    fn graze_is_found_and_near_miss_is_not() {
        // -(theta - 0.3)^2 touches zero at 0.3 without changing sign.
        let mut touch = from_roots(&[0.3, 0.3], -1.0);
        let t = first_nonneg(&mut touch, 1.0).expect("graze missed");
        assert!((t - 0.3).abs() < 1e-6, "t = {t}");
        // -(theta - 0.3)^2 - 1e-8 stays below zero: proved absent.
        let mut below = touch;
        below.c[0] -= 1e-8;
        assert_eq!(first_nonneg(&mut below, 1.0), None);
    }

    #[test]
    fn max_of_interior_peak() {
        // 1 - (theta - 0.37)^2 on [0, 1]: max 1 at 0.37, interior.
        let mut p = from_roots(&[0.37, 0.37], -1.0);
        p.c[0] += 1.0;
        let (m, at) = max_on(&p, 1.0);
        assert!((at - 0.37).abs() < 1e-5, "at = {at}");
        assert!((m - 1.0).abs() < 1e-11, "m = {m}");
        // Restricted to [0, 0.2] the maximum is at the end.
        let (m2, _) = max_on(&p, 0.2);
        assert!((m2 - p.eval(0.2)).abs() < 1e-12);
    }

    /// The two-halvings-a-round bisection lands on the very double of one halving at a time.
    #[test]
    fn paired_bisection_matches_plain_bisection() {
        fn plain(p: &mut Poly8, mut lo: f64, mut hi: f64, rounds: usize) -> f64 {
            for _ in 0..rounds {
                let m = 0.5 * (lo + hi);
                if m <= lo || m >= hi {
                    break;
                }
                if p.value(m) >= 0.0 {
                    hi = m;
                } else {
                    lo = m;
                }
            }
            hi
        }
        for (k, root) in [0.1234567, 0.5, 0.70000001, 0.999].into_iter().enumerate() {
            let mut p = from_roots(&[root, 1.7, -0.3], 1.0 + k as f64);
            for rounds in [1, 2, 3, 7, 80] {
                let (lo, hi) = (root - 0.01, root + 0.02);
                assert_eq!(bisect(&mut p, lo, hi, rounds).to_bits(), plain(&mut p, lo, hi, rounds).to_bits());
            }
        }
    }
}
