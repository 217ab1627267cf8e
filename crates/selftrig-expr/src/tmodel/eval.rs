//! A compiled program evaluated on Taylor models: the interval tape's walk, instruction by
//! instruction, with the same enclosures of the constants.

use super::{Tm, TmSpace};
use crate::interval::Interval;
use crate::program::{Fn2, Op, Program};

impl Program {
    /// The program on the Taylor models `x` (`x[i]` for input `i`); `None` where an
    /// operation leaves a function's smooth domain on the models' ranges (a domain edge, a
    /// pole, a kink, `atan2`, or `pow` with a base not positive), or a bound is not finite.
    ///
    /// # Panics
    ///
    /// If `x.len()` is smaller than [`n_inputs`](Program::n_inputs).
    pub fn eval_tm(&self, space: &TmSpace, x: &[Tm]) -> Option<Tm> {
        assert!(x.len() >= self.n_inputs(), "Program::eval_tm: {} inputs given, {} expected", x.len(), self.n_inputs());
        let (ops, iconsts) = self.interval_tape();
        let mut consts = iconsts.iter().copied();
        let mut next_const = || consts.next().expect("interval constant table out of sync");
        let mut stack: Vec<Tm> = Vec::new();
        let mut top = space.constant(Interval::point(0.0));
        for &op in ops {
            top = match op {
                Op::LoadVar(i) => x[i as usize].clone(),
                Op::PushVar(i) => {
                    stack.push(top);
                    x[i as usize].clone()
                }
                Op::LoadConst(_) => space.constant(next_const()),
                Op::PushConst(_) => {
                    stack.push(top);
                    space.constant(next_const())
                }
                Op::Add | Op::Sub | Op::Mul | Op::Div => {
                    let a = stack.pop().expect("the tape pops a value it pushed");
                    arith(space, op, &a, &top)?
                }
                Op::AddVar(i) => space.add(&top, &x[i as usize]),
                Op::SubVar(i) => space.sub(&top, &x[i as usize]),
                Op::RSubVar(i) => space.sub(&x[i as usize], &top),
                Op::MulVar(i) => space.mul(&top, &x[i as usize]),
                Op::DivVar(i) => arith(space, Op::Div, &top, &x[i as usize])?,
                Op::RDivVar(i) => arith(space, Op::Div, &x[i as usize], &top)?,
                Op::AddConst(_) => space.add_constant(&top, next_const()),
                Op::SubConst(_) => space.add_constant(&top, -next_const()),
                Op::RSubConst(_) => space.add_constant(&top.neg(), next_const()),
                Op::MulConst(_) => space.scale(&top, next_const()),
                Op::DivConst(_) => {
                    let c = next_const();
                    if c.contains(0.0) {
                        return None;
                    }
                    space.scale(&top, c.recip())
                }
                Op::RDivConst(_) => {
                    let c = next_const();
                    space.scale(&space.recip(&top)?, c)
                }
                Op::PowConst(_) => space.pow_const(&top, next_const())?,
                Op::Fun2(f) => {
                    let a = stack.pop().expect("the tape pops a value it pushed");
                    fun2(space, f, &a, &top)?
                }
                Op::Fun2Rev(f) => {
                    let a = stack.pop().expect("the tape pops a value it pushed");
                    fun2(space, f, &top, &a)?
                }
                Op::Neg => top.neg(),
                Op::Sqr => space.mul(&top, &top),
                Op::Cube => space.mul(&space.mul(&top, &top), &top),
                Op::Recip => space.recip(&top)?,
                Op::Powi(n) => space.powi(&top, n)?,
                Op::Sqrt => space.sqrt(&top)?,
                Op::Fun1(f) => space.fn1(f, &top)?,
            };
            if !top.is_finite() {
                return None;
            }
        }
        Some(top)
    }
}

/// `a op b` for the four operations (division through `1 / b`).
fn arith(space: &TmSpace, op: Op, a: &Tm, b: &Tm) -> Option<Tm> {
    Some(match op {
        Op::Add => space.add(a, b),
        Op::Sub => space.sub(a, b),
        Op::Mul => space.mul(a, b),
        _ => space.mul(a, &space.recip(b)?),
    })
}

/// `f(a, b)`: `min` and `max` where the ranges do not meet, `pow` as `exp(b ln a)` for `a`
/// positive; `atan2` is not modelled.
fn fun2(space: &TmSpace, f: Fn2, a: &Tm, b: &Tm) -> Option<Tm> {
    let (ra, rb) = (space.bound(a), space.bound(b));
    let apart = ra.hi < rb.lo || rb.hi < ra.lo;
    match f {
        Fn2::Min if apart => Some(if ra.hi < rb.lo { a.clone() } else { b.clone() }),
        Fn2::Max if apart => Some(if ra.hi < rb.lo { b.clone() } else { a.clone() }),
        Fn2::Pow if ra.lo > 0.0 => {
            let ln = space.fn1(crate::program::Fn1::Ln, a)?;
            space.fn1(crate::program::Fn1::Exp, &space.mul(b, &ln))
        }
        _ => None,
    }
}
