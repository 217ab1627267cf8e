//! The branch and bound over boxes of sampled states: each box is proved, found outside the
//! region, or split in two along its widest side; the boxes left when the budget runs out are
//! undecided.

use rayon::prelude::*;
use selftrig_expr::Interval;

/// What a box came to.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Outcome {
    /// The box misses the region (the ball `|x_k| <= R` or the box).
    Outside,
    /// The claim holds on the whole box, with this certified upper bound of the ratio.
    Proved(f64),
    /// Not proved: the best bound found (`inf` or NaN when there is none), and why no bound
    /// could be found when that is known (the plant undefined on the box, a jump, ...).
    Open(f64, Option<String>),
    /// Not proved, with this bound, which varies most along this state: split there.
    Split(f64, usize),
}

impl Outcome {
    /// Not proved, for the reason `why`.
    pub(crate) fn open_because(why: impl Into<String>) -> Outcome {
        Outcome::Open(f64::INFINITY, Some(why.into()))
    }
}

/// A box left undecided, with its bound.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct OpenBox {
    pub(crate) bounds: Vec<Interval>,
    pub(crate) ratio: f64,
    /// The bound of the box it was split from (NaN for a start box): the order in which a
    /// generation is judged when the budget cannot take all of it.
    pub(crate) parent: f64,
    /// Why it could not be proved, when known.
    pub(crate) why: Option<String>,
}

/// The result of a search.
#[derive(Debug, Clone, Default)]
pub(crate) struct Search {
    /// Boxes judged.
    pub(crate) boxes: usize,
    /// Volume of the proved boxes.
    pub(crate) proved_volume: f64,
    /// Largest ratio bound over the proved boxes.
    pub(crate) worst_ratio: f64,
    /// Boxes not proved (split to the budget or to the smallest width).
    pub(crate) open: Vec<OpenBox>,
    /// The splits along each state (a split at the origin counts once for every side it cuts).
    pub(crate) splits: Vec<usize>,
}

/// Split boxes no further than this fraction of the region's side.
const MIN_WIDTH_FRACTION: f64 = 1.0 / 65536.0;

/// Branch and bound from `start` (boxes covering the region), judging at most `budget` boxes,
/// in parallel and deterministically (a generation of boxes at a time, results in order;
/// `after_generation` is called between generations). A box left unjudged when the budget
/// runs out keeps its parent's reason.
pub(crate) fn search(
    start: Vec<Vec<Interval>>,
    side: f64,
    budget: usize,
    judge: impl Fn(&[Interval]) -> Outcome + Sync,
    mut after_generation: impl FnMut(),
) -> Search {
    let mut out = Search { splits: vec![0; start.first().map_or(0, Vec::len)], ..Search::default() };
    let mut frontier: Vec<OpenBox> = start.into_iter().map(|bounds| OpenBox { bounds, ratio: f64::NAN, parent: f64::NAN, why: None }).collect();
    let min_width = side * MIN_WIDTH_FRACTION;
    while !frontier.is_empty() {
        let room = budget.saturating_sub(out.boxes);
        if room == 0 {
            out.open.append(&mut frontier);
            break;
        }
        if frontier.len() > room {
            // The boxes nearest to proved first (the least bound of their parent).
            frontier.sort_by(|a, b| a.parent.total_cmp(&b.parent));
        }
        let rest = if frontier.len() > room { frontier.split_off(room) } else { Vec::new() };
        let outcomes: Vec<Outcome> = frontier.par_iter().map(|b| judge(&b.bounds)).collect();
        out.boxes += frontier.len();
        let mut next = Vec::new();
        for (b, o) in frontier.into_iter().zip(outcomes) {
            match o {
                Outcome::Outside => {}
                Outcome::Proved(r) => {
                    out.proved_volume += volume(&b.bounds);
                    out.worst_ratio = out.worst_ratio.max(r);
                }
                Outcome::Open(ratio, why) if widest(&b.bounds).1 <= min_width => out.open.push(OpenBox { bounds: b.bounds, ratio, parent: b.parent, why }),
                Outcome::Split(ratio, _) if widest(&b.bounds).1 <= min_width => out.open.push(OpenBox { bounds: b.bounds, ratio, parent: b.parent, why: None }),
                Outcome::Open(ratio, why) => next.extend(out.split(&b.bounds, None, ratio, why)),
                Outcome::Split(ratio, axis) => next.extend(out.split(&b.bounds, Some(axis), ratio, None)),
            }
        }
        out.open.extend(rest);
        frontier = next;
        after_generation();
    }
    out
}

