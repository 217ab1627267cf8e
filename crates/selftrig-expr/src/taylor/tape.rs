//! The tape of a [`Program`] rewritten for Taylor arithmetic: every
//! instruction's result gets its own series (a "slot") instead of a stack
//! position, so that the series can be computed one order at a time over the
//! whole tape, which the ODE recurrence needs (coefficient `k + 1` of the
//! state depends on coefficient `k` of the field).

use crate::interval::Interval;
use crate::program::{Fn1, Fn2, Op, Program};

use super::rec::{guarded, Args, Rest, Zero};

/// No slot (an unused operand or auxiliary).
const NONE: u32 = u32::MAX;

/// One result: `out = op(a, b)` with its rules for coefficient 0 and the
/// others, a helper operand `m` and an auxiliary series `aux`.
#[derive(Clone, Copy, Debug)]
struct Node {
    zero: Zero,
    rest: Rest,
    a: u32,
    b: u32,
    m: u32,
    out: u32,
    aux: u32,
}

/// The rewritten tape of one or several programs over the same inputs.
///
/// Slots `0..n_inputs` are the inputs; the others hold constants and
/// results. Slots flagged constant have series `c, 0, 0, ...` (the constants
/// of the tape and, for an ODE, the parameters), which lets products and
/// quotients by them skip their Cauchy sums, and results of constants only
/// skip all work beyond order 0.
#[derive(Clone, Debug)]
pub(crate) struct Tape {
    nodes: Vec<Node>,
    /// Constant slots and their values.
    consts: Vec<(u32, Interval)>,
    n_slots: usize,
    /// The result slot of each program.
    outputs: Vec<u32>,
    /// The inputs read by some program.
    used: Vec<usize>,
}

/// Builds a [`Tape`] by running the stack discipline of
/// `Program::eval_interval` on slot numbers.
struct Builder {
    tape: Tape,
    constant: Vec<bool>,
}

impl Tape {
    /// The tape of `programs` over `n_inputs` inputs, of which those with
    /// `constant_input[i]` are constant in `t`.
    pub(crate) fn new(programs: &[Program], n_inputs: usize, constant_input: &[bool]) -> Tape {
        let mut b = Builder {
            tape: Tape { nodes: Vec::new(), consts: Vec::new(), n_slots: n_inputs, outputs: Vec::new(), used: Vec::new() },
            constant: (0..n_inputs).map(|i| constant_input.get(i) == Some(&true)).collect(),
        };
        for p in programs {
            let out = b.program(p);
            b.tape.outputs.push(out);
            b.tape.used.extend_from_slice(p.used_vars());
        }
        b.tape.used.sort_unstable();
        b.tape.used.dedup();
        b.tape
    }

    pub(crate) fn n_slots(&self) -> usize {
        self.n_slots
    }

    pub(crate) fn used_inputs(&self) -> &[usize] {
        &self.used
    }

    pub(crate) fn output(&self, k: usize) -> usize {
        self.outputs[k] as usize
    }

    /// Writes the series of the constant slots (`stride` coefficients each).
    pub(crate) fn init_consts(&self, store: &mut [Interval], stride: usize) {
        for &(slot, c) in &self.consts {
            constant_series(&mut store[slot as usize * stride..][..stride], c);
        }
    }

    /// Computes coefficient `k` of every result, given coefficients `0..=k`
    /// of the inputs and `0..k` of the results, in slots of `stride`.
    pub(crate) fn sweep(&self, store: &mut [Interval], stride: usize, k: usize) {
        for nd in &self.nodes {
            let (y, w) = {
                let st = &*store;
                let slot = |s: u32, len: usize| {
                    let s = if s == NONE { nd.a } else { s };
                    &st[s as usize * stride..][..len]
                };
                let args = Args { a: slot(nd.a, k + 1), b: slot(nd.b, k + 1), m: slot(nd.m, k + 1), y: slot(nd.out, k), w: slot(nd.aux, k) };
                if k == 0 {
                    let y = nd.zero.eval(args.a[0], args.b[0]);
                    (y, nd.rest.aux0(args.a[0], args.b[0], y))
                } else {
                    guarded(nd.rest, &args, k)
                }
            };
            store[nd.out as usize * stride + k] = y;
            if nd.aux != NONE {
                store[nd.aux as usize * stride + k] = w;
            }
        }
    }
}

