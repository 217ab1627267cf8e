//! Expression trees: printing, simplification and symbolic differentiation.

use std::fmt;

/// Binary operators.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BinOp {
    /// `a + b`
    Add,
    /// `a - b`
    Sub,
    /// `a * b`
    Mul,
    /// `a / b`
    Div,
    /// `a ^ b` (also written `a ** b` or `pow(a, b)`); `f64::powf` semantics
    /// for non-integer exponents.
    Pow,
}

impl BinOp {
    /// The operator symbol as printed.
    pub fn symbol(self) -> &'static str {
        match self {
            BinOp::Add => "+",
            BinOp::Sub => "-",
            BinOp::Mul => "*",
            BinOp::Div => "/",
            BinOp::Pow => "^",
        }
    }
}

/// Built-in functions.
///
/// `log` is accepted as an alias of `ln`, and `pow(a, b)` is parsed as
/// `a ^ b`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Func {
    /// `sin(x)`
    Sin,
    /// `cos(x)`
    Cos,
    /// `tan(x)`
    Tan,
    /// `asin(x)`
    Asin,
    /// `acos(x)`
    Acos,
    /// `atan(x)`
    Atan,
    /// `sinh(x)`
    Sinh,
    /// `cosh(x)`
    Cosh,
    /// `tanh(x)`
    Tanh,
    /// `exp(x)`
    Exp,
    /// `ln(x)` or `log(x)`: natural logarithm.
    Ln,
    /// `log10(x)`
    Log10,
    /// `sqrt(x)`
    Sqrt,
    /// `abs(x)`
    Abs,
    /// `sign(x)`: -1, 0 or 1 (and NaN for NaN); note `sign(0) = 0`, unlike
    /// `f64::signum`.
    Sign,
    /// `min(a, b)` (`f64::min` semantics).
    Min,
    /// `max(a, b)` (`f64::max` semantics).
    Max,
    /// `atan2(y, x)`: the angle of the point `(x, y)`.
    Atan2,
}

impl Func {
    /// All functions, in declaration order.
    pub const ALL: [Func; 18] = [
        Func::Sin,
        Func::Cos,
        Func::Tan,
        Func::Asin,
        Func::Acos,
        Func::Atan,
        Func::Sinh,
        Func::Cosh,
        Func::Tanh,
        Func::Exp,
        Func::Ln,
        Func::Log10,
        Func::Sqrt,
        Func::Abs,
        Func::Sign,
        Func::Min,
        Func::Max,
        Func::Atan2,
    ];

    /// The function's name in source (the canonical one for aliases).
    pub fn name(self) -> &'static str {
        match self {
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Tan => "tan",
            Func::Asin => "asin",
            Func::Acos => "acos",
            Func::Atan => "atan",
            Func::Sinh => "sinh",
            Func::Cosh => "cosh",
            Func::Tanh => "tanh",
            Func::Exp => "exp",
            Func::Ln => "ln",
            Func::Log10 => "log10",
            Func::Sqrt => "sqrt",
            Func::Abs => "abs",
            Func::Sign => "sign",
            Func::Min => "min",
            Func::Max => "max",
            Func::Atan2 => "atan2",
        }
    }

    /// Looks a function up by its canonical name (aliases such as `log` and
    /// `pow` are resolved by the parser, not here).
    pub fn from_name(name: &str) -> Option<Func> {
        Func::ALL.into_iter().find(|f| f.name() == name)
    }

    /// Number of arguments.
    pub fn arity(self) -> usize {
        match self {
            Func::Min | Func::Max | Func::Atan2 => 2,
            _ => 1,
        }
    }

    /// The function at numbers, with the same `f64` operations as a compiled
    /// [`Program`](crate::Program) (`std`'s `sin`, `sqrt`, ...): how constant
    /// sub-expressions such as `cos(0.1)` fold to numbers.
    ///
    /// # Panics
    ///
    /// If `args.len()` is not [`arity`](Func::arity).
    ///
    /// ```
    /// use selftrig_expr::Func;
    /// assert_eq!(Func::Cos.eval(&[0.1]), 0.1f64.cos());
    /// assert_eq!(Func::Atan2.eval(&[1.0, 0.0]), std::f64::consts::FRAC_PI_2);
    /// ```
    pub fn eval(self, args: &[f64]) -> f64 {
        assert_eq!(args.len(), self.arity(), "`{}` takes {} argument(s)", self.name(), self.arity());
        let x = args[0];
        match self {
            Func::Sin => x.sin(),
            Func::Cos => x.cos(),
            Func::Tan => x.tan(),
            Func::Asin => x.asin(),
            Func::Acos => x.acos(),
            Func::Atan => x.atan(),
            Func::Sinh => x.sinh(),
            Func::Cosh => x.cosh(),
            Func::Tanh => x.tanh(),
            Func::Exp => x.exp(),
            Func::Ln => x.ln(),
            Func::Log10 => x.log10(),
            Func::Sqrt => x.sqrt(),
            Func::Abs => x.abs(),
            Func::Sign => sign(x),
            Func::Min => x.min(args[1]),
            Func::Max => x.max(args[1]),
            Func::Atan2 => x.atan2(args[1]),
        }
    }
}