impl Search {
    /// The pieces of the open box `b` (bound `ratio`, reason `why`), the splits counted.
    fn split(&mut self, b: &[Interval], axis: Option<usize>, ratio: f64, why: Option<String>) -> Vec<OpenBox> {
        let pieces = split(b, axis);
        for (i, count) in self.splits.iter_mut().enumerate() {
            if pieces[0][i] != b[i] {
                *count += 1;
            }
        }
        let parent = if ratio.is_nan() { f64::INFINITY } else { ratio };
        pieces.into_iter().map(|bounds| OpenBox { bounds, ratio: f64::NAN, parent, why: why.clone() }).collect()
    }
}

/// The box's volume.
pub(crate) fn volume(b: &[Interval]) -> f64 {
    b.iter().map(|v| v.hi - v.lo).product()
}

/// The index and width of the widest side.
fn widest(b: &[Interval]) -> (usize, f64) {
    b.iter().map(|v| v.hi - v.lo).enumerate().fold((0, 0.0), |m, (i, w)| if w > m.1 { (i, w) } else { m })
}

/// The pieces an open box is split into: at the origin along every side whose interior
/// holds it, when there is one (a box of the search then has the origin at a corner, as
/// the orthants do), else the halves along `axis` ([`bisect_along`]) or the widest side.
fn split(b: &[Interval], axis: Option<usize>) -> Vec<Vec<Interval>> {
    if b.iter().any(|v| v.lo < 0.0 && 0.0 < v.hi) {
        return split_at_origin(b);
    }
    match axis {
        Some(a) => bisect_along(b, a).to_vec(),
        None => bisect(b).to_vec(),
    }
}

/// The box `b` split at the origin along every side whose interior holds 0 (the origin a
/// corner of every piece when it is in `b`); `b` itself when there is no such side.
pub(crate) fn split_at_origin(b: &[Interval]) -> Vec<Vec<Interval>> {
    let mut pieces = vec![b.to_vec()];
    for (i, v) in b.iter().enumerate().filter(|(_, v)| v.lo < 0.0 && 0.0 < v.hi) {
        pieces = pieces
            .into_iter()
            .flat_map(|p| {
                let (mut lo, mut hi) = (p.clone(), p);
                lo[i] = Interval::new(v.lo, 0.0);
                hi[i] = Interval::new(0.0, v.hi);
                [lo, hi]
            })
            .collect();
    }
    pieces
}

/// The two halves of `b` along its widest side.
pub(crate) fn bisect(b: &[Interval]) -> [Vec<Interval>; 2] {
    halves(b, widest(b).0)
}

/// The smallest width, relative to the widest side, of a side a suggested split may halve
/// (narrower sides are left alone, so that every side keeps shrinking).
const MIN_SPLIT_ASPECT: f64 = 1.0 / 16.0;

/// The two halves of `b` along side `axis`, or along its widest side when `axis` is
/// [`MIN_SPLIT_ASPECT`] times narrower than it (or not a side).
pub(crate) fn bisect_along(b: &[Interval], axis: usize) -> [Vec<Interval>; 2] {
    let (i, w) = widest(b);
    match b.get(axis) {
        Some(v) if v.hi - v.lo >= w * MIN_SPLIT_ASPECT => halves(b, axis),
        _ => halves(b, i),
    }
}

