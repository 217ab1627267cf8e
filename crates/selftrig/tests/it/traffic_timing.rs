//! Timing abstractions (`traffic --kind timing`): the certified windows and the transitions
//! against a closed form (a scalar loop with an uncertain parameter) and against the
//! simulator (exact event location) on nonlinear, uncertain and disturbed plants, from
//! random states in every cell.

use crate::support;
use selftrig::model::{Channel, Disturbances, Segment};
use selftrig::scenario::Problem;
use selftrig::seeded::SplitMix64;
use selftrig::sim::ode::Tolerances;
use selftrig::sim::{SampleRecorder, Simulator};
use selftrig::traffic::timing::TimingTraffic;
use selftrig::traffic::{build, Kind, Model, TrafficOptions, Undecided};

fn timing(p: &Problem, name: &str, radius: f64, bisections: u32, cap: f64) -> TimingTraffic {
    let o = TrafficOptions { kind: Some(Kind::Timing), radius: Some(radius), bisections, cap, ..TrafficOptions::default() };
    match build(p, name, &o).unwrap_or_else(|e| panic!("{e}")) {
        Model::Timing(t) => t,
        Model::Petc(_) => panic!("a petc model"),
    }
}

/// Whether the cell `id` is undecided because its next state may leave the cells.
fn leaves(t: &TimingTraffic, id: usize) -> bool {
    t.undecided.iter().any(|u| matches!(u, Undecided::Cell { id: i, why } if *i == id && why.contains("leave")))
}

/// The next sample from `x` with the plant's parameters `actual` and constant disturbances
/// `w`: `(interval, state)`.
fn next_sample(p: &Problem, name: &str, x: &[f64], actual: &[f64], w: &[f64], horizon: f64) -> Option<(f64, Vec<f64>)> {
    let channels = p
        .disturbances
        .channels
        .iter()
        .zip(w)
        .map(|(c, &v)| Channel { bound: c.bound, segments: vec![Segment { from: 0.0, to: horizon * 2.0, value: v }] })
        .collect();
    let d = Disturbances { channels };
    let mut settings = p.settings.clone();
    settings.horizon = horizon;
    settings.tolerances = Tolerances { rtol: 1e-11, atol: 1e-13 };
    let s = &p.strategies.iter().find(|s| s.name == name).unwrap().strategy;
    let sim = Simulator { system: &p.model, disturbances: &d, actual, nominal: &p.nominal, settings: &settings };
    let mut rec = SampleRecorder::default();
    let r = sim.run(s, x, &mut rec);
    assert!(r.status.is_ok(), "{:?} from {x:?}", r.status);
    rec.samples.get(1).map(|(t, x)| (*t, x.clone()))
}

/// From `per_cell` random states of every cell with a window, random parameters in their
/// ranges and constant disturbances at `-bound`, 0 or `bound`: the simulated interval lies in
/// the cell's window (and in `[tau_lo, tau_hi]` for a continuously watched rule), and the next
/// sample lies in a cell the transitions list, or the cell is undecided as leaving the cells.
/// Returns the samples checked.
fn check_by_simulation(p: &Problem, name: &str, t: &TimingTraffic, per_cell: usize, seed: u64) -> usize {
    let mut rng = SplitMix64(seed);
    let mut checked = 0;
    for c in t.regions.iter().filter(|c| c.window.is_some()) {
        let [lo, hi] = c.window.unwrap();
        let to = &t.transitions.iter().find(|tr| tr.from == c.id).expect("a transition").to;
        for _ in 0..per_cell {
            let x: Vec<f64> = c.cell.lower.iter().zip(&c.cell.upper).map(|(a, b)| a + (b - a) * rng.uniform()).collect();
            let actual: Vec<f64> = p.model.parameters.iter().map(|q| q.range[0] + (q.range[1] - q.range[0]) * rng.uniform()).collect();
            let w: Vec<f64> = p.disturbances.channels.iter().map(|ch| ch.bound * [-1.0, 0.0, 1.0][(rng.next_u64() % 3) as usize]).collect();
            let (tau, xn) = next_sample(p, name, &x, &actual, &w, hi * 1.5).unwrap_or_else(|| panic!("no sample by {} from {x:?}", hi * 1.5));
            assert!(lo - 1e-9 <= tau && tau <= hi + 1e-9, "cell {}: interval {tau} outside the window [{lo}, {hi}] from {x:?}, {actual:?}, {w:?}", c.id);
            let u = c.units.unwrap();
            assert!(u[0] as f64 * t.time_unit <= lo && hi <= u[1] as f64 * t.time_unit, "cell {}: units {u:?} of {} s against [{lo}, {hi}]", c.id, t.time_unit);
            if t.period.is_none() {
                assert!(c.tau_lo.unwrap() - 1e-9 <= tau && tau <= c.tau_hi.unwrap() + 1e-9, "cell {}: {tau} outside [tau_lo, tau_hi]", c.id);
            }
            let inside = |j: usize| {
                let b = &t.regions[j].cell;
                xn.iter().zip(b.lower.iter().zip(&b.upper)).all(|(v, (a, bb))| *a - 1e-12 <= *v && *v <= *bb + 1e-12)
            };
            let listed = to.iter().any(|&j| inside(j));
            assert!(listed || leaves(t, c.id), "cell {}: the next sample {xn:?} from {x:?} is in no listed cell {to:?}", c.id);
            checked += 1;
        }
        let wit = c.witness.as_ref().expect("a witness");
        assert!(lo - 1e-9 <= wit.tau && wit.tau <= hi + 1e-9, "cell {}: witness {} outside [{lo}, {hi}]", c.id, wit.tau);
    }
    checked
}

