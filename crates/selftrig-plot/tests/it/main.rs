//! The integration tests of `selftrig-plot`, one module a file, in one test binary (so that the
//! library is linked once, not once a file).

mod plot;
mod run_figures;
