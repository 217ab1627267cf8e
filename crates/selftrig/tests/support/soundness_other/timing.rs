//! `certify --timing` against the simulator: for every region of the table, no `x_k` of the
//! box fires the rule before `tau_lo`, and every one has fired by `tau_hi` (when given),
//! under every parameter corner and bang-bang disturbances at the bounds.
//!
//! The states of a box are its corners, face centres, centre and random points, and for the
//! relative rule on a box holding the origin its corners scaled by 1e-2, 1e-4 and 1e-6. A
//! check runs the library's `event` strategy with the rule from `x_k` up to the region's
//! `tau_hi` (or `2 tau_lo`) and reads the first event; a first event before `tau_lo`, or none
//! by `tau_hi`, is confirmed by the deviation monitor along one hold of `tau_lo` (ratio above
//! `1 + TOL`) or `tau_hi` (ratio below `1 - TOL`) before it counts. A run that stops
//! (a non-finite value, or divergence) before `tau_lo` is a violation too: the table's
//! enclosure claims the plant defined and the deviation bounded there.

use std::time::Instant;

use rayon::prelude::*;
use selftrig::certify::timing::{timing_table, TimingOptions};
use selftrig::certify::Claim;
use selftrig::scenario::Problem;
use selftrig::strategy::region::Region;
use selftrig::strategy::EventRule;

use super::env::{envs, Env, Fired, Trial};
use super::plant::{self, num, Mix, Plant};
use super::probe;
use super::report::{Engine, Tally, Violation};
use super::rng::Rng;

/// The slack on a simulated ratio `|x_k - x| / allowed` (the dense output at `rtol = 1e-10`
/// and an absolute tolerance a millionth of the allowed deviation).
pub const TOL: f64 = 1e-6;

/// The rule a table is made for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RuleSpec {
    Lebesgue(f64),
    Relative(f64),
}

/// A generated timing case: the plant (radius included), the rule, the table's options.
#[derive(Debug, Clone, PartialEq)]
pub struct TimingCase {
    pub plant: Plant,
    pub rule: RuleSpec,
    pub depth: u32,
    pub cap: f64,
}

/// How much each case checks.
#[derive(Debug, Clone, Copy)]
pub struct Budget {
    /// Environments per sampled state (rotating through all of them; the box's farthest
    /// corner gets every one).
    pub envs_per_point: usize,
    /// Random points per box, besides corners, face centres and the centre.
    pub random_points: usize,
}

const MIX: Mix = Mix {
    classes: [0.45, 0.2, 0.2, 0.05, 0.1],
    states: [0.35, 0.4, 0.25],
    params: [0.4, 0.4, 0.2],
    dists: [0.5, 0.35, 0.15],
    terms: [0.3, 0.45, 0.25],
    radius: [1e-2, 3.0],
    time_varying: 0.25,
};

impl TimingCase {
    pub fn claim(&self) -> Claim {
        match self.rule {
            RuleSpec::Lebesgue(d) => Claim::Deviation { limit: d },
            RuleSpec::Relative(c) => Claim::Relative { c },
        }
    }
    pub fn event_rule(&self) -> EventRule {
        self.claim().rule()
    }
    pub fn options(&self) -> TimingOptions {
        TimingOptions { depth: self.depth, cap: self.cap, order: 4, ..TimingOptions::new(self.plant.radius) }
    }
    pub fn toml(&self) -> String {
        self.plant.scenario(1.0, &[], "")
    }
    pub fn problem(&self) -> Result<Problem, String> {
        self.plant.problem(1.0, &[], "")
    }
    pub fn command(&self) -> String {
        let rule = match self.rule {
            RuleSpec::Lebesgue(d) => format!("lebesgue:{}", num(d)),
            RuleSpec::Relative(c) => format!("relative:{}", num(c)),
        };
        format!("selftrig certify case.toml --radius {} --timing --rule {rule} --depth {} --cap {}", num(self.plant.radius), self.depth, num(self.cap))
    }
}

/// A random case from `seed`: the rule's size and the cap are aimed, from the plant's
/// sampled `max |f|`, at events well inside the cap.
pub fn generate(seed: u64) -> TimingCase {
    let mut r = Rng::new(seed);
    let plant = plant::generate(&mut r, &MIX);
    let big_r = plant.radius;
    let f_max = plant.problem(1.0, &[], "").map_or(1.0, |p| probe::f_max(&p, big_r, &mut r));
    let k = r.log(0.5, 20.0);
    let (rule, cap) = if r.chance(0.5) {
        let d = big_r * r.log(1e-3, 0.3);
        (RuleSpec::Lebesgue(d), k * d / f_max)
    } else {
        let c = r.log(0.02, 0.5);
        (RuleSpec::Relative(c), k * c * big_r / f_max)
    };
    let depth = match plant.n {
        1 => 2 + r.int(4),
        2 => 1 + r.int(3),
        _ => 1 + r.int(2),
    } as u32;
    TimingCase { plant, rule, depth, cap: cap.clamp(1e-9, 1e6) }
}

