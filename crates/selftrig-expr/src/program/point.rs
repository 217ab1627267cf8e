//! The point tape: the instructions of [`Op`] with frequent pairs fused, and
//! its evaluator without bounds checks or stack initialisation.
//!
//! A fused instruction performs exactly the floating-point operations of the
//! pair it replaces, in the same order and with the same operand order
//! (`x[i] * x[j]` stays `x[i] * x[j]`, never `x[j] * x[i]`), so the point
//! tape returns the bits of the canonical tape for every input, NaN payloads
//! included. Interval evaluation keeps the canonical tape and its constant
//! table.

use std::mem::MaybeUninit;

use super::{fn1, fn2, Fn1, Fn2, Op};
use crate::interval::powi_f64;

/// One instruction of the point tape. The first group mirrors [`Op`]; the
/// fused group names the pair it replaces, `i` and `j` indexing the inputs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum PointOp {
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
    Fun2Rev(Fn2),
    /// `LoadVar(i), AddVar(j)`: `top = x[i] + x[j]`.
    LoadAddVV(u32, u32),
    /// `LoadVar(i), SubVar(j)` or `LoadVar(j), RSubVar(i)`: `x[i] - x[j]`.
    LoadSubVV(u32, u32),
    /// `LoadVar(i), MulVar(j)`: `x[i] * x[j]`.
    LoadMulVV(u32, u32),
    /// `LoadVar(i), DivVar(j)` or `LoadVar(j), RDivVar(i)`: `x[i] / x[j]`.
    LoadDivVV(u32, u32),
    /// The `Load..VV` forms after pushing `top`.
    PushAddVV(u32, u32),
    PushSubVV(u32, u32),
    PushMulVV(u32, u32),
    PushDivVV(u32, u32),
    /// `LoadConst(c), MulVar(j)`: `c * x[j]`.
    LoadMulCV(f64, u32),
    /// `PushConst(c), MulVar(j)`.
    PushMulCV(f64, u32),
    /// `LoadVar(i), Neg`: `-x[i]`.
    LoadNegV(u32),
    /// `LoadVar(i), Sqr`: `x[i] * x[i]`.
    LoadSqrV(u32),
    /// `PushVar(i), Sqr`.
    PushSqrV(u32),
    /// `LoadMulVV(i, j), MulVar(k)`: `x[i] * x[j] * x[k]`.
    LoadMulVVV(u32, u32, u32),
    /// `LoadNegV(i), MulVar(j)`: `-x[i] * x[j]`.
    LoadNegMulVV(u32, u32),
    /// `MulVar(i), Add`: `top * x[i] + popped`.
    MulVarAdd(u32),
    /// `MulVar(i), Sub`: `popped - top * x[i]`.
    MulVarSub(u32),
    /// `MulConst(c), Add`: `top * c + popped`.
    MulConstAdd(f64),
    /// `MulConst(c), Sub`: `popped - top * c`.
    MulConstSub(f64),
    /// `MulVar(i), MulVar(j)`: `top * x[i] * x[j]`.
    MulVV(u32, u32),
    /// `AddVar(i), AddVar(j)`: `top + x[i] + x[j]`.
    AddVV(u32, u32),
    /// `SubVar(i), SubVar(j)`: `top - x[i] - x[j]`.
    SubVV(u32, u32),
    /// Writes `top` to output `k` (tapes of a [`ProgramSet`](super::ProgramSet)).
    Store(u32),
}

/// The point tape of the canonical tape `ops`: each instruction alone, or
/// fused with its successor where a fused form exists (left to right,
/// greedily), and the result extended by further successors while
/// [`extended`] allows.
pub(super) fn fuse(ops: &[Op]) -> Vec<PointOp> {
    let mut out = Vec::with_capacity(ops.len());
    let mut rest = ops;
    while !rest.is_empty() {
        let (mut op, mut used) = match fused_pair(rest) {
            Some(op) => (op, 2),
            None => (single(rest[0]), 1),
        };
        while let Some(longer) = rest.get(used).and_then(|&next| extended(op, next)) {
            (op, used) = (longer, used + 1);
        }
        out.push(op);
        rest = &rest[used..];
    }
    out
}

/// The fused form of the point instruction `op` followed by `next`, for
/// the forms built on an already fused pair.
fn extended(op: PointOp, next: Op) -> Option<PointOp> {
    use PointOp as P;
    Some(match (op, next) {
        (P::LoadMulVV(i, j), Op::MulVar(k)) => P::LoadMulVVV(i, j, k),
        (P::LoadNegV(i), Op::MulVar(j)) => P::LoadNegMulVV(i, j),
        _ => return None,
    })
}

