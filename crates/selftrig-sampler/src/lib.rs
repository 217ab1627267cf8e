//! Robust self-triggered sampling formulas, after U. Tiberi and K. H. Johansson, "On the
//! robustness of self-triggered sampling of nonlinear control systems".
//!
//! `#![no_std]`, no allocation, only [`libm`]: the samplers can run on the
//! microcontroller that closes the loop.
//!
//! # Setting
//!
//! A plant `xdot = f(eta, x, u, w)` with uncertain parameters `eta` in a compact set and a
//! disturbance `|w| <= wbar` is controlled by sample and hold, `u(t) = kappa(x_k)` on
//! `[t_k, t_{k+1})`. A *self-triggered* sampler computes `t_{k+1}` at `t_k` from `x_k`
//! alone. Lemma 1 (Gronwall) bounds the sampling error:
//!
//! ```text
//! |x_k - x(t)| <= (M1 |x_k| + M2 wbar)(e^{L (t - t_k)} - 1),   t in [t_k, t_{k+1}),
//! ```
//!
//! where `|xi(t)| <= M1 |xi_k| + M2 wbar` bounds the continuous-time closed loop and `L` is
//! a Lipschitz constant over all `eta`.
//!
//! # The samplers
//!
//! * Proposition 1, (7) ([`Lebesgue`]): the first time the bound can reach
//!   `delta`,
//!   `t_{k+1} = t_k + (1/L) ln(1 + delta/(M1 |x_k| + M2 wbar))`.
//! * Theorem 1, (9) ([`Universal`]):
//!   `t_{k+1} = t_k + (1/nu1) ln(1 + nu0/(nu2 |x_k| + nu3))`, with `nu_i > 0`, covered by
//!   the theorem when the tuning rule (8) holds ([`TuningRule`]):
//!   `max_{r >= 0} (M1 r + M2 wbar) L [(1 + nu0/(nu2 r + nu3))^(L/nu1) - 1] <= delta`.
//!   The intervals lie in `[h_min, h_max]`, eventually in `[h_mid, h_max]`:
//!   - (10) `h_min = (1/nu1) ln(1 + nu0/(nu2 (M1 |x_0| + M2 wbar) + nu3))` (with the
//!     erratum `M2 wbar` for the printed `M2`),
//!   - (11) `h_mid = (1/nu1) ln(1 + nu0/(nu2 b + nu3))`, `b` the ultimate bound,
//!   - (12) `h_max = (1/nu1) ln(1 + nu0/nu3)`.
//! * Theorems 2 and 3, (14) and (16) ([`functional_interval`],
//!   [`NuFunctions`], [`interval_of`]): the same formula with `nu_i` functions of
//!   `|x_k|`, `t_{k+1} = t_k + (1/nu1(r)) ln(1 + nu0(r)/(nu2(r) + nu3(r)))`,
//!   `r = |x_k|` (Theorem 1 is `nu2(r) = nu2 r`).
//!
//! With `nu = (delta, L, M1, M2 wbar)` Theorem 1's sampler is Proposition 1's
//! ([`Lebesgue::as_universal`]).
//!
//! Under transmission delays up to `D` and up to `m` consecutive packet losses, (8) becomes
//! the delay-aware rule of [`delay`] (derived there from Lemma 1's (6)):
//! `(M1 r + M2 wbar) L [E' e^{L D} - 1] + sigma E' (e^{L D} - 1) <= delta` on `[0, R]`,
//! `E' = (1 + nu0/(nu2 r + nu3))^(L/nu1) e^{L m h_max}`, `sigma = max(delta, sigma0)` with
//! `sigma0` the forcing of the input before the first packet ([`delay::check`],
//! [`max_delay`], [`tune_delayed`]).
//!
//! # Equation numbers
//!
//! Comments across `selftrig` cite the paper's equations by number, `(N)`. The paper's LaTeX
//! source labels them; its equations are numbered in order (the article class, one number per
//! numbered line, the appendix continuing the count):
//!
//! | number | LaTeX label | what it is |
//! | --- | --- | --- |
//! | (1) | `eqn:nominal plant` | the plant `xi' = f(eta, xi, u, w)` |
//! | (2) | `eqn:closed-loop CT` | the continuous-time closed loop `xi' = f(eta, xi, kappa(xi), w)` |
//! | (3) | `eqn:STC def` | event-triggered sampling `t_{k+1} = min{t > t_k : Gamma(x, x_k) = 0}` |
//! | (4) | `eqn:sampled-data` | the sampled-data loop `x' = f(eta, x, kappa(x_k), w)` on `[t_k, t_{k+1})` |
//! | (5) | `eqn:rigid-body` | the rigid body of Section 3 |
//! | (6) | `eqn:upper-bound` | Lemma 1: `|g(t)| <= (M1 |x_k| + M2 wbar)(e^{L (t - t_k)} - 1)` |
//! | (7) | `eqn:Lebesgue sts` | Proposition 1's sampler |
//! | (8) | `eqn:tuning rule sim` | Theorem 1's tuning rule |
//! | (9) | `eqn:universal sts` | Theorem 1's sampler |
//! | (10) | `eqn:h_min` | the smallest interval `h_min` |
//! | (11) | `eqn:h_mid` | the interval at the ultimate bound, `h_mid` |
//! | (12) | `eqn:h_max` | the largest interval `h_max` |
//! | (13) | `eqn:tuning rule sim asympt` | Theorem 2's tuning rule (`beta(r, 0) + gamma_1(wbar)`, `nu2(r)`) |
//! | (14) | `eqn:sts nonlinear` | Theorem 2's sampler |
//! | (15) | `eqn:tuning rule sim global` | Theorem 3's tuning rule (`Lhat(r)`, every `nu_i(r)`) |
//! | (16) | `eqn:sts global` | Theorem 3's sampler |
//! | (17)-(20) | (unlabelled, appendix) | the proof of Lemma 1: `g(t)` and its Gronwall bound |
//! | (21) | `eqn:LyapunovCandidateNonlinear` | the ISS-Lyapunov function's constants `c1`..`c5` |
//! | (22)-(25) | (unlabelled, appendix) | the proofs of Proposition 1 and Theorem 1 (`Vdot` bounds, `h_min` of Proposition 1, `delta bar`) |
//!
//! # Numerics
//!
//! `ln(1 + s)` is always computed as `log1p(s)` and `(1 + s)^p - 1` as
//! `expm1(p log1p(s))`, so the intervals keep full relative precision when
//! `s = nu0/(nu2 r + nu3)` is tiny (large states). The interval functions do no
//! validation (constructors do), so they cost a division and a `log1p`.
//!
//! ```
//! use selftrig_sampler::{Lebesgue, TuningRule, Universal};
//!
//! // Table 2 of the paper: nu = (0.05 delta, L, 3.3, 7.86), delta = 2.8.
//! let s = Universal::new([0.05 * 2.8, 61.1945, 3.3, 7.86])?;
//! // h_max = ln(1 + 0.14/7.86)/61.1945 = 0.2885 ms; the paper prints 0.288 ms.
//! assert!((s.h_max() - 0.288e-3).abs() < 1e-6);
//!
//! // Proposition 1 with a disturbance is Theorem 1 with nu = (delta, L, M1, M2 wbar).
//! let leb = Lebesgue::new(61.1945, 2.414, 1.0, 2.8, 0.6)?;
//! let uni = leb.as_universal().unwrap();
//! assert_eq!(leb.interval(1.5), uni.interval(1.5));
//!
//! // Is Table 1's tuning covered by Theorem 1 with M1 = 2.414? No.
//! let table1 = Universal::new([0.42, 61.1945, 10.0, 1e-6])?;
//! let rule = TuningRule::new(61.1945, 2.414, 1.0, 2.8, 0.0)?;
//! assert!(!rule.check(&table1).satisfied);
//! # Ok::<(), selftrig_sampler::SamplerError>(())
//! ```
#![no_std]
#![warn(missing_docs)]

mod baselines;
mod choose_nu;
pub mod delay;
mod error;
pub mod formula;
mod functional;
mod lebesgue;
pub mod tuning;
mod universal;

pub use baselines::{Homogeneous, IssGronwall};
pub use choose_nu::{min_nu2, tune, tune_delayed, TuneError, Tuned};
pub use delay::{max_delay, max_delay_on, DelayCheck, MaxDelay, NetworkBounds};
pub use error::SamplerError;
pub use formula::Arith;
pub use functional::{functional_interval, interval_of, NuFunctions};
pub use lebesgue::Lebesgue;
pub use tuning::{Argmax, TuningCheck, TuningRule};
pub use universal::Universal;

/// `(1 + s)^p - 1`, accurate for tiny `s` and for `p s` near zero.
#[inline]
pub(crate) fn pow1p_m1(s: f64, p: f64) -> f64 {
    libm::expm1(p * libm::log1p(s))
}
