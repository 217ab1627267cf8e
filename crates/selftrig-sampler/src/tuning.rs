//! Theorem 1's tuning rule ((8)), checked by branch and bound.
//!
//! # The maximisation
//!
//! The rule asks for `sup_{r >= 0} F(r) <= delta`, with `p = L/nu1` and
//!
//! ```text
//! F(r) = (M1 r + M2 wbar) L [(1 + nu0/(nu2 r + nu3))^p - 1].
//! ```
//!
//! Substituting `x = nu0/(nu2 r + nu3)` maps `r in [0, inf)` onto `x in (0, X]`,
//! `X = nu0/nu3` (`r = 0` is `x = X`, `r -> inf` is `x -> 0`), and
//! `M1 r + M2 wbar = M1 nu0/(nu2 x) + M2 wbar - M1 nu3/nu2`, so
//!
//! ```text
//! F = A g1(x) + B g2(x),   A = L M1 nu0/nu2 > 0,   B = L (M2 wbar - M1 nu3/nu2),
//! g1(x) = ((1 + x)^p - 1)/x = integral_0^1 p (1 + t x)^(p-1) dt,   g2(x) = (1 + x)^p - 1.
//! ```
//!
//! Both `g1` and `g2` extend smoothly to `x = 0` (`g1(0) = p`, `g2(0) = 0`), so the limit
//! `r -> inf` is `F(x -> 0) = A p = L^2 M1 nu0/(nu1 nu2)`, and the search runs over the
//! closed interval `[0, X]`. From the integral form,
//!
//! * `g1` is increasing for `p > 1`, decreasing for `p < 1` and constant for `p = 1`;
//!   `g1''` has the sign of `(p - 1)(p - 2)`: convex for `p <= 1` or `p >= 2`, concave
//!   in between;
//! * `g2` is increasing, with `g2''` of the sign of `p - 1`.
//!
//! So each term `T1 = A g1`, `T2 = B g2` is monotone and of fixed convexity on the whole
//! domain. On a cell `[a, b]` with an interior point `m`, each term is bounded above on
//! each half by a line: the chord when the term is convex, the chord of the *other*
//! half extended when it is concave; and by the monotone bound `max` of the half's end
//! values. The sum of these bounds is concave and piecewise linear, so its maximum over
//! a half is attained at a half end or a kink; this gives an upper bound of `F` on the
//! cell whose gap shrinks quadratically with the cell width. Lower bounds are values of
//! `F` at evaluated points.
//!
//! Branch and bound keeps at most [`CAPACITY`] cells in a fixed array (no allocation),
//! always splitting the cell with the largest upper bound (geometric midpoint, or `b/16`
//! for the cell touching `x = 0`, since `X` may span many decades), and stops when
//! `upper - lower <= 1e-12 lower` or the capacity or split budget is exhausted. The
//! tolerance is purely relative (the supremum is at least `A p > 0`), which is
//! scale-invariant and implies `upper - lower <= 1e-12 max(1, lower)`.
//! The bounds are rigorous up to floating-point rounding.

use crate::error::{non_negative, positive, SamplerError};
use crate::{pow1p_m1, Universal};

/// Largest number of live cells of the branch and bound (each cell is 80 bytes, so the
/// search uses about 5 KiB of stack).
pub const CAPACITY: usize = 64;
/// Largest number of cell splits of one [`TuningRule::check`].
const MAX_SPLITS: usize = 4096;
/// Requested gap `upper - value`, relative to `value` (which is `>= A p > 0`).
const REL_TOL: f64 = 1e-12;
/// A new point replaces the incumbent only if larger by this relative margin, so that
/// rounding noise does not move the argmax (e.g. away from the limit `r -> inf`).
const TIE: f64 = 16.0 * f64::EPSILON;

/// The data of Theorem 1's tuning rule ((8), with `M2 dbar` read as
/// `M2 wbar`):
///
/// ```text
/// max_{r >= 0} (M1 r + M2 wbar) L [(1 + nu0/(nu2 r + nu3))^(L/nu1) - 1] <= delta.
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TuningRule {
    l: f64,
    m1: f64,
    m2: f64,
    wbar: f64,
    delta: f64,
}

