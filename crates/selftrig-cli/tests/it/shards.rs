//! `selftrig run --shard I/N` and `selftrig merge`: shards merged are the full run to the
//! byte (files and stdout), for several N, strategy kinds and runs that do not end `ok`;
//! every shard set that is not one batch's complete shards is refused, naming the file, with
//! nothing written; the shards are balanced by work, not by count.

use crate::support;
use std::path::{Path, PathBuf};
use support::{bin, listing, merge, ok, same_results, scalar_loop, stderr, tmpdir, KINDS};

/// Runs that do not all end `ok`: `0*sqrt(x + 1e200)` is NaN from x0 = -1e201 (every
/// strategy `failed` at t = 0); a period of 1 s does not stabilise `x' = x - 3 x_k` (the
/// sampled loop multiplies x by e - 3 (e - 1) = -2.44 a second), whose cost, weighted by
/// 1e10, passes the largest double before |x| reaches the divergence bound 1e150 (`failed`
/// with a cost of inf); the event rule with c = 1e-6 samples every 0.5 us and hits the cap
/// of 1000 updates (`zeno`); the continuous loop from 1 and 0.3 ends `ok`.
const BAD: &str = "name = \"bad\"\n[model]\nstates = [\"x\"]\ninputs = [\"u\"]\n\
    dynamics = [\"x + u + 0*sqrt(x + 1e200)\"]\n[controller]\nlaw = [\"-3*x\"]\n\
    [simulation]\nhorizon = 400.0\nstate_weight = 1e10\ndivergence_bound = 1e150\nrtol = 1e-8\n\
    atol = 1e-10\nmax_updates = 1000\n[initial_conditions]\npoints = [[1.0], [-1e201], [0.3]]\n\
    [[strategy]]\nname = \"continuous\"\nkind = \"continuous\"\n\
    [[strategy]]\nname = \"slow periodic\"\nkind = \"periodic\"\nperiod = 1.0\n\
    [[strategy]]\nname = \"tight event\"\nkind = \"event\"\nrule = \"relative\"\nc = 1e-6\n";

/// `x' = 3x + u`, `u = 0` under periodic sampling: |x| passes the divergence bound 1e6 at
/// t = ln(1e6)/3 = 4.6 s from |x0| = 1: every run of both strategies ends `diverged`.
const UNSTABLE: &str = "name = \"unstable\"\n[model]\nstates = [\"x\"]\ninputs = [\"u\"]\n\
    dynamics = [\"3*x + u\"]\n[controller]\nlaw = [\"0*x\"]\n[simulation]\nhorizon = 10.0\n\
    rtol = 1e-8\natol = 1e-10\n[initial_conditions]\nsphere = { radius = 1.0, count = 3 }\n\
    [[strategy]]\nname = \"p\"\nkind = \"periodic\"\nperiod = 0.1\n\
    [[strategy]]\nname = \"e\"\nkind = \"event\"\nrule = \"relative\"\nc = 0.1\n";

/// The bytes of `dir/name`.
fn bytes(dir: &Path, name: &str) -> Vec<u8> {
    std::fs::read(dir.join(name)).unwrap_or_else(|e| panic!("{}: {e}", dir.join(name).display()))
}

/// The range `A..B` and total `T` of a shard's stdout line `shard I/N: jobs A..B of T, ...`.
fn printed_range(stdout: &[u8], shard: &str) -> (usize, usize, usize) {
    let s = String::from_utf8_lossy(stdout);
    let rest = s.strip_prefix(&format!("shard {shard}: jobs ")).unwrap_or_else(|| panic!("{s}"));
    let (range, rest) = rest.split_once(" of ").unwrap();
    let (a, b) = range.split_once("..").unwrap();
    let t = rest.split_once(',').unwrap().0;
    (a.parse().unwrap(), b.parse().unwrap(), t.parse().unwrap())
}

