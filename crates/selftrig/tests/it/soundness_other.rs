//! Soundness of the rigorous results other than `certify`'s claims, on generated scenarios
//! from a fixed seed, for a time budget (see `tests/support/soundness_other/`):
//!
//! - `certify --timing`: every region's `tau_lo` is at most, and its `tau_hi` at least, the
//!   first event the simulator finds from the box's corners, face centres, centre and random
//!   points (near the origin down to `|x_k| = 1e-6` for the relative rule), under every
//!   parameter corner and disturbances at their bounds (ratio slack `1e-6`);
//! - `design`'s rigorous `L` of Lemma 1 and its two factors: above every sampled difference
//!   quotient (slack `1e-9` relative plus the quotient's rounding), and finite only where the
//!   field is defined;
//! - `design --d-max`'s `d_max`, on plants whose dynamics depend on the state through the
//!   input alone (where Lemma 1's bound follows from `L` and `M1`): the tuned loop simulated
//!   over a network delaying every packet by `d_max` and `0.9 d_max` keeps
//!   `L |x_applied - x| <= delta` (slack `1e-6`) while its samples stay in the region;
//! - `traffic --kind timing`: from sampled states of every cell with a window, under the
//!   same environments, the next sample falls inside the window and in a cell the model
//!   lists as a successor (within `1e-7 |x|`), unless the model says the cell may leave.
//!
//! Any violation fails the test with its (shrunk) scenario and witness. Print the figures
//! with `cargo test -p selftrig --test it soundness_other:: -- --nocapture`.

#[path = "../support/soundness_other/mod.rs"]
mod soundness_other;

use std::time::{Duration, Instant};

use selftrig::sim::{Quiet, Simulator};
use soundness_other::plant::Plant;
use soundness_other::{drive, timing, traffic, Config, Engine, Finding};

/// The fixed seed of the suite's cases.
const SEED: u64 = 7;

/// The budget in seconds (cases, then shrinking), on two cores in the debug build.
const SECONDS: f64 = 60.0;

#[test]
fn timing_tables_lipschitz_bounds_delays_and_traffic_models_hold_in_simulation() {
    let cfg = Config::suite();
    let s = drive(SEED, SECONDS, &cfg, &|e, seed, t| {
        println!("{} case {seed}: {} claims, {} checks, {} violation(s), {:.2} s{}", e.name(), t.claims, t.checks, t.findings.len(), t.seconds, refusal(t));
    });
    println!("{s}");
    for e in [Engine::Timing, Engine::Lipschitz, Engine::Delay, Engine::Traffic] {
        let results = s.engines.get(&e).map_or(0, |t| t.results);
        assert!(results >= 2, "{}: only {results} cases gave a result to check: the generator no longer aims at checkable results", e.name());
    }
    assert!(s.violations() == 0, "{} rigorous result(s) contradicted ({}); reproducers above", s.violations(), s.classes().join("; "));
}

fn refusal(t: &soundness_other::Tally) -> String {
    t.refused.keys().next().map_or(String::new(), |k| format!(" ({k})"))
}

/// Prints the reproducers of `found` and fails when there are any.
fn none(found: &[Finding]) {
    for f in found {
        println!("{}\n", f.text());
    }
    assert!(found.is_empty(), "{} violation(s): {}; reproducers above", found.len(), found[0].violation.class);
}

/// `x' = u`, `u = -sqrt(x + 0.5)` on `|x| <= 1`: the law is undefined for `x < -0.5`, so a
/// box of the timing table reaching below `-0.5` must be left out (the simulator stops
/// `failed` at `t = 0` from such an `x_k`), and every other box brackets the simulated first
/// event of `|x_k - x| <= 0.1`.
#[test]
fn a_timing_table_leaves_out_the_boxes_where_the_law_is_undefined() {
    let plant = Plant::scalar(&[(1.0, "u1")], &[(-1.0, "sqrt(x1 + 0.5)")], 1.0);
    let case = timing::TimingCase { plant, rule: timing::RuleSpec::Lebesgue(0.1), depth: 3, cap: 1.0 };
    let t = timing::check(&case, &Config::suite().timing, 1, None, Instant::now() + Duration::from_secs(60));
    println!(
        "{} regions, {} checks, tau_lo / first event up to {:?}",
        t.claims,
        t.checks,
        t.tightness.iter().copied().fold(None, |a: Option<f64>, b| Some(a.map_or(b, |a| a.max(b))))
    );
    assert!(t.claims >= 8 && t.checks >= 100, "{} regions, {} checks", t.claims, t.checks);
    none(&t.findings);
}

