//! The integration tests of `selftrig-sampler`, one module a file, in one test binary (so that the
//! library is linked once, not once a file).

mod delay;
mod firmware;
mod no_std;
mod samplers;
mod tuning;
