//! The model's vector field and its Jacobians, compiled once and evaluated over boxes with
//! outward-rounded interval arithmetic ([`selftrig_expr::Interval`]).

use selftrig_expr::{Interval, Program};

use crate::model::Model;

/// `f` over `[x | u | w | eta]` and `kappa` over `[x | eta]` (the nominal parameters are
/// substituted at evaluation).
pub(crate) struct Field {
    pub(crate) n: usize,
    pub(crate) nw: usize,
    pub(crate) f: Vec<Program>,
    pub(crate) kappa: Vec<Program>,
    /// Nominal parameter values (the controller's).
    pub(crate) nominal: Vec<Interval>,
}

impl Field {
    /// Compile the field of `model`.
    pub(crate) fn new(model: &Model) -> Field {
        Field {
            n: model.states.len(),
            nw: model.disturbances.len(),
            f: model.dynamics.clone(),
            kappa: model.controller.clone(),
            nominal: model.nominal().into_iter().map(Interval::point).collect(),
        }
    }

    /// `kappa(X)` with the nominal parameters.
    pub(crate) fn control(&self, x: &[Interval]) -> Vec<Interval> {
        let z = self.control_args(x);
        self.kappa.iter().map(|p| p.eval_interval(&z)).collect()
    }

    /// `[X | nominal]`, the arguments of `kappa` and `dkappa/dx`.
    pub(crate) fn control_args(&self, x: &[Interval]) -> Vec<Interval> {
        let mut z = x.to_vec();
        z.extend_from_slice(&self.nominal);
        z
    }

    /// `[X | U | W | P]`, the arguments of `f` and its Jacobians.
    pub(crate) fn args(&self, x: &[Interval], u: &[Interval], w: &[Interval], p: &[Interval]) -> Vec<Interval> {
        let mut z = Vec::with_capacity(x.len() + u.len() + w.len() + p.len());
        z.extend_from_slice(x);
        z.extend_from_slice(u);
        z.extend_from_slice(w);
        z.extend_from_slice(p);
        z
    }

    /// `f` over the arguments `z = [X | U | W | P]`.
    pub(crate) fn eval(&self, z: &[Interval]) -> Vec<Interval> {
        self.f.iter().map(|p| p.eval_interval(z)).collect()
    }
}

/// The Euclidean norm of a box, as an interval `[lower, upper]` of `|x|` over it.
pub(crate) fn norm(x: &[Interval]) -> Interval {
    let mut lo = Interval::point(0.0);
    let mut hi = Interval::point(0.0);
    for v in x {
        lo = lo + Interval::point(v.mig()).sqr();
        hi = hi + Interval::point(v.mag()).sqr();
    }
    Interval::new(lo.sqrt().lo, hi.sqrt().hi)
}
