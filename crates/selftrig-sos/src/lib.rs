#![warn(missing_docs)]
//! Sum-of-squares Lyapunov certificates for polynomial `selftrig` scenarios, without MATLAB
//! or any external program.
//!
//! - [`poly`]: the workspace's polynomial type [`selftrig_expr::Poly`] (and its one rule for
//!   what is polynomial) with monomial bases and certificate text (no solver needed);
//! - [`system`]: the polynomial closed loop of a [`selftrig::model::Model`];
//! - [`flow`]: the flow of `selftrig lyapunov` and Python's `Scenario.lyapunov`;
//! - [`cert`]: certificates, their independent sample check, text and JSON;
//! - [`linalg`]: Jacobi eigenvalues, Gaussian elimination, Hurwitz test;
//! - [`exact`] and [`proof`]: tight interval arithmetic and the rigorous part of the proofs
//!   (rounded and projected Gram matrices, residual and eigenvalue bounds);
//! - with the cargo feature `sos`: [`sdp`] (SOS programs as semidefinite programs, solved by
//!   Clarabel with the system OpenBLAS) and [`search`] (the Lyapunov search
//!   [`search::lyapunov`]), and [`certify`] (the proof of a found certificate).

pub mod cert;
#[cfg(feature = "sos")]
pub mod certify;
pub mod exact;
pub mod flow;
pub mod linalg;
pub mod poly;
pub mod proof;
#[cfg(feature = "sos")]
mod region;
#[cfg(feature = "sos")]
pub mod sdp;
#[cfg(feature = "sos")]
pub mod search;
pub mod system;

pub use cert::{certified_loop, check, to_json, to_text, CertStatus, Certificate, CheckReport, SolveInfo};
pub use poly::{monomials, sum_squares, Poly, PolyError};
#[cfg(feature = "sos")]
pub use search::{is_sos, lyapunov, lyapunov_for, prove_certificate, Options};
pub use system::{PolySystem, SosError};
