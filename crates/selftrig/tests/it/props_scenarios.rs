//! Property tests of the scenario converter and a short simulation on mutated built-in
//! scenarios: numbers replaced by huge, tiny, negative, zero or NaN values, lines deleted or
//! duplicated, garbage inserted, expressions replaced by random deep or flat ones. No input
//! panics; every error names a key or a line; a file that converts simulates (horizon,
//! updates and tolerances capped by construction) within a time budget. The seeds include three
//! files with a `[sweep]`; the last case of a sweep is simulated. 2000 cases, a few seconds.

use proptest::prelude::*;
use std::sync::mpsc;
use std::time::Duration;

/// Mutations of a scenario's text.
#[derive(Debug, Clone)]
enum Mutation {
    Number(usize, &'static str),
    DeleteLine(usize),
    DuplicateLine(usize),
    Insert(usize, &'static str),
    Expression(usize, String),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let values = prop::sample::select(vec!["1e300", "-1", "0", "nan", "inf", "1e-300", "1000000000000", "1e9", "2", "\"x\"", "[]"]);
    let garbage = prop::sample::select(vec!["]", "[[strategy]]\n", "x = 1\n", "\"", "=", "{", "[model]\n", "kind = \"robust\"\n", "\u{0}", "θ"]);
    let expr = prop_oneof![
        Just("x1*".repeat(2100) + "x1"),
        Just(vec!["x1"; 50].join(" + ")),
        Just("(".repeat(300) + "x1" + &")".repeat(300)),
        Just("sin(".to_string()),
        Just("x1_k - x1".to_string()),
        // (`1e308*x1*x2`, a huge initial derivative, is the integrator's own case.)
        Just("1e3*x1*x2".to_string()),
        Just("r".to_string()),
    ];
    prop_oneof![
        (any::<usize>(), values).prop_map(|(i, v)| Mutation::Number(i, v)),
        any::<usize>().prop_map(Mutation::DeleteLine),
        any::<usize>().prop_map(Mutation::DuplicateLine),
        (any::<usize>(), garbage).prop_map(|(i, g)| Mutation::Insert(i, g)),
        (any::<usize>(), expr).prop_map(|(i, e)| Mutation::Expression(i, e)),
    ]
}

fn apply(text: &str, m: &Mutation) -> String {
    let lines: Vec<&str> = text.lines().collect();
    match m {
        Mutation::Number(i, v) => {
            // The i-th number literal (a run of digits, '.', 'e', '-').
            let bytes = text.as_bytes();
            let starts: Vec<usize> = (0..bytes.len())
                .filter(|&k| bytes[k].is_ascii_digit() && (k == 0 || !(bytes[k - 1].is_ascii_alphanumeric() || bytes[k - 1] == b'.' || bytes[k - 1] == b'_')))
                .collect();
            if starts.is_empty() {
                return text.to_string();
            }
            let s = starts[i % starts.len()];
            let mut e = s;
            while e < bytes.len() && (bytes[e].is_ascii_digit() || b".eE-+".contains(&bytes[e])) {
                e += 1;
            }
            format!("{}{}{}", &text[..s], v, &text[e..])
        }
        Mutation::DeleteLine(i) => lines.iter().enumerate().filter(|(k, _)| k != &(i % lines.len())).map(|(_, l)| *l).collect::<Vec<_>>().join("\n"),
        Mutation::DuplicateLine(i) => {
            let k = i % lines.len();
            let mut v = lines.clone();
            v.insert(k, lines[k]);
            v.join("\n")
        }
        Mutation::Insert(i, g) => {
            let mut k = i % (text.len() + 1);
            while !text.is_char_boundary(k) {
                k -= 1;
            }
            format!("{}{}{}", &text[..k], g, &text[k..])
        }
        Mutation::Expression(i, e) => {
            // The i-th quoted string holding an operator or a name: an expression.
            let parts: Vec<&str> = text.split('"').collect();
            let odd: Vec<usize> = (1..parts.len()).step_by(2).collect();
            if odd.is_empty() {
                return text.to_string();
            }
            let k = odd[i % odd.len()];
            let mut v: Vec<String> = parts.iter().map(|s| s.to_string()).collect();
            v[k] = e.clone();
            v.join("\"")
        }
    }
}

/// Converts `text` and, when it converts, simulates one run of every strategy, on a thread
/// with a time budget.
fn convert_and_run(text: String) -> Result<(), TestCaseError> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let r = match selftrig::scenario::from_str(&text, "m.toml") {
            Err(e) => Err(e),
            Ok(mut p) => {
                // Caps by construction: a short horizon, few updates, tolerances a double can
                // honour (tolerance and step-size hangs are the integrator's own tests).
                p.settings.horizon = p.settings.horizon.min(0.05);
                p.settings.max_updates = p.settings.max_updates.min(2000);
                // A plant made stiff by a huge parameter (`actual = 1e12`) takes the default
                // 10^7 steps to its step cap: seconds, not a hang, but past the budget in a
                // debug build on a loaded machine. The cap itself is the simulator's own test.
                p.settings.max_steps = p.settings.max_steps.min(200_000);
                p.settings.divergence_bound = p.settings.divergence_bound.min(1e6);
                p.settings.tolerances.rtol = p.settings.tolerances.rtol.clamp(1e-10, 1e-3);
                p.settings.tolerances.atol = p.settings.tolerances.atol.clamp(1e-12, 1e-3);
                p.initial_conditions.truncate(1);
                let actual = p.actual_of(p.cases() - 1);
                let sim = p.simulator_with(&actual);
                let network = p.network.as_ref().map(|n| (n, 0));
                for s in &p.strategies {
                    let monitor = selftrig::sim::Monitor::default();
                    let _ = sim.run_on_network(&s.strategy, &p.initial_conditions[0], &mut selftrig::sim::Quiet, &monitor, network);
                }
                Ok(())
            }
        };
        let _ = tx.send(r);
    });
    match rx.recv_timeout(Duration::from_secs(20)) {
        Ok(Ok(())) => Ok(()),
        Ok(Err(e)) => {
            prop_assert!(!e.key.is_empty() || e.position.is_some(), "an error that names neither a key nor a line: {e}");
            prop_assert!(e.to_string().len() < 2000, "a bounded message ({} bytes)", e.to_string().len());
            Ok(())
        }
        Err(mpsc::RecvTimeoutError::Timeout) => Err(TestCaseError::fail("over the 20 s budget")),
        Err(mpsc::RecvTimeoutError::Disconnected) => Err(TestCaseError::fail("the conversion or the simulation panicked")),
    }
}

