//! Golden outputs: every JSON, CSV, table and figure the binary writes, compared byte for byte
//! with files captured from the binary before a refactoring (`tests/golden/`).
//!
//! A change that alters an output on purpose (a bug fixed) re-captures it with
//! `SELFTRIG_BLESS=1 cargo test -p selftrig-cli --test it golden::` and says so in its commit.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden")
}

fn bless() -> bool {
    std::env::var_os("SELFTRIG_BLESS").is_some()
}

/// Runs the binary in the repository root (paths in outputs stay relative) and returns
/// (exit code, stdout).
fn run(args: &[&str]) -> (i32, Vec<u8>) {
    let o = Command::new(env!("CARGO_BIN_EXE_selftrig")).current_dir(root()).args(args).output().unwrap();
    assert!(!String::from_utf8_lossy(&o.stderr).contains("panicked"), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    (o.status.code().unwrap_or(-1), o.stdout)
}

/// Compares `bytes` with the golden file `name` (or writes it when blessing).
fn same(name: &str, bytes: &[u8]) {
    let path = golden_dir().join(name);
    if bless() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, bytes).unwrap();
        return;
    }
    let want = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    if want != bytes {
        let (w, g) = (String::from_utf8_lossy(&want), String::from_utf8_lossy(bytes));
        let line = w.lines().zip(g.lines()).position(|(a, b)| a != b);
        match line {
            Some(i) => panic!("{name} differs at line {}:\n  golden: {}\n  now:    {}", i + 1, w.lines().nth(i).unwrap_or(""), g.lines().nth(i).unwrap_or("")),
            None => panic!("{name} differs in length: golden {} bytes, now {} bytes", want.len(), bytes.len()),
        }
    }
}

/// Stdout of one command, with its exit code as the first line.
fn stdout_case(name: &str, args: &[&str]) {
    let (code, out) = run(args);
    let mut bytes = format!("exit {code}\n").into_bytes();
    bytes.extend(out);
    same(name, &bytes);
}

/// Every file a command wrote into a fresh directory.
fn dir_case(prefix: &str, args: &[&str], skip_ext: &[&str]) {
    let dir = std::env::temp_dir().join(format!("selftrig-golden-{prefix}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut a: Vec<&str> = args.to_vec();
    let d = dir.to_str().unwrap().to_string();
    a.extend(["--out", &d, "--quiet"]);
    let (code, _) = run(&a);
    assert_eq!(code, 0, "{args:?}");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !skip_ext.iter().any(|x| n.ends_with(x)))
        .collect();
    names.sort();
    same(&format!("{prefix}/FILES"), (names.join("\n") + "\n").as_bytes());
    for n in &names {
        same(&format!("{prefix}/{n}"), &std::fs::read(dir.join(n)).unwrap());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

const KINDS: &str = "crates/selftrig-cli/tests/golden/kinds.toml";

#[test]
fn run_outputs() {
    for (name, file) in [("kinds", KINDS), ("rigid-body", "examples/rigid-body.toml"), ("rigid-body-disturbed", "examples/rigid-body-disturbed.toml")] {
        stdout_case(&format!("run-{name}.json"), &["run", file, "--format", "json", "--quiet"]);
        stdout_case(&format!("run-{name}.txt"), &["run", file, "--quiet"]);
    }
    // runs.jsonl lists the runs in the order they finished, which varies: it is checked by
    // the tests of shards and resume instead.
    dir_case("out-kinds", &["run", KINDS, "--trajectories"], &[".jsonl"]);
    dir_case("out-rigid-body-disturbed", &["run", "examples/rigid-body-disturbed.toml"], &[".jsonl"]);
}

#[test]
fn check_outputs() {
    for (name, file) in [("kinds", KINDS), ("rigid-body-robustness", "examples/rigid-body-robustness.toml")] {
        stdout_case(&format!("check-{name}.txt"), &["check", file]);
    }
}

#[test]
fn design_tune_verify_outputs() {
    let rb = "examples/rigid-body-robustness.toml";
    for fmt in ["json", "table"] {
        stdout_case(&format!("design-robustness.{fmt}"), &["design", rb, "--radius", "5", "--format", fmt]);
        stdout_case(&format!("design-kinds.{fmt}"), &["design", KINDS, "--radius", "1", "--format", fmt]);
        stdout_case(&format!("tune-robustness.{fmt}"), &["tune", rb, "--delta", "2.8", "--h-max", "0.2116", "--nu0", "0.42", "--M1", "1", "--format", fmt]);
        stdout_case(
            &format!("tune-kinds.{fmt}"),
            &["tune", KINDS, "--delta", "1.0", "--h-max", "0.1", "--radius", "1", "--strategy", "robust", "--format", fmt],
        );
        stdout_case(&format!("verify-robustness.{fmt}"), &["verify", rb, "--format", fmt, "--quiet"]);
        stdout_case(&format!("verify-kinds.{fmt}"), &["verify", KINDS, "--format", fmt, "--quiet"]);
    }
}

#[test]
fn reproduce_outputs() {
    // PNGs are rasterised from the SVGs compared here.
    dir_case("reproduce", &["reproduce"], &[".png"]);
}
