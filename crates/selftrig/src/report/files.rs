//! The files of a run's `--out` directory, and writing a set of files so that a failure leaves
//! nothing behind.
//!
//! Every file is first written into a staging directory inside the output directory
//! ([`Staging`], `.selftrig-partial-PID-K`), which is created (with the output directory) and
//! probed before anything is simulated; only when everything is written are the files moved
//! into place, and a failure at any point removes the staging directory (and the output
//! directory, when this created it). [`RunOutput`] is `selftrig run --out`: trajectories are
//! streamed into the staging directory run by run by the batch's workers
//! ([`crate::batch::RunSink`]), `summary.csv`, `runs.csv` and `results.json` follow at the end
//! ([`result_files`]). Each run is also appended, as it ends, to `runs.jsonl` in the output
//! directory itself ([`super::records`]): what an interrupted run keeps, and what
//! `--resume` and `selftrig merge` read.
//!
//! One process writes a directory at a time: [`RunOutput::prepare`] and [`write_results`]
//! take its exclusive lock ([`super::lock`]) before they look at what it holds.
//!
//! `--force` destroys nothing before the new results are complete: when the directory holds
//! results of an earlier run, the new runs are journaled to `runs.jsonl.new` ([`PENDING`]),
//! and the old files (`runs.jsonl` included) stay until the commit point at the end, when the
//! new result files are moved into place, the old ones removed, and `runs.jsonl.new` renamed
//! to `runs.jsonl`. A run interrupted before that leaves the old results as they were, and
//! `--resume` goes on with `runs.jsonl.new` (and commits as the `--force` run would have).

