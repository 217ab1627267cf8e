//! The Taylor-model enclosures of `certify` (certify/tmhold.rs): chains of up to twelve
//! states proved in a handful of boxes, with the certified ratio above every simulated one;
//! ETCetera's nonlinear example on its own 3 x 4 grid, every cell's `tau_lo` at least
//! ETCetera's certified bound and below the simulated first event times; the timing bounds'
//! tightness on a linear loop and on the rigid body against sampled first event times.

use crate::support::problem;
use selftrig::certify::timing::{timing_table, TimingOptions};
use selftrig::certify::{certify, CertifyOptions, Claim, StateRegion, Verdict};
use selftrig::scenario::Problem;
use selftrig::seeded::ball_points;
use selftrig::sim::{Monitor, SampleRecorder, Settings, Simulator, Status};
use selftrig::strategy::EventRule;

/// The slack on a simulated ratio or event time (dense output at `rtol = 1e-10`, the event
/// located on it): a simulated ratio may exceed a certified bound by `TOL` relative, a
/// simulated event come `TOL` relative before a certified `tau_lo`.
const TOL: f64 = 1e-6;

/// `x_i' = u_i + 0.2 eta sin(x_{i+1})` (indices mod n), `u_i = -x_i`, `eta` in `[0.5, 1.5]`,
/// held 50 ms (`homogeneous`, `alpha = 0`) with the claim `|x_k - x| <= 0.1`.
fn chain(n: usize) -> Problem {
    let x: Vec<String> = (1..=n).map(|i| format!("\"x{i}\"")).collect();
    let u: Vec<String> = (1..=n).map(|i| format!("\"u{i}\"")).collect();
    let f: Vec<String> = (1..=n).map(|i| format!("\"u{i} + 0.2*eta*sin(x{})\"", i % n + 1)).collect();
    let law: Vec<String> = (1..=n).map(|i| format!("\"-x{i}\"")).collect();
    problem(&format!(
        "name = \"chain\"\n[model]\nstates = [{}]\ninputs = [{}]\ndynamics = [{}]\n\
         [model.parameters.eta]\nnominal = 1.0\nrange = [0.5, 1.5]\n[controller]\nlaw = [{}]\n\
         [simulation]\nhorizon = 0.05\nrtol = 1e-10\natol = 1e-12\n[initial_conditions]\npoints = [[{}]]\n\
         [[strategy]]\nname = \"h\"\nkind = \"homogeneous\"\ntau_star = 0.05\nalpha = 0.0\nrule = \"lebesgue\"\ndelta = 0.1\n",
        x.join(", "),
        u.join(", "),
        f.join(", "),
        law.join(", "),
        vec!["0.1"; n].join(", ")
    ))
}

fn sim<'a>(p: &'a Problem, actual: &'a [f64], s: &'a Settings) -> Simulator<'a, selftrig::model::Model> {
    Simulator { system: &p.model, disturbances: &p.disturbances, actual, nominal: &p.nominal, settings: s }
}

/// The worst ratio `|x_k - x| / delta` over the first hold (the horizon is the hold) from
/// `x0` at the parameter values `actual`.
fn hold_ratio(p: &Problem, x0: &[f64], actual: &[f64], delta: f64) -> f64 {
    let rule = EventRule::Lebesgue { delta };
    let r = sim(p, actual, &p.settings).run_monitored(
        &p.strategies[0].strategy,
        x0,
        &mut SampleRecorder::default(),
        &Monitor { rule: Some(&rule), parameter_path: &[] },
    );
    assert_eq!(r.status, Status::Ok, "x0 = {x0:?}");
    r.rule_check.expect("the rule is monitored").ratio
}

