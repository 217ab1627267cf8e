//! The flow of `selftrig design FILE --radius R` and of Python's `Scenario.design`, in one
//! place: the delay request checked (before anything is computed), the delays the scenario's
//! `[network]` implies, the report, and its delay section.

use std::path::Path;

use super::{certificate_m1, check_network, delays_of, report, DesignError, DesignReport};
use crate::scenario::Problem;

/// What is asked about transmission delays (`--d-max`, `--delay D`, `--losses M`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DelayRequest {
    /// Report each robust strategy's `d_max`, the largest delay its tuning tolerates.
    pub d_max: bool,
    /// Also check the delay-aware rule at this delay \[s\] (implies the report).
    pub delay: Option<f64>,
    /// At most this many consecutive lost packets (implies the report).
    pub losses: Option<u32>,
}

impl DelayRequest {
    /// Whether a delay report is asked for.
    pub fn asked(&self) -> bool {
        self.d_max || self.delay.is_some() || self.losses.is_some()
    }

    /// The values given: a delay finite and `>= 0`, losses within the limit.
    pub fn check(&self) -> Result<(), DesignError> {
        if self.asked() {
            check_network(self.delay, self.losses.unwrap_or(0))?;
        }
        Ok(())
    }
}

/// The design report of `p` over `|x| <= radius` (seeded estimates), with `M1` from a
/// Lyapunov certificate file when given, and the delay report when asked for or when the
/// scenario has a `[network]` ([`delays_of`]).
pub fn design(p: &Problem, radius: f64, seed: u64, certificate: Option<&Path>, delays: &DelayRequest) -> Result<DesignReport, DesignError> {
    delays.check()?;
    let at = delays_of(p, delays.asked(), delays.delay, delays.losses)?;
    let proven = certificate.map(|c| certificate_m1(p, c, radius)).transpose()?;
    let r = report(p, radius, seed, proven)?;
    match at {
        Some((d, m)) => r.with_delays(p, d, m),
        None => Ok(r),
    }
}
