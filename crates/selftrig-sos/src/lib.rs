#![warn(missing_docs)]
//! Sum-of-squares Lyapunov certificates for polynomial `selftrig` scenarios, without MATLAB
//! or any external program.
//!
//! - [`poly`]: the workspace's polynomial type [`selftrig_expr::Poly`] (and its one rule for
//!   what is polynomial) with monomial bases and certificate text (no solver needed);
//! - [`system`]: the polynomial closed loop of a [`selftrig::model::Model`];
//! - [`flow`]: the flow of `selftrig lyapunov` and Python's `Scenario.lyapunov`;
//! - [`certificate`]: certificates, their independent sample check, text and JSON;
//! - [`linalg`]: Jacobi eigenvalues, Gaussian elimination, Hurwitz test;
//! - [`exact`] and [`gram`]: tight interval arithmetic and the rigorous part of the proofs
//!   (rounded and projected Gram matrices, residual and eigenvalue bounds);
//! - with the cargo feature `sos`: [`sdp`] (SOS programs as semidefinite programs, solved by
//!   Clarabel with the system OpenBLAS) and [`search`] (the Lyapunov search
//!   [`search::lyapunov`]), and [`inequalities`] (the proof of a found certificate's
//!   inequalities).

pub mod certificate;
pub mod exact;
pub mod flow;
pub mod gram;
#[cfg(feature = "sos")]
pub mod inequalities;
pub mod linalg;
pub mod poly;
#[cfg(feature = "sos")]
mod region;
#[cfg(feature = "sos")]
pub mod sdp;
#[cfg(feature = "sos")]
pub mod search;
pub mod system;

pub use certificate::{certified_loop, check, to_json, to_text, CertStatus, Certificate, CheckReport, SolveInfo};
pub use poly::{monomials, sum_squares, Poly, PolyError};
#[cfg(feature = "sos")]
pub use search::{is_sos, lyapunov, lyapunov_for, prove_certificate, Options};
pub use system::{PolySystem, SosError};
