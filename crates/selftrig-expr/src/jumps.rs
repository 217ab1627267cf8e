//! Where an expression may be discontinuous: the arguments of its `sign`
//! calls and of its `atan2` calls, compiled, to ask of a box whether the
//! expression may jump on it.
//!
//! The other functions are continuous where they are defined (their
//! domains are [`Program::undefined_on`]'s business); `abs`, `min` and
//! `max` have kinks but no jumps. [`Ast::derivative`] is the classical
//! derivative, so a mean-value form or a Lipschitz bound built from it holds
//! on a box only where [`Jumps::on`] finds no jump.

use std::fmt;

use crate::ast::{Ast, Func};
use crate::error::ExprError;
use crate::interval::Interval;
use crate::program::Program;

/// The places where an expression may be discontinuous: every `sign(u)`
/// (it jumps where `u` crosses or touches 0) and every `atan2(y, x)` (it
/// jumps across its branch cut `y = 0, x <= 0`), each with its arguments
/// compiled over the variables of [`Jumps::new`]. Calls whose arguments are
/// constant never jump and are left out; a call written twice is kept once.
///
/// ```
/// use selftrig_expr::{parse, Interval, Jumps};
///
/// let ast = parse("x2 + exp(0.5*sign(x1 - 0.25))").unwrap();
/// let jumps = Jumps::new(&ast, &["x1", "x2"]).unwrap();
/// let near = [Interval::new(0.0, 0.5), Interval::new(-1.0, 1.0)];
/// let j = jumps.on(&near).unwrap();
/// assert!(j.to_string().starts_with("sign(x1 - 0.25) may jump: its argument can be 0 (it lies in [-0.25, 0.25"));
/// assert_eq!(jumps.on(&[Interval::new(0.5, 1.0), Interval::new(-1.0, 1.0)]), None);
/// ```
#[derive(Clone, Debug)]
pub struct Jumps {
    sites: Vec<JumpSite>,
}

/// One `sign` or `atan2` call of a [`Jumps`].
#[derive(Clone, Debug)]
pub struct JumpSite {
    func: Func,
    call: String,
    args: Vec<Program>,
    used: Vec<usize>,
}

/// A call that may jump on a box, from [`Jumps::on`] or
/// [`JumpSite::may_jump`].
#[derive(Clone, Debug, PartialEq)]
pub struct Jump {
    /// The call as printed by [`Ast`]'s `Display`, e.g. `sign(x1 - 0.2)`.
    pub call: String,
    /// Which function, with its arguments' intervals on the box.
    pub kind: JumpKind,
}

/// Why a call may jump on a box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JumpKind {
    /// `sign(u)`: the interval of `u` contains 0.
    Sign {
        /// The interval of `u` on the box.
        argument: Interval,
    },
    /// `atan2(y, x)`: the interval of `y` contains 0 and that of `x` reaches
    /// `x <= 0` (the branch cut, and the origin).
    Atan2 {
        /// The interval of `y` on the box.
        y: Interval,
        /// The interval of `x` on the box.
        x: Interval,
    },
}

impl fmt::Display for Jump {
    /// `sign(x1 - 0.2) may jump: its argument can be 0 (it lies in [-0.1,
    /// 0.3])`, or for `atan2` the branch cut with both intervals.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.kind {
            JumpKind::Sign { argument } => {
                write!(f, "{} may jump: its argument can be 0 (it lies in {argument})", self.call)
            }
            JumpKind::Atan2 { y, x } => write!(f, "{} may jump: it can cross its branch cut y = 0, x <= 0 (y in {y}, x in {x})", self.call),
        }
    }
}

