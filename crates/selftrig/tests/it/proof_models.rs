//! The table of `docs/src/explanation/proofs.md` against the code: every key of the scenario format, every
//! strategy kind and every function has its row, and for every row a scenario with the
//! feature goes through `certify` and `certify --timing`; the outcome must be the one the
//! table writes (`modelled`, `refused`, `n/a`).

use std::collections::BTreeMap;

use selftrig::certify::timing::{timing_table, TimingOptions};
use selftrig::certify::{certify, CertifyOptions, Claim};
use selftrig::scenario::StrategyKind;
use selftrig_expr::Func;

/// One row: the key cell and the cells by column name.
struct Row {
    key: String,
    cells: BTreeMap<String, String>,
}

/// The tables of `docs/src/explanation/proofs.md`, each a list of rows.
fn tables() -> Vec<Vec<Row>> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/src/explanation/proofs.md");
    let text = std::fs::read_to_string(path).unwrap();
    let split = |l: &str| -> Vec<String> { l.trim().trim_matches('|').split(" | ").map(|c| c.trim().to_string()).collect() };
    let mut out = Vec::new();
    let lines: Vec<&str> = text.lines().collect();
    for block in lines.split(|l| !l.starts_with('|')).filter(|b| !b.is_empty()) {
        let header = split(block[0]);
        assert_eq!(&header[..2], ["feature", "key"], "a table's first columns");
        let rows = block[2..]
            .iter()
            .map(|l| {
                let cells = split(l);
                assert_eq!(cells.len(), header.len(), "a row with {} cells: {l}", cells.len());
                Row { key: cells[1].clone(), cells: header.iter().cloned().zip(cells).skip(2).collect() }
            })
            .collect();
        out.push(rows);
    }
    out
}

/// The table of `certify` and `certify --timing`.
fn table() -> Vec<Row> {
    tables().into_iter().find(|t| t[0].cells.contains_key("certify")).expect("the certify table")
}

/// The names in backticks of a cell.
fn ticked(cell: &str) -> Vec<String> {
    cell.split('`').skip(1).step_by(2).map(str::to_string).collect()
}

#[test]
fn every_feature_has_its_row() {
    let all = tables();
    assert_eq!(all.len(), 2, "the certify table and the design table");
    for t in all {
        every_key_in(&t);
    }
}

