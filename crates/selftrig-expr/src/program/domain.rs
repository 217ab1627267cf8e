//! Where a compiled expression is undefined on a box: the domains of its
//! functions checked on the interval tape, without the clipping of
//! [`Program::eval_interval`].
//!
//! The interval functions evaluate on the part of their argument inside
//! their domain (`sqrt([-1, 4]) = [0, 2]`), which is the right enclosure of
//! the values the expression takes where it is defined, but says nothing of
//! the points where point evaluation gives NaN. [`Program::undefined_on`]
//! runs the same tape walk with a [`Watch`] that stops at the first
//! instruction whose argument interval leaves its function's domain or
//! reaches a pole, and names it.

use std::fmt;

use super::{Fn1, Fn2, Op, Program, Watch};
use crate::interval::Interval;

/// Why an instruction may be undefined or unbounded on a box.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum UndefinedKind {
    /// The argument can be negative where the function has no real value
    /// (NaN): `sqrt`, `ln`, `log10`, a power with a non-integer exponent.
    Negative,
    /// The argument can be 0 where the function has a pole (an infinite
    /// value, or NaN for `0/0`): division, `x^-1` and other negative powers,
    /// `ln` and `log10`.
    Zero,
    /// The argument can leave `[-1, 1]`: `asin`, `acos` (NaN there).
    OutsideUnit,
    /// The argument of `tan` can reach a pole `pi/2 + k pi`.
    TanPole,
    /// The value can exceed the range of `f64` although the box is bounded
    /// (checked only on bounded boxes).
    Overflow,
    /// A constant sub-expression (folded when compiling) is not a finite
    /// number, such as `sqrt(-1)` or `1/0`: undefined on every box.
    Constant,
}

impl UndefinedKind {
    /// Whether interval evaluation clips the argument to the domain
    /// ([`Negative`](UndefinedKind::Negative),
    /// [`OutsideUnit`](UndefinedKind::OutsideUnit)): its result then
    /// encloses the values at the points where the expression is defined
    /// only. Poles and overflows give unbounded enclosures (still
    /// enclosures, of no use to a proof), non-finite constants unbounded or
    /// empty ones.
    pub fn clips(self) -> bool {
        matches!(self, UndefinedKind::Negative | UndefinedKind::OutsideUnit)
    }
}

/// The first instruction of a [`Program`] that may be undefined on a box:
/// the function, its argument's interval and why. From
/// [`Program::undefined_on`] and [`first_undefined`].
///
/// ```
/// use selftrig_expr::{compile, Interval, UndefinedKind};
///
/// let p = compile("y + sqrt(x)", &["x", "y"]).unwrap();
/// assert_eq!(p.undefined_on(&[Interval::new(0.0, 4.0), Interval::new(-1.0, 1.0)]), None);
/// let u = p.undefined_on(&[Interval::new(-0.5, 1.0), Interval::new(-1.0, 1.0)]).unwrap();
/// assert_eq!((u.function.as_str(), u.kind), ("sqrt", UndefinedKind::Negative));
/// assert_eq!(u.to_string(), "sqrt of [-0.5, 1]: the argument can be negative");
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Undefined {
    /// The function as written: `sqrt`, `ln`, `log10`, `asin`, `acos`,
    /// `tan`, `x^1.5` (a constant exponent, printed; `x^0.5` compiles to
    /// `sqrt` and is named so, `x^-1` is `x^-1`), `x^y` (a variable
    /// exponent, `x^y` or `pow(x, y)`), `division`; for an overflow the
    /// operation (`exp`, `multiplication`, ...); `constant` for a
    /// non-finite constant.
    pub function: String,
    /// The interval of the argument: the divisor of a division, the base of
    /// a power; the result's enclosure for
    /// [`Overflow`](UndefinedKind::Overflow) and
    /// [`Constant`](UndefinedKind::Constant).
    pub argument: Interval,
    /// The exponent's interval of `x^y` with a variable exponent.
    pub exponent: Option<Interval>,
    /// Why.
    pub kind: UndefinedKind,
    /// Index of the instruction on the program's interval tape (for
    /// diagnostics; see [`Program::n_instructions`]).
    pub instruction: usize,
}

