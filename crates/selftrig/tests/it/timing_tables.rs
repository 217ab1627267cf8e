//! `certify --timing` tables that a `region-table` strategy reads: the relative rule at the
//! origin (proved by scaling, read back and simulated; left out, and said so, when the scaling
//! does not apply), long caps, the floor, and the refusals (radius, cap, network, nothing
//! proved).

use crate::support;
use selftrig::certify::timing::{check, timing, timing_table, TimingError, TimingOptions, Why};
use selftrig::certify::{certify, CertifyError, CertifyOptions, Claim};
use selftrig::scenario::{from_str, load, Problem};
use selftrig::seeded::SplitMix64;
use selftrig::sim::{Monitor, SampleRecorder, Simulator, Status};
use selftrig::strategy::region::{Region, RegionIndex, RegionTable};
use selftrig::strategy::{EventRule, Strategy};
use std::path::PathBuf;
use support::problem;

/// The relative rule's threshold (the paper's event-triggered loop).
const C: f64 = 0.079;

/// The slack on a simulated ratio `|x_k - x| / (c |x|)` (the simulator's dense output at
/// `rtol = 1e-10`, the ratio's rounding): a run keeps the claim when its worst ratio is at most
/// `1 + TOL`.
const TOL: f64 = 1e-6;

/// A fresh directory under the system's temporary directory.
fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("selftrig-timing-tables-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The rigid body (every `eta` in `[1, 8.2]`), a disturbance of bound `w` on `x2dot` when
/// `w > 0`, and `strategies` (a periodic one when empty).
fn rigid_body(w: f64, strategies: &str) -> String {
    let (decl, plus, section) =
        if w > 0.0 { ("disturbances = [\"w\"]\n", " + w", format!("[disturbances.w]\nbound = {w}\n")) } else { ("", "", String::new()) };
    let strategies = if strategies.is_empty() { "[[strategy]]\nname = \"p\"\nkind = \"periodic\"\nperiod = 0.01\n" } else { strategies };
    format!(
        "name = \"rb\"\n[model]\nstates = [\"x1\", \"x2\", \"x3\"]\ninputs = [\"u1\", \"u2\"]\n{decl}\
         dynamics = [\"u1\", \"u2{plus}\", \"eta*x1*x2\"]\n\
         [model.parameters.eta]\nnominal = 1.0\nactual = 8.0\nrange = [1.0, 8.2]\n\
         [controller]\nlaw = [\"-x1*x2 - 2*x2*x3 - x1 - x3\", \"2*x1*x2*x3 + 3*x3^2 - x2\"]\n{section}\
         [simulation]\nhorizon = 0.05\nrtol = 1e-10\natol = 1e-12\n\
         [initial_conditions]\npoints = [[1.0, 0.0, 0.0]]\n{strategies}"
    )
}

/// A one-state plant `x' = -x + u + drift`, `u = -2 x`, and its `[simulation]` extra lines.
fn scalar(drift: f64, simulation: &str) -> Problem {
    problem(&format!(
        "name = \"s\"\n[model]\nstates = [\"x\"]\ninputs = [\"u\"]\ndynamics = [\"-x + u + {drift:?}\"]\n\
         [controller]\nlaw = [\"-2*x\"]\n[simulation]\nhorizon = 1.0\n{simulation}\n\
         [initial_conditions]\npoints = [[1.0]]\n[[strategy]]\nname = \"p\"\nkind = \"periodic\"\nperiod = 0.01\n"
    ))
}

/// `x(t) - x_k` of [`scalar`] from `x_k` (closed form).
fn scalar_deviation(drift: f64, xk: f64, t: f64) -> f64 {
    let steady = drift - 2.0 * xk;
    xk * (-t).exp() + steady * (1.0 - (-t).exp()) - xk
}

fn holds(r: &Region, x: &[f64]) -> bool {
    (0..x.len()).all(|i| r.lower[i] <= x[i] && x[i] <= r.upper[i])
}

fn holds_origin(r: &Region) -> bool {
    r.lower.iter().zip(&r.upper).all(|(a, b)| *a <= 0.0 && 0.0 <= *b)
}

const TABLE_STRATEGY: &str = "[[strategy]]\nname = \"table\"\nkind = \"region-table\"\ntable = \"t.json\"\nfallback = 0.0001\n";

/// The table `certify --timing` makes for the relative rule on the rigid body covers the
/// origin (the 8 boxes there get the tau_lo of the scaled enclosure), a `region-table`
/// strategy reads it back from its file, and the simulated runs from points of those boxes,
/// at the ends and inside the `eta` range, keep `|x_k - x| <= c |x|` at every instant (within
/// [`TOL`]), every interval the table's.
#[test]
fn a_relative_table_covers_the_origin_and_its_claim_holds_in_simulation() {
    let p = problem(&rigid_body(0.0, ""));
    let table = timing(&p, Claim::Relative { c: C }, &TimingOptions { depth: 3, cap: 1.0, order: 4, ..TimingOptions::new(1.5) });
    assert!(table.regions.iter().all(|r| r.tau_lo > 0.0), "a zero tau_lo");
    let origin: Vec<&Region> = table.regions.iter().filter(|r| holds_origin(r)).collect();
    assert_eq!(origin.len(), 8, "the 8 boxes at the origin are in the table");
    let dir = temp_dir("relative");
    std::fs::write(dir.join("t.json"), serde_json::to_string_pretty(&table).unwrap()).unwrap();
    std::fs::write(dir.join("s.toml"), rigid_body(0.0, TABLE_STRATEGY)).unwrap();
    let q = load(&dir.join("s.toml")).unwrap_or_else(|e| panic!("the region-table strategy refuses its table: {e}"));
    let s = &q.strategies[0];
    let rule = EventRule::Relative { c: C };
    let mut rng = SplitMix64(3);
    let (mut worst, mut broken): (f64, usize) = (0.0, 0);
    for k in 0..72 {
        let scale = [0.5, 1e-3, 1e-6][k % 3];
        let signs = (k / 3) % 8;
        let x0: Vec<f64> = (0..3).map(|i| if signs >> i & 1 == 0 { 1.0 } else { -1.0 } * scale * (0.05 + 0.95 * rng.uniform())).collect();
        let eta = [1.0, 8.2, 1.0 + 7.2 * rng.uniform()][(k / 24) % 3];
        let sim = Simulator { system: &q.model, disturbances: &q.disturbances, actual: &[eta], nominal: &q.nominal, settings: &q.settings };
        let mut rec = SampleRecorder::default();
        let r = sim.run_monitored(&s.strategy, &x0, &mut rec, &Monitor { rule: Some(&rule), parameter_path: &[] });
        assert_eq!((r.status.clone(), r.fallback_updates), (Status::Ok, 0), "x0 = {x0:?}, eta = {eta}");
        let ratio = r.rule_check.expect("the rule is monitored").ratio;
        assert!(ratio <= 1.0 + TOL, "|x_k - x| / (c |x|) = {ratio} at x0 = {x0:?}, eta = {eta}");
        worst = worst.max(ratio);
        // the first interval is the largest tau_lo of the origin's boxes that hold x0
        let want = origin.iter().filter(|b| holds(b, &x0)).map(|b| b.tau_lo).fold(0.0, f64::max);
        assert!(want > 0.0, "x0 = {x0:?} is in a box at the origin");
        assert_eq!(rec.samples[1].0, want, "x0 = {x0:?}");
        // holds 10 times as long, monitored the same way
        let long = Strategy::Periodic { period: 10.0 * want };
        let r = sim.run_monitored(&long, &x0, &mut SampleRecorder::default(), &Monitor { rule: Some(&rule), parameter_path: &[] });
        broken += usize::from(r.rule_check.is_some_and(|c| c.ratio > 1.0 + TOL));
    }
    // The check is not blind (holds 10 times as long break the rule from some points), and the
    // certified intervals are within a factor 10 of what the rule allows.
    assert!(worst > 0.1 && broken > 0, "worst simulated ratio {worst}; {broken} of 72 runs broken by holds 10 times longer");
}

/// With a disturbance the relative rule may fire at once near the origin: the boxes that
/// hold it are left out, and the table, its file (`left_out`) and the origin note say so; the
/// file reads back to the same table, which an index accepts.
#[test]
fn with_a_disturbance_the_origin_boxes_are_left_out_and_said_so() {
    let p = problem(&rigid_body(0.01, ""));
    let o = TimingOptions { depth: 3, cap: 1.0, order: 4, ..TimingOptions::new(1.5) };
    let t = timing_table(&p, Claim::Relative { c: C }, &o).unwrap();
    assert_eq!(t.left_out.len(), 8);
    assert!(t.left_out.iter().all(|l| l.why == Why::OriginDisturbed && l.lower.iter().zip(&l.upper).all(|(a, b)| *a <= 0.0 && 0.0 <= *b)));
    assert!(t.table.regions.iter().all(|r| !holds_origin(r) && r.tau_lo >= t.floor), "no box at the origin, none below the floor");
    assert_eq!(t.table.regions.len() + 8, 64);
    assert!(t.origin.contains("disturbance") && t.origin.contains("8 of the 8 boxes containing the origin are left out"), "{}", t.origin);
    RegionIndex::new(&t.table, 3).unwrap();
    let file = t.file_json().unwrap();
    assert!(file.contains("\"left_out\"") && file.contains("\"origin-disturbed\""), "{file}");
    assert_eq!(RegionTable::from_json(&file).unwrap(), t.table);
    let doc = serde_json::json!({ "timing": t.table, "left_out": t.left_out }).to_string();
    assert_eq!(RegionTable::from_json(&doc).unwrap(), t.table);
    // the unchecked form writes no zero either
    assert!(timing(&p, Claim::Relative { c: C }, &o).regions.iter().all(|r| r.tau_lo > 0.0));
}

/// On `x' = -x + u + 0.5` the origin is no equilibrium: the scaled enclosure does not apply and
/// the two boxes at the origin are left out; every other `tau_lo` is below the exact first
/// time the relative rule fires (closed form, 50 points a box).
#[test]
fn off_an_equilibrium_the_origin_boxes_are_left_out_and_the_rest_is_sound() {
    let drift = 0.5;
    let p = scalar(drift, "");
    let c = 0.2;
    let t = timing_table(&p, Claim::Relative { c }, &TimingOptions { depth: 4, cap: 2.0, order: 4, ..TimingOptions::new(2.0) }).unwrap();
    assert_eq!(t.left_out.iter().map(|l| l.why).collect::<Vec<_>>(), vec![Why::OriginNotScaled; 2]);
    assert!(t.origin.contains("not an equilibrium"), "{}", t.origin);
    let fires = |xk: f64| {
        (1..=20_000).map(|k| 2.0 * k as f64 / 20_000.0).find(|&s| {
            let e = scalar_deviation(drift, xk, s);
            e.abs() >= c * (xk + e).abs()
        })
    };
    let mut rng = SplitMix64(8);
    for r in &t.table.regions {
        for _ in 0..50 {
            let xk = r.lower[0] + (r.upper[0] - r.lower[0]) * rng.uniform();
            if let Some(te) = fires(xk) {
                assert!(r.tau_lo <= te, "tau_lo {} after the event at {te} from x_k = {xk}", r.tau_lo);
            }
        }
    }
}

/// A cap of 1e300 s: the bisection's resolution cap/4096 is above every event time, and the
/// search goes on below it, so every box still gets a `tau_lo`, sound against the closed form
/// and close to the one found with a cap of 5 s.
#[test]
fn a_huge_cap_still_gives_every_box_a_sound_tau_lo() {
    let p = scalar(0.0, "");
    let d = 0.1;
    let exact = |x: f64| if 3.0 * x.abs() > d { -(1.0 - d / (3.0 * x.abs())).ln() } else { f64::INFINITY };
    let huge = timing(&p, Claim::Deviation { limit: d }, &TimingOptions { depth: 5, cap: 1e300, order: 4, ..TimingOptions::new(2.0) });
    let five = timing(&p, Claim::Deviation { limit: d }, &TimingOptions { depth: 5, cap: 5.0, order: 4, ..TimingOptions::new(2.0) });
    assert_eq!(huge.regions.len(), five.regions.len(), "no box left out");
    let mut ratios = Vec::new();
    for (h, f) in huge.regions.iter().zip(&five.regions) {
        assert_eq!((&h.lower, &h.upper), (&f.lower, &f.upper));
        let far = h.lower[0].abs().max(h.upper[0].abs());
        assert!(h.tau_lo > 0.0 && h.tau_lo <= exact(far), "tau_lo {} on [{}, {}], exact minimum {}", h.tau_lo, h.lower[0], h.upper[0], exact(far));
        if exact(far) < 2.5 {
            ratios.push(h.tau_lo / f.tau_lo);
        }
    }
    let low = ratios.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(!ratios.is_empty() && low >= 0.9, "tau_lo with cap 1e300 / with cap 5: at least {low}");
    timing_table(&p, Claim::Deviation { limit: d }, &TimingOptions { depth: 5, cap: 1e300, order: 4, ..TimingOptions::new(2.0) }).unwrap();
}

/// The floor is the scenario's `zeno_floor`: boxes with nothing proved above it are left out
/// (`not-proved`), every kept box is at or above it and sound; when no box is kept, there is no
/// table; a cap below the floor is refused.
#[test]
fn the_floor_leaves_out_short_boxes_and_refuses_an_empty_table() {
    let drift = 1.0;
    let d = 0.1;
    let o = TimingOptions { depth: 4, cap: 2.0, order: 4, ..TimingOptions::new(2.0) };
    let fires = |xk: f64| (1..=20_000).map(|k| 2.0 * k as f64 / 20_000.0).find(|&s| scalar_deviation(drift, xk, s).abs() >= d);
    let p = scalar(drift, "zeno_floor = 0.02");
    let t = timing_table(&p, Claim::Deviation { limit: d }, &o).unwrap();
    assert_eq!(t.floor, 0.02);
    assert!(!t.left_out.is_empty() && t.left_out.iter().all(|l| l.why == Why::NotProved));
    assert_eq!(t.table.regions.len() + t.left_out.len(), 32);
    for r in &t.table.regions {
        assert!(r.tau_lo >= 0.02);
        for k in 0..=20 {
            let xk = r.lower[0] + (r.upper[0] - r.lower[0]) * k as f64 / 20.0;
            assert!(fires(xk).is_none_or(|te| r.tau_lo <= te), "tau_lo {} from x_k = {xk}", r.tau_lo);
        }
    }
    // every box's rule fires before 0.2 s (|e'| >= 0.5 at first): nothing at a floor of 0.5 s
    let p = scalar(drift, "zeno_floor = 0.5");
    assert_eq!(timing_table(&p, Claim::Deviation { limit: d }, &o), Err(TimingError::NothingProved { boxes: 32, floor: 0.5 }));
    let p = scalar(0.0, "");
    let o = TimingOptions { cap: 1e-13, ..o.clone() };
    assert_eq!(check(&p, &o), Err(TimingError::CapBelowFloor { cap: 1e-13, floor: 1e-12 }));
}

/// A radius whose boxes cannot be enclosed is refused by `certify` and `certify --timing`,
/// naming what overflows or underflows; a large one that can is not (and its proved fraction
/// is a number).
#[test]
fn radii_whose_boxes_cannot_be_enclosed_are_refused() {
    let p = problem(&rigid_body(0.0, "[[strategy]]\nname = \"h\"\nkind = \"homogeneous\"\ntau_star = 0.002\nalpha = 2.0\nrule = \"relative\"\nc = 0.079\n"));
    let refused = |r: f64| match certify(&p, &CertifyOptions::new(r)) {
        Err(CertifyError::RadiusRange { quantity, advice, states: 3, .. }) => (quantity, advice),
        other => panic!("radius {r}: {other:?}"),
    };
    assert_eq!(refused(1e300), ("n R^2 (the squared norm of the cube's corners)", "smaller"));
    assert_eq!(refused(1e120), ("(2R)^n (the volume of the cube [-R, R]^n)", "smaller"));
    assert_eq!(refused(1e-110), ("(2R)^n (the volume of the cube [-R, R]^n)", "larger"));
    assert_eq!(certify(&p, &CertifyOptions::new(f64::INFINITY)), Err(CertifyError::Radius(f64::INFINITY)));
    let o = TimingOptions { depth: 3, cap: 1.0, order: 4, ..TimingOptions::new(1e300) };
    assert!(matches!(timing_table(&p, Claim::Relative { c: C }, &o), Err(TimingError::Region(CertifyError::RadiusRange { .. }))));
    let mut small = CertifyOptions::new(1e-90);
    small.max_boxes = 64;
    let s = &certify(&p, &small).unwrap().strategies[0];
    assert!((0.0..=1.0).contains(&s.proved_fraction), "proved fraction {}", s.proved_fraction);
}

/// A scenario with a `[network]` gets no timing table (the table is of the plant without it).
#[test]
fn a_network_is_refused() {
    let (_, _, text) = selftrig::examples::EXAMPLES.iter().find(|e| e.0 == "rigid-body-network").unwrap();
    let p = from_str(text, "net.toml").unwrap();
    let o = TimingOptions { depth: 3, cap: 1.0, order: 4, ..TimingOptions::new(1.0) };
    assert_eq!(check(&p, &o), Err(TimingError::Network));
    assert_eq!(timing_table(&p, Claim::Deviation { limit: 0.05 }, &o), Err(TimingError::Network));
    assert!(TimingError::Network.to_string().contains("[network]"));
}
