//! What a check finds and what a campaign prints: violations with their witness, findings
//! with a (shrunk) reproducer, and the tallies of each engine.

use std::collections::BTreeMap;
use std::fmt;

/// The rigorous results checked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Engine {
    /// `certify --timing`: `tau_lo`, `tau_hi` per box.
    Timing,
    /// `design`'s rigorous upper bound of `L` of Lemma 1.
    Lipschitz,
    /// `design --d-max`'s `d_max`.
    Delay,
    /// `traffic --kind timing`: the windows and the successors of each cell.
    Traffic,
}

impl Engine {
    pub fn name(self) -> &'static str {
        match self {
            Engine::Timing => "certify --timing",
            Engine::Lipschitz => "design L",
            Engine::Delay => "design --d-max d_max",
            Engine::Traffic => "traffic --kind timing",
        }
    }
}

/// A rigorous result the simulator (or a sampled quotient) contradicts.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    pub engine: Engine,
    /// Which claim, in a few words (the class findings are grouped by).
    pub class: String,
    /// The numbers: what was claimed and what was measured.
    pub detail: String,
    /// Where: the sampled state, parameters, disturbance or pair.
    pub witness: String,
    /// The witness's state (`x_k`, `x0`) the shrinker re-checks from; empty when none.
    pub point: Vec<f64>,
}

/// A violation with the scenario that shows it (shrunk when the shrinker had time).
#[derive(Debug, Clone)]
pub struct Finding {
    pub violation: Violation,
    /// The seed of the generated case.
    pub case_seed: u64,
    /// The command that shows it.
    pub command: String,
    /// The scenario file.
    pub toml: String,
    pub shrunk: bool,
}

impl Finding {
    /// The reproducer: the account as comments, then the scenario.
    pub fn text(&self) -> String {
        let v = &self.violation;
        format!(
            "# {}: {}\n# case seed {}{}\n# {}\n# witness: {}\n# {}\n{}",
            v.engine.name(),
            v.class,
            self.case_seed,
            if self.shrunk { " (shrunk)" } else { "" },
            v.detail.replace('\n', "\n# "),
            v.witness.replace('\n', "\n# "),
            self.command,
            self.toml
        )
    }
}

/// The figures of one engine.
#[derive(Debug, Clone, Default)]
pub struct Tally {
    /// Cases generated for it.
    pub cases: usize,
    /// Cases where it gave a result to check.
    pub results: usize,
    /// Refusals and skips, by reason.
    pub refused: BTreeMap<String, usize>,
    /// Claims checked (regions, bounds, designs).
    pub claims: u64,
    /// Individual checks (simulated runs, sampled quotients).
    pub checks: u64,
    /// Checks that could not be made (a run stopped early, a value not finite), by reason.
    pub skipped: u64,
    pub skips: BTreeMap<String, usize>,
    pub findings: Vec<Finding>,
    pub seconds: f64,
    /// Per claim, the worst measured value over the claimed one (`tau_lo` over the first
    /// event; a quotient over `L`; `L |x_k - x|` over `delta`): how close the checks come to
    /// the claims (1: at the edge; above 1: a violation).
    pub tightness: Vec<f64>,
    /// Near misses worth a look (a measured value above a claim, within its allowance).
    pub notes: Vec<String>,
}

impl Tally {
    pub fn refuse(&mut self, why: &str) {
        *self.refused.entry(why.to_string()).or_default() += 1;
    }

    /// A check not made, and why (its first words, numbers dropped).
    pub fn skip(&mut self, why: &str) {
        self.skipped += 1;
        *self.skips.entry(gist(why)).or_default() += 1;
    }

    pub fn add(&mut self, o: Tally) {
        self.cases += o.cases;
        self.results += o.results;
        for (k, v) in o.refused {
            *self.refused.entry(k).or_default() += v;
        }
        self.claims += o.claims;
        self.checks += o.checks;
        self.skipped += o.skipped;
        for (k, v) in o.skips {
            *self.skips.entry(k).or_default() += v;
        }
        self.findings.extend(o.findings);
        self.seconds += o.seconds;
        self.tightness.extend(o.tightness);
        self.notes.extend(o.notes);
    }
}

