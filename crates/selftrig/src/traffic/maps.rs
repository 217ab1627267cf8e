//! The maps of one PETC interval: `M_i` (`x(t_k + i h) = M_i x_k`, `u = K x_k` held) and the
//! forms `N_i = [M_i; I]' S [M_i; I]` of the rule at check `i`, as interval enclosures and as
//! their midpoints; the point evaluation of the inter-sample times of a state.

use super::certificate::Constraint;
use super::imat::{expm, IMat};
use super::linear::LinearLoop;

/// `M_i` and `N_i` for `i = 1..=kbar` (index `i - 1`).
#[derive(Debug, Clone)]
pub struct Maps {
    /// States.
    pub n: usize,
    /// The heartbeat `kbar`.
    pub kbar: u64,
    /// Enclosures of `M_i`.
    pub m: Vec<IMat>,
    /// Enclosures of `N_i` (symmetric).
    pub nq: Vec<IMat>,
    /// Midpoints of `M_i`.
    pub m_pt: Vec<Vec<f64>>,
    /// Midpoints of `N_i`, each divided by its Frobenius norm (zero matrices stay zero).
    pub n_pt: Vec<Vec<f64>>,
}

impl Maps {
    /// The maps of `lp` with checking period `h` and heartbeat `kbar`: `E = exp([[A, BK], [0,
    /// 0]] h)` enclosed once, `E_i = E^i` by interval products, `M_i = E_i[x, x] + E_i[x, x_k]`.
    pub fn new(lp: &LinearLoop, h: f64, kbar: u64) -> Maps {
        let n = lp.n;
        let e = expm(&lp.augmented(), h);
        let mut ei = IMat::identity(2 * n);
        let (mut m, mut nq) = (Vec::new(), Vec::new());
        for _ in 0..kbar {
            ei = ei.mul(&e);
            let mi = ei.block(0, 0, n, n).add(&ei.block(0, n, n, n));
            let mut z = IMat::zeros(2 * n, n);
            for r in 0..n {
                for c in 0..n {
                    z.a[r * n + c] = mi.at(r, c);
                }
                z.a[(n + r) * n + r] = selftrig_expr::Interval::point(1.0);
            }
            nq.push(z.transpose().mul(&lp.s).mul(&z).sym());
            m.push(mi);
        }
        let m_pt = m.iter().map(IMat::mid).collect();
        let n_pt = nq
            .iter()
            .map(|q| {
                let v = q.mid();
                let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
                v.iter().map(|x| if norm > 0.0 { x / norm } else { 0.0 }).collect()
            })
            .collect();
        Maps { n, kbar, m, nq, m_pt, n_pt }
    }

    /// `M_i y` (midpoint), normalised to the unit sphere (the regions are cones).
    pub fn step(&self, i: u64, y: &[f64]) -> Vec<f64> {
        let mut out = mat_vec(&self.m_pt[i as usize - 1], self.n, y);
        normalize(&mut out);
        out
    }

    /// `y' N_i y / |y|^2` with the normalised midpoint `N_i` (0 at `y = 0`).
    pub fn form(&self, i: u64, y: &[f64]) -> f64 {
        let r2: f64 = y.iter().map(|v| v * v).sum();
        if r2 == 0.0 {
            return 0.0;
        }
        let v = mat_vec(&self.n_pt[i as usize - 1], self.n, y);
        v.iter().zip(y).map(|(a, b)| a * b).sum::<f64>() / r2
    }

    /// The first `levels` inter-sample times from `x` and, per level, the smallest margin of
    /// the decisions so far (`|y' N_i y| / |y|^2`, normalised `N_i`).
    pub fn trace(&self, x: &[f64], levels: usize) -> (Vec<u64>, Vec<f64>) {
        let mut y = x.to_vec();
        normalize(&mut y);
        let (mut ks, mut margins, mut margin) = (Vec::new(), Vec::new(), f64::INFINITY);
        for _ in 0..levels {
            let mut k = self.kbar;
            for i in 1..=self.kbar {
                let g = self.form(i, &y);
                if i < self.kbar {
                    margin = margin.min(g.abs());
                }
                if g > 0.0 {
                    k = i;
                    break;
                }
            }
            ks.push(k);
            margins.push(margin);
            y = self.step(k, &y);
        }
        (ks, margins)
    }

    /// The smallest signed margin of `x` in the constraints: positive when every one holds
    /// strictly (`> 0` where it fires, `< 0` where not).
    pub fn score(&self, cons: &[Spec], x: &[f64]) -> f64 {
        let mut best = f64::INFINITY;
        for c in cons {
            let mut y = x.to_vec();
            normalize(&mut y);
            for &k in &c.path {
                y = self.step(k, &y);
            }
            let g = self.form(c.check, &y);
            best = best.min(if c.fires { g } else { -g });
        }
        best
    }

    /// The enclosure of the constraint `spec`: `P' N_check P`, `P` the product of the `M`s of
    /// its path.
    pub fn constraint(&self, spec: &Spec) -> Constraint {
        let mut p = IMat::identity(self.n);
        for &k in &spec.path {
            p = self.m[k as usize - 1].mul(&p);
        }
        let g = p.transpose().mul(&self.nq[spec.check as usize - 1]).mul(&p).sym();
        Constraint { path: spec.path.clone(), check: spec.check, fires: spec.fires, g }
    }
}

/// A constraint before its matrix is enclosed (see [`Constraint`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Spec {
    /// The inter-sample times leading to the sample checked.
    pub path: Vec<u64>,
    /// The check.
    pub check: u64,
    /// Whether the rule fires there.
    pub fires: bool,
}

/// The constraints of the inter-sample times `seq` of the sample reached from `x` through
/// `prefix`: at each step, not fired at the checks before `k`, fired at `k` unless `k = kbar`.
pub fn specs(seq: &[u64], kbar: u64, prefix: &[u64]) -> Vec<Spec> {
    let mut out = Vec::new();
    for l in 0..seq.len() {
        let path: Vec<u64> = prefix.iter().chain(&seq[..l]).copied().collect();
        for i in 1..seq[l] {
            out.push(Spec { path: path.clone(), check: i, fires: false });
        }
        if seq[l] < kbar {
            out.push(Spec { path, check: seq[l], fires: true });
        }
    }
    out
}

fn mat_vec(m: &[f64], n: usize, y: &[f64]) -> Vec<f64> {
    (0..n).map(|i| (0..n).map(|j| m[i * n + j] * y[j]).sum()).collect()
}

/// `y / |y|` (unchanged at 0).
pub fn normalize(y: &mut [f64]) {
    let r = y.iter().map(|v| v * v).sum::<f64>().sqrt();
    if r > 0.0 {
        y.iter_mut().for_each(|v| *v /= r);
    }
}