/// Where the supremum of the tuning rule's left-hand side is reached.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Argmax {
    /// At this state norm `r >= 0`.
    At(f64),
    /// Not attained: the supremum is the limit `r -> inf`, `L^2 M1 nu0/(nu1 nu2)`.
    AtInfinity,
}

/// Result of [`TuningRule::check`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TuningCheck {
    /// The largest value of the left-hand side found (a lower bound of the supremum, and
    /// equal to it within `1e-12 value` unless `upper` says otherwise).
    /// `+inf` if the left-hand side overflows.
    pub value: f64,
    /// A certified upper bound of the supremum (up to rounding); `upper - value` is the
    /// remaining gap.
    pub upper: f64,
    /// Where `value` is reached.
    pub argmax: Argmax,
    /// `value <= delta`: Theorem 1 covers the sampler. (`upper <= delta` is the certified
    /// form; the two differ only if `delta` lies in the reported gap.)
    pub satisfied: bool,
}

impl TuningRule {
    /// Builds the rule: `l`, `m1`, `delta` finite and `> 0`; `m2`, `wbar` finite and
    /// `>= 0`. The argument order is that of [`Lebesgue::new`](crate::Lebesgue::new).
    ///
    /// # Errors
    ///
    /// [`SamplerError::NotFinite`], [`SamplerError::NotPositive`] or
    /// [`SamplerError::Negative`], naming `"l"`, `"m1"`, `"m2"`, `"delta"` or `"wbar"`.
    pub fn new(l: f64, m1: f64, m2: f64, delta: f64, wbar: f64) -> Result<Self, SamplerError> {
        positive("l", l)?;
        positive("m1", m1)?;
        non_negative("m2", m2)?;
        positive("delta", delta)?;
        non_negative("wbar", wbar)?;
        Ok(Self { l, m1, m2, wbar, delta })
    }

    /// The Lipschitz constant `L`.
    pub fn l(&self) -> f64 {
        self.l
    }

    /// The overshoot gain `M1`.
    pub fn m1(&self) -> f64 {
        self.m1
    }

    /// The disturbance gain `M2`.
    pub fn m2(&self) -> f64 {
        self.m2
    }

    /// The disturbance bound `wbar`.
    pub fn wbar(&self) -> f64 {
        self.wbar
    }

    /// The threshold `delta`.
    pub fn delta(&self) -> f64 {
        self.delta
    }

    /// The left-hand side at one `r` (negative `r` is treated as `|r|`):
    /// `F(r) = (M1 r + M2 wbar) L [(1 + nu0/(nu2 r + nu3))^(L/nu1) - 1]`, and for
    /// `r = inf` its limit `L^2 M1 nu0/(nu1 nu2)`.
    pub fn value_at(&self, s: &Universal, r: f64) -> f64 {
        let [nu0, nu1, nu2, nu3] = s.nu();
        let r = r.abs();
        let p = self.l / nu1;
        if r == f64::INFINITY {
            return self.l * self.m1 * nu0 / nu2 * p;
        }
        (self.m1 * r + self.m2 * self.wbar) * self.l * pow1p_m1(nu0 / (nu2 * r + nu3), p)
    }

    /// Finds `sup_{r >= 0} F(r)` by branch and bound (see the [module docs](self)) and
    /// compares it with `delta`.
    ///
    /// ```
    /// use selftrig_sampler::{Argmax, TuningRule, Universal};
    ///
    /// // Table 1 of the paper, with the smallest overshoot gain M1 = 1.
    /// let s = Universal::new([0.42, 61.1945, 10.0, 1e-6])?;
    /// let c = TuningRule::new(61.1945, 1.0, 1.0, 2.8, 0.0)?.check(&s);
    /// assert_eq!(c.argmax, Argmax::AtInfinity);
    /// assert!((c.value - 61.1945 * 0.42 / 10.0).abs() < 1e-12 && c.satisfied);
    /// # Ok::<(), selftrig_sampler::SamplerError>(())
    /// ```
    pub fn check(&self, s: &Universal) -> TuningCheck {
        self.check_stretched(s, 1.0, 1.0, 0.0)
    }

