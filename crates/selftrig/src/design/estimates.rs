//! Simulation and sampling estimates of the design constants: `M1` (the overshoot of the
//! continuous loop), `M2` (its gain from a constant disturbance), and the ISS-Gronwall
//! sampler's `L` and `W`; all labelled estimates, not bounds.
//!
//! `M1` and `M2` rest on the continuous loop being stable on the region: a run of it that does
//! not end `ok` (it diverged, or the integrator failed) makes the peak it reached meaningless
//! as a gain. Such runs are kept ([`UnstableRun`]) and the estimate is then unavailable
//! ([`Overshoot::estimate`], [`DisturbanceGain::estimate`] give an [`Instability`]).

use std::fmt;

use crate::model::{Disturbances, Model};
use crate::seeded::{ball_points, sphere_points, SplitMix64};
use crate::sim::{Monitor, Simulator, Status};

/// A run of the continuous loop, made for an estimate, that did not end `ok`.
#[derive(Debug, Clone, PartialEq)]
pub struct UnstableRun {
    /// Its initial state.
    pub x0: Vec<f64>,
    /// Its parameters (at `t = 0` for a path of time-varying parameters).
    pub eta: Vec<f64>,
    /// Its constant disturbance (empty for `M1`, which runs without disturbance).
    pub w: Vec<f64>,
    /// How it ended.
    pub status: Status,
}

/// `(a, b, c)` with four decimals.
fn tuple(v: &[f64]) -> String {
    format!("({})", v.iter().map(|x| format!("{x:.4}")).collect::<Vec<_>>().join(", "))
}

impl fmt::Display for UnstableRun {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "x0 = {}, eta = {}", tuple(&self.x0), tuple(&self.eta))?;
        if !self.w.is_empty() {
            write!(f, ", w = {}", tuple(&self.w))?;
        }
        match &self.status {
            Status::Ok => write!(f, ": ok"),
            Status::Diverged { t, reason: None } => write!(f, ": diverged at t = {t:.4} s"),
            Status::Diverged { t, reason: Some(reason) } => write!(f, ": diverged at t = {t:.4} s ({reason})"),
            Status::Zeno { t, reason } | Status::Failed { t, reason } => {
                write!(f, ": {} at t = {t:.4} s ({reason})", self.status.word())
            }
        }
    }
}

/// The continuous loop is not stable on the region: the runs of an estimate that did not end
/// `ok`, out of `runs`.
#[derive(Debug, Clone, PartialEq)]
pub struct Instability {
    /// Runs the estimate made.
    pub runs: usize,
    /// Those that did not end `ok`, in the order they were made.
    pub unstable: Vec<UnstableRun>,
}

/// How many unstable runs [`Instability`]'s text lists.
const LISTED: usize = 3;

impl fmt::Display for Instability {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = self.unstable.len();
        write!(f, "{n} of {} runs did not end ok: ", self.runs)?;
        let listed: Vec<String> = self.unstable.iter().take(LISTED).map(ToString::to_string).collect();
        f.write_str(&listed.join("; "))?;
        if n > LISTED {
            write!(f, "; and {} more", n - LISTED)?;
        }
        Ok(())
    }
}

/// `Ok(value)` when every run ended `ok`, else the [`Instability`].
fn stable(value: f64, runs: usize, unstable: &[UnstableRun]) -> Result<f64, Instability> {
    if unstable.is_empty() {
        Ok(value)
    } else {
        Err(Instability { runs, unstable: unstable.to_vec() })
    }
}

/// Watches the largest `|x|` at the ends of accepted steps.
struct Peak(f64);
impl crate::sim::Observer for Peak {
    fn on_step(&mut self, _t: f64, x: &[f64]) {
        self.0 = self.0.max(x.iter().map(|v| v * v).sum::<f64>().sqrt());
    }
}

