//! `runs.jsonl`: a batch's runs as they finish, one JSON object per line, read back exactly.
//!
//! The first line is a [`Header`]: the format, the program's version, the scenario's
//! fingerprint ([`Problem::fingerprint`]), text and the files it reads, the number of jobs of
//! the full batch, the shard and the range of job indices the file is for. Every other line is
//! one run ([`Record`]: its global job index and its [`RunResult`], every field), in the order
//! the runs finished, ending with a checksum of the line's bytes (`"check"`: the first 16 hex
//! digits of the SHA-256 of the line without it), so that an edited or damaged line is refused
//! rather than merged; the run's `x0` is also checked against the job it claims to be
//! ([`Journaled::check_jobs`]). Records are data the program wrote: to post-process them,
//! write new files. Numbers are written as
//! JSON numbers in the shortest form that reads back to the same `f64` (and read back with
//! `serde_json`'s exact float parsing), so a result read from the file is bit for bit the one
//! simulated; a non-finite number is written as the string `"inf"`, `"-inf"` or `"nan"`.
//!
//! [`Journal`] writes such a file line by line (each line with one `write` and no buffer:
//! a run that reached the file is on disk even if the process is killed). [`read_text`] reads
//! one back, dropping an incomplete last line (a process killed while writing it) and refusing
//! anything else that is not a header and records of the header's range.

use crate::batch::{Job, Shard};
use crate::scenario::Problem;
use crate::sim::{RuleCheck, RunResult, Status};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

/// The `format` of a header.
pub const FORMAT: &str = "selftrig-runs/2";

/// The name of the file in an output directory.
pub const FILE: &str = "runs.jsonl";

/// The longest line read back: [`read_file`] refuses a longer one (a corrupt file without
/// line feeds) before it reaches the JSON parser. The file itself is read whole.
pub const MAX_LINE: usize = 16 << 20;

/// The first line of `runs.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Header {
    /// [`FORMAT`].
    pub format: String,
    /// The version of the program that wrote the file.
    pub version: String,
    /// The scenario's [`fingerprint`] (which includes the program's version).
    pub fingerprint: String,
    /// The scenario's name.
    pub scenario: String,
    /// Jobs of the full batch ([`Problem::jobs`]).
    pub jobs: usize,
    /// The shard the file is for (`None`: a whole run).
    pub shard: Option<Shard>,
    /// The job indices the file is for, `[start, end)`.
    pub range: [usize; 2],
    /// The scenario's text ([`Problem::source`]), from which `merge` rebuilds the batch.
    pub source: String,
    /// The files the scenario reads, by the name it gives them ([`Problem::files`]): `merge`
    /// and `--resume` take them from here, never from a path again.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub files: BTreeMap<String, String>,
}

impl Header {
    /// The header of `problem`'s runs `range` (shard `shard`).
    pub fn new(problem: &Problem, shard: Option<Shard>, range: Range<usize>) -> Header {
        Header {
            format: FORMAT.to_string(),
            version: env!("CARGO_PKG_VERSION").to_string(),
            fingerprint: problem.fingerprint(),
            scenario: problem.name.clone(),
            jobs: problem.jobs(),
            shard,
            range: [range.start, range.end],
            source: problem.source.clone(),
            files: problem.files.clone(),
        }
    }

    /// The job range.
    pub fn range(&self) -> Range<usize> {
        self.range[0]..self.range[1]
    }

    /// The shard, `1/1` for a whole run.
    pub fn shard_or_whole(&self) -> Shard {
        self.shard.unwrap_or(Shard { index: 1, count: 1 })
    }
}

/// A number that may not be finite (a string then).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Num(f64);

impl Serialize for Num {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self.0 {
            v if v.is_finite() => s.serialize_f64(v),
            v if v.is_nan() => s.serialize_str("nan"),
            v if v > 0.0 => s.serialize_str("inf"),
            _ => s.serialize_str("-inf"),
        }
    }
}

