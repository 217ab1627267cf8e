//! Interval Taylor arithmetic: truncated power series in `t` with
//! outward-rounded interval coefficients, for validated integration.
//!
//! A [`Taylor`] of order `p` holds enclosures of the first `p + 1`
//! coefficients `y_j = y^(j)(0) / j!` of a function `y(t)`, for every
//! function of a family (all the points of a box of initial values and
//! parameters). Operations compute the coefficients of the result from
//! those of the operands by the standard recurrences (Moore 1966, ch. 11;
//! Griewank & Walther, "Evaluating Derivatives", 2nd ed., ch. 13; Jorba &
//! Zou 2005; the same as in VNODE-LP), each step outward rounded, so that
//! the result encloses the true coefficients at every point (see
//! `rec.rs` for the formulas, and [`Taylor`] for the rules at domain
//! edges and kinks).

mod ode;
mod rec;
mod tape;

use std::fmt;
use std::ops::{Add, Div, Index, Mul, Neg, Sub};

use crate::interval::Interval;
use crate::program::{Fn1, Fn2, Op, Program};

pub use ode::{ode_taylor, OdeTaylor};
use rec::{guarded, Args, Rest, Zero};
use tape::{binary_powering, fn1_rest, Tape};

/// The largest supported order of a series.
pub const MAX_ORDER: usize = 24;

/// Errors of the Taylor-coefficient functions.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum TaylorError {
    /// An order above [`MAX_ORDER`].
    #[error("Taylor order {order} is above the maximum {}", MAX_ORDER)]
    OrderTooLarge {
        /// The order asked for.
        order: usize,
    },
    /// A vector field with a number of components other than the state
    /// dimension.
    #[error("the vector field has {got} components for {expected} states")]
    FieldSize {
        /// The state dimension.
        expected: usize,
        /// The number of programs.
        got: usize,
    },
    /// A program compiled for more inputs than the states and constants.
    #[error("component {index} of the vector field reads {inputs} inputs, only {available} (states and constants) exist")]
    ProgramInputs {
        /// The component.
        index: usize,
        /// Its [`Program::n_inputs`].
        inputs: usize,
        /// States plus constants.
        available: usize,
    },
    /// A box of the wrong length.
    #[error("{what} has {got} intervals, {expected} expected")]
    BoxSize {
        /// `"the initial box"` or `"the constants"`.
        what: &'static str,
        /// The length expected.
        expected: usize,
        /// The length given.
        got: usize,
    },
}