/// A simulation estimate of `M1` of Lemma 1 for the continuous loop without disturbance:
/// the largest `sup_t |xi(t)| / |xi_0|` over the given initial states and parameter vectors.
#[derive(Debug, Clone, PartialEq)]
pub struct Overshoot {
    /// The estimate.
    pub m1: f64,
    /// Where it is attained: initial state and parameters.
    pub x0: Vec<f64>,
    /// Parameters of the worst run.
    pub eta: Vec<f64>,
    /// Runs it rests on.
    pub runs: usize,
    /// Runs that did not end `ok`: when there is any, the continuous loop is not stable on
    /// the region and `m1` is not an estimate of anything.
    pub unstable: Vec<UnstableRun>,
}

impl Overshoot {
    /// `M1`, or why it is unavailable: runs of the continuous loop that did not end `ok`.
    pub fn estimate(&self) -> Result<f64, Instability> {
        stable(self.m1, self.runs, &self.unstable)
    }
}

/// The corners of the parameter range (all `2^np` of them; the nominal values when there is
/// no parameter).
pub fn range_corners(model: &Model) -> Vec<Vec<f64>> {
    let np = model.parameters.len();
    (0..1usize << np).map(|c| (0..np).map(|j| model.parameters[j].range[(c >> j) & 1]).collect()).collect()
}

/// A parameter case of an estimate: `(from, eta)` pieces sorted by `from`, the first at 0;
/// one piece for constant parameters, more for a path of time-varying ones.
pub type ParameterPath = Vec<(f64, Vec<f64>)>;

/// Each parameter vector as a constant [`ParameterPath`].
pub fn constant_paths(etas: &[Vec<f64>]) -> Vec<ParameterPath> {
    etas.iter().map(|eta| vec![(0.0, eta.clone())]).collect()
}

/// Seeded piecewise-constant paths of the parameters over `[0, horizon]`, as `verify` tries
/// them: pieces of seeded length in `[T/20, T/5]`, each time-varying parameter drawn
/// uniformly in its range at each piece, the others constant at a seeded value in their
/// range. None when no parameter is `time_varying`.
pub fn parameter_paths(model: &Model, horizon: f64, count: usize, seed: u64) -> Vec<ParameterPath> {
    if !model.parameters.iter().any(|p| p.time_varying) {
        return Vec::new();
    }
    let mut rng = SplitMix64(seed ^ 0x7a7b);
    let draw = |rng: &mut SplitMix64, r: [f64; 2]| r[0] + rng.uniform() * (r[1] - r[0]);
    (0..count)
        .map(|_| {
            let base: Vec<f64> = model.parameters.iter().map(|p| draw(&mut rng, p.range)).collect();
            let mut path = Vec::new();
            let mut t = 0.0;
            while t < horizon {
                let eta = model.parameters.iter().zip(&base).map(|(p, &b)| if p.time_varying { draw(&mut rng, p.range) } else { b }).collect();
                path.push((t, eta));
                t += horizon * (0.05 + 0.15 * rng.uniform());
            }
            path
        })
        .collect()
}

/// One run of the continuous loop under the parameter case `case`: its status and peak `|x|`
/// (at least `peak0`).
fn continuous_run(sim: &Simulator<'_, Model>, case: &[(f64, Vec<f64>)], x0: &[f64], peak0: f64) -> (Status, f64) {
    let monitor = Monitor { rule: None, parameter_path: if case.len() > 1 { case } else { &[] } };
    let mut peak = Peak(peak0);
    let status = sim.run_monitored(&crate::strategy::Strategy::Continuous, x0, &mut peak, &monitor).status;
    (status, peak.0)
}

/// Estimate `M1` by simulating the continuous loop (`u = kappa(x(t))`, no disturbance) from
/// every `x0` for every parameter vector in `etas`; `|x(t)|` is read at every accepted step.
/// Runs that do not end `ok` are listed in [`Overshoot::unstable`].
pub fn overshoot(model: &Model, settings: &crate::sim::Settings, x0s: &[Vec<f64>], etas: &[Vec<f64>]) -> Overshoot {
    overshoot_on(model, settings, x0s, &constant_paths(etas))
}

