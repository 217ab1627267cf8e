//! SIGINT and SIGTERM during `selftrig run --out`, and `--resume`: an interrupted run exits
//! 130 or 143 with the runs kept in a `runs.jsonl` that parses line by line, and `--resume`
//! ends with the files of an uninterrupted run, byte for byte (also for a shard, merged);
//! a torn last line is run again; a `runs.jsonl` of another scenario or shard, or corrupt,
//! is refused and left as it was.

use crate::support;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};
use support::{bin, contents, listing, merge, ok, same_results, scalar_loop, stderr, tmpdir, wait_at_most, KINDS, RESULT_FILES};

/// The long batch: the rigid body of Table 1 from 300 initial conditions (900 runs, a few
/// seconds in a debug build).
fn long_scenario(dir: &Path) -> PathBuf {
    let text = include_str!("../../../../examples/rigid-body.toml");
    assert!(text.contains("count = 25"));
    let f = dir.join("long.toml");
    std::fs::write(&f, text.replace("count = 25", "count = 300")).unwrap();
    f
}

/// The uninterrupted run of the long batch (made once): its directory and stdout.
fn reference() -> &'static (PathBuf, PathBuf, Vec<u8>) {
    static R: OnceLock<(PathBuf, PathBuf, Vec<u8>)> = OnceLock::new();
    R.get_or_init(|| {
        let dir = tmpdir("reference");
        let f = long_scenario(&dir);
        let out = dir.join("out");
        let o = ok(&["run".as_ref(), f.as_ref(), "--out".as_ref(), out.as_ref(), "--threads".as_ref(), "2".as_ref(), "--quiet".as_ref()]);
        (f, out, o.stdout)
    })
}

/// A `runs.jsonl` checked line by line: it ends with a line feed, its first line is the
/// header and every other a run of the header's range, each job once. Returns the header's
/// range and the job indices recorded.
fn journal(path: &Path) -> ((usize, usize), Vec<usize>) {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.ends_with('\n'), "{}: a torn last line", path.display());
    let mut lines = text.lines();
    let header: serde_json::Value = serde_json::from_str(lines.next().unwrap()).unwrap();
    assert_eq!(header["format"], "selftrig-runs/2");
    let range = (header["range"][0].as_u64().unwrap() as usize, header["range"][1].as_u64().unwrap() as usize);
    let mut jobs = Vec::new();
    for (i, l) in lines.enumerate() {
        let v: serde_json::Value = serde_json::from_str(l).unwrap_or_else(|e| panic!("{}:{}: {e}", path.display(), i + 2));
        let j = v["index"].as_u64().unwrap() as usize;
        assert!((range.0..range.1).contains(&j) && v["status"].is_string(), "{}:{}", path.display(), i + 2);
        jobs.push(j);
    }
    let mut sorted = jobs.clone();
    sorted.sort_unstable();
    sorted.dedup();
    assert_eq!(sorted.len(), jobs.len(), "{}: a job twice", path.display());
    (range, jobs)
}

