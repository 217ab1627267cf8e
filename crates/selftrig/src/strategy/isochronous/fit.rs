//! The coefficients of the comparison inequality (C) by sampling, a linear program and
//! exchange rounds, and their check (sections 4 and 5 of the module documentation).

use super::closed_loop::FastPolys;
use super::lp::{lp_min, LpError};
use super::{IsochronousSettings, Rule};
use crate::seeded::{gaussian, SplitMix64};

/// Rounds of the exchange method (violated check points added to the LP).
const ROUNDS: usize = 4;
/// Radii of the LP rows per direction (geometric in the shell, with 1).
const LP_RADII: usize = 5;
/// Radii scanned per direction when maximising the residual.
const CHECK_RADII: usize = 33;
/// Safety factor on the largest violation found by the final check.
const SAFETY: f64 = 1.5;

/// The fit of the coefficients of (C) for one extended system.
pub(super) struct Fitter {
    pub n: usize,
    pub p: usize,
    pub has_w: bool,
    pub alpha: i32,
    pub rule: Rule,
    pub shell: [f64; 2],
    /// `L^0 phi .. L^p phi, g`.
    pub fast: FastPolys,
}

/// The coefficients of (C) and what the bound needs besides.
pub(super) struct Fit {
    /// `d_0 .. d_{p-1}`.
    pub d: Vec<f64>,
    /// `d_c`, margin included.
    pub dc: f64,
    /// The mean `|phi|` of the sampled initial states (the scale of the constant state).
    pub kappa: f64,
    /// `T_s` of (S).
    pub stay: f64,
    /// The margin added to `d_c` after the final check.
    pub margin: f64,
    /// `[m_lo, m_hi]` of the radial rate `g`.
    pub rate: [f64; 2],
}

/// A sampled direction on the unit sphere of `(x, e, w)` and its values
/// `L^0 phi .. L^p phi, g`.
struct Sample {
    z: Vec<f64>,
    vals: Vec<f64>,
    start: bool,
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|a| a * a).sum::<f64>().sqrt()
}

impl Fitter {
    fn rho(&self, z: &[f64]) -> f64 {
        match self.rule {
            Rule::Relative { c } => c * norm(&z[..self.n]),
            Rule::Lebesgue { delta } => delta * z[2 * self.n].max(0.0),
        }
    }

    /// A direction in the region `{|z| = 1, phi <= 0, w >= 0}`; `mode` 0: `e = 0`, 1: `e` on
    /// the boundary `phi = 0`, 2: `e` uniform inside.
    fn direction(&self, rng: &mut SplitMix64, mode: usize) -> Vec<f64> {
        let n = self.n;
        let mut z = vec![0.0; 2 * n + 1];
        loop {
            for v in z[..n].iter_mut() {
                *v = gaussian(rng);
            }
            z[2 * n] = if self.has_w { gaussian(rng).abs() } else { 0.0 };
            let r = (norm(&z[..n]).powi(2) + z[2 * n] * z[2 * n]).sqrt();
            if r > 1e-9 {
                for v in z[..n].iter_mut() {
                    *v /= r;
                }
                z[2 * n] /= r;
                break;
            }
        }
        let rho = self.rho(&z);
        if mode > 0 && rho > 0.0 {
            let u: Vec<f64> = (0..n).map(|_| gaussian(rng)).collect();
            let un = norm(&u).max(1e-300);
            let scale = if mode == 1 { rho } else { rho * rng.uniform().powf(1.0 / n as f64) };
            for (k, v) in u.iter().enumerate() {
                z[n + k] = v / un * scale;
            }
        }
        let r = norm(&z);
        z.iter_mut().for_each(|v| *v /= r);
        z
    }

    /// Back into the region after a perturbation.
    fn project(&self, z: &mut [f64]) {
        let n = self.n;
        z[2 * n] = if self.has_w { z[2 * n].max(0.0) } else { 0.0 };
        let rho = self.rho(z);
        let en = norm(&z[n..2 * n]);
        if en > rho {
            let k = if en > 0.0 { rho / en } else { 0.0 };
            z[n..2 * n].iter_mut().for_each(|v| *v *= k);
        }
        let r = norm(z);
        if r > 0.0 {
            z.iter_mut().for_each(|v| *v /= r);
        } else {
            z[0] = 1.0;
        }
    }

