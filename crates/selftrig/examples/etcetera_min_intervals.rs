//! The shortest first inter-event time of ETCetera's nonlinear example
//! (`examples/etcetera-nonlinear.toml`), sampled per cell of ETCetera's 3 x 4 grid of
//! `[-2, 2]^2`: from every point of a 21 x 21 lattice of each closed cell (its corners and
//! edges included, 441 points), the simulator's first event time of the Lebesgue rule
//! `|x(t) - x_k| >= 0.01` with the input `u(x_k)` held (`rtol = 1e-10`, the event located on
//! the dense output), or ETCetera's heartbeat of 0.021 s when the rule has not fired by then
//! (near the equilibrium at the origin it never does). A sampled minimum is an upper bound of the true one: a certified lower
//! bound of the cell (ETCetera's, `certify --timing`'s) must lie below it.
//!
//! ```sh
//! cargo run --release -p selftrig --example etcetera_min_intervals > min_intervals.csv
//! ```
//!
//! Options: `--lattice N` (N + 1 points a side, default 20). Prints CSV: the cell (ETCetera's
//! index, 1 to 12, `x1` slowest), its box, the points simulated, the sampled minimum and where,
//! and ETCetera's certified lower bound.

use selftrig::scenario::from_str;
use selftrig::sim::{SampleRecorder, Simulator};
use selftrig::strategy::Strategy;

/// ETCetera's cells by index: `x1` edges `-2, -2/3, 2/3, 2`, `x2` edges `-2, -1, 0, 1, 2`; its
/// certified lower bounds (`tests/abstraction_tests/files/nonhom_ex_grid_dict.pickle`), by
/// the `x1` column (outer, centre) and the `x2` row (outer, inner).
const X1: [f64; 4] = [-2.0, -2.0 / 3.0, 2.0 / 3.0, 2.0];
const X2: [f64; 5] = [-2.0, -1.0, 0.0, 1.0, 2.0];
const ETCETERA_OUTER_X1: [f64; 2] = [0.003413999801524758, 0.004330375868468486];
/// ETCetera's heartbeat: the longest inter-event time.
const HEARTBEAT: f64 = 0.021;
const ETCETERA_CENTRE_X1: [f64; 2] = [0.00460261912761305, 0.008063299828152867];

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let lattice = match args.iter().position(|a| a == "--lattice").map(|i| args.get(i + 1).and_then(|v| v.parse::<usize>().ok())) {
        None => 20,
        Some(Some(n)) if n >= 1 => n,
        Some(_) => {
            eprintln!("etcetera_min_intervals: --lattice N: expected a positive integer");
            std::process::exit(2);
        }
    };
    let text = include_str!("../../../examples/etcetera-nonlinear.toml");
    let mut p = from_str(text, "etcetera-nonlinear.toml").expect("the example is valid");
    p.settings.horizon = HEARTBEAT;
    let strategy = p.strategies.iter().find(|s| s.name == "event").expect("strategy `event`").strategy.clone();
    let Strategy::Event(_) = strategy else { panic!("`event` is an event rule") };
    let sim = Simulator { system: &p.model, disturbances: &p.disturbances, actual: &p.actual, nominal: &p.nominal, settings: &p.settings };
    println!("cell,x1_lo,x1_hi,x2_lo,x2_hi,points,sampled_min,at_x1,at_x2,etcetera_lo");
    for i in 0..3 {
        for j in 0..4 {
            let (a, b, c, d) = (X1[i], X1[i + 1], X2[j], X2[j + 1]);
            let mut best = (f64::INFINITY, 0.0, 0.0);
            for s in 0..=lattice {
                for t in 0..=lattice {
                    let x = [a + (b - a) * s as f64 / lattice as f64, c + (d - c) * t as f64 / lattice as f64];
                    let mut rec = SampleRecorder::default();
                    let r = sim.run(&strategy, &x, &mut rec);
                    let tau = match (rec.samples.get(1), r.status.is_ok()) {
                        (Some((tau, _)), _) => tau.min(HEARTBEAT),
                        (None, true) => HEARTBEAT,
                        (None, false) => panic!("the run from {x:?} ended {}", r.status.word()),
                    };
                    if tau < best.0 {
                        best = (tau, x[0], x[1]);
                    }
                }
            }
            let outer_x2 = j == 0 || j == 3;
            let etcetera = if i == 1 { ETCETERA_CENTRE_X1[usize::from(!outer_x2)] } else { ETCETERA_OUTER_X1[usize::from(!outer_x2)] };
            let n = (lattice + 1) * (lattice + 1);
            println!("{},{a},{b},{c},{d},{n},{},{},{},{etcetera}", 4 * i + j + 1, best.0, best.1, best.2);
        }
    }
}