/// A truncated power series `sum_j c_j t^j` with interval coefficients,
/// `j = 0..=order`: enclosures of the coefficients `y_j = y^(j)(0) / j!` of
/// every function `y(t)` of a family (all the points of a box of initial
/// values and parameters). Operations compute the coefficients of the
/// result by the standard recurrences (Moore 1966, ch. 11; Griewank &
/// Walther, "Evaluating Derivatives", 2nd ed., ch. 13; Jorba & Zou 2005; the
/// same as in VNODE-LP), outward rounded, so that the result encloses the
/// true coefficients at every point.
///
/// # Rules at the edges
///
/// * **Coefficient 0** of every operation is the [`Interval`] operation
///   itself, so [`Program::eval_taylor`](crate::Program::eval_taylor) agrees
///   at order 0 bit for bit with
///   [`Program::eval_interval`](crate::Program::eval_interval).
/// * **Domains**: a box entirely outside a function's domain (`ln` of
///   `[-2, -1]`) gives the empty interval at order 0 and then an **empty
///   series** (every coefficient [`Interval::EMPTY`]), as for intervals.
///   A box reaching outside the domain or onto a singularity (`ln` or
///   `sqrt` of an interval containing 0, a divisor containing 0, `x^n`
///   (`n < 0`) with a base containing 0, `x^c` (`c` not an integer) or
///   `pow` with a base that may be `<= 0`) gives
///   order 0 by [`Interval`]'s convention and the entire line
///   [`Interval::ENTIRE`] for the orders whose recurrence would divide by
///   an interval containing 0, or that are not defined: sound, and the
///   caller splits the box (`tan` over a pole: order 0 is the entire line,
///   the others unbounded, e.g. `[1, inf]` for the slope of `tan(x0 + t)`).
///   No other coefficient is ever empty (an empty one is widened to the
///   entire line).
/// * **Non-smooth functions** (`abs`, `sign`, `min`, `max`, and `atan2` on
///   its branch cut `x <= 0, y = 0`): when coefficient 0 of the argument
///   stays on one side of the kink, the series of that branch (`abs(x) =
///   +-x`, `sign` constant, `min`/`max` the operand that is smaller/larger
///   on the whole box); when it may touch the kink, coefficients `>= 1`
///   are the entire line.
/// * **Orders**: at most [`MAX_ORDER`]. Binary operations of series of
///   different orders give the smaller order (the higher coefficients of
///   the shorter one are unknown).
///
/// # Cost
///
/// A product or an elementary function costs `O(k)` interval operations
/// for coefficient `k`, so `O(p^2)` for a series of order `p`; sums,
/// differences and products by constants `O(p)`.
///
/// # Example
///
/// ```
/// use selftrig_expr::{Interval, Taylor};
///
/// // exp(t) = 1 + t + t^2/2 + t^3/6 + ...
/// let e = Taylor::variable(Interval::point(0.0), 3).exp();
/// assert!(e[3].contains(1.0 / 6.0) && e[3].width() < 1e-15);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Taylor {
    c: Vec<Interval>,
}

fn check_order(order: usize) {
    assert!(order <= MAX_ORDER, "Taylor order {order} is above the maximum {MAX_ORDER}");
}

impl Taylor {
    /// The series with coefficients `coeffs` (order `coeffs.len() - 1`).
    ///
    /// # Panics
    ///
    /// If `coeffs` is empty or longer than `MAX_ORDER + 1`.
    pub fn new(coeffs: Vec<Interval>) -> Taylor {
        assert!(!coeffs.is_empty(), "a Taylor series needs a coefficient");
        check_order(coeffs.len() - 1);
        Taylor { c: coeffs }
    }

    /// The constant `c` as a series of order `order`.
    ///
    /// # Panics
    ///
    /// If `order > MAX_ORDER` (as do the other constructors).
    pub fn constant(c: Interval, order: usize) -> Taylor {
        Taylor::affine(c, Interval::point(0.0), order)
    }

    /// The independent variable shifted by `x0`: `x0 + t`.
    pub fn variable(x0: Interval, order: usize) -> Taylor {
        Taylor::affine(x0, Interval::point(1.0), order)
    }

    /// `x0 + v t`.
    pub fn affine(x0: Interval, v: Interval, order: usize) -> Taylor {
        check_order(order);
        let mut c = vec![Interval::point(0.0); order + 1];
        c[0] = x0;
        if order >= 1 {
            c[1] = v;
        }
        Taylor { c }
    }

    /// The order (number of coefficients minus one).
    pub fn order(&self) -> usize {
        self.c.len() - 1
    }

    /// The coefficients, `coeffs()[j]` that of `t^j`.
    pub fn coeffs(&self) -> &[Interval] {
        &self.c
    }

    /// The polynomial `sum_j c_j t^j` on the interval `t` (Horner's scheme):
    /// with a remainder term added, an enclosure of the function on `t`.
    pub fn eval_polynomial(&self, t: Interval) -> Interval {
        let mut acc = self.c[self.order()];
        for &c in self.c.iter().rev().skip(1) {
            acc = acc * t + c;
        }
        acc
    }

    /// `x^2`.
    pub fn sqr(&self) -> Taylor {
        self.unary(Op::Sqr, Rest::Sqr)
    }

