//! The rigid body `x1' = u1, x2' = u2 + w, x3' = eta x1 x2` under a held input, in closed
//! form: with `u` constant, `x1` and `x2` are linear in the elapsed time and `x3` a cubic, the
//! cost a polynomial integrated exactly. The exact references of `exact_rigid_body.rs` and
//! `network.rs`, independent of the integrator.

/// Polynomial in the elapsed time `s`, `c[j] s^j`.
#[derive(Clone, Debug)]
pub struct P(pub Vec<f64>);

impl P {
    pub fn eval(&self, s: f64) -> f64 {
        self.0.iter().rev().fold(0.0, |acc, c| acc * s + c)
    }
    pub fn mul(&self, o: &P) -> P {
        let mut c = vec![0.0; self.0.len() + o.0.len() - 1];
        for (i, a) in self.0.iter().enumerate() {
            for (j, b) in o.0.iter().enumerate() {
                c[i + j] += a * b;
            }
        }
        P(c)
    }
    pub fn add(&self, o: &P, k: f64) -> P {
        let n = self.0.len().max(o.0.len());
        P((0..n).map(|i| self.0.get(i).copied().unwrap_or(0.0) + k * o.0.get(i).copied().unwrap_or(0.0)).collect())
    }
    pub fn integral(&self) -> P {
        let mut c = vec![0.0];
        c.extend(self.0.iter().enumerate().map(|(j, a)| a / (j as f64 + 1.0)));
        P(c)
    }
}

/// The rigid body `x1' = u1, x2' = u2 + w, x3' = eta x1 x2` with the erratum controller.
pub struct Exact {
    pub eta: f64,
    /// Disturbance on x2 on `[from, to)`.
    pub w: Option<(f64, f64, f64)>,
    pub q: f64,
    pub r: f64,
}

impl Exact {
    pub fn control(x: &[f64; 3]) -> [f64; 2] {
        let [x1, x2, x3] = *x;
        [-x1 * x2 - 2.0 * x2 * x3 - x1 - x3, 2.0 * x1 * x2 * x3 + 3.0 * x3 * x3 - x2]
    }
    /// State polynomials on a piece where `u` and `w` are constant.
    pub fn pieces(&self, x: &[f64; 3], u: [f64; 2], w: f64) -> [P; 3] {
        let p1 = P(vec![x[0], u[0]]);
        let p2 = P(vec![x[1], u[1] + w]);
        let p3 = P(vec![x[2]]).add(&p1.mul(&p2).integral(), self.eta);
        [p1, p2, p3]
    }
    fn w_at(&self, t: f64) -> f64 {
        match self.w {
            Some((a, b, v)) if a <= t && t < b => v,
            _ => 0.0,
        }
    }
    /// Advance from `(t, x)` by `h` with `u` held; returns the new state and the cost.
    pub fn advance(&self, t: f64, x: [f64; 3], u: [f64; 2], h: f64) -> ([f64; 3], f64) {
        // Split at disturbance switches.
        let mut cuts = vec![t, t + h];
        if let Some((a, b, _)) = self.w {
            for s in [a, b] {
                if s > t && s < t + h {
                    cuts.push(s);
                }
            }
        }
        cuts.sort_by(f64::total_cmp);
        let mut x = x;
        let mut cost = 0.0;
        for win in cuts.windows(2) {
            let (t0, t1) = (win[0], win[1]);
            let p = self.pieces(&x, u, self.w_at(t0));
            let x2 = p[0].mul(&p[0]).add(&p[1].mul(&p[1]), 1.0).add(&p[2].mul(&p[2]), 1.0);
            let d = t1 - t0;
            cost += self.q * x2.integral().eval(d) + self.r * (u[0] * u[0] + u[1] * u[1]) * d;
            x = [p[0].eval(d), p[1].eval(d), p[2].eval(d)];
        }
        (x, cost)
    }
}
