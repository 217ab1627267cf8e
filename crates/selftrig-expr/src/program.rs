//! Compilation of an [`Ast`] to a flat tape, and its evaluation.

mod domain;
mod linear;
mod point;

use std::f64::consts::PI;
use std::mem::MaybeUninit;

use crate::ast::{sign, Ast, BinOp, Func};
use crate::error::{ErrorKind, ExprError};
use crate::interval::{next_up, powi_f64, Interval};
use point::PointOp;

pub use domain::{first_undefined, Undefined, UndefinedKind};
pub use linear::{Linear, Operand, Step};

/// Unary functions on the top of the stack.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Fn1 {
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Sinh,
    Cosh,
    Tanh,
    Exp,
    Ln,
    Log10,
    Abs,
    Sign,
}

impl Fn1 {
    /// The unary function of the tape that computes `f` (`None` for `sqrt`, an instruction
    /// of its own, and for the functions of two arguments).
    pub(crate) fn of(f: Func) -> Option<Fn1> {
        Some(match f {
            Func::Sin => Fn1::Sin,
            Func::Cos => Fn1::Cos,
            Func::Tan => Fn1::Tan,
            Func::Asin => Fn1::Asin,
            Func::Acos => Fn1::Acos,
            Func::Atan => Fn1::Atan,
            Func::Sinh => Fn1::Sinh,
            Func::Cosh => Fn1::Cosh,
            Func::Tanh => Fn1::Tanh,
            Func::Exp => Fn1::Exp,
            Func::Ln => Fn1::Ln,
            Func::Log10 => Fn1::Log10,
            Func::Abs => Fn1::Abs,
            Func::Sign => Fn1::Sign,
            Func::Sqrt | Func::Min | Func::Max | Func::Atan2 => return None,
        })
    }
}

/// Binary functions of the two topmost stack values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Fn2 {
    Pow,
    Min,
    Max,
    Atan2,
}

/// One instruction of the tape.
///
/// The machine keeps the topmost value in a register (`top`) and the values
/// below it in a small stack. For binary instructions without an operand the
/// left operand is popped and the right one is `top`; the `R` variants with a
/// variable or constant operand `c` compute `c op top` instead of
/// `top op c`. Each instruction carrying an `f64` constant consumes the next
/// entry of the interval-constant table in interval evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Op {
    LoadVar(u32),
    PushVar(u32),
    LoadConst(f64),
    PushConst(f64),
    Add,
    Sub,
    Mul,
    Div,
    AddVar(u32),
    SubVar(u32),
    RSubVar(u32),
    MulVar(u32),
    DivVar(u32),
    RDivVar(u32),
    AddConst(f64),
    SubConst(f64),
    RSubConst(f64),
    MulConst(f64),
    DivConst(f64),
    RDivConst(f64),
    Neg,
    Sqr,
    Cube,
    Recip,
    Powi(i32),
    PowConst(f64),
    Sqrt,
    Fun1(Fn1),
    Fun2(Fn2),
    /// `Fun2` with swapped operands: `f(top, popped)`.
    Fun2Rev(Fn2),
}

#[inline]
fn fn1(f: Fn1, x: f64) -> f64 {
    match f {
        Fn1::Sin => x.sin(),
        Fn1::Cos => x.cos(),
        Fn1::Tan => x.tan(),
        Fn1::Asin => x.asin(),
        Fn1::Acos => x.acos(),
        Fn1::Atan => x.atan(),
        Fn1::Sinh => x.sinh(),
        Fn1::Cosh => x.cosh(),
        Fn1::Tanh => x.tanh(),
        Fn1::Exp => x.exp(),
        Fn1::Ln => x.ln(),
        Fn1::Log10 => x.log10(),
        Fn1::Abs => x.abs(),
        Fn1::Sign => sign(x),
    }
}

fn ifn1(f: Fn1, x: Interval) -> Interval {
    match f {
        Fn1::Sin => x.sin(),
        Fn1::Cos => x.cos(),
        Fn1::Tan => x.tan(),
        Fn1::Asin => x.asin(),
        Fn1::Acos => x.acos(),
        Fn1::Atan => x.atan(),
        Fn1::Sinh => x.sinh(),
        Fn1::Cosh => x.cosh(),
        Fn1::Tanh => x.tanh(),
        Fn1::Exp => x.exp(),
        Fn1::Ln => x.ln(),
        Fn1::Log10 => x.log10(),
        Fn1::Abs => x.abs(),
        Fn1::Sign => x.sign(),
    }
}

#[inline]
fn fn2(f: Fn2, a: f64, b: f64) -> f64 {
    match f {
        Fn2::Pow => a.powf(b),
        Fn2::Min => a.min(b),
        Fn2::Max => a.max(b),
        Fn2::Atan2 => a.atan2(b),
    }
}

