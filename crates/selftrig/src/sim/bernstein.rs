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

    /// Add `s * p(theta)^2` for a quartic `p`.
    #[inline]
    pub fn add_scaled_square(&mut self, p: &[f64; 5], s: f64) {
        for i in 0..5 {
            let pi = s * p[i];
            for j in 0..5 {
                self.c[i + j] += pi * p[j];
            }
        }
    }

    /// Add `s * p(theta) * q(theta)` for quartics `p`, `q`.
    #[inline]
    pub fn add_scaled_product(&mut self, p: &[f64; 5], q: &[f64; 5], s: f64) {
        for i in 0..5 {
            let pi = s * p[i];
            for j in 0..5 {
                self.c[i + j] += pi * q[j];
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
        largest(&self.bernstein(a, b)) + pad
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

/// The largest of Bernstein coefficients (a NaN among them is skipped, as by `f64::max`).
#[inline]
fn largest(bc: &[f64; 9]) -> f64 {
    let mut hi = f64::NEG_INFINITY;
    for &v in bc {
        hi = hi.max(v);
    }
    hi
}

/// A polynomial event function with its rounding pad and safety margin computed once: the
/// enclosure [`Poly8::range`] gives, without summing `|c_j|` on every subinterval.
pub(crate) struct Padded {
    p: Poly8,
    pad: f64,
    /// A bound of the rounding errors of a computed Bernstein coefficient or point value of
    /// `p` on `[0, 1]` ([`bound_rounding`]): a point value at least this large proves the
    /// computed bound not negative.
    margin: f64,
    /// A bound of the rounding error of every coefficient [`Poly8::bernstein`] computes on a
    /// subinterval `[a, b]` of `[0, 1]` whose width `b - a` is exact: twice the pad,
    /// `128 eps sum |c_l|`, seven times the bound derived here. Each term
    /// `C(k,j)/C(8,j) w^j C(l,j) a^(l-j) c_l` of a coefficient goes through at most 35
    /// roundings (16 in the Taylor shift, 9 in `w^j`, the rounded quotient, its product, 8 in
    /// the sum), so its relative error is at most
    /// `gamma_35 < 18 eps`; the weights `C(k,j)/C(8,j)` are at most 1, and
    /// `sum_j C(l,j) a^(l-j) w^j = (a + w)^l = b^l <= 1`, so the terms add up to at most
    /// `sum |c_l|`. (A smallest normal is added for underflow.)
    bernstein_err: f64,
}

impl Padded {
    /// `p` with its pad and margins.
    pub(crate) fn new(p: Poly8) -> Self {
        let pad = p.pad();
        Padded { pad, margin: bound_rounding(&p), bernstein_err: 2.0 * pad + f64::MIN_POSITIVE, p }
    }
}

/// A bound, with a wide safety factor, of the rounding errors of a Bernstein coefficient of
/// `p` on any `[a, b]` within `[0, 1]` ([`Poly8::bernstein`]: Taylor shift, scaling,
/// conversion; at most about `40 eps sum_l 2^l |c_l|`) plus those of a Horner value
/// (`16 eps sum |c_l|`) and of rounding the point `a + (b - a)`: about 100 times their sum.
fn bound_rounding(p: &Poly8) -> f64 {
    let (mut shifted, mut plain, mut two_l) = (0.0, 0.0, 1.0);
    for c in p.c {
        shifted += two_l * c.abs();
        plain += c.abs();
        two_l *= 2.0;
    }
    1e-12 * shifted + 1e-13 * plain
}

impl Padded {
    /// [`Approx::decides_negative`] on a subinterval `[a, b]` whose exact Bernstein
    /// coefficients increase: their largest is `p(b)`, and the value [`estrin`] computes is
    /// within a quarter of the pad of it (`16 eps sum |c_l|`, three times the at most 10
    /// roundings of each term `c_l b^l`, `b <= 1`).
    #[inline]
    fn decides_at_end(&self, b: f64) -> Option<bool> {
        let v = estrin(&self.p.c, b);
        let d = 1.01 * (0.25 * self.pad + self.bernstein_err);
        if v + d + self.pad < 0.0 {
            Some(true)
        } else if v - d + self.pad >= 0.0 {
            Some(false)
        } else {
            None
        }
    }
}

/// `p(x)` by Estrin's scheme (pairs, then powers `x^2`, `x^4`, `x^8`): a shorter chain of
/// dependent operations than Horner's, for the filters only (its rounding differs).
#[inline(always)]
fn estrin(c: &[f64; 9], x: f64) -> f64 {
    let (x2, x4) = (x * x, x * x * (x * x));
    let lo = (c[0] + c[1] * x) + (c[2] + c[3] * x) * x2;
    let hi = (c[4] + c[5] * x) + (c[6] + c[7] * x) * x2;
    lo + (hi + c[8] * x4) * x4
}

impl Enclosure for Padded {
    #[inline]
    fn upper(&mut self, a: f64, b: f64) -> f64 {
        self.p.upper_with_pad(a, b, self.pad)
    }
    #[inline]
    fn value(&mut self, theta: f64) -> f64 {
        self.p.eval(theta)
    }
    /// `g(b) >= margin`: then the true `g(b)` is positive, so is the largest true Bernstein
    /// coefficient on `[a, b]` (convex hull), and the computed one is within rounding of it.
    #[inline]
    fn surely_not_negative(&mut self, a: f64, b: f64) -> bool {
        self.p.eval(a + (b - a)) >= self.margin
    }
}

/// Bernstein coefficients of a polynomial on a subinterval, each within `err` of the exact
/// Bernstein coefficient of the polynomial there (as a real number).
#[derive(Debug, Clone, Copy)]
struct Approx {
    b: [f64; 9],
    err: f64,
}

impl Approx {
    /// The coefficients on both halves (de Casteljau at `1/2`), with their error: every
    /// halving `0.5 (x + y)` adds at most `eps/2` of its (convex-combination) result, eight of
    /// them on the way to each coefficient: at most `4 eps max |b|`, counted as `8 eps` (and
    /// 16 smallest normals for an underflow).
    #[inline]
    fn split(&self) -> (Approx, Approx) {
        // Row r holds 2^r times the halvings: the same roundings (a power of two scales
        // exactly), without a product on the dependency chain from row to row.
        let mut t = self.b;
        let (mut left, mut right) = ([0.0; 9], [0.0; 9]);
        let mut big = 0.0f64;
        for v in t {
            let v = v.abs();
            big = if v > big { v } else { big };
        }
        left[0] = t[0];
        right[8] = t[8];
        let mut scale = 1.0;
        for r in 1..9 {
            for k in 0..9 - r {
                t[k] += t[k + 1];
            }
            scale *= 0.5;
            left[r] = scale * t[0];
            right[8 - r] = scale * t[8 - r];
        }
        let err = self.err + 8.0 * f64::EPSILON * big + 16.0 * f64::MIN_POSITIVE;
        (Approx { b: left, err }, Approx { b: right, err })
    }

    /// Whether the exact coefficients surely increase (each step more than twice `err`).
    #[inline]
    fn increasing(&self) -> bool {
        let step = 2.02 * self.err;
        let mut all = true;
        for k in 0..8 {
            all &= self.b[k + 1] - self.b[k] > step;
        }
        all
    }

    /// The sign of the bound [`Poly8::upper_with_pad`] would compute on this subinterval, when
    /// these coefficients decide it: `Some(true)` when it is surely negative, `Some(false)`
    /// when surely not, `None` when it is too close to call. The computed coefficients are
    /// within `exact_err` of the exact ones ([`Padded::bernstein_err`]), these within `err`;
    /// the sum `largest + pad` is compared exactly by its rounded value (a sum of doubles
    /// rounds to zero only when it is zero), and 1 % more than the two errors covers the
    /// rounding here.
    #[inline]
    fn decides_negative(&self, pad: f64, exact_err: f64) -> Option<bool> {
        // Coefficients are finite when the pad is (they are at most `sum |c_l|`); a NaN or
        // infinite coefficient of the polynomial makes the pad, so `d`, decide nothing.
        let hi = fast_max(&self.b);
        let d = 1.01 * (self.err + exact_err);
        if hi + d + pad < 0.0 {
            Some(true)
        } else if hi - d + pad >= 0.0 {
            Some(false)
        } else {
            None
        }
    }
}

/// The largest of nine numbers as a tree of comparisons (four deep instead of eight), for the
/// filters: a NaN may be skipped.
#[inline(always)]
fn fast_max(b: &[f64; 9]) -> f64 {
    let m = |x: f64, y: f64| if x > y { x } else { y };
    m(m(m(b[0], b[1]), m(b[2], b[3])), m(m(m(b[4], b[5]), m(b[6], b[7])), b[8]))
}

/// One subinterval waiting on the search stack of [`first_nonneg_padded`].
#[derive(Debug, Clone, Copy)]
struct Node {
    a: f64,
    b: f64,
    /// Where the point check [`Enclosure::surely_not_negative`] at `b` is made (the left end
    /// of the first subinterval ending at `b`), and its answer once made.
    check_from: f64,
    sure: Option<bool>,
    /// The exact Bernstein coefficients of an ancestor are increasing: so are those of this
    /// subinterval (de Casteljau's averages keep the order), the largest is the value at `b`,
    /// and no [`Approx`] is carried.
    increasing: bool,
    /// The bound is known not negative from the value at `b` ([`Padded::decides_at_end`]),
    /// true for every increasing subinterval ending at `b`.
    end_ok: bool,
}

/// [`first_nonneg`] for a polynomial, with the same subintervals visited, the same decisions
/// and the same result, at a fraction of the cost: the Bernstein coefficients of each half are
/// carried down from its parent by de Casteljau's subdivision with a bound of their error, and
/// the exact bound ([`Poly8::upper_with_pad`], then [`Enclosure::surely_not_negative`] first
/// as in [`first_nonneg`]) is computed only where these do not decide its sign. Once the
/// carried coefficients surely increase (near a crossing from below, after a few halvings),
/// every bound below is the value at the right end, so a point value (with its error)
/// decides instead and nothing more is carried. Subdivision at the computed midpoint is exact
/// when `theta_end` is a power of two (the ends are then short dyadic numbers) and at most 1
/// (where [`Padded::bernstein_err`] holds); otherwise the carried coefficients are not used.
pub(crate) fn first_nonneg_padded(g: &mut Padded, theta_end: f64) -> Option<f64> {
    // The common case, first: g < 0 proved on the whole step.
    let root = g.p.bernstein(0.0, theta_end);
    if largest(&root) + g.pad < 0.0 {
        return None;
    }
    let dyadic = theta_end > 0.0 && theta_end <= 1.0 && theta_end.is_normal() && theta_end.to_bits() & ((1u64 << 52) - 1) == 0;
    let err = if dyadic { g.bernstein_err } else { f64::INFINITY };
    let tol = THETA_TOL.max(f64::EPSILON * theta_end);
    // The right halves waiting, innermost last, and their carried coefficients (zeroed: a
    // plain memset; written only for subintervals that are not increasing).
    let blank = Node { a: 0.0, b: 0.0, check_from: 0.0, sure: None, increasing: false, end_ok: false };
    let mut pending = [blank; STACK];
    let mut pending_coeffs = [Approx { b: [0.0; 9], err: 0.0 }; STACK];
    let mut len = 0;
    let mut node = Node { b: theta_end, ..blank };
    let mut coeffs = Approx { b: root, err };
    // A subinterval on which p is proved increasing, once one is found.
    let mut rising: Option<(f64, f64)> = None;
    loop {
        // Here g < 0 is not proved on [a, b].
        let (a, b) = (node.a, node.b);
        if b - a <= tol || len + 2 > STACK {
            return Some(settle_padded(g, a, b, theta_end, rising));
        }
        let increasing = node.increasing || coeffs.increasing();
        if increasing && rising.is_none() {
            // Once per search: the walk from [a, b] down to a cell around the crossing.
            rising = Some((a, b));
            if let Some((lo, hi, pushed)) = predicted_cell(g, a, b, tol) {
                if len + pushed + 2 <= STACK {
                    // The right halves passed on the way are counted (for the depth check)
                    // but not written: the walk below [lo, hi] never returns to them
                    // ([`predicted_cell`]).
                    len += pushed;
                    node = Node { a: lo, b: hi, check_from: lo, sure: None, increasing, end_ok: true };
                    continue;
                }
            }
        }
        let m = 0.5 * (a + b);
        // A right half ends where its parent does and inherits the parent's point check.
        pending[len] = Node { a: m, b, increasing, ..node };
        if !increasing {
            let (left, right) = coeffs.split();
            pending_coeffs[len] = right;
            coeffs = left;
        }
        len += 1;
        // Depth-first, left half first: the next subinterval not proved negative.
        node = Node { a, b: m, check_from: a, sure: None, increasing, end_ok: false };
        while proved_negative(g, &mut node, &mut coeffs) {
            if len == 0 {
                return None;
            }
            len -= 1;
            node = pending[len];
            if !node.increasing {
                coeffs = pending_coeffs[len];
            }
        }
    }
}

/// Predicted-path descent: the cell `[lo, hi]` of the bisection grid below `[a, b]` that the
/// walk of [`first_nonneg_padded`] from the increasing subinterval `[a, b]` surely reaches, and
/// the number of right halves it pushes on the way there; `None` when the checks do not decide
/// (the walk is then taken from `[a, b]`, as without this).
///
/// The root `r` of `p + pad` is estimated by Newton's method, and the cell of the grid
/// `a + k w` (`w` = `b - a` halved `j` times, exact: the ends are short dyadic numbers) around it
/// is taken, wide enough (4 times the width of the band where [`Padded::decides_at_end`] is
/// undecided, or up to 4 times more) for its ends to decide. If the bound on every increasing
/// subinterval ending at `hi` is surely not negative and on every one ending at `lo` surely
/// negative (or `lo = a`),
/// then, `p` increasing on `[a, b]`, so is the bound on every one ending at a point `>= hi`,
/// and negative on every one ending at a point `<= lo`, whichever check decides it (point value
/// or exact bound: the truth is beyond their errors). Every subinterval on the walk from `[a, b]`
/// is a grid cell containing `[lo, hi]`, whose midpoint is either `>= hi` (its left half is not
/// negative: the walk goes left, pushing the right half) or `<= lo` (its left half is negative,
/// its right half ending `>= hi` not: the walk goes right), so the walk reaches `[lo, hi]` with
/// the same numbers (exact halvings), and below it never pops past it (every subinterval ending
/// at `hi` is not negative), so returns what the walk from `[lo, hi]` returns.
fn predicted_cell(g: &Padded, a: f64, b: f64, tol: f64) -> Option<(f64, f64, usize)> {
    // Half the width of the undecided band of `decides_at_end` in values of `p + pad`.
    let band = 1.01 * (0.25 * g.pad + g.bernstein_err) + 0.25 * g.pad;
    let f = |x: f64| {
        let (v, s) = value_and_slope(&g.p.c, x);
        (v + g.pad, s)
    };
    let (fa, fb) = (f(a).0, f(b).0);
    let mut x = a - fa * ((b - a) / (fb - fa));
    let mut slope = 0.0;
    for _ in 0..8 {
        x = x.clamp(a, b);
        let (v, s) = f(x);
        slope = s;
        let dx = v / s;
        x -= dx;
        if !(dx.abs() > 0.25 * band / s) {
            break;
        }
    }
    // The finest cell at least 4 band widths wide, above the last level of the search; when
    // an end of it does not decide, the cell twice as wide around it, twice more.
    let want = 8.0 * band / slope;
    let (mut w, mut levels) = (b - a, 0usize);
    while 0.5 * w > tol && 0.5 * w >= want {
        w *= 0.5;
        levels += 1;
    }
    if !(want > 0.0) {
        return None;
    }
    let mut k = ((x - a) / w).floor().max(0.0) as u64;
    for _ in 0..3 {
        if levels == 0 {
            return None;
        }
        k = k.min((1u64 << levels) - 1);
        let lo = a + k as f64 * w;
        let hi = lo + w;
        if (k == 0 || g.decides_at_end(lo) == Some(true)) && g.decides_at_end(hi) == Some(false) {
            // The walk goes left (and pushes) at each level where the bit of `k` is 0.
            return Some((lo, hi, levels - k.count_ones() as usize));
        }
        (w, levels, k) = (2.0 * w, levels - 1, k >> 1);
    }
    None
}

/// [`settle`] for a polynomial, with the same result: where `[b, b + 1e-6 theta_end]` lies in
/// `rising`, a subinterval on which `p` is proved increasing, the bisection of [`settle`] first
/// takes the halvings that [`predicted_bisection`] knows without evaluating.
fn settle_padded(g: &mut Padded, a: f64, b: f64, theta_end: f64, rising: Option<(f64, f64)>) -> f64 {
    let c = (b + 1e-6 * theta_end).min(theta_end);
    if let Some((from, to)) = rising {
        if from <= b && c <= to && g.value(b) < 0.0 && c > b && g.value(c) >= 0.0 {
            let (lo, hi, done) = predicted_bisection(g, b, c, 80);
            return bisect(g, lo, hi, 80 - done);
        }
    }
    settle(g, a, b, theta_end)
}

/// The first halvings of [`bisect`] on `[lo, hi]` (with `p` increasing there) whose decisions
/// are known without evaluating: the ends and the number of halvings taken. A Horner value is
/// within `16 eps sum |c_l|` (a quarter of the pad; and 8 smallest normals for an underflow)
/// of `p` on `[0, 1]`, so if the value at `l`
/// is below minus half the pad, `p` is below minus a quarter of it at `l` and left of it, where
/// every Horner value is then negative; likewise right of an `h` with a value of at least half
/// the pad, every Horner value is `>= 0`. `l` and `h` are put a few rounding widths either side
/// of a Newton estimate of the root; the halvings are those of [`bisect`] (the same midpoints,
/// one at a time as it is equivalent to), taken while the midpoint is `<= l` or `>= h`.
fn predicted_bisection(g: &mut Padded, mut lo: f64, mut hi: f64, rounds: usize) -> (f64, f64, usize) {
    let (c, sure) = (&g.p.c, 0.5 * g.pad + 16.0 * f64::MIN_POSITIVE);
    let (vl, vh) = (g.p.eval(lo), g.p.eval(hi));
    let mut x = lo - vl * ((hi - lo) / (vh - vl));
    let mut slope = 0.0;
    for _ in 0..3 {
        x = x.clamp(lo, hi);
        let (v, s) = value_and_slope(c, x);
        slope = s;
        x -= v / s;
    }
    let reach = g.pad / slope;
    if !(reach > 0.0 && reach.is_finite()) {
        return (lo, hi, 0);
    }
    // No midpoint is `<= lo` or `>= hi`: an end beyond needs no check.
    let (l, h) = ((x - reach).max(lo), (x + reach).min(hi));
    let decided = (l == lo || g.p.eval(l) < -sure) && (h == hi || g.p.eval(h) >= sure);
    if !decided {
        return (lo, hi, 0);
    }
    let mut done = 0;
    while done < rounds {
        let m = 0.5 * (lo + hi);
        if m <= lo || m >= hi {
            break;
        }
        if m <= l {
            lo = m;
        } else if m >= h {
            hi = m;
        } else {
            break;
        }
        done += 1;
    }
    (lo, hi, done)
}

/// `p(x)` and `p'(x)` by Horner's scheme, for root estimates only.
#[inline]
fn value_and_slope(c: &[f64; 9], x: f64) -> (f64, f64) {
    let (mut v, mut s) = (c[8], 0.0);
    for j in (0..8).rev() {
        s = s * x + v;
        v = v * x + c[j];
    }
    (v, s)
}

/// Whether the bound on `node` is negative, as [`first_nonneg`] decides it (a known point
/// check first, then the value at the end or the carried coefficients `coeffs`, then the
/// point check and the exact bound); `coeffs` become the exact ones when they are computed.
#[inline]
fn proved_negative(g: &mut Padded, node: &mut Node, coeffs: &mut Approx) -> bool {
    if node.sure == Some(true) {
        return false;
    }
    let decided = if node.increasing {
        if node.end_ok {
            return false;
        }
        let decided = g.decides_at_end(node.b);
        node.end_ok = decided == Some(false);
        decided
    } else {
        coeffs.decides_negative(g.pad, g.bernstein_err)
    };
    if let Some(negative) = decided {
        return negative;
    }
    let sure = match node.sure {
        Some(s) => s,
        None => g.surely_not_negative(node.check_from, node.b),
    };
    node.sure = Some(sure);
    if sure {
        return false;
    }
    let bc = g.p.bernstein(node.a, node.b);
    // Within `bernstein_err` of the exact ones; unusable when the subdivision is not exact.
    let err = if coeffs.err.is_finite() { g.bernstein_err } else { f64::INFINITY };
    *coeffs = Approx { b: bc, err };
    largest(&bc) + g.pad < 0.0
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

    /// The halvings known in advance and then [`bisect`] land on the very double of [`bisect`]
    /// alone, for roots at, near and between dyadic points and slopes from tiny to steep.
    #[test]
    fn predicted_bisection_matches_bisection() {
        let mut rng = Rng(0x2545_f491_4f6c_dd1d);
        let mut predicted = 0;
        for k in 0..3000 {
            let r = match k % 3 {
                0 => rng.unit(),
                1 => (rng.unit() * (1u64 << 30) as f64).floor() / (1u64 << 30) as f64,
                _ => 0.5 + f64::EPSILON * (k % 9) as f64,
            };
            let slope = (1u64 << (k % 50)) as f64 * 1e-12;
            let mut p = from_roots(&[r, r, r], 1.0 + rng.unit());
            p.c[0] -= slope * r;
            p.c[1] += slope;
            let mut g = Padded::new(p);
            let lo = r - 1e-3 * rng.unit() * (k % 4) as f64 - 1e-15;
            let hi = (lo + 1e-6).min(1.0);
            if !(lo > 0.0 && g.value(lo) < 0.0 && g.value(hi) >= 0.0) {
                continue;
            }
            let (l, h, done) = predicted_bisection(&mut g, lo, hi, 80);
            predicted += (done > 0) as usize;
            assert_eq!(bisect(&mut g, l, h, 80 - done).to_bits(), bisect(&mut g, lo, hi, 80).to_bits(), "case {k}: {p:?}");
        }
        assert!(predicted > 200, "{predicted} predicted");
    }

    /// A small seeded generator for the equivalence test (xorshift64*).
    struct Rng(u64);

    impl Rng {
        fn unit(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
        }
        fn sym(&mut self) -> f64 {
            2.0 * self.unit() - 1.0
        }
    }

    /// `|x_k - x|^2 - c^2 |x|^2` for random quartic components `x` (scale `s`, three states).
    fn relative_like(rng: &mut Rng, c: f64, spread: f64) -> Poly8 {
        let mut g = Poly8::ZERO;
        for _ in 0..3 {
            let mut x = [0.0; 5];
            for (j, v) in x.iter_mut().enumerate() {
                *v = rng.sym() * spread.powi(j as i32);
            }
            let xk = x[0] + 0.05 * rng.sym();
            let mut e = x.map(|v| -v);
            e[0] += xk;
            g.add_scaled_square(&e, 1.0);
            g.add_scaled_square(&x, -c * c);
        }
        g
    }

    /// The search with carried coefficients returns the very double (or `None`) of the plain
    /// search, on thousands of random event polynomials: crossings, two crossings in one step,
    /// grazes, near misses and near-tangent touches within a few ulps of zero.
    #[test]
    fn carried_search_matches_plain_search() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let (mut fired, mut cases) = (0, 0);
        for k in 0..6000 {
            let p = match k % 4 {
                0 => {
                    let spread = 0.3 * rng.unit();
                    relative_like(&mut rng, 0.079, spread)
                }
                1 => from_roots(&[rng.unit(), rng.unit(), 2.0 * rng.sym(), 3.0 * rng.sym()], -(0.1 + rng.unit())),
                2 => {
                    // A touch of zero at r, lowered by 0 to a few rounding levels.
                    let r = rng.unit();
                    let mut p = from_roots(&[r, r + 1e-9 * rng.sym(), 1.5 + rng.unit()], 1.0 + rng.unit());
                    p.c[0] -= f64::EPSILON * (1u64 << (k % 40)) as f64 * rng.unit();
                    p
                }
                _ => {
                    let spread = 0.3 * rng.unit();
                    let mut p = relative_like(&mut rng, 0.079, spread);
                    // Shift so that the maximum on the step sits near zero.
                    let (mx, _) = max_on(&p, 1.0);
                    p.c[0] -= mx * (1.0 + 1e-13 * rng.sym() * (k % 7) as f64);
                    p
                }
            };
            if !(p.eval(0.0) < 0.0) {
                continue;
            }
            fired += same_search(&p, &format!("case {k}")) as usize;
            cases += 3;
        }
        assert!(fired > cases / 5 && fired < cases * 4 / 5, "{fired} of {cases} fire");
        predicted_descent_cases();
    }

    /// Both searches on `[0, 1]`, `[0, 1/2]` and `[0, 0.73]`: the very same double (or `None`);
    /// how many fire.
    fn same_search(p: &Poly8, what: &str) -> u32 {
        let mut fired = 0;
        for theta_end in [1.0, 0.5, 0.73] {
            let plain = first_nonneg(&mut Padded::new(*p), theta_end);
            let carried = first_nonneg_padded(&mut Padded::new(*p), theta_end);
            assert_eq!(plain.map(f64::to_bits), carried.map(f64::to_bits), "{what} on [0, {theta_end}]: {p:?}");
            fired += plain.is_some() as u32;
        }
        fired
    }

    /// Crossings that stress the predicted-path descent: roots right at dyadic points (coarse
    /// ones and those of the last bisection level), a few ulps off them, and slopes from tiny
    /// (a near-triple root) to steep (`x^8 - r^8`), at scales far from 1.
    fn predicted_descent_cases() {
        let mut roots = Vec::new();
        for (q, j) in [(3, 5u64), (20, 701_011), (40, 123_456_789_012), (47, 98_765_432_101_234), (52, 3_141_592_653_589_793)] {
            let r = j as f64 / (1u64 << q) as f64;
            let (ulp, cell) = (f64::EPSILON * r, (-47f64).exp2());
            for i in -3..=3 {
                roots.extend([r + i as f64 * ulp, r + i as f64 * cell, r + 0.5 * i as f64 * cell]);
            }
        }
        let mut fired = 0;
        for &r in &roots {
            for scale in [1e-7, 1.0, 3e5] {
                let shapes = [
                    from_roots(&[r], scale),
                    from_roots(&[r, -1.5, 2.5], -scale),
                    // x^8 - r^8, steep near 1.
                    Poly8 { c: [-scale * r.powi(8), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, scale] },
                    // (x - r)^3 + s (x - r): slope s at r.
                    {
                        let mut p = from_roots(&[r, r, r], scale);
                        p.c[0] -= 1e-9 * scale * r;
                        p.c[1] += 1e-9 * scale;
                        p
                    },
                    {
                        let mut p = from_roots(&[r, r, r, 1.7], -scale);
                        p.c[0] -= 1e-13 * scale * r;
                        p.c[1] += 1e-13 * scale;
                        p
                    },
                ];
                for p in shapes {
                    if p.eval(0.0) < 0.0 {
                        fired += same_search(&p, &format!("root {r:e}, scale {scale:e}"));
                    }
                }
            }
        }
        assert!(fired > 1000, "{fired} fire");
    }
}
