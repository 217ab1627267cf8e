//! The fuzzers' random choices, all from the library's seeded SplitMix64 (shared by
//! `soundness/` and `soundness_other/`, each with its own salt).

use selftrig::seeded::SplitMix64;

/// A seeded source of choices.
pub struct Rng(pub SplitMix64);

impl Rng {
    /// A generator for `seed` mixed once with `salt`, so that neighbouring seeds start far
    /// apart.
    pub fn salted(seed: u64, salt: u64) -> Self {
        Rng(SplitMix64(SplitMix64(seed ^ salt).next_u64()))
    }
    /// Uniform in `[0, 1)`.
    pub fn u(&mut self) -> f64 {
        self.0.uniform()
    }
    /// Uniform in `[a, b)`.
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.u()
    }
    /// Log-uniform in `[a, b)` (both positive).
    pub fn log(&mut self, a: f64, b: f64) -> f64 {
        (a.ln() + (b.ln() - a.ln()) * self.u()).exp()
    }
    /// True with probability `p`.
    pub fn chance(&mut self, p: f64) -> bool {
        self.u() < p
    }
    /// Uniform in `0..n` (`n > 0`).
    pub fn int(&mut self, n: usize) -> usize {
        ((self.u() * n as f64) as usize).min(n - 1)
    }
    /// One of `items`.
    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.int(items.len())]
    }
    /// An index drawn with the given weights.
    pub fn weighted(&mut self, weights: &[f64]) -> usize {
        let total: f64 = weights.iter().sum();
        let mut x = self.u() * total;
        for (i, w) in weights.iter().enumerate() {
            if x < *w {
                return i;
            }
            x -= w;
        }
        weights.len() - 1
    }
    /// A random sign.
    pub fn sign(&mut self) -> f64 {
        if self.chance(0.5) {
            1.0
        } else {
            -1.0
        }
    }
    /// A standard normal number (Box-Muller).
    pub fn normal(&mut self) -> f64 {
        let a = self.u().max(1e-300);
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * self.u()).cos()
    }
    /// A point uniform in the ball of radius `r` in `n` dimensions.
    pub fn ball(&mut self, n: usize, r: f64) -> Vec<f64> {
        let dir = self.direction(n);
        let s = r * self.u().powf(1.0 / n as f64);
        dir.iter().map(|v| v * s).collect()
    }
    /// A unit vector, uniform on the sphere.
    pub fn direction(&mut self, n: usize) -> Vec<f64> {
        loop {
            let v: Vec<f64> = (0..n).map(|_| self.normal()).collect();
            let norm = v.iter().map(|a| a * a).sum::<f64>().sqrt();
            if norm > 1e-9 {
                return v.iter().map(|a| a / norm).collect();
            }
        }
    }
    /// A fresh 64-bit seed.
    pub fn seed(&mut self) -> u64 {
        self.0.next_u64()
    }
}
