//! `run --out --trajectories` streams each run's samples to its file: the peak memory does not
//! grow with the number of runs. Measured on the real binary from its `VmHWM` (Linux).

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

/// A scenario of `count` runs of 10 s sampled every 1 ms: 10,001 samples a run.
fn scenario(dir: &Path, count: usize) -> PathBuf {
    let text = format!(
        "name = \"memory\"\n[model]\nstates = [\"x\"]\ninputs = [\"u\"]\ndynamics = [\"u\"]\n[controller]\nlaw = [\"-x\"]\n\
         [simulation]\nhorizon = 10.0\nrtol = 1e-6\natol = 1e-9\n[initial_conditions]\nsphere = {{ radius = 1.0, count = {count} }}\n\
         [[strategy]]\nname = \"periodic\"\nkind = \"periodic\"\nperiod = 1e-3\n"
    );
    let f = dir.join(format!("memory-{count}.toml"));
    std::fs::write(&f, text).unwrap();
    f
}

/// The peak resident memory [kB] of `run FILE --out DIR --trajectories`, polled from
/// `/proc/PID/status` until the process ends; and the number of files written.
fn peak_kb(dir: &Path, count: usize) -> (u64, usize) {
    let out = dir.join(format!("out-{count}"));
    let mut child = Command::new(env!("CARGO_BIN_EXE_selftrig"))
        .arg("run")
        .arg(scenario(dir, count))
        .arg("--out")
        .arg(&out)
        .args(["--trajectories", "--quiet", "--threads", "2"])
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let status = format!("/proc/{}/status", child.id());
    let mut peak = 0;
    loop {
        if let Ok(s) = std::fs::read_to_string(&status) {
            let hwm = s.lines().find_map(|l| l.strip_prefix("VmHWM:")).and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok());
            peak = peak.max(hwm.unwrap_or(0));
        }
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    assert!(child.wait().unwrap().success());
    let files = std::fs::read_dir(&out).unwrap().count();
    let _ = std::fs::remove_dir_all(&out);
    (peak, files)
}

#[test]
fn trajectories_are_streamed_with_memory_independent_of_the_runs() {
    if !Path::new("/proc/self/status").exists() {
        return;
    }
    let dir = std::env::temp_dir().join(format!("selftrig-memory-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (small, files_small) = peak_kb(&dir, 10);
    let (large, files_large) = peak_kb(&dir, 120);
    let _ = std::fs::remove_dir_all(&dir);
    // The trajectories, summary.csv, runs.csv, results.json and runs.jsonl.
    assert_eq!((files_small, files_large), (14, 124));
    // Held in memory, 110 runs more of 10,001 samples are at least 110 * 10,001 * 48 bytes
    // = 53 MB (a sample is a (f64, Vec<f64>) of 32 bytes plus its one-element allocation);
    // streamed, the peak stays within 10 MB.
    assert!(large < small + 10_000, "peak {small} kB for 10 runs, {large} kB for 120 runs");
}