    /// The supremum over `x in [x_lo, X]` (`x = nu0/(nu2 r + nu3)`, `x_lo = 0` for
    /// `r` up to infinity) of the rule's left-hand side stretched by `k = e^{L (m h_sup + D)}`
    /// and `q = e^{L m h_sup}` (see [`crate::delay`]):
    /// `F = k A g1 + (k B + delta (k - q)) g2 + (k - 1) A/x + (k - 1) B + delta (k - q)`.
    /// `k = q = 1` is (8) itself: then the last two terms vanish and this is
    /// [`check`](Self::check).
    pub(crate) fn check_stretched(&self, s: &Universal, k: f64, q: f64, x_lo: f64) -> TuningCheck {
        let [nu0, nu1, nu2, nu3] = s.nu();
        let l = self.l;
        let p = l / nu1;
        let a = l * self.m1 * nu0 / nu2;
        let b = l * (self.m2 * self.wbar - self.m1 * nu3 / nu2);
        let forcing = self.delta * (k - q);
        let (a1, a2) = (k * a, k * b + forcing);
        let terms =
            Terms { p, a: a1, b: a2, c: (k - 1.0) * a, c0: (k - 1.0) * b + forcing, convex1: (p - 1.0) * (p - 2.0) >= 0.0, convex2: a2 * (p - 1.0) >= 0.0 };
        let x_max = nu0 / nu3;

        let mut search = Search::new(terms, x_lo.min(x_max), x_max);
        search.run();

        let (x, value) = search.best;
        let upper = if search.overflow { f64::INFINITY } else { search.upper() };
        let argmax = if x == 0.0 {
            Argmax::AtInfinity
        } else if x >= x_max {
            Argmax::At(0.0)
        } else {
            // Invert x = nu0/(nu2 r + nu3).
            Argmax::At(((nu0 - nu3 * x) / (nu2 * x)).max(0.0))
        };
        TuningCheck { value, upper, argmax, satisfied: value <= self.delta }
    }
}

/// `F = A g1 + B g2 + (C/x + C0)` in the variable `x` (`C = C0 = 0` for (8) itself).
#[derive(Clone, Copy)]
struct Terms {
    p: f64,
    a: f64,
    b: f64,
    /// `C >= 0`: the third term `C/x + C0` is decreasing and convex.
    c: f64,
    c0: f64,
    /// `A g1` is convex (else concave).
    convex1: bool,
    /// `B g2` is convex (else concave).
    convex2: bool,
}

/// A point `x` with the three terms `A g1(x)`, `B g2(x)` and `C/x + C0`.
#[derive(Clone, Copy)]
struct Point {
    x: f64,
    t1: f64,
    t2: f64,
    t3: f64,
}

impl Point {
    fn f(&self) -> f64 {
        self.t1 + self.t2 + self.t3
    }
}

impl Terms {
    fn at(&self, x: f64) -> Point {
        let (g1, g2) = g(self.p, x);
        let t3 = if self.c == 0.0 {
            self.c0
        } else {
            // C/0 = +inf: the stretched rule has no finite bound without a radius.
            self.c / x + self.c0
        };
        Point { x, t1: self.a * g1, t2: self.b * g2, t3 }
    }
}

/// `(g1(x), g2(x))` for `x >= 0`: `g2 = (1 + x)^p - 1` as `expm1(p log1p(x))`,
/// `g1 = g2/x`, with the limits at `x = 0`.
fn g(p: f64, x: f64) -> (f64, f64) {
    if x == 0.0 {
        (p, 0.0)
    } else if p == 1.0 {
        (1.0, x)
    } else if x * p.max(1.0) < 1e-100 {
        // g1 = p (1 + (p - 1) x/2 + ...): the correction is below rounding, and this
        // avoids `p x` underflowing into subnormals.
        (p, p * x)
    } else {
        let e = pow1p_m1(x, p);
        (e / x, e)
    }
}

/// A term's upper bound on one half cell: `min(start + t (end - start), cap)` for
/// `t in [0, 1]` across the half.
#[derive(Clone, Copy)]
struct Piece {
    start: f64,
    end: f64,
    cap: f64,
}