pub(crate) fn ifn2(f: Fn2, a: Interval, b: Interval) -> Interval {
    match f {
        Fn2::Pow => a.pow(b),
        Fn2::Min => a.min(b),
        Fn2::Max => a.max(b),
        Fn2::Atan2 => a.atan2(b),
    }
}

/// Applies a unary instruction (no stack access) to a point value.
#[inline(always)]
fn unary_point(op: Op, x: f64) -> f64 {
    match op {
        Op::Neg => -x,
        Op::Sqr => x * x,
        Op::Cube => x * x * x,
        Op::Recip => 1.0 / x,
        Op::Powi(n) => powi_f64(x, n),
        Op::PowConst(c) => x.powf(c),
        Op::Sqrt => x.sqrt(),
        Op::Fun1(f) => fn1(f, x),
        _ => unreachable!("not a unary instruction: {op:?}"),
    }
}

/// Applies a unary instruction to an interval; `c` is the enclosure of the
/// instruction's constant (for `PowConst`).
pub(crate) fn unary_interval(op: Op, x: Interval, c: Interval) -> Interval {
    match op {
        Op::Neg => -x,
        Op::Sqr => x.sqr(),
        Op::Cube => x.powi(3),
        Op::Recip => x.recip(),
        Op::Powi(n) => x.powi(n),
        Op::PowConst(_) => x.pow(c),
        Op::Sqrt => x.sqrt(),
        Op::Fun1(f) => ifn1(f, x),
        _ => unreachable!("not a unary instruction: {op:?}"),
    }
}

/// What the interval tape walk ([`Program::eval_interval`],
/// [`Program::undefined_on`]) calls around its instructions: before each
/// instruction that may leave a domain (`unary` with the top of the stack and
/// the instruction's constant, `binary` with the operands in the order of
/// the operation: `a / b`, `f(a, b)`), and after every instruction with its
/// result. An `Err` stops the walk. The walk is monomorphised per `Watch`,
/// so [`Unwatched`] (whose `Stop` cannot be built) costs nothing.
pub(crate) trait Watch {
    /// Why the walk stopped.
    type Stop;
    /// Before the unary instruction `op` at tape index `at` on `x`; `c` is
    /// the constant of `PowConst` (else empty).
    fn unary(&mut self, at: usize, op: Op, x: Interval, c: Interval) -> Result<(), Self::Stop>;
    /// Before the binary instruction `op` at `at` on `a` and `b`.
    fn binary(&mut self, at: usize, op: Op, a: Interval, b: Interval) -> Result<(), Self::Stop>;
    /// After the instruction `op` at `at`, whose result is `r`.
    fn result(&mut self, at: usize, op: Op, r: Interval) -> Result<(), Self::Stop>;
}

/// The walk of [`Program::eval_interval`]: no checks.
pub(crate) struct Unwatched;

impl Watch for Unwatched {
    type Stop = std::convert::Infallible;
    #[inline(always)]
    fn unary(&mut self, _: usize, _: Op, _: Interval, _: Interval) -> Result<(), Self::Stop> {
        Ok(())
    }
    #[inline(always)]
    fn binary(&mut self, _: usize, _: Op, _: Interval, _: Interval) -> Result<(), Self::Stop> {
        Ok(())
    }
    #[inline(always)]
    fn result(&mut self, _: usize, _: Op, _: Interval) -> Result<(), Self::Stop> {
        Ok(())
    }
}

/// Stack sizes of the fixed-size buffers used by the evaluators; deeper
/// programs use a heap-allocated stack.
const SMALL_STACK: usize = 8;
const LARGE_STACK: usize = 64;

/// A compiled expression: a flat, constant-folded instruction tape for a
/// stack machine, evaluated by [`eval`](Program::eval) on points and by
/// [`eval_interval`](Program::eval_interval) on boxes.
///
/// Input slices are indexed like the `vars` slice given to
/// [`Ast::compile`]. Cheap to clone; `Send + Sync`.
#[derive(Clone, Debug)]
pub struct Program {
    /// The canonical tape, for interval evaluation.
    ops: Vec<Op>,
    /// Enclosures of the constants of `ops`, in tape order.
    iconsts: Vec<Interval>,
    /// `ops` with frequent pairs fused, for point evaluation; checked by
    /// [`point::checked_depth`] (its invariants make [`point::run`] safe).
    tape: Vec<PointOp>,
    /// Maximum number of values below `top` during evaluation (of either
    /// tape: fusing pairs never changes the stack's high-water mark).
    depth: usize,
    n_inputs: usize,
    used: Vec<usize>,
}

