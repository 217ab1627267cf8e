//! What the tests of the binary share: the binary, a fresh directory per case, a run that
//! must succeed, the result files of a run and their comparison byte for byte, the golden
//! scenario of every strategy kind, and a wait for a child process with a deadline.
//!
//! The test binary `tests/it/` includes this module once (`crate::support`); a part of it
//! may be used by no test of a build (feature-gated ones), hence `dead_code` allowed.
#![allow(dead_code)]

pub mod codegen;

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output};
use std::time::{Duration, Instant};

/// The `selftrig` binary of this build.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_selftrig"))
}

/// A fresh, empty directory `selftrig-FILE-TAG-PID` in the temporary directory, `FILE` the
/// test file's name (each test file is its own crate): no two test files or processes share one.
pub fn tmpdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("selftrig-{}-{tag}-{}", env!("CARGO_CRATE_NAME"), std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// What `o` wrote to stderr.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `selftrig ARGS`, which must succeed.
pub fn ok(args: &[&OsStr]) -> Output {
    let o = bin().args(args).output().unwrap();
    assert!(o.status.success(), "selftrig {args:?}: {}", stderr(&o));
    o
}

/// The files of a run's `--out` directory that merge and resume must give byte for byte.
pub const RESULT_FILES: [&str; 3] = ["summary.csv", "runs.csv", "results.json"];

/// The names in `dir`, sorted (hidden ones too).
pub fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

/// Every file of `dir` with its bytes.
pub fn contents(dir: &Path) -> Vec<(String, Vec<u8>)> {
    listing(dir).into_iter().map(|n| (n.clone(), std::fs::read(dir.join(&n)).unwrap())).collect()
}

/// Asserts that `dir` holds the result files of `reference`, byte for byte (`case` names
/// the check in the message).
pub fn same_results(dir: &Path, reference: &Path, case: &str) {
    for name in RESULT_FILES {
        let (a, b) = (std::fs::read(dir.join(name)), std::fs::read(reference.join(name)));
        assert!(b.is_ok(), "{case}: the reference {} has no {name}", reference.display());
        assert!(a.is_ok() && a.as_ref().ok() == b.as_ref().ok(), "{case}: {name} of {} differs from {}'s", dir.display(), reference.display());
    }
}

/// Every strategy kind on a small uncertain plant with a disturbance (the golden scenario,
/// 60 runs).
pub const KINDS: &str = include_str!("../golden/kinds.toml");

/// The path of the golden scenario of every strategy kind.
pub fn kinds_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/kinds.toml")
}

/// `selftrig example NAME` written to `dir/NAME.toml`.
pub fn example_file(dir: &Path, name: &str) -> PathBuf {
    let o = bin().args(["example", name]).output().unwrap();
    assert!(o.status.success(), "selftrig example {name}: {}", stderr(&o));
    let f = dir.join(format!("{name}.toml"));
    std::fs::write(&f, o.stdout).unwrap();
    f
}

/// Waits for `child` at most `limit` and returns what it printed; `None` after killing it
/// when it is still running then.
pub fn wait_at_most(mut child: Child, limit: Duration) -> Option<Output> {
    let start = Instant::now();
    while start.elapsed() < limit {
        if child.try_wait().unwrap().is_some() {
            return Some(child.wait_with_output().unwrap());
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = child.kill();
    let _ = child.wait();
    None
}

/// `selftrig merge DIRS --out OUT` with `extra` arguments.
pub fn merge(dirs: &[PathBuf], out: &Path, extra: &[&str]) -> Output {
    bin().arg("merge").args(dirs).arg("--out").arg(out).args(extra).output().unwrap()
}

/// A scenario `name` of one state, `x' = a x + u` under `u = -k x`, from `count` initial
/// conditions on the unit sphere ({-1, 1}), over `horizon` s with tight tolerances, with the
/// `[[strategy]]` blocks `strategies`.
pub fn scalar_loop(name: &str, a: f64, k: f64, count: usize, horizon: f64, strategies: &str) -> String {
    format!(
        "name = \"{name}\"\n[model]\nstates = [\"x\"]\ninputs = [\"u\"]\ndynamics = [\"{a}*x + u\"]\n\
         [controller]\nlaw = [\"-{k}*x\"]\n[simulation]\nhorizon = {horizon}\nrtol = 1e-8\natol = 1e-10\n\
         [initial_conditions]\nsphere = {{ radius = 1.0, count = {count} }}\n{strategies}"
    )
}
