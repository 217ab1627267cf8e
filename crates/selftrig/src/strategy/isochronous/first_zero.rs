//! The first zero of `psi_0` for the comparison system `psi' = A psi` (section 6 of the module
//! documentation): a certified forward search with Taylor enclosures.

/// Largest comparison system: `p = 4` plus the constant state.
pub(super) const MAXM: usize = 5;
/// Order of the Taylor enclosure of `psi_0` on a step.
const TAYLOR_Q: usize = 10;
/// Step halvings before the search stops at a zero.
const HALVINGS: usize = 30;
/// Cap on the steps of one search (the result is then the time reached, still a bound).
const MAX_STEPS: usize = 200_000;

type Mat = [[f64; MAXM]; MAXM];

fn mat_vec(a: &Mat, u: &[f64; MAXM], m: usize) -> [f64; MAXM] {
    let mut r = [0.0; MAXM];
    for i in 0..m {
        let mut s = 0.0;
        for j in 0..m {
            s += a[i][j] * u[j];
        }
        r[i] = s;
    }
    r
}

/// The first zero of `psi_0` for `psi' = A psi`, `A` the companion-type matrix of the
/// comparison system, in time units `theta` and with the constant state scaled to `kappa`.
#[derive(Debug, Clone)]
pub(super) struct FirstZero {
    m: usize,
    theta: f64,
    kappa: f64,
    norm: f64,
    h: f64,
    /// `exp(a h 2^-k)`, `k = 0..=HALVINGS`.
    steps: Vec<Mat>,
    /// `e_0^T a^j`, `j < TAYLOR_Q`.
    rows: [[f64; MAXM]; TAYLOR_Q],
}

impl FirstZero {
    /// The search for the coefficients `d_0 .. d_{p-1}`, `d_c` of (C) and the scale `kappa`
    /// of the constant state.
    pub fn new(d: &[f64], dc: f64, kappa: f64) -> FirstZero {
        let p = d.len();
        let m = p + 1;
        let mut omega = 0.0f64;
        for (i, &di) in d.iter().enumerate() {
            omega = omega.max(di.powf(1.0 / (p - i) as f64));
        }
        omega = omega.max((dc / kappa).powf(1.0 / p as f64));
        let theta = if omega > 0.0 && omega.is_finite() { 1.0 / omega } else { 1.0 };
        // A~ of (K) in the time unit theta: psi_i' = psi_{i+1}, psi_{p-1}' = sum d_i psi_i +
        // d_c psi_c, psi_c' = 0, with u_i = theta^i psi_i and u_p = kappa.
        let mut a: Mat = [[0.0; MAXM]; MAXM];
        for (i, row) in a.iter_mut().enumerate().take(p - 1) {
            row[i + 1] = 1.0;
        }
        for (i, &di) in d.iter().enumerate() {
            a[p - 1][i] = di * theta.powi((p - i) as i32);
        }
        a[p - 1][p] = theta.powi(p as i32) * dc / kappa;
        let norm = a.iter().take(m).map(|r| r.iter().take(m).map(|v| v.abs()).sum::<f64>()).fold(0.0, f64::max);
        let h = 0.5 / norm;
        let steps = (0..=HALVINGS).map(|k| expm(&a, m, h * 0.5f64.powi(k as i32))).collect();
        let mut rows = [[0.0; MAXM]; TAYLOR_Q];
        rows[0][0] = 1.0;
        for j in 1..TAYLOR_Q {
            for c in 0..m {
                rows[j][c] = (0..m).map(|l| rows[j - 1][l] * a[l][c]).sum();
            }
        }
        FirstZero { m, theta, kappa, norm, h, steps, rows }
    }

    /// Whether `psi_0 < 0` is certain on `[0, len]` from the scaled state `u`: the order-10
    /// Taylor polynomial with the positive parts of its coefficients, plus the Lagrange
    /// remainder `|A~|^10 len^10 / 10! exp(|A~| len) |u|`, plus `1e-10` of the magnitudes.
    fn certify(&self, u: &[f64; MAXM], len: f64) -> bool {
        let m = self.m;
        let unorm = u[..m].iter().fold(0.0f64, |x, v| x.max(v.abs()));
        let mut upper = 0.0;
        let mut mag = 0.0;
        let mut lp = 1.0;
        for (j, row) in self.rows.iter().enumerate() {
            let cj: f64 = (0..m).map(|l| row[l] * u[l]).sum();
            let term = cj * lp;
            upper += if j == 0 { term } else { term.max(0.0) };
            mag += term.abs();
            lp *= len / (j + 1) as f64;
        }
        let nl = self.norm * len;
        let rem = unorm * self.norm.powi(TAYLOR_Q as i32) * lp * nl.exp();
        upper + rem + 1e-10 * (mag + unorm) < 0.0
    }

    /// A lower bound of the first zero of `psi_0` (unscaled time), or `cap` if there is
    /// none before `cap`. `psi` holds `psi_0 .. psi_{p-1}` at time 0, `psi_0 < 0`.
    pub fn first_zero(&self, psi: &[f64], cap: f64) -> f64 {
        let m = self.m;
        let p = m - 1;
        let mut u = [0.0; MAXM];
        let mut th = 1.0;
        for i in 0..p {
            u[i] = psi[i] * th;
            th *= self.theta;
        }
        u[p] = self.kappa;
        let cap_tau = cap / self.theta;
        let mut t = 0.0;
        let mut k = 0usize;
        let mut steps = 0;
        while t < cap_tau && steps < MAX_STEPS {
            steps += 1;
            let len = self.h * 0.5f64.powi(k as i32);
            if t + len >= cap_tau {
                let rest = cap_tau - t;
                if self.certify(&u, rest) {
                    return cap;
                }
                if k == HALVINGS {
                    break;
                }
                k += 1;
                continue;
            }
            if self.certify(&u, len) {
                u = mat_vec(&self.steps[k], &u, m);
                t += len;
                k = k.saturating_sub(1);
            } else if k == HALVINGS {
                break;
            } else {
                k += 1;
            }
        }
        (t * self.theta * (1.0 - 1e-12)).min(cap)
    }
}

