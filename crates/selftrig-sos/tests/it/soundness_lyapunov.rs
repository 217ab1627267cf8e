//! Soundness of `selftrig lyapunov`'s certificates on generated polynomial plants, from a
//! fixed seed for a time budget: every certificate reported `certified` must keep
//! `c1 |x|^2 <= V <= c2 |x|^2`, `Vdot <= -c3 |x|^m` and `|dV/dx| <= c4 |x|` (so `V > 0`,
//! `Vdot < 0` off the origin) at sampled points of its ball (on the sphere, inside, and down
//! to `1e-4 R`) and parameter box (corners and inside), each margin within `1e-12` of the
//! sum of the absolute values of its terms (see `tests/support/lyapunov/`). Needs the `sos`
//! feature: `OPENBLAS_NUM_THREADS=1 cargo test -p selftrig-sos --features sos --test
//! soundness_lyapunov -- --nocapture` prints the figures.
#![cfg(feature = "sos")]

#[path = "../support/lyapunov/mod.rs"]
mod lyapunov;

/// The fixed seed of the suite's cases.
const SEED: u64 = 3;

/// No case starts after this many seconds.
const SECONDS: f64 = 40.0;

/// Points checked per certificate.
const POINTS: usize = 5_000;

#[test]
fn certified_lyapunov_functions_are_positive_and_decrease_at_sampled_points() {
    let s = lyapunov::drive(SEED, SECONDS, POINTS, &|seed, o| {
        println!("case {seed}: {} ({} points, {} violation(s))", o.status, o.points, o.violations.len());
    });
    println!("{s}");
    assert!(s.certified >= 2, "only {} of {} cases gave a certified certificate: the generator no longer aims at certifiable loops", s.certified, s.cases);
    assert!(s.findings.is_empty(), "{} certified certificate(s) fail at sampled points; reproducers above", s.findings.len());
}