use super::csv::{csv_io, csv_writer, grid_records, sample_record, samples_header, write_records_to};
use super::lock::{DirLock, LockError};
use super::records::{Header, Journal, Journaled, RecordError, FILE as RUNS_JSONL};
use super::{json_document, runs_csv, summary_csv};
use crate::batch::{shard_range, Job, RunSink, Shard, StrategyRuns};
use crate::scenario::{NamedStrategy, Problem};
use crate::sim::{DenseStep, GridRecorder, Observer, RunResult};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, ErrorKind};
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
    /// The output path exists and is not a directory.
    #[error("{} exists and is not a directory", path.display())]
    NotADirectory {
        /// The path.
        path: PathBuf,
    },
    /// The output directory cannot be listed.
    #[error("cannot read the directory {}: {source}", dir.display())]
    ReadDir {
        /// The directory.
        dir: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// No file can be written in the output directory.
    #[error("cannot write in the directory {}: {source}", dir.display())]
    NotWritable {
        /// The directory.
        dir: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A file could not be written.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file (its final place).
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A written file could not be moved into place (every file moved is moved back).
    #[error("cannot move {} into place: {source}", path.display())]
    Move {
        /// The file (its final place).
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The output directory holds result files of an earlier run (not replaced unless asked).
    #[error("{} already holds {} result files of an earlier run ({})", dir.display(), files.len(), excerpt(files))]
    EarlierResults {
        /// The directory.
        dir: PathBuf,
        /// Their names, sorted.
        files: Vec<String>,
    },
    /// The `runs.jsonl` of the directory could not be used.
    #[error(transparent)]
    Runs(#[from] RecordError),
    /// Another process writes the directory.
    #[error(transparent)]
    Lock(#[from] LockError),
    /// Two strategies whose names give the same file name.
    #[error("strategies `{first}` (strategy[{first_index}]) and `{second}` (strategy[{second_index}]) would write the same files trajectory-{slug}-III.csv: give them names that differ in ASCII letters or digits")]
    SameFileName {
        /// The first strategy's name.
        first: String,
        /// Its index in the file.
        first_index: usize,
        /// The second one's.
        second: String,
        /// Its index.
        second_index: usize,
        /// The file-name form both have.
        slug: String,
    },
    /// Options that do not go together.
    #[error("{what}")]
    Unsupported {
        /// Which, and why.
        what: &'static str,
    },
}

/// The first few names, and how many more.
fn excerpt(names: &[String]) -> String {
    const SHOWN: usize = 3;
    let mut s = names.iter().take(SHOWN).cloned().collect::<Vec<_>>().join(", ");
    if names.len() > SHOWN {
        s += &format!(" and {} more", names.len() - SHOWN);
    }
    s
}

/// A file-name-safe form of a strategy name: ASCII letters and digits in lower case, every
/// other run of characters one `-`.
pub fn slug(name: &str) -> String {
    let s: String = name.chars().map(|c| if c.is_ascii_alphanumeric() { c.to_ascii_lowercase() } else { '-' }).collect();
    s.split('-').filter(|p| !p.is_empty()).collect::<Vec<_>>().join("-")
}

/// The `NAME` of the files of strategy `index` (`trajectory-NAME-III.csv`): the [`slug`] of
/// its name, or `strategy-I` (`I` its index in the file) for a name without an ASCII letter
/// or digit.
pub fn file_stem(name: &str, index: usize) -> String {
    match slug(name) {
        n if n.is_empty() => format!("strategy-{index}"),
        n => n,
    }
}

/// The [`file_stem`] of each strategy. Errors with [`WriteError::SameFileName`] when two
/// strategies would share files.
pub fn file_names(strategies: &[NamedStrategy]) -> Result<Vec<String>, WriteError> {
    let names: Vec<String> = strategies.iter().enumerate().map(|(i, s)| file_stem(&s.name, i)).collect();
    let mut seen: std::collections::HashMap<&str, usize> = std::collections::HashMap::new();
    for (j, n) in names.iter().enumerate() {
        if let Some(&i) = seen.get(n.as_str()) {
            return Err(WriteError::SameFileName {
                first: strategies[i].name.clone(),
                first_index: i,
                second: strategies[j].name.clone(),
                second_index: j,
                slug: n.clone(),
            });
        }
        seen.insert(n.as_str(), j);
    }
    Ok(names)
}

/// The journal of a `--force` run that replaces earlier results, renamed to `runs.jsonl` at
/// its commit point (see the [module docs](self)).
pub const PENDING: &str = "runs.jsonl.new";

/// Whether `name` is a file `selftrig run --out` writes (`summary.csv`, `runs.csv`,
/// `results.json`, `runs.jsonl`, `runs.jsonl.new`, `trajectory-*.csv`, `grid-*.csv`,
/// `figure-*.svg`, `figure-*.png`), or a `.partial` left by an earlier version.
pub fn is_run_output(name: &str) -> bool {
    let name = name.strip_suffix(".partial").unwrap_or(name);
    matches!(name, "summary.csv" | "runs.csv" | "results.json" | RUNS_JSONL | PENDING)
        || (name.ends_with(".csv") && (name.starts_with("trajectory-") || name.starts_with("grid-")))
        || (name.starts_with("figure-") && (name.ends_with(".svg") || name.ends_with(".png")))
}

/// The names of the result files ([`is_run_output`]) in `dir`, sorted; none when `dir` does
/// not exist.
pub fn run_outputs_in(dir: &Path) -> Result<Vec<String>, WriteError> {
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == ErrorKind::NotFound => return Ok(Vec::new()),
        Err(source) => return Err(WriteError::ReadDir { dir: dir.to_path_buf(), source }),
    };
    let mut names = Vec::new();
    for e in entries {
        let e = e.map_err(|source| WriteError::ReadDir { dir: dir.to_path_buf(), source })?;
        let name = e.file_name().to_string_lossy().into_owned();
        if is_run_output(&name) && !e.file_type().is_ok_and(|t| t.is_dir()) {
            names.push(name);
        }
    }
    names.sort();
    Ok(names)
}

/// Creates `dir` and its missing parents; returns those created, outermost first.
fn create_dirs(dir: &Path) -> Result<Vec<PathBuf>, WriteError> {
    let mut missing = Vec::new();
    let mut p = dir;
    loop {
        match std::fs::metadata(p) {
            Ok(m) if m.is_dir() => break,
            Ok(_) => return Err(WriteError::NotADirectory { path: p.to_path_buf() }),
            Err(e) if e.kind() == ErrorKind::NotFound => {
                missing.push(p.to_path_buf());
                match p.parent() {
                    Some(q) if !q.as_os_str().is_empty() => p = q,
                    _ => break,
                }
            }
            Err(source) => return Err(WriteError::CreateDir { dir: dir.to_path_buf(), source }),
        }
    }
    missing.reverse();
    let mut created = Vec::new();
    for d in &missing {
        match std::fs::create_dir(d) {
            Ok(()) => created.push(d.clone()),
            // Made at the same moment by another process: there, and not ours to remove.
            Err(e) if e.kind() == ErrorKind::AlreadyExists && d.is_dir() => {}
            Err(source) => {
                created.iter().rev().for_each(|c| drop(std::fs::remove_dir(c)));
                return Err(WriteError::CreateDir { dir: d.clone(), source });
            }
        }
    }
    Ok(created)
}

/// The lock every commit holds while it moves files: a process that must exit at once takes
/// it first ([`hold_commits`]), so that it never stops in the middle of a commit.
static COMMIT: std::sync::Mutex<()> = std::sync::Mutex::new(());

thread_local! {
    /// This thread holds [`COMMIT`].
    static HOLDS_COMMIT: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// [`COMMIT`] held by this thread (`None` inside: the run's commit holds it around the
/// staging's).
struct CommitGuard(Option<std::sync::MutexGuard<'static, ()>>);

impl Drop for CommitGuard {
    fn drop(&mut self) {
        if self.0.take().is_some() {
            HOLDS_COMMIT.with(|h| h.set(false));
        }
    }
}

/// Takes [`COMMIT`] unless this thread holds it already.
fn commit_guard() -> CommitGuard {
    if HOLDS_COMMIT.with(std::cell::Cell::get) {
        return CommitGuard(None);
    }
    let g = COMMIT.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    HOLDS_COMMIT.with(|h| h.set(true));
    CommitGuard(Some(g))
}

/// Waits for a commit in progress to end and keeps any other from starting: for a process
/// about to exit at once (a second signal). The guard is meant never to be released.
pub fn hold_commits() -> std::sync::MutexGuard<'static, ()> {
    COMMIT.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// A staging directory inside an output directory: files are written there, then moved into
/// place together by [`Staging::commit`]. Dropped without a commit, it removes itself and the
/// directories it created.
#[derive(Debug)]
pub struct Staging {
    dir: PathBuf,
    tmp: PathBuf,
    created: Vec<PathBuf>,
    committed: bool,
}

impl Staging {
    /// Creates `dir` (and its parents) when missing, and the staging directory inside it,
    /// and writes and removes a probe file: an output directory that cannot take files is
    /// found here, before any work.
    pub fn new(dir: &Path) -> Result<Staging, WriteError> {
        let created = create_dirs(dir)?;
        Staging::inside(dir, created)
    }

    /// [`Staging::new`] for a writer that holds the directory's lock: `dir` is created, then
    /// locked, and only then is the staging directory made in it, so that every staging
    /// directory there belongs to the lock's holder or to a process that died
    /// ([`Staging::remove_stale`] may remove them). A refused lock leaves the directories
    /// created here: the other writer is there.
    pub fn locked(dir: &Path) -> Result<(Staging, DirLock), WriteError> {
        let mut created = Vec::new();
        for attempt in 0.. {
            created.extend(create_dirs(dir)?);
            match DirLock::exclusive(dir) {
                Ok(lock) => return Ok((Staging::inside(dir, created)?, lock)),
                // The directory removed at the same moment by a writer that failed: again.
                Err(LockError::Create { source, .. }) if source.kind() == ErrorKind::NotFound && attempt < 3 => {}
                Err(e) => return Err(e.into()),
            }
        }
        unreachable!("the loop returns")
    }

    /// The staging directory in `dir`, which exists (`created`: the directories made for it).
    fn inside(dir: &Path, created: Vec<PathBuf>) -> Result<Staging, WriteError> {
        let mut s = Staging { dir: dir.to_path_buf(), tmp: PathBuf::new(), created, committed: false };
        let not_writable = |source| WriteError::NotWritable { dir: dir.to_path_buf(), source };
        for k in 0.. {
            let tmp = dir.join(format!(".selftrig-partial-{}-{k}", std::process::id()));
            match std::fs::create_dir(&tmp) {
                Ok(()) => {
                    s.tmp = tmp;
                    break;
                }
                Err(e) if e.kind() == ErrorKind::AlreadyExists && k < 1000 => continue,
                Err(e) => return Err(not_writable(e)),
            }
        }
        let probe = s.tmp.join(".probe");
        std::fs::write(&probe, b"selftrig").and_then(|()| std::fs::remove_file(&probe)).map_err(not_writable)?;
        Ok(s)
    }

    /// The output directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Removes the staging directories (and half-made journals) of other processes in the
    /// output directory: left by a writer that was killed. Called holding the directory's lock, so no writer can own
    /// them (a process refused the lock removes its own).
    pub fn remove_stale(&self) {
        let Ok(entries) = std::fs::read_dir(&self.dir) else { return };
        for e in entries.flatten() {
            if !e.file_name().to_string_lossy().starts_with(".selftrig-partial-") || e.path() == self.tmp {
                continue;
            }
            match e.file_type() {
                Ok(t) if t.is_dir() => drop(std::fs::remove_dir_all(e.path())),
                Ok(_) => drop(std::fs::remove_file(e.path())),
                Err(_) => {}
            }
        }
    }

    /// The staging directory itself (what a process that must exit at once removes).
    pub fn tmp_dir(&self) -> &Path {
        &self.tmp
    }

    /// Where the staged file `name` is.
    pub fn staged(&self, name: &str) -> PathBuf {
        self.tmp.join(name)
    }

    /// Writes the file `name` into the staging directory.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<(), WriteError> {
        super::fault::write_file(&self.staged(name), bytes).map_err(|source| WriteError::Write { path: self.dir.join(name), source })
    }

    /// Moves every staged file into the output directory, replacing files of the same names;
    /// the files `replace` (names in the output directory) are removed. All or nothing: on a
    /// failure, every file moved is moved back.
    pub fn commit(mut self, replace: &[String]) -> Result<(), WriteError> {
        let _commit = commit_guard();
        let earlier = self.tmp.join(".earlier");
        std::fs::create_dir(&earlier).map_err(|source| WriteError::NotWritable { dir: self.dir.clone(), source })?;
        let mut staged = Vec::new();
        for e in std::fs::read_dir(&self.tmp).map_err(|source| WriteError::ReadDir { dir: self.tmp.clone(), source })? {
            let e = e.map_err(|source| WriteError::ReadDir { dir: self.tmp.clone(), source })?;
            if e.file_name() != ".earlier" {
                staged.push(e.file_name());
            }
        }
        let mut moved: Vec<(PathBuf, PathBuf)> = Vec::new();
        // `optional`: an earlier file that is gone already is not an error.
        let mut mv = |from: PathBuf, to: PathBuf, name: &std::ffi::OsStr, optional: bool| match std::fs::rename(&from, &to) {
            Ok(()) => {
                moved.push((from, to));
                Ok(())
            }
            Err(e) if optional && e.kind() == ErrorKind::NotFound => Ok(()),
            Err(source) => Err(WriteError::Move { path: self.dir.join(name), source }),
        };
        let result = replace
            .iter()
            .try_for_each(|n| mv(self.dir.join(n), earlier.join(n), n.as_ref(), true))
            .and_then(|()| staged.iter().try_for_each(|n| mv(self.tmp.join(n), self.dir.join(n), n, false)));
        if let Err(e) = result {
            moved.iter().rev().for_each(|(from, to)| drop(std::fs::rename(to, from)));
            return Err(e);
        }
        self.committed = true;
        let _ = std::fs::remove_dir_all(&self.tmp);
        Ok(())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if self.committed {
            return;
        }
        if !self.tmp.as_os_str().is_empty() {
            let _ = std::fs::remove_dir_all(&self.tmp);
        }
        self.created.iter().rev().for_each(|d| drop(std::fs::remove_dir(d)));
    }
}

/// Writes one file `path` with `bytes`, all or nothing: to a hidden file beside it
/// (`.NAME.partial-PID`), then renamed over `path`; on any failure the hidden file is removed
/// and `path` is as it was (a full disk leaves no half-written table or model).
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    let err = |source| WriteError::Write { path: path.to_path_buf(), source };
    let name = path.file_name().ok_or_else(|| err(std::io::Error::other("not a file name")))?;
    let tmp = path.with_file_name(format!(".{}.partial-{}", name.to_string_lossy(), std::process::id()));
    let done = super::fault::write_file(&tmp, bytes).and_then(|()| std::fs::rename(&tmp, path));
    if done.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    done.map_err(err)
}

/// Writes `files` (names relative to `dir`) into `dir`, creating it, all or nothing
/// ([`Staging`]); files of the same names are replaced.
pub fn write_all(dir: &Path, files: &[(String, Vec<u8>)]) -> Result<(), WriteError> {
    let staging = Staging::new(dir)?;
    for (name, bytes) in files {
        staging.write(name, bytes)?;
    }
    staging.commit(&[])
}

/// The names of [`result_files`].
pub const RESULT_FILES: [&str; 3] = ["summary.csv", "runs.csv", "results.json"];

/// Writes the [`result_files`] of a batch into `dir` (`selftrig merge --out DIR`), all or
/// nothing. Result files of an earlier run there ([`RESULT_FILES`]) are an error unless
/// `replace`; the other files of `dir` are left alone. Returns the names replaced.
pub fn write_results(dir: &Path, problem: &Problem, results: &[StrategyRuns], replace: bool) -> Result<Vec<String>, WriteError> {
    let (staging, _lock) = Staging::locked(dir)?;
    let earlier: Vec<String> = run_outputs_in(dir)?.into_iter().filter(|n| RESULT_FILES.contains(&n.as_str())).collect();
    if !earlier.is_empty() && !replace {
        return Err(WriteError::EarlierResults { dir: dir.to_path_buf(), files: earlier });
    }
    for (name, bytes) in result_files(problem, results) {
        staging.write(&name, &bytes)?;
    }
    staging.commit(&[])?;
    Ok(earlier)
}

/// What `selftrig run --out DIR` writes besides `summary.csv` and `runs.csv`.
#[derive(Debug, Clone, Copy, Default)]
pub struct RunFiles {
    /// One `trajectory-NAME-III.csv` of sampling instants and sampled states per run.
    pub trajectories: bool,
    /// With `trajectories`, also one `grid-NAME-III.csv` per run on the grid of this step.
    pub grid: Option<f64>,
    /// Replace the result files of an earlier run in `DIR` (otherwise they are an error).
    pub replace: bool,
    /// Go on from the runs already in `DIR/runs.jsonl` (which must be of the same scenario,
    /// program version and shard); without that file, start afresh.
    pub resume: bool,
    /// Run only this shard of the batch: `runs.jsonl` is then the only file written.
    pub shard: Option<Shard>,
}

impl RunFiles {
    /// Trajectories are streamed into the staging directory, which an interrupted run does
    /// not keep, and a shard writes only `runs.jsonl`: neither combines with them.
    fn check(&self) -> Result<(), WriteError> {
        match (self.trajectories, self.resume, self.shard) {
            (true, true, _) => Err(WriteError::Unsupported {
                what: "--resume with --trajectories: the trajectories of the runs before the interrupt were not kept; run again without --resume",
            }),
            (true, _, Some(_)) => Err(WriteError::Unsupported {
                what: "--shard with --trajectories: a shard writes only runs.jsonl; run the trajectories you want without --shard",
            }),
            _ => Ok(()),
        }
    }
}

/// The final result files of a batch: `summary.csv`, `runs.csv` and `results.json` (the JSON
/// document of `selftrig run --format json`), written by `run --out` and by `merge`.
pub fn result_files(problem: &Problem, results: &[StrategyRuns]) -> Vec<(String, Vec<u8>)> {
    let doc = serde_json::to_string_pretty(&json_document(&problem.name, results)).expect("a document serialises") + "\n";
    vec![
        ("summary.csv".to_string(), summary_csv(results).into_bytes()),
        ("runs.csv".to_string(), runs_csv(results, &problem.model.states).into_bytes()),
        ("results.json".to_string(), doc.into_bytes()),
    ]
}

/// The `--out DIR` of `selftrig run`, prepared before the runs: a [`RunSink`] that streams
/// each run's trajectory (and grid) into the staging directory and appends the run to
/// `DIR/runs.jsonl`, then [`RunOutput::finish`].
#[derive(Debug)]
pub struct RunOutput<'a> {
    /// First, so dropped first: a failed run releases the lock (its file removed), then the
    /// staging removes itself and the directories it made.
    _lock: DirLock,
    staging: Staging,
    problem: &'a Problem,
    names: Vec<String>,
    files: RunFiles,
    earlier: Vec<String>,
    journal: Journal,
    header: Header,
    done: BTreeMap<usize, RunResult>,
    /// The journal is [`PENDING`], renamed to `runs.jsonl` at the commit point.
    pending: bool,
}

/// Where the journal of a run goes, and what it goes on from.
struct Plan {
    resumed: Option<Journaled>,
    torn: bool,
    pending: bool,
}

/// The journal of a run into `dir`: with `--resume`, an interrupted `--force`'s
/// [`PENDING`] journal first, else `runs.jsonl`; afresh, [`PENDING`] when `--force`
/// replaces earlier results (`earlier`, before `runs.jsonl` is taken out of it).
fn plan(dir: &Path, header: &Header, files: &RunFiles, earlier: &[String]) -> Result<Plan, WriteError> {
    let pending = dir.join(PENDING);
    if files.resume && pending.exists() {
        let (resumed, torn) = resumable(&pending, header)?;
        return Ok(Plan { resumed, torn, pending: true });
    }
    if files.resume {
        let (resumed, torn) = resumable(&dir.join(RUNS_JSONL), header)?;
        return Ok(Plan { resumed, torn, pending: false });
    }
    let replacing = files.replace && earlier.iter().any(|n| n != PENDING);
    Ok(Plan { resumed: None, torn: false, pending: replacing })
}

/// The `runs.jsonl` at `path` to go on from, checked against `header`; `None` when there is
/// none: no file, or one without a complete header line (a process stopped before its header
/// was written, as a Slurm task preempted at once), which holds no run and is reported as a
/// dropped incomplete line (the `bool`).
fn resumable(path: &Path, header: &Header) -> Result<(Option<Journaled>, bool), WriteError> {
    if !path.exists() {
        return Ok((None, false));
    }
    match super::records::read_file(path) {
        Err(RecordError::Empty { .. }) => Ok((None, true)),
        j => {
            let j = j?;
            j.check_same(header)?;
            Ok((Some(j), false))
        }
    }
}

impl<'a> RunOutput<'a> {
    /// Checks the options ([`RunFiles`]) and the strategies' file names ([`file_names`]),
    /// creates and probes the staging directory ([`Staging::new`]), checks the results
    /// already in `dir` and opens `runs.jsonl` (reading the runs already done when resuming).
    /// Results already in `dir` are an error ([`WriteError::EarlierResults`]) unless
    /// [`RunFiles::replace`], or [`RunFiles::resume`] goes on from the `runs.jsonl` they came
    /// with: they are then left (those rewritten get the same bytes; trajectories and figures
    /// of the earlier run stay). Returns also whether an incomplete last line of `runs.jsonl`
    /// was dropped.
    pub fn prepare(dir: &Path, problem: &'a Problem, files: RunFiles) -> Result<(RunOutput<'a>, bool), WriteError> {
        files.check()?;
        let names = if files.trajectories { file_names(&problem.strategies)? } else { Vec::new() };
        let (staging, lock) = Staging::locked(dir)?;
        staging.remove_stale();
        let mut earlier = run_outputs_in(dir)?;
        if !earlier.is_empty() && !files.replace && !files.resume {
            return Err(WriteError::EarlierResults { dir: dir.to_path_buf(), files: earlier });
        }
        let range = files.shard.map_or(0..problem.jobs(), |s| shard_range(problem, s));
        let header = Header::new(problem, files.shard, range);
        let plan = plan(dir, &header, &files, &earlier)?;
        if let Some(j) = &plan.resumed {
            j.check_jobs(problem)?;
        }
        earlier.retain(|n| n != RUNS_JSONL && n != PENDING);
        if files.resume && !files.replace && !plan.pending {
            // Starting afresh, the results there are another run's: refused as without --resume.
            if plan.resumed.is_none() && !earlier.is_empty() {
                return Err(WriteError::EarlierResults { dir: dir.to_path_buf(), files: earlier });
            }
            earlier.clear();
        }
        let path = dir.join(if plan.pending { PENDING } else { RUNS_JSONL });
        if !plan.pending {
            // A pending journal not gone on from is an abandoned `--force`'s: this run replaces it.
            let _ = std::fs::remove_file(dir.join(PENDING));
        }
        let write_err = |source| WriteError::Write { path: path.clone(), source };
        let (journal, done, torn) = match plan.resumed {
            Some(j) => (Journal::reopen(&j).map_err(write_err)?, j.runs, j.torn),
            None => (Journal::create(&path, &header).map_err(write_err)?, BTreeMap::new(), plan.torn),
        };
        Ok((RunOutput { staging, problem, names, files, earlier, journal, header, done, pending: plan.pending, _lock: lock }, torn))
    }

    /// The result files of an earlier run that [`RunOutput::finish`] replaces.
    pub fn earlier(&self) -> &[String] {
        &self.earlier
    }

    /// The jobs this run is for (the shard's, or all), [`super::records::Header::range`].
    pub fn range(&self) -> std::ops::Range<usize> {
        self.header.range()
    }

    /// The jobs of [`RunOutput::range`] not yet in `runs.jsonl`, in order.
    pub fn to_do(&self) -> Vec<usize> {
        self.range().filter(|j| !self.done.contains_key(j)).collect()
    }

    /// Runs found in `runs.jsonl` when resuming.
    pub fn resumed(&self) -> usize {
        self.done.len()
    }

    /// Runs in `runs.jsonl` now: those resumed and those recorded since.
    pub fn kept(&self) -> usize {
        self.done.len() + self.journal.written()
    }

    /// The staging directory ([`Staging::tmp_dir`]).
    pub fn staging_dir(&self) -> &Path {
        self.staging.tmp_dir()
    }

    /// The journal (`runs.jsonl`).
    pub fn journal(&self) -> &Journal {
        &self.journal
    }

    /// The runs of [`RunOutput::range`]: those resumed and `new` (the runs of
    /// [`RunOutput::to_do`], in its order), by job index.
    pub fn all_runs(&mut self, new: Vec<RunResult>) -> BTreeMap<usize, RunResult> {
        let to_do = self.to_do();
        let mut all = std::mem::take(&mut self.done);
        all.extend(to_do.into_iter().zip(new));
        all
    }

    /// Writes the [`result_files`] of `results` and the `extra` files (the figures) and
    /// moves every file into place, removing the earlier results ([`RunOutput::earlier`]).
    pub fn finish(self, results: &[StrategyRuns], extra: &[(String, Vec<u8>)]) -> Result<(), WriteError> {
        for (name, bytes) in result_files(self.problem, results).iter().chain(extra) {
            self.staging.write(name, bytes)?;
        }
        self.commit()
    }

    /// Ends a shard's run: its journal is complete; no other file is written (the staging
    /// directory is removed), and with `--force` the earlier results are replaced.
    pub fn finish_shard(self) -> Result<(), WriteError> {
        self.commit()
    }

    /// The commit point: the staged files moved into place and the earlier results removed
    /// ([`Staging::commit`]), then a [`PENDING`] journal renamed to `runs.jsonl`.
    fn commit(self) -> Result<(), WriteError> {
        let _commit = commit_guard();
        let dir = self.staging.dir().to_path_buf();
        self.staging.commit(&self.earlier)?;
        if self.pending {
            let to = dir.join(RUNS_JSONL);
            std::fs::rename(dir.join(PENDING), &to).map_err(|source| WriteError::Move { path: to, source })?;
        }
        Ok(())
    }

    /// `trajectory-NAME-III.csv` or `grid-NAME-III.csv` of `job` (`NAME-cCCC-III` with a
    /// `[sweep]`, `CCC` the case).
    fn file(&self, prefix: &str, job: Job) -> String {
        match self.problem.sweep.cases.is_empty() {
            true => format!("{prefix}-{}-{:03}.csv", self.names[job.strategy], job.run),
            false => format!("{prefix}-{}-c{:03}-{:03}.csv", self.names[job.strategy], job.case, job.run),
        }
    }
}

/// A trajectory CSV being written, record by record.
struct SampleFile {
    path: PathBuf,
    out: ::csv::Writer<BufWriter<File>>,
    error: Option<std::io::Error>,
}

/// What a run of [`RunOutput`] records: its samples, straight to their file (with `eta` for
/// a `dynamic` strategy), and its grid.
pub struct RunRecorder {
    samples: Option<SampleFile>,
    grid: Option<GridRecorder>,
    /// `eta` at the sampling instant being reported ([`Observer::on_eta`] comes first).
    eta: Option<f64>,
}

impl Observer for RunRecorder {
    fn on_eta(&mut self, _t: f64, eta: f64) {
        self.eta = Some(eta);
    }
    fn on_sample(&mut self, t: f64, x: &[f64]) {
        let eta = self.eta.take();
        if let Some(f) = &mut self.samples {
            if f.error.is_none() {
                f.error = f.out.write_record(sample_record(t, x, eta)).map_err(csv_io).err();
            }
        }
    }
    fn on_dense(&mut self, step: &DenseStep<'_>) {
        if let Some(g) = &mut self.grid {
            g.on_dense(step);
        }
    }
}

impl RunSink for RunOutput<'_> {
    type Observer = RunRecorder;
    type Error = WriteError;

    fn start(&self, job: Job) -> Result<RunRecorder, WriteError> {
        if !self.files.trajectories {
            return Ok(RunRecorder { samples: None, grid: None, eta: None });
        }
        let name = self.file("trajectory", job);
        let path = self.staging.dir().join(&name);
        let file = File::create(self.staging.staged(&name)).map_err(|source| WriteError::Write { path: path.clone(), source })?;
        let mut out = csv_writer(BufWriter::new(file));
        let dynamic = self.problem.strategies[job.strategy].kind == crate::scenario::StrategyKind::Dynamic;
        let error = out.write_record(samples_header(&self.problem.model.states, dynamic)).map_err(csv_io).err();
        let d = crate::model::System::dims(&self.problem.model);
        let grid = self.files.grid.map(|dt| GridRecorder::new(dt, self.problem.settings.horizon, d.n, d.m));
        Ok(RunRecorder { samples: Some(SampleFile { path, out, error }), grid, eta: None })
    }

    fn finish(&self, job: Job, observer: RunRecorder, result: &RunResult) -> Result<(), WriteError> {
        self.finish_files(job, observer)?;
        let path = self.journal.path().to_path_buf();
        self.journal.record(job.index, result).map_err(|source| WriteError::Write { path, source })
    }
}

impl RunOutput<'_> {
    /// Closes the trajectory of `job` and writes its grid.
    fn finish_files(&self, job: Job, observer: RunRecorder) -> Result<(), WriteError> {
        if let Some(mut f) = observer.samples {
            if let Some(source) = f.error.take().or_else(|| f.out.flush().err()) {
                return Err(WriteError::Write { path: f.path, source });
            }
        }
        if let Some(g) = observer.grid {
            let name = self.file("grid", job);
            let path = self.staging.dir().join(&name);
            let m = &self.problem.model;
            File::create(self.staging.staged(&name))
                .and_then(|f| write_records_to(BufWriter::new(f), grid_records(&g.grid, &m.states, &m.inputs)))
                .map_err(|source| WriteError::Write { path, source })?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        v.sort();
        v
    }

    /// A writer refused the lock has made no staging directory, so the holder's
    /// `remove_stale` can never remove one that a live process is about to write in.
    #[test]
    fn a_refused_writer_leaves_nothing_for_the_holder_to_remove() {
        let root = std::env::temp_dir().join(format!("selftrig-staging-lock-{}", std::process::id()));
        let dir = root.join("out");
        let (holder, _lock) = Staging::locked(&dir).unwrap();
        let before = entries(&dir);
        assert_eq!(before.len(), 2, "the lock file and the holder's staging directory: {before:?}");
        let refused = Staging::locked(&dir).unwrap_err().to_string();
        assert!(refused.contains("is being written by another selftrig"), "{refused}");
        assert_eq!(entries(&dir), before, "the refused writer made or removed nothing");
        holder.remove_stale();
        assert!(holder.tmp.is_dir(), "the holder's own staging directory stays");
        drop(_lock);
        drop(holder);
        assert!(!root.exists(), "the directories this made (both) are removed with its staging");
    }
}