/// The chains are proved on `|x_k| <= 1` in a few boxes (the interval engine needs 444 at
/// n = 4 and 1.3 million at n = 8), and the certified ratio is above every simulated one
/// (which reach about 0.65, so the bound is not vacuous).
#[test]
fn chains_up_to_twelve_states_are_proved_in_a_few_boxes() {
    for n in [4, 8, 12] {
        let p = chain(n);
        let o = CertifyOptions { threads: Some(2), max_boxes: 5000, ..CertifyOptions::new(1.0) };
        let rep = certify(&p, &o).unwrap();
        let s = &rep.strategies[0];
        assert_eq!(s.verdict, Verdict::Proved, "n = {n}: {s:?}");
        assert!(s.boxes <= 16, "n = {n}: {} boxes", s.boxes);
        let bound = s.worst_ratio.expect("proved boxes");
        assert!(bound <= 1.0);
        let mut worst: f64 = 0.0;
        for x in ball_points(n, 24, 1.0, 7) {
            for eta in [0.5, 1.0, 1.5] {
                let r = hold_ratio(&p, &x, &[eta], 0.1);
                assert!(r <= bound * (1.0 + TOL), "n = {n}, x_k = {x:?}, eta = {eta}: simulated {r} above the certified {bound}");
                worst = worst.max(r);
            }
        }
        assert!(worst > 0.55, "n = {n}: the simulated ratios reach only {worst}");
    }
}

/// ETCetera's cells of `[-2, 2]^2` (x1 slowest): its certified lower bounds of the first
/// inter-event time (its `nonhom_ex_grid_dict.pickle`), and the sampled minima of
/// `tests/data/etcetera_nonlinear_min_intervals.csv` (441 simulated points a cell).
fn etcetera_cells() -> Vec<(f64, f64)> {
    let csv = include_str!("../data/etcetera_nonlinear_min_intervals.csv");
    csv.lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[9].parse().unwrap(), f[6].parse().unwrap())
        })
        .collect()
}

fn etcetera() -> Problem {
    let text = include_str!("../../../../examples/etcetera-nonlinear.toml");
    let mut p = problem(text);
    p.settings.horizon = 0.021;
    p
}

/// On ETCetera's own grid every cell's `tau_lo` is at least ETCetera's bound, below the
/// sampled minimum, and below the simulated first event from the cell's corners and centre.
#[test]
fn etceteras_grid_is_beaten_cell_by_cell_and_stays_below_the_simulation() {
    let p = etcetera();
    let region = StateRegion::Box { lower: vec![-2.0, -2.0], upper: vec![2.0, 2.0] };
    let o = TimingOptions { grid: Some(vec![3, 4]), cap: 0.021, ..TimingOptions { region, ..TimingOptions::new(1.0) } };
    let t = timing_table(&p, Claim::Deviation { limit: 0.01 }, &o).unwrap();
    let cells = &t.table.regions;
    let reference = etcetera_cells();
    assert_eq!(cells.len(), 12);
    let strategy = &p.strategies[0].strategy;
    for (k, (c, (etc, sampled))) in cells.iter().zip(&reference).enumerate() {
        assert!(c.tau_lo >= *etc, "cell {}: tau_lo {} below ETCetera's {etc}", k + 1, c.tau_lo);
        assert!(c.tau_lo <= sampled * (1.0 + TOL), "cell {}: tau_lo {} above the sampled minimum {sampled}", k + 1, c.tau_lo);
        let centre = [0.5 * (c.lower[0] + c.upper[0]), 0.5 * (c.lower[1] + c.upper[1])];
        for x in [[c.lower[0], c.lower[1]], [c.lower[0], c.upper[1]], [c.upper[0], c.lower[1]], [c.upper[0], c.upper[1]], centre] {
            let mut rec = SampleRecorder::default();
            sim(&p, &p.actual, &p.settings).run(strategy, &x, &mut rec);
            let first = rec.samples.get(1).map_or(0.021, |s| s.0);
            assert!(c.tau_lo <= first * (1.0 + TOL), "cell {}, x_k = {x:?}: tau_lo {} after the event at {first}", k + 1, c.tau_lo);
        }
    }
}