impl Builder {
    fn slot(&mut self, constant: bool) -> u32 {
        let s = u32::try_from(self.tape.n_slots).expect("fewer than 2^32 slots");
        self.tape.n_slots += 1;
        self.constant.push(constant);
        s
    }

    fn constant(&mut self, c: Interval) -> u32 {
        let s = self.slot(true);
        self.tape.consts.push((s, c));
        s
    }

    /// Appends a node; a result of constants only gets `Rest::Zero`.
    fn node(&mut self, zero: Zero, rest: Rest, a: u32, b: u32, m: u32) -> u32 {
        let is_const = |s: u32| s == NONE || self.constant[s as usize];
        let constant = is_const(a) && is_const(b) && is_const(m);
        let rest = if constant { Rest::Zero } else { rest };
        let out = self.slot(constant);
        let aux = if rest.has_aux() { self.slot(false) } else { NONE };
        self.tape.nodes.push(Node { zero, rest, a, b: if b == NONE { a } else { b }, m, out, aux });
        out
    }

    /// The result slot of `p`, mirroring `Program::run_interval`.
    fn program(&mut self, p: &Program) -> u32 {
        let (ops, iconsts) = p.interval_tape();
        let mut consts = iconsts.iter().copied();
        let mut next = move || consts.next().expect("interval constant table out of sync");
        let mut stack: Vec<u32> = Vec::with_capacity(p.stack_depth());
        let mut top = NONE;
        for &op in ops {
            match op {
                Op::LoadVar(i) => top = i,
                Op::PushVar(i) => stack.push(std::mem::replace(&mut top, i)),
                Op::LoadConst(_) => top = self.constant(next()),
                Op::PushConst(_) => {
                    let c = self.constant(next());
                    stack.push(std::mem::replace(&mut top, c));
                }
                Op::Add | Op::Sub | Op::Mul | Op::Div => {
                    let a = stack.pop().expect("stack underflow");
                    top = self.arith(op, a, top);
                }
                Op::AddVar(i) => top = self.arith(Op::Add, top, i),
                Op::SubVar(i) => top = self.arith(Op::Sub, top, i),
                Op::RSubVar(i) => top = self.arith(Op::Sub, i, top),
                Op::MulVar(i) => top = self.arith(Op::Mul, top, i),
                Op::DivVar(i) => top = self.arith(Op::Div, top, i),
                Op::RDivVar(i) => top = self.arith(Op::Div, i, top),
                Op::AddConst(_) | Op::SubConst(_) | Op::MulConst(_) | Op::DivConst(_) => {
                    let c = self.constant(next());
                    top = self.arith(fused_arith(op), top, c);
                }
                Op::RSubConst(_) | Op::RDivConst(_) => {
                    let c = self.constant(next());
                    top = self.arith(fused_arith(op), c, top);
                }
                Op::PowConst(_) => top = self.unary(op, top, next()),
                Op::Fun2(f) => {
                    let a = stack.pop().expect("stack underflow");
                    top = self.fun2(f, a, top);
                }
                Op::Fun2Rev(f) => {
                    let b = stack.pop().expect("stack underflow");
                    top = self.fun2(f, top, b);
                }
                _ => top = self.unary(op, top, Interval::EMPTY),
            }
        }
        top
    }

    fn arith(&mut self, op: Op, a: u32, b: u32) -> u32 {
        let (ca, cb) = (self.constant[a as usize], self.constant[b as usize]);
        let rest = match op {
            Op::Add if ca => Rest::PassB,
            Op::Add if cb => Rest::PassA,
            Op::Add => Rest::Add,
            Op::Sub if ca => Rest::NegB,
            Op::Sub if cb => Rest::PassA,
            Op::Sub => Rest::Sub,
            Op::Mul if ca => Rest::MulByA,
            Op::Mul if cb => Rest::MulByB,
            Op::Mul if a == b => Rest::Sqr,
            Op::Mul => Rest::Mul,
            Op::Div if cb => Rest::DivByB,
            _ => Rest::Div,
        };
        self.node(Zero::Arith(op), rest, a, b, NONE)
    }

