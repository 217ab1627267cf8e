//! Parse and compile errors with exact source positions.

/// What went wrong while parsing or compiling an expression.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ErrorKind {
    /// A character that cannot start any token (e.g. `$`, `²`, or a
    /// combining mark); letters of any script start identifiers.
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
    #[error("expression nested too deeply (more than {} levels of parentheses, signs and powers)", crate::MAX_NESTING)]
    TooDeep,
    /// A tree deeper than [`MAX_DEPTH`](crate::MAX_DEPTH): typically a chain
    /// `a + b + c + ...` of more terms than that; the position is that of the
    /// operator that would pass the limit.
    #[error(
        "expression too long: more than {} operations in one chain such as `a + b + c + ...` \
         (group the terms in parentheses, `(a + b) + (c + d)`)",
        crate::MAX_DEPTH
    )]
    TooLong,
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
    ///
    /// A line longer than [`EXCERPT`] characters is cut to the [`EXCERPT`]
    /// characters around the position, with `...` marking the cuts, so that
    /// the message stays short whatever the source's length.
    pub fn caret(&self, src: &str) -> String {
        let chars: Vec<char> = src.chars().collect();
        let pos = self.position.min(chars.len());
        let mut start = chars[..pos].iter().rposition(|&c| c == '\n').map_or(0, |i| i + 1);
        let mut end = chars[pos..].iter().position(|&c| c == '\n').map_or(chars.len(), |i| pos + i);
        let (mut head, mut tail) = ("", "");
        if end - start > EXCERPT {
            let lo = pos.saturating_sub(EXCERPT / 2).max(start);
            let hi = (lo + EXCERPT).min(end);
            let lo = hi.saturating_sub(EXCERPT).max(start);
            if lo > start {
                (start, head) = (lo, "...");
            }
            if hi < end {
                (end, tail) = (hi, "...");
            }
        }
        let line: String = chars[start..end].iter().collect();
        let pad: String = head.chars().chain(chars[start..pos].iter().copied()).map(|c| if c == '\t' { '\t' } else { ' ' }).collect();
        format!("{head}{line}{tail}\n{pad}^")
    }
}

/// Characters of a source line shown by [`ExprError::caret`] and of a
/// source quoted by [`excerpt`], at most.
pub const EXCERPT: usize = 60;

/// `src` as quoted in messages: whole when at most [`EXCERPT`] characters,
/// else its first [`EXCERPT`] characters followed by `...` and the count.
///
/// ```
/// use selftrig_expr::excerpt;
/// assert_eq!(excerpt("x1 + x2"), "x1 + x2");
/// let long = vec!["x"; 100].join(" + ");
/// assert_eq!(excerpt(&long), format!("{}... (397 characters)", &long[..60]));
/// ```
pub fn excerpt(src: &str) -> String {
    match src.char_indices().nth(EXCERPT) {
        None => src.to_string(),
        Some((cut, _)) => format!("{}... ({} characters)", &src[..cut], src.chars().count()),
    }
}
