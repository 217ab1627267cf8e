//! The checks of a search region before any bound: the model's expressions must be defined
//! on all of it, and continuous in the variables Lemma 1 needs them Lipschitz in.
//!
//! - **Defined**: interval evaluation clips arguments to their functions' domains
//!   (`sqrt([-1, 4]) = [0, 2]`), so a bound over a box reaching outside a domain is a bound
//!   over a plant that does not exist there (the simulator gives NaN). Every box of a
//!   bisection of the region that [`Program::undefined_on`] flags is refined, unless its
//!   centre (projected into the region) is flagged too, which refuses the region with that
//!   point as the witness; a flagged box that is not refined further refuses it as well.
//! - **Continuous**: [`selftrig_expr::Ast::derivative`] is the classical derivative
//!   (`d sign(u) = 0`), so an interval Jacobian over a box where the field jumps bounds
//!   nothing: a field that jumps has no finite Lipschitz constant. The calls that may jump
//!   ([`Jumps`]: `sign`, `atan2`) are checked the same way: those of the control law (which
//!   must be Lipschitz in `x`), and those of the dynamics whose arguments read a state or an
//!   input (Lemma 1's standing assumption: `f` locally Lipschitz in `x` and `u`, under which
//!   its solutions exist and are unique; a jump in a parameter or a disturbance, which are
//!   constant along a hold or switch in time anyway, is no obstacle).
//!
//! The bisection is depth first over the boxes that may meet the ball, halving the widest side
//! (relative to the region) among the coordinates the checked expressions read, down to
//! [`MIN_WIDTH`] of the region along every such side, with at most [`CHECK_BOXES`] boxes.
//! Refusing is always sound; a box that touches the zero set of a jump's argument, or a domain's
//! boundary through rounded arithmetic (`asin(x/2)` at `x = 2`), is refused although the field
//! may be fine at the points of the region in it.

use selftrig_expr::{first_undefined, Interval, Jumps, Program};

use super::bnb::widest_side;
use super::domain::Domain;
use super::LipschitzError;

/// Boxes one check may examine before it refuses the box it is at.
pub(super) const CHECK_BOXES: usize = 20_000;

/// Sides are halved down to this fraction of the region's width (`2^-20`).
pub(super) const MIN_WIDTH: f64 = 1.0 / 1_048_576.0;

/// Expressions checked to be defined on a region, with their descriptions.
pub(super) struct Checked<'a> {
    pub(super) programs: &'a [Program],
    pub(super) labels: &'a [String],
}

/// The calls that may jump of one expression, with its description.
pub(super) struct Jumpy {
    pub(super) jumps: Jumps,
    pub(super) label: String,
}

/// `Err` if an expression of `c` may be undefined on the region of `dom`: the first one, its
/// function and argument's interval, and where: a point of the region where it is undefined
/// (the first flagged box's centre, projected into the region, when it is flagged itself), or
/// else the smallest box found.
pub(super) fn defined(dom: &Domain, c: &Checked<'_>) -> Result<(), LipschitzError> {
    let reads: Vec<usize> = (0..dom.dim()).filter(|&i| c.programs.iter().any(|p| p.uses(i))).collect();
    let at_point = |b: &[Interval]| {
        let mut z: Vec<f64> = b.iter().map(|v| v.mid()).collect();
        dom.project(&mut z);
        let point: Vec<Interval> = z.iter().map(|&v| Interval::point(v)).collect();
        first_undefined(c.programs, &point).map(|u| (u, dom.describe_point(&z, "at")))
    };
    let flag = |b: &[Interval]| {
        let (k, undefined) = first_undefined(c.programs, b)?;
        Some(at_point(b).ok_or((k, undefined)))
    };
    let (found, b) = match bisect(dom, &reads, |b| flag(b).map(|r| (r.is_ok(), r)), |(certain, _)| *certain) {
        None => return Ok(()),
        Some(((_, r), b)) => (r, b),
    };
    let ((k, undefined), at) = match found {
        Ok(witness) => witness,
        Err(undefined) => (undefined, dom.describe_box(&b)),
    };
    Err(LipschitzError::Undefined { what: c.labels[k].clone(), undefined: Box::new(undefined), at })
}