impl Piece {
    /// The bound on the half `[x0, x1]` of the cell `[xa, xb]` (split at `xm`) for a term
    /// with values `y` at `(xa, xm, xb)`.
    fn new(convex: bool, left: bool, x: [f64; 3], y: [f64; 3]) -> Self {
        let [xa, xm, xb] = x;
        let [ya, ym, yb] = y;
        match (left, convex) {
            // Convex: below its chord.
            (true, true) => Self::capped(ya, ym),
            (false, true) => Self::capped(ym, yb),
            // Concave: below the extension of the other half's chord.
            (true, false) => Self { start: ym - (yb - ym) * ((xm - xa) / (xb - xm)), end: ym, cap: ya.max(ym) },
            (false, false) => Self { start: ym, end: ym + (ym - ya) * ((xb - xm) / (xm - xa)), cap: ym.max(yb) },
        }
    }

    /// The chord from `y0` to `y1`, capped by the monotone bound (redundant but robust
    /// to rounding).
    fn capped(y0: f64, y1: f64) -> Self {
        Self { start: y0, end: y1, cap: y0.max(y1) }
    }

    fn at(&self, t: f64) -> f64 {
        (self.start + t * (self.end - self.start)).min(self.cap)
    }

    /// Where the line meets the cap, if inside the half.
    fn kink(&self) -> Option<f64> {
        let slope = self.end - self.start;
        if slope == 0.0 {
            return None;
        }
        let t = (self.cap - self.start) / slope;
        (t > 0.0 && t < 1.0).then_some(t)
    }
}

/// Maximum over `t in [0, 1]` of the sum of three pieces: concave piecewise linear, so
/// attained at an end or a kink.
fn max_sum(p: Piece, q: Piece, o: Piece) -> f64 {
    let sum = |t: f64| p.at(t) + q.at(t) + o.at(t);
    let mut best = sum(0.0).max(sum(1.0));
    for t in [p.kink(), q.kink(), o.kink()].into_iter().flatten() {
        best = best.max(sum(t));
    }
    best
}

/// A cell `[lo, hi]` of the x-axis with its split point and upper bound of `F`.
#[derive(Clone, Copy)]
struct Cell {
    lo: Point,
    mid: Point,
    hi: Point,
    ub: f64,
    /// Too narrow to split in floating point (`mid` is then meaningless).
    atomic: bool,
}

struct Search {
    terms: Terms,
    cells: [Cell; CAPACITY],
    len: usize,
    /// Incumbent `(x, F(x))`.
    best: (f64, f64),
    /// Largest upper bound of the cells dropped because they were within tolerance.
    settled: f64,
    /// Largest upper bound of the cells dropped without being resolved.
    frozen: f64,
    overflow: bool,
}

impl Search {
    fn new(terms: Terms, x_lo: f64, x_max: f64) -> Self {
        let top = terms.at(x_max);
        let zero = terms.at(x_lo);
        let dummy = Cell { lo: zero, mid: zero, hi: zero, ub: f64::NEG_INFINITY, atomic: true };
        let mut search =
            Self { terms, cells: [dummy; CAPACITY], len: 0, best: (top.x, top.f()), settled: f64::NEG_INFINITY, frozen: f64::NEG_INFINITY, overflow: false };
        // r = 0 first, so that it wins ties (e.g. a constant F).
        search.consider(top);
        search.consider(zero);
        let root = search.cell(zero, top);
        search.store(root);
        search
    }

    fn tol(&self) -> f64 {
        REL_TOL * self.best.1.abs()
    }

    fn consider(&mut self, pt: Point) {
        let f = pt.f();
        if !(pt.t1.is_finite() && pt.t2.is_finite() && pt.t3.is_finite() && f.is_finite()) {
            self.overflow = true;
            self.best = (pt.x, f64::INFINITY);
        } else if f > self.best.1 + TIE * self.best.1.abs() {
            self.best = (pt.x, f);
        }
    }