/// An expression tree, as produced by [`parse`](crate::parse).
///
/// A `Num(v)` denotes exactly the `f64` value `v`: numeric literals are
/// rounded to the nearest `f64` when parsed, and all rigorous statements of
/// this crate (interval enclosures) are about the expression with its
/// literals so rounded. The constant `pi`, in contrast, is the real number
/// pi (see [`Ast::compile`]).
///
/// The tree algorithms (printing, compiling, simplifying, differentiating,
/// polynomial expansion, dropping) are recursive, as deep as the tree. The
/// parser bounds the depth of what it builds by [`MAX_DEPTH`](crate::MAX_DEPTH)
/// (flat chains such as `x + x + ... + x` are as deep as they are long) and
/// nesting by [`MAX_NESTING`](crate::MAX_NESTING); a derivative is at most
/// four times deeper than its tree. Every algorithm runs on such trees, and
/// on the derivatives of such trees, on a 2 MiB thread stack (tested in
/// `tests/it/fuzz_depth.rs`). Trees built by hand should stay within the same
/// depth.
#[derive(Clone, Debug, PartialEq)]
pub enum Ast {
    /// A number.
    Num(f64),
    /// A variable, or the constant `pi` when `pi` is not declared.
    Var {
        /// The identifier.
        name: String,
        /// 0-based character index of the identifier in the source it was
        /// parsed from (0 for trees built by hand).
        pos: usize,
    },
    /// Unary minus.
    Neg(Box<Ast>),
    /// A binary operation.
    Binary {
        /// The operator.
        op: BinOp,
        /// Left operand.
        lhs: Box<Ast>,
        /// Right operand.
        rhs: Box<Ast>,
    },
    /// A function call; `args.len()` equals `func.arity()` for parsed trees.
    Call {
        /// The function.
        func: Func,
        /// The arguments.
        args: Vec<Ast>,
        /// 0-based character index of the function name in the source.
        pos: usize,
    },
}

/// Precedence levels used by `Display`.
const PREC_ADD: u8 = 1;
const PREC_MUL: u8 = 2;
const PREC_UNARY: u8 = 3;
const PREC_POW: u8 = 4;
const PREC_ATOM: u8 = 5;

impl Ast {
    /// A variable node with position 0.
    pub fn var(name: impl Into<String>) -> Ast {
        Ast::Var { name: name.into(), pos: 0 }
    }

    /// The binary node `lhs op rhs` (no simplification).
    pub fn binary(op: BinOp, lhs: Ast, rhs: Ast) -> Ast {
        Ast::Binary { op, lhs: Box::new(lhs), rhs: Box::new(rhs) }
    }