    /// `x^n` for an integer `n`: for `n > 0` by binary powering of the
    /// series (no division by `x_0`, so bases containing 0 are fine), for
    /// `n < 0` by the power recurrence (the entire line beyond order 0 where
    /// `x_0` contains 0).
    pub fn powi(&self, n: i32) -> Taylor {
        let zero = Zero::Unary(Op::Powi(n), Interval::EMPTY);
        if n <= 0 {
            let rest = if n == 0 { Rest::Zero } else { Rest::PowNeg(n) };
            return series(zero, rest, self, self, self);
        }
        let m = binary_powering(self.clone(), n.unsigned_abs(), |p, q| match q {
            None => p.sqr(),
            Some(q) => p * q,
        });
        series(zero, Rest::CopyM, self, self, &m)
    }

    /// `1 / x`.
    pub fn recip(&self) -> Taylor {
        series(Zero::Unary(Op::Recip, Interval::EMPTY), Rest::Recip, self, self, self)
    }

    /// `x^c` for a constant `c` (an enclosure of the exponent), like
    /// [`Interval::pow`] at order 0.
    pub fn pow_const(&self, c: Interval) -> Taylor {
        series(Zero::Unary(Op::PowConst(c.mid()), c), Rest::PowConst(c), self, self, self)
    }

    /// `x^y = exp(y ln x)`, like [`Interval::pow`] at order 0.
    pub fn pow(&self, y: &Taylor) -> Taylor {
        let m = y * &self.ln();
        series(Zero::Fun2(Fn2::Pow), Rest::Pow, self, y, &m)
    }

    /// `atan2(self, x)` (`self` the ordinate).
    pub fn atan2(&self, x: &Taylor) -> Taylor {
        self.binary(Fn2::Atan2, Rest::Atan2, x)
    }

    /// Pointwise minimum.
    pub fn min(&self, other: &Taylor) -> Taylor {
        self.binary(Fn2::Min, Rest::Min, other)
    }

    /// Pointwise maximum.
    pub fn max(&self, other: &Taylor) -> Taylor {
        self.binary(Fn2::Max, Rest::Max, other)
    }

    /// `sin x` and `cos x`, computed together.
    pub fn sin_cos(&self) -> (Taylor, Taylor) {
        series_aux(Zero::Unary(Op::Fun1(Fn1::Sin), Interval::EMPTY), Rest::Sin, self, self, self)
    }

    /// `sinh x` and `cosh x`, computed together.
    pub fn sinh_cosh(&self) -> (Taylor, Taylor) {
        series_aux(Zero::Unary(Op::Fun1(Fn1::Sinh), Interval::EMPTY), Rest::Sinh, self, self, self)
    }

    fn unary(&self, op: Op, rest: Rest) -> Taylor {
        series(Zero::Unary(op, Interval::EMPTY), rest, self, self, self)
    }

    pub(crate) fn fn1(&self, f: Fn1) -> Taylor {
        self.unary(Op::Fun1(f), fn1_rest(f))
    }

    fn binary(&self, f: Fn2, rest: Rest, other: &Taylor) -> Taylor {
        series(Zero::Fun2(f), rest, self, other, self)
    }

    fn arith(&self, op: Op, rest: Rest, other: &Taylor) -> Taylor {
        series(Zero::Arith(op), rest, self, other, self)
    }
}

macro_rules! elementary {
    ($($name:ident $f:ident $doc:literal),*) => {
        impl Taylor {$(
            #[doc = $doc]
            pub fn $name(&self) -> Taylor {
                self.fn1(Fn1::$f)
            }
        )*}
    };
}

