//! The integration tests of `selftrig-expr`, one module a file, in one test binary (so that the
//! library is linked once, not once a file).

#[path = "../common/mod.rs"]
mod common;

mod derivative;
mod domains;
mod eval;
mod fuzz_depth;
mod fuzz_parse;
mod interval;
mod parse;
mod poly;
mod taylor;
