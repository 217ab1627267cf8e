//! Rough sizes of a generated plant on its region, by sampling (no rigour needed: they only
//! aim the generated constants at claims near the edge of truth).

use selftrig::model::System;
use selftrig::scenario::Problem;
use selftrig::seeded::{ball_points, sphere_points};

/// Sampled sizes of the closed loop under a held input on `|x| <= R`.
#[derive(Debug, Clone, Copy)]
pub struct Estimates {
    /// `max |f(x, kappa(x), w, p)|` over samples, parameter and disturbance corners.
    pub f_max: f64,
    /// `max |f(x, kappa(x), 0, p)| / |x|`.
    pub gain: f64,
    /// `max |df/dx|` (Frobenius, finite differences, the input held).
    pub lip: f64,
    /// `max |kappa(x)|`.
    pub u_max: f64,
}

/// Corners of boxes given by their `[lo, hi]` sides (at most 16).
pub fn corners(sides: &[[f64; 2]]) -> Vec<Vec<f64>> {
    let k = sides.len().min(4);
    (0..1usize << k).map(|bits| sides.iter().enumerate().map(|(i, s)| if i >= k { 0.5 * (s[0] + s[1]) } else { s[bits >> i & 1] }).collect()).collect()
}

pub fn norm(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// `kappa(x)` with the nominal parameters.
pub fn control(p: &Problem, x: &[f64]) -> Vec<f64> {
    let mut z = x.to_vec();
    z.extend_from_slice(&p.nominal);
    let mut u = vec![0.0; p.model.inputs.len()];
    p.model.control(&z, &mut u);
    u
}

/// `f(x, u, w, eta)`.
pub fn field(p: &Problem, x: &[f64], u: &[f64], w: &[f64], eta: &[f64]) -> Vec<f64> {
    let z: Vec<f64> = x.iter().chain(u).chain(w).chain(eta).copied().collect();
    let mut dx = vec![0.0; x.len()];
    p.model.field(&z, &mut dx);
    dx
}

/// The estimates of `p` on the ball of radius `radius`.
pub fn estimate(p: &Problem, radius: f64) -> Estimates {
    let n = p.model.states.len();
    let mut xs = ball_points(n, 40, radius, 3);
    xs.extend(sphere_points(n, 16, radius));
    xs.extend(sphere_points(n, 8, radius * 1e-3));
    let etas = corners(&p.model.parameters.iter().map(|q| q.range).collect::<Vec<_>>());
    let mut ws = corners(&p.disturbances.channels.iter().map(|c| [-c.bound, c.bound]).collect::<Vec<_>>());
    ws.push(vec![0.0; p.disturbances.channels.len()]);
    let zero_w = vec![0.0; p.disturbances.channels.len()];
    let mut e = Estimates { f_max: 0.0, gain: 0.0, lip: 0.0, u_max: 0.0 };
    let keep = |acc: &mut f64, v: f64| {
        if v.is_finite() {
            *acc = acc.max(v);
        }
    };
    for (i, x) in xs.iter().enumerate() {
        let u = control(p, x);
        keep(&mut e.u_max, norm(&u));
        for eta in &etas {
            for w in &ws {
                keep(&mut e.f_max, norm(&field(p, x, &u, w, eta)));
            }
            keep(&mut e.gain, norm(&field(p, x, &u, &zero_w, eta)) / norm(x).max(1e-300));
            if i % 4 == 0 {
                keep(&mut e.lip, jacobian_norm(p, x, &u, &zero_w, eta, radius));
            }
        }
    }
    let floor = |v: f64| if v > 1e-9 { v } else { 1.0 };
    Estimates { f_max: floor(e.f_max), gain: floor(e.gain), lip: floor(e.lip), u_max: e.u_max }
}

/// `|df/dx|` at `x` by central differences.
fn jacobian_norm(p: &Problem, x: &[f64], u: &[f64], w: &[f64], eta: &[f64], radius: f64) -> f64 {
    let h = 1e-6 * radius.max(1e-3);
    let mut total = 0.0;
    for j in 0..x.len() {
        let (mut a, mut b) = (x.to_vec(), x.to_vec());
        a[j] += h;
        b[j] -= h;
        let (fa, fb) = (field(p, &a, u, w, eta), field(p, &b, u, w, eta));
        total += fa.iter().zip(&fb).map(|(s, t)| ((s - t) / (2.0 * h)).powi(2)).sum::<f64>();
    }
    total.sqrt()
}