impl<'de> Deserialize<'de> for Num {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Num, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = Num;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a number, or \"inf\", \"-inf\" or \"nan\"")
            }
            fn visit_f64<E>(self, v: f64) -> Result<Num, E> {
                Ok(Num(v))
            }
            fn visit_i64<E>(self, v: i64) -> Result<Num, E> {
                Ok(Num(v as f64))
            }
            fn visit_u64<E>(self, v: u64) -> Result<Num, E> {
                Ok(Num(v as f64))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Num, E> {
                match v {
                    "inf" => Ok(Num(f64::INFINITY)),
                    "-inf" => Ok(Num(f64::NEG_INFINITY)),
                    "nan" => Ok(Num(f64::NAN)),
                    _ => Err(E::invalid_value(serde::de::Unexpected::Str(v), &self)),
                }
            }
        }
        d.deserialize_any(V)
    }
}

fn nums(v: &[f64]) -> Vec<Num> {
    v.iter().copied().map(Num).collect()
}

fn floats(v: &[Num]) -> Vec<f64> {
    v.iter().map(|n| n.0).collect()
}

/// The worst instant of a monitored rule ([`RuleCheck`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RuleRecord {
    ratio: Num,
    excess: Num,
    t: Num,
}

/// One line of `runs.jsonl` after the header: a run and its job index.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Record {
    index: usize,
    x0: Vec<Num>,
    cost: Num,
    updates: u64,
    mean_interval: Option<Num>,
    min_interval: Option<Num>,
    max_interval: Option<Num>,
    max_deviation: Num,
    max_deviation_t: Num,
    final_state: Vec<Num>,
    t_end: Num,
    status: String,
    status_t: Option<Num>,
    reason: Option<String>,
    rule_check: Option<RuleRecord>,
    evaluations: u64,
    /// Updates from a region table's fallback (absent when 0, as for every other kind).
    #[serde(default, skip_serializing_if = "is_zero")]
    fallback_updates: u64,
    /// Packets sent on a network (absent when 0: without `[network]`).
    #[serde(default, skip_serializing_if = "is_zero")]
    packets_sent: u64,
    /// Packets lost (absent when 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    packets_lost: u64,
    /// Stale packets (absent when 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    packets_stale: u64,
    /// The largest delay of an arrived packet (absent when no packet was sent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    max_delay: Option<Num>,
    /// A `dynamic` strategy's final `eta` (absent for every other kind).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    eta: Option<Num>,
}

fn is_zero(v: &u64) -> bool {
    *v == 0
}

impl Record {
    /// The record of job `index`'s run `r`.
    pub fn new(index: usize, r: &RunResult) -> Record {
        let (status_t, reason) = match &r.status {
            Status::Ok => (None, None),
            Status::Diverged { t, reason } => (Some(Num(*t)), reason.clone()),
            Status::Zeno { t, reason } | Status::Failed { t, reason } => (Some(Num(*t)), Some(reason.clone())),
        };
        Record {
            index,
            x0: nums(&r.x0),
            cost: Num(r.cost),
            updates: r.updates,
            mean_interval: r.mean_interval.map(Num),
            min_interval: r.min_interval.map(Num),
            max_interval: r.max_interval.map(Num),
            max_deviation: Num(r.max_deviation),
            max_deviation_t: Num(r.max_deviation_t),
            final_state: nums(&r.final_state),
            t_end: Num(r.t_end),
            status: r.status.word().to_string(),
            status_t,
            reason,
            rule_check: r.rule_check.as_ref().map(|c| RuleRecord { ratio: Num(c.ratio), excess: Num(c.excess), t: Num(c.t) }),
            evaluations: r.evaluations,
            fallback_updates: r.fallback_updates,
            packets_sent: r.packets_sent,
            packets_lost: r.packets_lost,
            packets_stale: r.packets_stale,
            max_delay: (r.packets_sent > 0).then_some(Num(r.max_delay)),
            eta: r.eta.map(Num),
        }
    }

    /// The job index.
    pub fn index(&self) -> usize {
        self.index
    }