    /// `L^0 phi .. L^p phi, g` at the direction `z = (x, e, w)`.
    fn values(&self, z: &[f64], pw: &mut Vec<f64>, pt: &mut Vec<f64>, out: &mut [f64]) {
        let n = self.n;
        pt.clear();
        pt.extend_from_slice(&z[..n]);
        pt.extend((0..n).map(|i| z[i] + z[n + i]));
        pt.push(z[2 * n]);
        self.fast.eval(pt, pw, out);
    }

    fn sample(&self, rng: &mut SplitMix64, count: usize) -> Vec<Sample> {
        let (mut pw, mut pt) = (Vec::new(), Vec::new());
        (0..count)
            .map(|j| {
                let mode = j % 3;
                let z = self.direction(rng, mode);
                let mut vals = vec![0.0; self.p + 2];
                self.values(&z, &mut pw, &mut pt, &mut vals);
                Sample { z, vals, start: mode == 0 }
            })
            .collect()
    }

    /// The LP row `(s^2 v_0, s^(2+alpha) v_1, .., 1)` and its right-hand side `s^(2+p alpha) v_p`:
    /// (C) at `z = s u` by homogeneity (`L^i phi` has degree `2 + i alpha`, section 4).
    fn row(&self, vals: &[f64], s: f64) -> (Vec<f64>, f64) {
        let sa = s.powi(self.alpha);
        let mut k = s * s;
        let mut a = Vec::with_capacity(self.p + 1);
        for v in &vals[..self.p] {
            a.push(k * v);
            k *= sa;
        }
        a.push(1.0);
        (a, k * vals[self.p])
    }

    /// The violation of (C) at `z = s u`: `s^(2+p alpha) v_p - sum d_i s^(2+i alpha) v_i - d_c`.
    fn residual(&self, vals: &[f64], s: f64, d: &[f64], dc: f64) -> f64 {
        let sa = s.powi(self.alpha);
        let mut k = s * s;
        let mut rhs = 0.0;
        for (v, di) in vals[..self.p].iter().zip(d) {
            rhs += di * k * v;
            k *= sa;
        }
        k * vals[self.p] - rhs - dc
    }

    /// `max over s in the shell` of the residual, and the maximiser.
    fn residual_max(&self, vals: &[f64], d: &[f64], dc: f64) -> (f64, f64) {
        let [a, b] = self.shell;
        let ratio = (b / a).powf(1.0 / (CHECK_RADII - 1) as f64);
        let mut best = (f64::NEG_INFINITY, a);
        let mut best_k = 0;
        for k in 0..CHECK_RADII {
            let s = if k + 1 == CHECK_RADII { b } else { a * ratio.powi(k as i32) };
            let r = self.residual(vals, s, d, dc);
            if r > best.0 || r.is_nan() {
                best = (r, s);
                best_k = k;
            }
        }
        // Golden-section refinement in log s around the best grid point.
        let lo = (a * ratio.powi(best_k as i32 - 1)).max(a).ln();
        let hi = (a * ratio.powi(best_k as i32 + 1)).min(b).ln();
        let g = 0.5 * (5f64.sqrt() - 1.0);
        let (mut l, mut h) = (lo, hi);
        for _ in 0..30 {
            let m1 = h - g * (h - l);
            let m2 = l + g * (h - l);
            if self.residual(vals, m1.exp(), d, dc) > self.residual(vals, m2.exp(), d, dc) {
                h = m2;
            } else {
                l = m1;
            }
        }
        let s = (0.5 * (l + h)).exp();
        let r = self.residual(vals, s, d, dc);
        if r > best.0 {
            best = (r, s);
        }
        best
    }

    /// Local random-search ascent of `obj` from `z`, inside the region.
    fn ascend(&self, z: &[f64], rng: &mut SplitMix64, iters: usize, obj: &dyn Fn(&[f64]) -> f64) -> (Vec<f64>, f64) {
        let mut best = z.to_vec();
        let mut fb = obj(&best);
        let mut sigma = 0.05;
        let mut cand = vec![0.0; z.len()];
        for _ in 0..iters {
            for (c, b) in cand.iter_mut().zip(&best) {
                *c = b + sigma * gaussian(rng);
            }
            self.project(&mut cand);
            let fc = obj(&cand);
            if fc > fb {
                best.copy_from_slice(&cand);
                fb = fc;
                sigma = (sigma * 1.5).min(0.3);
            } else {
                sigma = (sigma * 0.85).max(1e-6);
            }
        }
        (best, fb)
    }

    fn vals_of(&self, z: &[f64]) -> Vec<f64> {
        let (mut pw, mut pt) = (Vec::new(), Vec::new());
        let mut vals = vec![0.0; self.p + 2];
        self.values(z, &mut pw, &mut pt, &mut vals);
        vals
    }

