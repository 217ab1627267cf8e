//! The plant's environments a check simulates: a parameter value (every corner of the
//! ranges, an interior point, and paths between corners for time-varying parameters) and a
//! disturbance signal at its bounds (every sign pattern, constant or switching once).

use selftrig::model::{Channel, Disturbances, Segment};
use selftrig::scenario::Problem;
use selftrig::sim::{Monitor, SampleRecorder, Settings, Simulator, Status};
use selftrig::strategy::{EventRule, Strategy};

use super::plant::{num, Plant};
use super::rng::Rng;

/// One environment; its times are fractions of a reference time ([`Trial::t_ref`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Env {
    /// `(from, eta)` pieces, the first at 0 (one piece: constant parameters).
    pub path: Vec<(f64, Vec<f64>)>,
    /// The sign of each disturbance at the start (each at its bound).
    pub signs: Vec<f64>,
    /// When every disturbance flips sign, if it does.
    pub flip: Option<f64>,
}

impl Env {
    /// The disturbance signals over `[0, 2 max(t_ref, horizon))`, switching at fractions
    /// of `t_ref`.
    pub fn disturbances(&self, bounds: &[f64], t_ref: f64, horizon: f64) -> Disturbances {
        let end = 2.0 * t_ref.max(horizon);
        let channels = bounds
            .iter()
            .zip(&self.signs)
            .map(|(b, s)| {
                let segments = match self.flip {
                    None => vec![Segment { from: 0.0, to: end, value: s * b }],
                    Some(f) => vec![Segment { from: 0.0, to: f * t_ref, value: s * b }, Segment { from: f * t_ref, to: end, value: -s * b }],
                };
                Channel { bound: *b, segments }
            })
            .collect();
        Disturbances { channels }
    }

    /// The parameter path, its times fractions of `t_ref` (empty when constant: the
    /// simulator's `actual`).
    pub fn path(&self, t_ref: f64) -> Vec<(f64, Vec<f64>)> {
        if self.path.len() < 2 {
            return Vec::new();
        }
        self.path.iter().map(|(f, eta)| (f * t_ref, eta.clone())).collect()
    }

    /// In words, for a witness, its times fractions of `t_ref`.
    pub fn describe(&self, plant: &Plant, t_ref: f64) -> String {
        let names: Vec<&str> = plant.params.iter().map(|p| p.name.as_str()).collect();
        let at = |eta: &[f64]| names.iter().zip(eta).map(|(n, v)| format!("{n} = {}", num(*v))).collect::<Vec<_>>().join(", ");
        let mut s = match self.path.len() {
            0 => String::new(),
            1 => at(&self.path[0].1),
            _ => self.path.iter().map(|(f, eta)| format!("from t = {}: {}", num(f * t_ref), at(eta))).collect::<Vec<_>>().join("; "),
        };
        for (d, sign) in plant.dists.iter().zip(&self.signs) {
            let v = sign * d.bound;
            let flip = self.flip.map_or(String::new(), |f| format!(" until t = {}, then {}", num(f * t_ref), num(-v)));
            s += &format!("{}{} = {}{flip}", if s.is_empty() { "" } else { "; " }, d.name, num(v));
        }
        if s.is_empty() {
            "no parameter, no disturbance".into()
        } else {
            s
        }
    }
}

/// The environments of `plant`: every parameter corner with every disturbance sign pattern,
/// an interior parameter point with a switching disturbance, and (for time-varying
/// parameters) paths alternating between corners.
pub fn envs(plant: &Plant, r: &mut Rng) -> Vec<Env> {
    let nw = plant.dists.len();
    let signs: Vec<Vec<f64>> = (0..1usize << nw).map(|c| (0..nw).map(|k| if (c >> k) & 1 == 0 { 1.0 } else { -1.0 }).collect()).collect();
    let corners = plant.corners();
    let mut out = Vec::new();
    for eta in &corners {
        for s in &signs {
            out.push(Env { path: vec![(0.0, eta.clone())], signs: s.clone(), flip: None });
        }
    }
    let inner: Vec<f64> = plant.params.iter().map(|p| r.range(p.range[0], p.range[1])).collect();
    let s: Vec<f64> = (0..nw).map(|_| r.sign()).collect();
    out.push(Env { path: vec![(0.0, inner)], signs: s, flip: (nw > 0).then(|| r.range(0.2, 0.8)) });
    if plant.params.iter().any(|p| p.time_varying) {
        for _ in 0..2 {
            let a = corners[r.int(corners.len())].clone();
            let b: Vec<f64> = plant.params.iter().zip(&a).map(|(p, v)| if p.time_varying { p.range[0] + p.range[1] - v } else { *v }).collect();
            let cut = r.range(0.2, 0.6);
            let path = vec![(0.0, a.clone()), (cut, b), (cut + 0.3, a)];
            out.push(Env { path, signs: (0..nw).map(|_| r.sign()).collect(), flip: None });
        }
    }
    out
}