/// `exp(a s)` by its Taylor series (`|a s| <= 1/2` here).
fn expm(a: &Mat, m: usize, s: f64) -> Mat {
    let mut r: Mat = [[0.0; MAXM]; MAXM];
    for j in 0..m {
        let mut e = [0.0; MAXM];
        e[j] = 1.0;
        let col = expm_vec(a, m, s, &e);
        for i in 0..m {
            r[i][j] = col[i];
        }
    }
    r
}

/// `exp(a s) u` by its Taylor series.
fn expm_vec(a: &Mat, m: usize, s: f64, u: &[f64; MAXM]) -> [f64; MAXM] {
    let mut acc = *u;
    let mut term = *u;
    let un = u[..m].iter().fold(0.0f64, |x, v| x.max(v.abs()));
    for j in 1..60 {
        let next = mat_vec(a, &term, m);
        for i in 0..m {
            term[i] = next[i] * s / j as f64;
            acc[i] += term[i];
        }
        let tn = term[..m].iter().fold(0.0f64, |x, v| x.max(v.abs()));
        if tn <= 1e-18 * un || tn == 0.0 {
            break;
        }
    }
    acc
}

#[cfg(test)]
mod tests {
    use super::*;

    /// First root of `g` on `(0, tmax]` by a fine scan and bisection.
    fn root(g: impl Fn(f64) -> f64, tmax: f64) -> Option<f64> {
        let n = 100_000;
        let mut a = 0.0;
        for i in 1..=n {
            let b = tmax * i as f64 / n as f64;
            if g(b) >= 0.0 {
                let (mut lo, mut hi) = (a, b);
                for _ in 0..200 {
                    let m = 0.5 * (lo + hi);
                    if g(m) >= 0.0 {
                        hi = m
                    } else {
                        lo = m
                    }
                }
                return Some(lo);
            }
            a = b;
        }
        None
    }

    #[test]
    fn first_zero_matches_the_closed_form_for_p2() {
        // psi0'' = d0 psi0 + dc, psi0(0) = phi, psi0'(0) = v:
        // psi0 = -dc/d0 + (phi + dc/d0) cosh(k t) + (v/k) sinh(k t), k = sqrt(d0).
        for &(d0, dc, phi, v, kappa) in
            &[(4.0, 1.0, -0.5, 0.8, 0.5), (0.25, 3.0, -0.01, 0.0, 0.01), (900.0, 50.0, -2e-3, 0.1, 1.0), (1e-3, 1e-2, -1.0, 0.0, 1.0)]
        {
            let k: f64 = f64::sqrt(d0);
            let exact = |t: f64| -dc / d0 + (phi + dc / d0) * (k * t).cosh() + v / k * (k * t).sinh();
            let tz = root(exact, 100.0).unwrap();
            let fz = FirstZero::new(&[d0, 0.0], dc, kappa);
            let b = fz.first_zero(&[phi, v], 1e6);
            assert!(b <= tz && b >= tz * (1.0 - 1e-6), "d0 {d0}: bound {b} vs exact {tz}");
        }
        // No zero when psi0 starts below the equilibrium -dc/d0 and turns down: the cap.
        let fz = FirstZero::new(&[4.0, 0.0], 1.0, 1.0);
        assert_eq!(fz.first_zero(&[-1.0, 0.1], 3.0), 3.0);
        // The cap also applies before a zero.
        let fz = FirstZero::new(&[4.0, 0.0], 1.0, 1.0);
        assert_eq!(fz.first_zero(&[-0.5, 0.3], 0.01), 0.01);
    }

    #[test]
    fn first_zero_matches_polynomials_and_exponentials_for_p3_p4() {
        // All d_i = 0: psi0 is the polynomial phi + v1 t + v2 t^2/2 (+ v3 t^3/6) + dc t^p/p!.
        let fz = FirstZero::new(&[0.0, 0.0, 0.0], 6.0, 1.0);
        let g = |t: f64| -1.0 + 0.5 * t + 0.25 * t * t / 2.0 + 6.0 * t * t * t / 6.0;
        let tz = root(g, 10.0).unwrap();
        let b = fz.first_zero(&[-1.0, 0.5, 0.25], 1e3);
        assert!(b <= tz && b >= tz * (1.0 - 1e-6), "bound {b} vs {tz}");
        // psi0'''' = 16 psi0 (d0 = 16, roots +-2, +-2i), from (phi, 0, 0, 0):
        // psi0 = phi (cosh 2t + cos 2t)/2 never reaches 0; with dc = 16: psi0 + 1 = (phi + 1)(cosh + cos)/2.
        let fz = FirstZero::new(&[16.0, 0.0, 0.0, 0.0], 16.0, 1.0);
        let phi = -0.5;
        let g = |t: f64| -1.0 + (phi + 1.0) * ((2.0 * t).cosh() + (2.0 * t).cos()) / 2.0;
        let tz = root(g, 10.0).unwrap();
        let b = fz.first_zero(&[phi, 0.0, 0.0, 0.0], 1e3);
        assert!(b <= tz && b >= tz * (1.0 - 1e-6), "bound {b} vs {tz}");
        let fz = FirstZero::new(&[16.0, 0.0, 0.0, 0.0], 0.0, 1.0);
        assert_eq!(fz.first_zero(&[phi, 0.0, 0.0, 0.0], 5.0), 5.0);
    }
}
