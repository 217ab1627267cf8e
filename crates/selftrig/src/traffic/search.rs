//! Deciding sequences of inter-sample times: seeded sample directions (the witnesses), the
//! S-procedure certificate (unreachable), a local refinement of the best directions, else
//! undecided; and the levels of sequences, each a child of a sequence not proved unreachable.

use std::collections::HashMap;

use super::certificate::{self, Certificate};
use super::maps::{normalize, specs, Maps, Spec};
use super::TrafficError;
use crate::seeded::{gaussian, sphere_points, SplitMix64};

/// Smallest margin (`|y' N_i y| / |y|^2`, normalised `N_i`) of a point decision kept as a
/// witness: rounding in the midpoint maps is far below it.
pub const MIN_MARGIN: f64 = 1e-9;

/// Most sequences of one level.
pub const MAX_CANDIDATES: usize = 4096;

/// What is known of a sequence (or a transition).
#[derive(Debug, Clone, PartialEq)]
pub enum Decision {
    /// Realised by the witness (a unit vector).
    Reachable(Vec<f64>),
    /// No nonzero state realises it.
    Unreachable(Certificate),
    /// Neither.
    Undecided,
}

impl Decision {
    /// Not proved unreachable.
    pub fn possible(&self) -> bool {
        !matches!(self, Decision::Unreachable(_))
    }
}

/// The seeded directions and, per prefix of their sequences, the three with the largest margin.
pub struct Sampled {
    /// Unit vectors.
    pub x: Vec<Vec<f64>>,
    /// Sequence prefix -> `(margin, index)`, best first.
    pub best: HashMap<Vec<u64>, Vec<(f64, usize)>>,
}

/// `count` directions: equally spaced points of the sphere (half) and seeded Gaussian ones.
pub fn sample(maps: &Maps, levels: usize, count: usize, seed: u64) -> Sampled {
    let n = maps.n;
    let mut x = sphere_points(n, count / 2, 1.0);
    let mut rng = SplitMix64(seed);
    while x.len() < count {
        let mut v: Vec<f64> = (0..n).map(|_| gaussian(&mut rng)).collect();
        normalize(&mut v);
        x.push(v);
    }
    let mut best: HashMap<Vec<u64>, Vec<(f64, usize)>> = HashMap::new();
    for (j, xj) in x.iter().enumerate() {
        let (ks, margins) = maps.trace(xj, levels);
        for l in 1..=levels {
            keep(best.entry(ks[..l].to_vec()).or_default(), (margins[l - 1], j));
        }
    }
    Sampled { x, best }
}

/// Keeps the three largest margins.
pub fn keep(v: &mut Vec<(f64, usize)>, c: (f64, usize)) {
    v.push(c);
    v.sort_by(|a, b| b.0.total_cmp(&a.0));
    v.truncate(3);
}

/// Decides the constraints `cons`: a sampled hit in `hits` (`confirm`ed), a certificate, a
/// refined point (`confirm`ed), else undecided.
pub fn decide(maps: &Maps, sampled: &Sampled, cons: &[Spec], hits: &[(f64, Vec<f64>)], confirm: &dyn Fn(&[f64]) -> bool, seed: u64) -> Decision {
    for (margin, x) in hits {
        if *margin > MIN_MARGIN && maps.score(cons, x) > MIN_MARGIN && confirm(x) {
            return Decision::Reachable(x.clone());
        }
    }
    let enclosed: Vec<_> = cons.iter().map(|s| maps.constraint(s)).collect();
    if let Some(c) = certificate::find(&enclosed) {
        return Decision::Unreachable(c);
    }
    match refine(maps, sampled, cons, seed) {
        Some(x) if confirm(&x) => Decision::Reachable(x),
        _ => Decision::Undecided,
    }
}

/// Hill climbing on the score of `cons` from the three best of the first 512 directions.
fn refine(maps: &Maps, sampled: &Sampled, cons: &[Spec], seed: u64) -> Option<Vec<f64>> {
    let mut starts: Vec<(f64, usize)> = sampled.x.iter().take(512).enumerate().map(|(j, x)| (maps.score(cons, x), j)).collect();
    starts.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut rng = SplitMix64(seed);
    for &(s0, j) in starts.iter().take(3) {
        let (mut x, mut s, mut sigma) = (sampled.x[j].clone(), s0, 0.3);
        for _ in 0..300 {
            if s > 10.0 * MIN_MARGIN {
                return Some(x);
            }
            let mut y: Vec<f64> = x.iter().map(|v| v + sigma * gaussian(&mut rng)).collect();
            normalize(&mut y);
            let sy = maps.score(cons, &y);
            if sy > s {
                (x, s) = (y, sy);
            } else {
                sigma = (sigma * 0.97).max(1e-6);
            }
        }
        if s > 10.0 * MIN_MARGIN {
            return Some(x);
        }
    }
    None
}

/// One decided sequence.
#[derive(Debug, Clone)]
pub struct Node {
    /// The inter-sample times, in checks.
    pub k: Vec<u64>,
    /// Its decision.
    pub decision: Decision,
}

/// The levels `1..=levels` of sequences (level `l`: the children of the sequences of level
/// `l - 1` not proved unreachable); witnesses of the levels from `confirm_from` on are
/// `confirm`ed by the caller (simulated).
pub fn explore(
    maps: &Maps,
    sampled: &Sampled,
    levels: usize,
    confirm_from: usize,
    confirm: &dyn Fn(&[u64], &[f64]) -> bool,
) -> Result<Vec<Vec<Node>>, TrafficError> {
    let mut out: Vec<Vec<Node>> = Vec::new();
    for level in 1..=levels {
        let parents: Vec<Vec<u64>> = match out.last() {
            None => vec![vec![]],
            Some(prev) => prev.iter().filter(|n| n.decision.possible()).map(|n| n.k.clone()).collect(),
        };
        let candidates: Vec<Vec<u64>> = parents.iter().flat_map(|p| (1..=maps.kbar).map(move |k| [p.as_slice(), &[k]].concat())).collect();
        if candidates.len() > MAX_CANDIDATES {
            return Err(TrafficError::TooLarge { level, candidates: candidates.len(), limit: MAX_CANDIDATES });
        }
        let nodes = candidates
            .into_iter()
            .enumerate()
            .map(|(c, k)| {
                let cons = specs(&k, maps.kbar, &[]);
                let hits: Vec<(f64, Vec<f64>)> = sampled.best.get(&k).into_iter().flatten().map(|&(m, j)| (m, sampled.x[j].clone())).collect();
                let check = |x: &[f64]| level < confirm_from || confirm(&k, x);
                let decision = decide(maps, sampled, &cons, &hits, &check, 0x7261_6666_6963 ^ ((level as u64) << 32) ^ c as u64);
                Node { k, decision }
            })
            .collect();
        out.push(nodes);
    }
    Ok(out)
}