impl Program {
    /// Evaluates the expression at the point `x` (`x[i]` is the value of
    /// `vars[i]`).
    ///
    /// This is the hot path: no allocation (unless the expression needs an
    /// operand stack deeper than 64), no initialisation of the stack, a
    /// single pass over the fused tape without bounds checks.
    ///
    /// # Panics
    ///
    /// If `x.len()` is smaller than [`n_inputs`](Program::n_inputs).
    #[inline]
    pub fn eval(&self, x: &[f64]) -> f64 {
        assert!(x.len() >= self.n_inputs, "Program::eval: {} inputs given, {} expected", x.len(), self.n_inputs);
        if let [op] = *self.tape {
            if let Some(v) = point::eval_lone(op, x) {
                return v;
            }
        }
        // SAFETY: `compile` checked `tape` with `point::checked_depth` for
        // `n_inputs <= x.len()` (asserted above) and no outputs, and stored
        // its depth.
        unsafe { run_point(&self.tape, self.depth, x, &mut []) }
    }

    /// Evaluates the expression on the box `x` (`x[i]` is the range of
    /// `vars[i]`).
    ///
    /// The result contains the value of the expression at every point of
    /// the box (see [`Interval`] for the precise semantics, including empty
    /// results for boxes outside the domain). Constants that are not exact
    /// `f64` values (`pi`, folded `1/3`, `sin(1)`, ...) are enclosed by
    /// intervals. No allocation unless the operand stack is deeper than 64.
    ///
    /// # Panics
    ///
    /// If `x.len()` is smaller than [`n_inputs`](Program::n_inputs).
    pub fn eval_interval(&self, x: &[Interval]) -> Interval {
        assert!(x.len() >= self.n_inputs, "Program::eval_interval: {} inputs given, {} expected", x.len(), self.n_inputs);
        match self.walk_interval(x, &mut Unwatched) {
            Ok(v) => v,
            Err(never) => match never {},
        }
    }

    /// The interval tape walk, with `watch` called around the instructions (see [`Watch`]);
    /// monomorphised, so that [`Unwatched`] costs nothing.
    #[inline(always)]
    fn run_interval<W: Watch>(&self, x: &[Interval], stack: &mut [Interval], watch: &mut W) -> Result<Interval, W::Stop> {
        let mut top = Interval::point(0.0);
        let mut sp = 0;
        let mut consts = self.iconsts.iter().copied();
        let mut next_const = || consts.next().expect("interval constant table out of sync");
        for (at, &op) in self.ops.iter().enumerate() {
            match op {
                Op::LoadVar(i) => top = x[i as usize],
                Op::PushVar(i) => {
                    stack[sp] = top;
                    sp += 1;
                    top = x[i as usize];
                }
                Op::LoadConst(_) => top = next_const(),
                Op::PushConst(_) => {
                    stack[sp] = top;
                    sp += 1;
                    top = next_const();
                }
                Op::Add | Op::Sub | Op::Mul | Op::Div => {
                    sp -= 1;
                    watch.binary(at, op, stack[sp], top)?;
                    top = arith_interval(op, stack[sp], top);
                }
                Op::AddVar(i) => top = top + x[i as usize],
                Op::SubVar(i) => top = top - x[i as usize],
                Op::RSubVar(i) => top = x[i as usize] - top,
                Op::MulVar(i) => top = top * x[i as usize],
                Op::DivVar(i) => {
                    watch.binary(at, op, top, x[i as usize])?;
                    top = top / x[i as usize];
                }
                Op::RDivVar(i) => {
                    watch.binary(at, op, x[i as usize], top)?;
                    top = x[i as usize] / top;
                }
                Op::AddConst(_) => top = top + next_const(),
                Op::SubConst(_) => top = top - next_const(),
                Op::RSubConst(_) => top = next_const() - top,
                Op::MulConst(_) => top = top * next_const(),
                Op::DivConst(_) => {
                    let c = next_const();
                    watch.binary(at, op, top, c)?;
                    top = top / c;
                }
                Op::RDivConst(_) => {
                    let c = next_const();
                    watch.binary(at, op, c, top)?;
                    top = c / top;
                }
                Op::PowConst(_) => {
                    let c = next_const();
                    watch.unary(at, op, top, c)?;
                    top = top.pow(c);
                }
                Op::Fun2(f) => {
                    sp -= 1;
                    watch.binary(at, op, stack[sp], top)?;
                    top = ifn2(f, stack[sp], top);
                }
                Op::Fun2Rev(f) => {
                    sp -= 1;
                    watch.binary(at, op, top, stack[sp])?;
                    top = ifn2(f, top, stack[sp]);
                }
                _ => {
                    watch.unary(at, op, top, Interval::EMPTY)?;
                    top = unary_interval(op, top, Interval::EMPTY);
                }
            }
            watch.result(at, op, top)?;
        }
        Ok(top)
    }

