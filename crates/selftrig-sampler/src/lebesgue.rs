//! Proposition 1: self-triggered Lebesgue sampling.

use crate::error::{non_negative, positive, SamplerError};
use crate::Universal;

/// The self-triggered Lebesgue sampler of Proposition 1 ((7)):
///
/// ```text
/// h(r) = (1/L) ln(1 + delta / (M1 r + M2 wbar)),     r = |x_k|,
/// ```
///
/// the first time at which the Gronwall bound of Lemma 1,
/// `|x_k - x(t)| <= (M1 |x_k| + M2 wbar)(e^{L (t - t_k)} - 1)`, can reach `delta`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lebesgue {
    l: f64,
    m1: f64,
    m2: f64,
    delta: f64,
    wbar: f64,
    /// `M2 wbar`.
    offset: f64,
}

impl Lebesgue {
    /// Builds the sampler: `l`, `m1`, `delta` finite and `> 0`; `m2`, `wbar` finite and
    /// `>= 0`.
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
        Ok(Self { l, m1, m2, delta, wbar, offset: m2 * wbar })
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

    /// The Lebesgue threshold `delta`.
    pub fn delta(&self) -> f64 {
        self.delta
    }

    /// The disturbance bound `wbar`.
    pub fn wbar(&self) -> f64 {
        self.wbar
    }

    /// The interval `h(r) = (1/L) ln(1 + delta/(M1 r + M2 wbar))` ((7)).
    ///
    /// A negative `r` is treated as `|r|`. When `M1 r + M2 wbar == 0` (at `r = 0` without
    /// disturbance) the bound never reaches `delta` and the result is `f64::INFINITY`:
    /// the caller must cap it with its own longest admissible interval.
    #[inline]
    pub fn interval(&self, r: f64) -> f64 {
        let r = r.abs();
        if self.m1 * r + self.offset == 0.0 {
            return f64::INFINITY;
        }
        // (7) is (9) with nu = (delta, L, M1, M2 wbar).
        crate::formula::universal([self.delta, self.l, self.m1, self.offset], r)
    }

    /// The same sampler written as Theorem 1's, by matching coefficients:
    /// `nu = (delta, L, M1, M2 wbar)`. `None` when `M2 wbar == 0`, since Theorem 1
    /// needs `nu3 > 0`.
    pub fn as_universal(&self) -> Option<Universal> {
        if self.offset > 0.0 {
            Universal::new([self.delta, self.l, self.m1, self.offset]).ok()
        } else {
            None
        }
    }
}
