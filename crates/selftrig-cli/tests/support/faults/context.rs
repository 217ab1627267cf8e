//! A sequence's setting: the binary, which test hooks it has, the sequence's directories
//! (the scenario, the work directory or shard directories, the merge directory) and its
//! reference results; and the command lines of `run` and `merge` there.

use super::ops::Mode;
use super::process::{self, Invocation};
use super::scenario::{Scenario, FILE};
use super::snapshot::Snapshot;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The test hooks the binary reads from its environment (absent until the program has them).
#[derive(Debug, Clone, Copy, Default)]
pub struct Hooks {
    /// `SELFTRIG_FAULT_SLOW_MS`: each journal line written in two halves, a pause between.
    pub slow: bool,
    /// `SELFTRIG_FAULT_FAIL_AFTER`: writes fail with ENOSPC after so many bytes.
    pub fail_after: bool,
}

pub const SLOW: &str = "SELFTRIG_FAULT_SLOW_MS";
pub const FAIL_AFTER: &str = "SELFTRIG_FAULT_FAIL_AFTER";

/// Eight runs of a few milliseconds each, for the probes.
const PROBE: &str = "name = \"probe\"\n[model]\nstates = [\"x\"]\ninputs = [\"u\"]\ndynamics = [\"x + u\"]\n\
    [controller]\nlaw = [\"-3.0*x\"]\n[simulation]\nhorizon = 1.0\n[initial_conditions]\n\
    sphere = { radius = 1.0, count = 4 }\n[[strategy]]\nname = \"p\"\nkind = \"periodic\"\nperiod = 0.01\n\
    [[strategy]]\nname = \"e\"\nkind = \"event\"\nrule = \"relative\"\nc = 0.1\n";

/// Finds out which hooks `bin` has, by their effect in `dir`: eight lines written with a
/// 40 ms pause each take at least a quarter of a second more; a run allowed 10 bytes fails
/// on a full disk.
pub fn probe(bin: &Path, dir: &Path) -> Hooks {
    std::fs::create_dir_all(dir).unwrap();
    let f = dir.join("probe.toml");
    std::fs::write(&f, PROBE).unwrap();
    let run = |out: &str| {
        Invocation::new(["run".as_ref(), f.as_os_str(), "--out".as_ref(), dir.join(out).as_os_str(), "--quiet".as_ref(), "--threads".as_ref(), "1".as_ref()])
    };
    let base = process::run(bin, &run("base"));
    assert!(base.success(), "the probe scenario does not run: {}", base.stderr);
    let slow = process::run(bin, &run("slow").hook(SLOW, 40));
    let full = process::run(bin, &run("full").hook(FAIL_AFTER, 10));
    Hooks {
        slow: slow.success() && slow.elapsed >= base.elapsed + Duration::from_millis(240),
        fail_after: !full.success() && full.stderr.contains("No space left on device"),
    }
}

/// One sequence's setting.
pub struct Ctx<'a> {
    pub bin: &'a Path,
    pub hooks: Hooks,
    pub root: PathBuf,
    pub scenario: Scenario,
    /// The result files (and journal) of the uninterrupted run.
    pub reference: Snapshot,
    /// The reference of the edited scenario, once it has been edited.
    pub edited: Option<Snapshot>,
    /// How long the uninterrupted run took, and the bytes of its output directory.
    pub ref_time: Duration,
    pub ref_bytes: u64,
}

impl Ctx<'_> {
    pub fn file(&self) -> PathBuf {
        self.root.join(FILE)
    }

    /// The directory of `target`: the shard's (1..=N), or the work directory (0).
    pub fn dir(&self, target: usize) -> PathBuf {
        if target == 0 {
            self.root.join("work")
        } else {
            self.root.join(format!("shard-{target}"))
        }
    }

    pub fn merged(&self) -> PathBuf {
        self.root.join("merged")
    }

    /// The targets a final `--resume` goes over.
    pub fn targets(&self) -> Vec<usize> {
        if self.scenario.shards == 1 {
            vec![0]
        } else {
            (1..=self.scenario.shards).collect()
        }
    }

    /// `selftrig run FILE --out DIR --quiet --threads T [MODE] [--shard I/N]`.
    pub fn run(&self, target: usize, mode: Mode, threads: u8) -> Invocation {
        let mut inv = Invocation::new(["run".as_ref(), self.file().as_os_str(), "--out".as_ref(), self.dir(target).as_os_str()])
            .arg("--quiet")
            .arg("--threads")
            .arg(threads.to_string());
        if let Some(flag) = mode.flag() {
            inv = inv.arg(flag);
        }
        if target > 0 {
            inv = inv.arg("--shard").arg(format!("{target}/{}", self.scenario.shards));
        }
        inv
    }

    /// `selftrig merge SHARD... --out MERGED --quiet [--force]`.
    pub fn merge(&self, force: bool) -> Invocation {
        let mut inv = Invocation::new(["merge"]);
        for t in self.targets() {
            inv = inv.arg(self.dir(t));
        }
        inv = inv.arg("--out").arg(self.merged());
        if force {
            inv.arg("--force")
        } else {
            inv
        }
    }

    /// How long a run of one target should take with lines written `slow_ms` slowly (a
    /// shard's share of the whole, and the pauses of each line's two halves).
    pub fn expected_time(&self, slow_ms: u64) -> Duration {
        let n = self.scenario.shards as u32;
        let lines = (self.scenario.jobs as u32).div_ceil(n) + 1;
        self.ref_time / n + Duration::from_millis(20 + slow_ms * u64::from(lines))
    }
}
