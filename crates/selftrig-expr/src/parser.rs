//! Lexer and recursive-descent parser.
//!
//! Grammar (lowest to highest precedence):
//!
//! ```text
//! expr    := term (('+' | '-') term)*
//! term    := unary (('*' | '/') unary)*
//! unary   := ('-' | '+') unary | power
//! power   := primary (('^' | '**') unary)?
//! primary := number | ident | ident '(' args ')' | '(' expr ')'
//! args    := (expr (',' expr)*)?
//! ```
//!
//! Because the exponent of `^` is a `unary`, `^` is right-associative
//! (`2^3^2 = 2^(3^2)`), binds tighter than a leading minus
//! (`-x^2 = -(x^2)`) and accepts a signed exponent (`x^-2`).

use crate::ast::{Ast, BinOp, Func};
use crate::error::{ErrorKind, ExprError};

/// Maximum nesting depth of parentheses, unary signs and exponents accepted
/// by [`parse`]; deeper sources fail with [`ErrorKind::TooDeep`] instead of
/// overflowing the call stack.
pub const MAX_NESTING: usize = 256;

/// Maximum depth of the tree [`parse`] builds (a number or a name is depth 1,
/// `a + b` one more than the deeper operand). A chain `a + b + c + ...` is
/// left-leaning, as deep as it is long: a source whose tree would be deeper
/// fails with [`ErrorKind::TooLong`], so that every recursive algorithm on
/// trees (printing, compiling, simplifying, differentiating, polynomial
/// expansion, dropping) has bounded depth. Grouping terms in parentheses,
/// `(a + b + c) + (d + e + f)`, keeps trees shallow.
pub const MAX_DEPTH: usize = 2000;

/// A parsed subtree and its depth.
type Parsed = Result<(Ast, usize), ExprError>;

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Num(f64),
    Ident(String),
    Plus,
    Minus,
    Star,
    Slash,
    Caret,
    LParen,
    RParen,
    Comma,
    End,
}

#[derive(Clone, Debug)]
struct Token {
    tok: Tok,
    /// Character index of the first character.
    pos: usize,
    /// Character index one past the last character.
    end: usize,
}

/// Whether `c` may start an identifier: a letter of any script or `_`.
fn ident_start(c: char) -> bool {
    c.is_alphabetic() || c == '_'
}

/// Whether `c` may continue an identifier: a letter or digit of any script, or `_`.
fn ident_continue(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// Whether `s` is an identifier of the expression syntax: a letter (of any script, such as
/// `x`, `θ`, `ω`) or `_`, then letters, digits and `_`. A scenario's names must be
/// identifiers to be usable in its expressions.
///
/// ```
/// use selftrig_expr::is_identifier;
/// assert!(is_identifier("x1") && is_identifier("θ_dot") && is_identifier("_k"));
/// assert!(!is_identifier("1x") && !is_identifier("x-y") && !is_identifier(""));
/// ```
pub fn is_identifier(s: &str) -> bool {
    let mut it = s.chars();
    it.next().is_some_and(ident_start) && it.all(ident_continue)
}

fn lex(chars: &[char]) -> Result<Vec<Token>, ExprError> {
    let n = chars.len();
    let mut toks = Vec::new();
    let mut i = 0;
    while i < n {
        let c = chars[i];
        if c.is_whitespace() {
            i += 1;
            continue;
        }
        let start = i;
        let tok = if c.is_ascii_digit() || c == '.' {
            while i < n && (chars[i].is_ascii_digit() || chars[i] == '.') {
                i += 1;
            }
            if i < n && (chars[i] == 'e' || chars[i] == 'E') {
                let mut j = i + 1;
                if j < n && (chars[j] == '+' || chars[j] == '-') {
                    j += 1;
                }
                if j < n && chars[j].is_ascii_digit() {
                    while j < n && chars[j].is_ascii_digit() {
                        j += 1;
                    }
                    i = j;
                } else {
                    return Err(ExprError::new(ErrorKind::InvalidNumber, start));
                }
            }
            let text: String = chars[start..i].iter().collect();
            match text.parse::<f64>() {
                Ok(v) => Tok::Num(v),
                Err(_) => return Err(ExprError::new(ErrorKind::InvalidNumber, start)),
            }
        } else if ident_start(c) {
            while i < n && ident_continue(chars[i]) {
                i += 1;
            }
            Tok::Ident(chars[start..i].iter().collect())
        } else {
            i += 1;
            match c {
                '+' => Tok::Plus,
                '-' => Tok::Minus,
                '*' if i < n && chars[i] == '*' => {
                    i += 1;
                    Tok::Caret
                }
                '*' => Tok::Star,
                '/' => Tok::Slash,
                '^' => Tok::Caret,
                '(' => Tok::LParen,
                ')' => Tok::RParen,
                ',' => Tok::Comma,
                _ => return Err(ExprError::new(ErrorKind::UnexpectedChar { found: c }, start)),
            }
        };
        toks.push(Token { tok, pos: start, end: i });
    }
    toks.push(Token { tok: Tok::End, pos: n, end: n });
    Ok(toks)
}

/// What a function name in a call resolves to.
enum Callee {
    Func(Func),
    Pow,
}

fn lookup_callee(name: &str) -> Option<Callee> {
    match name {
        "pow" => Some(Callee::Pow),
        "log" => Some(Callee::Func(Func::Ln)),
        _ => Func::from_name(name).map(Callee::Func),
    }
}

struct Parser<'a> {
    chars: &'a [char],
    toks: Vec<Token>,
    i: usize,
    depth: usize,
    open_parens: usize,
}

