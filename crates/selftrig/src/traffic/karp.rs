//! Karp's minimum cycle mean (Karp 1978) on a graph with integer node weights (an edge from
//! `u` costs the weight of `u`), exact in integer arithmetic, with a cycle that attains it.

/// A cycle mean `num / den` and the cycle (nodes in order, the first not repeated).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CycleMean {
    /// Sum of the weights on the cycle.
    pub num: i64,
    /// Its length.
    pub den: i64,
    /// The nodes of the cycle.
    pub cycle: Vec<usize>,
}

/// The minimum mean cycle of the graph `succ` (`succ[u]`: the successors of `u`) with node
/// weights `w`, `None` without a cycle.
///
/// `D_k(v)`: the least weight of a walk of `k` edges ending at `v` (from any node, `D_0 = 0`);
/// `lambda = min_v max_{k < n} (D_n(v) - D_k(v)) / (n - k)` (Karp's theorem). A cycle attaining
/// it lies on the least walk of `n` edges to the minimising `v`: the walk is split into its
/// simple cycles and the one of least mean is returned (its mean is `lambda`).
pub fn min_cycle_mean(succ: &[Vec<usize>], w: &[i64]) -> Option<CycleMean> {
    let n = succ.len();
    if n == 0 {
        return None;
    }
    const INF: i64 = i64::MAX / 4;
    let mut d = vec![vec![INF; n]; n + 1];
    let mut pred = vec![vec![usize::MAX; n]; n + 1];
    d[0].iter_mut().for_each(|x| *x = 0);
    for k in 1..=n {
        for u in 0..n {
            if d[k - 1][u] == INF {
                continue;
            }
            for &v in &succ[u] {
                let c = d[k - 1][u] + w[u];
                if c < d[k][v] {
                    d[k][v] = c;
                    pred[k][v] = u;
                }
            }
        }
    }
    // (num, den) of the best v, compared as fractions
    let mut best: Option<(i64, i64, usize)> = None;
    for (v, &last) in d[n].iter().enumerate() {
        if last == INF {
            continue;
        }
        let mut worst: Option<(i64, i64)> = None;
        for (k, dk) in d.iter().enumerate().take(n) {
            if dk[v] == INF {
                continue;
            }
            let (num, den) = (last - dk[v], (n - k) as i64);
            if worst.is_none_or(|(a, b)| num * b > a * den) {
                worst = Some((num, den));
            }
        }
        if let Some((num, den)) = worst {
            if best.is_none_or(|(a, b, _)| num * b < a * den) {
                best = Some((num, den, v));
            }
        }
    }
    let (_, _, v) = best?;
    // the walk of n edges ending at v, backwards
    let mut walk = vec![v];
    let mut cur = v;
    for k in (1..=n).rev() {
        cur = pred[k][cur];
        walk.push(cur);
    }
    walk.reverse();
    least_cycle_on(&walk, w)
}

/// The simple cycle of least mean among those the walk `walk` closes.
fn least_cycle_on(walk: &[usize], w: &[i64]) -> Option<CycleMean> {
    let mut best: Option<CycleMean> = None;
    for end in 0..walk.len() {
        if let Some(start) = walk[..end].iter().rposition(|&x| x == walk[end]) {
            let cycle = walk[start..end].to_vec();
            let num: i64 = cycle.iter().map(|&u| w[u]).sum();
            let den = cycle.len() as i64;
            if best.as_ref().is_none_or(|b| num * b.den < b.num * den) {
                best = Some(CycleMean { num, den, cycle });
            }
        }
    }
    best
}

/// The maximum mean cycle: the minimum of the negated weights.
pub fn max_cycle_mean(succ: &[Vec<usize>], w: &[i64]) -> Option<CycleMean> {
    negated(min_cycle_mean, succ, w)
}

/// The maximum mean cycle by `min`, a minimum mean cycle, on the negated weights.
fn negated(min: fn(&[Vec<usize>], &[i64]) -> Option<CycleMean>, succ: &[Vec<usize>], w: &[i64]) -> Option<CycleMean> {
    let neg: Vec<i64> = w.iter().map(|x| -x).collect();
    min(succ, &neg).map(|c| CycleMean { num: -c.num, cycle: c.cycle, den: c.den })
}

/// The strongly connected components of `succ` (Kosaraju's algorithm, iterative), each a list
/// of nodes.
pub fn components(succ: &[Vec<usize>]) -> Vec<Vec<usize>> {
    let n = succ.len();
    let mut seen = vec![false; n];
    let mut order = Vec::with_capacity(n);
    for s in 0..n {
        if seen[s] {
            continue;
        }
        seen[s] = true;
        let mut stack = vec![(s, 0usize)];
        while let Some(top) = stack.last_mut() {
            let u = top.0;
            if top.1 < succ[u].len() {
                let v = succ[u][top.1];
                top.1 += 1;
                if !seen[v] {
                    seen[v] = true;
                    stack.push((v, 0));
                }
            } else {
                order.push(u);
                stack.pop();
            }
        }
    }
    let mut pred = vec![Vec::new(); n];
    for (u, vs) in succ.iter().enumerate() {
        vs.iter().for_each(|&v| pred[v].push(u));
    }
    let mut comp = vec![usize::MAX; n];
    let mut out: Vec<Vec<usize>> = Vec::new();
    for &s in order.iter().rev() {
        if comp[s] != usize::MAX {
            continue;
        }
        let id = out.len();
        comp[s] = id;
        let (mut members, mut stack) = (vec![s], vec![s]);
        while let Some(u) = stack.pop() {
            for &v in &pred[u] {
                if comp[v] == usize::MAX {
                    comp[v] = id;
                    members.push(v);
                    stack.push(v);
                }
            }
        }
        out.push(members);
    }
    out
}

/// [`min_cycle_mean`] computed on each strongly connected component (every cycle lies in
/// one), so that its `n^2` table is of the largest component, not of the graph.
pub fn min_cycle_mean_by_components(succ: &[Vec<usize>], w: &[i64]) -> Option<CycleMean> {
    let mut best: Option<CycleMean> = None;
    let mut local = vec![usize::MAX; succ.len()];
    for members in components(succ) {
        members.iter().enumerate().for_each(|(i, &u)| local[u] = i);
        let sub: Vec<Vec<usize>> =
            members.iter().map(|&u| succ[u].iter().filter(|&&v| local[v] < members.len() && members[local[v]] == v).map(|&v| local[v]).collect()).collect();
        let ws: Vec<i64> = members.iter().map(|&u| w[u]).collect();
        if let Some(c) = min_cycle_mean(&sub, &ws) {
            if best.as_ref().is_none_or(|b| (c.num as i128) * (b.den as i128) < (b.num as i128) * (c.den as i128)) {
                best = Some(CycleMean { cycle: c.cycle.iter().map(|&i| members[i]).collect(), ..c });
            }
        }
        members.iter().for_each(|&u| local[u] = usize::MAX);
    }
    best
}

/// [`max_cycle_mean`] on each strongly connected component.
pub fn max_cycle_mean_by_components(succ: &[Vec<usize>], w: &[i64]) -> Option<CycleMean> {
    negated(min_cycle_mean_by_components, succ, w)
}
