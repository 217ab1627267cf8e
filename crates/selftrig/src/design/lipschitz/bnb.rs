//! The branch and bound that brackets a supremum: a lower estimate attained at sampled and
//! searched points, and a rigorous upper bound, the largest bound of the boxes left (see the
//! [module documentation](super) for the method).

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use selftrig_expr::{Interval, Program};

use super::domain::Domain;
use super::LipschitzError;

/// A function maximised by [`maximise`]. Errors carry the index of the failing expression.
pub(super) trait Objective {
    /// The value at a point (`Err(entry)` if an entry is not finite).
    fn value(&self, z: &[f64]) -> Result<f64, usize>;
    /// A rigorous upper bound on a box (`Err(entry)` if an enclosure is empty).
    fn upper(&self, b: &[Interval]) -> Result<f64, usize>;
    /// Whether the objective reads coordinate `i`.
    fn uses(&self, i: usize) -> bool;
    /// Description of entry `e`.
    fn label(&self, e: usize) -> String;
}

/// `sign * p(z)`.
pub(super) struct Scalar<'a> {
    /// The expression.
    pub(super) p: &'a Program,
    /// `1` or `-1`.
    pub(super) sign: f64,
    /// Its description, for messages.
    pub(super) label: &'a str,
}

impl Objective for Scalar<'_> {
    fn value(&self, z: &[f64]) -> Result<f64, usize> {
        let v = self.sign * self.p.eval(z);
        if v.is_finite() {
            Ok(v)
        } else {
            Err(0)
        }
    }
    fn upper(&self, b: &[Interval]) -> Result<f64, usize> {
        let iv = self.p.eval_interval(b);
        if iv.is_empty() {
            return Err(0);
        }
        Ok(if self.sign > 0.0 { iv.hi } else { -iv.lo })
    }
    fn uses(&self, i: usize) -> bool {
        self.p.uses(i)
    }
    fn label(&self, _: usize) -> String {
        self.label.to_string()
    }
}

/// The outcome of [`maximise`].
pub(super) struct Optimum {
    /// The lower estimate: the largest value found.
    pub(super) lower: f64,
    /// Where it is attained.
    pub(super) arg: Vec<f64>,
    /// The rigorous upper bound.
    pub(super) upper: f64,
    /// The box with the largest bound when the search stopped.
    pub(super) worst: Vec<(f64, f64)>,
    /// Boxes evaluated.
    pub(super) boxes: usize,
}

/// A box and its upper bound, ordered by the bound (the heap pops the largest).
struct Node {
    ub: f64,
    b: Vec<Interval>,
}

impl PartialEq for Node {
    fn eq(&self, o: &Self) -> bool {
        self.ub.total_cmp(&o.ub) == Ordering::Equal
    }
}
impl Eq for Node {}
impl PartialOrd for Node {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Node {
    fn cmp(&self, o: &Self) -> Ordering {
        self.ub.total_cmp(&o.ub)
    }
}

/// The boxes of a search: those still to split (by bound), the one with the largest bound
/// among those set aside (bound below the lower estimate, or not splittable), and the count.
struct Tree {
    heap: BinaryHeap<Node>,
    aside: Option<Node>,
    boxes: usize,
}

impl Tree {
    /// The upper bound: the largest bound of all the boxes left.
    fn upper(&self) -> f64 {
        let top_ub = self.heap.peek().map_or(f64::NEG_INFINITY, |n| n.ub);
        let aside_ub = self.aside.as_ref().map_or(f64::NEG_INFINITY, |n| n.ub);
        top_ub.max(aside_ub)
    }

    /// Sets `node` aside, keeping only the one with the largest bound.
    fn set_aside(&mut self, node: Node) {
        let replace = match &self.aside {
            Some(a) => node.ub > a.ub,
            None => true,
        };
        if replace {
            self.aside = Some(node);
        }
    }

