//! The integration tests of `selftrig-cli`, one module a file, in one test binary (so that the
//! library is linked once, not once a file).

#[path = "../support/mod.rs"]
mod support;

mod certify;
mod certify_regions;
mod cli;
mod codegen;
mod codegen_m4;
mod delay;
mod docs;
mod fault_injection;
mod figures;
mod global;
mod golden;
mod interrupt;
mod lyapunov;
mod memory;
mod out;
mod paper;
mod records;
mod shards;
mod sim_warnings;
mod traffic;
