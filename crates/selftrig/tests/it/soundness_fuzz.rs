//! Soundness of `certify` by fuzzing: random scenarios (plants with polynomial, rational,
//! transcendental and non-smooth terms, uncertain and time-varying parameters, disturbances,
//! networks; every strategy kind with a claim) from a fixed seed, for a time budget. Every
//! claim certify proves is checked by the library's simulator from at least a thousand
//! sampled states of the region, at the parameter vertices, bang-bang disturbances and the
//! network's extremes, at every instant of every hold; a plant affine in the state is also
//! compared with its closed form. Any violation fails the test with its minimal scenario and
//! witness (see `tests/support/soundness/`; the campaign example runs the same for longer:
//! `cargo run --release --example soundness_campaign -p selftrig -- --minutes 60 --seed S`).
//!
//! Print the figures with `cargo test -p selftrig --test it soundness_fuzz:: -- --nocapture`.

#[path = "../support/soundness/mod.rs"]
mod soundness;

use std::time::Instant;

use soundness::findings::{by_class, findings};
use soundness::fuzz::{drive, secs, since, Config};

/// The fixed seed of the suite's cases.
const SEED: u64 = 2024;

/// No case starts after this many seconds (about 90 s in all on two cores, debug build).
const CASE_SECONDS: f64 = 75.0;

/// Shrinking the violations found (one per class) takes at most this long.
const SHRINK_SECONDS: f64 = 40.0;

/// Certify's budget of boxes per strategy.
const MAX_BOXES: usize = 3000;

#[test]
fn certify_proves_nothing_the_simulator_refutes() {
    let start = Instant::now();
    let cfg = Config::new(MAX_BOXES);
    let tally = drive(SEED, &cfg, 2, start + secs(CASE_SECONDS), (0, u64::MAX), &|_, _| {});
    let found = findings(&tally.raw, &cfg, Instant::now() + secs(SHRINK_SECONDS));
    println!("soundness fuzz, seed {SEED}: {} in {:.1} s", tally.line(), since(start));
    for (class, list) in by_class(&found) {
        println!("  {} violation(s): {class}", list.len());
    }
    for f in &found {
        println!("\n{}", f.text);
    }
    for m in &tally.mismatches {
        println!("checker mismatch: {m}");
    }
    for e in tally.errors.iter().take(5) {
        println!("certify refused a case: {e}");
    }
    for m in &tally.inconclusive_examples {
        println!("inconclusive (the simulator stopped at a jump of the field): {m}");
    }
    assert!(tally.checked >= 5, "only {} proofs were checked: the generator no longer aims at provable claims", tally.checked);
    assert!(tally.mismatches.is_empty(), "the checker disagrees with itself: {:#?}", tally.mismatches);
    let summary: Vec<String> = by_class(&found).iter().map(|(c, l)| format!("{} x {c}", l.len())).collect();
    assert!(found.is_empty(), "certify proved {} false claim(s): {}; reproducers above", found.len(), summary.join("; "));
}
