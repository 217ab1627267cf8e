//! A fault-injection harness for `selftrig run --out DIR` (fresh, `--resume`, `--force`,
//! `--shard I/N`) and `selftrig merge`.
//!
//! A *sequence* takes a small generated scenario ([`scenario`]), computes its reference (one
//! uninterrupted run; for shards each shard and their merge too), then carries out random
//! operations on a work directory ([`ops`], [`steps`]): runs, signals at random instants,
//! two writers at once, a full disk, a torn last line, merges; at most one edit of a record
//! line, the scenario or its table; and a final clean `--resume` (and `merge`). After every
//! operation the [`invariants`] are checked: a command either succeeds or is refused with a
//! message naming the cause (or ends by the signal sent) and leaves the complete results as
//! they were; the end is the reference byte for byte, or, after an edit, a refusal naming the
//! edited file (`runs.jsonl:N` for a record).
//!
//! Two test hooks of the program are used when it has them (found out by [`context::probe`]):
//! `SELFTRIG_FAULT_SLOW_MS` and `SELFTRIG_FAULT_FAIL_AFTER`; without them the faults that
//! need them are tallied as `(unavailable)`.
//!
//! Shared by `tests/it/fault_injection.rs` (a fixed-seed slice) and
//! `crates/selftrig-cli/examples/fault_campaign.rs` (a campaign of a given length); each uses a part of it.
#![allow(dead_code)]

pub mod context;
pub mod edits;
pub mod invariants;
pub mod ops;
pub mod process;
pub mod report;
pub mod rng;
pub mod scenario;
pub mod sequence;
pub mod snapshot;
pub mod steps;

use std::path::PathBuf;
use std::time::{Duration, Instant};

pub use context::Hooks;
pub use report::{SequenceReport, Tally};

/// How long a campaign goes on: a number of sequences, a time, or the first of both.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    pub sequences: Option<usize>,
    pub time: Option<Duration>,
}

/// A campaign: sequences drawn from `seed` with the binary `bin`, in directories under `root`.
pub struct Campaign {
    pub bin: PathBuf,
    pub root: PathBuf,
    pub seed: u64,
    /// Keep the directories of sequences with a violation (else every one is removed).
    pub keep_failed: bool,
}

impl Campaign {
    /// The hooks the binary has.
    pub fn hooks(&self) -> Hooks {
        let h = context::probe(&self.bin, &self.root.join("probe"));
        let _ = std::fs::remove_dir_all(self.root.join("probe"));
        h
    }

    /// The seed of the `k`-th sequence.
    pub fn sequence_seed(&self, k: usize) -> u64 {
        let mut r = rng::Rng::new(self.seed ^ (k as u64).wrapping_mul(0xd134_2543_de82_ef95));
        r.next_u64()
    }

    /// Runs sequences until `limits`, calling `each` after each one; the tally.
    pub fn run(&self, hooks: Hooks, limits: Limits, mut each: impl FnMut(usize, &SequenceReport)) -> Tally {
        let start = Instant::now();
        let mut tally = Tally::default();
        for k in 0.. {
            let over_count = limits.sequences.is_some_and(|n| k >= n);
            let over_time = limits.time.is_some_and(|t| start.elapsed() >= t);
            if over_count || over_time {
                break;
            }
            let r = self.one(hooks, self.sequence_seed(k));
            each(k, &r);
            tally.add(r);
        }
        tally
    }

    /// The sequence of `seed`, in `root/seq-SEED`.
    pub fn one(&self, hooks: Hooks, seed: u64) -> SequenceReport {
        let dir = self.root.join(format!("seq-{seed:016x}"));
        let r = sequence::run(&self.bin, hooks, &dir, seed);
        if r.violations() == 0 || !self.keep_failed {
            let _ = std::fs::remove_dir_all(&dir);
        }
        r
    }
}

/// A fresh directory `NAME-PID` in the temporary directory.
pub fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}