impl fmt::Display for Undefined {
    /// For example `sqrt of [-0.5, 1]: the argument can be negative`,
    /// `division by [-1, 2]: the divisor can be 0`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (name, arg) = (&self.function, self.argument);
        let noun = if name.starts_with("x^") { "base" } else { "argument" };
        match self.kind {
            UndefinedKind::Overflow => return write!(f, "{name} can overflow: its enclosure is {arg}"),
            UndefinedKind::Constant => return write!(f, "a constant sub-expression is not a finite number (it is {arg})"),
            UndefinedKind::Zero if name == "division" => return write!(f, "division by {arg}: the divisor can be 0"),
            _ => {}
        }
        match self.exponent {
            Some(e) => write!(f, "{name} of base {arg} and exponent {e}: ")?,
            None => write!(f, "{name} of {arg}: ")?,
        }
        match self.kind {
            UndefinedKind::Negative => write!(f, "the {noun} can be negative"),
            UndefinedKind::Zero => write!(f, "the {noun} can be 0"),
            UndefinedKind::OutsideUnit => f.write_str("the argument can leave [-1, 1]"),
            UndefinedKind::TanPole => f.write_str("the argument can reach a pole pi/2 + k*pi"),
            UndefinedKind::Overflow | UndefinedKind::Constant => unreachable!("written above"),
        }
    }
}

impl Program {
    /// The first instruction whose argument interval, on the box `x`, leaves
    /// its function's domain or reaches a pole; `None` if the expression is
    /// defined and finite at every point of the box.
    ///
    /// The same tape walk as [`eval_interval`](Program::eval_interval), but
    /// stopping where it would clip or become unbounded: `sqrt` of an
    /// interval with `lo < 0`; `ln`, `log10` with `lo <= 0`; `asin`, `acos`
    /// beyond `[-1, 1]`; a power with a non-integer (or non-point) exponent
    /// of a base that can be negative, or with an exponent that can be
    /// negative of a base that can be 0 (negative integer powers and
    /// reciprocals included); division by an interval containing 0; `tan`
    /// over an interval that may contain a pole; and, when every input the
    /// expression reads is bounded, an intermediate value whose enclosure is
    /// not (an overflow). A constant sub-expression that is not finite
    /// (`sqrt(-1)`, `1/0`) is reported on every box.
    ///
    /// When it returns `None` on a bounded box, point evaluation at every
    /// point of the box gives a finite number (every intermediate value lies
    /// in a bounded enclosure of the instruction's own domain), under the
    /// same assumption on `libm` as [`Interval`]'s enclosures.
    ///
    /// ```
    /// use selftrig_expr::{compile, Interval, UndefinedKind};
    ///
    /// let p = compile("x^1.5 + 1/y", &["x", "y"]).unwrap();
    /// let (x, y) = (Interval::new(-1.0, 0.5), Interval::new(1.0, 2.0));
    /// let u = p.undefined_on(&[x, y]).unwrap();
    /// assert_eq!((u.function.as_str(), u.kind), ("x^1.5", UndefinedKind::Negative));
    /// assert_eq!(u.to_string(), "x^1.5 of [-1, 0.5]: the base can be negative");
    /// let u = p.undefined_on(&[Interval::new(0.0, 0.5), Interval::new(-1.0, 2.0)]).unwrap();
    /// assert_eq!(u.to_string(), "division by [-1, 2]: the divisor can be 0");
    /// assert_eq!(p.undefined_on(&[Interval::new(0.0, 0.5), y]), None);
    /// ```
    ///
    /// # Panics
    ///
    /// If `x.len()` is smaller than [`n_inputs`](Program::n_inputs).
    pub fn undefined_on(&self, x: &[Interval]) -> Option<Undefined> {
        assert!(x.len() >= self.n_inputs, "Program::undefined_on: {} inputs given, {} expected", x.len(), self.n_inputs);
        if let Some(u) = self.non_finite_constant() {
            return Some(u);
        }
        let bounded = self.used.iter().all(|&i| x[i].lo.is_finite() && x[i].hi.is_finite());
        self.walk_interval(x, &mut Domains { bounded }).err().map(Site::into_undefined)
    }