    /// Runs the interval tape with `watch`, on a stack of the right size.
    fn walk_interval<W: Watch>(&self, x: &[Interval], watch: &mut W) -> Result<Interval, W::Stop> {
        let zero = Interval::point(0.0);
        if self.depth <= SMALL_STACK {
            self.run_interval(x, &mut [zero; SMALL_STACK], watch)
        } else if self.depth <= LARGE_STACK {
            self.run_interval(x, &mut [zero; LARGE_STACK], watch)
        } else {
            self.run_interval(x, &mut vec![zero; self.depth], watch)
        }
    }

    /// The canonical tape and its interval constants, for
    /// [`TaylorProgram`](crate::TaylorProgram).
    pub(crate) fn interval_tape(&self) -> (&[Op], &[Interval]) {
        (&self.ops, &self.iconsts)
    }

    /// `Some(value)` if the expression is a constant (after folding).
    pub fn is_constant(&self) -> Option<f64> {
        match self.ops.as_slice() {
            [Op::LoadConst(c)] => Some(*c),
            _ => None,
        }
    }

    /// Whether the expression reads input `index`.
    pub fn uses(&self, index: usize) -> bool {
        self.used.binary_search(&index).is_ok()
    }

    /// Indices of the inputs the expression reads, ascending.
    pub fn used_vars(&self) -> &[usize] {
        &self.used
    }

    /// Minimum length of the input slices: the length of `vars` at compile
    /// time.
    pub fn n_inputs(&self) -> usize {
        self.n_inputs
    }

    /// Number of instructions on the tape.
    pub fn n_instructions(&self) -> usize {
        self.ops.len()
    }

    /// Maximum operand-stack depth (values held besides the top-of-stack
    /// register) reached during evaluation.
    pub fn stack_depth(&self) -> usize {
        self.depth
    }
}

/// Runs a point tape with a stack of at least `depth` uninitialised slots.
///
/// # Safety
///
/// As [`point::run`] without the stack condition: `tape` passed
/// `point::checked_depth` with a result of `depth`, at most `x.len()`
/// inputs and at most `out.len()` outputs.
#[inline(always)]
unsafe fn run_point(tape: &[PointOp], depth: usize, x: &[f64], out: &mut [f64]) -> f64 {
    let uninit = MaybeUninit::uninit();
    if depth <= SMALL_STACK {
        point::run(tape, x, &mut [uninit; SMALL_STACK], out)
    } else if depth <= LARGE_STACK {
        point::run(tape, x, &mut [uninit; LARGE_STACK], out)
    } else {
        point::run(tape, x, &mut vec![uninit; depth], out)
    }
}

/// Several programs over the same inputs evaluated in one pass, such as the
/// components of a vector field: one input check and one tape for all
/// outputs.
///
/// ```
/// use selftrig_expr::{compile, ProgramSet};
///
/// let vars = ["x1", "x2", "u"];
/// let f = ["x2", "-x1 + u"].map(|s| compile(s, &vars).unwrap());
/// let set = ProgramSet::new(&f);
/// let mut dx = [0.0; 2];
/// set.eval_into(&[1.0, 2.0, 0.5], &mut dx);
/// assert_eq!(dx, [2.0, -0.5]);
/// ```
#[derive(Clone, Debug)]
pub struct ProgramSet {
    /// Outputs of one-instruction programs on inputs only, evaluated inline
    /// by [`point::eval_lone`]: `(output, instruction)`.
    lone: Vec<(usize, PointOp)>,
    /// The other programs' point tapes, each followed by a store of its
    /// output.
    tape: Vec<PointOp>,
    depth: usize,
    n_inputs: usize,
    n_outputs: usize,
}

impl ProgramSet {
    /// The set evaluating `programs[k]` into output `k`.
    pub fn new(programs: &[Program]) -> ProgramSet {
        let (mut lone, mut tape) = (Vec::new(), Vec::new());
        for (k, p) in programs.iter().enumerate() {
            match *p.tape {
                [op] if point::is_lone(op) => {
                    lone.push((k, op));
                }
                _ => {
                    tape.extend_from_slice(&p.tape);
                    let k = u32::try_from(k).expect("fewer than 2^32 programs");
                    tape.push(PointOp::Store(k));
                }
            }
        }
        let n_inputs = programs.iter().map(Program::n_inputs).max().unwrap_or(0);
        let depth = point::checked_depth(&tape, n_inputs, programs.len());
        ProgramSet { lone, tape, depth, n_inputs, n_outputs: programs.len() }
    }

