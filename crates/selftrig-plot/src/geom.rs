//! Pixel-space geometry: decimation of long polylines, clipping, marker thinning.
//!
//! All functions work on points already mapped to pixels (finite coordinates).

use std::collections::HashSet;

/// A point in pixel coordinates.
pub(crate) type P = (f64, f64);

/// An axis-aligned rectangle in pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Rect {
    pub x: f64,
    pub y: f64,
    pub w: f64,
    pub h: f64,
}

impl Rect {
    pub fn right(&self) -> f64 {
        self.x + self.w
    }
    pub fn bottom(&self) -> f64 {
        self.y + self.h
    }
    pub fn grow(&self, d: f64) -> Rect {
        Rect { x: self.x - d, y: self.y - d, w: self.w + 2.0 * d, h: self.h + 2.0 * d }
    }
    pub fn contains(&self, p: P) -> bool {
        p.0 >= self.x && p.0 <= self.right() && p.1 >= self.y && p.1 <= self.bottom()
    }
}

/// Polylines with more points than this are reduced to a min/max envelope per pixel column.
pub(crate) const DECIMATE_ABOVE: usize = 4000;

/// Min/max envelope per pixel column ("M4"): consecutive points falling into the same
/// one-pixel column (counted from `left`; everything left of the plot shares one column, and
/// so does everything right of `left + width`) are replaced by the first, the lowest, the
/// highest and the last of them, in their original order. The drawn shape is unchanged at
/// pixel resolution: every column keeps its extreme values and the lines joining columns.
pub(crate) fn min_max_per_column(pts: &[P], left: f64, width: f64) -> Vec<P> {
    let cols = width.ceil().max(1.0) as i64;
    let col = |x: f64| ((x - left).floor() as i64).clamp(-1, cols);
    let mut out = Vec::new();
    let mut i = 0;
    while i < pts.len() {
        let c = col(pts[i].0);
        let start = i;
        let (mut lo, mut hi) = (i, i);
        while i < pts.len() && col(pts[i].0) == c {
            if pts[i].1 < pts[lo].1 {
                lo = i;
            }
            if pts[i].1 > pts[hi].1 {
                hi = i;
            }
            i += 1;
        }
        let mut keep = [start, lo, hi, i - 1];
        keep.sort_unstable();
        let mut last = usize::MAX;
        for k in keep {
            if k != last {
                out.push(pts[k]);
                last = k;
            }
        }
    }
    out
}

/// Clips the segment `p`-`q` to `r` (Liang–Barsky). Returns the visible part, if any.
pub(crate) fn clip_segment(p: P, q: P, r: &Rect) -> Option<(P, P)> {
    let (dx, dy) = (q.0 - p.0, q.1 - p.1);
    let mut t0 = 0.0f64;
    let mut t1 = 1.0f64;
    for (den, num) in [(-dx, p.0 - r.x), (dx, r.right() - p.0), (-dy, p.1 - r.y), (dy, r.bottom() - p.1)] {
        if den == 0.0 {
            if num < 0.0 {
                return None;
            }
        } else {
            let t = num / den;
            if den < 0.0 {
                if t > t1 {
                    return None;
                }
                t0 = t0.max(t);
            } else {
                if t < t0 {
                    return None;
                }
                t1 = t1.min(t);
            }
        }
    }
    let at = |t: f64| (p.0 + t * dx, p.1 + t * dy);
    Some((if t0 > 0.0 { at(t0) } else { p }, if t1 < 1.0 { at(t1) } else { q }))
}

/// Clips a polyline to `r`, splitting it where it leaves the rectangle, and drops points
/// closer than `min_dist` px to the previously kept point (the last point of each piece is
/// always kept). Pieces of fewer than two points are dropped.
pub(crate) fn clip_polyline(pts: &[P], r: &Rect, min_dist: f64) -> Vec<Vec<P>> {
    struct Piece {
        pts: Vec<P>,
        /// The latest point, when it was too close to the last kept one.
        pending: Option<P>,
    }
    impl Piece {
        fn end(&self) -> Option<P> {
            self.pending.or(self.pts.last().copied())
        }
        fn push(&mut self, p: P, d2: f64) {
            if let Some(&last) = self.pts.last() {
                let (dx, dy) = (p.0 - last.0, p.1 - last.1);
                if dx * dx + dy * dy < d2 {
                    self.pending = Some(p);
                    return;
                }
            }
            self.pts.push(p);
            self.pending = None;
        }
        fn flush(&mut self, pieces: &mut Vec<Vec<P>>) {
            if let Some(p) = self.pending.take() {
                self.pts.push(p);
            }
            if self.pts.len() >= 2 {
                pieces.push(std::mem::take(&mut self.pts));
            } else {
                self.pts.clear();
            }
        }
    }
    let d2 = min_dist * min_dist;
    let mut pieces = Vec::new();
    let mut cur = Piece { pts: Vec::new(), pending: None };
    for w in pts.windows(2) {
        let Some((a, b)) = clip_segment(w[0], w[1], r) else {
            cur.flush(&mut pieces);
            continue;
        };
        if cur.end() != Some(a) {
            cur.flush(&mut pieces);
            cur.push(a, d2);
        }
        cur.push(b, d2);
        if b != w[1] {
            // The segment leaves the rectangle.
            cur.flush(&mut pieces);
        }
    }
    cur.flush(&mut pieces);
    pieces
}

