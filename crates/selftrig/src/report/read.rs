//! Reading back what `selftrig run --out DIR` wrote, for `selftrig plot DIR`: `summary.csv`
//! (its columns found by name) and, for the first runs of every strategy, the trajectory
//! (`trajectory-NAME-III.csv`) and grid (`grid-NAME-III.csv`) files.
//!
//! The numbers of those files are written in Rust's `{:e}` notation ([`super::csv::sci`]),
//! which Rust's `f64` parser reads back to the same value: the data read equal, bit for bit,
//! the data the run recorded, so figures drawn from a directory equal those drawn at the end
//! of the run ([`RunData::from_runs`]).

use crate::batch::{run_all, BatchError, BatchOptions, Progress, Samples, StrategyRuns, MAX_GRID_POINTS};
use crate::scenario::Problem;
use crate::sim::Grid;
use std::path::{Path, PathBuf};

/// The columns of one strategy's row of `summary.csv` that figures use.
#[derive(Debug, Clone, PartialEq)]
pub struct SummaryRow {
    /// `strategy`.
    pub name: String,
    /// `kind` (`continuous`, `robust`, ...).
    pub kind: String,
    /// `cost_mean`; `None` for an empty field.
    pub cost_mean: Option<f64>,
    /// `mean_interval` [s]; `None` for an empty field (continuous control).
    pub mean_interval: Option<f64>,
    /// `runs`: the number of initial conditions.
    pub runs: usize,
}

/// The recorded samples and grid of one run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    /// `(t_k, x_k)` at every sampling instant.
    pub samples: Samples,
    /// `t`, `x(t)` and `u(t)` on the grid, from the dense output.
    pub grid: Grid,
}

/// What the figures of a run are drawn from.
#[derive(Debug, Clone, PartialEq)]
pub struct RunData {
    /// The state names.
    pub states: Vec<String>,
    /// `summary.csv`, one row per strategy, in file order.
    pub summary: Vec<SummaryRow>,
    /// `traces[s][i]`: run `i` of strategy `s` (the first runs only).
    pub traces: Vec<Vec<Trace>>,
}

/// Why a `run --out` directory could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// A file could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Files the figures need are not there.
    #[error("{} has no {}: `plot` draws from the files of `selftrig run FILE --out DIR --trajectories --dt DT`", dir.display(), list(files))]
    Missing {
        /// The directory.
        dir: PathBuf,
        /// The missing file names.
        files: Vec<String>,
    },
    /// Two strategies' names give the same file name, so their files cannot be told apart.
    #[error("{}: strategies `{first}` and `{second}` have the same file name `{stem}`", path.display())]
    SharedFileName {
        /// `summary.csv`.
        path: PathBuf,
        /// One strategy.
        first: String,
        /// The other.
        second: String,
        /// Their file name part.
        stem: String,
    },
    /// A CSV file is malformed, at a line (1-based) and, where there is one, a column.
    #[error("{}:{line}: {}{message}", path.display(), column.as_ref().map(|c| format!("column `{c}`: ")).unwrap_or_default())]
    Csv {
        /// The file.
        path: PathBuf,
        /// The line.
        line: u64,
        /// The column's name.
        column: Option<String>,
        /// What is wrong.
        message: String,
    },
}

/// At most six names, then how many more.
fn list(files: &[String]) -> String {
    let shown = files.iter().take(6).cloned().collect::<Vec<_>>().join(", ");
    match files.len() {
        n if n > 6 => format!("{shown} and {} more", n - 6),
        _ => shown,
    }
}

/// `trajectory-NAME-III.csv` of run `i` of strategy `index` ([`super::files::file_stem`], as
/// `run --out` names them).
pub fn trajectory_file(name: &str, index: usize, i: usize) -> String {
    format!("trajectory-{}-{i:03}.csv", super::files::file_stem(name, index))
}

/// `grid-NAME-III.csv` of run `i` of strategy `index`.
pub fn grid_file(name: &str, index: usize, i: usize) -> String {
    format!("grid-{}-{i:03}.csv", super::files::file_stem(name, index))
}

/// A CSV file's header and records, at most `max_rows` of them.
struct Table {
    path: PathBuf,
    header: Vec<String>,
    rows: Vec<(u64, ::csv::StringRecord)>,
}

fn csv_error(path: &Path, line: u64, column: Option<&str>, message: impl Into<String>) -> ReadError {
    ReadError::Csv { path: path.to_path_buf(), line, column: column.map(String::from), message: message.into() }
}