    fn cell(&mut self, lo: Point, hi: Point) -> Cell {
        let m = if lo.x == 0.0 { hi.x / 16.0 } else { libm::sqrt(lo.x) * libm::sqrt(hi.x) };
        if !(lo.x < m && m < hi.x) {
            // Monotone bound from the two ends.
            return Cell { lo, mid: lo, hi, ub: lo.t1.max(hi.t1) + lo.t2.max(hi.t2) + lo.t3.max(hi.t3), atomic: true };
        }
        let mid = self.terms.at(m);
        self.consider(mid);
        let x = [lo.x, mid.x, hi.x];
        let y1 = [lo.t1, mid.t1, hi.t1];
        let y2 = [lo.t2, mid.t2, hi.t2];
        let y3 = [lo.t3, mid.t3, hi.t3];
        let half =
            |left: bool| max_sum(Piece::new(self.terms.convex1, left, x, y1), Piece::new(self.terms.convex2, left, x, y2), Piece::new(true, left, x, y3));
        let ub = half(true).max(half(false));
        Cell { lo, mid, hi, ub: if ub.is_nan() { f64::INFINITY } else { ub }, atomic: false }
    }

    /// Keeps the cell if it may still improve on the incumbent; `false` if there is no
    /// room (the cell's bound is then kept in `frozen`).
    fn store(&mut self, c: Cell) -> bool {
        if c.ub - self.best.1 <= self.tol() {
            self.settled = self.settled.max(c.ub);
            return true;
        }
        if self.len == CAPACITY {
            self.prune();
        }
        if self.len == CAPACITY {
            self.frozen = self.frozen.max(c.ub);
            return false;
        }
        self.cells[self.len] = c;
        self.len += 1;
        true
    }

    /// Drops the cells that are within tolerance of the incumbent.
    fn prune(&mut self) {
        let (best, tol) = (self.best.1, self.tol());
        let mut kept = 0;
        for i in 0..self.len {
            let c = self.cells[i];
            if c.ub - best <= tol {
                self.settled = self.settled.max(c.ub);
            } else {
                self.cells[kept] = c;
                kept += 1;
            }
        }
        self.len = kept;
    }

    fn take(&mut self, i: usize) -> Cell {
        let c = self.cells[i];
        self.len -= 1;
        self.cells[i] = self.cells[self.len];
        c
    }

    fn worst(&self) -> Option<usize> {
        (0..self.len).max_by(|&i, &j| self.cells[i].ub.total_cmp(&self.cells[j].ub))
    }

    fn run(&mut self) {
        let mut splits = 0;
        while !self.overflow && splits < MAX_SPLITS {
            let Some(i) = self.worst() else { break };
            if self.cells[i].ub - self.best.1 <= self.tol() {
                break;
            }
            let c = self.take(i);
            if c.atomic {
                self.frozen = self.frozen.max(c.ub);
                continue;
            }
            splits += 1;
            let left = self.cell(c.lo, c.mid);
            let right = self.cell(c.mid, c.hi);
            let room = self.store(left) & self.store(right);
            if !room {
                break;
            }
        }
    }

    /// Certified upper bound of `sup F`.
    fn upper(&self) -> f64 {
        self.cells[..self.len].iter().fold(self.best.1.max(self.settled).max(self.frozen), |u, c| u.max(c.ub))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn g_limits_and_values() {
        // g(0) = (p, 0) exactly.
        assert_eq!(g(2.5, 0.0), (2.5, 0.0));
        // p = 2: g1 = 2 + x, g2 = x^2 + 2x (1e-15 relative).
        let (g1, g2) = g(2.0, 0.5);
        assert!((g1 - 2.5).abs() < 1e-15 && (g2 - 1.25).abs() < 1e-15);
        // Tiny x keeps relative precision: g1(1e-20) = p (1e-15 relative).
        let (g1, g2) = g(0.5, 1e-20);
        assert!((g1 - 0.5).abs() < 1e-15 && (g2 - 0.5e-20).abs() < 1e-35);
        let (g1, _) = g(3.0, 1e-200);
        assert_eq!(g1, 3.0);
    }

    #[test]
    fn piece_bounds_a_concave_function() {
        // T = sqrt(x) on [1, 4] split at 2: both halves' bounds are above T on a grid
        // (exact inequality, up to 1e-15 rounding).
        let x = [1.0, 2.0, 4.0];
        let y = x.map(f64::sqrt);
        for left in [true, false] {
            let piece = Piece::new(false, left, x, y);
            let (x0, x1) = if left { (1.0, 2.0) } else { (2.0, 4.0) };
            for k in 0..=100 {
                let t = k as f64 / 100.0;
                let xt: f64 = x0 + t * (x1 - x0);
                assert!(piece.at(t) >= xt.sqrt() - 1e-15);
            }
        }
    }
}