/// Thins markers: keeps the first marker in each `cell` x `cell` px square, doubling the cell
/// until at most `budget` markers remain. Markers outside `r` are dropped.
pub(crate) fn thin_markers(pts: &[P], r: &Rect, budget: usize) -> Vec<P> {
    let inside: Vec<P> = pts.iter().copied().filter(|&p| r.contains(p)).collect();
    let mut cell = 0.5;
    loop {
        let mut seen = HashSet::new();
        let kept: Vec<P> = inside.iter().copied().filter(|p| seen.insert(((p.0 / cell).floor() as i64, (p.1 / cell).floor() as i64))).collect();
        if kept.len() <= budget || cell > 64.0 {
            return kept;
        }
        cell *= 2.0;
    }
}

/// Whether segment `p`-`q` meets rectangle `r`.
pub(crate) fn segment_hits(p: P, q: P, r: &Rect) -> bool {
    clip_segment(p, q, r).is_some()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn envelope_keeps_extremes_per_column() {
        // 1e6 points over 500 columns: a fast oscillation, a slow trend and isolated spikes.
        let n = 1_000_000;
        let width = 500.0;
        let pts: Vec<P> = (0..n)
            .map(|i| {
                let x = i as f64 * width / n as f64;
                let mut y = 200.0 + 50.0 * (x / 40.0).sin() + 10.0 * (i as f64 * 0.37).sin();
                if i == 123_457 {
                    y = -500.0; // spike up (pixel y down is larger)
                }
                if i == 765_433 {
                    y = 900.0;
                }
                (x, y)
            })
            .collect();
        let out = min_max_per_column(&pts, 0.0, width);
        assert!(out.len() <= 4 * 500 + 8, "{} points kept", out.len());
        assert!(out.contains(&pts[123_457]));
        assert!(out.contains(&pts[765_433]));
        assert_eq!(out.first(), pts.first());
        assert_eq!(out.last(), pts.last());
        // Every column keeps its exact minimum and maximum.
        for c in 0..500 {
            let col: Vec<&P> = pts.iter().filter(|p| p.0.floor() as i64 == c).collect();
            let kept: Vec<&P> = out.iter().filter(|p| p.0.floor() as i64 == c).collect();
            let min = col.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
            let max = col.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
            let kmin = kept.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
            let kmax = kept.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
            assert_eq!((min, max), (kmin, kmax), "column {c}");
        }
        // Order is preserved.
        assert!(out.windows(2).all(|w| w[0].0 <= w[1].0));
    }

    #[test]
    fn envelope_collapses_outside_columns() {
        let pts: Vec<P> = (0..10_000).map(|i| (-1000.0 + i as f64 * 0.1, (i % 7) as f64)).collect();
        let out = min_max_per_column(&pts, 0.0, 10.0);
        // Everything is left of the plot: one column.
        assert!(out.len() <= 4);
    }

    #[test]
    fn clipping() {
        let r = Rect { x: 0.0, y: 0.0, w: 10.0, h: 10.0 };
        assert_eq!(clip_segment((1.0, 1.0), (2.0, 2.0), &r), Some(((1.0, 1.0), (2.0, 2.0))));
        assert_eq!(clip_segment((-5.0, 5.0), (15.0, 5.0), &r), Some(((0.0, 5.0), (10.0, 5.0))));
        assert_eq!(clip_segment((-5.0, -5.0), (-1.0, 20.0), &r), None);
        assert_eq!(clip_segment((5.0, 5.0), (5.0, 1e300), &r), Some(((5.0, 5.0), (5.0, 10.0))));
        // A polyline leaving and re-entering becomes two pieces.
        let pts = [(1.0, 1.0), (5.0, 1.0), (5.0, 50.0), (8.0, 50.0), (8.0, 2.0)];
        let pieces = clip_polyline(&pts, &r, 0.0);
        assert_eq!(pieces, vec![vec![(1.0, 1.0), (5.0, 1.0), (5.0, 10.0)], vec![(8.0, 10.0), (8.0, 2.0)]]);
    }

    #[test]
    fn close_points_merged() {
        let r = Rect { x: 0.0, y: 0.0, w: 100.0, h: 100.0 };
        let pts: Vec<P> = (0..1000).map(|i| (10.0 + i as f64 * 0.01, 10.0)).collect();
        let pieces = clip_polyline(&pts, &r, 0.25);
        assert_eq!(pieces.len(), 1);
        assert!(pieces[0].len() < 60, "{}", pieces[0].len());
        assert_eq!(pieces[0][0], pts[0]);
        assert_eq!(*pieces[0].last().unwrap(), pts[999]);
    }

    #[test]
    fn markers_thinned() {
        let r = Rect { x: 0.0, y: 0.0, w: 100.0, h: 100.0 };
        let pts: Vec<P> = (0..100_000).map(|i| ((i % 1000) as f64 * 0.1, (i / 1000) as f64)).collect();
        let kept = thin_markers(&pts, &r, 5000);
        assert!(kept.len() <= 5000 && kept.len() > 1000, "{}", kept.len());
        assert_eq!(thin_markers(&[(5.0, 5.0), (200.0, 5.0)], &r, 10), vec![(5.0, 5.0)]);
    }
}
