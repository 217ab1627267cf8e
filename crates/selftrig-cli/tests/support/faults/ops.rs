//! The operations of a sequence, drawn from the generator: runs (fresh, `--resume`,
//! `--force`), a signal at a random instant, two writers at once, a full disk, a torn last
//! line, merges; then at most one edit (of a record line, the scenario or its table), whose
//! refusal is the expected end of the sequence.

use super::process::Signal;
use super::rng::Rng;
use super::scenario::Scenario;

/// How a run treats what its directory already holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    Fresh,
    Resume,
    Force,
}

impl Mode {
    pub fn flag(self) -> Option<&'static str> {
        match self {
            Mode::Fresh => None,
            Mode::Resume => Some("--resume"),
            Mode::Force => Some("--force"),
        }
    }
}

/// When a signal is sent: once the run has added this many lines to `runs.jsonl`, or after
/// this many thousandths of the time the run should take.
#[derive(Debug, Clone, Copy)]
pub enum Trigger {
    Lines(usize),
    Permille(u64),
}

/// An operation on the sequence's directories. `target` is the shard (1..=N), or 0 for the
/// whole batch.
#[derive(Debug, Clone)]
pub enum Op {
    Run {
        target: usize,
        mode: Mode,
        threads: u8,
    },
    /// A run sent `signal` (twice, 20 ms apart, when `twice`), its lines written slowly when
    /// `slow_ms > 0` (the hook `SELFTRIG_FAULT_SLOW_MS`).
    Interrupt {
        target: usize,
        mode: Mode,
        signal: Signal,
        twice: bool,
        trigger: Trigger,
        slow_ms: u64,
    },
    /// Two `run --resume` of one directory started at once.
    Concurrent {
        target: usize,
        slow_ms: u64,
    },
    /// A run whose writes fail after `fraction` of the reference's bytes (the hook
    /// `SELFTRIG_FAULT_FAIL_AFTER`).
    DiskFull {
        target: usize,
        mode: Mode,
        fraction: f64,
    },
    /// `runs.jsonl` cut inside its last record line (`salt` picks the place).
    Truncate {
        target: usize,
        salt: u64,
    },
    /// `merge` of the shards into the merge directory, its writes failing after `fraction` of
    /// the reference's bytes when given.
    Merge {
        force: bool,
        disk_full: Option<f64>,
    },
}

/// The edit that ends a sequence's faults: afterwards a refusal naming the file is expected.
#[derive(Debug, Clone, Copy)]
pub enum Edit {
    /// A bit of a record line flipped (`salt` picks the line and the bit).
    FlipBit { target: usize, salt: u64 },
    /// A digit of a number in a record line changed.
    Digit { target: usize, salt: u64 },
    /// The scenario file given another controller gain.
    Scenario,
    /// The region table given another `tau_lo`.
    Table,
}

/// A sequence's operations.
#[derive(Debug, Clone)]
pub struct Plan {
    pub ops: Vec<Op>,
    pub edit: Option<Edit>,
}

/// The fault an operation injects, for the tally.
pub fn fault_kind(op: &Op) -> String {
    match op {
        Op::Run { mode, .. } => format!("run {}", mode.flag().unwrap_or("fresh")),
        Op::Interrupt { signal, twice: true, .. } => format!("{} twice", signal.name()),
        Op::Interrupt { signal, .. } => signal.name().to_string(),
        Op::Concurrent { .. } => "two writers at once".into(),
        Op::DiskFull { .. } => "disk full".into(),
        Op::Truncate { .. } => "torn last line".into(),
        Op::Merge { disk_full: Some(_), .. } => "merge, disk full".into(),
        Op::Merge { .. } => "merge".into(),
    }
}

pub fn edit_kind(e: &Edit) -> &'static str {
    match e {
        Edit::FlipBit { .. } => "bit flipped in a record",
        Edit::Digit { .. } => "number edited in a record",
        Edit::Scenario => "scenario edited",
        Edit::Table => "table edited",
    }
}

/// A random plan for `s`: 2 to 6 operations, and an edit two times in five.
pub fn plan(rng: &mut Rng, s: &Scenario) -> Plan {
    let n = rng.range(2, 6);
    let ops = (0..n).map(|_| op(rng, s)).collect();
    let edit = rng.chance(0.4).then(|| edit(rng, s));
    Plan { ops, edit }
}

fn target(rng: &mut Rng, s: &Scenario) -> usize {
    if s.shards == 1 {
        0
    } else {
        rng.range(1, s.shards)
    }
}

fn mode(rng: &mut Rng) -> Mode {
    rng.weighted(&[(1, Mode::Fresh), (3, Mode::Resume), (1, Mode::Force)])
}

fn op(rng: &mut Rng, s: &Scenario) -> Op {
    let merge_weight = if s.shards > 1 { 1 } else { 0 };
    let kind = rng.weighted(&[(2, 0), (5, 1), (2, 2), (2, 3), (1, 4), (merge_weight, 5)]);
    let target = target(rng, s);
    match kind {
        0 => Op::Run { target, mode: mode(rng), threads: rng.pick(&[1, 2]) },
        1 => {
            let signal = rng.pick(&[Signal::Int, Signal::Term, Signal::Kill]);
            let trigger = if rng.chance(0.5) { Trigger::Lines(rng.range(0, s.jobs / s.shards)) } else { Trigger::Permille(rng.below(800)) };
            let twice = signal != Signal::Kill && rng.chance(0.3);
            Op::Interrupt { target, mode: mode(rng), signal, twice, trigger, slow_ms: rng.pick(&[0, 3, 10]) }
        }
        2 => Op::Concurrent { target, slow_ms: rng.pick(&[0, 5]) },
        3 => Op::DiskFull { target, mode: mode(rng), fraction: rng.pick(&[0.0, 0.1, 0.3, 0.6, 0.9, 1.2]) },
        4 => Op::Truncate { target, salt: rng.next_u64() },
        _ => Op::Merge { force: rng.chance(0.5), disk_full: rng.chance(0.3).then(|| rng.pick(&[0.0, 0.2, 0.5, 0.9])) },
    }
}

fn edit(rng: &mut Rng, s: &Scenario) -> Edit {
    let target = target(rng, s);
    let table = if s.table.is_some() { 1 } else { 0 };
    let salt = rng.next_u64();
    rng.weighted(&[(2, Edit::FlipBit { target, salt }), (2, Edit::Digit { target, salt }), (2, Edit::Scenario), (3 * table, Edit::Table)])
}