/// The mean over the cells of `tau_lo / (least simulated first event time of the cell)`
/// (a lattice of points a cell, corners included; a cell's `tau_lo` is below its minimum).
fn tightness(p: &Problem, limit: f64, lower: &[f64], upper: &[f64], grid: &[usize], cap: f64, lattice: usize) -> f64 {
    let region = StateRegion::Box { lower: lower.to_vec(), upper: upper.to_vec() };
    let o = TimingOptions { grid: Some(grid.to_vec()), cap, ..TimingOptions { region, ..TimingOptions::new(1.0) } };
    let t = timing_table(p, Claim::Deviation { limit }, &o).unwrap();
    assert_eq!(t.table.regions.len(), grid.iter().product::<usize>(), "every cell proved");
    let settings = Settings { horizon: cap, ..p.settings.clone() };
    let mut sum = 0.0;
    for c in &t.table.regions {
        let n = c.lower.len();
        let mut least = cap;
        for k in 0..(lattice + 1).pow(n as u32) {
            let x: Vec<f64> =
                (0..n).map(|i| c.lower[i] + (c.upper[i] - c.lower[i]) * ((k / (lattice + 1).pow(i as u32)) % (lattice + 1)) as f64 / lattice as f64).collect();
            let mut rec = SampleRecorder::default();
            sim(p, &p.actual, &settings).run(&p.strategies[0].strategy, &x, &mut rec);
            least = least.min(rec.samples.get(1).map_or(cap, |s| s.0));
        }
        assert!(c.tau_lo <= least * (1.0 + TOL), "cell {:?}: tau_lo {} above the simulated {least}", c.lower, c.tau_lo);
        sum += c.tau_lo / least;
    }
    sum / t.table.regions.len() as f64
}

/// A linear loop (ETCetera's first scheduling loop) and the rigid body at `eta = 1`, each on
/// a grid of cells away from the origin: the mean of `tau_lo` over the sampled minimum is
/// at least 0.95.
#[test]
fn timing_bounds_are_within_five_percent_on_linear_loops_and_the_rigid_body() {
    let linear = problem(
        "name = \"linear\"\n[model]\nstates = [\"x1\", \"x2\"]\ninputs = [\"u\"]\ndynamics = [\"x2\", \"-2*x1 + 3*x2 + u\"]\n\
         [controller]\nlaw = [\"x1 - 4*x2\"]\n[simulation]\nhorizon = 1.0\nrtol = 1e-10\natol = 1e-12\n\
         [initial_conditions]\npoints = [[1.0, 1.0]]\n[[strategy]]\nname = \"e\"\nkind = \"event\"\nrule = \"lebesgue\"\ndelta = 0.05\n",
    );
    let m = tightness(&linear, 0.05, &[0.5, -1.0], &[1.5, 1.0], &[2, 4], 0.5, 4);
    println!("linear loop: mean tau_lo / sampled minimum {m:.4}");
    assert!(m >= 0.95, "linear loop: mean tau_lo / sampled minimum {m}");
    let rigid = problem(
        "name = \"rb\"\n[model]\nstates = [\"x1\", \"x2\", \"x3\"]\ninputs = [\"u1\", \"u2\"]\ndynamics = [\"u1\", \"u2\", \"x1*x2\"]\n\
         [controller]\nlaw = [\"-x1*x2 - 2*x2*x3 - x1 - x3\", \"2*x1*x2*x3 + 3*x3^2 - x2\"]\n\
         [simulation]\nhorizon = 1.0\nrtol = 1e-10\natol = 1e-12\n[initial_conditions]\npoints = [[1.0, 0.0, 0.0]]\n\
         [[strategy]]\nname = \"e\"\nkind = \"event\"\nrule = \"lebesgue\"\ndelta = 0.05\n",
    );
    let m = tightness(&rigid, 0.05, &[0.5, -1.0, -1.0], &[1.0, 1.0, 1.0], &[1, 2, 2], 0.5, 2);
    println!("rigid body: mean tau_lo / sampled minimum {m:.4}");
    assert!(m >= 0.95, "rigid body: mean tau_lo / sampled minimum {m}");
}
