//! The files of a run's `--out` directory, and writing a set of files so that a failure leaves
//! nothing behind.

use super::csv::grid_csv;
use super::{runs_csv, samples_csv, summary_csv};
use crate::batch::StrategyRuns;
use std::path::{Path, PathBuf};

/// Why output files could not be written.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// The output directory could not be created.
    #[error("cannot create the directory {}: {source}", dir.display())]
    CreateDir {
        /// The directory.
        dir: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A file could not be written.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

/// A file-name-safe form of a strategy name: ASCII letters and digits in lower case, every
/// other run of characters one `-`.
pub fn slug(name: &str) -> String {
    let s: String = name.chars().map(|c| if c.is_ascii_alphanumeric() { c.to_ascii_lowercase() } else { '-' }).collect();
    s.split('-').filter(|p| !p.is_empty()).collect::<Vec<_>>().join("-")
}

/// `(file name, contents)` of `run --out DIR`: `summary.csv`, `runs.csv`; with
/// `trajectories`, one `trajectory-NAME-III.csv` of sampling instants and states per run; and
/// for the runs that recorded a grid (`--dt`), one `grid-NAME-III.csv` of `t`, states and
/// inputs.
pub fn run_files(results: &[StrategyRuns], states: &[String], inputs: &[String], trajectories: bool) -> Vec<(String, Vec<u8>)> {
    let mut files = vec![
        ("summary.csv".to_string(), summary_csv(results).into_bytes()),
        ("runs.csv".to_string(), runs_csv(results, states).into_bytes()),
    ];
    if trajectories {
        for s in results {
            for (i, samples) in s.samples.iter().enumerate() {
                files.push((format!("trajectory-{}-{i:03}.csv", slug(&s.name)), samples_csv(samples, states).into_bytes()));
            }
            for (i, grid) in s.grids.iter().enumerate() {
                files.push((format!("grid-{}-{i:03}.csv", slug(&s.name)), grid_csv(grid, states, inputs).into_bytes()));
            }
        }
    }
    files
}

/// Writes `files` (names relative to `dir`) into `dir`, creating it: each file under a
/// temporary name first, then all renamed; on a failure every file written is removed.
pub fn write_all(dir: &Path, files: &[(String, Vec<u8>)]) -> Result<(), WriteError> {
    std::fs::create_dir_all(dir).map_err(|source| WriteError::CreateDir { dir: dir.to_path_buf(), source })?;
    let paths: Vec<PathBuf> = files.iter().map(|(name, _)| dir.join(name)).collect();
    let mut tmps: Vec<PathBuf> = Vec::new();
    let remove = |tmps: &[PathBuf]| tmps.iter().for_each(|t| drop(std::fs::remove_file(t)));
    for (path, (_, bytes)) in paths.iter().zip(files) {
        let mut tmp = path.clone().into_os_string();
        tmp.push(".partial");
        let tmp = PathBuf::from(tmp);
        if let Err(source) = std::fs::write(&tmp, bytes) {
            remove(&tmps);
            let _ = std::fs::remove_file(&tmp);
            return Err(WriteError::Write { path: path.clone(), source });
        }
        tmps.push(tmp);
    }
    for (path, tmp) in paths.iter().zip(&tmps) {
        std::fs::rename(tmp, path).map_err(|source| WriteError::Write { path: path.clone(), source })?;
    }
    Ok(())
}