/// [`overshoot`] over parameter cases that may vary in time (the worst run's `eta` is its
/// case's values at `t = 0`).
pub fn overshoot_on(model: &Model, settings: &crate::sim::Settings, x0s: &[Vec<f64>], cases: &[ParameterPath]) -> Overshoot {
    let nominal = model.nominal();
    let none = Disturbances { channels: vec![crate::model::Channel { bound: 0.0, segments: Vec::new() }; model.disturbances.len()] };
    let mut best = Overshoot { m1: 1.0, x0: Vec::new(), eta: Vec::new(), runs: 0, unstable: Vec::new() };
    for case in cases {
        let eta = &case[0].1;
        let sim = Simulator { system: model, disturbances: &none, actual: eta, nominal: &nominal, settings };
        for x0 in x0s {
            let r0 = x0.iter().map(|v| v * v).sum::<f64>().sqrt();
            if r0 == 0.0 {
                continue;
            }
            let (status, peak) = continuous_run(&sim, case, x0, r0);
            best.runs += 1;
            if !status.is_ok() {
                best.unstable.push(UnstableRun { x0: x0.clone(), eta: eta.clone(), w: Vec::new(), status });
            }
            if peak / r0 > best.m1 || best.x0.is_empty() {
                best.m1 = best.m1.max(peak / r0);
                best.x0 = x0.clone();
                best.eta = eta.clone();
            }
        }
    }
    best
}

/// Estimated constants of the ISS-Gronwall sampler over the ball `|x| <= radius`.
#[derive(Debug, Clone, PartialEq)]
pub struct IssConstants {
    /// `L`: the largest induced 2-norm of `df_n/dx` (nominal parameters, input held at
    /// `kappa(x)`, no disturbance) found.
    pub l: f64,
    /// `W`: the largest `|f(eta, x, u, w) - f_n(x, u)|` found over the parameter range
    /// (corners included) and the disturbance bounds: model error plus disturbance.
    pub w: f64,
    /// Sampled states.
    pub samples: usize,
}

/// Estimate `L` and `W` of the ISS-Gronwall sampler by sampling the ball (a seeded uniform
/// sample, the sphere and the centre), the corners of the parameter range and the
/// disturbance bounds. These are sampled estimates, not bounds; `L` uses central differences
/// of the compiled field (step `1e-6 (1 + |x|)`).
pub fn iss_constants(model: &Model, dist: &Disturbances, radius: f64, samples: usize, seed: u64) -> IssConstants {
    use crate::model::System;
    let d = model.dims();
    let (n, m, nw, np) = (d.n, d.m, d.nw, d.np);
    let nominal = model.nominal();
    let mut pts = ball_points(n, samples, radius, seed);
    pts.extend(sphere_points(n, samples / 4 + 1, radius));
    pts.push(vec![0.0; n]);
    // Corners of the parameter range, and a few interior points.
    let mut etas = range_corners(model);
    let mut rng = SplitMix64(seed ^ 0x5eed);
    for _ in 0..4 {
        etas.push(model.parameters.iter().map(|p| p.range[0] + rng.uniform() * (p.range[1] - p.range[0])).collect());
    }
    let ws: Vec<Vec<f64>> =
        (0..1usize << nw).map(|c| (0..nw).map(|j| if (c >> j) & 1 == 1 { dist.channels[j].bound } else { -dist.channels[j].bound }).collect()).collect();
    let ws = if ws.is_empty() { vec![Vec::new()] } else { ws };
    let (mut l, mut wmax) = (0.0f64, 0.0f64);
    let mut z = vec![0.0; n + m + nw + np];
    let mut zc = vec![0.0; n + np];
    let (mut f0, mut fp, mut fm) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut jac = vec![0.0; n * n];
    for x in &pts {
        zc[..n].copy_from_slice(x);
        zc[n..].copy_from_slice(&nominal);
        let mut u = vec![0.0; m];
        model.control(&zc, &mut u);
        z[..n].copy_from_slice(x);
        z[n..n + m].copy_from_slice(&u);
        z[n + m..n + m + nw].fill(0.0);
        z[n + m + nw..].copy_from_slice(&nominal);
        model.field(&z, &mut f0);
        // Jacobian in x by central differences.
        for j in 0..n {
            let hstep = 1e-6 * (1.0 + x[j].abs());
            z[j] = x[j] + hstep;
            model.field(&z, &mut fp);
            z[j] = x[j] - hstep;
            model.field(&z, &mut fm);
            z[j] = x[j];
            for i in 0..n {
                jac[i * n + j] = (fp[i] - fm[i]) / (2.0 * hstep);
            }
        }
        l = l.max(crate::linalg::sigma_max(&jac, n, n));
        for eta in &etas {
            for w in &ws {
                z[n + m..n + m + nw].copy_from_slice(w);
                z[n + m + nw..].copy_from_slice(eta);
                model.field(&z, &mut fp);
                let e: f64 = fp.iter().zip(&f0).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
                wmax = wmax.max(e);
            }
        }
    }
    IssConstants { l, w: wmax, samples: pts.len() }
}