    /// The value if this node is a number.
    pub fn as_num(&self) -> Option<f64> {
        match *self {
            Ast::Num(v) => Some(v),
            _ => None,
        }
    }

    /// Names of the free variables, each once, in order of first appearance.
    ///
    /// The identifier `pi` is not listed: it denotes the constant pi unless
    /// it is declared as a variable when compiling.
    pub fn variables(&self) -> Vec<String> {
        fn walk(a: &Ast, out: &mut Vec<String>) {
            match a {
                Ast::Num(_) => {}
                Ast::Var { name, .. } => {
                    if name != "pi" && !out.contains(name) {
                        out.push(name.clone());
                    }
                }
                Ast::Neg(x) => walk(x, out),
                Ast::Binary { lhs, rhs, .. } => {
                    walk(lhs, out);
                    walk(rhs, out);
                }
                Ast::Call { args, .. } => args.iter().for_each(|x| walk(x, out)),
            }
        }
        let mut out = Vec::new();
        walk(self, &mut out);
        out
    }

    /// Whether the identifier `name` occurs in the tree.
    pub fn depends_on(&self, name: &str) -> bool {
        match self {
            Ast::Num(_) => false,
            Ast::Var { name: n, .. } => n == name,
            Ast::Neg(x) => x.depends_on(name),
            Ast::Binary { lhs, rhs, .. } => lhs.depends_on(name) || rhs.depends_on(name),
            Ast::Call { args, .. } => args.iter().any(|x| x.depends_on(name)),
        }
    }

    /// Replaces every occurrence of the identifier `name` by the number
    /// `value` (no simplification; call [`simplify`](Ast::simplify) to fold
    /// the result).
    pub fn substitute(&self, name: &str, value: f64) -> Ast {
        match self {
            Ast::Var { name: n, .. } if n == name => Ast::Num(value),
            Ast::Num(_) | Ast::Var { .. } => self.clone(),
            Ast::Neg(x) => Ast::Neg(Box::new(x.substitute(name, value))),
            Ast::Binary { op, lhs, rhs } => Ast::binary(*op, lhs.substitute(name, value), rhs.substitute(name, value)),
            Ast::Call { func, args, pos } => Ast::Call { func: *func, args: args.iter().map(|x| x.substitute(name, value)).collect(), pos: *pos },
        }
    }

    /// Constant folding and light algebraic simplification.
    ///
    /// * Constant subexpressions are folded **only when the result is exactly
    ///   representable** (`2*3` becomes `6`, `1/4` becomes `0.25`, but `1/3`
    ///   and `sin(1)` stay symbolic), so folding never changes the real
    ///   number the tree denotes. [`Ast::compile`] folds everything else.
    /// * Identities: `x + 0 = x`, `0 - x = -x`, `1*x = x`, `0*x = 0`,
    ///   `x/1 = x`, `0/x = 0`, `x^1 = x`, `x^0 = 1`, `--x = x`,
    ///   `a + -b = a - b`, `a - -b = a + b`, `c1*(c2*x) = (c1*c2)*x`, and
    ///   numeric factors move to the left (`x*2 = 2*x`). As usual in computer
    ///   algebra, `0*x = 0` and `0/x = 0` ignore that `x` might be infinite,
    ///   NaN or zero.
    pub fn simplify(&self) -> Ast {
        match self {
            Ast::Num(_) | Ast::Var { .. } => self.clone(),
            Ast::Neg(x) => neg(x.simplify()),
            Ast::Binary { op, lhs, rhs } => {
                let (l, r) = (lhs.simplify(), rhs.simplify());
                match op {
                    BinOp::Add => add(l, r),
                    BinOp::Sub => sub(l, r),
                    BinOp::Mul => mul(l, r),
                    BinOp::Div => div(l, r),
                    BinOp::Pow => pow(l, r),
                }
            }
            Ast::Call { func, args, pos } => call(*func, args.iter().map(Ast::simplify).collect(), *pos),
        }
    }