/// Starts `selftrig run SCENARIO --out OUT EXTRA --threads 2`, waits until its runs.jsonl
/// holds more than `runs` runs, sends `signals` (`kill -SIG PID` each, 50 ms apart) and
/// returns what it printed.
fn interrupted_run(scenario: &Path, out: &Path, extra: &[&str], runs: usize, signals: &[&str]) -> Output {
    let mut child = bin()
        .arg("run")
        .arg(scenario)
        .arg("--out")
        .arg(out)
        .args(extra)
        .args(["--threads", "2"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let file = out.join("runs.jsonl");
    let start = Instant::now();
    loop {
        let lines = std::fs::read(&file).map_or(0, |b| b.iter().filter(|&&c| c == b'\n').count());
        if lines > runs + 1 {
            break;
        }
        assert!(child.try_wait().unwrap().is_none(), "the run ended before it was interrupted");
        assert!(start.elapsed() < Duration::from_secs(120), "no runs in {} after two minutes", file.display());
        std::thread::sleep(Duration::from_millis(5));
    }
    for (i, sig) in signals.iter().enumerate() {
        if i > 0 {
            std::thread::sleep(Duration::from_millis(50));
        }
        let k = Command::new("kill").arg(format!("-{sig}")).arg(child.id().to_string()).status().unwrap();
        assert!(k.success(), "kill -{sig}");
    }
    wait_at_most(child, Duration::from_secs(120)).unwrap_or_else(|| panic!("the run did not stop within two minutes of {signals:?}"))
}

/// What an interrupted run must leave: exit status `code`, a message with the runs kept
/// (those in runs.jsonl, of `of`) and the resume command, a runs.jsonl that parses line by
/// line, and no other file. Returns the runs kept.
fn check_interrupted(o: &Output, out: &Path, signal: &str, code: i32, of: usize, resume: &str) -> usize {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(code), "{signal}: {err}");
    assert!(o.stdout.is_empty(), "{signal}: printed results");
    let (_, jobs) = journal(&out.join("runs.jsonl"));
    assert!(!jobs.is_empty() && jobs.len() < of, "{signal}: {} of {of} runs", jobs.len());
    let kept = format!("interrupted by {signal}: {} of {of} runs kept in runs.jsonl; go on with `", jobs.len());
    assert!(err.contains(&kept), "{signal}: `{kept}` not in: {err}");
    assert!(err.contains(resume) && !err.contains("panicked"), "{signal}: `{resume}` not in: {err}");
    assert_eq!(listing(out), ["runs.jsonl"], "{signal}");
    jobs.len()
}

/// `p` as a POSIX shell word: in single quotes when it holds a space (the test's paths hold
/// no quote).
fn shell_word(p: &Path) -> String {
    let s = p.display().to_string();
    if s.contains(' ') {
        format!("'{s}'")
    } else {
        s
    }
}

/// `selftrig run FILE --out DIR --resume --quiet` (with `extra`), which must succeed.
fn resume(scenario: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut c = bin();
    c.arg("run").arg(scenario).arg("--out").arg(out).arg("--resume").args(extra).args(["--quiet", "--threads", "2"]);
    let o = c.output().unwrap();
    assert!(o.status.success(), "--resume: {}", stderr(&o));
    o
}

/// SIGINT (exit 130) and SIGTERM (exit 143) stop the run with the finished runs kept, and
/// `--resume` finishes it: the same files and stdout as a run never interrupted.
#[test]
fn an_interrupted_run_resumes_to_the_same_files() {
    let (f, full, stdout) = reference();
    for (signal, code) in [("INT", 130), ("TERM", 143)] {
        let dir = tmpdir(&format!("sig{signal}"));
        // A directory name with a space: the command to paste quotes it.
        let out = dir.join(if signal == "TERM" { "out dir" } else { "out" });
        let o = interrupted_run(f, &out, &["--quiet"], 5, &[signal]);
        let resume_cmd = format!("selftrig run {} --out {} --resume", shell_word(f), shell_word(&out));
        let kept = check_interrupted(&o, &out, &format!("SIG{signal}"), code, 900, &resume_cmd);
        let r = resume(f, &out, &[]);
        let note = format!("--resume: {kept} of 900 runs already in runs.jsonl, {} to run", 900 - kept);
        assert!(stderr(&r).contains(&note), "SIG{signal}: `{note}` not in: {}", stderr(&r));
        assert!(&r.stdout == stdout, "SIG{signal}: the resumed run prints other results");
        same_results(&out, full, &format!("SIG{signal}"));
        let (_, jobs) = journal(&out.join("runs.jsonl"));
        assert_eq!(jobs.len(), 900);
    }
}

/// Two SIGINTs 50 ms apart while long runs are in flight (each of 300,000 sampling
/// periods): the second ends the process at once, and still leaves no torn line and no
/// staging directory; the resumed run is the uninterrupted one.
#[test]
fn a_second_signal_stops_at_once_without_a_torn_line() {
    let dir = tmpdir("twice");
    let f = dir.join("slow.toml");
    let text = scalar_loop("slow", 1.0, 3.0, 12, 30.0, "[[strategy]]\nname = \"fast periodic\"\nkind = \"periodic\"\nperiod = 1e-4\n");
    std::fs::write(&f, text).unwrap();
    let full = dir.join("full");
    ok(&["run".as_ref(), f.as_ref(), "--out".as_ref(), full.as_ref(), "--quiet".as_ref(), "--threads".as_ref(), "2".as_ref()]);
    let out = dir.join("out");
    let o = interrupted_run(&f, &out, &["--quiet"], 1, &["INT", "INT"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let (_, jobs) = journal(&out.join("runs.jsonl"));
    assert!(jobs.len() < 12, "{err}");
    assert_eq!(listing(&out), ["runs.jsonl"], "{err}");
    resume(&f, &out, &[]);
    same_results(&out, &full, "twice");
}

/// A shard interrupted and resumed, merged with the other shards, is the full run.
#[test]
fn an_interrupted_shard_resumes_and_merges_to_the_full_run() {
    let (f, full, stdout) = reference();
    let dir = tmpdir("shard");
    let dirs: Vec<PathBuf> = (1..=3).map(|i| dir.join(format!("s{i}"))).collect();
    let o = interrupted_run(f, &dirs[1], &["--shard", "2/3", "--quiet"], 5, &["INT"]);
    let (range, _) = journal(&dirs[1].join("runs.jsonl"));
    let resume_cmd = format!("selftrig run {} --out {} --shard 2/3 --resume", f.display(), dirs[1].display());
    check_interrupted(&o, &dirs[1], "SIGINT", 130, range.1 - range.0, &resume_cmd);
    let r = resume(f, &dirs[1], &["--shard", "2/3"]);
    assert!(String::from_utf8_lossy(&r.stdout).starts_with(&format!("shard 2/3: jobs {}..{} of 900", range.0, range.1)));
    for (i, d) in dirs.iter().enumerate().filter(|(i, _)| *i != 1) {
        let shard = format!("{}/3", i + 1);
        ok(&["run".as_ref(), f.as_ref(), "--shard".as_ref(), shard.as_ref(), "--out".as_ref(), d.as_ref(), "--quiet".as_ref()]);
    }
    let merged = dir.join("merged");
    let m = merge(&dirs, &merged, &[]);
    assert!(m.status.success(), "{}", stderr(&m));
    assert!(&m.stdout == stdout, "merge prints other results");
    same_results(&merged, full, "shard 2/3 resumed, merged");
}

/// The small batch of the resume cases (every strategy kind, 60 runs), and its full run.
fn small(dir: &Path) -> (PathBuf, PathBuf) {
    let f = dir.join("kinds.toml");
    std::fs::write(&f, KINDS).unwrap();
    let full = dir.join("full");
    ok(&["run".as_ref(), f.as_ref(), "--out".as_ref(), full.as_ref(), "--quiet".as_ref()]);
    (f, full)
}

/// A directory holding only `runs.jsonl` with `text`.
fn journal_dir(dir: &Path, text: &[u8]) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join("runs.jsonl"), text).unwrap();
    dir.to_path_buf()
}

/// A torn last line (the file cut in the middle of a run's line) is dropped with a note and
/// its run is run again: the final files are those of the full run, and runs.jsonl is whole.
/// A file holding nothing but a torn header (or nothing) has no run to keep: it starts afresh.
#[test]
fn a_torn_last_line_is_run_again() {
    let root = tmpdir("torn");
    let (f, full) = small(&root);
    let text = std::fs::read(full.join("runs.jsonl")).unwrap();
    let body: Vec<usize> = text.iter().enumerate().filter(|(_, &b)| b == b'\n').map(|(i, _)| i).collect();
    // Cut inside the 21st run's line, keeping 20 runs: 40 to run.
    let cut = (body[20] + body[21]) / 2;
    let d = journal_dir(&root.join("cut"), &text[..cut]);
    let o = resume(&f, &d, &[]);
    let err = stderr(&o);
    assert!(err.contains("dropped the incomplete last line") && err.contains("20 of 60 runs already in runs.jsonl, 40 to run"), "{err}");
    same_results(&d, &full, "torn line");
    assert_eq!(journal(&d.join("runs.jsonl")).1.len(), 60);
    for (tag, bytes) in [("torn-header", &text[..body[0] / 2]), ("empty", &text[..0])] {
        let d = journal_dir(&root.join(tag), bytes);
        resume(&f, &d, &[]);
        same_results(&d, &full, tag);
        assert_eq!(journal(&d.join("runs.jsonl")).1.len(), 60, "{tag}");
    }
}

/// `--resume` of a runs.jsonl of another scenario, of another shard (or of the whole batch
/// for a shard), or with a corrupt line: refused with exit 1, the file named, the directory
/// left as it was.
#[test]
fn resume_refuses_foreign_or_corrupt_runs() {
    let root = tmpdir("foreign");
    let (f, full) = small(&root);
    let other = root.join("other.toml");
    std::fs::write(&other, KINDS.replace("actual = 1.7", "actual = 1.8")).unwrap();
    let other_out = root.join("other-out");
    ok(&["run".as_ref(), other.as_ref(), "--out".as_ref(), other_out.as_ref(), "--quiet".as_ref()]);
    let shard1 = root.join("shard1");
    ok(&["run".as_ref(), f.as_ref(), "--shard".as_ref(), "1/3".as_ref(), "--out".as_ref(), shard1.as_ref(), "--quiet".as_ref()]);
    let text = std::fs::read_to_string(full.join("runs.jsonl")).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    let bad = lines[5].replacen("\"status\":\"ok\"", "\"status\":\"fine\"", 1);
    lines[5] = &bad;
    let corrupt = journal_dir(&root.join("corrupt"), (lines.join("\n") + "\n").as_bytes());
    let cases: Vec<(&str, &Path, Vec<&str>, String)> = vec![
        ("another scenario", &other_out, vec![], "another scenario".to_string()),
        ("another shard", &shard1, vec!["--shard", "2/3"], "shard 1/3".to_string()),
        ("a shard for the whole batch", &shard1, vec![], "not the whole batch".to_string()),
        ("the whole batch for a shard", &full, vec!["--shard", "1/3"], "the whole batch".to_string()),
        ("a corrupt line", &corrupt, vec![], format!("{}:6: its checksum does not match its contents", corrupt.join("runs.jsonl").display())),
    ];
    for (case, dir, extra, fragment) in cases {
        let before = contents(dir);
        let mut c = bin();
        let o = c.arg("run").arg(&f).arg("--out").arg(dir).arg("--resume").args(&extra).arg("--quiet").output().unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{case}: {err}");
        assert!(err.contains(&dir.join("runs.jsonl").display().to_string()) && err.contains(&fragment), "{case}: `{fragment}` not in: {err}");
        assert!(o.stdout.is_empty(), "{case}");
        assert!(contents(dir) == before, "{case}: the directory changed: {:?}", listing(dir));
    }
}

/// `--resume` without runs.jsonl starts afresh; on a finished directory it runs nothing and
/// rewrites the same files; a directory holding runs.jsonl without --resume or --force is
/// refused, pointing at --resume; --resume and --shard do not go with --trajectories, nor
/// --shard with --figures (which a shard would not draw).
#[test]
fn resume_without_runs_on_finished_and_refused_options() {
    let root = tmpdir("options");
    let (f, full) = small(&root);
    let fresh = root.join("fresh");
    let o = resume(&f, &fresh, &[]);
    assert!(!stderr(&o).contains("--resume:"), "{}", stderr(&o));
    same_results(&fresh, &full, "fresh");
    let before = contents(&full);
    let o = resume(&f, &full, &[]);
    assert!(stderr(&o).contains("60 of 60 runs already in runs.jsonl, 0 to run"), "{}", stderr(&o));
    assert!(contents(&full) == before, "a finished directory resumed changed: {:?}", listing(&full));

    let shard = root.join("shard");
    ok(&["run".as_ref(), f.as_ref(), "--shard".as_ref(), "3/3".as_ref(), "--out".as_ref(), shard.as_ref(), "--quiet".as_ref()]);
    for dir in [&full, &shard] {
        let before = contents(dir);
        let extra: &[&str] = if dir == &shard { &["--shard", "3/3"] } else { &[] };
        let mut c = bin();
        let o = c.arg("run").arg(&f).arg("--out").arg(dir).args(extra).arg("--quiet").output().unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert!(err.contains("runs.jsonl") && err.contains("--resume") && err.contains(&dir.display().to_string()), "{err}");
        assert!(contents(dir) == before, "refused, yet changed: {:?}", listing(dir));
    }

    for (extra, fragment) in [
        (["--resume", "--trajectories"], "--resume with --trajectories"),
        (["--shard=1/2", "--trajectories"], "--shard with --trajectories"),
        (["--shard=1/2", "--figures"], "--shard with --figures"),
    ] {
        let out = root.join("never");
        let mut c = bin();
        let o = c.arg("run").arg(&f).arg("--out").arg(&out).args(extra).arg("--quiet").output().unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{extra:?}: {err}");
        assert!(err.contains(fragment), "{extra:?}: {err}");
        assert!(!out.exists(), "{extra:?}: made {}", out.display());
    }
}

/// `--resume` on a finished directory leaves what it does not rewrite (the trajectories of
/// the earlier run). Results without a runs.jsonl (a merge's --out, or an earlier version's
/// run) are another run's: `--resume` would start afresh, so it refuses them as a run
/// without `--resume` does, leaving them as they were, unless `--force`.
#[test]
fn resume_keeps_the_files_of_its_run_and_refuses_others() {
    let root = tmpdir("keeps");
    let f = root.join("kinds.toml");
    std::fs::write(&f, KINDS).unwrap();
    let d = root.join("with-trajectories");
    ok(&["run".as_ref(), f.as_ref(), "--out".as_ref(), d.as_ref(), "--trajectories".as_ref(), "--quiet".as_ref()]);
    let before = contents(&d);
    assert_eq!(before.iter().filter(|(n, _)| n.starts_with("trajectory-")).count(), 60, "{:?}", listing(&d));
    resume(&f, &d, &[]);
    assert!(contents(&d) == before, "resumed, the directory changed: {:?}", listing(&d));

    let other = root.join("results-only");
    std::fs::create_dir_all(&other).unwrap();
    for name in RESULT_FILES {
        std::fs::copy(d.join(name), other.join(name)).unwrap();
    }
    let before = contents(&other);
    let o = bin().arg("run").arg(&f).arg("--out").arg(&other).args(["--resume", "--quiet"]).output().unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("summary.csv") && err.contains("--force") && err.contains(&other.display().to_string()), "{err}");
    assert!(contents(&other) == before, "refused, yet changed: {:?}", listing(&other));
    let o = resume(&f, &other, &["--force"]);
    assert!(stderr(&o).contains("--force: removed the 3 files of an earlier run"), "{}", stderr(&o));
    same_results(&other, &d, "afresh with --force");
}
