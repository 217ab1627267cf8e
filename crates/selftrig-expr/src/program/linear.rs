//! A program as a list of single operations: what code generators print.
//!
//! [`Program::linear`] runs the canonical tape symbolically: every instruction that computes
//! becomes one [`Step`], its operands the inputs, constants or earlier steps it reads, in the
//! tape's order and with the tape's operand order. Instructions that stand for several
//! operations are spelt out with the operations [`Program::eval`] performs: `Sqr` is `a * a`,
//! `Cube` `(a * a) * a`, `Recip` `1 / a`, `Powi(n)` the multiplications of binary powering
//! (then `1 / r` for `n < 0`). So printing the steps in order, one IEEE operation each,
//! computes the bits `Program::eval` computes wherever the functions called (`sin`, `pow`,
//! ...) are the same.

use super::{Fn1, Fn2, Op, Program};
use crate::ast::Func;

/// An operand of a [`Step`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Operand {
    /// Input `i` of the program (`x[i]` of [`Program::eval`]).
    Input(usize),
    /// A constant (folded at compile time; may be infinite or NaN).
    Const(f64),
    /// The value of step `j`.
    Step(usize),
}

/// One operation: IEEE arithmetic or a call of a [`Func`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Step {
    /// `a + b`.
    Add(Operand, Operand),
    /// `a - b`.
    Sub(Operand, Operand),
    /// `a * b`.
    Mul(Operand, Operand),
    /// `a / b`.
    Div(Operand, Operand),
    /// `-a`.
    Neg(Operand),
    /// `a^b` (`f64::powf`, C's `pow`).
    Pow(Operand, Operand),
    /// A function of one argument (every [`Func`] but `Min`, `Max`, `Atan2`).
    Call(Func, Operand),
    /// `min(a, b)`, `max(a, b)` or `atan2(a, b)` (`f64` semantics: `min` and `max` return
    /// the other operand for one NaN, as C's `fmin`, `fmax`).
    Call2(Func, Operand, Operand),
}

/// A program as steps; its value is `result`.
#[derive(Clone, Debug, PartialEq)]
pub struct Linear {
    /// The steps, in evaluation order.
    pub steps: Vec<Step>,
    /// The value of the program.
    pub result: Operand,
}

fn func1(f: Fn1) -> Func {
    match f {
        Fn1::Sin => Func::Sin,
        Fn1::Cos => Func::Cos,
        Fn1::Tan => Func::Tan,
        Fn1::Asin => Func::Asin,
        Fn1::Acos => Func::Acos,
        Fn1::Atan => Func::Atan,
        Fn1::Sinh => Func::Sinh,
        Fn1::Cosh => Func::Cosh,
        Fn1::Tanh => Func::Tanh,
        Fn1::Exp => Func::Exp,
        Fn1::Ln => Func::Ln,
        Fn1::Log10 => Func::Log10,
        Fn1::Abs => Func::Abs,
        Fn1::Sign => Func::Sign,
    }
}

/// The step of a binary function.
fn step2(f: Fn2, a: Operand, b: Operand) -> Step {
    match f {
        Fn2::Pow => Step::Pow(a, b),
        Fn2::Min => Step::Call2(Func::Min, a, b),
        Fn2::Max => Step::Call2(Func::Max, a, b),
        Fn2::Atan2 => Step::Call2(Func::Atan2, a, b),
    }
}

/// The symbolic machine: the top register and the stack hold operands.
struct Machine {
    steps: Vec<Step>,
    stack: Vec<Operand>,
    top: Operand,
}

impl Machine {
    fn emit(&mut self, s: Step) -> Operand {
        self.steps.push(s);
        Operand::Step(self.steps.len() - 1)
    }

    fn pop(&mut self) -> Operand {
        self.stack.pop().expect("the tape pops a value it pushed")
    }

    fn push(&mut self, next: Operand) {
        self.stack.push(self.top);
        self.top = next;
    }

    /// `x^n` by the binary powering of `powi_f64`, skipping its first `1.0 * a` (exact).
    fn powi(&mut self, x: Operand, n: i32) -> Operand {
        let (mut a, mut b, mut r) = (x, n.unsigned_abs(), None::<Operand>);
        loop {
            if b & 1 == 1 {
                r = Some(match r {
                    None => a,
                    Some(r) => self.emit(Step::Mul(r, a)),
                });
            }
            b >>= 1;
            if b == 0 {
                break;
            }
            a = self.emit(Step::Mul(a, a));
        }
        let r = r.unwrap_or(Operand::Const(1.0));
        if n < 0 {
            self.emit(Step::Div(Operand::Const(1.0), r))
        } else {
            r
        }
    }

    fn unary(&mut self, op: Op, x: Operand) -> Operand {
        match op {
            Op::Neg => self.emit(Step::Neg(x)),
            Op::Sqr => self.emit(Step::Mul(x, x)),
            Op::Cube => {
                let s = self.emit(Step::Mul(x, x));
                self.emit(Step::Mul(s, x))
            }
            Op::Recip => self.emit(Step::Div(Operand::Const(1.0), x)),
            Op::Powi(n) => self.powi(x, n),
            Op::PowConst(c) => self.emit(Step::Pow(x, Operand::Const(c))),
            Op::Sqrt => self.emit(Step::Call(Func::Sqrt, x)),
            Op::Fun1(f) => self.emit(Step::Call(func1(f), x)),
            _ => unreachable!("not a unary instruction: {op:?}"),
        }
    }