    /// Symbolic derivative with respect to the variable `var`, lightly
    /// simplified as by [`simplify`](Ast::simplify) (which is applied to the
    /// input first, so that e.g. `x^-1` has the numeric exponent `-1`).
    ///
    /// `x^c` with `c` independent of `var` gives `c*x^(c-1)*x'`; `abs(u)`
    /// gives `sign(u)*u'`; `sign(u)` gives 0; `min`/`max` use
    /// `min(u,v) = (u+v)/2 - |u-v|/2`, so their derivative is the mean of
    /// the two branches where `u = v`; `atan2(u, v)` gives
    /// `(v u' - u v')/(u^2 + v^2)` on both sides of its branch cut.
    ///
    /// This is the classical derivative, for points where the expression is
    /// differentiable. Over a box, a mean-value form or a Lipschitz bound
    /// built from its interval enclosure holds only where the expression
    /// cannot jump: where [`Jumps::on`](crate::Jumps::on) reports no jump
    /// (the argument of every `sign` call is not 0, no `atan2` call meets its
    /// branch cut) and where the expression is defined
    /// ([`Program::undefined_on`](crate::Program::undefined_on)). The kinks
    /// of `abs`, `min` and `max` need no such care: their derivatives hold
    /// `sign(u)` as a value, whose enclosure over a box where `u` can be 0
    /// is `[-1, 1]`, so the derivative's enclosure contains Clarke's
    /// generalized gradient there, which is what the mean value inequality
    /// of a Lipschitz function needs.
    ///
    /// ```
    /// let d = selftrig_expr::parse("x^3").unwrap().derivative("x");
    /// assert_eq!(d.to_string(), "3*x^2");
    /// ```
    pub fn derivative(&self, var: &str) -> Ast {
        self.simplify().diff(var)
    }

    /// The derivative of an already simplified tree.
    fn diff(&self, var: &str) -> Ast {
        // The rules live in small out-of-line functions: this recursion is
        // as deep as the tree, so its frames should stay small.
        match self {
            Ast::Num(_) => Ast::Num(0.0),
            Ast::Var { name, .. } => Ast::Num(if name == var { 1.0 } else { 0.0 }),
            Ast::Neg(x) => neg(x.diff(var)),
            Ast::Binary { op, lhs, rhs } => match op {
                BinOp::Add => add(lhs.diff(var), rhs.diff(var)),
                BinOp::Sub => sub(lhs.diff(var), rhs.diff(var)),
                BinOp::Mul => mul_derivative(lhs, rhs, var),
                BinOp::Div => div_derivative(lhs, rhs, var),
                BinOp::Pow => pow_derivative(self, lhs, rhs, var),
            },
            Ast::Call { func, args, pos } => func_derivative(*func, args, *pos, var),
        }
    }

    /// Precedence of the node as printed.
    fn prec(&self) -> u8 {
        match self {
            Ast::Num(v) if v.is_sign_negative() && !v.is_nan() => PREC_UNARY,
            Ast::Num(_) | Ast::Var { .. } | Ast::Call { .. } => PREC_ATOM,
            Ast::Neg(_) => PREC_UNARY,
            Ast::Binary { op, .. } => match op {
                BinOp::Add | BinOp::Sub => PREC_ADD,
                BinOp::Mul | BinOp::Div => PREC_MUL,
                BinOp::Pow => PREC_POW,
            },
        }
    }

    fn fmt_prec(&self, f: &mut fmt::Formatter<'_>, min: u8) -> fmt::Result {
        if self.prec() < min {
            write!(f, "({self})")
        } else {
            write!(f, "{self}")
        }
    }
}

