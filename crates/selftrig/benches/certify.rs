//! The certify benchmark of issue #12: boxes per second of the branch and bound and of the
//! timing table, on the rigid body (`rigid-body-robustness`'s robust sampler, Table 1's tuning
//! with `L` and `delta`), one thread and every core.
//!
//! - `certify` on `|x_k| <= 1.5` of a sampler whose claim is false (Table 1's with `nu0` a
//!   hundred times too large), so that the search uses its whole budget of 100,000 boxes
//!   (then the witness search, a few hundred simulated holds);
//! - `certify --timing` of the Lebesgue rule `|x_k - x| <= delta / L` on `|x_k| <= 1.5`,
//!   depth 9 (2,728 boxes, each a bisection of about 12 enclosures).
//!
//! `cargo bench -p selftrig --bench certify`. A plain timed run, not criterion.

use selftrig::certify::timing::{timing, TimingOptions};
use selftrig::certify::{certify, CertifyOptions, Claim};
use selftrig::examples::example;
use selftrig::scenario::{from_str, Problem};
use std::time::Instant;

fn scenario(extra: &str) -> Problem {
    let text = example("rigid-body-robustness").expect("built-in").to_string() + extra;
    from_str(&text, "certify-bench.toml").expect("valid scenario")
}

fn main() {
    if std::env::args().any(|a| a == "--list" || a == "--test") {
        return;
    }
    let optimistic =
        from_str(&example("rigid-body-robustness").expect("built-in").replace("nu = [0.42,", "nu = [42.0,"), "certify-bench.toml").expect("valid scenario");
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    for threads in [1, cores] {
        let mut o = CertifyOptions::new(1.5);
        o.strategy = Some("robust self-triggered".into());
        o.max_boxes = 100_000;
        o.threads = Some(threads);
        let start = Instant::now();
        let rep = certify(&optimistic, &o).expect("certify");
        let secs = start.elapsed().as_secs_f64();
        let s = &rep.strategies[0];
        println!(
            "certify, a false claim, R = 1.5, {threads} thread(s): {} boxes in {secs:.2} s = {:.0} boxes/s ({:.0} per core), verdict {:?}, proved fraction >= {:.4}",
            s.boxes,
            s.boxes as f64 / secs,
            s.boxes as f64 / secs / threads as f64,
            s.verdict,
            s.proved_fraction
        );
    }
    let table1 = scenario("");
    for threads in [1, cores] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
        let claim = Claim::Deviation { limit: 2.8 / 61.1945 };
        let start = Instant::now();
        let t = pool.install(|| timing(&table1, claim, &TimingOptions { depth: 9, cap: 0.5, order: 4, ..TimingOptions::new(1.5) }));
        let secs = start.elapsed().as_secs_f64();
        let n = t.regions.len();
        println!(
            "timing, R = 1.5, depth 9, {threads} thread(s): {n} boxes in {secs:.2} s = {:.0} boxes/s ({:.0} per core)",
            n as f64 / secs,
            n as f64 / secs / threads as f64
        );
    }
}
