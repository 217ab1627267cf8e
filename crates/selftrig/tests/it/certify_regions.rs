//! `certify` and `certify --timing` on a box region (`lower <= x_k <= upper`) and on a grid
//! of cells: proved claims checked by the simulator from seeded points of the box (with the
//! origin inside, and away from it), the proved fraction over the box's volume, the grid's
//! cells in row-major order with `tau_lo` below every simulated first event, and the
//! refusals naming the option and the state.

use crate::support::problem;
use selftrig::certify::timing::{check, timing_table, TimingError, TimingOptions, MAX_TIMING_BOXES};
use selftrig::certify::{certify, CertifyError, CertifyOptions, Claim, RegionError, StateRegion, Verdict};
use selftrig::scenario::Problem;
use selftrig::seeded::SplitMix64;
use selftrig::sim::{Monitor, SampleRecorder, Settings, Simulator, Status};
use selftrig::strategy::{EventRule, Strategy};

/// The slack on a simulated ratio or event time (the simulator's dense output at
/// `rtol = 1e-10`, `atol = 1e-12`, and the event search on it): a run keeps a claim when its
/// worst ratio is at most `1 + TOL`, and fires no sooner than `tau_lo (1 - TOL)`.
const TOL: f64 = 1e-6;

/// The paper's robust claim `L |x_k - x| <= delta`.
const L: f64 = 61.1945;
const DELTA: f64 = 2.8;

/// The rigid body of the paper (every `eta` in `[1, 8.2]`) with `strategies`.
fn rigid_body(strategies: &str) -> Problem {
    problem(&format!(
        "name = \"rb\"\n[model]\nstates = [\"x1\", \"x2\", \"x3\"]\ninputs = [\"u1\", \"u2\"]\n\
         dynamics = [\"u1\", \"u2\", \"eta*x1*x2\"]\n\
         [model.parameters.eta]\nnominal = 1.0\nactual = 8.0\nrange = [1.0, 8.2]\n\
         [controller]\nlaw = [\"-x1*x2 - 2*x2*x3 - x1 - x3\", \"2*x1*x2*x3 + 3*x3^2 - x2\"]\n\
         [simulation]\nhorizon = 0.05\nrtol = 1e-10\natol = 1e-12\n\
         [initial_conditions]\npoints = [[1.0, 0.0, 0.0]]\n{strategies}"
    ))
}

/// Table 1's robust sampler with its claim.
const ROBUST: &str = "[[strategy]]\nname = \"robust\"\nkind = \"robust\"\nnu = [0.42, 61.1945, 10.0, 1e-6]\nL = 61.1945\ndelta = 2.8\n";

/// A homogeneous sampler standing for the relative rule `c = 0.079`.
const RELATIVE: &str = "[[strategy]]\nname = \"h\"\nkind = \"homogeneous\"\ntau_star = 0.002\nalpha = 2.0\nrule = \"relative\"\nc = 0.079\n";

fn boxed(lower: &[f64], upper: &[f64]) -> StateRegion {
    StateRegion::Box { lower: lower.to_vec(), upper: upper.to_vec() }
}

fn options(region: StateRegion) -> CertifyOptions {
    CertifyOptions { region, threads: Some(1), max_boxes: 4000, ..CertifyOptions::new(1.0) }
}

/// The simulator of `p` at the parameter `eta`, with the settings `s`.
fn sim<'a>(p: &'a Problem, eta: &'a [f64], s: &'a Settings) -> Simulator<'a, selftrig::model::Model> {
    Simulator { system: &p.model, disturbances: &p.disturbances, actual: eta, nominal: &p.nominal, settings: s }
}

/// Seeded points of the box: its corners first, then uniform ones.
fn points(lower: &[f64], upper: &[f64], count: usize, rng: &mut SplitMix64) -> Vec<Vec<f64>> {
    let n = lower.len();
    let mut out: Vec<Vec<f64>> = (0..1usize << n).map(|k| (0..n).map(|i| if k >> i & 1 == 0 { lower[i] } else { upper[i] }).collect()).collect();
    out.extend((0..count).map(|_| (0..n).map(|i| lower[i] + (upper[i] - lower[i]) * rng.uniform()).collect()));
    out
}

/// The worst ratio of `rule` over the first hold the strategy gives from `x0` at `eta`
/// (the hold read from a first run, the rule monitored on a second that ends there).
fn first_hold_ratio(p: &Problem, x0: &[f64], eta: f64, rule: &EventRule) -> f64 {
    let s = &p.strategies[0].strategy;
    let mut rec = SampleRecorder::default();
    let r = sim(p, &[eta], &p.settings).run_monitored(s, x0, &mut rec, &Monitor { rule: None, parameter_path: &[] });
    assert_eq!(r.status, Status::Ok, "x0 = {x0:?}");
    let h = rec.samples.get(1).map_or(p.settings.horizon, |s| s.0);
    let once = Settings { horizon: h, ..p.settings.clone() };
    let r = sim(p, &[eta], &once).run_monitored(s, x0, &mut SampleRecorder::default(), &Monitor { rule: Some(rule), parameter_path: &[] });
    r.rule_check.expect("the rule is monitored").ratio
}

