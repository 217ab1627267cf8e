//! `selftrig certify --lower --upper` and `certify --timing --grid` through the binary: the
//! box in the documents, a grid table a `region-table` strategy reads, and the refusals
//! (naming the option and the state, exit status non-zero, nothing written).

use crate::support;
use support::{bin, example_file, stderr, tmpdir};

#[test]
fn a_box_region_is_proved_and_named_in_the_documents() {
    let dir = tmpdir("certify-box");
    let f = example_file(&dir, "rigid-body-robustness");
    let args = ["--lower=-0.5,-1,-0.3", "--upper", "1,0.5,0.3", "--strategy", "robust self-triggered"];
    let o = bin().arg("certify").arg(&f).args(args).args(["--format", "json"]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!((doc["lower"].clone(), doc["upper"].clone()), (serde_json::json!([-0.5, -1.0, -0.3]), serde_json::json!([1.0, 0.5, 0.3])));
    assert!(doc.get("radius").is_none());
    assert_eq!(doc["strategies"][0]["verdict"], "proved");
    let o = bin().arg("certify").arg(&f).args(args).output().unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.starts_with("certify `rigid-body-robustness`: every x_k in the box [-0.5, 1] x [-1, 0.5] x [-0.3, 0.3],"), "{out}");
}

#[test]
fn a_grid_table_has_the_cells_in_row_major_order_and_a_region_table_strategy_runs_it() {
    let dir = tmpdir("certify-grid");
    let f = example_file(&dir, "rigid-body-robustness");
    let table = dir.join("t.json");
    let o = bin()
        .arg("certify")
        .arg(&f)
        .args(["--timing", "--lower=-1,-1,-1", "--upper=1,1,1", "--grid", "2,3,2", "--strategy", "robust self-triggered", "--format", "json", "--out"])
        .arg(&table)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(doc["grid"], serde_json::json!([2, 3, 2]));
    let file: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&table).unwrap()).unwrap();
    assert_eq!(file["regions"], doc["timing"]["regions"]);
    let regions = file["regions"].as_array().unwrap();
    assert_eq!(regions.len(), 12, "{file}");
    let edge = |i: usize, j: usize| -1.0 + 2.0 * j as f64 / [2.0, 3.0, 2.0][i];
    for (k, r) in regions.iter().enumerate() {
        let index = [k / 6, (k / 2) % 3, k % 2];
        for i in 0..3 {
            let (lo, hi) = (r["lower"][i].as_f64().unwrap(), r["upper"][i].as_f64().unwrap());
            assert!((lo - edge(i, index[i])).abs() < 1e-15 && (hi - edge(i, index[i] + 1)).abs() < 1e-15, "cell {k}: {r}");
        }
        let (lo, hi) = (r["tau_lo"].as_f64().unwrap(), r["tau_hi"].as_f64());
        assert!(lo > 0.0 && hi.is_none_or(|h| lo <= h), "cell {k}: {r}");
    }
    // a scenario using it as a region-table strategy runs, as on a table of the ball
    let text = std::fs::read_to_string(&f).unwrap().replace("horizon = 15.0", "horizon = 2.0").replace("count = 25", "count = 3");
    let head = &text[..text.find("[[strategy]]").unwrap()];
    let block = "[[strategy]]\nname = \"table\"\nkind = \"region-table\"\ntable = \"t.json\"\nfallback = 0.0001\n";
    let scen = dir.join("with-table.toml");
    std::fs::write(&scen, format!("{head}{block}")).unwrap();
    let o = bin().arg("run").arg(&scen).args(["--format", "json"]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn bad_boxes_and_grids_are_refused_naming_the_option_and_writing_nothing() {
    let dir = tmpdir("certify-box-bad");
    let f = example_file(&dir, "rigid-body-robustness");
    let out = dir.join("never.json");
    let timing = ["--timing", "--rule", "lebesgue:0.05"];
    for (args, status, says) in [
        (vec!["--lower=0,0", "--upper=1,1,1"], 1, "--lower: 2 values, expected 3, one a state in the scenario's order (`x1`, `x2`, `x3`)"),
        (vec!["--lower=0,1,0", "--upper=1,0.5,1"], 1, "--lower and --upper: for state `x2` (coordinate 2) the lower bound 1 is not below the upper bound 0.5"),
        (vec!["--lower=0,0,0", "--upper=1,1,inf"], 1, "--upper: the value for state `x3` (coordinate 3) is inf"),
        (vec!["--lower=0,0,0", "--upper=1,1,1", "--grid", "2,0,2"], 1, "--grid: the count for state `x2` (coordinate 2) is 0"),
        (vec!["--lower=0,0,0", "--upper=1,1,1", "--grid", "2,2"], 1, "--grid: 2 values, expected 3"),
        (vec!["--lower=0,0,0", "--upper=1,1,1", "--grid", "1000,1000,1000"], 1, "--grid: 1000000000 cells, more than the limit of 65536"),
        (vec!["--lower=0,0,0", "--upper=1,1,1", "--grid", "64,64,16", "--bisections", "5"], 1, "give fewer --bisections or a coarser --grid"),
        (vec!["--radius", "1", "--grid", "2,2,2"], 1, "--grid: a grid of cells needs a box region (--lower and --upper)"),
        (vec!["--lower=0,0,0"], 2, "--upper"),
        (vec!["--radius", "1", "--lower=0,0,0", "--upper=1,1,1"], 2, "cannot be used with"),
    ] {
        let mut c = bin();
        c.arg("certify").arg(&f).args(timing).args(&args).arg("--out").arg(&out);
        let o = c.output().unwrap();
        assert_eq!(o.status.code(), Some(status), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(says), "{args:?}: {}", stderr(&o));
        assert!(!out.exists(), "{args:?} wrote a file");
    }
    // without --timing, the box's checks are the same
    let o = bin().arg("certify").arg(&f).args(["--lower=0,0", "--upper=1,1,1"]).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("--lower: 2 values, expected 3"), "{}", stderr(&o));
}