    /// Largest residual over `set` (each maximised over the shell) and over local ascents
    /// from its `starts` worst members; returns the violated points `(vals, s, residual)`.
    fn check(&self, set: &[Sample], d: &[f64], dc: f64, rng: &mut SplitMix64, starts: usize) -> (f64, Vec<(Vec<f64>, f64, f64)>) {
        let mut scored: Vec<(f64, f64, usize)> = set
            .iter()
            .enumerate()
            .map(|(j, smp)| {
                let (r, s) = self.residual_max(&smp.vals, d, dc);
                (r, s, j)
            })
            .collect();
        scored.sort_by(|a, b| b.0.total_cmp(&a.0));
        let mut worst = scored.first().map_or(f64::NEG_INFINITY, |x| x.0);
        let mut violated: Vec<(Vec<f64>, f64, f64)> = scored.iter().filter(|x| x.0 > 0.0).map(|x| (set[x.2].vals.clone(), x.1, x.0)).collect();
        let obj = |z: &[f64]| self.residual_max(&self.vals_of(z), d, dc).0;
        for x in scored.iter().take(starts) {
            let (z, r) = self.ascend(&set[x.2].z, rng, 60, &obj);
            if r > worst {
                worst = r;
            }
            if r > 0.0 {
                let vals = self.vals_of(&z);
                let s = self.residual_max(&vals, d, dc).1;
                violated.push((vals, s, r));
            }
        }
        (worst, violated)
    }

    fn lp_radii(&self) -> Vec<f64> {
        let [a, b] = self.shell;
        let mut r: Vec<f64> = (0..LP_RADII).map(|k| (a.ln() + (b / a).ln() * k as f64 / (LP_RADII - 1) as f64).exp()).collect();
        r.push(1.0);
        r.sort_by(f64::total_cmp);
        r.dedup_by(|x, y| (*x - *y).abs() < 1e-12);
        r
    }

    /// The fit of section 5: the LP on `sphere_points` directions, exchange rounds, the final
    /// check and its margin, the radial rates and the stay time.
    pub fn fit(&self, settings: &IsochronousSettings) -> Result<Fit, LpError> {
        let mut rng = SplitMix64(settings.seed);
        let npts = settings.sphere_points;
        let lp_set = self.sample(&mut rng, npts);
        let (d, mut dc) = self.solve(&lp_set, npts, &mut rng)?;
        // Final check on fresh samples.
        let set = self.sample(&mut rng, 4 * npts);
        let margin = self.margin(&set, &lp_set, &d, dc, &mut rng);
        dc += margin;
        let rate = self.rate_bounds(&set, &lp_set, &mut rng);
        let stay = stay_time(self.alpha, self.shell, rate);
        let kappa = {
            let starts: Vec<&Sample> = lp_set.iter().filter(|s| s.start).collect();
            let m = starts.iter().map(|s| s.vals[0].abs()).sum::<f64>() / starts.len().max(1) as f64;
            if m > 0.0 && m.is_finite() {
                m
            } else {
                1.0
            }
        };
        if !(d.iter().all(|v| v.is_finite()) && dc.is_finite()) {
            return Err(LpError::NonFinite);
        }
        Ok(Fit { d, dc, kappa, stay, margin, rate })
    }

    /// The LP of section 4 on `lp_set` at the radii of [`Fitter::lp_radii`], then up to
    /// `ROUNDS` exchange rounds; `(d, d_c)` clamped at 0.
    fn solve(&self, lp_set: &[Sample], npts: usize, rng: &mut SplitMix64) -> Result<(Vec<f64>, f64), LpError> {
        let p = self.p;
        let mut rows = Vec::new();
        let mut rhs = Vec::new();
        for smp in lp_set {
            for s in self.lp_radii() {
                let (a, r) = self.row(&smp.vals, s);
                rows.push(a);
                rhs.push(r);
            }
        }
        let obj = self.objective(lp_set);
        let mut sol = lp_min(&rows, &rhs, &obj)?;
        for _ in 0..ROUNDS {
            let set = self.sample(rng, 2 * npts);
            let (worst, violated) = self.check(&set, &sol[..p], sol[p], rng, 8);
            if worst <= 0.0 {
                break;
            }
            for (vals, s, _) in violated {
                let (a, r) = self.row(&vals, s);
                rows.push(a);
                rhs.push(r);
            }
            sol = lp_min(&rows, &rhs, &obj)?;
        }
        let d: Vec<f64> = sol[..p].iter().map(|&v| if v > 0.0 { v } else { 0.0 }).collect();
        let dc = if sol[p] > 0.0 { sol[p] } else { 0.0 };
        Ok((d, dc))
    }