/// A claim proved on a box holding the origin (split there) is kept by every simulated
/// hold from seeded points of the box, at both ends of the `eta` range and inside it.
#[test]
fn a_claim_proved_on_a_box_holds_in_simulation() {
    let p = rigid_body(ROBUST);
    let (lower, upper) = ([-0.5, -1.0, -0.3], [1.0, 0.5, 0.3]);
    let rep = certify(&p, &options(boxed(&lower, &upper))).unwrap();
    let s = &rep.strategies[0];
    assert_eq!(s.verdict, Verdict::Proved, "{}", rep.text());
    assert!(rep.text().starts_with("certify `rb`: every x_k in the box [-0.5, 1] x [-1, 0.5] x [-0.3, 0.3],"), "{}", rep.text());
    let json = serde_json::to_value(&rep).unwrap();
    assert_eq!((json["lower"].clone(), json["upper"].clone()), (serde_json::json!(lower), serde_json::json!(upper)));
    assert!(json.get("radius").is_none());
    let rule = EventRule::Lebesgue { delta: DELTA / L };
    let mut rng = SplitMix64(11);
    let mut worst: f64 = 0.0;
    for (k, x0) in points(&lower, &upper, 40, &mut rng).iter().enumerate() {
        let eta = [1.0, 8.2, 1.0 + 7.2 * rng.uniform()][k % 3];
        let ratio = first_hold_ratio(&p, x0, eta, &rule);
        assert!(ratio <= 1.0 + TOL, "L |x_k - x| / delta = {ratio} from x0 = {x0:?}, eta = {eta}");
        worst = worst.max(ratio);
    }
    // the check is not blind: the holds use a fair part of the claim (the robust sampler is
    // conservative: the worst simulated ratio on this box is about 0.09)
    assert!(worst > 0.05, "worst simulated ratio {worst}");
}

/// A relative claim on a box away from the origin is proved without the scaled enclosure
/// (the report says the box does not hold the origin) and kept in simulation; the undecided
/// fraction of a small budget is over the box's volume.
#[test]
fn a_box_away_from_the_origin_is_proved_without_scaling() {
    let p = rigid_body(RELATIVE);
    let (lower, upper) = ([0.2, -0.5, 0.1], [0.6, 0.5, 0.4]);
    let rep = certify(&p, &options(boxed(&lower, &upper))).unwrap();
    let s = &rep.strategies[0];
    assert_eq!(s.verdict, Verdict::Proved, "{}", rep.text());
    assert_eq!(s.origin, "the box does not hold x_k = 0: no box is at the origin");
    let rule = EventRule::Relative { c: 0.079 };
    let mut rng = SplitMix64(12);
    for (k, x0) in points(&lower, &upper, 24, &mut rng).iter().enumerate() {
        let eta = [1.0, 8.2][k % 2];
        let ratio = first_hold_ratio(&p, x0, eta, &rule);
        assert!(ratio <= 1.0 + TOL, "|x_k - x| / (c |x|) = {ratio} from x0 = {x0:?}, eta = {eta}");
    }
    // a budget of 1 box leaves 7 of the 8 pieces of a box around the origin undecided: the
    // fraction is of the box's volume
    let small = CertifyOptions { max_boxes: 1, ..options(boxed(&[-1.0, -1.0, -0.5], &[0.5, 1.0, 0.5])) };
    let s = &certify(&p, &small).unwrap().strategies[0];
    let volume = 1.5 * 2.0 * 1.0;
    assert_eq!(s.verdict, Verdict::Undecided);
    assert!(s.undecided_volume > 0.0 && (s.proved_fraction - (1.0 - s.undecided_volume / volume).max(0.0)).abs() < 1e-12, "{s:?}");
}

