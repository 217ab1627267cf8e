//! Small scenarios to break: one state, `x' = a x + u` under `u = -K x`, two strategies
//! (one of them a `region-table` on a table file, sometimes), a few initial conditions and
//! sometimes a `[sweep]` of `a`, over a short horizon: a full run takes a fraction of a second,
//! long enough for a signal to land in the middle of it.

use super::rng::Rng;
use std::path::Path;

/// The scenario file's name in a sequence's directory.
pub const FILE: &str = "scenario.toml";
/// The region table's file name, next to the scenario.
pub const TABLE: &str = "table.json";

/// A generated scenario: its text, its region table (if a strategy reads one) and how many
/// shards the sequence cuts it into (1: the whole batch in one directory).
#[derive(Debug, Clone)]
pub struct Scenario {
    pub text: String,
    pub table: Option<String>,
    pub shards: usize,
    pub jobs: usize,
    /// The controller's gain `K`, which an edit of the scenario changes.
    gain: f64,
    /// The table's `tau_lo` values, the middle one of which an edit of the table changes.
    taus: Vec<f64>,
}

impl Scenario {
    /// Writes the scenario (and its table) into `dir`.
    pub fn write(&self, dir: &Path) {
        std::fs::write(dir.join(FILE), &self.text).unwrap();
        if let Some(t) = &self.table {
            std::fs::write(dir.join(TABLE), t).unwrap();
        }
    }

    /// The scenario with another controller gain: another batch.
    pub fn with_other_gain(&self) -> Scenario {
        let gain = self.gain + 0.5;
        let text = self.text.replacen(&law(self.gain), &law(gain), 1);
        assert_ne!(text, self.text, "the law is in the text");
        Scenario { text, gain, ..self.clone() }
    }

    /// The scenario with the middle box of its table given another `tau_lo` (`None` without
    /// a table).
    pub fn with_other_table(&self) -> Option<Scenario> {
        self.table.as_ref()?;
        let mut taus = self.taus.clone();
        taus[1] *= 1.5;
        Some(Scenario { table: Some(table_text(&taus)), taus, ..self.clone() })
    }

    /// The reproducer's text: the scenario and its table.
    pub fn describe(&self) -> String {
        let mut s = format!("--- {FILE} (shards: {}, {} jobs) ---\n{}", self.shards, self.jobs, self.text);
        if let Some(t) = &self.table {
            s += &format!("--- {TABLE} ---\n{t}\n");
        }
        s
    }
}

fn law(gain: f64) -> String {
    format!("law = [\"-{gain:?}*x\"]")
}

/// A random small scenario.
pub fn generate(rng: &mut Rng) -> Scenario {
    let with_table = rng.chance(0.4);
    let taus: Vec<f64> = (0..3).map(|_| rng.pick(&[2e-4, 3e-4, 4e-4])).collect();
    let gain = rng.pick(&[2.5, 3.0, 4.0]);
    let horizon = rng.pick(&[6.0, 10.0, 14.0]);
    let ics = rng.range(2, 5);
    let (sweep, cases) = rng.pick(&[("", 1), ("[sweep]\na = [0.8, 1.2]\n", 2), ("[sweep]\na = { from = 0.6, to = 1.4, count = 3 }\n", 3)]);
    let strategies = strategies(rng, with_table);
    let text = format!(
        "name = \"fault-{:04x}\"\n[model]\nstates = [\"x\"]\ninputs = [\"u\"]\ndynamics = [\"a*x + u\"]\n\
         [model.parameters.a]\nnominal = 1.0\nactual = 1.0\nrange = [0.5, 2.0]\n\
         [controller]\n{}\n[simulation]\nhorizon = {horizon:?}\nrtol = 1e-8\natol = 1e-10\n\
         [initial_conditions]\nsphere = {{ radius = 1.0, count = {ics} }}\n{sweep}{strategies}",
        rng.below(1 << 16),
        law(gain)
    );
    let shards = rng.pick(&[1, 1, 2, 3]);
    Scenario { text, table: with_table.then(|| table_text(&taus)), shards, jobs: 2 * cases * ics, gain, taus }
}

/// Two `[[strategy]]` blocks: the table's and another, or two others.
fn strategies(rng: &mut Rng, with_table: bool) -> String {
    let pool = [
        format!("[[strategy]]\nname = \"periodic\"\nkind = \"periodic\"\nperiod = {:?}\n", rng.pick(&[1e-4, 2e-4])),
        format!("[[strategy]]\nname = \"relative\"\nkind = \"event\"\nrule = \"relative\"\nc = {:?}\n", rng.pick(&[0.005, 0.01])),
        format!("[[strategy]]\nname = \"lebesgue\"\nkind = \"event\"\nrule = \"lebesgue\"\ndelta = {:?}\n", rng.pick(&[1e-4, 2e-4])),
    ];
    let first = rng.below(3) as usize;
    let second = (first + 1 + rng.below(2) as usize) % 3;
    if with_table {
        format!("[[strategy]]\nname = \"table\"\nkind = \"region-table\"\ntable = \"{TABLE}\"\nfallback = 0.0002\n{}", pool[first])
    } else {
        format!("{}{}", pool[first], pool[second])
    }
}

/// A region table of three boxes covering `[-2, 2]`, as `certify --timing --out` writes.
fn table_text(taus: &[f64]) -> String {
    let bounds = [(-2.0, -0.25), (-0.25, 0.25), (0.25, 2.0)];
    let boxes: Vec<String> =
        bounds.iter().zip(taus).map(|((lo, hi), tau)| format!("{{\"lower\": [{lo:?}], \"upper\": [{hi:?}], \"tau_lo\": {tau:?}, \"tau_hi\": null}}")).collect();
    format!("{{\"rule\": \"\", \"regions\": [{}]}}", boxes.join(", "))
}