/// The fused form of the first two instructions of `ops`, if there is one.
fn fused_pair(ops: &[Op]) -> Option<PointOp> {
    use PointOp as P;
    let [a, b, ..] = *ops else { return None };
    Some(match (a, b) {
        (Op::LoadVar(i), Op::AddVar(j)) => P::LoadAddVV(i, j),
        (Op::LoadVar(i), Op::SubVar(j)) => P::LoadSubVV(i, j),
        (Op::LoadVar(j), Op::RSubVar(i)) => P::LoadSubVV(i, j),
        (Op::LoadVar(i), Op::MulVar(j)) => P::LoadMulVV(i, j),
        (Op::LoadVar(i), Op::DivVar(j)) => P::LoadDivVV(i, j),
        (Op::LoadVar(j), Op::RDivVar(i)) => P::LoadDivVV(i, j),
        (Op::PushVar(i), Op::AddVar(j)) => P::PushAddVV(i, j),
        (Op::PushVar(i), Op::SubVar(j)) => P::PushSubVV(i, j),
        (Op::PushVar(j), Op::RSubVar(i)) => P::PushSubVV(i, j),
        (Op::PushVar(i), Op::MulVar(j)) => P::PushMulVV(i, j),
        (Op::PushVar(i), Op::DivVar(j)) => P::PushDivVV(i, j),
        (Op::PushVar(j), Op::RDivVar(i)) => P::PushDivVV(i, j),
        (Op::LoadConst(c), Op::MulVar(j)) => P::LoadMulCV(c, j),
        (Op::PushConst(c), Op::MulVar(j)) => P::PushMulCV(c, j),
        (Op::LoadVar(i), Op::Neg) => P::LoadNegV(i),
        (Op::LoadVar(i), Op::Sqr) => P::LoadSqrV(i),
        (Op::PushVar(i), Op::Sqr) => P::PushSqrV(i),
        (Op::MulVar(i), Op::MulVar(j)) => P::MulVV(i, j),
        (Op::AddVar(i), Op::AddVar(j)) => P::AddVV(i, j),
        (Op::SubVar(i), Op::SubVar(j)) => P::SubVV(i, j),
        (Op::MulVar(i), Op::Add) => P::MulVarAdd(i),
        (Op::MulVar(i), Op::Sub) => P::MulVarSub(i),
        (Op::MulConst(c), Op::Add) => P::MulConstAdd(c),
        (Op::MulConst(c), Op::Sub) => P::MulConstSub(c),
        _ => return None,
    })
}

/// Whether `op` alone is a tape [`eval_lone`] evaluates.
pub(super) fn is_lone(op: PointOp) -> bool {
    use PointOp as P;
    matches!(op, P::LoadVar(_) | P::LoadAddVV(..) | P::LoadSubVV(..) | P::LoadMulVV(..) | P::LoadMulVVV(..) | P::LoadMulCV(..))
}

/// The value of a one-instruction tape that reads inputs only (`u1`,
/// `u2 + w`, `eta*x1*x2`, `2*x1`), or `None` if `op` needs the machine
/// ([`is_lone`] is false). Inlined where it is called: the tapes of most
/// vector-field components.
#[inline(always)]
pub(super) fn eval_lone(op: PointOp, x: &[f64]) -> Option<f64> {
    use PointOp as P;
    let v = |i: u32| x[i as usize];
    Some(match op {
        P::LoadVar(i) => v(i),
        P::LoadAddVV(i, j) => v(i) + v(j),
        P::LoadSubVV(i, j) => v(i) - v(j),
        P::LoadMulVV(i, j) => v(i) * v(j),
        P::LoadMulVVV(i, j, k) => v(i) * v(j) * v(k),
        P::LoadMulCV(c, j) => c * v(j),
        _ => return None,
    })
}

/// The point instruction of a single canonical instruction.
fn single(op: Op) -> PointOp {
    use PointOp as P;
    match op {
        Op::LoadVar(i) => P::LoadVar(i),
        Op::PushVar(i) => P::PushVar(i),
        Op::LoadConst(c) => P::LoadConst(c),
        Op::PushConst(c) => P::PushConst(c),
        Op::Add => P::Add,
        Op::Sub => P::Sub,
        Op::Mul => P::Mul,
        Op::Div => P::Div,
        Op::AddVar(i) => P::AddVar(i),
        Op::SubVar(i) => P::SubVar(i),
        Op::RSubVar(i) => P::RSubVar(i),
        Op::MulVar(i) => P::MulVar(i),
        Op::DivVar(i) => P::DivVar(i),
        Op::RDivVar(i) => P::RDivVar(i),
        Op::AddConst(c) => P::AddConst(c),
        Op::SubConst(c) => P::SubConst(c),
        Op::RSubConst(c) => P::RSubConst(c),
        Op::MulConst(c) => P::MulConst(c),
        Op::DivConst(c) => P::DivConst(c),
        Op::RDivConst(c) => P::RDivConst(c),
        Op::Neg => P::Neg,
        Op::Sqr => P::Sqr,
        Op::Cube => P::Cube,
        Op::Recip => P::Recip,
        Op::Powi(n) => P::Powi(n),
        Op::PowConst(c) => P::PowConst(c),
        Op::Sqrt => P::Sqrt,
        Op::Fun1(f) => P::Fun1(f),
        Op::Fun2(f) => P::Fun2(f),
        Op::Fun2Rev(f) => P::Fun2Rev(f),
    }
}