fn read_table(path: &Path, text: &[u8], max_rows: usize) -> Result<Table, ReadError> {
    let mut r = ::csv::ReaderBuilder::new().has_headers(true).from_reader(text);
    let bad = |e: ::csv::Error| {
        let line = e.position().map_or(1, |p| p.line());
        csv_error(path, line, None, e.to_string())
    };
    let header: Vec<String> = r.headers().map_err(bad)?.iter().map(String::from).collect();
    let mut rows = Vec::new();
    for rec in r.records() {
        let rec = rec.map_err(bad)?;
        let line = rec.position().map_or(0, |p| p.line());
        if rows.len() == max_rows {
            return Err(csv_error(path, line, None, format!("more than {max_rows} rows")));
        }
        rows.push((line, rec));
    }
    Ok(Table { path: path.to_path_buf(), header, rows })
}

fn load(path: &Path, max_rows: usize) -> Result<Table, ReadError> {
    let text = std::fs::read(path).map_err(|source| ReadError::Io { path: path.to_path_buf(), source })?;
    read_table(path, &text, max_rows)
}

impl Table {
    /// The index of the column `name`.
    fn column(&self, name: &str) -> Result<usize, ReadError> {
        self.header.iter().position(|h| h == name).ok_or_else(|| csv_error(&self.path, 1, Some(name), "no such column in the header"))
    }

    /// The field `c` of row `r` as a number; `None` for an empty field.
    fn number(&self, r: usize, c: usize) -> Result<Option<f64>, ReadError> {
        let (line, rec) = &self.rows[r];
        let field = rec.get(c).unwrap_or("");
        if field.is_empty() {
            return Ok(None);
        }
        field.parse().map(Some).map_err(|_| csv_error(&self.path, *line, Some(&self.header[c]), format!("`{field}` is not a number")))
    }

    /// Every field of every row as a number, row-major.
    fn numbers(&self) -> Result<Vec<f64>, ReadError> {
        let mut out = Vec::with_capacity(self.rows.len() * self.header.len());
        for r in 0..self.rows.len() {
            for c in 0..self.header.len() {
                let v = self.number(r, c)?;
                let line = self.rows[r].0;
                out.push(v.ok_or_else(|| csv_error(&self.path, line, Some(&self.header[c]), "empty field"))?);
            }
        }
        Ok(out)
    }
}

/// Parses `summary.csv` (`path` names it in errors). Columns are found by name; others are
/// ignored.
pub fn parse_summary(text: &str, path: &Path) -> Result<Vec<SummaryRow>, ReadError> {
    parse_summary_case(text, path, 0, 1)
}

/// Parses the rows of parameter case `case` of `summary.csv` of a batch of `cases` cases (a
/// `[sweep]`'s rows are strategy by strategy, case by case: the rows `case`, `case + cases`,
/// ...), as [`parse_summary`] does.
pub fn parse_summary_case(text: &str, path: &Path, case: usize, cases: usize) -> Result<Vec<SummaryRow>, ReadError> {
    let mut t = read_table(path, text.as_bytes(), usize::MAX)?;
    let cases = cases.max(1);
    t.rows = t.rows.into_iter().enumerate().filter(|(i, _)| i % cases == case).map(|(_, r)| r).collect();
    let (name, kind, cost, interval, runs) = (t.column("strategy")?, t.column("kind")?, t.column("cost_mean")?, t.column("mean_interval")?, t.column("runs")?);
    let mut out: Vec<SummaryRow> = Vec::new();
    for (r, (line, rec)) in t.rows.iter().enumerate() {
        let field = |c: usize| rec.get(c).unwrap_or("").to_string();
        let count = field(runs).parse().map_err(|_| csv_error(path, *line, Some("runs"), format!("`{}` is not a count of runs", field(runs))))?;
        let row = SummaryRow { name: field(name), kind: field(kind), cost_mean: t.number(r, cost)?, mean_interval: t.number(r, interval)?, runs: count };
        let stem = |i: usize, name: &str| super::files::file_stem(name, i);
        if let Some((_, other)) = out.iter().enumerate().find(|(i, o)| stem(*i, &o.name) == stem(r, &row.name)) {
            let (first, second, stem) = (other.name.clone(), row.name.clone(), stem(r, &row.name));
            return Err(ReadError::SharedFileName { path: path.to_path_buf(), first, second, stem });
        }
        out.push(row);
    }
    Ok(out)
}

