//! The integration tests of `selftrig-sos`, one module a file, in one test binary (so that the
//! library is linked once, not once a file).

mod poly;
mod proof;
mod sos;
mod soundness_lyapunov;