    /// The box with the largest bound (the heap's top on ties).
    fn worst(&self) -> &Node {
        match (self.heap.peek(), &self.aside) {
            (Some(t), Some(a)) => {
                if t.ub >= a.ub {
                    t
                } else {
                    a
                }
            }
            (Some(t), None) => t,
            (None, Some(a)) => a,
            (None, None) => unreachable!("the root box is either in the heap or set aside"),
        }
    }
}

/// The search state shared by the sampling, the ascent and the boxes.
struct Search<'a> {
    dom: &'a Domain,
    obj: &'a dyn Objective,
    best: f64,
    arg: Vec<f64>,
}

impl Search<'_> {
    fn eval(&mut self, z: &[f64]) -> Result<f64, LipschitzError> {
        let v = self.obj.value(z).map_err(|e| LipschitzError::NotEvaluable { what: self.obj.label(e), at: self.dom.describe_point(z, "at") })?;
        if v > self.best {
            self.best = v;
            self.arg = z.to_vec();
        }
        Ok(v)
    }

    fn upper(&self, b: &[Interval]) -> Result<f64, LipschitzError> {
        let u = self
            .obj
            .upper(b)
            .map_err(|e| LipschitzError::NotEvaluable { what: format!("{} (empty enclosure)", self.obj.label(e)), at: self.dom.describe_box(b) })?;
        // A NaN bound (never produced by non-empty enclosures) counts as unbounded.
        Ok(if u.is_nan() { f64::INFINITY } else { u })
    }

    /// Projected coordinate search from `z` (pattern search with halving steps).
    fn ascent(&mut self, mut z: Vec<f64>) -> Result<(), LipschitzError> {
        let dom = self.dom;
        dom.project(&mut z);
        let mut f = self.eval(&z)?;
        let coords: Vec<usize> = (0..dom.dim()).filter(|&i| self.obj.uses(i) && dom.inner[i].0 < dom.inner[i].1).collect();
        if coords.is_empty() {
            return Ok(());
        }
        let mut step: Vec<f64> = coords.iter().map(|&i| 0.25 * (dom.inner[i].1 - dom.inner[i].0)).collect();
        let floor: Vec<f64> = step.iter().map(|s| s * 1e-9).collect();
        let mut evals = 0;
        while evals < 4000 && step.iter().zip(&floor).any(|(s, fl)| s > fl) {
            let mut improved = false;
            for (k, &i) in coords.iter().enumerate() {
                for dir in [1.0, -1.0] {
                    let mut y = z.clone();
                    y[i] += dir * step[k];
                    dom.project(&mut y);
                    evals += 1;
                    let g = self.eval(&y)?;
                    if g > f {
                        f = g;
                        z = y;
                        improved = true;
                        break;
                    }
                }
            }
            if !improved {
                for s in &mut step {
                    *s *= 0.5;
                }
            }
        }
        Ok(())
    }

    fn centre(&self, b: &[Interval]) -> Vec<f64> {
        let mut z: Vec<f64> = b.iter().map(|iv| iv.mid()).collect();
        self.dom.project(&mut z);
        z
    }

    /// The objective at every seed, then the [ascent](Search::ascent) from the best 6
    /// distinct seeds.
    fn sample(&mut self, seeds: &[Vec<f64>]) -> Result<(), LipschitzError> {
        let mut vals = Vec::with_capacity(seeds.len());
        for (k, z) in seeds.iter().enumerate() {
            vals.push((self.eval(z)?, k));
        }
        vals.sort_by(|a, b| b.0.total_cmp(&a.0));
        let mut starts: Vec<usize> = Vec::new();
        for &(_, k) in &vals {
            if starts.len() >= 6 {
                break;
            }
            if !starts.iter().any(|&j| seeds[j] == seeds[k]) {
                starts.push(k);
            }
        }
        for k in starts {
            self.ascent(seeds[k].clone())?;
        }
        Ok(())
    }

    /// Splits the box `b` in half at `mid` along coordinate `i`: each half that may meet the
    /// ball is bounded, its centre evaluated, and filed in the tree (set aside if its bound is
    /// not above the lower estimate).
    fn split(&mut self, tree: &mut Tree, b: &[Interval], i: usize, mid: f64) -> Result<(), LipschitzError> {
        for half in 0..2 {
            let mut h = b.to_vec();
            h[i] = if half == 0 { Interval::new(h[i].lo, mid) } else { Interval::new(mid, h[i].hi) };
            if !self.dom.meets_ball(&h) {
                continue;
            }
            tree.boxes += 1;
            let ub = self.upper(&h)?;
            let c = self.centre(&h);
            self.eval(&c)?;
            let child = Node { ub, b: h };
            if child.ub <= self.best {
                tree.set_aside(child);
            } else {
                tree.heap.push(child);
            }
        }
        Ok(())
    }
}