    fn run(&mut self, op: Op) {
        use Operand::{Const as C, Input as I};
        let t = self.top;
        let arith = |op: Op, a, b| match op {
            Op::Add | Op::AddVar(_) | Op::AddConst(_) => Step::Add(a, b),
            Op::Sub | Op::SubVar(_) | Op::SubConst(_) | Op::RSubVar(_) | Op::RSubConst(_) => Step::Sub(a, b),
            Op::Mul | Op::MulVar(_) | Op::MulConst(_) => Step::Mul(a, b),
            _ => Step::Div(a, b),
        };
        self.top = match op {
            Op::LoadVar(i) => I(i as usize),
            Op::LoadConst(c) => C(c),
            Op::PushVar(i) => return self.push(I(i as usize)),
            Op::PushConst(c) => return self.push(C(c)),
            Op::Add | Op::Sub | Op::Mul | Op::Div => {
                let a = self.pop();
                self.emit(arith(op, a, t))
            }
            Op::AddVar(i) | Op::SubVar(i) | Op::MulVar(i) | Op::DivVar(i) => self.emit(arith(op, t, I(i as usize))),
            Op::RSubVar(i) | Op::RDivVar(i) => self.emit(arith(op, I(i as usize), t)),
            Op::AddConst(c) | Op::SubConst(c) | Op::MulConst(c) | Op::DivConst(c) => self.emit(arith(op, t, C(c))),
            Op::RSubConst(c) | Op::RDivConst(c) => self.emit(arith(op, C(c), t)),
            Op::Fun2(f) => {
                let a = self.pop();
                self.emit(step2(f, a, t))
            }
            Op::Fun2Rev(f) => {
                let a = self.pop();
                self.emit(step2(f, t, a))
            }
            _ => self.unary(op, t),
        };
    }
}

impl Program {
    /// The program as single operations in evaluation order (see the [module docs](self)).
    pub fn linear(&self) -> Linear {
        let mut m = Machine { steps: Vec::new(), stack: Vec::new(), top: Operand::Const(0.0) };
        for &op in &self.ops {
            m.run(op);
        }
        Linear { steps: m.steps, result: m.top }
    }
}

impl Linear {
    /// The value at `x`, each step computed as [`Program::eval`] computes it: the reference
    /// the printed code is compared with.
    pub fn eval(&self, x: &[f64]) -> f64 {
        let mut v: Vec<f64> = Vec::with_capacity(self.steps.len());
        let get = |v: &[f64], o: Operand| match o {
            Operand::Input(i) => x[i],
            Operand::Const(c) => c,
            Operand::Step(j) => v[j],
        };
        for s in &self.steps {
            let r = match *s {
                Step::Add(a, b) => get(&v, a) + get(&v, b),
                Step::Sub(a, b) => get(&v, a) - get(&v, b),
                Step::Mul(a, b) => get(&v, a) * get(&v, b),
                Step::Div(a, b) => get(&v, a) / get(&v, b),
                Step::Neg(a) => -get(&v, a),
                Step::Pow(a, b) => get(&v, a).powf(get(&v, b)),
                Step::Call(f, a) => call1(f, get(&v, a)),
                Step::Call2(f, a, b) => call2(f, get(&v, a), get(&v, b)),
            };
            v.push(r);
        }
        get(&v, self.result)
    }
}

impl Func {
    /// A function of one argument at a point, as the tape computes it (NaN for a function of
    /// two).
    pub fn point1(self, x: f64) -> f64 {
        call1(self, x)
    }

    /// A function of two arguments at a point, as the tape computes it (NaN for a function of
    /// one).
    pub fn point2(self, a: f64, b: f64) -> f64 {
        call2(self, a, b)
    }
}

fn call1(f: Func, x: f64) -> f64 {
    match (f, super::Fn1::of(f)) {
        (Func::Sqrt, _) => x.sqrt(),
        (Func::Sign, _) => crate::ast::sign(x),
        (_, Some(g)) => super::fn1(g, x),
        (_, None) => f64::NAN,
    }
}

fn call2(f: Func, a: f64, b: f64) -> f64 {
    match f {
        Func::Min => a.min(b),
        Func::Max => a.max(b),
        Func::Atan2 => a.atan2(b),
        _ => f64::NAN,
    }
}

#[cfg(test)]
mod tests {
    use crate::compile;

    /// Every instruction kind, and the fused pairs of the point tape, against
    /// [`crate::Program::eval`] bit for bit.
    #[test]
    fn steps_compute_the_bits_of_eval() {
        let vars = ["a", "b", "c"];
        let exprs = [
            "a + b * c - a / b",
            "a^2 + b^3 - c^5 + a^-2 + b^-3 + c^0 + a^7 + b^-1",
            "sin(a) * cos(b) + tan(c) - asin(a / 4) + acos(b / 5) * atan(c)",
            "sinh(a) + cosh(b) - tanh(c) + exp(a) * ln(abs(b) + 1) + log10(abs(c) + 2)",
            "sqrt(abs(a)) + sign(b) * abs(c) + min(a, b) - max(b, c) + atan2(a, c) + pow(abs(a), b)",
            "2 - a + 3 / b - (a - b) * (b - c) / (c + 1) + -a * b + a^1.5",
            "1 / (a * b * c) + (a + b) * 2 + 3 * a + c - (b + a + c)",
        ];
        let points = [[0.3, -1.7, 2.5], [-2.0, 0.5, 0.0], [1e-3, 3.0, -0.25], [0.0, -0.0, 7.0]];
        for src in exprs {
            let p = compile(src, &vars).unwrap();
            let l = p.linear();
            for x in points {
                let (want, got) = (p.eval(&x), l.eval(&x));
                assert!(want.to_bits() == got.to_bits() || (want.is_nan() && got.is_nan()), "{src} at {x:?}: {want} vs {got}");
            }
        }
    }
}