/// `x' = a x + u`, `u = -3 x_k`, `a` in `[0.5, 1.5]`, the Lebesgue rule `|x_k - x| <= 0.05`:
/// from `x_k > 0`, `x_k - x(t) = x_k (3 - a)/a (e^{a t} - 1)`, so the event is at
/// `t(x_k, a) = ln(1 + a delta / (x_k (3 - a))) / a` and the next sample is `x_k - delta`.
#[test]
fn a_scalar_loop_against_its_closed_form() {
    let p = support::problem(
        r#"
name = "scalar"
[model]
states = ["x"]
inputs = ["u"]
dynamics = ["a*x + u"]
[model.parameters.a]
nominal = 1.0
range = [0.5, 1.5]
[controller]
law = ["-3*x"]
[simulation]
horizon = 1.0
[initial_conditions]
points = [[1.0]]
[[strategy]]
name = "ev"
kind = "event"
rule = "lebesgue"
delta = 0.05
"#,
    );
    let delta = 0.05;
    let t = timing(&p, "ev", 2.0, 3, 1.0);
    assert_eq!(t.regions.len(), 16);
    let event = |x: f64, a: f64| (1.0 + a * delta / (x * (3.0 - a))).ln() / a;
    let mut tightest: f64 = 0.0;
    let mut windows = 0;
    for c in &t.regions {
        let (x1, x2) = (c.cell.lower[0], c.cell.upper[0]);
        if x1 <= 0.0 && 0.0 <= x2 {
            // The cells at the origin: x_k = 0 never fires.
            assert!(c.tau_hi.is_none() && c.window.is_none(), "cell {}: {:?}", c.id, c.tau_hi);
        }
        if c.window.is_none() {
            assert!(t.undecided.iter().any(|u| matches!(u, Undecided::Cell { id, why } if *id == c.id && why.contains("no tau_hi"))));
            continue;
        }
        windows += 1;
        let (near, far) = (x1.abs().min(x2.abs()), x1.abs().max(x2.abs()));
        let a_grid: Vec<f64> = (0..=100).map(|i| 0.5 + i as f64 / 100.0).collect();
        let shortest = a_grid.iter().map(|&a| event(far, a)).fold(f64::INFINITY, f64::min);
        let longest = a_grid.iter().map(|&a| event(near, a)).fold(0.0, f64::max);
        let [lo, hi] = c.window.expect("a window");
        assert!(lo <= shortest && longest <= hi, "cell {}: window [{lo}, {hi}] against the exact [{shortest}, {longest}]", c.id);
        tightest = tightest.max(shortest / lo);
        // The next samples fill [near - delta, far - delta] on the cell's side: every cell
        // meeting it is listed.
        let s = x1.signum();
        let (a, b) = if s > 0.0 { (x1 - delta, x2 - delta) } else { (x1 + delta, x2 + delta) };
        let to = &t.transitions.iter().find(|tr| tr.from == c.id).unwrap().to;
        for d in &t.regions {
            if d.cell.lower[0] < b && a < d.cell.upper[0] {
                assert!(to.contains(&d.id), "cell {}: the next sample can be in cell {} ({a}..{b}), not listed in {to:?}", c.id, d.id);
            }
        }
        assert!(!leaves(&t, c.id) || x1 <= -2.0 + 1e-12 || x2 >= 2.0 - 1e-12);
    }
    // Not vacuous: the cells away from the origin have windows, whose start is within 25% of
    // the exact shortest interval (the enclosure's tolerance with a parameter box of width 1).
    assert!(windows >= 12, "{windows} cells with a window");
    assert!(tightest < 1.25, "the loosest tau_lo is {tightest}x below the exact");
    assert!(check_by_simulation(&p, "ev", &t, 20, 3) >= 200);
}

const ETCETERA_NL: &str = r#"
name = "etcetera-nl"
[model]
states = ["x1", "x2"]
inputs = ["u"]
dynamics = ["-x1", "x1^2*x2 + x2^3 + u"]
[controller]
law = ["-x2 - x1^2*x2 - x2^3"]
[simulation]
horizon = 1.0
[initial_conditions]
points = [[1.0, 1.0]]
[[strategy]]
name = "ev"
kind = "event"
rule = "lebesgue"
delta = 0.01
[[strategy]]
name = "pe"
kind = "petc"
period = 0.001
heartbeat = 21
rule = "lebesgue"
delta = 0.01
"#;