elementary!(
    exp Exp "`exp x`.",
    ln Ln "Natural logarithm.",
    log10 Log10 "Base-10 logarithm.",
    sin Sin "`sin x` (its recurrence carries `cos x` along).",
    cos Cos "`cos x` (its recurrence carries `sin x` along).",
    tan Tan "`tan x`.",
    asin Asin "`asin x`.",
    acos Acos "`acos x`.",
    atan Atan "`atan x`.",
    sinh Sinh "`sinh x`.",
    cosh Cosh "`cosh x`.",
    tanh Tanh "`tanh x`.",
    abs Abs "`|x|` (the entire line beyond order 0 where `x_0` contains 0).",
    sign Sign "`sign x` (the entire line beyond order 0 where `x_0` contains 0)."
);

impl Taylor {
    /// `sqrt x`.
    pub fn sqrt(&self) -> Taylor {
        self.unary(Op::Sqrt, Rest::Sqrt)
    }
}

/// The series of one operation on operands `a`, `b` and helper `m`, of the
/// smallest of their orders.
fn series(zero: Zero, rest: Rest, a: &Taylor, b: &Taylor, m: &Taylor) -> Taylor {
    series_aux(zero, rest, a, b, m).0
}

/// [`series`] and the auxiliary series of the recurrence (`cos` for `sin`).
fn series_aux(zero: Zero, rest: Rest, a: &Taylor, b: &Taylor, m: &Taylor) -> (Taylor, Taylor) {
    let n = a.c.len().min(b.c.len()).min(m.c.len());
    let mut y = Vec::with_capacity(n);
    let mut w = Vec::with_capacity(n);
    y.push(zero.eval(a.c[0], b.c[0]));
    w.push(rest.aux0(a.c[0], b.c[0], y[0]));
    for k in 1..n {
        let args = Args { a: &a.c, b: &b.c, m: &m.c, y: &y, w: &w };
        let (yk, wk) = guarded(rest, &args, k);
        y.push(yk);
        w.push(wk);
    }
    (Taylor { c: y }, Taylor { c: w })
}

impl Index<usize> for Taylor {
    type Output = Interval;
    /// Coefficient `j`.
    fn index(&self, j: usize) -> &Interval {
        &self.c[j]
    }
}

impl fmt::Display for Taylor {
    /// `[lo, hi] + [lo, hi] t + [lo, hi] t^2 + ...`
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (j, c) in self.c.iter().enumerate() {
            match j {
                0 => fmt::Display::fmt(c, f)?,
                1 => write!(f, " + {c} t")?,
                _ => write!(f, " + {c} t^{j}")?,
            }
        }
        Ok(())
    }
}

impl Neg for &Taylor {
    type Output = Taylor;
    fn neg(self) -> Taylor {
        self.unary(Op::Neg, Rest::Neg)
    }
}

impl Neg for Taylor {
    type Output = Taylor;
    fn neg(self) -> Taylor {
        -&self
    }
}

macro_rules! taylor_ops {
    ($($tr:ident $method:ident $op:ident $rest:ident),*) => {$(
        impl $tr<&Taylor> for &Taylor {
            type Output = Taylor;
            /// The truncated operation (of the smaller order).
            fn $method(self, rhs: &Taylor) -> Taylor {
                self.arith(Op::$op, Rest::$rest, rhs)
            }
        }
        impl $tr<Taylor> for Taylor {
            type Output = Taylor;
            /// The truncated operation (of the smaller order).
            fn $method(self, rhs: Taylor) -> Taylor {
                $tr::$method(&self, &rhs)
            }
        }
    )*};
}
taylor_ops!(Add add Add Add, Sub sub Sub Sub, Mul mul Mul Mul, Div div Div Div);

/// A reusable evaluator of the Taylor series of one or several programs
/// over the same inputs (the workspace behind
/// [`Program::eval_taylor`](crate::Program::eval_taylor), which builds one
/// per call): the tape is rewritten once, the coefficient storage is reused,
/// and an evaluation allocates nothing beyond growing the outputs.
#[derive(Clone, Debug)]
pub struct TaylorProgram {
    tape: Tape,
    n_inputs: usize,
    n_outputs: usize,
    store: Vec<Interval>,
}

