//! `selftrig run --out`: the output directory checked before the runs, all or nothing, unique
//! file names, earlier results refused unless `--force`; closed pipes and full disks on stdout;
//! `--strict`.

use crate::support;
use std::path::{Path, PathBuf};
use std::process::{Output, Stdio};
use std::time::Duration;
use support::{bin, listing, scalar_loop, stderr, tmpdir, wait_at_most};

/// A small scenario: one state, `x' = a x + u`, `u = -k x`, `count` initial conditions, a
/// horizon of 2 s, and the strategies given (TOML `[[strategy]]` blocks).
fn scenario(dir: &Path, a: f64, k: f64, count: usize, strategies: &str) -> PathBuf {
    scenario_named(dir, "scenario.toml", a, k, count, 2.0, strategies)
}

fn scenario_named(dir: &Path, file: &str, a: f64, k: f64, count: usize, horizon: f64, strategies: &str) -> PathBuf {
    let text = scalar_loop("small", a, k, count, horizon, strategies);
    let f = dir.join(file);
    std::fs::write(&f, text).unwrap();
    f
}

fn periodic(name: &str, period: f64) -> String {
    format!("[[strategy]]\nname = \"{name}\"\nkind = \"periodic\"\nperiod = {period}\n")
}

fn run(args: &[&std::ffi::OsStr]) -> Output {
    bin().arg("run").args(args).output().unwrap()
}

/// Strategy names that differ only in case, or only in punctuation, would share trajectory
/// files: refused before running, naming both strategies, nothing written.
#[test]
fn names_that_share_a_file_name_are_refused() {
    for (tag, a, b) in [("case", "Robust x", "robust x"), ("punct", "fast, tight", "fast tight"), ("dots", "a.b", "a-b")] {
        let dir = tmpdir(&format!("clash-{tag}"));
        let f = scenario(&dir, -1.0, 1.0, 3, &(periodic(a, 0.1) + &periodic(b, 0.2)));
        let out = dir.join("out");
        let o = run(&[f.as_ref(), "--out".as_ref(), out.as_ref(), "--trajectories".as_ref(), "--quiet".as_ref()]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{tag}: {err}");
        assert!(err.contains(&format!("`{a}` (strategy[0])")) && err.contains(&format!("`{b}` (strategy[1])")), "{tag}: {err}");
        assert!(err.contains("same files"), "{tag}: {err}");
        assert!(o.stdout.is_empty(), "{tag}: printed results");
        assert!(!out.exists(), "{tag}: wrote {:?}", listing(&out));
    }
}

/// Names without an ASCII letter or digit get files of their own (`strategy-I`), each with
/// its own strategy's samples.
#[test]
fn non_ascii_names_get_their_own_files() {
    let dir = tmpdir("non-ascii");
    let f = scenario(&dir, -1.0, 1.0, 2, &(periodic("θ", 0.1) + &periodic("φ", 0.25)));
    let out = dir.join("out");
    let o = run(&[f.as_ref(), "--out".as_ref(), out.as_ref(), "--trajectories".as_ref(), "--quiet".as_ref()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let names = listing(&out);
    assert_eq!(
        names,
        [
            "results.json",
            "runs.csv",
            "runs.jsonl",
            "summary.csv",
            "trajectory-strategy-0-000.csv",
            "trajectory-strategy-0-001.csv",
            "trajectory-strategy-1-000.csv",
            "trajectory-strategy-1-001.csv"
        ]
    );
    // 2 s sampled every 0.1 s: 20 samples; every 0.25 s: 8 samples (plus the header line).
    let lines = |n: &str| std::fs::read_to_string(out.join(n)).unwrap().lines().count();
    assert_eq!((lines("trajectory-strategy-0-000.csv"), lines("trajectory-strategy-1-001.csv")), (21, 9));
}

/// A failure while writing (here: a directory in the way of one file) leaves the directory as
/// it was: no summary, no runs.csv, no `.partial` file, no staging directory; and, as runs
/// with trajectories cannot be resumed, no runs.jsonl either.
#[test]
fn a_failure_while_writing_leaves_nothing() {
    let dir = tmpdir("write-failure");
    let f = scenario(&dir, -1.0, 1.0, 3, &periodic("p", 0.1));
    let out = dir.join("out");
    std::fs::create_dir_all(out.join("trajectory-p-001.csv")).unwrap();
    let before = listing(&out);
    let o = run(&[f.as_ref(), "--out".as_ref(), out.as_ref(), "--trajectories".as_ref(), "--quiet".as_ref()]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("trajectory-p-001.csv"), "{err}");
    assert!(o.stdout.is_empty());
    assert_eq!(listing(&out), before, "{err}");
}

/// `--out` at a file, or where no directory can be made, is an error before any run: a batch
/// of hours is refused at once.
#[test]
fn the_output_directory_is_checked_before_the_runs() {
    let dir = tmpdir("unwritable");
    // 200,000 runs sampled every 1 ms: hours in a debug build.
    let f = scenario(&dir, -1.0, 1.0, 200_000, &periodic("p", 1e-3));
    let file = dir.join("a-file");
    std::fs::write(&file, "keep me").unwrap();
    let mut cases: Vec<(PathBuf, &str)> = vec![(file.clone(), "is not a directory"), (file.join("sub"), "a-file")];
    if Path::new("/proc/self").exists() {
        cases.push((PathBuf::from("/proc/selftrig-cannot-be-here"), "/proc/selftrig-cannot-be-here"));
        cases.push((PathBuf::from("/proc"), "cannot write in the directory /proc"));
    }
    for (out, fragment) in cases {
        let child = bin().arg("run").arg(&f).arg("--out").arg(&out).arg("--quiet").stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
        let o = wait_at_most(child, Duration::from_secs(60)).unwrap_or_else(|| panic!("{}: still running after 60 s", out.display()));
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{}: {err}", out.display());
        assert!(err.contains(fragment), "{}: `{fragment}` missing: {err}", out.display());
        assert!(o.stdout.is_empty());
    }
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "keep me");
}

/// A directory that holds results of an earlier run is refused (and left as it was); with
/// `--force` only the files `selftrig run` writes are removed, and the removal is said.
#[test]
fn earlier_results_are_refused_unless_force() {
    let dir = tmpdir("earlier");
    let out = dir.join("out");
    let args = |f: &Path, extra: &[&str]| {
        let mut a: Vec<std::ffi::OsString> = vec![f.into(), "--out".into(), out.clone().into(), "--trajectories".into(), "--quiet".into()];
        a.extend(extra.iter().map(Into::into));
        a
    };
    let f3 = scenario(&dir, -1.0, 1.0, 3, &periodic("p", 0.1));
    let o = bin().arg("run").args(args(&f3, &[])).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    std::fs::write(out.join("summary.csv.partial"), "left by a failed run").unwrap();
    let first = listing(&out);
    assert!(first.contains(&"trajectory-p-002.csv".to_string()), "{first:?}");

    let f2 = scenario(&dir, -1.0, 1.0, 2, &periodic("p", 0.1));
    let o = bin().arg("run").args(args(&f2, &[])).output().unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("result files of an earlier run") && err.contains("--force"), "{err}");
    assert!(o.stdout.is_empty());
    assert_eq!(listing(&out), first);

    let o = bin().arg("run").args(args(&f2, &["--force"])).output().unwrap();
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("removed") && err.contains("7 files") && err.contains("summary.csv.partial"), "{err}");
    assert_eq!(listing(&out), ["notes.txt", "results.json", "runs.csv", "runs.jsonl", "summary.csv", "trajectory-p-000.csv", "trajectory-p-001.csv"]);
    assert_eq!(std::fs::read_to_string(out.join("notes.txt")).unwrap(), "mine");
    assert_eq!(std::fs::read_to_string(out.join("runs.csv")).unwrap().lines().count(), 3);
    // Without --out, --force is a usage error.
    let o = bin().arg("run").arg(&f2).arg("--force").output().unwrap();
    assert_eq!(o.status.code(), Some(2));
}

