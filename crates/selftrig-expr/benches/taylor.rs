//! Benchmark of the ODE Taylor coefficients (`OdeTaylor::compute`) on boxes.
//!
//! Run with `cargo bench -p selftrig-expr --bench taylor`; prints the time
//! per call (best of many short rounds over 1024 boxes) and the number of
//! new coefficient intervals per second (orders 1..=p of every state).
//! Arguments select cases by substring.
//!
//! Cases: the rigid body of the paper's Section 4 under a held input
//! (`x' = (u1, u2, eta x1 x2)` with `u1`, `u2`, `eta` constants), the same
//! with the controller in the loop (the input a function of the state), and
//! a field with transcendental functions.

use std::hint::black_box;
use std::time::Instant;

use selftrig_expr::{compile, Interval, OdeTaylor, Program};

const BOXES: usize = 1024;
const ROUNDS: usize = 50;
const CALLS_PER_ROUND: usize = 20_000;

/// Deterministic boxes of width 0.01 in [-1, 1].
fn boxes(dim: usize) -> Vec<Vec<Interval>> {
    let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
    (0..BOXES)
        .map(|_| {
            (0..dim)
                .map(|_| {
                    s ^= s << 13;
                    s ^= s >> 7;
                    s ^= s << 17;
                    let v = (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
                    Interval::new(v, v + 0.01)
                })
                .collect()
        })
        .collect()
}

fn selected(name: &str) -> bool {
    let filters: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with("--")).collect();
    filters.is_empty() || filters.iter().any(|f| name.contains(f.as_str()))
}

fn bench(name: &str, srcs: &[&str], vars: &[&str], n: usize, consts: &[Interval], order: usize) {
    if !selected(name) {
        return;
    }
    let f: Vec<Program> = srcs.iter().map(|s| compile(s, vars).expect("compiles")).collect();
    let mut ode = OdeTaylor::new(&f, n, consts.len()).expect("consistent system");
    let xs = boxes(n);
    let mut best = f64::INFINITY;
    for _ in 0..ROUNDS {
        let start = Instant::now();
        let mut acc = 0.0;
        for k in 0..CALLS_PER_ROUND {
            let c = ode.compute(black_box(&xs[k % BOXES]), black_box(consts), order).expect("valid");
            acc += c[c.len() - 1].hi;
        }
        black_box(acc);
        best = best.min(start.elapsed().as_secs_f64() / CALLS_PER_ROUND as f64);
    }
    let coefficients = (order * n) as f64;
    println!("{name:<40} order {order:2}: {:8.0} ns/call  {:6.2} M coefficients/s  {:8.0} calls/s", best * 1e9, coefficients / best / 1e6, 1.0 / best);
}

fn main() {
    let rigid = ["x1", "x2", "x3", "u1", "u2", "eta"];
    let u = [Interval::new(0.1, 0.2), Interval::new(-0.3, -0.2), Interval::new(1.0, 8.2)];
    for order in [4, 8, 16] {
        bench("rigid body, held input", &["u1", "u2", "eta*x1*x2"], &rigid, 3, &u, order);
    }
    let closed = ["x1", "x2", "x3", "eta"];
    let loop_field = ["-x1*x2 - 2*x2*x3 - x1 - x3", "2*x1*x2*x3 + 3*x3^2 - x2", "eta*x1*x2"];
    for order in [4, 8] {
        bench("rigid body, controller in the loop", &loop_field, &closed, 3, &u[2..], order);
    }
    let trig = ["x2", "-sin(x1) - 0.1*x2 + exp(-x1^2)"];
    bench("pendulum with exp", &trig, &["x1", "x2"], 2, &[], 8);
}