/// Runs the `n` shards of `scenario` into `root/n-I` and returns their directories, checking
/// that the printed ranges tile the batch and that a shard writes only runs.jsonl.
fn run_shards(scenario: &Path, root: &Path, n: usize) -> Vec<PathBuf> {
    let mut dirs = Vec::new();
    let mut next = 0;
    let mut total = None;
    for i in 1..=n {
        let d = root.join(format!("{n}-{i}"));
        let shard = format!("{i}/{n}");
        let o = ok(&["run".as_ref(), scenario.as_ref(), "--shard".as_ref(), shard.as_ref(), "--out".as_ref(), d.as_ref(), "--quiet".as_ref()]);
        let (a, b, t) = printed_range(&o.stdout, &shard);
        assert_eq!(a, next, "shard {shard} starts where {} ended", i - 1);
        assert!(b >= a && total.is_none_or(|x| x == t), "shard {shard}: {a}..{b} of {t}");
        (next, total) = (b, Some(t));
        assert_eq!(listing(&d), ["runs.jsonl"], "shard {shard}");
        // The header and one line per job of the range.
        assert_eq!(std::fs::read_to_string(d.join("runs.jsonl")).unwrap().lines().count(), 1 + b - a, "shard {shard}");
        dirs.push(d);
    }
    assert_eq!(Some(next), total, "the last shard ends at the batch's end");
    dirs
}

/// Shards 1..N for N in {1, 2, 3, 7}, given to merge in reverse order, merged are the full
/// run: summary.csv, runs.csv and results.json byte for byte, and merge prints what run
/// prints (table and JSON). On every strategy kind, and on runs that end `failed` (one with
/// a cost of inf), `zeno` and `diverged`.
#[test]
fn shards_merged_are_the_full_run_to_the_byte() {
    for (tag, text) in [("kinds", KINDS), ("bad", BAD), ("unstable", UNSTABLE)] {
        let root = tmpdir(&format!("equal-{tag}"));
        let f = root.join("scenario.toml");
        std::fs::write(&f, text).unwrap();
        let full = root.join("full");
        let table = ok(&["run".as_ref(), f.as_ref(), "--out".as_ref(), full.as_ref(), "--quiet".as_ref()]).stdout;
        let json = ok(&["run".as_ref(), f.as_ref(), "--format".as_ref(), "json".as_ref(), "--quiet".as_ref()]).stdout;
        let runs_csv = String::from_utf8(bytes(&full, "runs.csv")).unwrap();
        match tag {
            "bad" => {
                for word in [",ok,", ",failed,", ",zeno,", ",inf,"] {
                    assert!(runs_csv.contains(word), "{tag}: no {word} in\n{runs_csv}");
                }
            }
            "unstable" => assert_eq!(runs_csv.matches(",diverged,").count(), 6, "{runs_csv}"),
            _ => assert_eq!(runs_csv.matches(",ok,").count(), 60, "{runs_csv}"),
        }
        for n in [1, 2, 3, 7] {
            let mut dirs = run_shards(&f, &root, n);
            dirs.reverse();
            let (m_table, m_json) = (root.join(format!("merged-{n}")), root.join(format!("merged-{n}-json")));
            let o = merge(&dirs, &m_table, &[]);
            assert!(o.status.success(), "{tag} N = {n}: {}", stderr(&o));
            assert!(o.stdout == table, "{tag} N = {n}: merge's table differs:\n{}", String::from_utf8_lossy(&o.stdout));
            let o = merge(&dirs, &m_json, &["--format", "json"]);
            assert!(o.status.success(), "{tag} N = {n}: {}", stderr(&o));
            assert!(o.stdout == json, "{tag} N = {n}: merge's JSON differs");
            for m in [&m_table, &m_json] {
                same_results(m, &full, &format!("{tag} N = {n}"));
            }
        }
    }
}

