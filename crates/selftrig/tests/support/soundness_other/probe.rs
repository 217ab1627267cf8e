//! Point evaluations of a scenario's plant and law (the compiled expressions the simulator
//! runs), and the sizes of a plant that aim a case's claims at the edge of truth.

use selftrig::model::System;
use selftrig::scenario::Problem;

use super::rng::Rng;

/// `kappa(x)` with the nominal parameters.
pub fn control(p: &Problem, x: &[f64]) -> Vec<f64> {
    let mut z = x.to_vec();
    z.extend_from_slice(&p.nominal);
    let mut u = vec![0.0; p.model.inputs.len()];
    p.model.control(&z, &mut u);
    u
}

/// `f(eta, x, u, w)`.
pub fn field(p: &Problem, x: &[f64], u: &[f64], w: &[f64], eta: &[f64]) -> Vec<f64> {
    let mut z = x.to_vec();
    z.extend_from_slice(u);
    z.extend_from_slice(w);
    z.extend_from_slice(eta);
    let mut dx = vec![0.0; x.len()];
    p.model.field(&z, &mut dx);
    dx
}

/// The Euclidean norm.
pub fn norm(v: &[f64]) -> f64 {
    v.iter().map(|a| a * a).sum::<f64>().sqrt()
}

/// `|a - b|`.
pub fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt()
}

/// The largest `|f(eta, x, kappa(x), 0)|` at seeded points of the ball, nominal parameters
/// (1 when none is finite and positive).
pub fn f_max(p: &Problem, radius: f64, r: &mut Rng) -> f64 {
    let n = p.model.states.len();
    let w = vec![0.0; p.model.disturbances.len()];
    let best = (0..64)
        .map(|_| {
            let x = r.ball(n, radius);
            norm(&field(p, &x, &control(p, &x), &w, &p.nominal))
        })
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    if best > 0.0 {
        best
    } else {
        1.0
    }
}