impl TaylorProgram {
    /// The evaluator of `programs` (output `k` is `programs[k]`).
    pub fn new(programs: &[Program]) -> TaylorProgram {
        let n_inputs = programs.iter().map(Program::n_inputs).max().unwrap_or(0);
        TaylorProgram { tape: Tape::new(programs, n_inputs, &[]), n_inputs, n_outputs: programs.len(), store: Vec::new() }
    }

    /// Minimum length of the input slices.
    pub fn n_inputs(&self) -> usize {
        self.n_inputs
    }

    /// Evaluates every program on the series `x` (`x[i]` the series of
    /// input `i`) into `out[k]`, of order `min(order, MAX_ORDER)` and at most
    /// the order of every input the programs read. Coefficient 0 of `out[k]`
    /// is `programs[k].eval_interval` on coefficient 0 of the inputs, bit for
    /// bit. Returns the order.
    ///
    /// # Panics
    ///
    /// If `x` is shorter than [`n_inputs`](TaylorProgram::n_inputs) or
    /// `out` shorter than the number of programs.
    pub fn eval_into(&mut self, x: &[Taylor], order: usize, out: &mut [Taylor]) -> usize {
        assert!(
            x.len() >= self.n_inputs && out.len() >= self.n_outputs,
            "TaylorProgram::eval_into: {} inputs and {} outputs given, {} and {} expected",
            x.len(),
            out.len(),
            self.n_inputs,
            self.n_outputs
        );
        let tape = &self.tape;
        let used = tape.used_inputs();
        let order = used.iter().map(|&i| x[i].order()).fold(order.min(MAX_ORDER), usize::min);
        let stride = order + 1;
        self.store.clear();
        self.store.resize(tape.n_slots() * stride, Interval::point(0.0));
        for &i in used {
            self.store[i * stride..][..stride].copy_from_slice(&x[i].c[..stride]);
        }
        tape.init_consts(&mut self.store, stride);
        for k in 0..=order {
            tape.sweep(&mut self.store, stride, k);
        }
        for (p, o) in out.iter_mut().take(self.n_outputs).enumerate() {
            o.c.clear();
            o.c.extend_from_slice(&self.store[tape.output(p) * stride..][..stride]);
        }
        order
    }
}

impl Program {
    /// The Taylor series of the expression when the inputs are the series
    /// `x` (`x[i]` for `vars[i]`), of order `min(order, MAX_ORDER)` and at
    /// most the order of every input the expression reads (see
    /// [`Taylor`] for the rules on domains and kinks).
    ///
    /// The same tape as [`eval_interval`](Program::eval_interval): every
    /// instruction, with the same enclosures of the constants, so that
    /// coefficient 0 is exactly `eval_interval` of the inputs' coefficients
    /// 0, bit for bit. Builds a [`TaylorProgram`] per call; keep one for
    /// repeated evaluations.
    ///
    /// ```
    /// use selftrig_expr::{compile, Interval, Taylor};
    ///
    /// let f = compile("x*x + 1", &["x"]).unwrap();
    /// // f(2 + t) = 5 + 4 t + t^2
    /// let y = f.eval_taylor(&[Taylor::variable(Interval::point(2.0), 3)], 3);
    /// assert_eq!(y[0], f.eval_interval(&[Interval::point(2.0)]));
    /// assert!(y[0].contains(5.0) && y[1].contains(4.0) && y[2].contains(1.0));
    /// assert_eq!(y[3], Interval::point(0.0));
    /// ```
    ///
    /// # Panics
    ///
    /// If `x.len()` is smaller than [`n_inputs`](Program::n_inputs).
    pub fn eval_taylor(&self, x: &[Taylor], order: usize) -> Taylor {
        let mut out = [Taylor::constant(Interval::EMPTY, 0)];
        TaylorProgram::new(std::slice::from_ref(self)).eval_into(x, order, &mut out);
        let [y] = out;
        y
    }
}
