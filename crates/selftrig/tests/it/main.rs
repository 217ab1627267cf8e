//! The integration tests of `selftrig`, one module a file, in one test binary (so that the
//! library is linked once, not once a file).
//!
//! Test code mirrors the formulas it checks with index loops and spelled-out tuple types,
//! and the two fuzzers' supports each include the shared generator (`support/rng.rs`).
#![allow(clippy::needless_range_loop, clippy::type_complexity, clippy::module_inception, clippy::duplicate_mod)]

#[path = "../support/mod.rs"]
mod support;

mod baselines;
mod certify;
mod certify_regions;
mod delay;
mod design_unstable;
mod dynamic;
mod events_and_statuses;
mod exact_rigid_body;
mod global;
mod integer_keys;
mod isochronous;
mod layering;
mod lipschitz;
mod network;
mod network_design;
mod ode;
mod petc;
mod proof_features_design;
mod proof_models;
mod props_scenarios;
mod region_table;
mod sampler_formulas;
mod scenario_semantics;
mod scenario_tools_limits;
mod shards_merge;
mod sim_hardening;
mod soundness_classes;
mod soundness_fuzz;
mod soundness_other;
mod streaming;
mod summary_invariants;
mod summary_means;
mod sweep_scenario;
mod taylor_models;
mod timing_tables;
mod traffic;
mod traffic_timing;