/// The samples of a trajectory file and its state names (the columns after `t`; for a
/// `dynamic` strategy's file, `dynamic`, but its last column `eta`, which must be there).
fn read_samples(path: &Path, dynamic: bool) -> Result<(Vec<String>, Samples), ReadError> {
    let t = load(path, MAX_GRID_POINTS)?;
    if t.header.first().map(String::as_str) != Some("t") {
        return Err(csv_error(path, 1, None, "the first column is not `t`"));
    }
    let width = t.header.len();
    let end = if dynamic {
        if width < 2 || t.header[width - 1] != "eta" {
            return Err(csv_error(path, 1, None, "the last column of a dynamic strategy's trajectory is not `eta`"));
        }
        width - 1
    } else {
        width
    };
    let values = t.numbers()?;
    let samples = values.chunks(width).map(|row| (row[0], row[1..end].to_vec())).collect();
    Ok((t.header[1..end].to_vec(), samples))
}

/// A grid file whose columns are `t`, the `states`, then the inputs.
fn read_grid(path: &Path, states: &[String]) -> Result<Grid, ReadError> {
    let t = load(path, MAX_GRID_POINTS)?;
    let n = states.len();
    if t.header.first().map(String::as_str) != Some("t") || t.header.len() < n + 1 || t.header[1..=n] != *states {
        let message = format!("the columns are not `t` then the states {} then the inputs", states.join(", "));
        return Err(csv_error(path, 1, None, message));
    }
    let width = t.header.len();
    let mut grid = Grid::default();
    for row in t.numbers()?.chunks(width) {
        grid.t.push(row[0]);
        grid.x.extend_from_slice(&row[1..=n]);
        grid.u.extend_from_slice(&row[n + 1..]);
    }
    Ok(grid)
}

/// Reads `summary.csv` of `dir` and the trajectory and grid files of the first `runs` runs of
/// every strategy (fewer when the directory holds fewer runs). Fails with
/// [`ReadError::Missing`] naming the files that are not there.
pub fn read_run_dir(dir: &Path, runs: usize) -> Result<RunData, ReadError> {
    let summary_path = dir.join("summary.csv");
    if !summary_path.is_file() {
        return Err(ReadError::Missing { dir: dir.to_path_buf(), files: vec!["summary.csv".into()] });
    }
    let text = std::fs::read_to_string(&summary_path).map_err(|source| ReadError::Io { path: summary_path.clone(), source })?;
    let summary = parse_summary(&text, &summary_path)?;
    let k = summary.iter().map(|s| s.runs).min().unwrap_or(0).min(runs);
    let names = |i: usize| summary.iter().enumerate().flat_map(move |(j, s)| [trajectory_file(&s.name, j, i), grid_file(&s.name, j, i)]);
    let missing: Vec<String> = (0..k).flat_map(names).filter(|f| !dir.join(f).is_file()).collect();
    if !missing.is_empty() {
        return Err(ReadError::Missing { dir: dir.to_path_buf(), files: missing });
    }
    let mut states: Option<Vec<String>> = None;
    let mut traces = Vec::new();
    for (j, s) in summary.iter().enumerate() {
        let mut per = Vec::new();
        for i in 0..k {
            let path = dir.join(trajectory_file(&s.name, j, i));
            let (names, samples) = read_samples(&path, s.kind == "dynamic")?;
            let states = states.get_or_insert(names.clone());
            if names != *states {
                return Err(csv_error(&path, 1, None, format!("the states are {}, not {} as in the other files", names.join(", "), states.join(", "))));
            }
            per.push(Trace { samples, grid: read_grid(&dir.join(grid_file(&s.name, j, i)), states)? });
        }
        traces.push(per);
    }
    Ok(RunData { states: states.unwrap_or_default(), summary, traces })
}

/// Grid points over the horizon of a run's figures when no grid step is given.
pub const DEFAULT_GRID_STEPS: f64 = 2000.0;

/// The grid step of a run's figures: `dt`, or the horizon over [`DEFAULT_GRID_STEPS`].
pub fn figure_dt(horizon: f64, dt: Option<f64>) -> f64 {
    dt.unwrap_or(horizon / DEFAULT_GRID_STEPS)
}