    fn unary(&mut self, op: Op, a: u32, c: Interval) -> u32 {
        let zero = Zero::Unary(op, c);
        let (rest, m) = match op {
            Op::Neg => (Rest::Neg, NONE),
            Op::Sqr => (Rest::Sqr, NONE),
            Op::Cube => return self.powi(zero, 3, a),
            Op::Powi(n) => return self.powi(zero, n, a),
            Op::Recip => (Rest::Recip, NONE),
            Op::PowConst(_) => (Rest::PowConst(c), NONE),
            Op::Sqrt => (Rest::Sqrt, NONE),
            Op::Fun1(f) => (fn1_rest(f), NONE),
            _ => unreachable!("not a unary instruction: {op:?}"),
        };
        self.node(zero, rest, a, NONE, m)
    }

    /// `a^n`, with coefficient 0 from `Interval::powi`: for `n > 0` the
    /// series of binary powering (products and squares, no division by
    /// `a_0`, so that bases containing 0 stay finite), for `n < 0` the power
    /// recurrence.
    fn powi(&mut self, zero: Zero, n: i32, a: u32) -> u32 {
        if n <= 0 {
            let rest = if n == 0 { Rest::Zero } else { Rest::PowNeg(n) };
            return self.node(zero, rest, a, NONE, NONE);
        }
        let m = binary_powering(a, n.unsigned_abs(), |&p, q| match q {
            None => self.unary(Op::Sqr, p, Interval::EMPTY),
            Some(&q) => self.arith(Op::Mul, p, q),
        });
        self.node(zero, Rest::CopyM, a, NONE, m)
    }

    fn fun2(&mut self, f: Fn2, a: u32, b: u32) -> u32 {
        let (rest, m) = match f {
            Fn2::Pow => {
                // a^b = exp(b ln a) where a > 0.
                let ln = self.node(Zero::Unary(Op::Fun1(Fn1::Ln), Interval::EMPTY), Rest::Ln, a, NONE, NONE);
                (Rest::Pow, self.arith(Op::Mul, b, ln))
            }
            Fn2::Min => (Rest::Min, NONE),
            Fn2::Max => (Rest::Max, NONE),
            Fn2::Atan2 => (Rest::Atan2, NONE),
        };
        self.node(Zero::Fun2(f), rest, a, b, m)
    }
}

/// `x^n` for `n >= 1` by binary powering (the multiplication sequence of
/// `Interval::powi`), with `op(p, None) = p^2` and `op(p, Some(q)) = p q`.
pub(crate) fn binary_powering<T: Clone>(x: T, n: u32, mut op: impl FnMut(&T, Option<&T>) -> T) -> T {
    let (mut a, mut r, mut b) = (x, None::<T>, n);
    loop {
        if b & 1 == 1 {
            r = Some(match r {
                None => a.clone(),
                Some(r) => op(&r, Some(&a)),
            });
        }
        b >>= 1;
        if b == 0 {
            break;
        }
        a = op(&a, None);
    }
    r.expect("n >= 1")
}

/// The series `c, 0, 0, ...` of a constant, or an empty series for an empty
/// `c` (a constant outside its domain, such as a folded `sqrt(-1)`).
pub(crate) fn constant_series(s: &mut [Interval], c: Interval) {
    s.fill(if c.is_empty() { c } else { Interval::point(0.0) });
    s[0] = c;
}

/// The stack operation of a fused constant instruction.
fn fused_arith(op: Op) -> Op {
    match op {
        Op::AddConst(_) => Op::Add,
        Op::SubConst(_) | Op::RSubConst(_) => Op::Sub,
        Op::MulConst(_) => Op::Mul,
        _ => Op::Div,
    }
}

pub(crate) fn fn1_rest(f: Fn1) -> Rest {
    match f {
        Fn1::Sin => Rest::Sin,
        Fn1::Cos => Rest::Cos,
        Fn1::Tan => Rest::Tan,
        Fn1::Asin => Rest::Asin,
        Fn1::Acos => Rest::Acos,
        Fn1::Atan => Rest::Atan,
        Fn1::Sinh => Rest::Sinh,
        Fn1::Cosh => Rest::Cosh,
        Fn1::Tanh => Rest::Tanh,
        Fn1::Exp => Rest::Exp,
        Fn1::Ln => Rest::Ln,
        Fn1::Log10 => Rest::Log10,
        Fn1::Abs => Rest::Abs,
        Fn1::Sign => Rest::Sign,
    }
}