/// The grid's cells are the product cells of the box in row-major order (the first state's
/// index slowest), each with `tau_lo <= tau_hi` and `tau_lo` below the first event the
/// simulator finds from 12 seeded points of the cell (its corners among them) at both ends
/// of the `eta` range, within [`TOL`]; `tau_hi`, when proved, above it.
#[test]
fn grid_cells_are_row_major_and_their_tau_lo_is_below_every_simulated_event() {
    let p = rigid_body(ROBUST);
    let delta = DELTA / L;
    let (lower, upper) = ([-1.0, -0.5, 0.0], [0.5, 1.0, 0.6]);
    let o = TimingOptions { grid: Some(vec![3, 2, 2]), depth: 4, cap: 0.5, ..TimingOptions { region: boxed(&lower, &upper), ..TimingOptions::new(1.0) } };
    let t = timing_table(&p, Claim::Deviation { limit: delta }, &o).unwrap();
    assert!(t.left_out.is_empty(), "{:?}", t.left_out);
    assert_eq!(t.table.regions.len(), 12);
    let edges = |i: usize, n: usize, j: usize| lower[i] + (upper[i] - lower[i]) * j as f64 / n as f64;
    let counts = [3, 2, 2];
    let settings = Settings { horizon: 1.0, ..p.settings.clone() };
    let mut rng = SplitMix64(13);
    let mut closest: f64 = f64::INFINITY;
    for (k, r) in t.table.regions.iter().enumerate() {
        let index = [k / 4, (k / 2) % 2, k % 2];
        for i in 0..3 {
            assert!(
                (r.lower[i] - edges(i, counts[i], index[i])).abs() < 1e-15 && (r.upper[i] - edges(i, counts[i], index[i] + 1)).abs() < 1e-15,
                "cell {k}: {r:?}"
            );
        }
        assert!(r.tau_hi.is_none_or(|h| r.tau_lo <= h), "cell {k}: {r:?}");
        for (m, x0) in points(&r.lower, &r.upper, 4, &mut rng).iter().enumerate() {
            let eta = [1.0, 8.2][m % 2];
            let mut rec = SampleRecorder::default();
            sim(&p, &[eta], &settings).run_monitored(
                &Strategy::Event(EventRule::Lebesgue { delta }),
                x0,
                &mut rec,
                &Monitor { rule: None, parameter_path: &[] },
            );
            let Some(&(fired, _)) = rec.samples.get(1) else { continue };
            assert!(fired >= r.tau_lo * (1.0 - TOL), "cell {k}: first event at {fired} from {x0:?}, eta = {eta}, tau_lo {}", r.tau_lo);
            assert!(r.tau_hi.is_none_or(|h| fired <= h * (1.0 + TOL)), "cell {k}: first event at {fired} after tau_hi {:?}", r.tau_hi);
            closest = closest.min(fired / r.tau_lo);
        }
    }
    // the bounds are not vacuous: some simulated event comes within a factor 3 of its tau_lo
    assert!(closest < 3.0, "the nearest simulated event is {closest} times its cell's tau_lo");
}

/// Box regions and grids that cannot be used are refused, naming the option and the state.
#[test]
fn bad_boxes_and_grids_are_refused_naming_the_option_and_the_state() {
    let p = rigid_body(ROBUST);
    let refused = |l: &[f64], u: &[f64]| match certify(&p, &options(boxed(l, u))) {
        Err(CertifyError::Region(e)) => e,
        other => panic!("{l:?}, {u:?}: {other:?}"),
    };
    let e = refused(&[0.0, 0.0], &[1.0, 1.0, 1.0]);
    assert_eq!(e.to_string(), "lower: 2 values, expected 3, one a state in the scenario's order (`x1`, `x2`, `x3`)");
    let e = refused(&[0.0, 1.0, 0.0], &[1.0, 0.5, 1.0]);
    assert!(matches!(&e, RegionError::Empty { state, coordinate: 2, .. } if state == "x2"), "{e}");
    assert!(e.to_string().contains("`x2` (coordinate 2)"), "{e}");
    let e = refused(&[0.0, 0.0, 0.0], &[1.0, 1.0, f64::INFINITY]);
    assert!(e.to_string().starts_with("upper: the value for state `x3` (coordinate 3) is inf"), "{e}");
    assert!(matches!(refused(&[-1e200; 3], &[1e200; 3]), RegionError::Range { advice: "smaller", .. }));
    let region = boxed(&[0.0; 3], &[1.0; 3]);
    let grid =
        |g: Vec<usize>, depth: u32| check(&rigid_body(ROBUST), &TimingOptions { region: region.clone(), grid: Some(g), depth, ..TimingOptions::new(1.0) });
    assert!(matches!(grid(vec![2, 0, 2], 0), Err(TimingError::Region(CertifyError::Region(RegionError::GridZero { coordinate: 2, .. })))));
    assert!(matches!(grid(vec![2, 2], 0), Err(TimingError::Region(CertifyError::Region(RegionError::Length { option: "grid", .. })))));
    assert!(matches!(
        grid(vec![1 << 10, 1 << 10, 1 << 10], 0),
        Err(TimingError::Region(CertifyError::Region(RegionError::GridCells { cells: 1_073_741_824 })))
    ));
    assert_eq!(grid(vec![64, 64, 16], 4), Ok(()));
    assert_eq!(grid(vec![64, 64, 16], 5), Err(TimingError::CellDepth { depth: 5, cells: 65536 }));
    const { assert!(65536u64 << 4 == MAX_TIMING_BOXES) };
    let on_ball = check(&rigid_body(ROBUST), &TimingOptions { grid: Some(vec![2, 2, 2]), ..TimingOptions::new(1.0) });
    assert_eq!(on_ball, Err(TimingError::Region(CertifyError::Region(RegionError::GridNeedsBox))));
    assert_eq!(StateRegion::from_options(Some(1.0), Some(vec![0.0]), None), Err(RegionError::Choice));
    assert_eq!(StateRegion::from_options(None, Some(vec![0.0]), None), Err(RegionError::Corner { given: "lower", missing: "upper" }));
}
