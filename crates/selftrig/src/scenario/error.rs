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
        ScenarioError { file: self.file.to_string(), key: key.into(), position: span.map(|s| self.line_col(s.start)), message: bounded(message.to_string()) }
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

    /// A file-level error of the TOML parser (syntax, unknown or missing keys, types). An
    /// error at a value (of the wrong type, an integer out of range) names its key, found
    /// by the error's span in the parsed document; an integer out of range says the range.
    pub(super) fn toml_err(&self, e: &toml::de::Error) -> ScenarioError {
        let mut err = self.err("", e.span(), e.message().trim());
        if err.position.is_none() {
            err.message = e.to_string();
            return err;
        }
        if let Some(key) = e.span().and_then(|span| key_of_value(self.src, span)) {
            err.key = key;
        }
        if let Some(m) = integer_out_of_range(e.message()) {
            err.message = m;
        }
        err
    }
}

/// The dotted path (`network.seed`, `strategy[2].nu[1]`) of the value of `src` (a TOML
/// document that parses) written exactly at `span`; `None` for a span of a key, a table or
/// anything else.
fn key_of_value(src: &str, span: Range<usize>) -> Option<String> {
    use toml::de::{DeTable, DeValue};
    fn seek(v: &toml::Spanned<DeValue<'_>>, path: String, span: &Range<usize>) -> Option<String> {
        // (The span of a `[table]` is that of its header: every value is looked at.)
        let s = v.span();
        match v.get_ref() {
            DeValue::Table(t) => table(t, &path, span),
            DeValue::Array(a) => {
                let inner = a.iter().enumerate().find_map(|(i, x)| seek(x, format!("{path}[{i}]"), span));
                inner.or_else(|| (s == *span).then_some(path))
            }
            _ => (s == *span).then_some(path),
        }
    }
    fn table(t: &DeTable<'_>, path: &str, span: &Range<usize>) -> Option<String> {
        t.iter().find_map(|(k, v)| {
            let key = if path.is_empty() { k.get_ref().to_string() } else { format!("{path}.{}", k.get_ref()) };
            seek(v, key, span)
        })
    }
    let doc = DeTable::parse(src).ok()?;
    table(doc.get_ref(), "", &span)
}

/// The message of an integer the TOML layer could not read into the type of its key (`invalid
/// value: integer `N`, expected i64`, or `as i128` beyond 64 bits): `integer N is out of
/// range: at most MAX` (or `at least MIN`); for a key that takes a number, an integer beyond
/// 64 bits is to be written as a float.
fn integer_out_of_range(message: &str) -> Option<String> {
    let (rest, wide) = match message.strip_prefix("invalid value: integer `") {
        Some(rest) => (rest, false),
        None => (message.strip_prefix("invalid type: integer `")?, true),
    };
    let (digits, rest) = rest.split_once('`')?;
    let negative = digits.starts_with('-');
    if digits.trim_start_matches('-').is_empty() || !digits.trim_start_matches('-').bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    let ty = match wide {
        false => rest.strip_prefix(", expected ")?,
        true => rest.strip_prefix(" as i128, expected ")?,
    }
    .trim();
    let (min, max): (i128, i128) = match ty {
        "i64" => (i64::MIN.into(), i64::MAX.into()),
        "u64" => (0, u64::MAX.into()),
        "i32" => (i32::MIN.into(), i32::MAX.into()),
        "u32" => (0, u32::MAX.into()),
        "usize" => (0, usize::MAX as i128),
        _ if wide => return Some(format!("integer {digits} does not fit in 64 bits: write it as a float (`{digits}.0`) to give it as a number")),
        _ => return None,
    };
    // The written integer may not fit in i128 either: its sign says which bound it passes.
    let bound = match digits.parse::<i128>() {
        Ok(n) if n < min => format!("at least {min}"),
        Ok(n) if n > max => format!("at most {max}"),
        Ok(_) => return None,
        Err(_) if negative => format!("at least {min}"),
        Err(_) => format!("at most {max}"),
    };
    Some(format!("integer {digits} is out of range: {bound}"))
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

#[cfg(test)]
mod tests {
    use super::integer_out_of_range;

    #[test]
    fn integers_out_of_range_say_the_range() {
        let m = |s: &str| integer_out_of_range(s);
        assert_eq!(
            m("invalid value: integer `18446744073709551615`, expected i64").as_deref(),
            Some("integer 18446744073709551615 is out of range: at most 9223372036854775807")
        );
        assert_eq!(
            m("invalid type: integer `-99999999999999999999` as i128, expected i64").as_deref(),
            Some("integer -99999999999999999999 is out of range: at least -9223372036854775808")
        );
        assert_eq!(m("invalid value: integer `-1`, expected u64").as_deref(), Some("integer -1 is out of range: at least 0"));
        let huge = format!("invalid type: integer `{}` as i128, expected u64", "9".repeat(50));
        assert_eq!(m(&huge), Some(format!("integer {} is out of range: at most 18446744073709551615", "9".repeat(50))));
        assert!(m("invalid type: integer `99999999999999999999` as i128, expected f64").is_some_and(|s| s.contains("write it as a float")));
        assert_eq!(m("invalid type: string \"x\", expected i64"), None);
        assert_eq!(m("invalid value: integer `5`, expected i64"), None);
    }
}