impl Jumps {
    /// The `sign` and `atan2` calls of `ast`, their arguments compiled for
    /// the variables `vars` (as by [`Ast::compile`]).
    ///
    /// # Errors
    ///
    /// Those of [`Ast::compile`] on `ast` (an unknown variable, a malformed
    /// call).
    pub fn new(ast: &Ast, vars: &[&str]) -> Result<Jumps, ExprError> {
        ast.compile(vars)?;
        let mut calls = Vec::new();
        collect(ast, &mut calls);
        let mut sites: Vec<JumpSite> = Vec::with_capacity(calls.len());
        for (func, args, call) in calls {
            if sites.iter().any(|s| s.call == call) {
                continue;
            }
            let args = args.iter().map(|a| a.compile(vars)).collect::<Result<Vec<_>, _>>()?;
            let mut used: Vec<usize> = args.iter().flat_map(|p| p.used_vars().iter().copied()).collect();
            used.sort_unstable();
            used.dedup();
            if !used.is_empty() {
                sites.push(JumpSite { func, call, args, used });
            }
        }
        Ok(Jumps { sites })
    }

    /// The calls, in source order (outer calls before the calls in their
    /// arguments).
    pub fn sites(&self) -> &[JumpSite] {
        &self.sites
    }

    /// Number of calls.
    pub fn len(&self) -> usize {
        self.sites.len()
    }

    /// Whether the expression has no call that may jump: it is continuous
    /// wherever it is defined.
    pub fn is_empty(&self) -> bool {
        self.sites.is_empty()
    }

    /// Keeps the calls for which `keep` is true (for example those whose
    /// arguments read some variables: [`JumpSite::uses`]).
    pub fn retain(&mut self, keep: impl FnMut(&JumpSite) -> bool) {
        self.sites.retain(keep);
    }

    /// The first call that may jump on the box `x` (`x[i]` the range of
    /// `vars[i]`); `None` if the expression is continuous on the box
    /// wherever it is defined.
    ///
    /// # Panics
    ///
    /// If `x` is shorter than the `vars` of [`Jumps::new`].
    pub fn on(&self, x: &[Interval]) -> Option<Jump> {
        self.sites.iter().find_map(|s| s.may_jump(x))
    }
}

impl JumpSite {
    /// [`Func::Sign`] or [`Func::Atan2`].
    pub fn function(&self) -> Func {
        self.func
    }

    /// The call as printed, e.g. `atan2(x2, x1 - 1)`.
    pub fn call(&self) -> &str {
        &self.call
    }

    /// The compiled arguments: `[u]` for `sign(u)`, `[y, x]` for
    /// `atan2(y, x)`.
    pub fn arguments(&self) -> &[Program] {
        &self.args
    }

    /// Whether an argument reads input `index`.
    pub fn uses(&self, index: usize) -> bool {
        self.used.binary_search(&index).is_ok()
    }

    /// Indices of the inputs the arguments read, ascending.
    pub fn used_vars(&self) -> &[usize] {
        &self.used
    }

    /// Whether the call may jump on the box `x`: for `sign(u)` the interval
    /// of `u` contains 0, for `atan2(y, x)` that of `y` contains 0 and that
    /// of `x` reaches `<= 0`.
    ///
    /// # Panics
    ///
    /// If `x` is shorter than the `vars` of [`Jumps::new`].
    pub fn may_jump(&self, x: &[Interval]) -> Option<Jump> {
        let kind = match self.func {
            Func::Sign => {
                let argument = self.args[0].eval_interval(x);
                argument.contains(0.0).then_some(JumpKind::Sign { argument })?
            }
            _ => {
                let (y, xx) = (self.args[0].eval_interval(x), self.args[1].eval_interval(x));
                (y.contains(0.0) && xx.lo <= 0.0).then_some(JumpKind::Atan2 { y, x: xx })?
            }
        };
        Some(Jump { call: self.call.clone(), kind })
    }
}

/// The `sign` and `atan2` calls of `a` (function, arguments, text), outer
/// calls first.
fn collect<'a>(a: &'a Ast, out: &mut Vec<(Func, &'a [Ast], String)>) {
    match a {
        Ast::Num(_) | Ast::Var { .. } => {}
        Ast::Neg(x) => collect(x, out),
        Ast::Binary { lhs, rhs, .. } => {
            collect(lhs, out);
            collect(rhs, out);
        }
        Ast::Call { func, args, .. } => {
            if matches!(func, Func::Sign | Func::Atan2) {
                out.push((*func, args, a.to_string()));
            }
            args.iter().for_each(|x| collect(x, out));
        }
    }
}