/// The runs a batch's figures draw (`run --figures`, Python's `Results.plot`): the first
/// `runs` initial conditions of the first parameter case of `problem`, simulated again with
/// their samples and a grid of step [`figure_dt`] recorded (the simulation is deterministic:
/// these are the batch's runs, bit for bit, and the batch keeps no grid for the others).
pub fn record_figure_runs(
    problem: &Problem,
    runs: usize,
    dt: Option<f64>,
    threads: Option<usize>,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<Vec<StrategyRuns>, BatchError> {
    let mut first = problem.clone();
    first.initial_conditions.truncate(runs);
    first.sweep.cases.truncate(1);
    let grid = Some(figure_dt(problem.settings.horizon, dt));
    run_all(&first, &BatchOptions { threads, record_samples: true, grid, ..BatchOptions::default() }, progress)
}

impl RunData {
    /// The figure data of the summary rows `summary` and the samples and grids of `recorded`
    /// ([`record_figure_runs`]).
    pub fn from_summary(states: &[String], summary: Vec<SummaryRow>, recorded: Vec<StrategyRuns>) -> RunData {
        let traces = recorded.into_iter().map(|s| s.samples.into_iter().zip(s.grids).map(|(samples, grid)| Trace { samples, grid }).collect()).collect();
        RunData { states: states.to_vec(), summary, traces }
    }

    /// The figure data of a batch just run: the summary of `results` (through the text of
    /// `summary.csv`, as [`read_run_dir`] reads it) and the samples and grids of `recorded`
    /// (the first runs of the same strategies, recorded with a grid).
    pub fn from_runs(states: &[String], results: &[StrategyRuns], recorded: Vec<StrategyRuns>) -> Result<RunData, ReadError> {
        let summary = parse_summary(&super::summary_csv(results), Path::new("summary.csv"))?;
        Ok(RunData::from_summary(states, summary, recorded))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_columns_are_found_by_name_and_empty_fields_are_none() {
        let text = "runs,strategy,extra,kind,mean_interval,cost_mean\n5,continuous,x,continuous,,3.1e0\n5,\"a, b\",y,robust,4.3e-3,3.2e0\n";
        let rows = parse_summary(text, Path::new("summary.csv")).unwrap();
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0], SummaryRow { name: "continuous".into(), kind: "continuous".into(), cost_mean: Some(3.1), mean_interval: None, runs: 5 });
        assert_eq!(rows[1].name, "a, b");
        assert_eq!(rows[1].mean_interval, Some(4.3e-3));
    }

    #[test]
    fn the_rows_of_one_case_of_a_sweep_are_every_cases_th_row() {
        let text = "strategy,kind,eta,cost_mean,mean_interval,runs\na,continuous,1e0,1e0,,2\na,continuous,2e0,2e0,,2\nb,robust,1e0,3e0,1e-3,2\nb,robust,2e0,4e0,2e-3,2\n";
        let costs = |case| parse_summary_case(text, Path::new("summary.csv"), case, 2).unwrap().into_iter().map(|r| (r.name, r.cost_mean)).collect::<Vec<_>>();
        assert_eq!(costs(0), [("a".to_string(), Some(1.0)), ("b".to_string(), Some(3.0))]);
        assert_eq!(costs(1), [("a".to_string(), Some(2.0)), ("b".to_string(), Some(4.0))]);
        // Read as one case, the sweep's rows share their strategies' file names.
        assert!(matches!(parse_summary(text, Path::new("summary.csv")), Err(ReadError::SharedFileName { .. })));
        // A bad field keeps its line number.
        let e = parse_summary_case(&text.replace("4e0", "x"), Path::new("s.csv"), 1, 2).unwrap_err().to_string();
        assert_eq!(e, "s.csv:5: column `cost_mean`: `x` is not a number");
    }

    #[test]
    fn a_bad_number_names_the_file_line_and_column() {
        let text = "strategy,kind,cost_mean,mean_interval,runs\nc,continuous,3.1e0,,5\nr,robust,abc,1e-3,5\n";
        let e = parse_summary(text, Path::new("out/summary.csv")).unwrap_err().to_string();
        assert_eq!(e, "out/summary.csv:3: column `cost_mean`: `abc` is not a number");
        let e = parse_summary("strategy,kind\n", Path::new("s.csv")).unwrap_err().to_string();
        assert_eq!(e, "s.csv:1: column `cost_mean`: no such column in the header");
    }

    #[test]
    fn strategies_sharing_a_file_name_are_refused() {
        let text = "strategy,kind,cost_mean,mean_interval,runs\nRobust x,robust,1e0,1e-3,1\nrobust x,robust,1e0,1e-3,1\n";
        let e = parse_summary(text, Path::new("summary.csv")).unwrap_err().to_string();
        assert_eq!(e, "summary.csv: strategies `Robust x` and `robust x` have the same file name `robust-x`");
    }

    #[test]
    fn numbers_written_in_e_notation_read_back_exactly() {
        let values = [0.1 + 0.2, 1.0 / 3.0, f64::MIN_POSITIVE, 5e-324, -1.7976931348623157e308, 0.0];
        let text = format!("t\n{}\n", values.map(super::super::csv::sci).join("\n"));
        let t = read_table(Path::new("t.csv"), text.as_bytes(), 100).unwrap();
        let got = t.numbers().unwrap();
        assert_eq!(got.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), values.map(f64::to_bits).to_vec());
    }
}
