//! Where the state can be at the next sample: for a box `X` of `x_k` and a window
//! `[lo, hi]` of sampling times, boxes whose union holds `x(t_k + tau) = x_k + e(tau)` for
//! every `x_k` in `X`, `tau` in `[lo, hi]`, parameter in its range and disturbance in its
//! bounds. The boxes are the enclosures of [`super::enclosure`] of the steps that meet the
//! window, each added to `X` (outward rounded), and grouped into at most `pieces` hulls. This
//! is the transition relation of a timing abstraction (the cells the next sample can fall
//! in), as ETCetera computes it with Flow*'s reachability.

use selftrig_expr::Interval;

use super::enclosure::Hold;
use super::field::Field;
use crate::scenario::Problem;

/// Steps of an enclosure over the window's end time.
const STEPS: f64 = 64.0;

/// The plant of a problem, ready to enclose.
pub struct Reach {
    field: Field,
    w: Vec<Interval>,
    p: Vec<Interval>,
    order: usize,
}

impl Reach {
    /// The plant of `problem`: parameters in their ranges (and every sweep value), the
    /// disturbances in their bounds; Taylor tightening of `order` (1: none).
    pub fn new(problem: &Problem, order: usize) -> Self {
        Reach { field: Field::new(&problem.model), w: super::disturbance_box(problem), p: super::parameter_box(problem), order }
    }

    /// Boxes (at most `pieces`) whose union holds `x_k + e(tau)` for every `x_k` in `b` and
    /// `tau` in `[lo, hi]` (`0 <= lo <= hi`); `None` when the enclosure fails (the field or
    /// the controller undefined on the boxes it meets, a step too short).
    pub fn next_states(&self, b: &[Interval], lo: f64, hi: f64, pieces: usize) -> Option<Vec<Vec<Interval>>> {
        if self.field.control_undefined(b).is_some() || !(0.0 <= lo && lo <= hi && hi.is_finite()) {
            return None;
        }
        if hi == 0.0 {
            return Some(vec![b.to_vec()]);
        }
        let hold = Hold::new(&self.field, b.to_vec(), &self.w, &self.p, self.order);
        let steps = hold.steps(hi, hi / STEPS, |_| true)?;
        let mut boxes: Vec<Vec<Interval>> = Vec::new();
        for s in steps.iter().filter(|s| s.t1 >= lo) {
            // A window that is one instant at the step's end: the end's enclosure is enough.
            let e = if lo >= s.t1 { &s.end } else { &s.range };
            boxes.push(b.iter().zip(e).map(|(x, e)| *x + *e).collect());
        }
        // (The last step ends at `hi >= lo`, so there is at least one box.)
        (!boxes.is_empty()).then(|| hulls(boxes, pieces.max(1)))
    }
}

/// `boxes` grouped in order into at most `pieces` hulls.
fn hulls(boxes: Vec<Vec<Interval>>, pieces: usize) -> Vec<Vec<Interval>> {
    let per = boxes.len().div_ceil(pieces).max(1);
    boxes.chunks(per).map(|c| c.iter().skip(1).fold(c[0].clone(), |h, b| h.iter().zip(b).map(|(a, b)| a.hull(*b)).collect())).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hulls_keep_every_box_inside_one_piece() {
        let boxes: Vec<Vec<Interval>> = (0..10).map(|i| vec![Interval::new(i as f64, i as f64 + 0.5)]).collect();
        let h = hulls(boxes.clone(), 3);
        assert_eq!(h.len(), 3);
        for b in &boxes {
            assert!(h.iter().any(|p| p[0].lo <= b[0].lo && b[0].hi <= p[0].hi), "{b:?} outside {h:?}");
        }
    }
}