/// What a refused merge must show: exit 1, a message naming `names` (the file or directory
/// and what is wrong), nothing on stdout, no --out directory.
fn refused(dirs: &[PathBuf], out: &Path, names: &[&str], case: &str) {
    let o = merge(dirs, out, &[]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{case}: {err}");
    assert!(err.starts_with("error: ") && !err.contains("panicked"), "{case}: {err}");
    for n in names {
        assert!(err.contains(n), "{case}: `{n}` not in: {err}");
    }
    assert!(o.stdout.is_empty(), "{case}: printed {}", String::from_utf8_lossy(&o.stdout));
    assert!(!out.exists(), "{case}: wrote {}", out.display());
}

/// A copy of shard directory `from` as `to`, its runs.jsonl changed by `edit`.
fn copy_shard(from: &Path, to: &Path, edit: impl FnOnce(String) -> String) -> PathBuf {
    std::fs::create_dir_all(to).unwrap();
    let text = std::fs::read_to_string(from.join("runs.jsonl")).unwrap();
    std::fs::write(to.join("runs.jsonl"), edit(text)).unwrap();
    to.to_path_buf()
}

/// The lines of `text` but line `n` (1-based).
fn without_line(text: &str, n: usize) -> String {
    text.lines().enumerate().filter(|(i, _)| i + 1 != n).map(|(_, l)| format!("{l}\n")).collect()
}

/// Every shard set that is not the complete shards of one batch is refused with exit 1, a
/// message naming the file and what is wrong, and nothing written: a missing shard, a
/// doubled one, one of another scenario (one value changed), one of another N, one with a
/// run removed, one whose scenario text was edited (as the first shard, whose text merge
/// uses, and as another), one of another program version, one with a corrupt line in the
/// middle, an empty runs.jsonl, a directory without runs.jsonl, and headers edited to
/// overlapping ranges.
#[test]
fn merge_refuses_what_is_not_one_batch() {
    let root = tmpdir("refuse");
    let f = root.join("kinds.toml");
    std::fs::write(&f, KINDS).unwrap();
    let s = run_shards(&f, &root, 3);
    let other = root.join("other.toml");
    std::fs::write(&other, KINDS.replace("actual = 1.7", "actual = 1.8")).unwrap();
    let foreign = run_shards(&other, &root.join("other"), 3);
    let two = run_shards(&f, &root, 2);
    let out = root.join("merged");
    let (s1, s2, s3) = (s[0].clone(), s[1].clone(), s[2].clone());
    let p = |d: &Path| d.display().to_string();

    refused(&[s1.clone(), s3.clone()], &out, &["1 of 3 shards missing: 2"], "missing");
    let again = copy_shard(&s2, &root.join("again"), |t| t);
    refused(&[s1.clone(), s2.clone(), again.clone(), s3.clone()], &out, &["shard 2/3 is given twice", &p(&s2), &p(&again)], "doubled");
    refused(&[s1.clone(), foreign[1].clone(), s3.clone()], &out, &[&p(&foreign[1]), "another batch"], "foreign");
    refused(&[s1.clone(), s2.clone(), s3.clone(), two[1].clone()], &out, &[&p(&two[1]), "cut into 2 shards, not 3"], "another N");
    let short = copy_shard(&s2, &root.join("short"), |t| without_line(&t, 3));
    refused(&[s1.clone(), short.clone(), s3.clone()], &out, &[&p(&short), "incomplete"], "incomplete");
    let edit = |t: String| {
        assert!(t.lines().next().unwrap().contains("actual = 1.7"));
        t.replacen("actual = 1.7", "actual = 1.9", 1)
    };
    let edited1 = copy_shard(&s1, &root.join("edited1"), edit);
    refused(&[edited1.clone(), s2.clone(), s3.clone()], &out, &[&p(&edited1), "fingerprint"], "edited text, first shard");
    let edited2 = copy_shard(&s2, &root.join("edited2"), edit);
    refused(&[s1.clone(), edited2.clone(), s3.clone()], &out, &[&p(&edited2), "fingerprint"], "edited text, second shard");
    let old = copy_shard(&s2, &root.join("old"), |t| t.replacen(&format!("\"version\":\"{}\"", env!("CARGO_PKG_VERSION")), "\"version\":\"0.0.1\"", 1));
    refused(&[s1.clone(), old.clone(), s3.clone()], &out, &[&p(&old), "written by selftrig 0.0.1"], "another version");
    let corrupt = copy_shard(&s2, &root.join("corrupt"), |t| {
        let mut lines: Vec<String> = t.lines().map(str::to_string).collect();
        lines[2] = lines[2].replacen("\"cost\":", "\"cost\":\"x", 1);
        lines.iter().map(|l| format!("{l}\n")).collect()
    });
    refused(
        &[s1.clone(), corrupt.clone(), s3.clone()],
        &out,
        &[&format!("{}:3:", corrupt.join("runs.jsonl").display()), "checksum does not match"],
        "corrupt line",
    );
    let empty = copy_shard(&s2, &root.join("empty"), |_| String::new());
    refused(&[s1.clone(), empty.clone(), s3.clone()], &out, &[&p(&empty), "empty"], "empty file");
    let bare = root.join("bare");
    std::fs::create_dir_all(&bare).unwrap();
    refused(&[s1.clone(), bare.clone(), s3.clone()], &out, &[&p(&bare.join("runs.jsonl")), "cannot read"], "no runs.jsonl");
    // Headers edited to ranges that chain from 0 to 60 but overlap (0..40, 40..20, 20..60),
    // each shard holding its range's runs: refused, not 80 runs for 60 jobs.
    let full = root.join("full");
    ok(&["run".as_ref(), f.as_ref(), "--out".as_ref(), full.as_ref(), "--quiet".as_ref()]);
    let text = std::fs::read_to_string(full.join("runs.jsonl")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let mut crafted = Vec::new();
    for (i, (a, b)) in [(0, 40), (40, 20), (20, 60)].into_iter().enumerate() {
        let header = lines[0].replacen("\"shard\":null", &format!("\"shard\":{{\"index\":{},\"count\":3}}", i + 1), 1).replacen(
            "\"range\":[0,60]",
            &format!("\"range\":[{a},{b}]"),
            1,
        );
        let runs: String = lines[1..].iter().filter(|l| (a..b).any(|j| l.starts_with(&format!("{{\"index\":{j},")))).map(|l| format!("{l}\n")).collect();
        crafted.push(copy_shard(&full, &root.join(format!("crafted{i}")), |_| format!("{header}\n{runs}")));
    }
    refused(&crafted, &out, &["do not tile the batch of 60 jobs", "2/3: 40..20"], "overlapping ranges");
    // The complete set still merges.
    let o = merge(&[s3, s1, s2], &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// A cheap strategy (periodic, 0.5 s) before an expensive one (an event rule that samples
/// every few ms) over 12 initial conditions: the four shards tile 0..24 in order, the first
/// (mostly cheap runs) holds more jobs than the last (only expensive ones): balanced by work,
/// not by count.
#[test]
fn shards_are_balanced_by_work() {
    let root = tmpdir("balance");
    let f = root.join("scenario.toml");
    let strategies = "[[strategy]]\nname = \"cheap\"\nkind = \"periodic\"\nperiod = 0.5\n\
        [[strategy]]\nname = \"dear\"\nkind = \"event\"\nrule = \"relative\"\nc = 0.01\n";
    let text = scalar_loop("balance", 1.0, 3.0, 12, 5.0, strategies);
    std::fs::write(&f, text).unwrap();
    let mut ranges = Vec::new();
    for i in 1..=4 {
        let d = root.join(format!("s{i}"));
        let shard = format!("{i}/4");
        let o = ok(&["run".as_ref(), f.as_ref(), "--shard".as_ref(), shard.as_ref(), "--out".as_ref(), d.as_ref(), "--quiet".as_ref()]);
        ranges.push(printed_range(&o.stdout, &shard));
    }
    assert_eq!(ranges[0].0, 0, "{ranges:?}");
    assert!(ranges.windows(2).all(|w| w[0].1 == w[1].0), "{ranges:?}");
    assert!(ranges.iter().all(|r| r.2 == 24) && ranges[3].1 == 24, "{ranges:?}");
    let counts: Vec<usize> = ranges.iter().map(|r| r.1 - r.0).collect();
    // Every cheap run (jobs 0..12) is in the first shard, with some expensive ones.
    assert!(counts[0] > 12 && counts[0] > counts[3], "{counts:?}");
}

/// A shard that is not `I/N` with 1 <= I <= N, or without --out, is a usage error (exit 2)
/// that says how shards count, before any run.
#[test]
fn bad_shard_arguments_are_usage_errors() {
    let root = tmpdir("args");
    let f = root.join("kinds.toml");
    std::fs::write(&f, KINDS).unwrap();
    let out = root.join("out");
    for (shard, fragment) in [
        ("0/3", "shards count from 1"),
        ("4/3", "between 1 and N"),
        ("1/0", "between 1 and N"),
        ("2", "write I/N"),
        ("a/b", "write I/N"),
        ("1/2/3", "write I/N"),
    ] {
        let o = bin().arg("run").arg(&f).arg("--shard").arg(shard).arg("--out").arg(&out).output().unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{shard}: {err}");
        assert!(err.contains(fragment), "{shard}: `{fragment}` not in: {err}");
        assert!(!out.exists(), "{shard}");
    }
    let o = bin().arg("run").arg(&f).arg("--shard").arg("1/2").output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--out"), "{}", stderr(&o));
}

/// `--strict` on a shard counts the runs of the shard: exit 1 on the unstable plant (every
/// run `diverged`), naming the shard's count, after the shard's line; 0 when all end `ok`.
#[test]
fn strict_counts_the_runs_of_the_shard() {
    let root = tmpdir("strict");
    for (name, text, code) in [("unstable", UNSTABLE, 1), ("kinds", KINDS, 0)] {
        let f = root.join(format!("{name}.toml"));
        std::fs::write(&f, text).unwrap();
        let d = root.join(name);
        let o = bin().arg("run").arg(&f).args(["--shard", "1/2", "--out"]).arg(&d).args(["--quiet", "--strict"]).output().unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(code), "{name}: {err}");
        let (a, b, _) = printed_range(&o.stdout, "1/2");
        assert!(b > a, "{name}: an empty shard");
        if code == 1 {
            let says = format!("--strict: {n} of {n} runs did not end ok ({n} diverged)", n = b - a);
            assert!(err.contains(&says), "{name}: `{says}` not in: {err}");
        }
    }
}

/// A scenario over a network (random delays and losses, seeded by job number): its shards
/// merged are the full run to the byte, the packet columns included.
#[test]
fn network_shards_merged_are_the_full_run_to_the_byte() {
    let root = tmpdir("equal-network");
    let f = root.join("scenario.toml");
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/rigid-body-network.toml")).unwrap();
    std::fs::write(&f, text.replace("count = 25", "count = 5").replace("horizon = 15.0", "horizon = 2.0")).unwrap();
    let full = root.join("full");
    let table = ok(&["run".as_ref(), f.as_ref(), "--out".as_ref(), full.as_ref(), "--quiet".as_ref()]).stdout;
    let runs_csv = String::from_utf8(bytes(&full, "runs.csv")).unwrap();
    assert!(runs_csv.lines().next().unwrap().ends_with(",packets_sent,packets_lost,packets_stale,max_delay"), "{runs_csv}");
    for n in [2, 3] {
        let dirs = run_shards(&f, &root, n);
        let merged = root.join(format!("merged-{n}"));
        let o = merge(&dirs, &merged, &[]);
        assert!(o.status.success(), "N = {n}: {}", stderr(&o));
        assert!(o.stdout == table, "N = {n}: merge's table differs:\n{}", String::from_utf8_lossy(&o.stdout));
        same_results(&merged, &full, &format!("network N = {n}"));
    }
}

/// `--shard I/N` with N above the number of jobs: one warning on stderr naming N and the job
/// count (also under --quiet, which hides only the progress bar), stdout and the slice as
/// without it (an empty shard here), and the N shards still merge into the full run.
#[test]
fn more_shards_than_jobs_are_warned_about_once() {
    let root = tmpdir("more-shards");
    let f = root.join("unstable.toml");
    std::fs::write(&f, UNSTABLE).unwrap();
    let want = "warning: --shard 7/8: 8 shards for a batch of 6 jobs: at least 2 of the shards are empty";
    let mut dirs = Vec::new();
    for i in 1..=8 {
        let d = root.join(format!("s{i}"));
        let shard = format!("{i}/8");
        let o = ok(&["run".as_ref(), f.as_ref(), "--shard".as_ref(), shard.as_ref(), "--out".as_ref(), d.as_ref(), "--quiet".as_ref()]);
        let err = stderr(&o);
        assert_eq!(err.matches("warning: --shard").count(), 1, "{shard}: {err}");
        assert!(err.contains("8 shards for a batch of 6 jobs"), "{shard}: {err}");
        if i == 7 {
            assert!(err.contains(want), "{err}");
        }
        let (a, b, t) = printed_range(&o.stdout, &shard);
        assert!(a <= b && t == 6, "{shard}: {a}..{b} of {t}");
        dirs.push(d);
    }
    // One shard per job at most: no warning.
    let d = root.join("six");
    let o = ok(&["run".as_ref(), f.as_ref(), "--shard".as_ref(), "6/6".as_ref(), "--out".as_ref(), d.as_ref(), "--quiet".as_ref()]);
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
    let full = root.join("full");
    ok(&["run".as_ref(), f.as_ref(), "--out".as_ref(), full.as_ref(), "--quiet".as_ref()]);
    let merged = root.join("merged");
    let o = merge(&dirs, &merged, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    same_results(&merged, &full, "8 shards of 6 jobs");
}
