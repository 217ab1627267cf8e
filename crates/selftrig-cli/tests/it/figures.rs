//! `run --figures` and `plot DIR`: the figures are written (SVG and PNG, not empty), and what
//! they draw is the run's data: the plotted intervals are the differences of the sampling
//! instants written by the same run, the response is its grid, the summary its summary.csv;
//! `plot DIR` draws the same files from the directory.

use crate::support;
use selftrig::report::read::read_run_dir;
use selftrig_plot::figures::runs::{run_figures, summary_points};
use selftrig_plot::{svg, Figure};
use std::path::{Path, PathBuf};
use std::process::Output;
use std::sync::OnceLock;
use support::{bin, kinds_path as kinds, tmpdir};

fn ok(o: Output) -> Output {
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "exit {:?}: {err}", o.status.code());
    o
}

/// The figure files of a directory, sorted.
fn figure_files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).filter(|n| n.starts_with("figure-")).collect();
    v.sort();
    v
}

/// `run kinds.toml --out DIR --trajectories --dt 0.02 --figures --figure-runs 2`, once for
/// every test of this file (12 strategies, 5 initial conditions).
fn written() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let out = tmpdir("run").join("out");
        let args = ["--trajectories", "--dt", "0.02", "--figures", "--figure-runs", "2", "--quiet"];
        ok(bin().arg("run").arg(kinds()).arg("--out").arg(&out).args(args).output().unwrap());
        out
    })
}

/// The columns of a CSV file of numbers, parsed here independently of the library's reader.
fn columns(path: &Path) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let rows: Vec<Vec<f64>> = text.lines().skip(1).map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    (0..rows[0].len()).map(|c| rows.iter().map(|r| r[c]).collect()).collect()
}

fn figure<'a>(figs: &'a [(String, Figure)], stem: &str) -> &'a Figure {
    &figs.iter().find(|(s, _)| s == stem).unwrap_or_else(|| panic!("no figure {stem}")).1
}

#[test]
fn run_writes_svg_and_png_of_every_figure() {
    let dir = written();
    let mut want = Vec::new();
    for stem in ["figure-intervals-000", "figure-intervals-001", "figure-response-000", "figure-response-001", "figure-summary"] {
        want.push(format!("{stem}.png"));
        want.push(format!("{stem}.svg"));
    }
    assert_eq!(figure_files(dir), want, "two of the five initial conditions, and the summary");
    for name in &want {
        let bytes = std::fs::read(dir.join(name)).unwrap();
        assert!(bytes.len() > 2000, "{name}: {} bytes", bytes.len());
        if name.ends_with(".png") {
            assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{name}");
        } else {
            let text = String::from_utf8(bytes).unwrap();
            assert!(text.contains("<svg") && text.trim_end().ends_with("</svg>"), "{name}");
        }
    }
    let response = std::fs::read_to_string(dir.join("figure-response-000.svg")).unwrap();
    for name in ["continuous", "periodic 50 ms", "robust functional", "lebesgue stc"] {
        assert!(response.contains(&format!(">{name}</text>")), "legend entry {name}");
    }
    // The other files of the run are there too.
    assert!(dir.join("summary.csv").is_file() && dir.join("grid-robust-001.csv").is_file());
}

#[test]
fn the_figures_draw_the_runs_data() {
    let dir = written();
    let data = read_run_dir(dir, 2).unwrap();
    let figs = run_figures(&data);
    // The files `run` wrote are these figures, built from the files on disk (the figures' runs
    // were simulated again: the same runs, bit for bit).
    for (stem, f) in &figs {
        assert_eq!(svg(f).into_bytes(), std::fs::read(dir.join(format!("{stem}.svg"))).unwrap(), "{stem}");
    }
    let names: Vec<String> = data.summary.iter().map(|s| s.name.clone()).collect();
    assert_eq!(names.len(), 12);
    for i in 0..2 {
        let intervals = &figure(&figs, &format!("figure-intervals-{i:03}")).panels[0];
        assert_eq!(intervals.series.len(), 11, "every strategy but continuous control");
        for series in &intervals.series {
            let file = format!("trajectory-{}-{i:03}.csv", series.label.replace(' ', "-"));
            let t = &columns(&dir.join(&file))[0];
            let diffs: Vec<f64> = t.windows(2).map(|w| (w[1] - w[0]) * 1e3).collect();
            assert!(diffs.len() > 10, "{file}");
            assert_eq!(series.y, diffs, "{file}: intervals [ms] are the instants' differences, exactly");
            assert_eq!(series.x, t[..t.len() - 1], "{file}");
        }
        let response = figure(&figs, &format!("figure-response-{i:03}"));
        assert_eq!(response.panels.len(), 2, "states p and v");
        for (j, panel) in response.panels.iter().enumerate() {
            for (series, name) in panel.series.iter().zip(&names) {
                let g = columns(&dir.join(format!("grid-{}-{i:03}.csv", name.replace(' ', "-"))));
                assert_eq!(g[0].len(), 201, "4 s in steps of 20 ms");
                assert_eq!((&series.x, &series.y), (&g[0], &g[1 + j]), "{name}, state {j}: the grid, not the samples");
            }
        }
    }
}