    /// Evaluates every program at `x`: `out[k]` is `programs[k].eval(x)`,
    /// bit for bit.
    ///
    /// # Panics
    ///
    /// If `x` is shorter than [`n_inputs`](ProgramSet::n_inputs) or `out`
    /// shorter than [`len`](ProgramSet::len).
    #[inline]
    pub fn eval_into(&self, x: &[f64], out: &mut [f64]) {
        assert!(
            x.len() >= self.n_inputs && out.len() >= self.n_outputs,
            "ProgramSet::eval_into: {} inputs and {} outputs given, {} and {} expected",
            x.len(),
            out.len(),
            self.n_inputs,
            self.n_outputs
        );
        for &(k, op) in &self.lone {
            if let Some(v) = point::eval_lone(op, x) {
                out[k] = v;
            }
        }
        if !self.tape.is_empty() {
            // SAFETY: `new` checked `tape` with `point::checked_depth` for
            // `n_inputs` inputs and `n_outputs` outputs (both asserted
            // above) and stored its depth.
            unsafe { run_point(&self.tape, self.depth, x, out) };
        }
    }

    /// Number of programs (outputs).
    pub fn len(&self) -> usize {
        self.n_outputs
    }

    /// Whether the set has no programs.
    pub fn is_empty(&self) -> bool {
        self.n_outputs == 0
    }

    /// Minimum length of the input slices: the largest
    /// [`Program::n_inputs`] of the set.
    pub fn n_inputs(&self) -> usize {
        self.n_inputs
    }
}

fn arith_point(op: Op, a: f64, b: f64) -> f64 {
    match op {
        Op::Add => a + b,
        Op::Sub => a - b,
        Op::Mul => a * b,
        Op::Div => a / b,
        _ => unreachable!("not an arithmetic instruction: {op:?}"),
    }
}

pub(crate) fn arith_interval(op: Op, a: Interval, b: Interval) -> Interval {
    match op {
        Op::Add => a + b,
        Op::Sub => a - b,
        Op::Mul => a * b,
        Op::Div => a / b,
        _ => unreachable!("not an arithmetic instruction: {op:?}"),
    }
}

/// A compile-time value: a folded constant (its `f64` value and an enclosure
/// of the real value), a variable not yet loaded, or a value already
/// computed into the top-of-stack register.
#[derive(Clone, Copy, Debug)]
enum Val {
    Const(f64, Interval),
    Var(u32),
    Top,
}

struct Compiler<'a> {
    vars: &'a [&'a str],
    ops: Vec<Op>,
    iconsts: Vec<Interval>,
    /// Values currently live on the machine (stack plus top).
    live: usize,
    depth: usize,
    /// The error that stopped compilation.
    error: Option<ExprError>,
}

