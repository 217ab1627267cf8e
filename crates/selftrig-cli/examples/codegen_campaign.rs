//! A campaign of `selftrig codegen` against the library: the random scenarios of
//! `tests/support/codegen.rs` (every function of the expression language, every strategy kind
//! with a formula or a table, one to four states) generated in C (double and single
//! precision, gcc) and Rust (double, a `no_std` crate built offline), run at `--states N`
//! random states in all (default 100,000, spread over the cases) from `--seed S`, with the
//! tolerances of the test; prints the states checked and the largest ulps of the intervals.
//!
//! ```text
//! cargo run -p selftrig-cli --example codegen_campaign -- --states 100000 --seed 7
//! ```
//!
//! A mismatch panics with the case, the state and both values (exit status 101).

#[path = "../tests/support/codegen.rs"]
#[allow(dead_code)]
mod codegen;

use codegen::*;
use selftrig::codegen::{eval, plan::Plan, Precision};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let flag = |name: &str, default: u64| args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).map_or(default, |v| v.parse().expect("a number"));
    let (states, seed) = (flag("--states", 100_000) as usize, flag("--seed", 7));
    let dir = std::env::temp_dir().join(format!("selftrig-codegen-campaign-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let start = std::time::Instant::now();
    let cases = random_cases(seed, "c");
    let per = states.div_ceil(cases.len());
    let exe = build_c(&dir.join("c"), &cases, Precision::Double);
    let ins = inputs(&cases, per, seed ^ 1);
    let out = run(&exe, &ins, Precision::Double);
    let mut hist = [0usize; 3];
    for (i, o) in ins.iter().zip(&out) {
        let c = &cases[i.case];
        let u = check_double(c, i, o, false) as usize;
        if c.shape() == Shape::Sampler && interval_tol(c, false) != Tol::Bits {
            hist[u.min(2)] += 1;
        }
    }
    println!(
        "C double: {} states over {} cases, inputs, rules and lookups to the last bit; intervals through log1p/pow: {} equal, {} at 1 ulp, {} at 2 ulps",
        ins.len(),
        cases.len(),
        hist[0],
        hist[1],
        hist[2]
    );
    let exe = build_c(&dir.join("s"), &cases, Precision::Single);
    let out = run(&exe, &ins, Precision::Single);
    let mut worst32 = 0;
    for (i, o) in ins.iter().zip(&out) {
        let c = &cases[i.case];
        let plan = Plan::new(&c.problem, c.strategy()).expect("a plan");
        let (x, xk): (Vec<f32>, Vec<f32>) = (i.x.iter().map(|&v| v as f32).collect(), i.xk.iter().map(|&v| v as f32).collect());
        let mut want: Vec<f32> = eval::control(&plan, &x);
        want.extend(eval::interval(&plan, &x).or(eval::rule_value(&plan, &x, &xk)));
        for (j, (&w, &g)) in want.iter().zip(&o.0).enumerate() {
            let u = ulps32(w, g as f32);
            let bound = if j == c.nu() && c.shape() == Shape::Sampler && interval_tol(c, false) != Tol::Bits { LOG1P_ULPS } else { 0 };
            assert!(u <= bound, "{} at x = {x:?}: value {j}: {w:e} vs {g:e}", c.label);
            worst32 = worst32.max(u);
        }
    }
    println!("C single: {} states against the library's f32 evaluation, within {worst32} ulps of f32", ins.len());
    let mut rust: Vec<Case> = random_cases(seed, "r");
    rust.retain(|c| c.nx() <= 2);
    let per = states.div_ceil(rust.len());
    let exe = build_rust(&dir.join("rust"), &rust, Precision::Double, &dir.join("target"));
    let ins = inputs(&rust, per, seed ^ 2);
    let mut largest = 0.0_f64;
    for (i, o) in ins.iter().zip(run(&exe, &ins, Precision::Double)) {
        let c = &rust[i.case];
        check_double(c, i, &o, true);
        let want = c.reference(&i.x, &i.xk);
        for (w, g) in want.iter().zip(&o.0) {
            if w.is_finite() && g.is_finite() {
                largest = largest.max((w - g).abs() / (1.0 + w.abs()));
            }
        }
    }
    println!("Rust double: {} states over {} cases, largest |libm - glibc| / (1 + |value|) = {largest:.2e}", ins.len(), rust.len());
    println!("{:.1} s", start.elapsed().as_secs_f64());
    let _ = std::fs::remove_dir_all(&dir);
}