/// A simulation estimate of `M2` of Lemma 1 ([`disturbance_gain`]).
#[derive(Debug, Clone, PartialEq)]
pub struct DisturbanceGain {
    /// The estimate: the largest `sup_t |xi(t)| / wbar`.
    pub m2: f64,
    /// Runs it rests on.
    pub runs: usize,
    /// Runs that did not end `ok` (the continuous loop is then not stable on the region).
    pub unstable: Vec<UnstableRun>,
}

impl DisturbanceGain {
    /// `M2`, or why it is unavailable: runs of the continuous loop that did not end `ok`.
    pub fn estimate(&self) -> Result<f64, Instability> {
        stable(self.m2, self.runs, &self.unstable)
    }
}

/// A simulation estimate of `M2` of Lemma 1: the largest `sup_t |xi(t)| / wbar` of the
/// continuous loop started at the origin under each constant disturbance at a corner of the
/// bound box (every sign pattern), for every parameter vector in `etas`. `None` without
/// disturbances (`wbar = 0`). Runs that do not end `ok` are listed in
/// [`DisturbanceGain::unstable`].
pub fn disturbance_gain(model: &Model, dist: &Disturbances, settings: &crate::sim::Settings, etas: &[Vec<f64>]) -> Option<DisturbanceGain> {
    disturbance_gain_on(model, dist, settings, &constant_paths(etas))
}

/// The disturbance at the corner `signs` of the bound box, held constant.
fn corner_disturbance(dist: &Disturbances, signs: usize) -> (Vec<f64>, Disturbances) {
    let nw = dist.channels.len();
    let w: Vec<f64> = (0..nw).map(|j| if (signs >> j) & 1 == 1 { dist.channels[j].bound } else { -dist.channels[j].bound }).collect();
    let d = Disturbances {
        channels: (0..nw)
            .map(|j| {
                let segment = crate::model::Segment { from: 0.0, to: f64::MAX, value: w[j] };
                crate::model::Channel { bound: dist.channels[j].bound, segments: vec![segment] }
            })
            .collect(),
    };
    (w, d)
}

/// [`disturbance_gain`] over parameter cases that may vary in time.
pub fn disturbance_gain_on(model: &Model, dist: &Disturbances, settings: &crate::sim::Settings, cases: &[ParameterPath]) -> Option<DisturbanceGain> {
    let wbar = dist.wbar();
    if wbar == 0.0 {
        return None;
    }
    let nominal = model.nominal();
    let x0 = vec![0.0; model.states.len()];
    let mut gain = DisturbanceGain { m2: 0.0, runs: 0, unstable: Vec::new() };
    for signs in 0..1usize << dist.channels.len() {
        let (w, d) = corner_disturbance(dist, signs);
        for case in cases {
            let eta = &case[0].1;
            let sim = Simulator { system: model, disturbances: &d, actual: eta, nominal: &nominal, settings };
            let (status, peak) = continuous_run(&sim, case, &x0, 0.0);
            gain.m2 = gain.m2.max(peak / wbar);
            gain.runs += 1;
            if !status.is_ok() {
                gain.unstable.push(UnstableRun { x0: x0.clone(), eta: eta.clone(), w: w.clone(), status });
            }
        }
    }
    Some(gain)
}
