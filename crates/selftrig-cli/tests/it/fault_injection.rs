//! Fault injection on `selftrig run --out` (fresh, `--resume`, `--force`, `--shard`) and
//! `selftrig merge`: a fixed-seed slice of the sequences of `tests/support/faults` (signals at
//! random instants, two writers at once, a full disk, torn and edited journal lines, edited
//! scenarios and tables), every invariant checked after every operation. A violation fails
//! the test with its reproducer: the scenario and the operations. `crates/selftrig-cli/examples/fault_campaign.rs`
//! runs the same sequences for as long as asked.

#[path = "../support/faults/mod.rs"]
mod faults;

use faults::{Campaign, Limits};
use std::time::Duration;

/// The slice: this many sequences from this seed, cut short after `BUDGET` (about 1.7 s a
/// sequence on two cores).
const SEED: u64 = 0x5e1f_7219_0f0a_u64;
const SEQUENCES: usize = 22;
const BUDGET: Duration = Duration::from_secs(50);

#[test]
fn faults_never_lose_or_mix_results() {
    let c = Campaign { bin: env!("CARGO_BIN_EXE_selftrig").into(), root: faults::scratch("selftrig-fault-injection"), seed: SEED, keep_failed: true };
    let hooks = c.hooks();
    eprintln!("hooks of the binary: {hooks:?}");
    let tally = c.run(hooks, Limits { sequences: Some(SEQUENCES), time: Some(BUDGET) }, |k, r| {
        eprintln!("sequence {k} (seed {:#018x}, {} steps): {} violations", r.seed, r.steps.len(), r.violations());
    });
    eprintln!("{}", tally.summary());
    if tally.failed.is_empty() {
        let _ = std::fs::remove_dir_all(&c.root);
        return;
    }
    panic!(
        "{} of {} sequences broke an invariant (directories kept in {}):\n{}\n{}",
        tally.failed.len(),
        tally.sequences,
        c.root.display(),
        tally.summary(),
        tally.reproducers()
    );
}