impl Compiler<'_> {
    fn emit(&mut self, op: Op) {
        self.ops.push(op);
    }

    fn emit_const(&mut self, op: Op, enclosure: Interval) {
        self.ops.push(op);
        self.iconsts.push(enclosure);
    }

    /// Makes `v` the top value (loading it if deferred).
    fn materialize(&mut self, v: Val) {
        let push = self.live > 0;
        match v {
            Val::Top => return,
            Val::Var(i) => self.emit(if push { Op::PushVar(i) } else { Op::LoadVar(i) }),
            Val::Const(c, e) => self.emit_const(if push { Op::PushConst(c) } else { Op::LoadConst(c) }, e),
        }
        self.live += 1;
        self.depth = self.depth.max(self.live - 1);
    }

    /// A stack instruction popping one value.
    fn emit_pop(&mut self, op: Op) {
        self.emit(op);
        self.live -= 1;
    }

    /// Applies a unary instruction to `v`, folding constants.
    fn unary(&mut self, op: Op, v: Val, c: Interval) -> Val {
        if let Val::Const(p, e) = v {
            return Val::Const(unary_point(op, p), unary_interval(op, e, c));
        }
        self.materialize(v);
        if let Op::PowConst(_) = op {
            self.emit_const(op, c);
        } else {
            self.emit(op);
        }
        Val::Top
    }

    fn arith(&mut self, op: BinOp, l: Val, r: Val) -> Val {
        let stack_op = match op {
            BinOp::Add => Op::Add,
            BinOp::Sub => Op::Sub,
            BinOp::Mul => Op::Mul,
            BinOp::Div => Op::Div,
            BinOp::Pow => unreachable!("powers are compiled separately"),
        };
        match (l, r) {
            (Val::Const(a, ea), Val::Const(b, eb)) => Val::Const(arith_point(stack_op, a, b), arith_interval(stack_op, ea, eb)),
            (l, Val::Var(j)) => {
                self.materialize(l);
                self.emit(match op {
                    BinOp::Add => Op::AddVar(j),
                    BinOp::Sub => Op::SubVar(j),
                    BinOp::Mul => Op::MulVar(j),
                    _ => Op::DivVar(j),
                });
                Val::Top
            }
            (l, Val::Const(c, e)) => {
                self.materialize(l);
                let op = match op {
                    BinOp::Add => Op::AddConst(c),
                    BinOp::Sub => Op::SubConst(c),
                    BinOp::Mul => Op::MulConst(c),
                    _ => Op::DivConst(c),
                };
                self.emit_const(op, e);
                Val::Top
            }
            // `r` is already on top, `l` was deferred: use the reversed
            // forms (addition and multiplication commute exactly).
            (Val::Var(i), Val::Top) => {
                self.emit(match op {
                    BinOp::Add => Op::AddVar(i),
                    BinOp::Sub => Op::RSubVar(i),
                    BinOp::Mul => Op::MulVar(i),
                    _ => Op::RDivVar(i),
                });
                Val::Top
            }
            (Val::Const(c, e), Val::Top) => {
                let op = match op {
                    BinOp::Add => Op::AddConst(c),
                    BinOp::Sub => Op::RSubConst(c),
                    BinOp::Mul => Op::MulConst(c),
                    _ => Op::RDivConst(c),
                };
                self.emit_const(op, e);
                Val::Top
            }
            (Val::Top, Val::Top) => {
                self.emit_pop(stack_op);
                Val::Top
            }
        }
    }

    /// A binary function of `l` and `r` evaluated on the stack.
    fn binary_fn(&mut self, f: Fn2, l: Val, r: Val) -> Val {
        match (l, r) {
            (Val::Const(a, ea), Val::Const(b, eb)) => Val::Const(fn2(f, a, b), ifn2(f, ea, eb)),
            (Val::Var(_) | Val::Const(..), Val::Top) => {
                self.materialize(l);
                self.emit_pop(Op::Fun2Rev(f));
                Val::Top
            }
            _ => {
                self.materialize(l);
                self.materialize(r);
                self.emit_pop(Op::Fun2(f));
                Val::Top
            }
        }
    }

    fn power(&mut self, base: Val, exp: Val) -> Val {
        if let Val::Const(c, e) = exp {
            // Specialise exact constant exponents.
            let op = if e.is_point() {
                match c {
                    1.0 => return base,
                    2.0 => Op::Sqr,
                    3.0 => Op::Cube,
                    -1.0 => Op::Recip,
                    0.5 => Op::Sqrt,
                    _ if c.fract() == 0.0 && c.abs() <= f64::from(i32::MAX) => Op::Powi(c as i32),
                    _ => Op::PowConst(c),
                }
            } else {
                Op::PowConst(c)
            };
            return self.unary(op, base, e);
        }
        self.binary_fn(Fn2::Pow, base, exp)
    }

    /// Compiles a subtree; `None` after recording an error in `self.error`.
    /// Kept small (helpers out of line, no `Result` temporaries) because it
    /// recurses once per tree level.
    fn node(&mut self, ast: &Ast) -> Option<Val> {
        match ast {
            Ast::Num(v) => Some(Val::Const(*v, Interval::point(*v))),
            Ast::Var { name, pos } => self.variable(name, *pos),
            Ast::Neg(x) => {
                let v = self.node(x)?;
                Some(self.unary(Op::Neg, v, Interval::EMPTY))
            }
            Ast::Binary { op, lhs, rhs } => {
                let l = self.node(lhs)?;
                let r = self.node(rhs)?;
                Some(match op {
                    BinOp::Pow => self.power(l, r),
                    _ => self.arith(*op, l, r),
                })
            }
            Ast::Call { func, args, pos } => self.call(*func, args, *pos),
        }
    }

    #[inline(never)]
    fn fail(&mut self, kind: ErrorKind, pos: usize) -> Option<Val> {
        self.error = Some(ExprError::new(kind, pos));
        None
    }

    #[inline(never)]
    fn variable(&mut self, name: &str, pos: usize) -> Option<Val> {
        match self.vars.iter().position(|v| *v == name) {
            Some(i) => Some(Val::Var(i as u32)),
            // f64 PI is below pi, its successor above.
            None if name == "pi" => Some(Val::Const(PI, Interval::new(PI, next_up(PI)))),
            None => {
                let kind = ErrorKind::UnknownVariable { name: name.to_string() };
                self.fail(kind, pos)
            }
        }
    }

    #[inline(never)]
    fn call(&mut self, func: Func, args: &[Ast], pos: usize) -> Option<Val> {
        if args.len() != func.arity() {
            let kind = ErrorKind::WrongArity { name: func.name().to_string(), expected: func.arity(), got: args.len() };
            return self.fail(kind, pos);
        }
        let a = self.node(&args[0])?;
        let Some(f1) = Fn1::of(func) else {
            if func == Func::Sqrt {
                return Some(self.unary(Op::Sqrt, a, Interval::EMPTY));
            }
            let b = self.node(&args[1])?;
            let f2 = match func {
                Func::Min => Fn2::Min,
                Func::Max => Fn2::Max,
                _ => Fn2::Atan2,
            };
            return Some(self.binary_fn(f2, a, b));
        };
        Some(self.unary(Op::Fun1(f1), a, Interval::EMPTY))
    }
}