    /// The run, or why the record does not describe one.
    pub fn result(&self) -> Result<RunResult, String> {
        let t = || self.status_t.map(|n| n.0).ok_or_else(|| format!("status `{}` without status_t", self.status));
        let reason = || self.reason.clone().ok_or_else(|| format!("status `{}` without reason", self.status));
        let status = match self.status.as_str() {
            "ok" => Status::Ok,
            "diverged" => Status::Diverged { t: t()?, reason: self.reason.clone() },
            "zeno" => Status::Zeno { t: t()?, reason: reason()? },
            "failed" => Status::Failed { t: t()?, reason: reason()? },
            other => return Err(format!("unknown status `{}`", selftrig_expr::excerpt(other))),
        };
        Ok(RunResult {
            x0: floats(&self.x0),
            cost: self.cost.0,
            updates: self.updates,
            mean_interval: self.mean_interval.map(|n| n.0),
            min_interval: self.min_interval.map(|n| n.0),
            max_interval: self.max_interval.map(|n| n.0),
            max_deviation: self.max_deviation.0,
            final_state: floats(&self.final_state),
            t_end: self.t_end.0,
            status,
            max_deviation_t: self.max_deviation_t.0,
            rule_check: self.rule_check.as_ref().map(|c| RuleCheck { ratio: c.ratio.0, excess: c.excess.0, t: c.t.0 }),
            evaluations: self.evaluations,
            fallback_updates: self.fallback_updates,
            packets_sent: self.packets_sent,
            packets_lost: self.packets_lost,
            packets_stale: self.packets_stale,
            max_delay: self.max_delay.map_or(0.0, |n| n.0),
            eta: self.eta.map(|n| n.0),
        })
    }
}

/// The line (with its `\n`) of a value.
fn line<T: Serialize>(v: &T) -> String {
    // These structs have string keys and numbers made finite or strings: they serialise.
    serde_json::to_string(v).expect("a record serialises") + "\n"
}

/// The header line (with its `\n`).
pub fn header_line(h: &Header) -> String {
    line(h)
}

/// The checksum of a record's JSON text: the first 16 hex digits of its SHA-256.
fn checksum(json: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(json).iter().take(8).map(|b| format!("{b:02x}")).collect()
}

/// The key that ends a record line, before its checksum's 16 digits and `"}`.
const CHECK_KEY: &str = ",\"check\":\"";

/// The line of job `index`'s run (with its `\n`): the record's JSON with its checksum as the
/// last key.
pub fn record_line(index: usize, r: &RunResult) -> String {
    let json = serde_json::to_string(&Record::new(index, r)).expect("a record serialises");
    let sum = checksum(json.as_bytes());
    format!("{}{CHECK_KEY}{sum}\"}}\n", &json[..json.len() - 1])
}

/// The record of one line (without its `\n`), its checksum verified.
fn parse_record(l: &[u8]) -> Result<Record, String> {
    let tail = CHECK_KEY.len() + 16 + 2;
    let n = l.len();
    let split = n.checked_sub(tail).filter(|&k| l[k..].starts_with(CHECK_KEY.as_bytes()) && l.ends_with(b"\"}"));
    let Some(k) = split else { return Err("not a run record (no checksum at its end)".into()) };
    let mut json = l[..k].to_vec();
    json.push(b'}');
    let sum = &l[k + CHECK_KEY.len()..n - 2];
    if checksum(&json).as_bytes() != sum {
        return Err("its checksum does not match its contents (the line was edited or damaged)".into());
    }
    serde_json::from_slice(&json).map_err(|e| format!("not a run record ({e})"))
}

/// Why `runs.jsonl` could not be read or used.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The file could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Unreadable {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The file has no complete first line.
    #[error("{} is empty: it holds no header line (is it a runs.jsonl of selftrig run --out?)", path.display())]
    Empty {
        /// The file.
        path: PathBuf,
    },
    /// A line is not what it should be.
    #[error("{}:{line}: {reason}; the file is not a complete runs.jsonl of selftrig (remove that line, or run again without --resume)", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// The line (1-based).
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// The file is of another scenario or another version of the program.
    #[error("{} holds the runs of {what}: it is not mixed with these runs", path.display())]
    Foreign {
        /// The file.
        path: PathBuf,
        /// Whose runs they are.
        what: String,
    },
}