/// Lemma 1 on a plant with a drift, against its closed form: `x' = -x + u`, `u = -x` on
/// `|x| <= 1` has `L = L_fu L_kx = 1` and the overshoot `M1 = 1`, and over a hold of `h`
/// from `x_k = 1` the exact deviation `2 (1 - e^{-t})` exceeds Lemma 1's bound
/// `L M1 (e^t - 1)` for every `t < ln 2` (the bound leaves out the drift `-x`). `design`
/// names the state the dynamics depend on directly, so that its report does not present the
/// rule (8) or `d_max` as guarantees there; the simulated deviation matches the closed form
/// (tolerance `1e-7`).
#[test]
fn lemma_1_does_not_bound_a_plant_with_a_drift_and_design_says_so() {
    let plant = Plant::scalar(&[(-1.0, "x1"), (1.0, "u1")], &[(-1.0, "x1")], 1.0);
    let h = 0.5;
    let p = plant.problem(h, &[vec![1.0]], &format!("\n[[strategy]]\nname = \"p\"\nkind = \"periodic\"\nperiod = {h}\n")).expect("the scenario");
    let r = selftrig::design::report(&p, 1.0, 1, None).expect("the design report");
    assert_eq!(r.drift, ["x1"]);
    let l = r.lipschitz.l.upper;
    let m1 = r.m1.estimate().expect("a stable loop");
    assert!((l - 1.0).abs() < 1e-6 && (m1 - 1.0).abs() < 1e-6, "L = {l}, M1 = {m1}");
    let exact = 2.0 * (1.0 - (-h).exp());
    let lemma = l * m1 * (h.exp() - 1.0);
    let sim = Simulator { system: &p.model, disturbances: &p.disturbances, actual: &p.actual, nominal: &p.nominal, settings: &p.settings };
    let run = sim.run(&p.strategies[0].strategy, &[1.0], &mut Quiet);
    assert!(run.status.is_ok(), "{:?}", run.status);
    assert!((run.max_deviation - exact).abs() < 1e-7, "simulated {} against exact {exact}", run.max_deviation);
    assert!(exact > 1.2 * lemma, "exact {exact} against Lemma 1's {lemma}");
    // Without the drift (`x' = u`) nothing is named.
    let free = Plant::scalar(&[(1.0, "u1")], &[(-1.0, "x1")], 1.0).problem(h, &[vec![1.0]], "").expect("the scenario");
    assert!(selftrig::design::drift_states(&free.model).is_empty());
}

/// The traffic engine finds what it hunts: on the scalar loop `x' = a x + u`, `u = -3 x`,
/// `a` in `[0.5, 1.5]`, the Lebesgue rule `|x_k - x| <= 0.05` on `|x| <= 1`, the model as
/// built passes, and the same model with every cell's successors removed, or with every
/// window moved past its end, is contradicted by the simulator.
#[test]
fn the_traffic_engine_finds_a_removed_successor_and_a_moved_window() {
    let mut plant = Plant::scalar(&[(1.0, "a*x1"), (1.0, "u1")], &[(-3.0, "x1")], 1.0);
    plant.params.push(soundness_other::plant::Param { name: "a".into(), nominal: 1.0, actual: 1.0, range: [0.5, 1.5], time_varying: false });
    let case = timing::TimingCase { plant, rule: timing::RuleSpec::Lebesgue(0.05), depth: 3, cap: 1.0 };
    let (p, model) = traffic::model(&case).expect("a timing model");
    let budget = Config::suite().traffic;
    let stop = Instant::now() + Duration::from_secs(60);
    let t = traffic::check_model(&case, &p, &model, &budget, 1, None, stop);
    assert!(t.claims >= 4 && t.checks >= 40, "{} cells, {} checks", t.claims, t.checks);
    none(&t.findings);
    let mut cut = model.clone();
    cut.transitions.iter_mut().for_each(|tr| tr.to.clear());
    let found = traffic::check_model(&case, &p, &cut, &budget, 1, None, stop).findings;
    assert!(found.iter().any(|f| f.violation.class.contains("no cell the model lists")), "{} findings", found.len());
    let mut late = model.clone();
    for c in &mut late.regions {
        c.window = c.window.map(|[_, hi]| [2.0 * hi, 3.0 * hi]);
    }
    let found = traffic::check_model(&case, &p, &late, &budget, 1, None, stop).findings;
    assert!(found.iter().any(|f| f.violation.class.contains("outside the cell's window")), "{} findings", found.len());
}
