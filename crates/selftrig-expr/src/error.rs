//! Parse and compile errors with exact source positions.



/// What went wrong while parsing or compiling an expression.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ErrorKind {
    /// A character that cannot start any token (e.g. `$`, or any non-ASCII
    /// character other than whitespace).
    #[error("unexpected character `{found}`")]
    UnexpectedChar {
        /// The offending character.
        found: char,
    },
    /// A token that is valid on its own but not at this place, e.g. the `*`
    /// in `x1 + * 2`.
    #[error("expected {expected}, found `{found}`")]
    UnexpectedToken {
        /// Source text of the offending token.
        found: String,
        /// What the parser was looking for, in words.
        expected: &'static str,
    },
    /// The source ended where an operand was still required (e.g. `x +`).
    #[error("unexpected end of expression")]
    UnexpectedEnd,
    /// An identifier that is neither a declared variable nor the constant
    /// `pi` (reported by [`Ast::compile`](crate::Ast::compile)).
    #[error("unknown variable `{name}`")]
    UnknownVariable {
        /// The identifier.
        name: String,
    },
    /// A call `name(...)` of a function this crate does not know.
    #[error("unknown function `{name}`")]
    UnknownFunction {
        /// The function name.
        name: String,
    },
    /// A known function called with the wrong number of arguments.
    #[error("function `{name}` takes {expected} argument{}, got {got}", plural(*.expected))]
    WrongArity {
        /// The function name.
        name: String,
        /// Number of arguments the function takes.
        expected: usize,
        /// Number of arguments given.
        got: usize,
    },
    /// A `(` without its `)` (the position is that of the `(`), or a `)`
    /// without a `(` (the position is that of the `)`).
    #[error("unbalanced parenthesis")]
    UnbalancedParen,
    /// A malformed numeric literal such as `1e`, `1.2.3` or `.`; the
    /// position is the start of the literal.
    #[error("invalid number")]
    InvalidNumber,
    /// Parentheses, unary signs or powers nested deeper than
    /// [`MAX_NESTING`](crate::MAX_NESTING) levels.
    #[error("expression nested too deeply")]
    TooDeep,
}

/// The plural ending for `n` things.
fn plural(n: usize) -> &'static str {
    if n == 1 {
        ""
    } else {
        "s"
    }
}

/// An error with the position where it was detected.
///
/// `position` is a **0-based character index** into the source string
/// (counted in `char`s, not bytes), which is the column for single-line
/// sources. The [`Display`](std::fmt::Display) message reports the **1-based**
/// column, `position + 1`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{kind} at column {}", .position + 1)]
pub struct ExprError {
    /// What went wrong.
    pub kind: ErrorKind,
    /// 0-based character index of the offending token in the source.
    pub position: usize,
}

impl ExprError {
    /// Creates an error of `kind` at the 0-based character index `position`.
    pub fn new(kind: ErrorKind, position: usize) -> Self {
        ExprError { kind, position }
    }

    /// The 1-based column used in the [`Display`](std::fmt::Display) message.
    pub fn column(&self) -> usize {
        self.position + 1
    }

    /// Renders the source line containing the error with a `^` under the
    /// offending character, e.g.
    ///
    /// ```text
    /// x1 + * 2
    ///      ^
    /// ```
    ///
    /// Tabs before the position are kept so that the caret lines up; for a
    /// multi-line source only the line containing the position is shown.
    pub fn caret(&self, src: &str) -> String {
        let chars: Vec<char> = src.chars().collect();
        let pos = self.position.min(chars.len());
        let start = chars[..pos]
            .iter()
            .rposition(|&c| c == '\n')
            .map_or(0, |i| i + 1);
        let end = chars[pos..]
            .iter()
            .position(|&c| c == '\n')
            .map_or(chars.len(), |i| pos + i);
        let line: String = chars[start..end].iter().collect();
        let pad: String = chars[start..pos]
            .iter()
            .map(|&c| if c == '\t' { '\t' } else { ' ' })
            .collect();
        format!("{line}\n{pad}^")
    }
}


