//! The scenario's warnings on stderr: `run` and `check` print a loose tolerance as
//! `warning: FILE:LINE:COL: ...` and still succeed; a default file prints none.

use std::process::Command;

fn with_rtol(rtol: &str) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_selftrig")).args(["example", "rigid-body"]).output().unwrap();
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.contains("rtol = 1e-10"), "the example changed");
    text.replace("rtol = 1e-10", &format!("rtol = {rtol}"))
}

#[test]
fn loose_tolerance_is_warned_by_run_and_check() {
    let dir = std::env::temp_dir().join(format!("selftrig-sim-warnings-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("loose.toml");
    for (rtol, warned) in [("0.1", true), ("1e-10", false)] {
        std::fs::write(&f, with_rtol(rtol)).unwrap();
        for cmd in ["check", "run"] {
            let o = Command::new(env!("CARGO_BIN_EXE_selftrig")).arg(cmd).arg(&f).arg(if cmd == "run" { "--quiet" } else { "--" }).output().unwrap();
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(o.status.success(), "{cmd} {rtol}: {err}");
            let warning = err.lines().find(|l| l.starts_with("warning: "));
            if warned {
                let w = warning.unwrap_or_else(|| panic!("{cmd}: no warning in {err}"));
                assert!(w.contains("loose.toml:") && w.contains("`simulation.rtol` = 1e-1 is above 1e-4"), "{w}");
            } else {
                assert!(warning.is_none(), "{cmd}: {err}");
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every command that reads a scenario prints its warnings: `design`, `tune` and `verify`
/// too (whatever they then conclude).
#[test]
fn design_tune_and_verify_warn_too() {
    let dir = std::env::temp_dir().join(format!("selftrig-sim-warnings-tools-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("loose.toml");
    std::fs::write(&f, with_rtol("0.1").replace("horizon = 15.0", "horizon = 0.5")).unwrap();
    let f = f.to_str().unwrap();
    for args in [
        vec!["design", f, "--radius", "0.5"],
        vec!["tune", f, "--radius", "0.5", "--delta", "2.8", "--h-max", "0.05"],
        vec!["verify", f, "--samples", "4", "--quiet"],
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_selftrig")).args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.lines().any(|l| l.starts_with("warning: ") && l.contains("`simulation.rtol`")), "{}: {err}", args[0]);
    }
    let _ = std::fs::remove_dir_all(&dir);
}