/// Writes a number so that the parser reads back exactly the same `f64`.
fn fmt_num(v: f64, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    if v.is_nan() {
        f.write_str("(0/0)")
    } else if v.is_infinite() {
        f.write_str(if v > 0.0 { "(1/0)" } else { "(-1/0)" })
    } else if v != 0.0 && (v.abs() < 1e-4 || v.abs() >= 1e16) {
        // Shortest round-trip digits, in scientific notation.
        write!(f, "{v:e}")
    } else {
        // Shortest round-trip digits; integers print without a fraction.
        write!(f, "{v}")
    }
}

impl fmt::Display for Ast {
    /// Prints a re-parseable expression with the minimal parentheses needed
    /// to reproduce the same tree (so that it also evaluates identically),
    /// e.g. `-x1*x2 - 2*x2*x3`, `a - (b - c)`, `(-x)^2`, `2^3^2`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Ast::Num(v) => fmt_num(*v, f),
            Ast::Var { name, .. } => f.write_str(name),
            Ast::Neg(x) => {
                f.write_str("-")?;
                x.fmt_prec(f, PREC_UNARY)
            }
            Ast::Binary { op, lhs, rhs } => {
                let (l, r) = match op {
                    BinOp::Add | BinOp::Sub => (PREC_ADD, PREC_MUL),
                    BinOp::Mul | BinOp::Div => (PREC_MUL, PREC_UNARY),
                    BinOp::Pow => (PREC_ATOM, PREC_UNARY),
                };
                lhs.fmt_prec(f, l)?;
                match op {
                    BinOp::Add | BinOp::Sub => write!(f, " {} ", op.symbol())?,
                    _ => f.write_str(op.symbol())?,
                }
                rhs.fmt_prec(f, r)
            }
            Ast::Call { func, args, .. } => {
                write!(f, "{}(", func.name())?;
                for (i, a) in args.iter().enumerate() {
                    if i > 0 {
                        f.write_str(", ")?;
                    }
                    write!(f, "{a}")?;
                }
                f.write_str(")")
            }
        }
    }
}

// ---------------------------------------------------------------------------
// Exact constant folding.

/// Magnitudes outside `[TINY, HUGE]` are never folded, so that the
/// exactness tests below cannot be fooled by underflow or overflow.
const TINY: f64 = 1e-280;
const HUGE: f64 = 1e280;

fn in_range(v: f64) -> bool {
    v == 0.0 || (TINY..=HUGE).contains(&v.abs())
}

fn exact_add(a: f64, b: f64) -> Option<f64> {
    let s = a + b;
    if !s.is_finite() {
        return None;
    }
    // TwoSum: `err` is exactly (a + b) - s.
    let bb = s - a;
    let err = (a - (s - bb)) + (b - bb);
    (err == 0.0).then_some(s)
}

fn exact_mul(a: f64, b: f64) -> Option<f64> {
    if a == 0.0 || b == 0.0 {
        return (a.is_finite() && b.is_finite()).then_some(a * b);
    }
    let p = a * b;
    if !(in_range(a) && in_range(b) && in_range(p)) || p == 0.0 {
        return None;
    }
    (a.mul_add(b, -p) == 0.0).then_some(p)
}

fn exact_div(a: f64, b: f64) -> Option<f64> {
    if b == 0.0 || !b.is_finite() || !a.is_finite() {
        return None;
    }
    let q = a / b;
    if a == 0.0 {
        return Some(q);
    }
    if !(in_range(a) && in_range(b) && in_range(q)) || q == 0.0 {
        return None;
    }
    // The remainder of a correctly rounded quotient is representable.
    (q.mul_add(b, -a) == 0.0).then_some(q)
}

fn exact_sqrt(a: f64) -> Option<f64> {
    if a == 0.0 {
        return Some(a);
    }
    if !(a > 0.0 && in_range(a)) {
        return None;
    }
    let s = a.sqrt();
    (s.mul_add(s, -a) == 0.0).then_some(s)
}