/// Checks `case`'s table (with `focus`, a state, only the regions holding it, from it);
/// no new run starts after `stop`.
pub fn check(case: &TimingCase, budget: &Budget, seed: u64, focus: Option<&[f64]>, stop: Instant) -> Tally {
    let mut tally = Tally { cases: 1, ..Tally::default() };
    let p = match case.problem() {
        Ok(p) => p,
        Err(_) => {
            tally.refuse("the scenario is refused");
            return tally;
        }
    };
    let t = match timing_table(&p, case.claim(), &case.options()) {
        Ok(t) => t,
        Err(e) => {
            tally.refuse(&refusal(&e.to_string()));
            return tally;
        }
    };
    tally.results = 1;
    let mut r = Rng::new(seed);
    let all = envs(&case.plant, &mut r);
    let regions: Vec<(&Region, u64)> = t.table.regions.iter().filter(|g| focus.is_none_or(|x| holds(g, x))).map(|g| (g, r.seed())).collect();
    let cx = Cx { case, problem: &p, envs: &all, budget, rule: case.event_rule(), stop };
    let tallies: Vec<Tally> = regions.par_iter().map(|(g, s)| cx.region(g, *s, focus)).collect();
    for x in tallies {
        tally.add(x);
    }
    tally.cases = 1;
    tally.results = 1;
    tally
}

/// A refusal's message as a class.
fn refusal(msg: &str) -> String {
    format!("no table: {}", super::report::gist(msg))
}

fn holds(g: &Region, x: &[f64]) -> bool {
    x.iter().enumerate().all(|(i, v)| g.lower[i] <= *v && *v <= g.upper[i])
}

struct Cx<'a> {
    case: &'a TimingCase,
    problem: &'a Problem,
    envs: &'a [Env],
    budget: &'a Budget,
    rule: EventRule,
    stop: Instant,
}

