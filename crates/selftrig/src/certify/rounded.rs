//! The samplers' formulas ([`selftrig_sampler::formula`]) in outward-rounded interval
//! arithmetic: [`Rounded`], an [`Interval`] that implements [`Arith`].

use core::ops::{Add, Div, Mul};

use selftrig_expr::Interval;
use selftrig_sampler::Arith;

/// An interval as the samplers' formulas compute with it: every operation is
/// [`Interval`]'s, rounded outward, so the result encloses the formula's exact value over the
/// box of its arguments.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rounded(pub Interval);

impl Add for Rounded {
    type Output = Rounded;
    fn add(self, rhs: Rounded) -> Rounded {
        Rounded(self.0 + rhs.0)
    }
}

impl Mul for Rounded {
    type Output = Rounded;
    fn mul(self, rhs: Rounded) -> Rounded {
        Rounded(self.0 * rhs.0)
    }
}

impl Div for Rounded {
    type Output = Rounded;
    fn div(self, rhs: Rounded) -> Rounded {
        Rounded(self.0 / rhs.0)
    }
}

impl Arith for Rounded {
    fn constant(x: f64) -> Rounded {
        Rounded(Interval::point(x))
    }

    /// `ln` of the enclosure of `1 + x`.
    fn ln_1p(self) -> Rounded {
        Rounded((Interval::point(1.0) + self.0).ln())
    }

    /// The quotient's enclosure (not a product with `1/rate`, as `f64` computes it).
    fn div_rate(self, rate: Rounded) -> Rounded {
        self / rate
    }

    fn sqr(self) -> Rounded {
        Rounded(self.0.sqr())
    }

    fn powf(self, p: Rounded) -> Rounded {
        Rounded(self.0.pow(p.0))
    }
}

/// The point interval `[x, x]`.
pub fn pt(x: f64) -> Rounded {
    Rounded(Interval::point(x))
}
