//! Compiled scalar expressions with point and interval evaluation and
//! symbolic differentiation.
//!
//! `selftrig` scenario files describe the vector fields of uncertain
//! nonlinear control systems as expressions such as
//! `-x1*x2 - 2*x2*x3 - x1 - x3`. This crate parses them into an [`Ast`]
//! (with exact error positions), differentiates and simplifies them
//! symbolically, and compiles them to a [`Program`] that evaluates either at
//! a point ([`Program::eval`]) or rigorously on a box of [`Interval`]s
//! ([`Program::eval_interval`]). [`Poly`] is the workspace's sparse
//! polynomial type, with the one rule for which expressions are polynomials
//! ([`Poly::from_ast`]: constant sub-expressions such as `cos(0.1)` fold to
//! numbers). [`Taylor`] is interval Taylor arithmetic (truncated power
//! series with interval coefficients, [`Program::eval_taylor`]) and
//! [`ode_taylor`] / [`OdeTaylor`] the Taylor coefficients of the solutions
//! of `x' = F(x, c)` on boxes, the building block of validated integration.
//!
//! Proofs over boxes need two more answers, which enclosures alone do not
//! give: whether the expression is defined on the whole box
//! ([`Program::undefined_on`], [`Undefined`]: interval evaluation clips
//! arguments to their functions' domains, `sqrt([-1, 4]) = [0, 2]`, where
//! point evaluation gives NaN), and whether it may jump there ([`Jumps`]:
//! `sign` and `atan2`, whose derivatives by [`Ast::derivative`] ignore the
//! jump).
//!
//! # Why our own code instead of an expression crate
//!
//! * **Speed**: the simulator evaluates vector fields tens of millions of
//!   times, so evaluation is a single pass over a flat, constant-folded
//!   instruction tape with fused variable/constant operands, a
//!   top-of-stack register and a fixed-size stack, without allocation
//!   (targets: below 10 ns for `u2 + w`, below 25 ns for
//!   `-x1*x2 - 2*x2*x3 - x1 - x3`; see `benches/eval.rs`).
//! * **Rigorous interval evaluation** with outward rounding, for
//!   branch-and-bound event location and Lipschitz bounds: the interval
//!   result contains every value the expression takes on the input box.
//! * **Exact error positions** (character columns) for messages pointing
//!   into scenario files.
//!
//! # Syntax
//!
//! * Numbers `1`, `1.5`, `.5`, `1e-6`, `2.5E+3`; identifiers: a letter of
//!   any script (`x`, `θ`, `ω`) or `_`, then letters, digits and `_`
//!   ([`is_identifier`]); whitespace (any Unicode whitespace) between
//!   tokens.
//! * Binary `+ - * / ^`, with `**` an alias of `^`; unary `-` and `+`;
//!   parentheses. `^` is right-associative and binds tighter than unary
//!   minus: `-x^2 = -(x^2)`, `2^3^2 = 2^9`, and its exponent may be signed
//!   (`x^-2`). `a-b-c = (a-b)-c`, `a/b/c = (a/b)/c`, `2*-3 = -6`.
//! * Functions `sin cos tan asin acos atan sinh cosh tanh exp ln log
//!   log10 sqrt abs sign` (one argument; `log` is `ln`) and `min max atan2
//!   pow` (two arguments; `pow(a, b)` is `a^b`).
//! * The constant `pi`, used when no variable named `pi` is declared.
//! * Sizes: parentheses, signs and powers nest at most [`MAX_NESTING`]
//!   levels, and the tree is at most [`MAX_DEPTH`] levels deep (a chain
//!   `a + b + c + ...` is as deep as it is long); beyond, [`parse`] fails
//!   with an error, so that no expression can overflow the stack.
//!
//! # Example
//!
//! ```
//! use selftrig_expr::{parse, Interval};
//!
//! let ast = parse("2*x1*x2*x3 + 3*x3^2 - x2").unwrap();
//! let f = ast.compile(&["x1", "x2", "x3"]).unwrap();
//! assert_eq!(f.eval(&[1.0, 2.0, 3.0]), 12.0 + 27.0 - 2.0);
//!
//! let dfdx3 = ast.derivative("x3");
//! assert_eq!(dfdx3.to_string(), "2*x1*x2 + 6*x3");
//!
//! let unit = Interval::new(-1.0, 1.0);
//! let range = f.eval_interval(&[unit, unit, unit]);
//! assert!(range.lo <= -3.0 && range.hi >= 4.0);
//!
//! let err = parse("x + y").unwrap().compile(&["x"]).unwrap_err();
//! assert_eq!(err.to_string(), "unknown variable `y` at column 5");
//! assert_eq!(err.caret("x + y"), "x + y\n    ^");
//! ```
#![warn(missing_docs)]

mod ast;
mod error;
mod interval;
mod jumps;
mod parser;
mod poly;
mod program;
mod taylor;
mod tmodel;

pub use ast::{Ast, BinOp, Func};
pub use error::{excerpt, ErrorKind, ExprError, EXCERPT};
pub use interval::{Interval, TRANSCENDENTAL_ULPS};
pub use jumps::{Jump, JumpKind, JumpSite, Jumps};
pub use parser::{is_identifier, parse, MAX_DEPTH, MAX_NESTING};
pub use poly::{Exponents, Poly, PolyError, CANCEL, MAX_DEGREE, MAX_EXPONENT, MAX_PRODUCTS};
pub use program::{compile, first_undefined, Linear, Operand, Program, ProgramSet, Step, Undefined, UndefinedKind};
pub use taylor::{ode_taylor, OdeTaylor, Taylor, TaylorError, TaylorProgram, MAX_ORDER};
pub use tmodel::{Tm, TmSpace, MAX_TM_ORDER, MAX_TM_VARIABLES};
