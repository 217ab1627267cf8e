//! What a directory holds, for the invariants: the bytes of its result files, the complete
//! lines of its `runs.jsonl` (and whether a torn line follows them) and of the pending
//! journal of a `--force` run not yet committed (`runs.jsonl.new`), its staging directories;
//! and a journal read as such (header range, the jobs recorded, each once).

use std::collections::BTreeSet;
use std::path::Path;

/// The result files whose bytes a failed command must leave as they were.
pub const RESULTS: [&str; 3] = ["summary.csv", "runs.csv", "results.json"];
/// The journal of the runs.
pub const JOURNAL: &str = "runs.jsonl";
/// The journal of a `--force` run until its commit, which `--resume` goes on with.
pub const PENDING: &str = "runs.jsonl.new";

/// A directory's state.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Snapshot {
    /// The bytes of each of [`RESULTS`], `None` when absent.
    pub results: Vec<Option<Vec<u8>>>,
    /// The complete lines of `runs.jsonl`, line feed included.
    pub lines: Vec<Vec<u8>>,
    /// Whether bytes follow the last line feed.
    pub torn: bool,
    /// The complete lines of `runs.jsonl.new`, and whether a torn line follows, when it exists.
    pub pending: Option<(Vec<Vec<u8>>, bool)>,
    /// The names of the staging directories (`.selftrig-partial-*`).
    pub staging: BTreeSet<String>,
}

/// The state of `dir` (an absent directory is empty).
pub fn take(dir: &Path) -> Snapshot {
    let results = RESULTS.iter().map(|n| std::fs::read(dir.join(n)).ok()).collect();
    let (lines, torn) = split(&std::fs::read(dir.join(JOURNAL)).unwrap_or_default());
    let pending = std::fs::read(dir.join(PENDING)).ok().map(|b| split(&b));
    let staging = std::fs::read_dir(dir)
        .map(|rd| rd.filter_map(|e| e.ok()).map(|e| e.file_name().to_string_lossy().into_owned()).filter(|n| n.starts_with(".selftrig-partial-")).collect())
        .unwrap_or_default();
    Snapshot { results, lines, torn, pending, staging }
}

/// The complete lines of `bytes`, and whether a torn line follows them.
fn split(bytes: &[u8]) -> (Vec<Vec<u8>>, bool) {
    let lines = bytes.split_inclusive(|&b| b == b'\n').filter(|l| l.ends_with(b"\n")).map(<[u8]>::to_vec).collect();
    (lines, !bytes.is_empty() && !bytes.ends_with(b"\n"))
}

/// The journal `--resume` goes on with in `dir`: the pending one when there is one.
pub fn live(dir: &Path) -> &'static str {
    if dir.join(PENDING).exists() {
        PENDING
    } else {
        JOURNAL
    }
}

impl Snapshot {
    /// Whether the result files are all there.
    pub fn has_results(&self) -> bool {
        self.results.iter().all(Option::is_some)
    }

    /// How many complete lines the journal `--resume` goes on with holds.
    pub fn live_lines(&self) -> usize {
        self.pending.as_ref().map_or(self.lines.len(), |(l, _)| l.len())
    }

    /// Whether the journal `--resume` goes on with has a complete header line.
    pub fn has_header(&self) -> bool {
        match &self.pending {
            Some((lines, _)) => !lines.is_empty(),
            None => !self.lines.is_empty(),
        }
    }
}

/// `runs.jsonl` read as a journal.
#[derive(Debug, Clone)]
pub struct Journal {
    pub range: (u64, u64),
    pub jobs: Vec<u64>,
}

impl Journal {
    /// Whether every job of the range is recorded.
    pub fn complete(&self) -> bool {
        self.jobs.len() as u64 == self.range.1 - self.range.0
    }
}

/// The journal of `snap` (`runs.jsonl`): every complete line JSON, the first a header with a
/// range, every other a run of the range, each job once. `Ok(None)` without a header.
pub fn journal(snap: &Snapshot) -> Result<Option<Journal>, String> {
    read_journal(JOURNAL, &snap.lines)
}

/// The journal of the complete `lines` of the file `name`.
pub fn read_journal(name: &str, lines: &[Vec<u8>]) -> Result<Option<Journal>, String> {
    let Some((head, rest)) = lines.split_first() else { return Ok(None) };
    let header: serde_json::Value = serde_json::from_slice(head).map_err(|e| format!("{name}:1 is not JSON: {e}"))?;
    let bound = |i: usize| header["range"][i].as_u64().ok_or_else(|| format!("{name}:1 has no range: {header}"));
    let range = (bound(0)?, bound(1)?);
    let mut seen = BTreeSet::new();
    let mut jobs = Vec::new();
    for (i, line) in rest.iter().enumerate() {
        let v: serde_json::Value = serde_json::from_slice(line).map_err(|e| format!("{name}:{} is not JSON: {e}", i + 2))?;
        let job = v["index"].as_u64().ok_or_else(|| format!("{name}:{} has no index", i + 2))?;
        if !(range.0..range.1).contains(&job) {
            return Err(format!("{name}:{}: job {job} outside {}..{}", i + 2, range.0, range.1));
        }
        if !seen.insert(job) {
            return Err(format!("{name}:{}: job {job} is recorded twice", i + 2));
        }
        jobs.push(job);
    }
    Ok(Some(Journal { range, jobs }))
}