/// The settings of a check's run: the scenario's, with the horizon, the absolute tolerance
/// and the step cap given.
pub fn settings(problem: &Problem, horizon: f64, atol: f64, max_steps: u64) -> Settings {
    let mut s = problem.settings.clone();
    s.horizon = horizon;
    s.tolerances.atol = atol;
    s.max_steps = max_steps;
    s
}

/// The step cap of a run over one hold (a plant that chatters at a jump stops `failed`, and
/// the check is skipped).
pub const HOLD_STEPS: u64 = 20_000;

/// What a run of the rule from `x_k` found.
pub enum Fired {
    /// The first event, at this time.
    At(f64),
    /// No event up to the horizon.
    Never,
    /// The run stopped at `t` before the horizon without an event (`failed`, `diverged` or
    /// `zeno`, with the reason).
    Stopped { t: f64, word: &'static str, what: String },
}

/// Runs of one environment whose switching times are fractions of `t_ref`, the same for
/// every run of it, whatever its horizon.
pub struct Trial<'a> {
    pub problem: &'a Problem,
    pub plant: &'a Plant,
    pub env: &'a Env,
    pub t_ref: f64,
    pub atol: f64,
}

impl Trial<'_> {
    fn dist(&self, horizon: f64) -> Disturbances {
        let bounds: Vec<f64> = self.plant.dists.iter().map(|d| d.bound).collect();
        self.env.disturbances(&bounds, self.t_ref, horizon)
    }

    /// The first time `rule` fires from `x_k` (an `event` strategy with the rule), up to
    /// `horizon`.
    pub fn first_event(&self, rule: &EventRule, xk: &[f64], horizon: f64) -> Fired {
        let dist = self.dist(horizon);
        let set = settings(self.problem, horizon, self.atol, HOLD_STEPS);
        let path = self.env.path(self.t_ref);
        let sim = Simulator { system: &self.problem.model, disturbances: &dist, actual: &self.env.path[0].1, nominal: &self.problem.nominal, settings: &set };
        let mut rec = SampleRecorder::default();
        let r = sim.run_monitored(&Strategy::Event(rule.clone()), xk, &mut rec, &Monitor { rule: None, parameter_path: &path });
        match (rec.samples.get(1), &r.status) {
            (Some((t, _)), _) => Fired::At(*t),
            (None, Status::Ok) => Fired::Never,
            (None, s) => Fired::Stopped { t: r.t_end, word: s.word(), what: status_text(s) },
        }
    }

    /// The first sample after `x_k` of an `event` strategy with `rule`, up to `horizon`: its
    /// time and state (`None` when the run ends without one).
    pub fn next_sample(&self, rule: &EventRule, xk: &[f64], horizon: f64) -> Option<(f64, Vec<f64>)> {
        let dist = self.dist(horizon);
        let set = settings(self.problem, horizon, self.atol, HOLD_STEPS);
        let path = self.env.path(self.t_ref);
        let sim = Simulator { system: &self.problem.model, disturbances: &dist, actual: &self.env.path[0].1, nominal: &self.problem.nominal, settings: &set };
        let mut rec = SampleRecorder::default();
        sim.run_monitored(&Strategy::Event(rule.clone()), xk, &mut rec, &Monitor { rule: None, parameter_path: &path });
        rec.samples.get(1).cloned()
    }

    /// The largest `|x_k - x| / allowed` of `rule` over one hold of `tau` from `x_k`, and its
    /// instant (the simulator's deviation monitor, on the dense output); `Err` when the run
    /// does not reach `tau`.
    pub fn hold_ratio(&self, rule: &EventRule, xk: &[f64], tau: f64) -> Result<(f64, f64), String> {
        let dist = self.dist(tau);
        let set = settings(self.problem, tau, self.atol, HOLD_STEPS);
        let path = self.env.path(self.t_ref);
        let sim = Simulator { system: &self.problem.model, disturbances: &dist, actual: &self.env.path[0].1, nominal: &self.problem.nominal, settings: &set };
        let monitor = Monitor { rule: Some(rule), parameter_path: &path };
        let r = sim.run_monitored(&Strategy::Periodic { period: 2.0 * tau }, xk, &mut selftrig::sim::Quiet, &monitor);
        if !r.status.is_ok() {
            return Err(status_text(&r.status));
        }
        let c = r.rule_check.ok_or("no rule check")?;
        Ok((c.ratio, c.t))
    }
}

/// A status in words: its word, time and reason.
pub fn status_text(s: &Status) -> String {
    match s {
        Status::Ok => "ok".into(),
        Status::Diverged { t, reason } => format!("diverged at t = {t:e}{}", reason.as_ref().map_or(String::new(), |r| format!(": {r}"))),
        Status::Zeno { t, reason } => format!("zeno at t = {t:e}: {reason}"),
        Status::Failed { t, reason } => format!("failed at t = {t:e}: {reason}"),
    }
}
