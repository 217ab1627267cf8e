//! Records that survive a cluster: one writer per output directory, `--force` that destroys
//! nothing before its new results are complete, records whose bytes and jobs are checked,
//! and the files a scenario reads carried in the batch.

use crate::support;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};
use support::{bin, contents, listing, merge, ok, same_results, stderr, tmpdir, wait_at_most};

/// `x' = a x + u`, `u = -2 x` from `n` initial conditions in `[-1, 1]`, two strategies
/// (`extra` a further `[[strategy]]` block).
fn scenario(name: &str, a: f64, n: usize, extra: &str) -> String {
    let points: Vec<String> = (0..n).map(|i| format!("[{}]", -1.0 + 2.0 * (i as f64 + 0.5) / n as f64)).collect();
    format!(
        "name = \"{name}\"\n[model]\nstates = [\"x\"]\ninputs = [\"u\"]\ndynamics = [\"{a}*x + u\"]\n\
         [controller]\nlaw = [\"-2*x\"]\n[simulation]\nhorizon = 2.0\nrtol = 1e-8\natol = 1e-10\n\
         [initial_conditions]\npoints = [{}]\n\
         [[strategy]]\nname = \"p\"\nkind = \"periodic\"\nperiod = 0.05\n\
         [[strategy]]\nname = \"e\"\nkind = \"event\"\nrule = \"relative\"\nc = 0.2\n{extra}",
        points.join(", ")
    )
}

fn write(path: &Path, text: &str) -> PathBuf {
    std::fs::write(path, text).unwrap();
    path.to_path_buf()
}