impl Cx<'_> {
    /// Every sampled state of the region, each under its share of the environments.
    fn region(&self, g: &Region, seed: u64, focus: Option<&[f64]>) -> Tally {
        let mut t = Tally { claims: 1, ..Tally::default() };
        let mut r = Rng::new(seed);
        let mut points = match focus {
            Some(x) => vec![x.to_vec()],
            None => super::points::box_points(&g.lower, &g.upper, self.budget.random_points, &mut r),
        };
        if matches!(self.case.rule, RuleSpec::Relative(_)) {
            points.extend(super::points::near_origin(&g.lower, &g.upper));
            points.retain(|x| probe::norm(x) > 0.0);
        }
        let e = self.envs.len();
        let mut worst: Option<f64> = None;
        for (i, x) in points.iter().enumerate() {
            let k = if i == 0 || focus.is_some() { e } else { self.budget.envs_per_point.min(e) };
            for j in 0..k {
                if Instant::now() >= self.stop {
                    break;
                }
                let env = &self.envs[(i * k + j) % e];
                if let Some(a) = self.point(g, x, env, &mut t) {
                    worst = Some(worst.map_or(g.tau_lo / a, |w| w.max(g.tau_lo / a)));
                }
            }
        }
        t.tightness.extend(worst);
        t.findings = one_per_class(std::mem::take(&mut t.findings), self.case.plant.radius);
        t
    }

    /// One state under one environment: the first event, when the run to `tau_hi` (or
    /// `2 tau_lo`) sees one.
    fn point(&self, g: &Region, xk: &[f64], env: &Env, t: &mut Tally) -> Option<f64> {
        let t_ref = g.tau_hi.unwrap_or(2.0 * g.tau_lo);
        let trial = Trial { problem: self.problem, plant: &self.case.plant, env, t_ref, atol: self.atol(xk) };
        t.checks += 1;
        let fired = trial.first_event(&self.rule, xk, t_ref * (1.0 + 1e-6));
        let event = match fired {
            Fired::At(a) => Some(a),
            _ => None,
        };
        let late = |at: Option<f64>| g.tau_hi.is_some_and(|h| at.is_none_or(|a| a > h));
        let found = match fired {
            Fired::At(a) if a < g.tau_lo => self.confirm_lo(&trial, g, xk, a),
            Fired::At(a) if late(Some(a)) => self.confirm_hi(&trial, g, xk),
            Fired::Never if late(None) => self.confirm_hi(&trial, g, xk),
            Fired::Stopped { t: at, word, what } => {
                t.skip(&what);
                self.stopped(&trial, g, xk, at, word, &what)
            }
            _ => None,
        };
        if let Some(v) = found {
            t.findings.push(super::finding(v, 0, &self.case.command(), &self.case.toml()));
        }
        event
    }

    /// The absolute tolerance of a run from `x_k`: a millionth of the allowed deviation.
    fn atol(&self, xk: &[f64]) -> f64 {
        let allowed = match self.case.rule {
            RuleSpec::Lebesgue(d) => d,
            RuleSpec::Relative(c) => c * probe::norm(xk),
        };
        (1e-12 * allowed.min(1.0)).max(1e-300)
    }

    fn witness(&self, trial: &Trial<'_>, g: &Region, xk: &[f64]) -> String {
        let v: Vec<String> = xk.iter().map(|a| num(*a)).collect();
        let inside = if probe::norm(xk) <= self.case.plant.radius { "inside" } else { "outside" };
        format!(
            "x_k = [{}] (|x_k| = {:e}, {inside} the ball) in the region [{:?}, {:?}]; {}",
            v.join(", "),
            probe::norm(xk),
            g.lower,
            g.upper,
            trial.env.describe(&self.case.plant, trial.t_ref)
        )
    }

    /// The event came before `tau_lo`: the ratio along a hold of `tau_lo`.
    fn confirm_lo(&self, trial: &Trial<'_>, g: &Region, xk: &[f64], at: f64) -> Option<Violation> {
        let (ratio, when) = trial.hold_ratio(&self.rule, xk, g.tau_lo).ok()?;
        (ratio > 1.0 + TOL).then(|| Violation {
            engine: Engine::Timing,
            class: "the rule fires before tau_lo".into(),
            detail: format!(
                "tau_lo = {:e} s, simulated first event at {at:e} s; along a hold of tau_lo the rule's ratio reaches {ratio:.9} at t = {when:e} s",
                g.tau_lo
            ),
            witness: self.witness(trial, g, xk),
            point: xk.to_vec(),
        })
    }

    /// No event by `tau_hi`: the ratio along a hold of `tau_hi`.
    fn confirm_hi(&self, trial: &Trial<'_>, g: &Region, xk: &[f64]) -> Option<Violation> {
        let hi = g.tau_hi?;
        let (ratio, when) = trial.hold_ratio(&self.rule, xk, hi).ok()?;
        (ratio < 1.0 - TOL).then(|| Violation {
            engine: Engine::Timing,
            class: "the rule has not fired by tau_hi".into(),
            detail: format!(
                "tau_hi = {hi:e} s (tau_lo = {:e} s); along a hold of tau_hi the rule's ratio stays at most {ratio:.9} (at t = {when:e} s)",
                g.tau_lo
            ),
            witness: self.witness(trial, g, xk),
            point: xk.to_vec(),
        })
    }

    /// A run that stopped without an event: a violation when, before `tau_lo`, the plant is
    /// not defined (a non-finite value) or the state diverges, where the table's enclosure
    /// claims a bounded deviation.
    fn stopped(&self, trial: &Trial<'_>, g: &Region, xk: &[f64], at: f64, word: &str, why: &str) -> Option<Violation> {
        let undefined = (word == "failed" && [" is NaN", " is inf", " is -inf"].iter().any(|k| why.contains(k))) || word == "diverged";
        (undefined && at < g.tau_lo).then(|| Violation {
            engine: Engine::Timing,
            class: "a box of the table where the simulated run stops (undefined or diverging) before tau_lo".into(),
            detail: format!("tau_lo = {:e} s, but the simulated run ends {why}", g.tau_lo),
            witness: self.witness(trial, g, xk),
            point: xk.to_vec(),
        })
    }
}

/// One finding per class of a region: the first whose state is in the ball, else the first.
fn one_per_class(found: Vec<super::Finding>, radius: f64) -> Vec<super::Finding> {
    let mut out: Vec<super::Finding> = Vec::new();
    for f in found {
        let inside = probe::norm(&f.violation.point) <= radius;
        match out.iter_mut().find(|g| g.violation.class == f.violation.class) {
            None => out.push(f),
            Some(g) if inside && probe::norm(&g.violation.point) > radius => *g = f,
            Some(_) => {}
        }
    }
    out
}
