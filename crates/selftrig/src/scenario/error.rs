//! [`ScenarioError`] and the context that builds it (file name, source text, positions).

use selftrig_expr::ExprError;
use std::fmt;
use std::ops::Range;

/// A scenario file that could not be read or is not valid.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}", Shown(self))]
pub struct ScenarioError {
    /// The file (as given by the user).
    pub file: String,
    /// The key, as a dotted path; empty for file-level errors.
    pub key: String,
    /// 1-based line and column, where known.
    pub position: Option<(usize, usize)>,
    /// What is wrong.
    pub message: String,
}

/// `file[:line:col]: [`key`: ]message`.
struct Shown<'a>(&'a ScenarioError);

impl fmt::Display for Shown<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let e = self.0;
        write!(f, "{}", e.file)?;
        if let Some((l, c)) = e.position {
            write!(f, ":{l}:{c}")?;
        }
        if e.key.is_empty() {
            write!(f, ": {}", e.message)
        } else {
            write!(f, ": `{}`: {}", e.key, e.message)
        }
    }
}

/// Context for errors: file name and source text.
pub(super) struct Ctx<'a> {
    pub(super) file: &'a str,
    pub(super) src: &'a str,
}

impl Ctx<'_> {
    fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.src.len());
        let before = &self.src[..offset];
        let line = before.matches('\n').count() + 1;
        let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        (line, col)
    }

    /// An error at `key`, positioned at the start of `span` when given.
    pub(super) fn err(&self, key: impl Into<String>, span: Option<Range<usize>>, message: impl fmt::Display) -> ScenarioError {
        ScenarioError {
            file: self.file.to_string(),
            key: key.into(),
            position: span.map(|s| self.line_col(s.start)),
            message: bounded(message.to_string()),
        }
    }

    /// An expression error: position inside the string literal at `span`.
    pub(super) fn expr_err(&self, key: &str, span: Range<usize>, src: &str, e: &ExprError) -> ScenarioError {
        // The literal starts with a quote; without escapes, column = start + 1 + position.
        let raw = self.src.get(span.clone()).unwrap_or("");
        let exact = raw.len() >= 2 && raw[1..raw.len() - 1] == *src;
        let mut err = self.err(key, Some(span.clone()), "");
        if exact {
            let (l, c) = self.line_col(span.start);
            err.position = Some((l, c + 1 + e.position));
        }
        err.message = format!("{e} in `{}`\n    {}", selftrig_expr::excerpt(src), e.caret(src).replace('\n', "\n    "));
        err
    }

    /// A file-level error of the TOML parser (syntax, unknown or missing keys, types).
    pub(super) fn toml_err(&self, e: &toml::de::Error) -> ScenarioError {
        let mut err = self.err("", e.span(), e.message().trim());
        if err.position.is_none() {
            err.message = e.to_string();
        }
        err
    }
}

impl ScenarioError {
    /// A file that cannot be read.
    pub(super) fn unreadable(file: &str, e: &std::io::Error) -> ScenarioError {
        ScenarioError { file: file.to_string(), key: String::new(), position: None, message: format!("cannot read the file: {e}") }
    }
}

/// The most characters of a message: every quote of the file's text is an excerpt already
/// ([`selftrig_expr::excerpt`]); this bounds what a message could still echo (a name, a list).
const MAX_MESSAGE: usize = 1000;

/// `m` cut to [`MAX_MESSAGE`] characters, saying how long it was.
fn bounded(m: String) -> String {
    match m.char_indices().nth(MAX_MESSAGE) {
        None => m,
        Some((cut, _)) => format!("{}... (message of {} characters cut)", &m[..cut], m.chars().count()),
    }
}
