//! The soundness hunt for the rigorous results other than `certify`'s claims: each checked
//! against an independent reference on generated scenarios ([`plant`]: 1 to 3 states,
//! polynomial, transcendental, non-smooth and partly undefined terms, uncertain and
//! time-varying parameters, disturbances).
//!
//! - [`timing`]: `certify --timing`'s `tau_lo` and `tau_hi` against the first event the
//!   simulator finds from sampled states of each box;
//! - [`lipschitz`]: `design`'s rigorous `L` of Lemma 1 (and its factors) against sampled
//!   difference quotients;
//! - [`delay`]: `design --d-max`'s `d_max` against the loop simulated over a network with
//!   that delay;
//! - [`traffic`]: `traffic --kind timing`'s windows and successor cells against the next
//!   sample the simulator finds from sampled states of each cell.
//!
//! (The Lyapunov certificates of `selftrig-sos` are checked in that crate's tests, which
//! need its `sos` feature.) [`campaign`] runs the engines in turn for a wall-clock budget,
//! then shrinks one violation of each class to a minimal scenario ([`shrink`]).
#![allow(dead_code)]

pub mod delay;
pub mod env;
pub mod lipschitz;
pub mod plant;
pub mod points;
pub mod probe;
pub mod report;
pub mod rng;
pub mod shrink;
pub mod timing;
pub mod traffic;

pub use report::{Engine, Finding, Summary, Tally, Violation};

use std::sync::Mutex;
use std::time::{Duration, Instant};

/// A violation found by a check, with the scenario as the case wrote it (the driver sets
/// the case's seed).
pub fn finding(violation: Violation, case_seed: u64, command: &str, toml: &str) -> Finding {
    Finding { violation, case_seed, command: command.to_string(), toml: toml.to_string(), shrunk: false }
}

/// How hard a campaign checks each case, and how long it shrinks.
#[derive(Debug, Clone, Copy)]
pub struct Config {
    pub timing: timing::Budget,
    pub lipschitz: lipschitz::Budget,
    pub delay: delay::Budget,
    pub traffic: traffic::Budget,
    /// The share of the time kept for shrinking (at most this many seconds).
    pub shrink_share: f64,
    pub shrink_seconds: f64,
    /// Findings shrunk per class.
    pub shrink_per_class: usize,
    /// Cases run at once.
    pub threads: usize,
    /// A case still running when the cases' time is up stops its checks this many seconds
    /// later.
    pub overrun: f64,
}

impl Config {
    /// The budgets of a campaign in a release build.
    pub fn campaign() -> Self {
        Config {
            timing: timing::Budget { envs_per_point: 4, random_points: 4 },
            lipschitz: lipschitz::Budget { pairs: 6000, segments: 150, climb: 300 },
            delay: delay::Budget { envs_per_point: 3 },
            traffic: traffic::Budget { envs_per_point: 4, random_points: 4 },
            shrink_share: 0.15,
            shrink_seconds: 300.0,
            shrink_per_class: 2,
            threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
            overrun: 5.0,
        }
    }

    /// The smaller budgets of the test suite's debug build.
    pub fn suite() -> Self {
        Config {
            timing: timing::Budget { envs_per_point: 2, random_points: 2 },
            lipschitz: lipschitz::Budget { pairs: 1500, segments: 40, climb: 100 },
            delay: delay::Budget { envs_per_point: 1 },
            traffic: traffic::Budget { envs_per_point: 1, random_points: 1 },
            shrink_share: 0.25,
            shrink_seconds: 15.0,
            shrink_per_class: 1,
            threads: 2,
            overrun: 2.0,
        }
    }
}

const ENGINES: [Engine; 4] = [Engine::Timing, Engine::Lipschitz, Engine::Delay, Engine::Traffic];

/// The seed of the `k`-th case of `engine` in a campaign of `seed`.
pub fn case_seed(seed: u64, engine: Engine, k: u64) -> u64 {
    let e = ENGINES.iter().position(|x| *x == engine).unwrap_or(0) as u64;
    selftrig::seeded::SplitMix64(seed.wrapping_mul(0x9e37_79b9).wrapping_add(e << 56 | k)).next_u64()
}

/// One case of `engine` from `seed`, its checks cut short at `stop`.
pub fn run_case(engine: Engine, seed: u64, cfg: &Config, stop: Instant) -> Tally {
    let start = Instant::now();
    let mut t = match engine {
        Engine::Timing => timing::check(&timing::generate(seed), &cfg.timing, seed, None, stop),
        Engine::Lipschitz => lipschitz::check(&lipschitz::generate(seed), &cfg.lipschitz, seed, None, stop),
        Engine::Delay => delay::check(&delay::generate(seed), &cfg.delay, seed, None, stop),
        Engine::Traffic => traffic::check(&timing::generate(seed), &cfg.traffic, seed, None, stop),
    };
    for f in &mut t.findings {
        f.case_seed = seed;
    }
    t.seconds = start.elapsed().as_secs_f64();
    t
}

/// The engines' cases for `seconds`, each new case going to the engine with the least time
/// spent so far (the `k`-th case of an engine always has the same seed), then the shrinking.
pub fn drive(seed: u64, seconds: f64, cfg: &Config, progress: &(dyn Fn(Engine, u64, &Tally) + Sync)) -> Summary {
    let start = Instant::now();
    let shrink = (seconds * cfg.shrink_share).min(cfg.shrink_seconds);
    let cases_end = start + Duration::from_secs_f64((seconds - shrink).max(0.0));
    let state = Mutex::new((Summary { seed, ..Summary::default() }, [0u64; ENGINES.len()], [0.0f64; ENGINES.len()]));
    std::thread::scope(|s| {
        for _ in 0..cfg.threads.max(1) {
            s.spawn(|| worker(seed, cfg, cases_end, &state, progress));
        }
    });
    let (mut summary, _, _) = state.into_inner().expect("the campaign's state");
    shrink::shrink_all(&mut summary, cfg, start + Duration::from_secs_f64(seconds));
    summary.seconds = start.elapsed().as_secs_f64();
    summary
}

/// The summary so far, the cases started per engine and the seconds spent per engine.
type State = Mutex<(Summary, [u64; ENGINES.len()], [f64; ENGINES.len()])>;

fn worker(seed: u64, cfg: &Config, end: Instant, state: &State, progress: &(dyn Fn(Engine, u64, &Tally) + Sync)) {
    while Instant::now() < end {
        let (engine, k) = {
            let mut g = state.lock().expect("the campaign's state");
            let e = (0..ENGINES.len()).min_by(|a, b| g.2[*a].total_cmp(&g.2[*b])).unwrap_or(0);
            g.1[e] += 1;
            // A case in progress counts a little, so that workers starting together take
            // different engines.
            g.2[e] += 1e-9;
            (ENGINES[e], g.1[e] - 1)
        };
        let s = case_seed(seed, engine, k);
        let t = run_case(engine, s, cfg, end + Duration::from_secs_f64(cfg.overrun));
        progress(engine, s, &t);
        let mut g = state.lock().expect("the campaign's state");
        let e = ENGINES.iter().position(|x| *x == engine).unwrap_or(0);
        g.2[e] += t.seconds;
        g.0.tally(engine).add(t);
    }
}

/// A campaign of `seconds` from `seed` with the release budgets ([`Config::campaign`]).
pub fn campaign(seed: u64, seconds: f64) -> Summary {
    drive(seed, seconds, &Config::campaign(), &|_, _, _| {})
}