fn exact_pow(a: f64, b: f64) -> Option<f64> {
    if b == 0.0 || a == 1.0 {
        return Some(1.0);
    }
    if b == 0.5 {
        return exact_sqrt(a);
    }
    if b.fract() != 0.0 || b.abs() > 64.0 || !a.is_finite() {
        return None;
    }
    let mut r = 1.0;
    for _ in 0..(b.abs() as u32) {
        r = exact_mul(r, a)?;
    }
    if b < 0.0 {
        exact_div(1.0, r)
    } else {
        Some(r)
    }
}

fn exact_call(func: Func, args: &[f64]) -> Option<f64> {
    let x = args[0];
    match func {
        Func::Abs => Some(x.abs()),
        Func::Sign => Some(sign(x)),
        Func::Min => Some(x.min(args[1])),
        Func::Max => Some(x.max(args[1])),
        Func::Sqrt => exact_sqrt(x),
        Func::Sin | Func::Tan | Func::Asin | Func::Atan | Func::Sinh | Func::Tanh if x == 0.0 => Some(x),
        Func::Cos | Func::Cosh | Func::Exp if x == 0.0 => Some(1.0),
        Func::Ln | Func::Log10 if x == 1.0 => Some(0.0),
        Func::Acos if x == 1.0 => Some(0.0),
        Func::Atan2 if x == 0.0 && args[1] > 0.0 => Some(x),
        _ => None,
    }
}

/// `sign(x)`: -1 for negative, 1 for positive, `x` itself for zeros and NaN.
pub(crate) fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        x
    }
}

// ---------------------------------------------------------------------------
// Simplifying constructors.

fn is_num(a: &Ast, v: f64) -> bool {
    a.as_num() == Some(v)
}

fn neg(a: Ast) -> Ast {
    match a {
        Ast::Num(v) => Ast::Num(-v),
        Ast::Neg(x) => *x,
        a => Ast::Neg(Box::new(a)),
    }
}

fn add(a: Ast, b: Ast) -> Ast {
    if let (Some(x), Some(y)) = (a.as_num(), b.as_num()) {
        if let Some(s) = exact_add(x, y) {
            return Ast::Num(s);
        }
    }
    if is_num(&a, 0.0) {
        return b;
    }
    if is_num(&b, 0.0) {
        return a;
    }
    match b {
        Ast::Neg(y) => sub(a, *y),
        Ast::Num(y) if y < 0.0 && a.as_num().is_none() => sub(a, Ast::Num(-y)),
        b => Ast::binary(BinOp::Add, a, b),
    }
}

fn sub(a: Ast, b: Ast) -> Ast {
    if let (Some(x), Some(y)) = (a.as_num(), b.as_num()) {
        if let Some(s) = exact_add(x, -y) {
            return Ast::Num(s);
        }
    }
    if is_num(&b, 0.0) {
        return a;
    }
    if is_num(&a, 0.0) {
        return neg(b);
    }
    match b {
        Ast::Neg(y) => add(a, *y),
        Ast::Num(y) if y < 0.0 && a.as_num().is_none() => add(a, Ast::Num(-y)),
        b => Ast::binary(BinOp::Sub, a, b),
    }
}

fn mul(a: Ast, b: Ast) -> Ast {
    match (a.as_num(), b.as_num()) {
        (Some(x), Some(y)) => match exact_mul(x, y) {
            Some(p) => Ast::Num(p),
            None => Ast::binary(BinOp::Mul, a, b),
        },
        (Some(x), _) | (_, Some(x)) if x == 0.0 => Ast::Num(0.0),
        (Some(1.0), _) => b,
        (_, Some(1.0)) => a,
        (Some(-1.0), _) => neg(b),
        (_, Some(-1.0)) => neg(a),
        // Numeric factors go to the left (multiplication commutes exactly).
        (None, Some(_)) => mul(b, a),
        (Some(x), None) => {
            if let Ast::Binary { op: BinOp::Mul, lhs, rhs } = &b {
                if let Some(p) = lhs.as_num().and_then(|y| exact_mul(x, y)) {
                    return mul(Ast::Num(p), (**rhs).clone());
                }
            }
            Ast::binary(BinOp::Mul, a, b)
        }
        (None, None) => Ast::binary(BinOp::Mul, a, b),
    }
}