/// The seeds: the built-in scenarios (the fourth, `rigid-body-network`, with `[network]`), and
/// three of them with a `[sweep]` (a list, a grid, seeded samples).
fn seed(which: usize) -> String {
    let examples = selftrig::examples::EXAMPLES;
    let text = |i: usize| examples[i % examples.len()].2.to_string();
    match which {
        3 => text(0) + "\n[sweep]\neta = [1.0, 4.0, 8.0]\n",
        4 => text(1) + "\n[sweep]\neta = { from = 1.0, to = 8.0, count = 3 }\n",
        5 => text(2) + "\n[sweep]\nsamples = 3\nseed = 7\neta = { from = 1.0, to = 8.2 }\n",
        6 => text(3),
        _ => text(which),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_examples_never_panic(which in 0usize..7, ms in prop::collection::vec(mutation(), 1..4)) {
        let mut t = seed(which);
        for m in &ms {
            t = apply(&t, m);
        }
        convert_and_run(t)?;
    }
}

/// The seeds themselves are valid, and those with a `[sweep]` have its cases.
#[test]
fn seeds_convert() {
    for which in 0..7 {
        let p = selftrig::scenario::from_str(&seed(which), "seed.toml").unwrap_or_else(|e| panic!("seed {which}: {e}"));
        assert_eq!(p.cases(), if which < 3 || which == 6 { 1 } else { 3 }, "seed {which}");
        assert_eq!(p.network.is_some(), which == 6, "seed {which}");
    }
}
