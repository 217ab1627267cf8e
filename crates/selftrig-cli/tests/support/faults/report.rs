//! What a sequence did and found, and the tally of a campaign: faults injected by kind,
//! outcomes by kind, and every violation with its reproducer (the scenario, its table and
//! the operations, with what each did).

use super::invariants::said;
use super::process::{Exit, Finished};
use super::scenario::Scenario;
use std::collections::BTreeMap;
use std::fmt::Write;

/// One operation of a sequence as it went.
#[derive(Debug, Clone, Default)]
pub struct Step {
    /// The command line(s) or the edit, relative to the sequence's directory.
    pub what: String,
    /// The fault it injects (`unavailable` when its hook is absent).
    pub fault: String,
    pub outcomes: Vec<String>,
    pub violations: Vec<String>,
}

impl Step {
    pub fn new(what: String, fault: impl Into<String>) -> Step {
        Step { what, fault: fault.into(), ..Step::default() }
    }

    /// Records a check's failure as a violation.
    pub fn check(&mut self, r: Result<(), String>) {
        if let Err(e) = r {
            self.violations.push(e);
        }
    }
}

/// A sequence: its seed, scenario and steps.
#[derive(Debug, Clone)]
pub struct SequenceReport {
    pub seed: u64,
    pub scenario: Scenario,
    pub steps: Vec<Step>,
}

impl SequenceReport {
    pub fn violations(&self) -> usize {
        self.steps.iter().map(|s| s.violations.len()).sum()
    }

    /// The scenario and every step, the violations marked.
    pub fn reproducer(&self) -> String {
        let mut s = format!("sequence seed {:#018x}\n{}operations (paths relative to the sequence's directory):\n", self.seed, self.scenario.describe());
        for (i, st) in self.steps.iter().enumerate() {
            let _ = writeln!(s, "{:3}. [{}] {}\n     -> {}", i + 1, st.fault, st.what, st.outcomes.join("; "));
            for v in &st.violations {
                let _ = writeln!(s, "     VIOLATION: {v}");
            }
        }
        s
    }
}

/// The kind of an outcome, from how the command ended and what it said.
pub fn outcome(f: &Finished) -> String {
    match f.exit {
        Exit::Code(0) => "success".into(),
        Exit::Code(1) => match cause(&f.stderr) {
            "other" => format!("refused: {}", brief(&f.stderr)),
            c => format!("refused: {c}"),
        },
        Exit::Code(130) => "exit 130 (SIGINT)".into(),
        Exit::Code(143) => "exit 143 (SIGTERM)".into(),
        Exit::Code(c) => format!("exit {c}: {}", said(f)),
        Exit::Signal(9) => "killed by SIGKILL".into(),
        Exit::Signal(s) => format!("died of signal {s} (before its handler)"),
        Exit::Hung => "hung".into(),
    }
}

/// The cause a refusal names, as a short kind.
fn cause(stderr: &str) -> &'static str {
    const KINDS: [(&str, &str); 11] = [
        ("No space left on device", "disk full"),
        ("is being written by", "directory being written"),
        ("runs.jsonl:", "a record line"),
        ("table", "the region table"),
        ("another scenario", "another scenario"),
        ("fingerprint", "fingerprint"),
        ("another batch", "another batch"),
        ("incomplete", "incomplete shard"),
        ("missing", "missing shard"),
        ("--resume", "needs --resume"),
        ("--force", "needs --force"),
    ];
    KINDS.iter().find(|(k, _)| stderr.contains(k)).map_or("other", |(_, v)| v)
}

/// The first line of `stderr`, each path cut to its file name.
fn brief(stderr: &str) -> String {
    let line = stderr.lines().next().unwrap_or("");
    let words: Vec<&str> = line.split(' ').map(|w| if w.contains('/') { w.rsplit('/').next().unwrap_or(w) } else { w }).collect();
    words.join(" ").chars().take(120).collect()
}

/// A campaign's tally.
#[derive(Debug, Default)]
pub struct Tally {
    pub sequences: usize,
    pub faults: BTreeMap<String, usize>,
    pub outcomes: BTreeMap<String, usize>,
    /// The sequences with a violation.
    pub failed: Vec<SequenceReport>,
}

impl Tally {
    pub fn add(&mut self, r: SequenceReport) {
        self.sequences += 1;
        for st in &r.steps {
            *self.faults.entry(st.fault.clone()).or_default() += 1;
            for o in &st.outcomes {
                *self.outcomes.entry(o.clone()).or_default() += 1;
            }
        }
        if r.violations() > 0 {
            self.failed.push(r);
        }
    }

    /// The violations by message, with how many sequences showed each.
    pub fn violation_kinds(&self) -> BTreeMap<String, usize> {
        let mut m = BTreeMap::new();
        for r in &self.failed {
            for st in &r.steps {
                for v in &st.violations {
                    *m.entry(format!("[{}] {}", st.fault, generic(v))).or_default() += 1;
                }
            }
        }
        m
    }

    /// The summary: counts, then each kind of violation with the first reproducer showing it.
    pub fn summary(&self) -> String {
        let mut s = format!("{} sequences, {} with violations\n\nfaults injected:\n", self.sequences, self.failed.len());
        for (k, n) in &self.faults {
            let _ = writeln!(s, "  {n:6}  {k}");
        }
        s += "\noutcomes:\n";
        for (k, n) in &self.outcomes {
            let _ = writeln!(s, "  {n:6}  {k}");
        }
        s += "\nviolations by kind:\n";
        for (k, n) in self.violation_kinds() {
            let _ = writeln!(s, "  {n:6}  {k}");
        }
        s
    }

    /// The reproducers of the first sequence of each kind of violation.
    pub fn reproducers(&self) -> String {
        let mut seen = std::collections::BTreeSet::new();
        let mut s = String::new();
        for r in &self.failed {
            let kinds: Vec<String> = r.steps.iter().flat_map(|st| st.violations.iter().map(move |v| format!("[{}] {}", st.fault, generic(v)))).collect();
            if kinds.iter().any(|k| seen.insert(k.clone())) {
                let _ = writeln!(s, "==== reproducer ====\n{}", r.reproducer());
            }
        }
        s
    }
}

/// A violation's message with its numbers and paths taken out, to group like with like.
fn generic(v: &str) -> String {
    let head: String = v.split(": ").take(2).collect::<Vec<_>>().join(": ");
    let mut out = String::new();
    let mut last_digit = false;
    for c in head.chars().take(140) {
        if c.is_ascii_digit() {
            if !last_digit {
                out.push('N');
            }
            last_digit = true;
        } else {
            out.push(c);
            last_digit = false;
        }
    }
    out
}