/// `selftrig run FILE --out DIR ARGS` started with each `runs.jsonl` line written slowly
/// (`SELFTRIG_FAULT_SLOW_MS`).
fn slow_run(f: &Path, out: &Path, args: &[&str], slow_ms: u64) -> std::process::Child {
    bin()
        .arg("run")
        .arg(f)
        .arg("--out")
        .arg(out)
        .args(args)
        .arg("--quiet")
        .env("SELFTRIG_FAULT_SLOW_MS", slow_ms.to_string())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Waits until `path` exists (at most 20 s).
fn wait_for(path: &Path) {
    let start = Instant::now();
    while !path.exists() {
        assert!(start.elapsed() < Duration::from_secs(20), "{} never appeared", path.display());
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Complete lines of `path` beyond the header (0 when it does not exist).
fn lines(path: &Path) -> usize {
    std::fs::read_to_string(path).map_or(0, |t| t.matches('\n').count().saturating_sub(1))
}

fn finish(child: std::process::Child) -> Output {
    wait_at_most(child, Duration::from_secs(120)).expect("the run ends")
}

/// A second writer into a directory another `run` writes (a Slurm requeue while the old task
/// still runs: the same shard, `--resume`) is refused at once, naming the holder's PID; so are
/// `--force` and `merge --out` there; the first run's results are complete and correct, and
/// no lock file is left.
#[test]
fn a_second_writer_is_refused_at_once() {
    let root = tmpdir("writers");
    let f = write(&root.join("s.toml"), &scenario("writers", -1.0, 20, ""));
    for shard in [None, Some("1/2")] {
        let tag = shard.map_or("whole", |_| "shard");
        let reference = root.join(format!("ref-{tag}"));
        let mut args: Vec<&str> = shard.map_or(vec![], |s| vec!["--shard", s]);
        let mut a: Vec<&std::ffi::OsStr> = vec!["run".as_ref(), f.as_ref(), "--out".as_ref(), reference.as_ref(), "--quiet".as_ref()];
        a.extend(args.iter().map(|s| -> &std::ffi::OsStr { s.as_ref() }));
        ok(&a);
        let out = root.join(format!("out-{tag}"));
        args.push("--resume");
        let mut first = slow_run(&f, &out, &args, 40);
        wait_for(&out.join("runs.jsonl"));
        for extra in [vec!["--resume"], vec!["--force"]] {
            let mut c = bin();
            c.arg("run").arg(&f).arg("--out").arg(&out).args(shard.map_or(vec![], |s| vec!["--shard", s])).args(&extra).arg("--quiet");
            let o = c.output().unwrap();
            let err = stderr(&o);
            assert_eq!(o.status.code(), Some(1), "{tag} {extra:?}: {err}");
            assert!(err.contains("is being written by another selftrig") && err.contains(&format!("PID {}", first.id())), "{tag}: {err}");
            // At once: refused while the first writer still runs, not after waiting for its lock.
            assert!(first.try_wait().unwrap().is_none(), "{tag} {extra:?}: refused only after the first run ended");
        }
        if shard.is_none() {
            let o = merge(std::slice::from_ref(&reference), &out, &[]);
            assert!(stderr(&o).contains("is being written by another selftrig"), "{}", stderr(&o));
        }
        let o = finish(first);
        assert!(o.status.success(), "{tag}: {}", stderr(&o));
        match shard {
            None => same_results(&out, &reference, tag),
            Some(_) => assert_eq!(std::fs::read(out.join("runs.jsonl")).unwrap().len(), std::fs::read(reference.join("runs.jsonl")).unwrap().len()),
        }
        assert!(!listing(&out).contains(&".selftrig.lock".to_string()), "{tag}: {:?}", listing(&out));
    }
}

/// `run --force` over a finished directory, interrupted by SIGINT, SIGTERM or SIGKILL after
/// 1, 5 and 12 of its 40 runs, leaves every file of the old results as it was (the new
/// journal is `runs.jsonl.new`); `--resume` then goes on with the new run's journal and
/// commits: the directory is a fresh run of the new scenario.
#[test]
fn an_interrupted_force_leaves_the_old_results() {
    let root = tmpdir("force");
    let old = write(&root.join("old.toml"), &scenario("old", -1.0, 20, ""));
    let new = write(&root.join("new.toml"), &scenario("new", -0.5, 20, ""));
    let fresh = root.join("fresh");
    ok(&["run".as_ref(), new.as_ref(), "--out".as_ref(), fresh.as_ref(), "--quiet".as_ref()]);
    for (k, (sig, after)) in [("INT", 1), ("TERM", 5), ("KILL", 12), ("KILL", 1)].into_iter().enumerate() {
        let out = root.join(format!("out-{k}"));
        ok(&["run".as_ref(), old.as_ref(), "--out".as_ref(), out.as_ref(), "--quiet".as_ref()]);
        let before = contents(&out);
        let child = slow_run(&new, &out, &["--force"], 25);
        let pending = out.join("runs.jsonl.new");
        let start = Instant::now();
        while lines(&pending) < after {
            assert!(start.elapsed() < Duration::from_secs(30), "SIG{sig}: no progress");
            std::thread::sleep(Duration::from_millis(2));
        }
        assert!(Command::new("kill").arg(format!("-{sig}")).arg(child.id().to_string()).status().unwrap().success());
        let o = finish(child);
        assert!(!o.status.success(), "SIG{sig} after {after}: the run finished first");
        // What a killed run may leave besides: its new journal, its lock file and its staging
        // directory (which the next run into the directory does not read).
        let now: Vec<(String, Vec<u8>)> = listing(&out)
            .into_iter()
            .filter(|n| n != "runs.jsonl.new" && n != ".selftrig.lock" && !n.starts_with(".selftrig-partial"))
            .map(|n| (n.clone(), std::fs::read(out.join(&n)).unwrap()))
            .collect();
        assert!(now == before, "SIG{sig} after {after}: the old results changed: {:?}", listing(&out));
        let o = bin().arg("run").arg(&new).arg("--out").arg(&out).args(["--resume", "--quiet"]).output().unwrap();
        assert!(o.status.success(), "SIG{sig}: {}", stderr(&o));
        same_results(&out, &fresh, &format!("SIG{sig} after {after}, resumed"));
        assert_eq!(listing(&out), ["results.json", "runs.csv", "runs.jsonl", "summary.csv"], "SIG{sig}: stale files left");
        let j = std::fs::read_to_string(out.join("runs.jsonl")).unwrap();
        assert!(j.lines().next().unwrap().contains("\"scenario\":\"new\"") && j.lines().count() == 41, "SIG{sig}");
    }
}

/// Edited records are refused by `merge` and by `--resume`, naming the file and line: a cost
/// multiplied by 100 and an `x0` changed (the checksum), and a record whose checksum was made
/// to fit an `x0` outside the scenario's initial conditions (the job check).
#[test]
fn edited_records_are_refused() {
    let root = tmpdir("edited");
    let f = write(&root.join("s.toml"), &scenario("edited", -1.0, 10, ""));
    let shards: Vec<PathBuf> = (1..=2)
        .map(|i| {
            let d = root.join(format!("shard{i}"));
            let s = format!("{i}/2");
            ok(&["run".as_ref(), f.as_ref(), "--shard".as_ref(), s.as_ref(), "--out".as_ref(), d.as_ref(), "--quiet".as_ref()]);
            d
        })
        .collect();
    let text = std::fs::read_to_string(shards[1].join("runs.jsonl")).unwrap();
    let line3 = text.lines().nth(2).unwrap().to_string();
    let cost = line3.split("\"cost\":").nth(1).unwrap().split(',').next().unwrap().to_string();
    let v: f64 = cost.parse().unwrap();
    let refit = {
        let rec: serde_json::Value = serde_json::from_str(&line3).unwrap();
        let index = rec["index"].as_u64().unwrap() as usize;
        let j = selftrig::report::records::read_file(&shards[1].join("runs.jsonl")).unwrap();
        let mut r = j.runs[&index].clone();
        r.x0 = vec![9.0];
        selftrig::report::records::record_line(index, &r).trim_end().to_string()
    };
    let edits = [
        ("cost x 100", line3.replacen(&format!("\"cost\":{cost}"), &format!("\"cost\":{}", v * 100.0), 1), "checksum"),
        ("x0", line3.replacen("\"x0\":[", "\"x0\":[9", 1), "checksum"),
        ("x0 with a fitting checksum", refit, "x0 = [9.0], not the scenario's"),
    ];
    for (case, edited, says) in edits {
        assert_ne!(edited, line3, "{case}");
        let d = root.join(format!("bad-{}", case.replace(' ', "-")));
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("runs.jsonl"), text.replacen(&line3, &edited, 1)).unwrap();
        let where_ = format!("{}:3:", d.join("runs.jsonl").display());
        let o = merge(&[shards[0].clone(), d.clone()], &root.join("never"), &[]);
        assert!(o.status.code() == Some(1) && stderr(&o).contains(&where_) && stderr(&o).contains(says), "merge, {case}: {}", stderr(&o));
        assert!(!root.join("never").exists());
        let before = contents(&d);
        let o = bin().arg("run").arg(&f).args(["--shard", "2/2", "--resume", "--quiet", "--out"]).arg(&d).output().unwrap();
        assert!(o.status.code() == Some(1) && stderr(&o).contains(&where_) && stderr(&o).contains(says), "--resume, {case}: {}", stderr(&o));
        assert!(contents(&d) == before, "--resume, {case}: the directory changed");
    }
}

/// A `region-table` strategy with `table = "FILE"`: its shards merge byte-identical to one
/// run (the table is carried in each shard's header, not read again from a path), and a
/// table edited between shards, or before `--resume`, is refused naming it.
#[test]
fn a_region_table_file_travels_with_the_batch() {
    let root = tmpdir("table");
    let table = r#"{"rule": "", "regions": [{"lower": [-1.0], "upper": [0.0], "tau_lo": 0.1}, {"lower": [0.0], "upper": [1.0], "tau_lo": 0.3}]}"#;
    let src = root.join("src");
    std::fs::create_dir_all(&src).unwrap();
    write(&src.join("tab.json"), table);
    let block = "[[strategy]]\nname = \"table\"\nkind = \"region-table\"\ntable = \"tab.json\"\nfallback = 0.05\n";
    let f = write(&src.join("s.toml"), &scenario("table", -1.0, 12, block));
    let full = root.join("full");
    ok(&["run".as_ref(), f.as_ref(), "--out".as_ref(), full.as_ref(), "--quiet".as_ref()]);
    let shard = |i: usize, out: &Path| {
        let s = format!("{i}/3");
        bin().arg("run").arg(&f).args(["--shard", &s, "--quiet", "--out"]).arg(out).output().unwrap()
    };
    let dirs: Vec<PathBuf> = (1..=3).map(|i| root.join(format!("sh{i}"))).collect();
    for (i, d) in dirs.iter().enumerate() {
        assert!(shard(i + 1, d).status.success());
    }
    let merged = root.join("merged");
    let o = merge(&dirs, &merged, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    same_results(&merged, &full, "merged shards with a table file");
    // Edited between shards: shard 3 again with another table.
    write(&src.join("tab.json"), &table.replace("0.3", "0.2"));
    let edited = root.join("sh3-edited");
    assert!(shard(3, &edited).status.success());
    let o = merge(&[dirs[0].clone(), dirs[1].clone(), edited.clone()], &root.join("never"), &[]);
    assert!(o.status.code() == Some(1) && stderr(&o).contains("another batch"), "{}", stderr(&o));
    // And before --resume.
    let o = bin().arg("run").arg(&f).args(["--shard", "1/3", "--resume", "--quiet", "--out"]).arg(&dirs[0]).output().unwrap();
    assert!(o.status.code() == Some(1) && stderr(&o).contains("tab.json") && stderr(&o).contains("edited"), "{}", stderr(&o));
}