impl PointOp {
    /// The input indices the instruction reads.
    fn inputs(self) -> impl Iterator<Item = u32> {
        // At most three indices; `flatten` drops the absent ones.
        use PointOp as P;
        let (a, b) = match self {
            P::LoadVar(i)
            | P::PushVar(i)
            | P::AddVar(i)
            | P::SubVar(i)
            | P::RSubVar(i)
            | P::MulVar(i)
            | P::DivVar(i)
            | P::RDivVar(i)
            | P::LoadMulCV(_, i)
            | P::PushMulCV(_, i)
            | P::LoadNegV(i)
            | P::LoadSqrV(i)
            | P::PushSqrV(i)
            | P::MulVarAdd(i)
            | P::MulVarSub(i) => (Some(i), None),
            P::LoadAddVV(i, j)
            | P::LoadSubVV(i, j)
            | P::LoadMulVV(i, j)
            | P::LoadDivVV(i, j)
            | P::PushAddVV(i, j)
            | P::PushSubVV(i, j)
            | P::PushMulVV(i, j)
            | P::PushDivVV(i, j)
            | P::MulVV(i, j)
            | P::AddVV(i, j)
            | P::SubVV(i, j)
            | P::LoadNegMulVV(i, j) => (Some(i), Some(j)),
            P::LoadMulVVV(i, j, k) => return [Some(i), Some(j), Some(k)].into_iter().flatten(),
            _ => (None, None),
        };
        [a, b, None].into_iter().flatten()
    }

    /// Values pushed below `top` (1), popped (-1) or neither (0).
    fn stack_effect(self) -> isize {
        use PointOp as P;
        match self {
            P::PushVar(_) | P::PushConst(_) | P::PushAddVV(..) | P::PushSubVV(..) | P::PushMulVV(..) | P::PushDivVV(..) | P::PushMulCV(..) | P::PushSqrV(_) => {
                1
            }
            P::Add | P::Sub | P::Mul | P::Div | P::Fun2(_) | P::Fun2Rev(_) | P::MulVarAdd(_) | P::MulVarSub(_) | P::MulConstAdd(_) | P::MulConstSub(_) => -1,
            _ => 0,
        }
    }
}

/// Checks the invariants [`run`] relies on and returns the stack depth the
/// tape needs: every input index is below `n_inputs`, every output index
/// below `n_outputs`, no instruction pops from an empty stack, and the tape
/// ends with the stack empty (the result in `top`).
///
/// # Panics
///
/// If the tape breaks an invariant (a compiler bug).
pub(super) fn checked_depth(tape: &[PointOp], n_inputs: usize, n_outputs: usize) -> usize {
    let (mut live, mut depth) = (0isize, 0isize);
    for &op in tape {
        assert!(op.inputs().all(|i| (i as usize) < n_inputs), "point tape reads beyond {n_inputs} inputs: {op:?}");
        if let PointOp::Store(k) = op {
            assert!((k as usize) < n_outputs, "point tape writes beyond {n_outputs} outputs: {op:?}");
        }
        live += op.stack_effect();
        assert!(live >= 0, "point tape pops an empty stack: {op:?}");
        depth = depth.max(live);
    }
    assert_eq!(live, 0, "point tape leaves {live} values on the stack");
    depth as usize
}

/// `x^n` for the exponents `Powi` meets most, with `n` a constant so that
/// the binary powering of [`powi_f64`] unrolls (same multiplications, same
/// order).
#[inline(always)]
fn powi(x: f64, n: i32) -> f64 {
    match n {
        4 => powi_f64(x, 4),
        5 => powi_f64(x, 5),
        6 => powi_f64(x, 6),
        -2 => powi_f64(x, -2),
        -3 => powi_f64(x, -3),
        _ => powi_f64(x, n),
    }
}

/// The operand stack below `top`: uninitialised slots filled as used.
struct Stack<'a> {
    slots: &'a mut [MaybeUninit<f64>],
    sp: usize,
}

