//! `design --d-max`'s `d_max` against the simulator: a robust sampler tuned by
//! `selftrig::design::tune` on the design region, its `d_max` from `design --d-max`
//! (`DesignReport::with_delays`), then the loop simulated over a `[network]` with a constant
//! delay of `d_max` and of `0.9 d_max` (and, with losses, at most `M` in a row, random and at
//! the bound), from states of the region, under every parameter corner and disturbances at
//! their bounds. The claim `L |x_applied - x(t)| <= delta` must hold at every instant (the
//! simulator's deviation, on the dense output, from the sample whose input is applied) while
//! the samples stay in the region: a run is cut at its first sample outside it.
//!
//! `d_max` rests on Lemma 1 with `M1`, `M2` estimated by simulation (as `design` does), and
//! Lemma 1's bound needs `|f(x, kappa(x_k), w)| <= L (|x_k - x| + M1 |x_k| + M2 wbar)` along
//! each hold, which `L = L_{f,u} L_{kappa,x}` and the overshoot `M1` imply only when the
//! dynamics depend on the state through the input alone (`design` says so otherwise, naming
//! the states: see `selftrig::design::drift_states`). The cases are therefore plants without
//! a drift, where `d_max` is the rule's claim to check. A violation is also run without
//! delay, and its class says whether the rule without delay already fails there.

use std::time::Instant;

use selftrig::design::{lipschitz_of, report, DesignError, TuneRequest};
use selftrig::scenario::Problem;
use selftrig::sim::network::NetworkModel;
use selftrig::sim::{Monitor, Quiet, SampleRecorder, Simulator};

use super::env::{envs, settings, status_text, Env};
use super::plant::{self, num, Mix, Plant};
use super::probe::norm;
use super::report::{Engine, Tally, Violation};
use super::rng::Rng;

/// The slack on `L |x_k - x| / delta` (the dense output at `rtol = 1e-10`).
pub const TOL: f64 = 1e-6;

/// The scenario's horizon: the runs of the continuous loop that estimate `M1` and `M2`.
pub const DESIGN_HORIZON: f64 = 30.0;

const MIX: Mix = Mix {
    classes: [0.6, 0.25, 0.1, 0.0, 0.05],
    states: [0.4, 0.4, 0.2],
    params: [0.4, 0.4, 0.2],
    dists: [0.5, 0.35, 0.15],
    terms: [0.35, 0.45, 0.2],
    radius: [0.05, 2.0],
    time_varying: 0.2,
};

/// A generated case: the plant, initial states in the region, the tuning's `delta`
/// (`L R delta_factor`) and `h_max` (`h_factor / L`), the losses, the horizon.
#[derive(Debug, Clone, PartialEq)]
pub struct DelayCase {
    pub plant: Plant,
    /// Whether the dynamics have terms without an input or a disturbance (a drift).
    pub drift: bool,
    pub x0s: Vec<Vec<f64>>,
    pub delta_factor: f64,
    pub h_factor: f64,
    pub losses: u32,
    /// The delay tuned for, as a fraction of `h_max` (`None`: the plain rule (8) when no
    /// loss; `Some(0)`: the delay-aware rule on the region at `D = 0`, tight there).
    pub tune_delay: Option<f64>,
    pub horizon: f64,
}

/// What `design --d-max` gave: the strategy block, `L`, `delta` and `d_max`.
#[derive(Debug, Clone)]
pub struct Designed {
    pub block: String,
    pub l: f64,
    pub delta: f64,
    pub d_max: f64,
    pub cap: f64,
}

pub fn generate(seed: u64) -> DelayCase {
    let mut r = Rng::new(seed);
    let mut plant = plant::generate(&mut r, &MIX);
    drop_drift(&mut plant);
    let drift = false;
    let n = plant.n;
    let big_r = plant.radius;
    let x0s = (0..5).map(|k| r.direction(n).iter().map(|v| v * big_r * if k == 0 { 1.0 - 1e-9 } else { r.range(0.2, 1.0) }).collect()).collect();
    let losses = *r.pick(&[0, 0, 0, 1, 2]);
    let delta_factor = r.log(0.005, 0.3);
    let h_factor = delta_factor * r.log(0.1, 3.0) / f64::from(1 + losses);
    let tune_delay = [None, Some(0.0), Some(r.log(1e-3, 0.3))][r.int(3)];
    DelayCase { plant, drift, x0s, delta_factor, h_factor, losses, tune_delay, horizon: r.range(0.3, 1.5) }
}