/// ETCetera's nonlinear example (its `nl_nonhomogeneous_grid`), watched continuously and
/// checked every millisecond with a heartbeat of 21 ms.
#[test]
fn the_etcetera_nonlinear_loop_by_simulation() {
    let p = support::problem(ETCETERA_NL);
    let ev = timing(&p, "ev", 2.0, 2, 0.1);
    assert!(check_by_simulation(&p, "ev", &ev, 15, 1) >= 100);
    let pe = timing(&p, "pe", 2.0, 2, 0.1);
    assert_eq!(pe.period, Some(0.001));
    assert_eq!(pe.time_unit, 0.001);
    for c in &pe.regions {
        let [lo, hi] = c.window.expect("every petc cell has a window (the heartbeat)");
        assert_eq!(hi, 0.021);
        let u = c.units.unwrap();
        assert!((u[0] as f64 * 0.001 - lo).abs() < 1e-12 && u[1] == 21, "{u:?} against [{lo}, {hi}]");
        // The first check after tau_lo (at most the heartbeat).
        let tau_lo = c.tau_lo.unwrap();
        assert!((lo > tau_lo || lo == 0.021) && lo - 0.001 <= tau_lo + 1e-12, "{lo} against tau_lo {tau_lo}");
        assert!(c.tau_hi.is_none(), "a petc cell has no tau_hi (its sample is at a check)");
    }
    assert!(check_by_simulation(&p, "pe", &pe, 15, 2) >= 200);
    // The cycle means bound every run that stays: the least window start and the heartbeat.
    let least = pe.regions.iter().map(|c| c.window.unwrap()[0]).fold(f64::INFINITY, f64::min);
    assert!(pe.average.min.unwrap() >= least - 1e-12 && pe.average.max.unwrap() <= 0.021 + 1e-12);
}

/// A damped pendulum with an uncertain gain and a bounded disturbance, under PETC.
#[test]
fn an_uncertain_disturbed_pendulum_by_simulation() {
    let p = support::problem(
        r#"
name = "pendulum"
[model]
states = ["x1", "x2"]
inputs = ["u"]
disturbances = ["w"]
dynamics = ["x2", "-g*sin(x1) + u + w"]
[model.parameters.g]
nominal = 1.0
range = [0.5, 1.5]
[disturbances.w]
bound = 0.1
[controller]
law = ["-x1 - 2*x2"]
[simulation]
horizon = 1.0
[initial_conditions]
points = [[0.5, 0.0]]
[[strategy]]
name = "pe"
kind = "petc"
period = 0.01
heartbeat = 10
rule = "lebesgue"
delta = 0.05
"#,
    );
    let t = timing(&p, "pe", 1.0, 3, 1.0);
    assert!(t.model.contains("every parameter in its range") && t.model.contains("every disturbance in its bounds"), "{}", t.model);
    assert!(check_by_simulation(&p, "pe", &t, 8, 4) >= 200);
}

/// The relative rule `|x_k - x| <= 0.3 |x|` watched on a linear loop, over a ball whose
/// partition drops the corner boxes (2 states, 6 bisections: 256 boxes, 32 of them outside the ball): the
/// origin's cells get their `tau_lo` by scaling and no `tau_hi` (undecided), the others are
/// checked by simulation, and a next state in a dropped box makes its cell undecided.
#[test]
fn the_relative_rule_over_a_ball_by_simulation() {
    let p = support::problem(
        r#"
name = "relative"
[model]
states = ["x1", "x2"]
inputs = ["u"]
dynamics = ["x2", "-2*x1 + 3*x2 + u"]
[controller]
law = ["x1 - 4*x2"]
[simulation]
horizon = 1.0
[initial_conditions]
points = [[1.0, 0.0]]
[[strategy]]
name = "ev"
kind = "event"
rule = "relative"
c = 0.3
"#,
    );
    let t = timing(&p, "ev", 1.0, 6, 1.0);
    assert_eq!(t.regions.len(), 224, "the boxes of the cube that meet the ball");
    for c in t.regions.iter().filter(|c| c.cell.lower.iter().zip(&c.cell.upper).all(|(a, b)| *a <= 0.0 && 0.0 <= *b)) {
        assert!(c.tau_lo.is_some() && c.window.is_none(), "an origin cell: {c:?}");
    }
    assert!(t.regions.iter().filter(|c| c.window.is_some()).count() >= 40);
    // A cell inside the cube whose next state may reach a dropped box is undecided.
    let inner = |id: usize| t.regions[id].cell.lower.iter().chain(&t.regions[id].cell.upper).all(|v| v.abs() < 1.0);
    assert!(t.regions.iter().any(|c| inner(c.id) && leaves(&t, c.id)), "no cell reaches the dropped boxes");
    assert!(check_by_simulation(&p, "ev", &t, 10, 5) >= 400);
}
