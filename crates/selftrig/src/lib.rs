//! `selftrig`: sampled-data simulation of uncertain nonlinear plants and robust
//! self-triggered sampling (U. Tiberi and K. H. Johansson, "On the robustness of self-triggered
//! sampling of nonlinear control systems").
//!
//! One concept per module, in layers (a module uses only those above it in this list;
//! `tests/it/layering.rs` checks it):
//! - [`seeded`]: seeded generator, Gaussian numbers, sphere and ball point sets (a leaf);
//! - [`linalg`]: small dense linear algebra: Jacobi eigenvalues, Gram matrices, `sigma_max` (a
//!   leaf);
//! - [`model`]: the [`System`](model::System) trait, expression models, disturbances;
//! - [`strategy`]: sampling strategies as data, with the isochronous bound
//!   ([`strategy::isochronous`]);
//! - [`sim`]: the simulator, its integrator ([`sim::ode`]), the Bernstein event and maximum
//!   searches ([`sim::bernstein`]), settings, statuses and observers;
//! - [`scenario`]: TOML scenario files, validated into a [`Problem`](scenario::Problem);
//! - [`batch`]: many runs in parallel, deterministic whatever the thread count;
//! - [`codegen`]: the controller and a sampler as C or `no_std` Rust for a microcontroller;
//! - [`report`]: tables, JSON and CSV;
//! - [`design`]: constants of the theorems ([`design::lipschitz`]: `L` of Lemma 1), `verify`,
//!   and [`reproduce`] (the paper's Section 6).

pub mod batch;
pub mod certify;
pub mod codegen;
pub mod design;
pub mod examples;
pub mod linalg;
pub mod model;
pub mod report;
pub mod reproduce;
pub mod scenario;
pub mod seeded;
pub mod sim;
pub mod strategy;
pub mod traffic;
pub mod verify;

pub use selftrig_expr as expr;
pub use selftrig_sampler as sampler;