fn div(a: Ast, b: Ast) -> Ast {
    if let (Some(x), Some(y)) = (a.as_num(), b.as_num()) {
        if let Some(q) = exact_div(x, y) {
            return Ast::Num(q);
        }
    }
    if is_num(&a, 0.0) {
        return Ast::Num(0.0);
    }
    if is_num(&b, 1.0) {
        return a;
    }
    if is_num(&b, -1.0) {
        return neg(a);
    }
    Ast::binary(BinOp::Div, a, b)
}

fn pow(a: Ast, b: Ast) -> Ast {
    if let (Some(x), Some(y)) = (a.as_num(), b.as_num()) {
        if let Some(p) = exact_pow(x, y) {
            return Ast::Num(p);
        }
    }
    if is_num(&b, 1.0) {
        return a;
    }
    if is_num(&b, 0.0) {
        return Ast::Num(1.0);
    }
    Ast::binary(BinOp::Pow, a, b)
}

fn call(func: Func, args: Vec<Ast>, pos: usize) -> Ast {
    if args.len() == func.arity() {
        let nums: Option<Vec<f64>> = args.iter().map(Ast::as_num).collect();
        if let Some(v) = nums.and_then(|n| exact_call(func, &n)) {
            return Ast::Num(v);
        }
    }
    Ast::Call { func, args, pos }
}

fn call1(func: Func, u: &Ast) -> Ast {
    call(func, vec![u.clone()], 0)
}

/// `du * v`, without copying `v` when the product is surely `0` (the value `mul` gives).
fn times_copy(du: Ast, v: &Ast) -> Ast {
    if is_num(&du, 0.0) && v.as_num().is_none() {
        return Ast::Num(0.0);
    }
    mul(du, v.clone())
}

#[inline(never)]
fn mul_derivative(u: &Ast, v: &Ast, var: &str) -> Ast {
    let (du, dv) = (u.diff(var), v.diff(var));
    let right = if is_num(&dv, 0.0) && u.as_num().is_none() { Ast::Num(0.0) } else { mul(u.clone(), dv) };
    add(times_copy(du, v), right)
}

#[inline(never)]
fn div_derivative(u: &Ast, v: &Ast, var: &str) -> Ast {
    if !v.depends_on(var) {
        return div(u.diff(var), v.clone());
    }
    let num = sub(mul(u.diff(var), v.clone()), mul(u.clone(), v.diff(var)));
    div(num, pow(v.clone(), Ast::Num(2.0)))
}

/// Derivative of `whole = u^v`.
#[inline(never)]
fn pow_derivative(whole: &Ast, u: &Ast, v: &Ast, var: &str) -> Ast {
    if !v.depends_on(var) {
        let reduced = pow(u.clone(), sub(v.clone(), Ast::Num(1.0)));
        return mul(mul(v.clone(), reduced), u.diff(var));
    }
    let ln_u = call(Func::Ln, vec![u.clone()], 0);
    if !u.depends_on(var) {
        return mul(mul(whole.clone(), ln_u), v.diff(var));
    }
    // d(u^v) = u^v * (v' ln u + v u'/u)
    let inner = add(mul(v.diff(var), ln_u), div(mul(v.clone(), u.diff(var)), u.clone()));
    mul(whole.clone(), inner)
}

