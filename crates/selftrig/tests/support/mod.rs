//! What the library's tests of scenario files share: reading a scenario text that must be
//! accepted, or must be refused, under one file name that messages start with.
//!
//! The test binary `tests/it/` includes this module once (`crate::support`); a part of it
//! may be used by no test of a build (feature-gated ones), hence `dead_code` allowed.
#![allow(dead_code)]

pub mod rigid_body;

use selftrig::scenario::{from_str, Problem, ScenarioError};

/// The file name the scenario texts of these tests are read as (messages start with it).
pub const FILE: &str = "t.toml";

/// `text` read as a scenario, which must be accepted.
pub fn problem(text: &str) -> Problem {
    from_str(text, FILE).unwrap_or_else(|e| panic!("{e}"))
}

/// `text` read as a scenario, which must be refused: the error.
pub fn refusal(text: &str) -> ScenarioError {
    from_str(text, FILE).expect_err("refused")
}

/// The scenario `text` is refused with exactly `FILE:line:col: `key`: message`, an error of
/// its second `[[strategy]]` table: the position at `needle`'s `|` in that table
/// (`"period = |0.0"`: the `0.0`), or its header for `"|"` (a missing key).
pub fn refused_in(text: &str, needle: &str, key: &str, message: &str) {
    let e = refusal(text);
    let header = text.match_indices("[[strategy]]").nth(1).unwrap().0;
    let (before, after) = needle.split_once('|').expect("a needle with `|`");
    let i = match needle {
        "|" => header,
        _ => header + text[header..].find(&format!("{before}{after}")).unwrap_or_else(|| panic!("`{needle}` not in the table")) + before.len(),
    };
    let line = text[..i].matches('\n').count() + 1;
    let col = text[..i].rsplit('\n').next().unwrap().chars().count() + 1;
    assert_eq!(e.to_string(), format!("{FILE}:{line}:{col}: `{key}`: {message}"), "{text}");
}
