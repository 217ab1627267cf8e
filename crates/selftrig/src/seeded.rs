//! Seeded, reproducible point sets: the SplitMix64 generator, Gaussian numbers, equally spaced
//! points on a sphere and seeded points in a ball. A leaf module: it imports nothing of the
//! crate, so the scenario files, the design tools and the samplers can all use it.

/// Equally spaced points on the sphere of radius `radius` in `n` dimensions.
///
/// - `n = 3`: the Fibonacci points, `z = 1 - 2(i + 1/2)/count`,
///   `theta = pi (1 + sqrt 5)(i + 1/2)`, point `radius (sqrt(1 - z^2) cos theta,
///   sqrt(1 - z^2) sin theta, z)`.
/// - `n = 2`: angles `2 pi (i + 1/2) / count` on the circle.
/// - `n = 1`: alternately `+radius` and `-radius`.
/// - `n >= 4`: the generalised Fibonacci (Kronecker) lattice: `u_ij = frac((i + 1/2) a_j)`
///   with `a_j = phi_d^-(j+1)`, `phi_d` the root of `x^(d+1) = x + 1` (`d = n`), made normal
///   by the Box–Muller map on pairs, then projected on the sphere.
pub fn sphere_points(n: usize, count: usize, radius: f64) -> Vec<Vec<f64>> {
    use std::f64::consts::PI;
    (0..count)
        .map(|i| {
            let fi = i as f64 + 0.5;
            match n {
                1 => vec![if i % 2 == 0 { radius } else { -radius }],
                2 => {
                    let a = 2.0 * PI * fi / count as f64;
                    vec![radius * a.cos(), radius * a.sin()]
                }
                3 => {
                    let z = 1.0 - 2.0 * fi / count as f64;
                    let th = PI * (1.0 + 5f64.sqrt()) * fi;
                    let s = (1.0 - z * z).max(0.0).sqrt();
                    vec![radius * s * th.cos(), radius * s * th.sin(), radius * z]
                }
                _ => {
                    let k = n.div_ceil(2) * 2;
                    let mut phi = 2.0f64;
                    for _ in 0..64 {
                        phi = (1.0 + phi).powf(1.0 / (n as f64 + 1.0));
                    }
                    let u: Vec<f64> = (0..k).map(|j| (fi * phi.powi(-(j as i32 + 1))).fract()).collect();
                    let g = box_muller(&u);
                    project(&g[..n], radius)
                }
            }
        })
        .collect()
}

/// `count` points uniform in the ball of radius `radius` in `n` dimensions, from the
/// SplitMix64 generator seeded with `seed` (Gaussian direction, radius `R U^(1/n)`).
pub fn ball_points(n: usize, count: usize, radius: f64, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = SplitMix64(seed);
    (0..count)
        .map(|_| {
            let k = n.div_ceil(2) * 2;
            let u: Vec<f64> = (0..k).map(|_| rng.uniform()).collect();
            let g = box_muller(&u);
            let rad = radius * rng.uniform().powf(1.0 / n as f64);
            project(&g[..n], rad)
        })
        .collect()
}

fn box_muller(u: &[f64]) -> Vec<f64> {
    u.chunks(2)
        .flat_map(|p| {
            let r = (-2.0 * (1.0 - p[0]).ln()).sqrt();
            let a = 2.0 * std::f64::consts::PI * p[1];
            [r * a.cos(), r * a.sin()]
        })
        .collect()
}

fn project(g: &[f64], radius: f64) -> Vec<f64> {
    let norm = g.iter().map(|v| v * v).sum::<f64>().sqrt();
    if norm == 0.0 {
        let mut e = vec![0.0; g.len()];
        e[0] = radius;
        return e;
    }
    g.iter().map(|v| radius * v / norm).collect()
}

/// The SplitMix64 generator (Steele, Lea & Flood 2014): small, seeded, reproducible on
/// every platform, which is all the initial-condition sets need.
#[derive(Debug, Clone)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `[0, 1)`.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// A standard normal number from two uniforms (the Box–Muller cosine branch).
pub fn gaussian(rng: &mut SplitMix64) -> f64 {
    let (u1, u2) = (rng.uniform(), rng.uniform());
    (-2.0 * (1.0 - u1).ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}