impl Ast {
    /// Compiles the expression for the variables `vars`: the identifier
    /// `vars[i]` reads input `x[i]` of [`Program::eval`].
    ///
    /// The identifier `pi` is the constant pi unless `pi` is in `vars`.
    /// Constant subexpressions are folded (the point value with the same
    /// `f64` operations the tape would perform, the interval value
    /// rigorously). Integer exponents become multiplications (`x^2`, `x^3`)
    /// or binary powering, `x^-1` a reciprocal and `x^0.5` a square root.
    ///
    /// # Errors
    ///
    /// [`ErrorKind::UnknownVariable`] at the position of the first
    /// identifier (in source order) that is not in `vars`, and
    /// [`ErrorKind::WrongArity`] for malformed hand-built calls.
    pub fn compile(&self, vars: &[&str]) -> Result<Program, ExprError> {
        let mut c = Compiler { vars, ops: Vec::new(), iconsts: Vec::new(), live: 0, depth: 0, error: None };
        let Some(v) = c.node(self) else {
            return Err(c.error.take().expect("compile error recorded"));
        };
        c.materialize(v);
        debug_assert_eq!(c.live, 1);
        let mut used: Vec<usize> = c
            .ops
            .iter()
            .filter_map(|op| match *op {
                Op::LoadVar(i) | Op::PushVar(i) | Op::AddVar(i) | Op::SubVar(i) | Op::RSubVar(i) | Op::MulVar(i) | Op::DivVar(i) | Op::RDivVar(i) => {
                    Some(i as usize)
                }
                _ => None,
            })
            .collect();
        used.sort_unstable();
        used.dedup();
        let tape = point::fuse(&c.ops);
        let depth = point::checked_depth(&tape, vars.len(), 0);
        debug_assert_eq!(depth, c.depth);
        Ok(Program { ops: c.ops, iconsts: c.iconsts, tape, depth, n_inputs: vars.len(), used })
    }
}