/// A `runs.jsonl` read back.
#[derive(Debug, Clone)]
pub struct Journaled {
    /// The file it was read from (for messages).
    pub path: PathBuf,
    /// Its header.
    pub header: Header,
    /// Its runs by job index.
    pub runs: BTreeMap<usize, RunResult>,
    /// The length of its complete lines, in bytes: an incomplete last line (dropped) ends
    /// past it.
    pub complete_len: u64,
    /// Whether an incomplete last line was dropped.
    pub torn: bool,
    /// The line (1-based) of each job's record.
    pub lines: BTreeMap<usize, usize>,
}

/// Reads `runs.jsonl` from its text; `path` names it in errors.
pub fn read_text(text: &[u8], path: &Path) -> Result<Journaled, RecordError> {
    let corrupt = |line: usize, reason: String| RecordError::Corrupt { path: path.to_path_buf(), line, reason };
    let complete = text.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let mut lines = text[..complete].split(|&b| b == b'\n');
    let first = lines.next().filter(|l| !l.is_empty()).ok_or_else(|| RecordError::Empty { path: path.to_path_buf() })?;
    let header: Header = serde_json::from_slice(first).map_err(|e| corrupt(1, format!("not the header of a runs.jsonl ({e})")))?;
    if header.format != FORMAT {
        return Err(corrupt(1, format!("format `{}`, this program reads `{FORMAT}`", selftrig_expr::excerpt(&header.format))));
    }
    let range = header.range();
    let mut runs = BTreeMap::new();
    let mut at = BTreeMap::new();
    for (i, l) in lines.enumerate().filter(|(_, l)| !l.is_empty()) {
        let n = i + 2;
        let rec = parse_record(l).map_err(|e| corrupt(n, e))?;
        if !range.contains(&rec.index) {
            return Err(corrupt(n, format!("job {} is outside the file's range {}..{}", rec.index, range.start, range.end)));
        }
        let r = rec.result().map_err(|e| corrupt(n, e))?;
        if runs.insert(rec.index, r).is_some() {
            return Err(corrupt(n, format!("job {} is recorded twice", rec.index)));
        }
        at.insert(rec.index, n);
    }
    Ok(Journaled { path: path.to_path_buf(), header, runs, complete_len: complete as u64, torn: complete < text.len(), lines: at })
}

/// Reads the `runs.jsonl` at `path` ([`read_text`]), refusing lines over [`MAX_LINE`].
pub fn read_file(path: &Path) -> Result<Journaled, RecordError> {
    let text = std::fs::read(path).map_err(|source| RecordError::Unreadable { path: path.to_path_buf(), source })?;
    if let Some((n, _)) = text.split(|&b| b == b'\n').enumerate().find(|(_, l)| l.len() > MAX_LINE) {
        return Err(RecordError::Corrupt { path: path.to_path_buf(), line: n + 1, reason: format!("a line longer than {MAX_LINE} bytes") });
    }
    read_text(&text, path)
}

impl Journaled {
    /// Checks that the file is of the runs `expected` describes: the same scenario and
    /// program version (the fingerprint) and the same shard.
    pub fn check_same(&self, expected: &Header) -> Result<(), RecordError> {
        let foreign = |what: String| Err(RecordError::Foreign { path: self.path.clone(), what });
        let h = &self.header;
        if h.version != expected.version {
            return foreign(format!("selftrig {} (this is {}): run them again with this version", h.version, expected.version));
        }
        if h.fingerprint != expected.fingerprint && h.source == expected.source && h.files != expected.files {
            let names: std::collections::BTreeSet<&str> =
                h.files.keys().chain(expected.files.keys()).filter(|n| h.files.get(*n) != expected.files.get(*n)).map(String::as_str).collect();
            let names: Vec<&str> = names.into_iter().collect();
            return foreign(format!("the same scenario text with other contents of the files it reads ({}): they were edited since", names.join(", ")));
        }
        if h.fingerprint != expected.fingerprint {
            return foreign(format!(
                "another scenario (`{}`, fingerprint {}, not {})",
                h.scenario,
                &h.fingerprint[..h.fingerprint.len().min(12)],
                &expected.fingerprint[..12]
            ));
        }
        if h.shard != expected.shard || h.range != expected.range {
            let of = |s: Option<Shard>| s.map_or("the whole batch".to_string(), |s| format!("shard {s}"));
            return foreign(format!("{} (jobs {}..{}), not {}", of(h.shard), h.range[0], h.range[1], of(expected.shard)));
        }
        Ok(())
    }
}