    /// The first instruction carrying a constant that is not a finite number
    /// (its `f64` value or its enclosure).
    fn non_finite_constant(&self) -> Option<Undefined> {
        let mut consts = self.iconsts.iter();
        for (at, &op) in self.ops.iter().enumerate() {
            let Some(c) = constant_of(op) else { continue };
            let e = *consts.next().expect("interval constant table out of sync");
            if !(c.is_finite() && e.lo.is_finite() && e.hi.is_finite()) {
                let argument = if e.is_empty() { Interval::EMPTY } else { e.hull(Interval::point(c)) };
                let kind = UndefinedKind::Constant;
                return Some(Undefined { function: "constant".into(), argument, exponent: None, kind, instruction: at });
            }
        }
        None
    }
}

/// The first program of `programs` that may be undefined on the box `x`
/// (see [`Program::undefined_on`]), with its index: for the components of
/// a vector field.
///
/// ```
/// use selftrig_expr::{compile, first_undefined, Interval};
///
/// let f = ["x2", "ln(x1)"].map(|s| compile(s, &["x1", "x2"]).unwrap());
/// let (k, u) = first_undefined(&f, &[Interval::new(0.0, 1.0), Interval::new(-1.0, 1.0)]).unwrap();
/// assert_eq!((k, u.to_string().as_str()), (1, "ln of [0, 1]: the argument can be 0"));
/// ```
///
/// # Panics
///
/// If `x` is shorter than a program's [`n_inputs`](Program::n_inputs).
pub fn first_undefined(programs: &[Program], x: &[Interval]) -> Option<(usize, Undefined)> {
    programs.iter().enumerate().find_map(|(k, p)| p.undefined_on(x).map(|u| (k, u)))
}

/// The `f64` constant of an instruction that consumes an interval constant.
fn constant_of(op: Op) -> Option<f64> {
    match op {
        Op::LoadConst(c)
        | Op::PushConst(c)
        | Op::AddConst(c)
        | Op::SubConst(c)
        | Op::RSubConst(c)
        | Op::MulConst(c)
        | Op::DivConst(c)
        | Op::RDivConst(c)
        | Op::PowConst(c) => Some(c),
        _ => None,
    }
}

/// Where the checked walk stopped (cheap to return; named afterwards).
#[derive(Clone, Copy, Debug)]
struct Site {
    at: usize,
    op: Op,
    argument: Interval,
    exponent: Option<Interval>,
    kind: UndefinedKind,
}

impl Site {
    fn into_undefined(self) -> Undefined {
        Undefined { function: op_name(self.op), argument: self.argument, exponent: self.exponent, kind: self.kind, instruction: self.at }
    }
}

/// The [`Watch`] of [`Program::undefined_on`]; overflows are checked on
/// bounded boxes only.
struct Domains {
    bounded: bool,
}

impl Watch for Domains {
    type Stop = Site;

    fn unary(&mut self, at: usize, op: Op, x: Interval, c: Interval) -> Result<(), Site> {
        match unary_kind(op, x, c) {
            Some(kind) => Err(Site { at, op, argument: x, exponent: None, kind }),
            None => Ok(()),
        }
    }

    fn binary(&mut self, at: usize, op: Op, a: Interval, b: Interval) -> Result<(), Site> {
        let (argument, exponent) = match op {
            Op::Fun2(Fn2::Pow) | Op::Fun2Rev(Fn2::Pow) => (a, Some(b)),
            _ => (b, None),
        };
        match binary_kind(op, a, b) {
            Some(kind) => Err(Site { at, op, argument, exponent, kind }),
            None => Ok(()),
        }
    }

    fn result(&mut self, at: usize, op: Op, r: Interval) -> Result<(), Site> {
        if self.bounded && !(r.lo.is_finite() && r.hi.is_finite()) {
            let kind = UndefinedKind::Overflow;
            return Err(Site { at, op, argument: r, exponent: None, kind });
        }
        Ok(())
    }
}

