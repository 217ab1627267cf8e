//! The fuzzer's random choices, all from the library's seeded SplitMix64.

use selftrig::sampling::SplitMix64;

/// A seeded source of the generator's choices.
pub struct Rng(pub SplitMix64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        // Mix the seed once so that neighbouring seeds start far apart.
        Rng(SplitMix64(SplitMix64(seed ^ 0x5eed_f022).next_u64()))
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
    /// A fresh 64-bit seed.
    pub fn seed(&mut self) -> u64 {
        self.0.next_u64()
    }
}