#[test]
fn the_summary_is_the_cost_ratio_and_mean_interval_of_summary_csv() {
    let dir = written();
    let text = std::fs::read_to_string(dir.join("summary.csv")).unwrap();
    let rows: Vec<Vec<&str>> = text.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert_eq!((rows[0][0], rows[0][1]), ("continuous", "continuous"));
    let j_c: f64 = rows[0][2].parse().unwrap();
    let want: Vec<(String, f64, f64)> =
        rows[1..].iter().map(|r| (r[0].to_string(), r[4].parse::<f64>().unwrap() * 1e3, r[2].parse::<f64>().unwrap() / j_c)).collect();
    let data = read_run_dir(dir, 0).unwrap();
    let (points, left_out) = summary_points(&data.summary);
    assert_eq!(points, want);
    assert!(left_out.is_empty());
    let figs = run_figures(&data);
    let chart = &figure(&figs, "figure-summary").panels[0];
    assert_eq!(chart.series.len(), 12, "the reference line and 11 strategies");
    for (s, (name, h, ratio)) in chart.series[1..].iter().zip(&want) {
        assert_eq!((&s.label, &s.x, &s.y), (name, &vec![*h], &vec![*ratio]));
    }
}

#[test]
fn plot_draws_the_same_files_from_the_directory() {
    let dir = written();
    let other = tmpdir("plot").join("figures");
    let o = ok(bin().arg("plot").arg(dir).arg("--out").arg(&other).args(["--figure-runs", "2"]).output().unwrap());
    assert!(String::from_utf8_lossy(&o.stdout).starts_with("wrote 10 files to "));
    let names = figure_files(&other);
    assert_eq!(names, figure_files(dir));
    for n in &names {
        assert!(std::fs::read(other.join(n)).unwrap() == std::fs::read(dir.join(n)).unwrap(), "{n} differs");
    }
    // More runs asked for than the directory holds: all five.
    let all = tmpdir("plot-all");
    ok(bin().arg("plot").arg(dir).arg("--out").arg(&all).args(["--figure-runs", "100"]).output().unwrap());
    assert_eq!(figure_files(&all).iter().filter(|n| n.starts_with("figure-response-") && n.ends_with(".svg")).count(), 5);
}

#[test]
fn figures_without_trajectories_and_plot_of_such_a_directory() {
    let out = tmpdir("no-trajectories").join("out");
    ok(bin().arg("run").arg(kinds()).arg("--out").arg(&out).args(["--figures", "--quiet"]).output().unwrap());
    let files = figure_files(&out);
    assert_eq!(files.iter().filter(|n| n.starts_with("figure-response-")).count(), 2 * 3, "three runs by default");
    let all: Vec<String> = std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert!(!all.iter().any(|n| n.starts_with("trajectory-") || n.starts_with("grid-")), "{all:?}");
    // `plot` needs the trajectories: it names what is missing and writes nothing.
    let o = bin().arg("plot").arg(&out).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("has no trajectory-continuous-000.csv, grid-continuous-000.csv,"), "{err}");
    assert!(err.contains("more") && err.contains("--trajectories --dt DT"), "{err}");
    let after: Vec<String> = std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert_eq!(after.len(), all.len());
}

#[test]
fn plot_refuses_what_is_not_a_run_directory() {
    let empty = tmpdir("empty");
    let o = bin().arg("plot").arg(&empty).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1));
    assert!(err.contains("has no summary.csv"), "{err}");
    assert!(figure_files(&empty).is_empty());

    // A damaged grid file: its name, line and column.
    let dir = tmpdir("damaged");
    for e in std::fs::read_dir(written()).unwrap() {
        let p = e.unwrap().path();
        if !p.file_name().unwrap().to_string_lossy().starts_with("figure-") {
            std::fs::copy(&p, dir.join(p.file_name().unwrap())).unwrap();
        }
    }
    std::fs::write(dir.join("grid-robust-001.csv"), "t,p,v,u\n0e0,1e0,0e0,0e0\n2e-2,x,0e0,0e0\n").unwrap();
    let o = bin().arg("plot").arg(&dir).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1));
    assert!(err.contains("grid-robust-001.csv:3: column `p`: `x` is not a number"), "{err}");
    assert!(!err.contains("panicked"));
    assert!(figure_files(&dir).is_empty(), "nothing written");
}

#[test]
fn figure_options_are_checked() {
    let out = tmpdir("options").join("out");
    let o = |extra: &[&str]| bin().arg("run").arg(kinds()).args(extra).output().unwrap().status.code();
    let d = out.to_str().unwrap();
    assert_eq!(o(&["--out", d, "--figures", "--figure-runs", "0"]), Some(2));
    assert_eq!(o(&["--out", d, "--figures", "--figure-runs", "101"]), Some(2));
    assert_eq!(o(&["--out", d, "--figure-runs", "2"]), Some(2), "--figure-runs needs --figures");
    assert_eq!(o(&["--figures"]), Some(2), "--figures needs --out");
    assert!(!out.exists());
}