fn every_key_in(table: &[Row]) {
    let keys: Vec<String> = table.iter().flat_map(|r| ticked(&r.key)).flat_map(|k| k.split(", ").map(str::to_string).collect::<Vec<_>>()).collect();
    let has = |k: &str| keys.iter().any(|x| x == k);
    let source = |file: &str| std::fs::read_to_string(format!("{}/src/scenario/{file}", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let raw = source("raw.rs");
    for (section, prefix) in [("RawNetwork", "network."), ("RawParameter", "model.parameters.*."), ("RawDisturbance", "disturbances.*.")] {
        for field in struct_fields(&raw, section) {
            assert!(has(&format!("{prefix}{field}")), "no row for `{prefix}{field}`");
        }
    }
    assert!(has("[sweep]"), "no row for `[sweep]`");
    for kind in StrategyKind::ALL {
        assert!(has(&format!("kind = \"{}\"", kind.name())), "no row for the strategy kind {}", kind.name());
    }
    for f in Func::ALL {
        assert!(keys.iter().any(|k| k == f.name()), "no row for the function {}", f.name());
    }
}

/// The field names of `struct <name>` in the source `src`.
fn struct_fields(src: &str, name: &str) -> Vec<String> {
    let start = src.find(&format!("struct {name} {{")).unwrap_or_else(|| panic!("struct {name}"));
    let body = &src[start..start + src[start..].find("\n}").unwrap()];
    body.lines().filter_map(|l| l.trim().strip_prefix("pub(super) ")?.split(':').next().map(str::to_string)).collect()
}

#[test]
fn every_cell_of_certify_and_timing_is_what_the_code_does() {
    let mut wrong = Vec::new();
    for row in table() {
        let Some(text) = scenario_of(&row.key) else { panic!("no scenario for the row {}", row.key) };
        let problem = selftrig::scenario::from_str(&text, "walk.toml").unwrap_or_else(|e| panic!("{}: {e}", row.key));
        let certify_cell = &row.cells["certify"];
        wrong.extend(mismatch(&row.key, "certify", certify_cell, certify_outcome(&problem, feature_word(&row.key))));
        let timing_cell = &row.cells["certify --timing"];
        wrong.extend(mismatch(&row.key, "certify --timing", timing_cell, timing_outcome(&problem)));
    }
    assert!(wrong.is_empty(), "cells the code contradicts:\n{}", wrong.join("\n"));
}

/// What a command did: modelled (ran and covered the feature), or refused with the message.
#[derive(Debug)]
enum Outcome {
    Modelled,
    Refused(String),
}

/// Why the cell is not what the command did, if it is not.
fn mismatch(key: &str, column: &str, cell: &str, got: Outcome) -> Option<String> {
    let word = cell.split(':').next().unwrap();
    match (word, &got) {
        ("modelled" | "n/a", Outcome::Modelled) => None,
        ("refused", Outcome::Refused(message)) => {
            let named = ticked(cell).iter().any(|k| message.contains(k.as_str())) || ticked(key).iter().any(|k| message.contains(k.as_str()));
            (!named).then(|| format!("{key}, {column}: the refusal does not name the feature ({:?}): {message}", ticked(cell)))
        }
        _ => Some(format!("{key}, {column}: the table says `{cell}`, the code gives {got:?}")),
    }
}

/// The word the certificate's model must contain for a network key.
fn feature_word(key: &str) -> Option<&'static str> {
    let k = ticked(key).into_iter().next()?;
    Some(match k.as_str() {
        "network.delay" => "delays up to",
        "network.dropout" => "consecutive losses",
        "network.quantization" => "quantizer",
        "network.sampler" => "the sampler at the controller",
        "network.timeout" => "timeout",
        "network.initial_input" => "initial input",
        _ => return None,
    })
}

fn certify_outcome(p: &selftrig::scenario::Problem, word: Option<&str>) -> Outcome {
    let o = CertifyOptions { max_boxes: 200, threads: Some(1), ..CertifyOptions::new(1.0) };
    match certify(p, &o) {
        Err(e) => Outcome::Refused(e.to_string()),
        Ok(r) if !r.skipped.is_empty() => Outcome::Refused(r.skipped[0].reason.clone()),
        Ok(r) => {
            let s = &r.strategies[0];
            if let Some(w) = word {
                assert!(s.model.contains(w), "the certificate's model must name the feature ({w}): {}", s.model);
            }
            Outcome::Modelled
        }
    }
}

fn timing_outcome(p: &selftrig::scenario::Problem) -> Outcome {
    let o = TimingOptions { depth: 2, cap: 0.5, order: 4, ..TimingOptions::new(1.0) };
    match timing_table(p, Claim::Deviation { limit: 0.2 }, &o) {
        Err(selftrig::certify::timing::TimingError::NothingProved { .. }) | Ok(_) => Outcome::Modelled,
        Err(e) => Outcome::Refused(e.to_string()),
    }
}

/// A scalar loop with the feature of the row `key` (its first name in backticks).
fn scenario_of(key: &str) -> Option<String> {
    let k = ticked(key).into_iter().next()?;
    let mut s = Parts::default();
    match k.as_str() {
        "model.parameters.*.range" | "model.parameters.*.actual" | "model.parameters.*.nominal" => s.parameter(""),
        "model.parameters.*.time_varying" => s.parameter("time_varying = true\n"),
        "[sweep]" => {
            s.parameter("");
            s.extra += "[sweep]\na = [0.1, 0.6]\n";
        }
        "disturbances.*.bound" => s.disturbance(""),
        "disturbances.*.profile" => s.disturbance("profile = [{ from = 0.1, to = 0.2, value = 0.01 }]\n"),
        "network.delay" => s.extra += "[network]\ndelay = { min = 0.0, max = 0.001 }\n",
        "network.dropout" => s.extra += "[network]\ndelay = 0.001\ndropout = { p = 0.1, max_consecutive = 1 }\n",
        "network.quantization" => s.extra += "[network]\nquantization = { step = 0.001 }\n",
        "network.sampler" => s.extra += "[network]\ndelay = 0.001\nsampler = \"controller\"\n",
        "network.timeout" => s.extra += "[network]\ndelay = 0.001\nsampler = \"controller\"\ntimeout = 0.05\ndropout = { max_consecutive = 1 }\n",
        "network.initial_input" => s.extra += "[network]\ndelay = 0.001\ninitial_input = [0.5]\n",
        "network.seed" => s.extra += "[network]\ndelay = { min = 0.0, max = 0.001 }\nseed = 3\n",
        kind if kind.starts_with("kind = ") => s.strategy = strategy_of(kind)?,
        // The quadratic form of the relative rule |x_k - x|^2 - 0.01 |x|^2 over z = [x; x_k].
        "rule = \"quadratic\"" => s.strategy = "kind = \"event\"\nrule = \"quadratic\"\nQ = [[0.99, -1.0], [-1.0, 1.0]]\n".into(),
        _ => s.f = function_term(&k)?,
    }
    Some(s.text())
}

/// The parts of the walked scenario.
struct Parts {
    f: String,
    decls: String,
    sections: String,
    strategy: String,
    extra: String,
}

impl Default for Parts {
    fn default() -> Self {
        Parts {
            f: "x + u".into(),
            decls: String::new(),
            sections: String::new(),
            strategy: "kind = \"homogeneous\"\ntau_star = 0.01\nalpha = 0.0\nrule = \"lebesgue\"\ndelta = 0.2\n".into(),
            extra: String::new(),
        }
    }
}

impl Parts {
    fn parameter(&mut self, more: &str) {
        self.f = "a*x + u".into();
        self.sections += &format!("[model.parameters.a]\nnominal = 0.3\nactual = 0.5\nrange = [0.0, 0.5]\n{more}");
    }

    fn disturbance(&mut self, more: &str) {
        self.f = "x + u + w".into();
        self.decls += "disturbances = [\"w\"]\n";
        self.extra += &format!("[disturbances.w]\nbound = 0.01\n{more}");
    }

    fn text(&self) -> String {
        format!(
            "name = \"walk\"\n[model]\nstates = [\"x\"]\ninputs = [\"u\"]\n{}dynamics = [\"{}\"]\n{}[controller]\nlaw = [\"-2*x\"]\n\
             [simulation]\nhorizon = 0.5\n[initial_conditions]\npoints = [[0.5]]\n[[strategy]]\nname = \"s\"\n{}{}",
            self.decls, self.f, self.sections, self.strategy, self.extra
        )
    }
}

/// A strategy of the kind written `kind = "..."`.
fn strategy_of(kind: &str) -> Option<String> {
    let name = kind.trim_start_matches("kind = ").trim_matches('"');
    let body = match name {
        "continuous" => "",
        "periodic" => "period = 0.01\n",
        "event" => "rule = \"lebesgue\"\ndelta = 0.2\n",
        "petc" => "period = 0.01\nheartbeat = 10\nrule = \"lebesgue\"\ndelta = 0.2\n",
        "dynamic" => "g = \"0.04*x^2 - (x_k - x)^2\"\nlambda = 1.0\ntheta = 2.0\n",
        "robust" => "nu = [0.3, 5.0, 4.0, 0.1]\nL = 3.0\ndelta = 0.5\n",
        "lebesgue-stc" => "L = 3.0\nM1 = 1.5\nM2 = 0.0\ndelta = 0.5\n",
        "model-prediction" => "rule = \"lebesgue\"\ndelta = 0.2\nmax_interval = 0.5\n",
        "homogeneous" => "tau_star = 0.01\nalpha = 0.0\nrule = \"lebesgue\"\ndelta = 0.2\n",
        "iss-gronwall" => "L = 3.0\nc = 0.1\nW = 1.0\n",
        "isochronous" => "rule = \"relative\"\nc = 0.1\np = 3\n",
        "region-table" => "regions = [{ lower = [0.0], upper = [1.0], tau_lo = 0.01 }]\nrule = \"|x_k - x| <= 0.2\"\nfallback = \"0.001\"\n",
        _ => return None,
    };
    Some(format!("kind = \"{name}\"\n{body}"))
}

/// A dynamics with the first function named in the key cell (e.g. `sqrt`), defined on part
/// of the region at least.
fn function_term(names: &str) -> Option<String> {
    let f = names.split(", ").next()?;
    Some(match f {
        "x^c" => "u + x^1.5".into(),
        "^" => "u + x^3".into(),
        "/" => "u + x/(1 + x^2)".into(),
        "min" | "max" | "atan2" => format!("u + {f}(x, 0.1)"),
        name => format!("u + 0.1*{name}(x)"),
    })
}
