//! The integration tests of `selftrig-sos`, one module a file, in one test binary (so that the
//! library is linked once, not once a file).

mod gram;
mod poly;
mod sos;
mod soundness_lyapunov;