/// Parses `src` and compiles it for the variables `vars` (see
/// [`Ast::compile`]).
///
/// ```
/// let p = selftrig_expr::compile("-x1*x2 - 2*x2*x3 - x1 - x3", &["x1", "x2", "x3"]).unwrap();
/// assert_eq!(p.eval(&[1.0, 2.0, 3.0]), -2.0 - 12.0 - 1.0 - 3.0);
/// ```
pub fn compile(src: &str, vars: &[&str]) -> Result<Program, ExprError> {
    crate::parse(src)?.compile(vars)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ops(src: &str, vars: &[&str]) -> Vec<Op> {
        compile(src, vars).unwrap().ops
    }

    #[test]
    fn fused_instructions() {
        assert_eq!(ops("u2 + w", &["u2", "w"]), [Op::LoadVar(0), Op::AddVar(1)]);
        assert_eq!(
            ops("-x1*x2 - 2*x2*x3 - x1 - x3", &["x1", "x2", "x3"]),
            [Op::LoadVar(0), Op::Neg, Op::MulVar(1), Op::PushConst(2.0), Op::MulVar(1), Op::MulVar(2), Op::Sub, Op::SubVar(0), Op::SubVar(2),]
        );
        assert_eq!(ops("1 - x", &["x"]), [Op::LoadConst(1.0), Op::SubVar(0)]);
        assert_eq!(ops("sin(x) - 1", &["x"]), [Op::LoadVar(0), Op::Fun1(Fn1::Sin), Op::SubConst(1.0)]);
        assert_eq!(ops("1 - sin(x)", &["x"]), [Op::LoadVar(0), Op::Fun1(Fn1::Sin), Op::RSubConst(1.0)]);
        assert_eq!(ops("x^2", &["x"]), [Op::LoadVar(0), Op::Sqr]);
        assert_eq!(ops("x^0.5", &["x"]), [Op::LoadVar(0), Op::Sqrt]);
        assert_eq!(ops("x^5", &["x"]), [Op::LoadVar(0), Op::Powi(5)]);
        assert_eq!(ops("x^-1", &["x"]), [Op::LoadVar(0), Op::Recip]);
        assert_eq!(ops("2*3 + 1", &[]), [Op::LoadConst(7.0)]);
    }

    /// The canonical tape run as before fusion (the evaluator of the point
    /// tape's first version), the reference for bit-for-bit agreement.
    fn eval_canonical(p: &Program, x: &[f64]) -> f64 {
        let (mut top, mut stack) = (0.0, Vec::new());
        for &op in &p.ops {
            match op {
                Op::LoadVar(i) => top = x[i as usize],
                Op::LoadConst(c) => top = c,
                Op::PushVar(i) => stack.push(std::mem::replace(&mut top, x[i as usize])),
                Op::PushConst(c) => stack.push(std::mem::replace(&mut top, c)),
                Op::Add | Op::Sub | Op::Mul | Op::Div => {
                    top = arith_point(op, stack.pop().unwrap(), top);
                }
                Op::AddVar(i) => top += x[i as usize],
                Op::SubVar(i) => top -= x[i as usize],
                Op::RSubVar(i) => top = x[i as usize] - top,
                Op::MulVar(i) => top *= x[i as usize],
                Op::DivVar(i) => top /= x[i as usize],
                Op::RDivVar(i) => top = x[i as usize] / top,
                Op::AddConst(c) => top += c,
                Op::SubConst(c) => top -= c,
                Op::RSubConst(c) => top = c - top,
                Op::MulConst(c) => top *= c,
                Op::DivConst(c) => top /= c,
                Op::RDivConst(c) => top = c / top,
                Op::Fun2(f) => top = fn2(f, stack.pop().unwrap(), top),
                Op::Fun2Rev(f) => top = fn2(f, top, stack.pop().unwrap()),
                _ => top = unary_point(op, top),
            }
        }
        assert!(stack.is_empty());
        top
    }

    #[test]
    fn point_tape_matches_the_canonical_tape_bit_for_bit() {
        // Rust leaves the payload and sign of a NaN result unspecified when
        // operands are NaN (LLVM commutes sums and products), so NaNs agree
        // as NaNs; every other result agrees bit for bit, signed zeros too.
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
        let nan = |payload: u64| f64::from_bits(0x7ff8_0000_0000_0000 | payload);
        let specials = [0.0, -0.0, 1.0, -2.5, 1e300, 5e-324, f64::INFINITY, nan(1), nan(2), -nan(3)];
        let vars = ["x1", "x2", "x3", "u1", "u2", "w", "eta"];
        let sources = [
            "u1",
            "u2 + w",
            "eta*x1*x2",
            "-x1*x2 - 2*x2*x3 - x1 - x3",
            "2*x1*x2*x3 + 3*x3^2 - x2",
            "x1 - x2 + (x3 - x1) + x2/x3 + (x1/x2)*(u1 - u2)",
            "w - (u1 - x1) - x2/(x3/u2) - (1 - x1)*(2/x2)",
            "(x1*x2)*(x3*u1) + -x1*(-x2 + x1^2) - 3*(x2^2*x3^2)",
            "x1 + x2 + x3 + (u1 + u2 + w) - x1 - x2 - x3*x1*x2*eta",
            "x1*x2 + x3*u1 - u2*w - 2*x1 + 3*x2 - 0.5*x3*(x1 + x2)",
            "x1^4 - x2^5 + x3^6 + u1^-2 - u2^-3 + w^9 + eta^0 + x1^-7",
            "atan2(x1, x2*x3) + min(x1 - x2, x3) - max(2*x1, u1/u2) + pow(x1, x2)",
            "sin(x1)*x2 + x3*cos(u1) - sqrt(x1*x1 + x2^2) + exp(-x3^2)",
        ];
        for src in sources {
            let p = compile(src, &vars).unwrap();
            for k in 0..4000usize {
                let x: Vec<f64> = (0..vars.len()).map(|v| specials[(k * 7 + v * 3 + k / 10 * v) % specials.len()]).collect();
                let (got, want) = (p.eval(&x), eval_canonical(&p, &x));
                assert!(same(got, want), "{src} at {x:?}: {got:e} vs {want:e}");
            }
        }
    }

    #[test]
    fn frequent_pairs_are_fused() {
        let tape = |src: &str, vars: &[&str]| compile(src, vars).unwrap().tape;
        use PointOp as P;
        let field = ["x1", "x2", "x3", "u1", "u2", "w", "eta"];
        assert_eq!(tape("u2 + w", &field), [P::LoadAddVV(4, 5)]);
        assert_eq!(tape("eta*x1*x2", &field), [P::LoadMulVVV(6, 0, 1)]);
        assert_eq!(tape("-x1*x2 - 2*x2*x3 - x1 - x3", &field), [P::LoadNegMulVV(0, 1), P::PushMulCV(2.0, 1), P::MulVarSub(2), P::SubVV(0, 2)]);
        assert_eq!(tape("2*x1*x2*x3 + 3*x3^2 - x2", &field), [P::LoadMulCV(2.0, 0), P::MulVV(1, 2), P::PushSqrV(2), P::MulConstAdd(3.0), P::SubVar(1)]);
        assert_eq!(tape("1 - x1/x2", &field), [P::LoadDivVV(0, 1), P::RSubConst(1.0)]);
        assert_eq!(tape("x1*x2 - x3/u1", &field), [P::LoadMulVV(0, 1), P::PushDivVV(2, 3), P::Sub]);
    }

    #[test]
    fn depth_is_tracked() {
        let p = compile("a*b + c*d", &["a", "b", "c", "d"]).unwrap();
        assert_eq!(p.stack_depth(), 1);
        assert_eq!(compile("u2 + w", &["u2", "w"]).unwrap().stack_depth(), 0);
    }
}
