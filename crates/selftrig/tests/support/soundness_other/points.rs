//! Sampled states of a box: the farthest corner first, the other corners, the face
//! centres, the centre and random points; near the origin, corners scaled down to 1e-6.

use super::rng::Rng;

/// The corner of `[lo, hi]` selected by the bits of `c`.
fn corner(lo: &[f64], hi: &[f64], c: usize) -> Vec<f64> {
    (0..lo.len()).map(|i| if (c >> i) & 1 == 0 { lo[i] } else { hi[i] }).collect()
}

/// Corners (farthest from the origin first), face centres, the centre, `random` points.
pub fn box_points(lo: &[f64], hi: &[f64], random: usize, r: &mut Rng) -> Vec<Vec<f64>> {
    let n = lo.len();
    let mut corners: Vec<Vec<f64>> = (0..1usize << n).map(|c| corner(lo, hi, c)).collect();
    let size = |x: &Vec<f64>| x.iter().map(|v| v * v).sum::<f64>();
    corners.sort_by(|a, b| size(b).total_cmp(&size(a)));
    let mid: Vec<f64> = lo.iter().zip(hi).map(|(a, b)| 0.5 * (a + b)).collect();
    let mut out = corners;
    for i in 0..n {
        for end in [lo[i], hi[i]] {
            let mut f = mid.clone();
            f[i] = end;
            out.push(f);
        }
    }
    out.push(mid);
    for _ in 0..random {
        out.push(lo.iter().zip(hi).map(|(a, b)| r.range(*a, *b)).collect());
    }
    out
}

/// For a box holding the origin: its corners (the non-zero ones) and its centre, scaled
/// by 1e-2, 1e-4 and 1e-6 (still in the box, which is star-shaped about the origin).
pub fn near_origin(lo: &[f64], hi: &[f64]) -> Vec<Vec<f64>> {
    if !lo.iter().zip(hi).all(|(a, b)| *a <= 0.0 && 0.0 <= *b) {
        return Vec::new();
    }
    let n = lo.len();
    let mut dirs: Vec<Vec<f64>> = (0..1usize << n).map(|c| corner(lo, hi, c)).filter(|x| x.iter().any(|v| *v != 0.0)).collect();
    dirs.push(lo.iter().zip(hi).map(|(a, b)| 0.5 * (a + b)).collect());
    let mut out = Vec::new();
    for s in [1e-2, 1e-4, 1e-6] {
        out.extend(dirs.iter().filter(|d| d.iter().any(|v| *v != 0.0)).map(|d| d.iter().map(|v| v * s).collect::<Vec<f64>>()));
    }
    out
}
