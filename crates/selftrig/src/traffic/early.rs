//! Early transitions: a scheduler forces an update at check `i < k` of a region whose rule
//! has not fired; the regions the sample `M_i x` can then be in.

use std::collections::HashMap;

use super::maps::{specs, Maps};
use super::search::{decide, keep, Decision, Sampled};
use super::{Region, RegionStatus, Transition, Undecided};

/// Key of an early transition: the region's `k`, the forced check, the next region's `k`.
type Key = (Vec<u64>, u64, Vec<u64>);

/// The sampled early transitions of every length up to `depth`: per key, the best margins.
fn sampled_early(maps: &Maps, sampled: &Sampled, depth: usize) -> HashMap<Key, Vec<(f64, usize)>> {
    let mut out: HashMap<Key, Vec<(f64, usize)>> = HashMap::new();
    for (j, x) in sampled.x.iter().enumerate() {
        let (ks, mx) = maps.trace(x, depth);
        for i in 1..ks[0] {
            let y = maps.step(i, x);
            let (ky, my) = maps.trace(&y, depth);
            for l in [1, depth] {
                let key = (ks[..l].to_vec(), i, ky[..l].to_vec());
                keep(out.entry(key).or_default(), (mx[l - 1].min(my[l - 1]), j));
            }
        }
    }
    out
}

/// The early transitions between the regions not proved unreachable: for each region `r`,
/// check `i < r.k[0]` and region `r2`, decided on the constraints of `r` on `x` and of `r2` on
/// `M_i x` (witness: the exact-map point evaluation, not simulated); the pairs of first
/// inter-sample times are decided first, and a longer triple whose pair is unreachable is too.
pub fn early(maps: &Maps, sampled: &Sampled, regions: &[Region], seed: u64, undecided: &mut Vec<Undecided>) -> Vec<Transition> {
    let live: Vec<&Region> = regions.iter().filter(|r| r.status != RegionStatus::Unreachable).collect();
    let depth = regions.iter().map(|r| r.k.len()).max().unwrap_or(1);
    let hits = sampled_early(maps, sampled, depth);
    let mut pairs: HashMap<(u64, u64, u64), Decision> = HashMap::new();
    let judge = |a: &[u64], i: u64, b: &[u64], c: u64| {
        let mut cons = specs(a, maps.kbar, &[]);
        cons.extend(specs(b, maps.kbar, &[i]));
        let key = (a.to_vec(), i, b.to_vec());
        let found: Vec<(f64, Vec<f64>)> = hits.get(&key).into_iter().flatten().map(|&(m, j)| (m, sampled.x[j].clone())).collect();
        decide(maps, sampled, &cons, &found, &|_: &[f64]| true, seed ^ 0x0065_6172_6c79 ^ c)
    };
    let mut out: Vec<Transition> = Vec::new();
    let mut count = 0u64;
    for r in &live {
        for i in 1..r.k[0] {
            let mut to = Vec::new();
            for r2 in &live {
                count += 1;
                let pair = (r.k[0], i, r2.k[0]);
                let first = pairs.entry(pair).or_insert_with(|| judge(&r.k[..1], i, &r2.k[..1], count)).clone();
                let d = if depth == 1 || !first.possible() { first } else { judge(&r.k, i, &r2.k, count) };
                match d {
                    Decision::Unreachable(_) => continue,
                    Decision::Undecided => undecided.push(Undecided::Transition { from: r.id, to: r2.id, early: Some(i) }),
                    Decision::Reachable(_) => {}
                }
                to.push(r2.id);
            }
            if !to.is_empty() {
                out.push(Transition { from: r.id, to, early: Some(i) });
            }
        }
    }
    out
}
