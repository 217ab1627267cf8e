//! The counts of a run of the fuzzer, its summary line, and the violations as found.

use super::check::Violation;
use super::spec::Spec;

/// A violation as found: the case's seed, its scenario and the strategy.
#[derive(Debug, Clone)]
pub struct Raw {
    pub seed: u64,
    pub spec: Spec,
    pub strategy: String,
    pub violation: Violation,
}

/// Counts of a run of the fuzzer.
#[derive(Debug, Clone, Default)]
pub struct Tally {
    pub cases: usize,
    pub parse_skips: usize,
    /// Random losses without `max_consecutive`: no loss bound to certify against.
    pub network_skips: usize,
    pub certify_errors: usize,
    /// Their messages.
    pub errors: Vec<String>,
    /// Claims certify judged, and those it proved.
    pub claims: usize,
    pub proved: usize,
    /// Proofs checked by simulation.
    pub checked: usize,
    pub points: usize,
    pub runs: usize,
    pub holds: usize,
    pub closed_forms: usize,
    /// Checks given up after runs at the step cap.
    pub abandoned: usize,
    /// Runs stopped at a jump of a defined field (chattering): neither a proof nor a
    /// violation; the first few, described.
    pub inconclusive: usize,
    pub inconclusive_examples: Vec<String>,
    /// Seconds spent in certify and in the checks, and the slowest case (seconds, seed).
    pub certify_seconds: f64,
    pub check_seconds: f64,
    pub slowest: (f64, u64),
    /// The checker's own disagreements (closed form, reading of the claim).
    pub mismatches: Vec<String>,
    pub raw: Vec<Raw>,
}

impl Tally {
    pub fn add(&mut self, o: Tally) {
        self.cases += o.cases;
        self.parse_skips += o.parse_skips;
        self.network_skips += o.network_skips;
        self.certify_errors += o.certify_errors;
        self.errors.extend(o.errors);
        self.errors.truncate(MAX_EXAMPLES);
        self.claims += o.claims;
        self.proved += o.proved;
        self.checked += o.checked;
        self.points += o.points;
        self.runs += o.runs;
        self.holds += o.holds;
        self.closed_forms += o.closed_forms;
        self.abandoned += o.abandoned;
        self.inconclusive += o.inconclusive;
        self.inconclusive_examples.extend(o.inconclusive_examples);
        self.inconclusive_examples.truncate(MAX_EXAMPLES);
        self.certify_seconds += o.certify_seconds;
        self.check_seconds += o.check_seconds;
        if o.slowest.0 > self.slowest.0 {
            self.slowest = o.slowest;
        }
        self.mismatches.extend(o.mismatches);
        self.raw.extend(o.raw);
    }

    /// The summary line.
    pub fn line(&self) -> String {
        format!(
            "cases {}, parse-skips {}, network-skips {}, certify errors {}, claims judged {}, claims certified (proved) {}, \
             proofs checked {} ({} sampled x_k, {} runs, {} holds in the region, {} closed forms; {} given up at the step cap, {} runs stopped at a jump), checker mismatches {}, violations {}",
            self.cases,
            self.parse_skips,
            self.network_skips,
            self.certify_errors,
            self.claims,
            self.proved,
            self.checked,
            self.points,
            self.runs,
            self.holds,
            self.closed_forms,
            self.abandoned,
            self.inconclusive,
            self.mismatches.len(),
            self.raw.len()
        ) + &format!(
            "; {:.1} s in certify, {:.1} s in checks, slowest case {:.1} s (seed {})",
            self.certify_seconds, self.check_seconds, self.slowest.0, self.slowest.1
        )
    }
}

/// Examples (inconclusive runs, certify's refusals) described in a tally.
pub const MAX_EXAMPLES: usize = 10;