impl Stack<'_> {
    /// Pushes `top` and returns `next`, the new top.
    ///
    /// # Safety
    ///
    /// `sp < slots.len()`.
    #[inline(always)]
    unsafe fn push(&mut self, top: f64, next: f64) -> f64 {
        self.slots.get_unchecked_mut(self.sp).write(top);
        self.sp += 1;
        next
    }

    /// Pops the value pushed last.
    ///
    /// # Safety
    ///
    /// `sp > 0` and the slot below `sp` was written by `push`.
    #[inline(always)]
    unsafe fn pop(&mut self) -> f64 {
        self.sp -= 1;
        self.slots.get_unchecked(self.sp).assume_init()
    }
}

/// Runs the point tape at `x` with the stack `stack`, writing the outputs
/// of `Store` instructions to `out`; returns the final `top`.
///
/// # Safety
///
/// `tape` passed [`checked_depth`] with `n_inputs <= x.len()` and
/// `n_outputs <= out.len()`, and `stack.len()` is at least the depth it
/// returned. Then every `x` and `out` index is in bounds, the stack pointer
/// stays within `0..=depth` (it starts at 0 and follows the stack effects
/// `checked_depth` summed), and every popped slot was written by the push
/// that raised the pointer to it: the conditions of [`Stack`]'s methods.
#[inline]
pub(super) unsafe fn run(tape: &[PointOp], x: &[f64], stack: &mut [MaybeUninit<f64>], out: &mut [f64]) -> f64 {
    use PointOp as P;
    let mut top = 0.0;
    let mut s = Stack { slots: stack, sp: 0 };
    // SAFETY: see the function's contract.
    let v = |i: u32| unsafe { *x.get_unchecked(i as usize) };
    for &op in tape {
        match op {
            P::LoadVar(i) => top = v(i),
            P::PushVar(i) => top = s.push(top, v(i)),
            P::LoadConst(c) => top = c,
            P::PushConst(c) => top = s.push(top, c),
            P::Add => top += s.pop(),
            P::Sub => top = s.pop() - top,
            P::Mul => top *= s.pop(),
            P::Div => top = s.pop() / top,
            P::AddVar(i) => top += v(i),
            P::SubVar(i) => top -= v(i),
            P::RSubVar(i) => top = v(i) - top,
            P::MulVar(i) => top *= v(i),
            P::DivVar(i) => top /= v(i),
            P::RDivVar(i) => top = v(i) / top,
            P::AddConst(c) => top += c,
            P::SubConst(c) => top -= c,
            P::RSubConst(c) => top = c - top,
            P::MulConst(c) => top *= c,
            P::DivConst(c) => top /= c,
            P::RDivConst(c) => top = c / top,
            P::Neg => top = -top,
            P::Sqr => top *= top,
            P::Cube => top = top * top * top,
            P::Recip => top = 1.0 / top,
            P::Powi(n) => top = powi(top, n),
            P::PowConst(c) => top = top.powf(c),
            P::Sqrt => top = top.sqrt(),
            P::Fun1(f) => top = fn1(f, top),
            P::Fun2(f) => top = fn2(f, s.pop(), top),
            P::Fun2Rev(f) => top = fn2(f, top, s.pop()),
            P::LoadAddVV(i, j) => top = v(i) + v(j),
            P::LoadSubVV(i, j) => top = v(i) - v(j),
            P::LoadMulVV(i, j) => top = v(i) * v(j),
            P::LoadDivVV(i, j) => top = v(i) / v(j),
            P::PushAddVV(i, j) => top = s.push(top, v(i) + v(j)),
            P::PushSubVV(i, j) => top = s.push(top, v(i) - v(j)),
            P::PushMulVV(i, j) => top = s.push(top, v(i) * v(j)),
            P::PushDivVV(i, j) => top = s.push(top, v(i) / v(j)),
            P::LoadMulCV(c, j) => top = c * v(j),
            P::PushMulCV(c, j) => top = s.push(top, c * v(j)),
            P::LoadNegV(i) => top = -v(i),
            P::LoadSqrV(i) => top = v(i) * v(i),
            P::PushSqrV(i) => top = s.push(top, v(i) * v(i)),
            P::LoadMulVVV(i, j, k) => top = v(i) * v(j) * v(k),
            P::LoadNegMulVV(i, j) => top = -v(i) * v(j),
            P::MulVarAdd(i) => top = top * v(i) + s.pop(),
            P::MulVarSub(i) => top = s.pop() - top * v(i),
            P::MulConstAdd(c) => top = top * c + s.pop(),
            P::MulConstSub(c) => top = s.pop() - top * c,
            P::MulVV(i, j) => top = top * v(i) * v(j),
            P::AddVV(i, j) => top = top + v(i) + v(j),
            P::SubVV(i, j) => top = top - v(i) - v(j),
            P::Store(k) => *out.get_unchecked_mut(k as usize) = top,
        }
    }
    top
}
