//! One fuzz case end to end (generate, read, certify, check every proved claim) and the
//! driver that runs cases on worker threads for a wall-clock budget; the counts are in
//! [`super::tally`], the findings' shrinking and classes in [`super::findings`].

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use selftrig::certify::{certify, CertifyOptions, Claim, Verdict};
use selftrig::scenario::{from_str, NamedStrategy, Problem};

use super::check::{check, Budget, Target};
use super::generate::generate;
use super::spec::{ClaimSpec, Spec};
use super::tally::{Raw, Tally, MAX_EXAMPLES};

/// What a run of the fuzzer spends.
#[derive(Debug, Clone)]
pub struct Config {
    /// Certify's budget of boxes per strategy (one thread).
    pub max_boxes: usize,
    /// The check of a proof.
    pub budget: Budget,
    /// The check of a shrinking candidate (the witness first).
    pub shrink_budget: Budget,
    /// Findings of one preliminary class that are shrunk (the others are kept as found).
    pub shrink_per_class: usize,
}

impl Config {
    pub fn new(max_boxes: usize) -> Config {
        let budget = Budget { points: 1000, picks: 2, special: 24, special_combos: 48, closed_form: 64, seed: 0, priority: None };
        let shrink_budget = Budget { points: 300, picks: 1, special: 8, special_combos: 16, closed_form: 16, seed: 0, priority: None };
        Config { max_boxes, budget, shrink_budget, shrink_per_class: 1 }
    }
}

/// Certify's options for `p` as `selftrig certify FILE --radius R` sets them (the network's
/// bounds are the scenario's); `None` when the losses are random without a cap, which no
/// number of losses in a row bounds.
pub fn options(p: &Problem, radius: f64, max_boxes: usize) -> Option<CertifyOptions> {
    if p.network.as_ref().is_some_and(|n| n.max_consecutive().is_none()) {
        return None;
    }
    let mut o = CertifyOptions::new(radius);
    o.max_boxes = max_boxes;
    o.threads = Some(1);
    Some(o)
}

/// Whether the dynamics are affine in the state and there is no network.
pub fn is_linear(spec: &Spec) -> bool {
    spec.network.is_none() && spec.dynamics.iter().flatten().all(|t| t.affine)
}

/// The case of `seed`.
pub fn run_case(seed: u64, cfg: &Config) -> Tally {
    let start = Instant::now();
    let mut t = one_case(seed, cfg);
    t.slowest = (since(start), seed);
    t
}

fn one_case(seed: u64, cfg: &Config) -> Tally {
    let mut t = Tally { cases: 1, ..Tally::default() };
    let spec = generate(seed);
    let Ok(problem) = from_str(&spec.toml(), "fuzz.toml") else {
        t.parse_skips = 1;
        return t;
    };
    let Some(opts) = options(&problem, spec.radius, cfg.max_boxes) else {
        t.network_skips = 1;
        return t;
    };
    let clock = Instant::now();
    let certified = certify(&problem, &opts);
    t.certify_seconds = since(clock);
    let report = match certified {
        Ok(r) => r,
        Err(e) => {
            t.certify_errors = 1;
            t.errors.push(format!("seed {seed}: {e}"));
            return t;
        }
    };
    for cert in &report.strategies {
        t.claims += 1;
        if cert.verdict != Verdict::Proved {
            continue;
        }
        t.proved += 1;
        let (Some(st), Some(named)) = (spec.strategies.iter().find(|s| s.name == cert.name), problem.strategies.iter().find(|s| s.name == cert.name)) else {
            continue;
        };
        let Some(claim) = st.claim() else {
            t.mismatches.push(format!("seed {seed}: `{}` was certified, but its file states no claim", cert.name));
            continue;
        };
        if let Some(m) = claim_disagrees(named, claim) {
            t.mismatches.push(format!("seed {seed}: `{}`: {m}", cert.name));
        }
        let target = Target { problem: &problem, strategy: named, claim, radius: spec.radius, linear: is_linear(&spec) };
        let clock = Instant::now();
        let rep = check(&target, &Budget { seed: seed ^ 0xc0ec, ..cfg.budget.clone() });
        t.check_seconds += since(clock);
        t.checked += 1;
        t.points += rep.points;
        t.runs += rep.runs;
        t.holds += rep.holds;
        t.closed_forms += rep.closed_forms;
        t.abandoned += usize::from(rep.abandoned);
        t.inconclusive += rep.inconclusive.len();
        t.inconclusive_examples.extend(rep.inconclusive.into_iter().take(1).map(|m| format!("seed {seed}: `{}`: {m}", cert.name)));
        t.inconclusive_examples.truncate(MAX_EXAMPLES);
        t.mismatches.extend(rep.mismatches.into_iter().map(|m| format!("seed {seed}: `{}`: {m}", cert.name)));
        if let Some(v) = rep.violation {
            t.raw.push(Raw { seed, spec: spec.clone(), strategy: cert.name.clone(), violation: v });
        }
    }
    t
}

/// Whether the library reads another claim from the file than the file states.
fn claim_disagrees(s: &NamedStrategy, mine: ClaimSpec) -> Option<String> {
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(b.abs());
    match (Claim::of(s), mine) {
        (Ok((Claim::Deviation { limit }, _)), ClaimSpec::Deviation(l)) if close(limit, l) => None,
        (Ok((Claim::Relative { c }, _)), ClaimSpec::Relative(k)) if close(c, k) => None,
        (got, _) => Some(format!("certify reads the claim {:?}, the file states {mine:?}", got.map(|g| g.0))),
    }
}

/// Run cases `first, first + 1, ...` of `base` on `threads` workers until `deadline` (no case
/// starts after it) or case `end`; `progress` sees every finished case. The cases run are
/// `first..first + cases`.
pub fn drive(base: u64, cfg: &Config, threads: usize, deadline: Instant, (first, end): (u64, u64), progress: &(dyn Fn(&Tally, u64) + Sync)) -> Tally {
    let next = AtomicU64::new(first);
    let total = Mutex::new(Tally::default());
    std::thread::scope(|scope| {
        for _ in 0..threads.max(1) {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                if i >= end || Instant::now() >= deadline {
                    break;
                }
                let seed = case_seed(base, i);
                let t = run_case(seed, cfg);
                progress(&t, seed);
                total.lock().expect("tally").add(t);
            });
        }
    });
    let mut t = total.into_inner().expect("tally");
    t.raw.sort_by_key(|r| (r.seed, r.strategy.clone()));
    t
}

/// The seed of case `i` of a run from `base`.
pub fn case_seed(base: u64, i: u64) -> u64 {
    base.wrapping_mul(0x9e37_79b9_7f4a_7c15).wrapping_add(i)
}

/// Seconds since `start`, for messages.
pub fn since(start: Instant) -> f64 {
    start.elapsed().as_secs_f64()
}

/// `Duration` of `s` seconds.
pub fn secs(s: f64) -> Duration {
    Duration::from_secs_f64(s)
}