/// A reader that closes the pipe early (`selftrig run ... | head -1`) is a normal end: no
/// panic, the exit status of the command itself.
#[test]
fn a_closed_pipe_is_a_normal_end() {
    let dir = tmpdir("pipe");
    let ok = scenario(&dir, -1.0, 1.0, 3, &periodic("p", 0.1));
    // x' = 3x under periodic sampling with u = 0: diverges (|x| > 1e6 at t = ln(1e6)/3 = 4.6 s).
    let unstable = scenario_named(&dir, "unstable.toml", 3.0, 0.0, 3, 10.0, &periodic("p", 0.1));
    for (f, extra, code) in [(&ok, None, 0), (&ok, Some("--format=json"), 0), (&unstable, Some("--strict"), 1)] {
        let mut child = bin().arg("run").arg(f).args(extra).arg("--quiet").stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
        drop(child.stdout.take());
        let o = child.wait_with_output().unwrap();
        let err = stderr(&o);
        assert!(!err.contains("panicked") && !err.contains("Broken pipe"), "{extra:?}: {err}");
        assert_eq!(o.status.code(), Some(code), "{extra:?}: {err}");
    }
}

/// A stdout that cannot be written (a full disk) is an error with a message, not a panic.
#[test]
fn a_full_stdout_is_an_error() {
    if !Path::new("/dev/full").exists() {
        return;
    }
    let dir = tmpdir("full");
    let f = scenario(&dir, -1.0, 1.0, 3, &periodic("p", 0.1));
    let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
    let o = bin().arg("run").arg(&f).arg("--quiet").stdout(full).output().unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("cannot write to standard output") && !err.contains("panicked"), "{err}");
}

/// `--strict`: exit status 1 when a run did not end `ok`, the results still printed and
/// written; 0 when every run ended `ok`.
#[test]
fn strict_fails_when_a_run_is_not_ok() {
    let dir = tmpdir("strict");
    // x' = 3x + u with u = 0 under periodic sampling: |x| passes the divergence bound 1e6 at
    // t = ln(1e6)/3 = 4.6 s, before the horizon of 10 s.
    let f = scenario_named(&dir, "unstable.toml", 3.0, 0.0, 3, 10.0, &periodic("p", 0.1));
    let out = dir.join("out");
    let o = bin().arg("run").arg(&f).arg("--out").arg(&out).args(["--quiet", "--strict"]).output().unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("3 of 3 runs did not end ok") && err.contains("3 diverged"), "{err}");
    assert!(String::from_utf8_lossy(&o.stdout).contains("0/3"), "the table is printed");
    assert_eq!(std::fs::read_to_string(out.join("runs.csv")).unwrap().matches(",diverged,").count(), 3);
    let o = bin().arg("run").arg(&f).arg("--quiet").output().unwrap();
    assert_eq!(o.status.code(), Some(0), "without --strict: {}", stderr(&o));
    let stable = scenario(&dir, -1.0, 1.0, 3, &periodic("p", 0.1));
    let o = bin().arg("run").arg(&stable).args(["--quiet", "--strict"]).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}