/// Why the unary instruction `op` may be undefined on `x` (`c`: the
/// exponent of `PowConst`).
fn unary_kind(op: Op, x: Interval, c: Interval) -> Option<UndefinedKind> {
    if x.is_empty() {
        return None;
    }
    match op {
        Op::Sqrt => (x.lo < 0.0).then_some(UndefinedKind::Negative),
        Op::Fun1(Fn1::Ln | Fn1::Log10) if x.lo < 0.0 => Some(UndefinedKind::Negative),
        Op::Fun1(Fn1::Ln | Fn1::Log10) => (x.lo == 0.0).then_some(UndefinedKind::Zero),
        Op::Fun1(Fn1::Asin | Fn1::Acos) => (x.lo < -1.0 || x.hi > 1.0).then_some(UndefinedKind::OutsideUnit),
        Op::Fun1(Fn1::Tan) => x.may_contain_tan_pole().then_some(UndefinedKind::TanPole),
        Op::Recip => x.contains(0.0).then_some(UndefinedKind::Zero),
        Op::Powi(n) => (n < 0 && x.contains(0.0)).then_some(UndefinedKind::Zero),
        Op::PowConst(_) => pow_kind(x, c),
        _ => None,
    }
}

/// Why the binary instruction `op` may be undefined on `a` and `b`.
fn binary_kind(op: Op, a: Interval, b: Interval) -> Option<UndefinedKind> {
    if a.is_empty() || b.is_empty() {
        return None;
    }
    match op {
        Op::Div | Op::DivVar(_) | Op::RDivVar(_) | Op::DivConst(_) | Op::RDivConst(_) => b.contains(0.0).then_some(UndefinedKind::Zero),
        Op::Fun2(Fn2::Pow) | Op::Fun2Rev(Fn2::Pow) => pow_kind(a, b),
        _ => None,
    }
}

/// `base^y` (`f64::powf`): NaN for a negative base unless `y` is an
/// integer, a pole at 0 for a negative exponent.
fn pow_kind(base: Interval, y: Interval) -> Option<UndefinedKind> {
    if base.is_empty() || y.is_empty() {
        return None;
    }
    let integer = y.is_point() && y.lo.fract() == 0.0;
    if !integer && base.lo < 0.0 {
        return Some(UndefinedKind::Negative);
    }
    (y.lo < 0.0 && base.contains(0.0)).then_some(UndefinedKind::Zero)
}

/// The function of an instruction, as written.
fn op_name(op: Op) -> String {
    let name = match op {
        Op::Sqrt => "sqrt",
        Op::Recip => "x^-1",
        Op::Powi(n) => return format!("x^{n}"),
        Op::PowConst(c) => return format!("x^{c}"),
        Op::Sqr => "x^2",
        Op::Cube => "x^3",
        Op::Neg => "negation",
        Op::Fun1(f) => fn1_name(f),
        Op::Fun2(f) | Op::Fun2Rev(f) => match f {
            Fn2::Pow => "x^y",
            Fn2::Min => "min",
            Fn2::Max => "max",
            Fn2::Atan2 => "atan2",
        },
        Op::Add | Op::AddVar(_) | Op::AddConst(_) => "addition",
        Op::Sub | Op::SubVar(_) | Op::RSubVar(_) | Op::SubConst(_) | Op::RSubConst(_) => "subtraction",
        Op::Mul | Op::MulVar(_) | Op::MulConst(_) => "multiplication",
        Op::Div | Op::DivVar(_) | Op::RDivVar(_) | Op::DivConst(_) | Op::RDivConst(_) => "division",
        Op::LoadVar(_) | Op::PushVar(_) => "input",
        Op::LoadConst(_) | Op::PushConst(_) => "constant",
    };
    name.to_string()
}

fn fn1_name(f: Fn1) -> &'static str {
    match f {
        Fn1::Sin => "sin",
        Fn1::Cos => "cos",
        Fn1::Tan => "tan",
        Fn1::Asin => "asin",
        Fn1::Acos => "acos",
        Fn1::Atan => "atan",
        Fn1::Sinh => "sinh",
        Fn1::Cosh => "cosh",
        Fn1::Tanh => "tanh",
        Fn1::Exp => "exp",
        Fn1::Ln => "ln",
        Fn1::Log10 => "log10",
        Fn1::Abs => "abs",
        Fn1::Sign => "sign",
    }
}