impl Journaled {
    /// Checks that every run is the job it claims to be in `problem` (the batch the header
    /// describes): its `x0` is, bit for bit, the initial condition of its job index (which
    /// also fixes its strategy and sweep case).
    pub fn check_jobs(&self, problem: &Problem) -> Result<(), RecordError> {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for (&index, r) in &self.runs {
            let line = self.lines.get(&index).copied().unwrap_or(0);
            if index >= problem.jobs() {
                let reason = format!("job {index} is outside the scenario's batch of {} jobs", problem.jobs());
                return Err(RecordError::Corrupt { path: self.path.clone(), line, reason });
            }
            let job = Job::of(problem, index);
            let want = &problem.initial_conditions[job.run];
            if bits(&r.x0) != bits(want) {
                let reason = format!(
                    "job {index} (strategy `{}`, case {}, initial condition {}) has x0 = {:?}, not the scenario's {:?}",
                    problem.strategies[job.strategy].name, job.case, job.run, r.x0, want
                );
                return Err(RecordError::Corrupt { path: self.path.clone(), line, reason });
            }
        }
        Ok(())
    }
}

/// Writes `runs.jsonl` line by line, from worker threads.
#[derive(Debug)]
pub struct Journal {
    path: PathBuf,
    file: Arc<Mutex<std::fs::File>>,
    written: AtomicUsize,
}

impl Journal {
    /// Creates (or replaces) the file at `path` with the header line.
    ///
    /// The header is written beside it (`.selftrig-partial-PID-journal`) and the file renamed
    /// into place, so that `path` never holds a torn header.
    pub fn create(path: &Path, header: &Header) -> std::io::Result<Journal> {
        let tmp = path.with_file_name(format!(".selftrig-partial-{}-journal", std::process::id()));
        let made = std::fs::File::create(&tmp).and_then(|mut file| {
            super::fault::write(&mut file, header_line(header).as_bytes())?;
            std::fs::rename(&tmp, path)?;
            Ok(file)
        });
        let file = made.inspect_err(|_| drop(std::fs::remove_file(&tmp)))?;
        Ok(Journal { path: path.to_path_buf(), file: Arc::new(Mutex::new(file)), written: AtomicUsize::new(0) })
    }