impl Parser<'_> {
    fn peek(&self) -> &Token {
        &self.toks[self.i]
    }

    fn bump(&mut self) -> Token {
        let t = self.toks[self.i].clone();
        if t.tok != Tok::End {
            self.i += 1;
        }
        t
    }

    fn text(&self, t: &Token) -> String {
        self.chars[t.pos..t.end].iter().collect()
    }

    /// Error for the current token when `expected` was required.
    fn unexpected(&self, expected: &'static str) -> ExprError {
        let t = self.peek();
        let kind = match t.tok {
            Tok::End => ErrorKind::UnexpectedEnd,
            Tok::RParen if self.open_parens == 0 => ErrorKind::UnbalancedParen,
            _ => ErrorKind::UnexpectedToken { found: self.text(t), expected },
        };
        ExprError::new(kind, t.pos)
    }

    /// The node `l op r` of depth one more than its deeper operand; an error
    /// at the operator's position `pos` past [`MAX_DEPTH`].
    fn join(op: BinOp, (l, dl): (Ast, usize), (r, dr): (Ast, usize), pos: usize) -> Parsed {
        let depth = 1 + dl.max(dr);
        if depth > MAX_DEPTH {
            return Err(ExprError::new(ErrorKind::TooLong, pos));
        }
        Ok((Ast::binary(op, l, r), depth))
    }

    fn expr(&mut self) -> Parsed {
        let mut lhs = self.term()?;
        loop {
            let op = match self.peek().tok {
                Tok::Plus => BinOp::Add,
                Tok::Minus => BinOp::Sub,
                _ => return Ok(lhs),
            };
            let pos = self.bump().pos;
            let rhs = self.term()?;
            lhs = Self::join(op, lhs, rhs, pos)?;
        }
    }

    fn term(&mut self) -> Parsed {
        let mut lhs = self.unary()?;
        loop {
            let op = match self.peek().tok {
                Tok::Star => BinOp::Mul,
                Tok::Slash => BinOp::Div,
                _ => return Ok(lhs),
            };
            let pos = self.bump().pos;
            let rhs = self.unary()?;
            lhs = Self::join(op, lhs, rhs, pos)?;
        }
    }

    fn unary(&mut self) -> Parsed {
        if self.depth >= MAX_NESTING {
            return Err(ExprError::new(ErrorKind::TooDeep, self.peek().pos));
        }
        self.depth += 1;
        let result = match self.peek().tok {
            Tok::Minus => {
                let pos = self.bump().pos;
                self.unary().and_then(|(a, d)| {
                    if d >= MAX_DEPTH {
                        return Err(ExprError::new(ErrorKind::TooLong, pos));
                    }
                    Ok((Ast::Neg(Box::new(a)), d + 1))
                })
            }
            Tok::Plus => {
                self.bump();
                self.unary()
            }
            _ => self.power(),
        };
        self.depth -= 1;
        result
    }

    fn power(&mut self) -> Parsed {
        let base = self.primary()?;
        if self.peek().tok == Tok::Caret {
            let pos = self.bump().pos;
            let exp = self.unary()?;
            return Self::join(BinOp::Pow, base, exp, pos);
        }
        Ok(base)
    }

    /// Consumes the `)` closing the `(` at `open_pos`.
    fn close_paren(&mut self, open_pos: usize, expected: &'static str) -> Result<(), ExprError> {
        match self.peek().tok {
            Tok::RParen => {
                self.bump();
                self.open_parens -= 1;
                Ok(())
            }
            Tok::End => Err(ExprError::new(ErrorKind::UnbalancedParen, open_pos)),
            _ => Err(self.unexpected(expected)),
        }
    }

    fn primary(&mut self) -> Parsed {
        let t = self.peek().clone();
        match t.tok {
            Tok::Num(v) => {
                self.bump();
                Ok((Ast::Num(v), 1))
            }
            Tok::LParen => {
                self.bump();
                self.open_parens += 1;
                let inner = self.expr()?;
                self.close_paren(t.pos, "`)` or an operator")?;
                Ok(inner)
            }
            Tok::Ident(name) => {
                self.bump();
                if self.peek().tok != Tok::LParen {
                    return Ok((Ast::Var { name, pos: t.pos }, 1));
                }
                let Some(callee) = lookup_callee(&name) else {
                    return Err(ExprError::new(ErrorKind::UnknownFunction { name }, t.pos));
                };
                let open = self.bump();
                self.open_parens += 1;
                let mut args = Vec::new();
                let mut depth = 1;
                if self.peek().tok == Tok::RParen {
                    self.bump();
                    self.open_parens -= 1;
                } else {
                    loop {
                        let (a, d) = self.expr()?;
                        if d >= MAX_DEPTH {
                            return Err(ExprError::new(ErrorKind::TooLong, t.pos));
                        }
                        depth = depth.max(d + 1);
                        args.push(a);
                        if self.peek().tok == Tok::Comma {
                            self.bump();
                        } else {
                            break;
                        }
                    }
                    self.close_paren(open.pos, "`,`, `)` or an operator")?;
                }
                let expected = match callee {
                    Callee::Func(f) => f.arity(),
                    Callee::Pow => 2,
                };
                if args.len() != expected {
                    let kind = ErrorKind::WrongArity { name, expected, got: args.len() };
                    return Err(ExprError::new(kind, t.pos));
                }
                let ast = match callee {
                    Callee::Func(func) => Ast::Call { func, args, pos: t.pos },
                    Callee::Pow => {
                        let mut it = args.into_iter();
                        let (a, b) = (it.next().unwrap(), it.next().unwrap());
                        Ast::binary(BinOp::Pow, a, b)
                    }
                };
                Ok((ast, depth))
            }
            _ => Err(self.unexpected("an operand")),
        }
    }
}

/// Parses `src` into an [`Ast`].
///
/// Identifiers are not resolved here: unknown variables are reported by
/// [`Ast::compile`]. Unknown function names and wrong argument counts are
/// reported here, at the position of the function name.
///
/// ```
/// let ast = selftrig_expr::parse("-x^2 + 2^3^2").unwrap();
/// assert_eq!(ast.to_string(), "-x^2 + 2^3^2");
/// let err = selftrig_expr::parse("x1 + * 2").unwrap_err();
/// assert_eq!(err.position, 5);
/// ```
pub fn parse(src: &str) -> Result<Ast, ExprError> {
    let chars: Vec<char> = src.chars().collect();
    let toks = lex(&chars)?;
    let mut p = Parser { chars: &chars, toks, i: 0, depth: 0, open_parens: 0 };
    let (ast, _) = p.expr()?;
    if p.peek().tok != Tok::End {
        return Err(p.unexpected("an operator or the end of the expression"));
    }
    Ok(ast)
}