    /// The LP objective: the mean, over the sampled initial states, of the initial value of
    /// `psi_{p-1}'` in the comparison system (K), `d_c + d_0 mean(phi) + sum_{i>0} d_i
    /// mean(max(L^i phi, 0))`.
    fn objective(&self, lp_set: &[Sample]) -> Vec<f64> {
        let p = self.p;
        let starts: Vec<&Sample> = lp_set.iter().filter(|s| s.start).collect();
        let mut obj = vec![0.0; p + 1];
        obj[p] = 1.0;
        for smp in &starts {
            for (i, (o, v)) in obj.iter_mut().zip(&smp.vals[..p]).enumerate() {
                *o += if i == 0 { *v } else { v.max(0.0) } / starts.len() as f64;
            }
        }
        obj
    }

    /// The margin of section 5, step 2: `1.5` times the largest violation of (C) found on
    /// `set` (and by ascents from its 16 worst points), plus `1e-12 max |L^p phi|`.
    fn margin(&self, set: &[Sample], lp_set: &[Sample], d: &[f64], dc: f64, rng: &mut SplitMix64) -> f64 {
        let p = self.p;
        let (worst, _) = self.check(set, d, dc, rng, 16);
        let scale = set.iter().chain(lp_set).map(|s| s.vals[p].abs()).fold(0.0, f64::max);
        SAFETY * worst.max(0.0) + 1e-12 * scale
    }

    /// `[m_lo, m_hi]` of the radial rate `g` on the unit sphere (section 5, step 3): the
    /// extremes over all samples and 8 ascents each way, widened by 10% of the larger magnitude.
    fn rate_bounds(&self, set: &[Sample], lp_set: &[Sample], rng: &mut SplitMix64) -> [f64; 2] {
        let g = self.p + 1;
        let all = || set.iter().chain(lp_set);
        let mut hi = all().map(|s| s.vals[g]).fold(f64::NEG_INFINITY, f64::max);
        let mut lo = all().map(|s| s.vals[g]).fold(f64::INFINITY, f64::min);
        let mut by: Vec<&Sample> = all().collect();
        by.sort_by(|a, b| b.vals[g].total_cmp(&a.vals[g]));
        let up = |z: &[f64]| self.vals_of(z)[g];
        let down = |z: &[f64]| -self.vals_of(z)[g];
        for smp in by.iter().take(8) {
            hi = hi.max(self.ascend(&smp.z, rng, 60, &up).1);
        }
        for smp in by.iter().rev().take(8) {
            lo = lo.min(-self.ascend(&smp.z, rng, 60, &down).1);
        }
        let spread = 0.1 * hi.abs().max(lo.abs());
        [lo - spread, hi + spread]
    }
}

/// The time (S) a trajectory from `|z| = 1` stays in the shell `[a, b]` when
/// `d|z|/dt = |z|^(alpha+1) g`, `g` in `[lo, hi]` (section 3).
pub(super) fn stay_time(alpha: i32, [a, b]: [f64; 2], [lo, hi]: [f64; 2]) -> f64 {
    let al = f64::from(alpha);
    let up = if hi <= 0.0 {
        f64::INFINITY
    } else if alpha == 0 {
        b.ln() / hi
    } else {
        (1.0 - b.powf(-al)) / (al * hi)
    };
    let down = if lo >= 0.0 {
        f64::INFINITY
    } else if alpha == 0 {
        (1.0 / a).ln() / -lo
    } else {
        (a.powf(-al) - 1.0) / (al * -lo)
    };
    up.min(down)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * (1.0 + b.abs())
    }

    #[test]
    fn stay_time_solves_the_radial_bound() {
        // alpha = 2, g <= 0.5: s^-2 >= 1 - t, s = 2 at t = 3/4.
        assert!(close(stay_time(2, [0.5, 2.0], [-1.0, 0.5]), 0.75, 1e-15));
        // Shrinking: s^-2 <= 1 + 2 t: s = 1/2 at t = 3/2 with g >= -1... the min of both.
        assert!(close(stay_time(2, [0.5, 2.0], [-1.0, 0.0]), 1.5, 1e-15));
        assert!(close(stay_time(0, [0.5, 2.0], [-1.0, 2.0]), 2f64.ln() / 2.0, 1e-15));
        assert_eq!(stay_time(1, [0.5, 2.0], [0.0, 0.0]), f64::INFINITY);
    }
}
