//! A soundness fuzzer for `selftrig::certify`: random scenarios ([`generate`]), every claim
//! certify proves checked by the library's simulator, independently of certify's enclosures
//! ([`check`]), violations shrunk to a minimal scenario ([`shrink`]) and classified
//! ([`findings`]); [`fuzz`] runs the cases, [`tally`] counts them. Used by
//! `tests/it/soundness_fuzz.rs` (a fixed seed, a time budget) and by the campaign example
//! `crates/selftrig/examples/soundness_campaign.rs` (a wall-clock budget, reproducers written to a
//! directory).
#![allow(dead_code)]

pub mod cases;
pub mod check;
pub mod estimate;
pub mod findings;
pub mod fuzz;
pub mod generate;
pub mod linear;
pub mod points;
pub mod rng;
pub mod shrink;
pub mod spec;
pub mod tally;
pub mod watch;
