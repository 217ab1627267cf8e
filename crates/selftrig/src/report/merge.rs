//! `selftrig merge`: the shards of one batch ([`super::records`], one `runs.jsonl` each) put
//! back together into the results of the full batch, the same as one run of it to the last
//! bit (the runs are read back exactly and summarised in job order, as a full run does).
//!
//! Every shard must be of the same scenario and program version (the fingerprint in each
//! header, checked against the scenario text and the files it carries as well), cut into the
//! same number of shards, each shard present once and complete, and the shards' job ranges
//! must tile the batch. Every record's checksum is checked as it is read, and its `x0`
//! against the job it claims to be ([`Journaled::check_jobs`]). The scenario is rebuilt from
//! the text and files the header carries: no path is read again.

use super::records::{Journaled, RecordError};
use crate::batch::{group, Shard, StrategyRuns};
use crate::scenario::{fingerprint_with, Problem, ScenarioError};
use std::path::PathBuf;

/// Why shards could not be merged.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// A shard could not be read.
    #[error(transparent)]
    Records(#[from] RecordError),
    /// A shard is being written.
    #[error(transparent)]
    Lock(#[from] super::lock::LockError),
    /// Nothing to merge.
    #[error("no shard to merge")]
    NoShards,
    /// The scenario a shard carries does not load (or does not match its fingerprint).
    #[error("{}: the scenario it carries {reason}", path.display())]
    Scenario {
        /// The shard's file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A shard written by another version of the program (its runs may differ).
    #[error("{} was written by selftrig {version}, this is {this}: run the shard again with this version", path.display())]
    Version {
        /// The shard's file.
        path: PathBuf,
        /// The version that wrote it.
        version: String,
        /// This program's version.
        this: &'static str,
    },
    /// A shard of another scenario (or program version) than the first.
    #[error("{} is a shard of another batch than {}: {what}", path.display(), first.display())]
    Foreign {
        /// The shard's file.
        path: PathBuf,
        /// The first shard's file.
        first: PathBuf,
        /// How they differ.
        what: String,
    },
    /// The same shard twice.
    #[error("shard {shard} is given twice: {} and {}", first.display(), second.display())]
    Duplicate {
        /// The shard.
        shard: Shard,
        /// Its first file.
        first: PathBuf,
        /// Its second file.
        second: PathBuf,
    },
    /// Shards missing.
    #[error("{} of {count} shards missing: {}", missing.len(), list(missing))]
    Missing {
        /// The missing shards' indices (1-based).
        missing: Vec<usize>,
        /// How many shards the batch was cut into.
        count: usize,
    },
    /// A shard that did not finish.
    #[error("shard {shard} in {} is incomplete: {have} of its {want} runs; finish it with `selftrig run FILE --shard {shard} --out DIR --resume`", path.display())]
    Incomplete {
        /// The shard's file.
        path: PathBuf,
        /// The shard.
        shard: Shard,
        /// Runs it holds.
        have: usize,
        /// Runs of its range.
        want: usize,
    },
    /// The shards' ranges do not tile the batch.
    #[error("the shards' job ranges do not tile the batch of {jobs} jobs ({}): were they cut by different programs?", ranges)]
    Slices {
        /// Jobs of the batch.
        jobs: usize,
        /// The ranges, in shard order.
        ranges: String,
    },
}

/// The first few shard numbers, and how many more.
fn list(v: &[usize]) -> String {
    let mut s = v.iter().take(10).map(ToString::to_string).collect::<Vec<_>>().join(", ");
    if v.len() > 10 {
        s += &format!(" and {} more", v.len() - 10);
    }
    s
}

/// The shards, each of the same batch as the first, ordered by shard index, each once and
/// all there.
fn check_shards(mut shards: Vec<Journaled>) -> Result<Vec<Journaled>, MergeError> {
    let first = shards.first().ok_or(MergeError::NoShards)?;
    let (fp, count, first_path) = (first.header.fingerprint.clone(), first.header.shard_or_whole().count, first.path.clone());
    for s in &shards {
        let h = &s.header;
        if h.version != env!("CARGO_PKG_VERSION") {
            return Err(MergeError::Version { path: s.path.clone(), version: h.version.clone(), this: env!("CARGO_PKG_VERSION") });
        }
        // Every shard's text, not only the first's (the one merged): an edited one is refused.
        if fingerprint_with(&h.source, &h.files) != h.fingerprint {
            let reason = "or the files it reads do not match the fingerprint of the header (the file was edited)".to_string();
            return Err(MergeError::Scenario { path: s.path.clone(), reason });
        }
        let foreign = |what: String| MergeError::Foreign { path: s.path.clone(), first: first_path.clone(), what };
        if h.fingerprint != fp {
            return Err(foreign(format!(
                "scenario `{}` of selftrig {}, fingerprints {} and {}",
                h.scenario,
                h.version,
                &h.fingerprint[..12.min(h.fingerprint.len())],
                &fp[..12.min(fp.len())]
            )));
        }
        if h.shard_or_whole().count != count {
            return Err(foreign(format!("cut into {} shards, not {count}", h.shard_or_whole().count)));
        }
    }
    shards.sort_by_key(|s| s.header.shard_or_whole().index);
    for w in shards.windows(2) {
        if w[0].header.shard_or_whole() == w[1].header.shard_or_whole() {
            return Err(MergeError::Duplicate { shard: w[0].header.shard_or_whole(), first: w[0].path.clone(), second: w[1].path.clone() });
        }
    }
    let have: Vec<usize> = shards.iter().map(|s| s.header.shard_or_whole().index).collect();
    let missing: Vec<usize> = (1..=count).filter(|i| have.binary_search(i).is_err()).collect();
    if !missing.is_empty() {
        return Err(MergeError::Missing { missing, count });
    }
    Ok(shards)
}

/// The scenario the shards carry (its fingerprint checked by [`check_shards`]), checked against
/// their job count.
fn scenario_of(s: &Journaled) -> Result<Problem, MergeError> {
    let bad = |reason: String| MergeError::Scenario { path: s.path.clone(), reason };
    let name = format!("{} (its scenario)", s.path.display());
    let p = crate::scenario::from_str_with_files(&s.header.source, &name, &s.header.files).map_err(|e: ScenarioError| bad(format!("does not load: {e}")))?;
    if p.jobs() != s.header.jobs {
        return Err(bad(format!("has {} jobs, the header says {}", p.jobs(), s.header.jobs)));
    }
    Ok(p)
}

/// Merges the shards of one batch into its scenario and the results of the full batch, by
/// strategy and case ([`group`]): the same as a run of the whole batch.
pub fn merge(shards: Vec<Journaled>) -> Result<(Problem, Vec<StrategyRuns>), MergeError> {
    let shards = check_shards(shards)?;
    let problem = scenario_of(&shards[0])?;
    let jobs = problem.jobs();
    let tiles = shards.first().is_some_and(|s| s.header.range[0] == 0)
        && shards.last().is_some_and(|s| s.header.range[1] == jobs)
        && shards.windows(2).all(|w| w[0].header.range[1] == w[1].header.range[0])
        && shards.iter().all(|s| s.header.range[0] <= s.header.range[1]);
    if !tiles {
        let ranges = shards.iter().map(|s| format!("{}: {}..{}", s.header.shard_or_whole(), s.header.range[0], s.header.range[1]));
        return Err(MergeError::Slices { jobs, ranges: ranges.collect::<Vec<_>>().join(", ") });
    }
    for s in &shards {
        s.check_jobs(&problem)?;
    }
    let mut results = Vec::with_capacity(jobs);
    for s in shards {
        let want = s.header.range().len();
        if s.runs.len() != want {
            return Err(MergeError::Incomplete { path: s.path.clone(), shard: s.header.shard_or_whole(), have: s.runs.len(), want });
        }
        results.extend(s.runs.into_values());
    }
    let grouped = group(&problem, results);
    Ok((problem, grouped))
}
