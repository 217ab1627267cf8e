//! `design --global` and `tune --global` through the binary: the table and its JSON agree,
//! the tuned block pastes into a scenario that runs, and bad grids are usage or input errors.

use crate::support;
use support::{bin, stderr, tmpdir};

fn rigid_body(dir: &std::path::Path) -> std::path::PathBuf {
    let o = bin().args(["example", "rigid-body"]).output().unwrap();
    let f = dir.join("rigid-body.toml");
    std::fs::write(&f, &o.stdout).unwrap();
    f
}

#[test]
fn design_global_text_and_json_agree() {
    let dir = tmpdir("design");
    let f = rigid_body(&dir);
    let args = ["--global", "--radii", "0.5,2,5", "--delta", "2.8"];
    let json = bin().arg("design").arg(&f).args(args).args(["--format", "json"]).output().unwrap();
    assert!(json.status.success(), "{}", stderr(&json));
    let v: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    let cells = v["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 3);
    let mut prev_r = 0.0;
    for c in cells {
        let (r, rho, lo, hi) = (c["r"].as_f64().unwrap(), c["rho"].as_f64().unwrap(), c["l_lower"].as_f64().unwrap(), c["l_upper"].as_f64().unwrap());
        let inner = c["l_inner"].as_f64().unwrap();
        assert!(r > prev_r && lo <= hi && inner > 0.0);
        // rho = r + delta / L inner (rounded up).
        assert!(rho >= r + 2.8 / inner && rho <= (r + 2.8 / inner) * (1.0 + 1e-15));
        prev_r = r;
    }
    let text = bin().arg("design").arg(&f).args(args).output().unwrap();
    let text = String::from_utf8(text.stdout).unwrap();
    let last = cells[2]["l_upper"].as_f64().unwrap();
    assert!(text.contains(&format!("{last:.6}")), "{text}");
    assert!(text.contains("beyond r = 5: no guarantee"), "{text}");
}

#[test]
fn tune_global_block_runs_as_a_scenario() {
    let dir = tmpdir("tune");
    let f = rigid_body(&dir);
    let o = bin().arg("tune").arg(&f).args(["--global", "--radii", "0.5,1,2", "--delta", "2.8", "--h-max", "0.2"]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    let block = &out[out.find("[[strategy]]").expect("a strategy block")..];
    let g = dir.join("g.toml");
    std::fs::write(&g, format!("{}\n{block}", std::fs::read_to_string(&f).unwrap())).unwrap();
    let r = bin().arg("run").arg(&g).args(["--format", "json", "--quiet"]).output().unwrap();
    assert!(r.status.success(), "{}", stderr(&r));
    let v: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    let s = v["strategies"].as_array().unwrap().iter().find(|s| s["name"] == "robust global (tuned)").unwrap();
    assert_eq!(s["ok"].as_u64(), Some(25));
}

#[test]
fn bad_global_arguments_are_refused_with_a_message() {
    let dir = tmpdir("bad");
    let f = rigid_body(&dir);
    let cases: [(&[&str], i32, &str); 5] = [
        (&["design", "--global", "--delta", "1"], 1, "--radii"),
        (&["design", "--global", "--radii", "2,1", "--delta", "1"], 1, "increasing"),
        (&["design", "--global", "--radii", "1"], 1, "--delta"),
        (&["design", "--global", "--radii", "1", "--radius-max", "4", "--delta", "1"], 2, "cannot be used"),
        (&["tune", "--global", "--radii", "1", "--delta", "1", "--h-max", "0.1", "--L", "3"], 2, "cannot be used"),
    ];
    for (args, code, want) in cases {
        let o = bin().arg(args[0]).arg(&f).args(&args[1..]).output().unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(code), "{args:?}: {err}");
        assert!(err.contains(want) && !err.contains("panicked"), "{args:?}: {err}");
    }
}
