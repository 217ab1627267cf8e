//! What the library's tests of scenario files share: reading a scenario text that must be
//! accepted, or must be refused, under one file name that messages start with.
//!
//! Every test file is a crate of its own that includes this module (`mod support;`) and
//! uses a part of it; the rest would be dead code there.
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