#[inline(never)]
fn func_derivative(func: Func, args: &[Ast], pos: usize, var: &str) -> Ast {
    if args.len() != func.arity() {
        // Malformed hand-built tree: leave it to `compile` to report.
        return Ast::Call { func, args: args.to_vec(), pos };
    }
    let u = &args[0];
    // `du` is moved into the result, never cloned: it is as large as the derivative so far,
    // and a copy per level would make nested calls cubic in time.
    let du = u.diff(var);
    let one = || Ast::Num(1.0);
    let two = || Ast::Num(2.0);
    let one_minus_u2 = || sub(one(), pow(u.clone(), two()));
    match func {
        Func::Sin => mul(call1(Func::Cos, u), du),
        Func::Cos => mul(neg(call1(Func::Sin, u)), du),
        Func::Tan => div(du, pow(call1(Func::Cos, u), two())),
        Func::Asin => div(du, call(Func::Sqrt, vec![one_minus_u2()], 0)),
        Func::Acos => neg(div(du, call(Func::Sqrt, vec![one_minus_u2()], 0))),
        Func::Atan => div(du, add(one(), pow(u.clone(), two()))),
        Func::Sinh => mul(call1(Func::Cosh, u), du),
        Func::Cosh => mul(call1(Func::Sinh, u), du),
        Func::Tanh => mul(sub(one(), pow(call1(Func::Tanh, u), two())), du),
        Func::Exp => mul(call1(Func::Exp, u), du),
        Func::Ln => div(du, u.clone()),
        Func::Log10 => div(du, mul(u.clone(), call(Func::Ln, vec![Ast::Num(10.0)], 0))),
        Func::Sqrt => div(du, mul(two(), call1(Func::Sqrt, u))),
        Func::Abs => mul(call1(Func::Sign, u), du),
        Func::Sign => Ast::Num(0.0),
        Func::Min | Func::Max => {
            // min/max(u, v) = (u + v)/2 -/+ |u - v|/2, so with s = sign(u - v)
            // d min = (1 - s)/2 u' + (1 + s)/2 v' and d max = (1 + s)/2 u' + (1 - s)/2 v'.
            // Each of u', v' occurs once: a derivative of nested min/max stays of quadratic
            // size (using u' twice would double it at every level).
            let v = &args[1];
            let dv = v.diff(var);
            let s = || call(Func::Sign, vec![sub(u.clone(), v.clone())], 0);
            let (wu, wv) = if func == Func::Min { (sub(one(), s()), add(one(), s())) } else { (add(one(), s()), sub(one(), s())) };
            add(mul(div(wu, two()), du), mul(div(wv, two()), dv))
        }
        Func::Atan2 => {
            // d atan2(u, v) = (v u' - u v') / (u^2 + v^2)
            let v = &args[1];
            let dv = v.diff(var);
            let num = sub(mul(v.clone(), du), mul(u.clone(), dv));
            let den = add(pow(u.clone(), two()), pow(v.clone(), two()));
            div(num, den)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_folding_only_when_exact() {
        assert_eq!(exact_add(0.1, 0.2), None);
        assert_eq!(exact_add(1.5, 2.25), Some(3.75));
        assert_eq!(exact_mul(0.1, 3.0), None);
        assert_eq!(exact_mul(0.5, 6.0), Some(3.0));
        assert_eq!(exact_div(1.0, 3.0), None);
        assert_eq!(exact_div(1.0, 4.0), Some(0.25));
        assert_eq!(exact_sqrt(2.0), None);
        assert_eq!(exact_sqrt(2.25), Some(1.5));
        assert_eq!(exact_pow(2.0, 10.0), Some(1024.0));
        assert_eq!(exact_pow(2.0, -2.0), Some(0.25));
        assert_eq!(exact_pow(3.0, -1.0), None);
        assert_eq!(exact_pow(10.0, 0.3), None);
    }

    #[test]
    fn sign_of_zero_is_zero() {
        assert_eq!(sign(0.0), 0.0);
        assert_eq!(sign(-3.0), -1.0);
        assert_eq!(sign(2.0), 1.0);
        assert!(sign(f64::NAN).is_nan());
    }
}
