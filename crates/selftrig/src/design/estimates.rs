//! Simulation and sampling estimates of the design constants: `M1` (the overshoot of the
//! continuous loop), `M2` (its gain from a constant disturbance), and the ISS-Gronwall
//! sampler's `L` and `W`; all labelled estimates, not bounds.

use crate::model::{Disturbances, Model};
use crate::sampling::{ball_points, sphere_points, SplitMix64};
use crate::sim::Simulator;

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
}

/// The corners of the parameter range (all `2^np` of them; the nominal values when there is
/// no parameter).
pub fn range_corners(model: &Model) -> Vec<Vec<f64>> {
    let np = model.parameters.len();
    (0..1usize << np).map(|c| (0..np).map(|j| model.parameters[j].range[(c >> j) & 1]).collect()).collect()
}

/// Estimate `M1` by simulating the continuous loop (`u = kappa(x(t))`, no disturbance) from
/// every `x0` for every parameter vector in `etas`; `|x(t)|` is read at every accepted step.
pub fn overshoot(model: &Model, settings: &crate::sim::Settings, x0s: &[Vec<f64>], etas: &[Vec<f64>]) -> Overshoot {
    let nominal = model.nominal();
    let none = Disturbances { channels: vec![crate::model::Channel { bound: 0.0, segments: Vec::new() }; model.disturbances.len()] };
    let mut best = Overshoot { m1: 1.0, x0: Vec::new(), eta: Vec::new(), runs: 0 };
    for eta in etas {
        let sim = Simulator { system: model, disturbances: &none, actual: eta, nominal: &nominal, settings };
        for x0 in x0s {
            let r0 = x0.iter().map(|v| v * v).sum::<f64>().sqrt();
            if r0 == 0.0 {
                continue;
            }
            let mut peak = Peak(r0);
            sim.run(&crate::strategy::Strategy::Continuous, x0, &mut peak);
            best.runs += 1;
            if peak.0 / r0 > best.m1 || best.x0.is_empty() {
                best.m1 = best.m1.max(peak.0 / r0);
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
    let ws: Vec<Vec<f64>> = (0..1usize << nw)
        .map(|c| (0..nw).map(|j| if (c >> j) & 1 == 1 { dist.channels[j].bound } else { -dist.channels[j].bound }).collect())
        .collect();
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


/// A simulation estimate of `M2` of Lemma 1: the largest `sup_t |xi(t)| / wbar` of the
/// continuous loop started at the origin under each constant disturbance at a corner of the
/// bound box (every sign pattern), for every parameter vector in `etas`. `None` without
/// disturbances (`wbar = 0`).
pub fn disturbance_gain(model: &Model, dist: &Disturbances, settings: &crate::sim::Settings, etas: &[Vec<f64>]) -> Option<(f64, usize)> {
    let wbar = dist.wbar();
    if wbar == 0.0 {
        return None;
    }
    let nw = dist.channels.len();
    let nominal = model.nominal();
    let x0 = vec![0.0; model.states.len()];
    let (mut best, mut runs) = (0.0f64, 0);
    for signs in 0..1usize << nw {
        let d = Disturbances {
            channels: (0..nw)
                .map(|j| {
                    let b = dist.channels[j].bound;
                    let v = if (signs >> j) & 1 == 1 { b } else { -b };
                    crate::model::Channel { bound: b, segments: vec![crate::model::Segment { from: 0.0, to: f64::MAX, value: v }] }
                })
                .collect(),
        };
        for eta in etas {
            let sim = Simulator { system: model, disturbances: &d, actual: eta, nominal: &nominal, settings };
            let mut peak = Peak(0.0);
            sim.run(&crate::strategy::Strategy::Continuous, &x0, &mut peak);
            best = best.max(peak.0 / wbar);
            runs += 1;
        }
    }
    Some((best, runs))
}