/// Keeps only the terms of the dynamics that hold an input or a disturbance and no state:
/// loops without a drift (`selftrig::design::drift_states` empty), where the field along a
/// hold changes only with the input's change, the setting where Lemma 1's bound follows from
/// `L` and `M1`.
pub fn drop_drift(p: &mut Plant) {
    let driven = |body: &str| {
        let words = plant::words(body);
        words.iter().any(|w| w.starts_with('u') || w.starts_with('w')) && !words.iter().any(|w| w.starts_with('x'))
    };
    for row in p.dynamics.iter_mut() {
        row.retain(|t| driven(&t.body));
    }
}

impl DelayCase {
    /// The scenario with `rest` (strategies, `[network]`); its horizon is the one of
    /// `design`'s estimates of `M1`, `M2` (long enough for a slow loop to settle).
    pub fn scenario(&self, rest: &str) -> String {
        self.plant.scenario(DESIGN_HORIZON, &self.x0s, rest)
    }
    fn problem(&self, rest: &str) -> Result<Problem, String> {
        self.plant.problem(DESIGN_HORIZON, &self.x0s, rest)
    }
    fn network(&self, d: f64) -> String {
        let drop = if self.losses > 0 { format!("dropout = {{ p = 0.5, max_consecutive = {} }}\n", self.losses) } else { String::new() };
        format!("\n[network]\ndelay = {}\n{drop}", num(d))
    }
    pub fn command(&self) -> String {
        let losses = if self.losses > 0 { format!(" --losses {}", self.losses) } else { String::new() };
        format!("selftrig design case.toml --radius {} --delay{losses}  (then: selftrig verify case.toml)", num(self.plant.radius))
    }

    /// Tune and design: the strategy and its `d_max`, or why not.
    pub fn design(&self) -> Result<Designed, String> {
        let big_r = self.plant.radius;
        let p0 = self.problem("")?;
        if !selftrig::design::drift_states(&p0.model).is_empty() {
            return Err("the dynamics depend on the state directly (design names it: not a d_max to check)".into());
        }
        let lip = lipschitz_of(&p0, big_r).map_err(|e| class("L", &e))?;
        let l = lip.l.upper;
        let req = TuneRequest {
            delta: l * big_r * self.delta_factor,
            h_max: self.h_factor / l,
            radius: Some(big_r),
            losses: (self.losses > 0).then_some(self.losses),
            delay: self.tune_delay.map(|f| f * self.h_factor / l),
            ..TuneRequest::default()
        };
        let tuned = selftrig::design::tune(&p0, &req).map_err(|e| class("tune", &e))?;
        let block = format!("\n{}", tuned.strategy_block);
        let p1 = self.problem(&block)?;
        let rep = report(&p1, big_r, 1, None).and_then(|r| r.with_delays(&p1, None, self.losses)).map_err(|e| class("design", &e))?;
        let d = rep.robust.first().ok_or("design: no robust strategy")?;
        let delay = d.delay.ok_or("design: no delay design (no delta)")?;
        let d_max = delay.d_max.ok_or("design --d-max: the rule fails at D = 0")?;
        let delta = d.constants.delta.ok_or("design: no delta")?.value;
        Ok(Designed { block, l: d.constants.l.value, delta, d_max, cap: delay.cap })
    }
}

/// An error's class: the step and the gist of its message.
fn class(step: &str, e: &DesignError) -> String {
    format!("{step}: {}", super::report::gist(&e.to_string()))
}

/// How much each case simulates.
#[derive(Debug, Clone, Copy)]
pub struct Budget {
    /// Environments per initial state (rotating; the first state gets every one).
    pub envs_per_point: usize,
}

/// Checks `case` (with `focus`, only that initial state); no new run starts after `stop`.
pub fn check(case: &DelayCase, budget: &Budget, seed: u64, focus: Option<&[f64]>, stop: Instant) -> Tally {
    let mut t = Tally { cases: 1, ..Tally::default() };
    let d = match case.design() {
        Ok(d) => d,
        Err(why) => {
            t.refuse(&why);
            return t;
        }
    };
    t.results = 1;
    let mut r = Rng::new(seed);
    let all = envs(&case.plant, &mut r);
    let x0s: Vec<Vec<f64>> = focus.map_or_else(|| case.x0s.clone(), |x| vec![x.to_vec()]);
    for frac in [1.0, 0.9] {
        t.claims += 1;
        let delay = d.d_max * frac;
        let Ok(p) = case.problem(&format!("{}{}", d.block, case.network(delay))) else {
            t.refuse("the network scenario is refused");
            continue;
        };
        let cx = Cx { case, d: &d, p: &p, delay };
        let mut worst: Option<f64> = None;
        for (i, x0) in x0s.iter().enumerate() {
            let k = if i == 0 { all.len() } else { budget.envs_per_point.min(all.len()) };
            for j in (0..k).take_while(|_| Instant::now() < stop) {
                let w = cx.run_all(x0, &all[(i * k + j) % all.len()], (i * 100 + j) as u64, &mut t);
                worst = max(worst, w);
            }
        }
        t.tightness.extend(worst);
    }
    t
}

