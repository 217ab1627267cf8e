//! Micro benchmark of `Program::eval` and `ProgramSet::eval_into` (and, for
//! reference, `eval_interval`).
//!
//! Run with `cargo bench -p selftrig-expr --bench eval`; prints nanoseconds
//! per evaluation (best of many short rounds, each over many input points:
//! short rounds let the best one miss the other processes of a shared
//! machine).
//! Arguments select cases by substring (`cargo bench -p selftrig-expr
//! --bench eval -- field`).
//! The cases are the rigid body of the paper's Section 4 as the simulator
//! compiles it (dynamics over `[x | u | w | eta]`, control law over
//! `[x | eta]`), evaluated one expression at a time and as a whole vector
//! field, plus a few shapes with functions and powers.

use std::hint::black_box;
use std::time::Instant;

use selftrig_expr::{compile, Interval, Program, ProgramSet};

const POINTS: usize = 1024;
const ROUNDS: usize = 200;
const EVALS_PER_ROUND: usize = 200_000;

/// Variables of the rigid body's dynamics (Table 2 scenario, with `w`).
const FIELD_VARS: &[&str] = &["x1", "x2", "x3", "u1", "u2", "w", "eta"];
/// Variables of the rigid body's control law.
const CONTROL_VARS: &[&str] = &["x1", "x2", "x3", "eta"];
const DYNAMICS: [&str; 3] = ["u1", "u2 + w", "eta*x1*x2"];
const CONTROLLER: [&str; 2] = ["-x1*x2 - 2*x2*x3 - x1 - x3", "2*x1*x2*x3 + 3*x3^2 - x2"];

/// Deterministic pseudo-random inputs in [-2, 2].
fn inputs(n_vars: usize) -> Vec<Vec<f64>> {
    let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
    (0..POINTS)
        .map(|_| {
            (0..n_vars)
                .map(|_| {
                    s ^= s << 13;
                    s ^= s >> 7;
                    s ^= s << 17;
                    (s >> 11) as f64 / (1u64 << 53) as f64 * 4.0 - 2.0
                })
                .collect()
        })
        .collect()
}

/// Best time in nanoseconds per call of `f` over `evals` calls.
fn best_ns(evals: usize, mut f: impl FnMut(usize) -> f64) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..ROUNDS {
        let start = Instant::now();
        let mut acc = 0.0;
        for k in 0..evals {
            acc += f(k);
        }
        black_box(acc);
        best = best.min(start.elapsed().as_secs_f64() * 1e9 / evals as f64);
    }
    best
}

fn time_point(p: &Program, xs: &[Vec<f64>]) -> f64 {
    best_ns(EVALS_PER_ROUND, |k| black_box(p).eval(black_box(&xs[k % POINTS])))
}

fn time_interval(p: &Program, xs: &[Vec<Interval>]) -> f64 {
    best_ns(EVALS_PER_ROUND / 10, |k| black_box(p).eval_interval(black_box(&xs[k % POINTS])).hi)
}

/// All programs of `ps` into one output slice, as the simulator's
/// `Model::field` and `Model::control` do.
fn time_all(ps: &[Program], xs: &[Vec<f64>]) -> f64 {
    let mut out = vec![0.0; ps.len()];
    best_ns(EVALS_PER_ROUND / 2, |k| {
        let z = black_box(&xs[k % POINTS]);
        for (o, p) in out.iter_mut().zip(black_box(ps)) {
            *o = p.eval(z);
        }
        black_box(&mut out)[0]
    })
}

/// Whether the case `name` is selected by the command line (substrings;
/// none selects everything; cargo's `--bench` flag is ignored).
fn selected(name: &str) -> bool {
    let filters: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with("--")).collect();
    filters.is_empty() || filters.iter().any(|f| name.contains(f.as_str()))
}

fn bench_one(src: &str, vars: &[&str]) {
    if !selected(src) {
        return;
    }
    let p = compile(src, vars).expect("benchmark expression compiles");
    let xs = inputs(vars.len());
    let boxes: Vec<Vec<Interval>> = xs.iter().map(|x| x.iter().map(|&v| Interval::new(v, v + 0.1)).collect()).collect();
    let point = time_point(&p, &xs);
    let interval = time_interval(&p, &boxes);
    println!("{src:<36} eval: {point:6.2} ns/eval   eval_interval: {interval:6.2} ns/eval   ({} instructions)", p.n_instructions());
}

fn bench_all(name: &str, srcs: &[&str], vars: &[&str]) {
    if !selected(name) {
        return;
    }
    let ps: Vec<Program> = srcs.iter().map(|s| compile(s, vars).expect("benchmark expression compiles")).collect();
    let xs = inputs(vars.len());
    let t = time_all(&ps, &xs);
    println!("{name:<36} eval: {t:6.2} ns/call ({} outputs)", ps.len());
    let set = ProgramSet::new(&ps);
    let mut out = vec![0.0; ps.len()];
    let t = best_ns(EVALS_PER_ROUND / 2, |k| {
        black_box(&set).eval_into(black_box(&xs[k % POINTS]), &mut out);
        black_box(&mut out)[0]
    });
    println!("{name:<36} eval_into: {t:6.2} ns/call (ProgramSet)");
}

fn main() {
    if selected("harness") {
        let xs = inputs(3);
        let t = best_ns(EVALS_PER_ROUND, |k| black_box(&xs[k % POINTS])[0]);
        println!("{:<36} read:  {t:6.2} ns/call (the loop around every case)", "harness: x[0]");
    }
    for src in DYNAMICS {
        bench_one(src, FIELD_VARS);
    }
    for src in CONTROLLER {
        bench_one(src, CONTROL_VARS);
    }
    bench_all("rigid-body field (3 outputs)", &DYNAMICS, FIELD_VARS);
    bench_all("rigid-body control (2 outputs)", &CONTROLLER, CONTROL_VARS);
    let others: [(&str, &[&str]); 4] = [
        ("u2 + w", &["u2", "w"]),
        ("x^5 - 3*x^4 + y^-2", &["x", "y"]),
        ("sin(x)*cos(y) + exp(-x^2)", &["x", "y"]),
        ("a*b + c*d - (a - c)*(b + d)", &["a", "b", "c", "d"]),
    ];
    for (src, vars) in others {
        bench_one(src, vars);
    }
}