/// A campaign's figures.
#[derive(Debug, Clone, Default)]
pub struct Summary {
    pub seed: u64,
    pub seconds: f64,
    pub engines: BTreeMap<Engine, Tally>,
}

impl Summary {
    pub fn cases(&self) -> usize {
        self.engines.values().map(|t| t.cases).sum()
    }
    pub fn findings(&self) -> impl Iterator<Item = &Finding> {
        self.engines.values().flat_map(|t| t.findings.iter())
    }
    pub fn violations(&self) -> usize {
        self.findings().count()
    }
    /// The findings worth printing: per class the shrunk ones, else the first.
    pub fn reproducers(&self) -> Vec<&Finding> {
        let mut out: Vec<&Finding> = Vec::new();
        for x in self.findings() {
            let same = |g: &&Finding| g.violation.engine == x.violation.engine && g.violation.class == x.violation.class;
            let shown = out.iter().filter(|g| same(g)).count();
            let shrunk = self.findings().filter(same).any(|g| g.shrunk);
            if (x.shrunk || !shrunk) && shown < 2 {
                out.push(x);
            }
        }
        out
    }

    /// The classes of the violations found, with their counts.
    pub fn classes(&self) -> Vec<String> {
        let mut classes: BTreeMap<(Engine, &str), usize> = BTreeMap::new();
        for x in self.findings() {
            *classes.entry((x.violation.engine, &x.violation.class)).or_default() += 1;
        }
        classes.into_iter().map(|((e, c), k)| format!("{k} x {}: {c}", e.name())).collect()
    }

    pub fn tally(&mut self, e: Engine) -> &mut Tally {
        self.engines.entry(e).or_default()
    }
}

impl fmt::Display for Summary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "soundness of the other rigorous results, seed {}, {:.1} s: {} cases, {} violation(s)",
            self.seed,
            self.seconds,
            self.cases(),
            self.violations()
        )?;
        for (e, t) in &self.engines {
            writeln!(
                f,
                "  {:22} {:5} cases, {:5} with a result, {:7} claims, {:9} checks ({} skipped), {} violation(s), {:.1} s",
                e.name(),
                t.cases,
                t.results,
                t.claims,
                t.checks,
                t.skipped,
                t.findings.len(),
                t.seconds
            )?;
            if let Some(q) = quantiles(&t.tightness) {
                writeln!(f, "      measured/claimed per claim ({} claims): median {:.4}, 90% {:.4}, max {:.6}", t.tightness.len(), q.0, q.1, q.2)?;
            }
            for (why, k) in &t.refused {
                writeln!(f, "      {k:5} x {why}")?;
            }
            for (why, k) in &t.skips {
                writeln!(f, "      {k:5} x check skipped: {why}")?;
            }
            for n in t.notes.iter().take(3) {
                writeln!(f, "      near miss ({} in all): {n}", t.notes.len())?;
            }
        }
        for c in self.classes() {
            writeln!(f, "  VIOLATION {c}")?;
        }
        for x in self.reproducers() {
            writeln!(f, "\n{}", x.text())?;
        }
        Ok(())
    }
}

/// A message as a class: numbers and quoted text dropped, at most 60 characters.
pub fn gist(msg: &str) -> String {
    let mut out = String::new();
    let mut quoted = false;
    for c in msg.chars() {
        match c {
            '\'' | '`' => {
                quoted = !quoted;
                out.push(c);
            }
            _ if quoted => {}
            '0'..='9' | '.' | 'e' if out.ends_with('#') => {}
            '0'..='9' => out.push('#'),
            _ => out.push(c),
        }
    }
    out.chars().take(60).collect()
}

/// The median, the 90th percentile and the largest value (`None` when empty).
fn quantiles(v: &[f64]) -> Option<(f64, f64, f64)> {
    let mut v: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    let at = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
    (!v.is_empty()).then(|| (at(0.5), at(0.9), at(1.0)))
}