struct Cx<'a> {
    case: &'a DelayCase,
    d: &'a Designed,
    p: &'a Problem,
    delay: f64,
}

impl Cx<'_> {
    /// One state and environment over the network as written and at its bounds: the
    /// largest ratio.
    fn run_all(&self, x0: &[f64], env: &Env, job: u64, t: &mut Tally) -> Option<f64> {
        let net = self.p.network.clone().expect("a [network]");
        let nets: Vec<NetworkModel> = std::iter::once(net.clone()).chain(net.at_bounds()).collect();
        let mut worst: Option<f64> = None;
        for (k, n) in nets.iter().enumerate() {
            t.checks += 1;
            match self.ratio(x0, env, Some(n), job) {
                Err(why) => t.skip(&why),
                Ok((ratio, at)) => {
                    worst = max(worst, Some(ratio));
                    if ratio > 1.0 + TOL {
                        let v = self.violation(x0, env, Some(n), k == 1, job, ratio, at);
                        t.findings.push(super::finding(
                            v,
                            0,
                            &self.case.command(),
                            &self.case.scenario(&format!("{}{}", self.d.block, self.case.network(self.delay))),
                        ));
                    }
                }
            }
        }
        worst
    }

    /// `L max |x_applied - x| / delta` of one run, cut at its first sample outside the
    /// region, and the instant of the maximum.
    fn ratio(&self, x0: &[f64], env: &Env, net: Option<&NetworkModel>, job: u64) -> Result<(f64, f64), String> {
        let horizon = self.case.horizon;
        let mut end = horizon;
        for pass in 0..2 {
            let set = settings(self.p, end, self.p.settings.tolerances.atol, 200_000);
            let bounds: Vec<f64> = self.case.plant.dists.iter().map(|d| d.bound).collect();
            let dist = env.disturbances(&bounds, horizon, horizon);
            let path = env.path(horizon);
            let sim = Simulator { system: &self.p.model, disturbances: &dist, actual: &env.path[0].1, nominal: &self.p.nominal, settings: &set };
            let strategy = &self.p.strategies[0].strategy;
            let monitor = Monitor { rule: None, parameter_path: &path };
            let mut rec = SampleRecorder::default();
            let r = if pass == 0 {
                sim.run_on_network(strategy, x0, &mut rec, &monitor, net.map(|n| (n, job)))
            } else {
                sim.run_on_network(strategy, x0, &mut Quiet, &monitor, net.map(|n| (n, job)))
            };
            let out = rec.samples.iter().find(|(_, x)| norm(x) > self.case.plant.radius).map(|s| s.0);
            match out {
                Some(t_out) if pass == 0 && t_out > 0.0 => end = t_out,
                Some(_) if pass == 0 => return Err("x0 outside the region".into()),
                _ if !r.status.is_ok() => return Err(status_text(&r.status)),
                _ => return Ok((self.d.l * r.max_deviation / self.d.delta, r.max_deviation_t)),
            }
        }
        Err("unreachable".into())
    }

    #[allow(clippy::too_many_arguments)]
    fn violation(&self, x0: &[f64], env: &Env, net: Option<&NetworkModel>, bounds: bool, job: u64, ratio: f64, at: f64) -> Violation {
        let plain = net.map(|n| NetworkModel { delay: selftrig::sim::network::Delay::Constant(0.0), ..n.clone() });
        let without = self.ratio(x0, env, plain.as_ref(), job).map_or(f64::NAN, |r| r.0);
        let plant = if self.case.drift { "a plant with a drift" } else { "a plant driven by its input and disturbance only" };
        let class = if without > 1.0 + TOL {
            format!("L |x_k - x| > delta already without delay, on {plant} (rule (8) with the estimated M1, M2)")
        } else {
            format!("L |x_k - x| > delta at a delay d_max allows (not without delay), on {plant}")
        };
        Violation {
            engine: Engine::Delay,
            class,
            detail: format!(
                "d_max = {:e} s (h(R) = {:e} s), delay simulated {:e} s{}: L max |x_applied - x| / delta = {ratio:.9} at t = {at:e} s (L = {:e}, delta = {:e}); without delay: {without:.9}",
                self.d.d_max,
                self.d.cap,
                self.delay,
                if bounds { ", losses at the bound" } else { "" },
                self.d.l,
                self.d.delta
            ),
            witness: format!("x0 = {:?} (|x0| = {:e}, R = {}), network job {job}; {}", x0, norm(x0), num(self.case.plant.radius), env.describe(&self.case.plant, self.case.horizon)),
            point: x0.to_vec(),
        }
    }
}

/// The larger of two optional numbers.
fn max(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(x), Some(y)) => Some(x.max(y)),
        (x, None) => x,
        (None, y) => y,
    }
}
