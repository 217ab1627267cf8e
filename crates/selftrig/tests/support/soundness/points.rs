//! The sampled states `x_k` a proof is checked from: box corners scaled into the ball, faces,
//! points near the origin down to `1e-6`, spheres, then seeded points of the ball.

use selftrig::seeded::{ball_points, sphere_points};

/// The corners of `[-1, 1]^n` (at most 16).
fn signs(n: usize) -> Vec<Vec<f64>> {
    let k = n.min(4);
    (0..1usize << k).map(|bits| (0..n).map(|i| if i < k && bits >> i & 1 == 1 { -1.0 } else { 1.0 }).collect()).collect()
}

fn scaled(v: &[f64], to: f64) -> Vec<f64> {
    let r = v.iter().map(|a| a * a).sum::<f64>().sqrt();
    v.iter().map(|a| a * to / r).collect()
}

/// The structured points first (corners, faces, near the origin, the origin), then spheres
/// and seeded points of the ball, `count` in all (at least the structured ones).
pub fn points(n: usize, radius: f64, count: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut out = Vec::new();
    for s in signs(n) {
        for f in [1.0, 0.999, 0.5] {
            out.push(scaled(&s, f * radius));
        }
    }
    for i in 0..n {
        for sign in [1.0, -1.0] {
            for f in [1.0, 0.999] {
                let mut e = vec![0.0; n];
                e[i] = sign * f * radius;
                out.push(e);
            }
        }
    }
    // Faces of the inscribed cube: one coordinate at its end, the others spread.
    let side = radius / (n as f64).sqrt();
    for (k, x) in ball_points(n, 4 * n, 1.0, seed ^ 0xface).into_iter().enumerate() {
        let mut p: Vec<f64> = x.iter().map(|v| v.clamp(-1.0, 1.0) * side).collect();
        p[k % n] = if k % 2 == 0 { side } else { -side };
        out.push(p);
    }
    near_origin(n, radius, &mut out);
    out.push(vec![0.0; n]);
    out.extend(sphere_points(n, 48, radius));
    out.extend(sphere_points(n, 24, 0.999 * radius));
    let rest = count.saturating_sub(out.len());
    out.extend(ball_points(n, rest, radius, seed));
    out
}

/// Axes and diagonals at radii `10^-k` (absolute and relative to `R`), `k = 1..6`.
fn near_origin(n: usize, radius: f64, out: &mut Vec<Vec<f64>>) {
    let diag = vec![1.0; n];
    for k in 1..=6 {
        let small = 10f64.powi(-k);
        for r in [small, small * radius] {
            if r > radius {
                continue;
            }
            out.push(scaled(&diag, r));
            out.push(scaled(&diag, -r));
            let mut e = vec![0.0; n];
            e[(k as usize) % n] = if k % 2 == 0 { r } else { -r };
            out.push(e);
        }
    }
}
