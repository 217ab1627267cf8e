//! `traffic --kind timing` against the simulator: from sampled states of every cell with a
//! window, under every environment of the plant (parameter corners and paths, disturbances at
//! their bounds), the next sample of the `event` strategy falls, at a time inside the cell's
//! window, in a cell the model lists as a successor; or the model says the cell's next state
//! may leave the cells.
//!
//! The cases are those of [`super::timing`] (a generated plant, a Lebesgue or relative rule,
//! the bisection depth and the cap). A next state outside every listed cell counts when it is
//! farther from them than [`DIST_TOL`] (relative to `|x|`, the dense output's error at
//! `rtol = 1e-10` being far below); an interval outside the window when it is off by more
//! than `1e-6` of it. A run that stops before the window is left to the timing engine.

use std::time::Instant;

use rayon::prelude::*;
use selftrig::scenario::Problem;
use selftrig::strategy::EventRule;
use selftrig::traffic::timing::{Cell, TimingTraffic};
use selftrig::traffic::{build, Kind, Model, TrafficOptions, Undecided};

use super::env::{envs, Env, Trial};
use super::probe;
use super::report::{Engine, Tally, Violation};
use super::rng::Rng;
use super::timing::{RuleSpec, TimingCase};

/// How far (relative to `max(|x_next|, 1e-300)`) a next state may lie outside the listed
/// cells before it counts.
pub const DIST_TOL: f64 = 1e-7;

/// How much each case checks.
#[derive(Debug, Clone, Copy)]
pub struct Budget {
    /// Environments per sampled state (the farthest corner gets every one).
    pub envs_per_point: usize,
    /// Random points per cell, besides corners, face centres and the centre.
    pub random_points: usize,
}

/// The scenario's text for a case: the plant with the `event` strategy of its rule.
fn toml(case: &TimingCase) -> String {
    let rule = match case.rule {
        RuleSpec::Lebesgue(d) => format!("rule = \"lebesgue\"\ndelta = {}", super::plant::num(d)),
        RuleSpec::Relative(c) => format!("rule = \"relative\"\nc = {}", super::plant::num(c)),
    };
    case.plant.scenario(1.0, &[], &format!("\n[[strategy]]\nname = \"event\"\nkind = \"event\"\n{rule}\n"))
}

fn command(case: &TimingCase) -> String {
    format!(
        "selftrig traffic case.toml --strategy event --kind timing --radius {} --bisections {} --cap {}",
        super::plant::num(case.plant.radius),
        case.depth,
        super::plant::num(case.cap)
    )
}

/// Builds `case`'s scenario and timing abstraction.
pub fn model(case: &TimingCase) -> Result<(Problem, TimingTraffic), String> {
    let p = selftrig::scenario::from_str(&toml(case), "case.toml").map_err(|_| "the scenario is refused".to_string())?;
    let o = TrafficOptions { kind: Some(Kind::Timing), radius: Some(case.plant.radius), bisections: case.depth, cap: case.cap, ..TrafficOptions::default() };
    match build(&p, "event", &o) {
        Ok(Model::Timing(t)) => Ok((p, t)),
        Ok(Model::Petc(_)) => Err("a petc model".into()),
        Err(e) => Err(format!("no model: {}", super::report::gist(&e.to_string()))),
    }
}

/// Checks `case`'s timing abstraction (with `focus`, a state, only the cells holding it);
/// no new run starts after `stop`.
pub fn check(case: &TimingCase, budget: &Budget, seed: u64, focus: Option<&[f64]>, stop: Instant) -> Tally {
    let (p, t) = match model(case) {
        Ok(m) => m,
        Err(why) => {
            let mut tally = Tally { cases: 1, ..Tally::default() };
            tally.refuse(&why);
            return tally;
        }
    };
    check_model(case, &p, &t, budget, seed, focus, stop)
}

/// Checks the model `t` of `case` (scenario `p`) by simulation: what [`check`] does once the
/// model is built (a test hands it a model with a successor removed, which must be found).
pub fn check_model(case: &TimingCase, p: &Problem, t: &TimingTraffic, budget: &Budget, seed: u64, focus: Option<&[f64]>, stop: Instant) -> Tally {
    let mut tally = Tally { cases: 1, results: 1, ..Tally::default() };
    let mut r = Rng::new(seed);
    let all = envs(&case.plant, &mut r);
    let rule = case.claim().rule();
    let cx = Cx { case, problem: p, model: t, envs: &all, budget, rule, stop };
    let cells: Vec<(&Cell, u64)> = t.regions.iter().filter(|c| c.window.is_some() && focus.is_none_or(|x| inside(c, x, 0.0))).map(|c| (c, r.seed())).collect();
    for x in cells.par_iter().map(|(c, s)| cx.cell(c, *s, focus)).collect::<Vec<Tally>>() {
        tally.add(x);
    }
    tally.cases = 1;
    tally.results = 1;
    tally
}