/// `Err` if an expression of `exprs` may jump on the region of `dom`: the first call that may,
/// and the smallest box found.
pub(super) fn continuous(dom: &Domain, exprs: &[Jumpy]) -> Result<(), LipschitzError> {
    let reads: Vec<usize> = (0..dom.dim()).filter(|&i| exprs.iter().any(|e| e.jumps.sites().iter().any(|s| s.uses(i)))).collect();
    let first = |b: &[Interval]| exprs.iter().enumerate().find_map(|(k, e)| e.jumps.on(b).map(|j| (k, j)));
    match bisect(dom, &reads, first, |_| false) {
        None => Ok(()),
        Some(((k, jump), b)) => Err(LipschitzError::Discontinuous { what: exprs[k].label.clone(), jump: Box::new(jump), at: dom.describe_box(&b) }),
    }
}

/// Depth-first bisection of the region's bounding box (boxes that may meet the ball only):
/// `None` if every box is cleared by `flag`, else what `flag` says of the first flagged box
/// that is `final` or not split further (at the minimum width, not splittable in floating
/// point, or when [`CHECK_BOXES`] are spent), with that box.
fn bisect<T>(dom: &Domain, reads: &[usize], flag: impl Fn(&[Interval]) -> Option<T>, is_final: impl Fn(&T) -> bool) -> Option<(T, Vec<Interval>)> {
    let scale: Vec<f64> = dom.outer.iter().map(|&(a, b)| b - a).collect();
    let splittable: Vec<usize> = reads.iter().copied().filter(|&i| scale[i] > 0.0).collect();
    let mut stack: Vec<Vec<Interval>> = vec![dom.outer.iter().map(|&(a, b)| Interval::new(a, b)).collect()];
    let mut boxes = 0;
    while let Some(b) = stack.pop() {
        boxes += 1;
        let Some(t) = flag(&b) else { continue };
        if is_final(&t) {
            return Some((t, b));
        }
        let side = widest_side(&b, &splittable, &scale).filter(|&(i, _)| (b[i].hi - b[i].lo) / scale[i] > MIN_WIDTH);
        let Some((i, mid)) = side.filter(|_| boxes < CHECK_BOXES) else { return Some((t, b)) };
        // The upper half is pushed first, so that the lower one is examined first.
        for half in [Interval::new(mid, b[i].hi), Interval::new(b[i].lo, mid)] {
            let mut h = b.clone();
            h[i] = half;
            if dom.meets_ball(&h) {
                stack.push(h);
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(r: f64) -> Domain {
        Domain { n: 1, radius: r, outer: vec![(-r, r)], inner: vec![(-r, r)], names: vec!["x".into()] }
    }

    #[test]
    fn bisection_clears_what_it_can_and_refines_what_it_cannot() {
        let dom = line(1.0);
        // Flagged on boxes reaching below 0.3: refined to a box of the minimum width (the first
        // one found, at the lower end).
        let (t, b) = bisect(&dom, &[0], |b| (b[0].lo < 0.3).then_some(b[0].lo), |_| false).unwrap();
        assert_eq!(t, b[0].lo);
        assert!(b[0].hi - b[0].lo <= 2.0 * MIN_WIDTH && b[0].lo < 0.3, "{b:?}");
        assert!(bisect(&dom, &[0], |b| (b[0].lo > 2.0).then_some(()), |_| false).is_none());
        // A variable nobody reads is not split: the root is the answer.
        let (_, b) = bisect(&dom, &[], |_| Some(()), |_| false).unwrap();
        assert_eq!(b, vec![Interval::new(-1.0, 1.0)]);
        // A final answer stops the search at once.
        let (t, b) = bisect(&dom, &[0], |b| (b[0].lo < 0.0).then_some(b[0].hi), |&hi| hi <= 0.0).unwrap();
        assert_eq!((t, b), (0.0, vec![Interval::new(-1.0, 0.0)]));
    }
}