/// The widest side of the box `b` (widths relative to `scale`, the initial box) among the
/// `splittable` coordinates, with its midpoint; `None` if no side can be halved in floating
/// point.
pub(super) fn widest_side(b: &[Interval], splittable: &[usize], scale: &[f64]) -> Option<(usize, f64)> {
    let mut pick = None;
    let mut widest = 0.0;
    for &i in splittable {
        let iv = b[i];
        let mid = 0.5 * iv.lo + 0.5 * iv.hi;
        if !(iv.lo < mid && mid < iv.hi) {
            continue;
        }
        let w = (iv.hi - iv.lo) / scale[i];
        if w > widest {
            widest = w;
            pick = Some((i, mid));
        }
    }
    pick
}

/// Maximises `obj` over `dom`: lower estimate and rigorous upper bound, stopping when
/// `upper - lower <= max(rel * lower, abs)` or after `budget` boxes.
///
/// The seeds are sampled and searched first; then the box with the largest bound is split
/// along its [widest side](widest_side), and the search is restarted from the centre of the
/// worst box at `256, 512, 1024, ...` boxes.
pub(super) fn maximise(dom: &Domain, obj: &dyn Objective, seeds: &[Vec<f64>], rel: f64, abs: f64, budget: usize) -> Result<Optimum, LipschitzError> {
    let mut s = Search { dom, obj, best: f64::NEG_INFINITY, arg: Vec::new() };
    s.sample(seeds)?;
    let scale: Vec<f64> = dom.outer.iter().map(|&(a, b)| b - a).collect();
    let splittable: Vec<usize> = (0..dom.dim()).filter(|&i| obj.uses(i) && scale[i] > 0.0).collect();
    let root: Vec<Interval> = dom.outer.iter().map(|&(a, b)| Interval::new(a, b)).collect();
    let root_ub = s.upper(&root)?;
    let c = s.centre(&root);
    s.eval(&c)?;
    let mut tree = Tree { heap: BinaryHeap::new(), aside: None, boxes: 1 };
    tree.heap.push(Node { ub: root_ub, b: root });
    let mut next_ascent = 256;
    loop {
        if done(tree.upper(), s.best, rel, abs) || tree.boxes >= budget || tree.heap.is_empty() {
            break;
        }
        let node = tree.heap.pop().expect("non-empty heap");
        if node.ub <= s.best {
            tree.set_aside(node);
            continue;
        }
        let Some((i, mid)) = widest_side(&node.b, &splittable, &scale) else {
            tree.set_aside(node);
            continue;
        };
        s.split(&mut tree, &node.b, i, mid)?;
        if tree.boxes >= next_ascent {
            next_ascent *= 2;
            if let Some(top) = tree.heap.peek() {
                let c = s.centre(&top.b);
                s.ascent(c)?;
            }
        }
    }
    let worst = tree.worst();
    Ok(Optimum { lower: s.best, arg: s.arg, upper: worst.ub, worst: worst.b.iter().map(|iv| (iv.lo, iv.hi)).collect(), boxes: tree.boxes })
}

/// The stopping test `upper - lower <= max(rel * lower, abs)`.
pub(super) fn done(upper: f64, lower: f64, rel: f64, abs: f64) -> bool {
    upper - lower <= (rel * lower).max(abs)
}