    /// Opens the file read as `j` to append to it, cutting an incomplete last line.
    pub fn reopen(j: &Journaled) -> std::io::Result<Journal> {
        let file = std::fs::OpenOptions::new().append(true).open(&j.path)?;
        file.set_len(j.complete_len)?;
        Ok(Journal { path: j.path.clone(), file: Arc::new(Mutex::new(file)), written: AtomicUsize::new(0) })
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Appends the line of job `index`'s run, in one write.
    pub fn record(&self, index: usize, r: &RunResult) -> std::io::Result<()> {
        let line = record_line(index, r);
        let mut f = self.file.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        super::fault::write(&mut *f, line.as_bytes())?;
        self.written.fetch_add(1, Ordering::Relaxed);
        Ok(())
    }

    /// Runs recorded by this journal (not counting those of the file it reopened).
    pub fn written(&self) -> usize {
        self.written.load(Ordering::Relaxed)
    }

    /// The lock every line is written under: a process that must exit at once takes it
    /// first (waiting for the line being written), so that it leaves no torn line.
    pub fn write_lock(&self) -> Arc<Mutex<std::fs::File>> {
        Arc::clone(&self.file)
    }
}

/// The text of a finished `runs.jsonl` of runs `runs` (job index and run, any order): the
/// header, then the runs in job order.
pub fn journal_text(header: &Header, runs: &BTreeMap<usize, RunResult>) -> String {
    let mut s = header_line(header);
    for (i, r) in runs {
        s += &record_line(*i, r);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::seeded::SplitMix64;

    fn result(values: &[f64], status: Status) -> RunResult {
        RunResult {
            x0: values.to_vec(),
            cost: values[0],
            updates: 7,
            mean_interval: Some(values[1]),
            min_interval: None,
            max_interval: Some(values[2]),
            max_deviation: values[3],
            final_state: values.iter().rev().copied().collect(),
            t_end: values[4],
            status,
            max_deviation_t: values[5],
            rule_check: Some(RuleCheck { ratio: values[6], excess: values[7], t: values[0] }),
            evaluations: u64::MAX,
            fallback_updates: values[0].to_bits() % 3,
            packets_sent: values[1].to_bits() % 5,
            packets_lost: values[1].to_bits() % 2,
            packets_stale: values[2].to_bits() % 2,
            max_delay: match values[1].to_bits() % 5 {
                0 => 0.0,
                _ => values[3].abs(),
            },
            eta: values[4].to_bits().is_multiple_of(2).then_some(values[5]),
        }
    }

    /// Every bit pattern class reads back to the same bits: random doubles over the whole
    /// exponent range, subnormals, signed zeros, extremes, infinities (NaN as NaN).
    #[test]
    fn records_read_back_bit_for_bit() {
        let mut rng = SplitMix64(42);
        let mut specials = vec![0.0, -0.0, 5e-324, -5e-324, f64::MIN_POSITIVE, f64::MAX, f64::MIN, 1.0 / 3.0, 0.1, 1e-310, f64::EPSILON];
        specials.extend((0..2000).map(|_| f64::from_bits(rng.next_u64())).filter(|v| v.is_finite()));
        for chunk in specials.chunks(8).filter(|c| c.len() == 8) {
            let r = result(chunk, Status::Zeno { t: chunk[2], reason: "intervals below the floor, \"quoted\"\n".into() });
            let line = record_line(3, &r);
            assert!(line.ends_with('\n') && !line[..line.len() - 1].contains('\n'));
            let back = parse_record(line.trim_end().as_bytes()).unwrap();
            let b = back.result().unwrap();
            let bits = |v: &RunResult| (v.x0.iter().chain(&v.final_state).map(|x| x.to_bits()).collect::<Vec<_>>(), v.cost.to_bits(), v.t_end.to_bits());
            assert_eq!(bits(&b), bits(&r), "{line}");
            assert_eq!(b.status, r.status);
            assert_eq!((b.evaluations, b.mean_interval.map(f64::to_bits), b.min_interval), (u64::MAX, r.mean_interval.map(f64::to_bits), None));
            assert_eq!(b.fallback_updates, r.fallback_updates);
            assert_eq!(line.contains("fallback_updates"), r.fallback_updates > 0, "written only when not 0: {line}");
            assert_eq!((b.packets_sent, b.packets_lost, b.packets_stale), (r.packets_sent, r.packets_lost, r.packets_stale));
            assert_eq!(b.max_delay.to_bits(), r.max_delay.to_bits(), "{line}");
            assert_eq!(line.contains("max_delay"), r.packets_sent > 0, "written only on a network: {line}");
            assert_eq!(b.eta.map(f64::to_bits), r.eta.map(f64::to_bits), "{line}");
            assert_eq!(line.contains("\"eta\""), r.eta.is_some(), "written only for a dynamic strategy: {line}");
        }
        let odd = result(&[f64::INFINITY, f64::NEG_INFINITY, f64::NAN, 1.0, 2.0, 3.0, 4.0, 5.0], Status::Diverged { t: 1.5, reason: None });
        let back = parse_record(record_line(0, &odd).trim_end().as_bytes()).unwrap();
        let b = back.result().unwrap();
        assert_eq!((b.cost, b.mean_interval, b.max_interval.map(f64::is_nan)), (f64::INFINITY, Some(f64::NEG_INFINITY), Some(true)));
        assert_eq!(b.status, Status::Diverged { t: 1.5, reason: None });
    }

    fn header(range: Range<usize>) -> Header {
        Header {
            format: FORMAT.into(),
            version: "0.1.0".into(),
            fingerprint: "ab".repeat(32),
            scenario: "s".into(),
            jobs: 10,
            shard: None,
            range: [range.start, range.end],
            source: "name = \"s\"\n".into(),
            files: BTreeMap::new(),
        }
    }

    /// A torn last line is dropped (its length known, so that appending cuts it); a bad line
    /// anywhere else, a record outside the range or twice, and a missing header are refused
    /// with the line number.
    #[test]
    fn reading_drops_a_torn_tail_and_refuses_the_rest() {
        let path = Path::new("runs.jsonl");
        let r = result(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0], Status::Ok);
        let good = header_line(&header(0..4)) + &record_line(2, &r) + &record_line(0, &r);
        let j = read_text(good.as_bytes(), path).unwrap();
        assert_eq!((j.runs.keys().copied().collect::<Vec<_>>(), j.torn, j.complete_len), (vec![0, 2], false, good.len() as u64));
        let torn = good.clone() + &record_line(1, &r)[..40];
        let j = read_text(torn.as_bytes(), path).unwrap();
        assert_eq!((j.runs.len(), j.torn, j.complete_len), (2, true, good.len() as u64));
        let line_of = |text: String| match read_text(text.as_bytes(), path) {
            Err(RecordError::Corrupt { line, reason, .. }) => (line, reason),
            other => panic!("{other:?}"),
        };
        assert_eq!(line_of(header_line(&header(0..4)) + "{\"index\": 1}\n" + &record_line(0, &r)).0, 2);
        assert!(line_of(good.clone() + &record_line(2, &r)).1.contains("twice"));
        assert!(line_of(good.clone() + &record_line(4, &r)).1.contains("outside"));
        assert_eq!(line_of(record_line(0, &r)).0, 1);
        assert!(matches!(read_text(b"", path), Err(RecordError::Empty { .. })));
        assert!(matches!(read_text(b"{\"format\"", path), Err(RecordError::Empty { .. })));
    }

    /// A record whose bytes were changed (a number edited, one bit flipped, the checksum
    /// removed) is refused at its line; the line as written reads back.
    #[test]
    fn an_edited_record_is_refused_at_its_line() {
        let path = Path::new("runs.jsonl");
        let r = result(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0], Status::Ok);
        let head = header_line(&header(0..4));
        let line = record_line(1, &r);
        assert!(read_text((head.clone() + &line).as_bytes(), path).is_ok());
        let edited = line.replacen("\"cost\":1.0", "\"cost\":100.0", 1);
        assert_ne!(edited, line);
        let mut flipped = line.clone().into_bytes();
        flipped[20] ^= 1;
        let bare = serde_json::to_string(&Record::new(1, &r)).unwrap() + "\n";
        for bad in [edited.into_bytes(), flipped, bare.into_bytes()] {
            let text = [head.as_bytes(), &bad].concat();
            match read_text(&text, path) {
                Err(RecordError::Corrupt { line: 2, .. }) => {}
                other => panic!("{other:?}"),
            }
        }
    }

    #[test]
    fn another_scenario_version_or_shard_is_foreign() {
        let j = read_text(header_line(&header(0..10)).as_bytes(), Path::new("d/runs.jsonl")).unwrap();
        assert!(j.check_same(&header(0..10)).is_ok());
        let mut other = header(0..10);
        other.fingerprint = "cd".repeat(32);
        assert!(j.check_same(&other).unwrap_err().to_string().contains("another scenario"));
        let mut other = header(0..10);
        other.version = "9.9.9".into();
        assert!(j.check_same(&other).unwrap_err().to_string().contains("selftrig 0.1.0 (this is 9.9.9)"));
        let mut other = header(0..5);
        other.shard = Some(Shard { index: 1, count: 2 });
        assert!(j.check_same(&other).unwrap_err().to_string().contains("not shard 1/2"));
    }
}
