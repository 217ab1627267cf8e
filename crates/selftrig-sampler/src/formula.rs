//! The samplers' formulas written once, generic over the arithmetic they are evaluated in.
//!
//! [`Arith`] is the little a formula needs: `+`, `*`, `/`, `ln(1 + x)`, a division by a rate,
//! a square and a power. It is implemented here for `f64` (the samplers the simulator runs,
//! through [`libm`]); the `selftrig` crate implements it for its outward-rounded intervals
//! (the proofs of `certify`) and for expression text (the scenario files of `reproduce`). The
//! f64 samplers ([`Universal`](crate::Universal), [`Lebesgue`](crate::Lebesgue),
//! [`functional_interval`](crate::functional_interval), [`Homogeneous`](crate::Homogeneous),
//! [`IssGronwall`](crate::IssGronwall)) validate their constants and call these functions.
//!
//! Each implementation keeps the arithmetic its callers have always used: `f64` computes
//! `ln(1 + x)` as `log1p(x)` and divides by a rate as a product with `1/rate` (so the intervals
//! the simulator computes stay bit for bit what they were); the intervals compute `ln(1 + x)`
//! as the logarithm of the enclosure of `1 + x` and divide.

use core::ops::{Add, Div, Mul};

/// The arithmetic of the samplers' formulas. Every operation must enclose the exact one (for
/// intervals: round outward), or be the exact one rounded (for `f64`).
pub trait Arith: Clone + Add<Output = Self> + Mul<Output = Self> + Div<Output = Self> {
    /// The constant `x`.
    fn constant(x: f64) -> Self;
    /// `ln(1 + self)`.
    fn ln_1p(self) -> Self;
    /// `self / rate`, for a rate such as `nu1` or `L` (`f64`: `self * (1 / rate)`).
    fn div_rate(self, rate: Self) -> Self;
    /// `self^2`.
    fn sqr(self) -> Self;
    /// `self^p`, `self >= 0`.
    fn powf(self, p: Self) -> Self;
}

impl Arith for f64 {
    #[inline]
    fn constant(x: f64) -> f64 {
        x
    }

    #[inline]
    fn ln_1p(self) -> f64 {
        libm::log1p(self)
    }

    #[inline]
    fn div_rate(self, rate: f64) -> f64 {
        self * (1.0 / rate)
    }

    #[inline]
    fn sqr(self) -> f64 {
        self * self
    }

    #[inline]
    fn powf(self, p: f64) -> f64 {
        libm::pow(self, p)
    }
}

/// Theorems 2 and 3, (14) and (16): `h = (1/nu1) ln(1 + nu0/den)` with `den = nu2(r) + nu3(r)`
/// (for Theorem 1's (9), `den = nu2 r + nu3`: [`universal`]).
#[inline]
pub fn hold<T: Arith>(nu0: T, nu1: T, den: T) -> T {
    (nu0 / den).ln_1p().div_rate(nu1)
}

/// Theorem 1, (9): `h(r) = (1/nu1) ln(1 + nu0/(nu2 r + nu3))`, `r = |x_k|`. It is also
/// Proposition 1's (7), `(1/L) ln(1 + delta/(M1 r + M2 wbar))`, with
/// `nu = (delta, L, M1, M2 wbar)`, and (10)-(12) at `r = M1 |x_0| + M2 wbar`, the ultimate
/// bound `b` and `0`.
#[inline]
pub fn universal<T: Arith>(nu: [T; 4], r: T) -> T {
    let [nu0, nu1, nu2, nu3] = nu;
    hold(nu0, nu1, nu2 * r + nu3)
}

/// Theorems 2 and 3, (14) and (16), for coefficients already evaluated at `r = |x_k|`:
/// `h = (1/nu1) ln(1 + nu0/(nu2 + nu3))`.
#[inline]
pub fn functional<T: Arith>(nu: [T; 4]) -> T {
    let [nu0, nu1, nu2, nu3] = nu;
    hold(nu0, nu1, nu2 + nu3)
}

/// Anta & Tabuada 2010 (Section 6's comparison): `h(r) = tau_star (1 + r^2)^exponent`, with
/// `exponent = -alpha/2`.
#[inline]
pub fn homogeneous<T: Arith>(tau_star: T, exponent: T, r: T) -> T {
    tau_star * (T::constant(1.0) + r.sqr()).powf(exponent)
}

/// Tiberi & Johansson 2013 (Section 6's comparison, reconstructed):
/// `h = (1/L) ln(1 + L c r / ((1 + c)(fn_norm + W)))`, `fn_norm = |f_n(x_k, kappa(x_k))|`.
#[inline]
pub fn iss_gronwall<T: Arith>([l, c, w]: [T; 3], r: T, fn_norm: T) -> T {
    let den = (T::constant(1.0) + c.clone()) * (fn_norm + w);
    (l.clone() * c * r / den).ln_1p() / l
}
