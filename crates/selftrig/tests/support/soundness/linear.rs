//! The closed form of a hold of a plant affine in the state: with the input held at
//! `u_k = kappa(x_k)` and constant parameters and disturbance, `e' = A e + b`, `e(0) = 0`,
//! `b = f(x_k, u_k, w, eta)`, so `e(t)` is the last column of `exp(t [[A, b], [0, 0]])`.

use selftrig::scenario::Problem;

use super::estimate::{control, field};
use super::spec::ClaimSpec;
use super::watch::Watch;

type Mat = Vec<Vec<f64>>;

fn mul(a: &Mat, b: &Mat) -> Mat {
    let n = a.len();
    (0..n).map(|i| (0..n).map(|j| (0..n).map(|k| a[i][k] * b[k][j]).sum()).collect()).collect()
}

/// `exp(m)` by scaling and squaring with a Taylor series of 24 terms.
pub fn expm(m: &Mat) -> Mat {
    let n = m.len();
    let size: f64 = m.iter().flatten().map(|v| v.abs()).sum();
    let squarings = if size > 0.5 { (size / 0.5).log2().ceil() as u32 } else { 0 };
    let scale = 0.5f64.powi(squarings as i32);
    let a: Mat = m.iter().map(|r| r.iter().map(|v| v * scale).collect()).collect();
    let mut out: Mat = (0..n).map(|i| (0..n).map(|j| if i == j { 1.0 } else { 0.0 }).collect()).collect();
    let mut term = out.clone();
    for k in 1..=24 {
        term = mul(&term, &a).into_iter().map(|r| r.into_iter().map(|v| v / k as f64).collect()).collect();
        for i in 0..n {
            for j in 0..n {
                out[i][j] += term[i][j];
            }
        }
    }
    for _ in 0..squarings {
        out = mul(&out, &out);
    }
    out
}

/// The exact hold from `x_k` over `[0, h]`: the largest ratio of the claim on a grid of
/// `grid` instants, its instant, and `e(h)`.
pub struct Exact {
    pub ratio: f64,
    pub t: f64,
    pub end: Vec<f64>,
}

/// [`Exact`] for the plant of `p` with parameters `eta` and disturbance `w`.
pub fn hold(p: &Problem, claim: ClaimSpec, xk: &[f64], eta: &[f64], w: &[f64], h: f64, grid: usize) -> Exact {
    let n = xk.len();
    let u = control(p, xk);
    let b = field(p, xk, &u, w, eta);
    let mut m: Mat = vec![vec![0.0; n + 1]; n + 1];
    for j in 0..n {
        let mut x = xk.to_vec();
        x[j] += 1.0;
        let fj = field(p, &x, &u, w, eta);
        for i in 0..n {
            m[i][j] = fj[i] - b[i];
        }
    }
    for i in 0..n {
        m[i][n] = b[i];
    }
    let dt = h / grid as f64;
    let step = expm(&m.iter().map(|r| r.iter().map(|v| v * dt).collect()).collect());
    let mut at = expm(&vec![vec![0.0; n + 1]; n + 1]);
    let mut best = Exact { ratio: 0.0, t: 0.0, end: vec![0.0; n] };
    for k in 1..=grid {
        at = mul(&at, &step);
        let e: Vec<f64> = (0..n).map(|i| at[i][n]).collect();
        let x: Vec<f64> = xk.iter().zip(&e).map(|(a, b)| a + b).collect();
        let r = Watch::ratio(claim, xk, &x);
        if r > best.ratio {
            best.ratio = r;
            best.t = k as f64 * dt;
        }
        best.end = e;
    }
    best
}