/// Whether `x` lies in the cell, widened by `slack` on every side.
fn inside(c: &Cell, x: &[f64], slack: f64) -> bool {
    x.iter().enumerate().all(|(i, v)| c.cell.lower[i] - slack <= *v && *v <= c.cell.upper[i] + slack)
}

/// The distance from `x` to the box of a cell (0 inside).
fn distance(c: &Cell, x: &[f64]) -> f64 {
    x.iter().enumerate().map(|(i, v)| (c.cell.lower[i] - v).max(v - c.cell.upper[i]).max(0.0).powi(2)).sum::<f64>().sqrt()
}

struct Cx<'a> {
    case: &'a TimingCase,
    problem: &'a Problem,
    model: &'a TimingTraffic,
    envs: &'a [Env],
    budget: &'a Budget,
    rule: EventRule,
    stop: Instant,
}

impl Cx<'_> {
    /// Whether the model says the cell's next state may leave the cells (then any next state
    /// is allowed).
    fn may_leave(&self, id: usize) -> bool {
        self.model.undecided.iter().any(|u| matches!(u, Undecided::Cell { id: i, why } if *i == id && why.contains("leave")))
    }

    /// Every sampled state of the cell, each under its share of the environments.
    fn cell(&self, c: &Cell, seed: u64, focus: Option<&[f64]>) -> Tally {
        let mut t = Tally::default();
        if self.may_leave(c.id) {
            t.skip("a cell whose next state may leave the cells (every next state allowed)");
            return t;
        }
        t.claims = 1;
        let mut r = Rng::new(seed);
        let mut points = match focus {
            Some(x) => vec![x.to_vec()],
            None => super::points::box_points(&c.cell.lower, &c.cell.upper, self.budget.random_points, &mut r),
        };
        if matches!(self.case.rule, RuleSpec::Relative(_)) {
            points.retain(|x| probe::norm(x) > 0.0);
        }
        let e = self.envs.len();
        for (i, x) in points.iter().enumerate() {
            let k = if i == 0 || focus.is_some() { e } else { self.budget.envs_per_point.min(e) };
            for j in 0..k {
                if Instant::now() >= self.stop {
                    break;
                }
                self.point(c, x, &self.envs[(i * k + j) % e], &mut t);
            }
        }
        t
    }

    /// One state under one environment: the next sample's time and state against the model.
    fn point(&self, c: &Cell, xk: &[f64], env: &Env, t: &mut Tally) {
        let [lo, hi] = c.window.expect("a cell with a window");
        let trial = Trial { problem: self.problem, plant: &self.case.plant, env, t_ref: hi, atol: self.atol(xk) };
        t.checks += 1;
        let Some((tau, next)) = trial.next_sample(&self.rule, xk, hi * (1.0 + 1e-3)) else {
            t.skip("no sample within the window (left to the timing engine)");
            return;
        };
        let to = &self.model.transitions.iter().find(|tr| tr.from == c.id).expect("every cell with a window has its transitions").to;
        let gap = to.iter().map(|&j| distance(&self.model.regions[j], &next)).fold(f64::INFINITY, f64::min);
        let scale = probe::norm(&next).max(1e-300);
        let late = tau < lo * (1.0 - 1e-6) || tau > hi * (1.0 + 1e-6);
        let violation = if gap > DIST_TOL * scale {
            Some((
                "the next sample falls in no cell the model lists",
                format!("the next sample at {tau:e} s is {gap:e} from the listed cells {to:?}: x = {next:?}"),
            ))
        } else if late {
            Some(("the next sample falls outside the cell's window", format!("the next sample at {tau:e} s, the window [{lo:e}, {hi:e}] s")))
        } else {
            None
        };
        if let Some((class, detail)) = violation {
            let witness = format!("x_k = {xk:?} in cell {} [{:?}, {:?}]; {}", c.id, c.cell.lower, c.cell.upper, env.describe(&self.case.plant, hi));
            let v = Violation { engine: Engine::Traffic, class: class.into(), detail, witness, point: xk.to_vec() };
            t.findings.push(super::finding(v, 0, &command(self.case), &toml(self.case)));
        }
    }

    /// The absolute tolerance of a run from `x_k`: a millionth of the allowed deviation.
    fn atol(&self, xk: &[f64]) -> f64 {
        let allowed = match self.case.rule {
            RuleSpec::Lebesgue(d) => d,
            RuleSpec::Relative(c) => c * probe::norm(xk),
        };
        (1e-12 * allowed.min(1.0)).max(1e-300)
    }
}