/// The two halves of `b` along side `i`.
fn halves(b: &[Interval], i: usize) -> [Vec<Interval>; 2] {
    let mid = b[i].mid();
    let mut lo = b.to_vec();
    let mut hi = b.to_vec();
    lo[i] = Interval::new(b[i].lo, mid);
    hi[i] = Interval::new(mid, b[i].hi);
    [lo, hi]
}

/// The `2^n` orthants of the cube `[-r, r]^n` (the origin is a corner of each).
pub(crate) fn orthants(n: usize, r: f64) -> Vec<Vec<Interval>> {
    (0..1usize << n).map(|k| (0..n).map(|i| if k >> i & 1 == 0 { Interval::new(-r, 0.0) } else { Interval::new(0.0, r) }).collect()).collect()
}

/// The volume of the Euclidean ball of radius `r` in `n` dimensions.
pub(crate) fn ball_volume(n: usize, r: f64) -> f64 {
    // V_n = V_{n-2} 2 pi / n, V_0 = 1, V_1 = 2.
    let even = n & 1 == 0;
    let mut v = if even { 1.0 } else { 2.0 };
    let mut k = if even { 2 } else { 3 };
    while k <= n {
        v *= 2.0 * std::f64::consts::PI / k as f64;
        k += 2;
    }
    v * r.powi(n as i32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ball_volumes_match_closed_forms() {
        let pi = std::f64::consts::PI;
        for (n, v) in [(1, 2.0), (2, pi), (3, 4.0 * pi / 3.0), (4, pi * pi / 2.0), (5, 8.0 * pi * pi / 15.0)] {
            assert!((ball_volume(n, 1.0) - v).abs() < 1e-14 * v, "n = {n}");
        }
        assert!((ball_volume(3, 2.0) - 32.0 * pi / 3.0).abs() < 1e-12);
    }

    #[test]
    fn search_proves_what_judge_proves_and_counts_volume() {
        // Prove boxes entirely in x >= 0.25 of [-1, 1]^2; the rest is open down to the width.
        let judge = |b: &[Interval]| if b[0].lo >= 0.25 { Outcome::Proved(0.5) } else { Outcome::Open(2.0, None) };
        let s = search(orthants(2, 1.0), 2.0, 2000, judge, || {});
        // proved: the strip [0.25, 1] x [-1, 1] of area 1.5, exactly (dyadic boundaries)
        assert_eq!(s.proved_volume, 1.5);
        assert_eq!(s.worst_ratio, 0.5);
        assert!(s.boxes <= 2000 && !s.open.is_empty());
        let open: f64 = s.open.iter().map(|o| volume(&o.bounds)).sum();
        assert!((open + s.proved_volume - 4.0).abs() < 1e-12);
        // Every box made is judged or left unjudged: 4 start boxes and two per split.
        let unjudged = s.open.iter().filter(|o| o.ratio.is_nan()).count();
        assert_eq!(4 + 2 * s.splits.iter().sum::<usize>(), s.boxes + unjudged);
        assert!(s.splits.iter().all(|&k| k > 0), "{:?}", s.splits);
    }

    #[test]
    fn a_box_holding_the_origin_is_split_there_and_a_suggested_side_is_taken() {
        let cube = vec![Interval::new(-1.0, 1.0); 3];
        let pieces = split(&cube, Some(2));
        assert_eq!(pieces.len(), 8);
        assert!(pieces.iter().all(|p| p.iter().all(|v| (v.lo == -1.0 && v.hi == 0.0) || (v.lo == 0.0 && v.hi == 1.0))));
        let b = vec![Interval::new(0.0, 1.0), Interval::new(0.0, 0.5)];
        assert_eq!(split(&b, Some(1))[0], vec![Interval::new(0.0, 1.0), Interval::new(0.0, 0.25)]);
        // A side 16 times narrower than the widest is not halved: the widest is.
        let thin = vec![Interval::new(0.0, 1.0), Interval::new(0.0, 1.0 / 32.0)];
        assert_eq!(split(&thin, Some(1))[0], vec![Interval::new(0.0, 0.5), Interval::new(0.0, 1.0 / 32.0)]);
    }
}
