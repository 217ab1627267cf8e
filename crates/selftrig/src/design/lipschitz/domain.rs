//! The search region of the branch and bound: states in the ball `|x| <= R`, the other
//! coordinates (inputs, disturbances, parameters) in boxes; its seeded sample points.

#![allow(clippy::needless_range_loop)] // index loops mirror the formulas

use selftrig_expr::Interval;

use crate::seeded::{gaussian, SplitMix64};

/// The search region: the first `n` coordinates in the ball of radius `radius`, each
/// coordinate in `outer[i]` (boxes) or `inner[i]` (points; inside `outer[i]`).
pub(super) struct Domain {
    /// Number of coordinates constrained to the ball (the states, first).
    pub(super) n: usize,
    /// Radius `R` of the ball.
    pub(super) radius: f64,
    /// The box of each coordinate over which the bounds are taken.
    pub(super) outer: Vec<(f64, f64)>,
    /// The box of each coordinate where points are sampled (inside `outer`).
    pub(super) inner: Vec<(f64, f64)>,
    /// Names of the coordinates, for messages.
    pub(super) names: Vec<String>,
}

impl Domain {
    pub(super) fn dim(&self) -> usize {
        self.outer.len()
    }

    /// Clamps `z` into the inner box and its first `n` coordinates into the ball.
    pub(super) fn project(&self, z: &mut [f64]) {
        for (v, &(lo, hi)) in z.iter_mut().zip(&self.inner) {
            *v = v.clamp(lo, hi);
        }
        let r2 = self.radius * self.radius;
        let mut norm2: f64 = z[..self.n].iter().map(|v| v * v).sum();
        let mut shrink = 1.0;
        while norm2 > r2 {
            let k = self.radius / norm2.sqrt() * shrink;
            for v in &mut z[..self.n] {
                *v *= k;
            }
            norm2 = z[..self.n].iter().map(|v| v * v).sum();
            shrink *= 1.0 - 4.0 * f64::EPSILON;
        }
    }

    /// Whether the box (its first `n` coordinates) may meet the ball: a rounded-down lower
    /// bound of the squared distance of its closest point to the origin is at most the
    /// rounded-up `R^2`. A box for which this is false certainly misses the ball.
    pub(super) fn meets_ball(&self, b: &[Interval]) -> bool {
        let mut d2 = Interval::point(0.0);
        for iv in &b[..self.n] {
            d2 = d2 + Interval::point(iv.mig()).sqr();
        }
        d2.lo <= Interval::point(self.radius).sqr().hi
    }

    pub(super) fn describe_point(&self, z: &[f64], prep: &str) -> String {
        let parts: Vec<String> = self.names.iter().zip(z).map(|(n, v)| format!("{n} = {v}")).collect();
        format!("{prep} {}", parts.join(", "))
    }

    pub(super) fn describe_box(&self, b: &[Interval]) -> String {
        let parts: Vec<String> = self.names.iter().zip(b).map(|(n, v)| format!("{n} in [{}, {}]", v.lo, v.hi)).collect();
        format!("on the box {}", parts.join(", "))
    }

    /// Seeded sample points of the region (all inside it): the [special
    /// points](Domain::special_points), then `count` [random ones](Domain::random_point), each
    /// projected into the region.
    pub(super) fn seeds(&self, count: usize, seed: u64) -> Vec<Vec<f64>> {
        let mut rng = SplitMix64(seed);
        let mut out = self.special_points();
        for k in 0..count {
            out.push(self.random_point(&mut rng, k));
        }
        for z in &mut out {
            self.project(z);
        }
        out
    }

    /// The centre and the points `±R e_i`, `±R/2 e_i` of the ball, each with the other
    /// coordinates at their midpoints and at the corners of their boxes (at most 64 corners:
    /// the first 6 coordinates that are not fixed).
    fn special_points(&self) -> Vec<Vec<f64>> {
        let (n, d, r) = (self.n, self.dim(), self.radius);
        let mid: Vec<f64> = self.inner.iter().map(|&(a, b)| 0.5 * a + 0.5 * b).collect();
        let mut xs: Vec<Vec<f64>> = vec![vec![0.0; n]];
        for i in 0..n {
            for v in [r, -r, 0.5 * r, -0.5 * r] {
                let mut x = vec![0.0; n];
                x[i] = v;
                xs.push(x);
            }
        }
        let free: Vec<usize> = (n..d).filter(|&i| self.inner[i].0 < self.inner[i].1).take(6).collect();
        let mut others: Vec<Vec<f64>> = vec![mid[n..].to_vec()];
        for c in 0..(1usize << free.len()) {
            let mut o = mid[n..].to_vec();
            for (k, &i) in free.iter().enumerate() {
                o[i - n] = if (c >> k) & 1 == 1 { self.inner[i].1 } else { self.inner[i].0 };
            }
            others.push(o);
        }
        let mut out = Vec::new();
        for x in &xs {
            for o in &others {
                let mut z = x.clone();
                z.extend_from_slice(o);
                out.push(z);
            }
        }
        out
    }

    /// The `k`-th random point: the state on the sphere (`k` even) or uniform in the ball
    /// (`k` odd); each other coordinate at its lower end, its upper end (a quarter of the time
    /// each) or uniform in its box.
    fn random_point(&self, rng: &mut SplitMix64, k: usize) -> Vec<f64> {
        let (n, d, r) = (self.n, self.dim(), self.radius);
        let mut z = vec![0.0; d];
        if n > 0 {
            let mut g: Vec<f64> = (0..n).map(|_| gaussian(rng)).collect();
            let norm = g.iter().map(|v| v * v).sum::<f64>().sqrt();
            if norm == 0.0 {
                g[0] = 1.0;
            }
            let norm = norm.max(f64::MIN_POSITIVE);
            #[allow(clippy::manual_is_multiple_of)] // `is_multiple_of` needs Rust 1.87; the MSRV is 1.81
            let rad = if k % 2 == 0 { r } else { r * rng.uniform().powf(1.0 / n as f64) };
            for i in 0..n {
                z[i] = rad * g[i] / norm;
            }
        }
        for i in n..d {
            let (a, b) = self.inner[i];
            let t = rng.uniform();
            z[i] = if t < 0.25 {
                a
            } else if t < 0.5 {
                b
            } else {
                a + (b - a) * rng.uniform()
            };
        }
        z
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn meets_ball_is_conservative() {
        let dom = Domain { n: 2, radius: 1.0, outer: vec![(-1.0, 1.0); 2], inner: vec![(-1.0, 1.0); 2], names: vec![] };
        let b = |a: f64, c: f64, d: f64, e: f64| vec![Interval::new(a, c), Interval::new(d, e)];
        assert!(dom.meets_ball(&b(0.5, 1.0, 0.5, 1.0)));
        assert!(!dom.meets_ball(&b(0.75, 1.0, 0.75, 1.0)));
        // Touching exactly: (0.6, 0.8) is on the circle.
        assert!(dom.meets_ball(&b(0.6, 1.0, 0.8, 1.0)));
    }
}
