//! Validated enclosures of one hold interval.
//!
//! # What is enclosed
//!
//! For a box `X` of sampled states `x_k`, a box `P` of plant parameters and the disturbance
//! box `W = {|w_i| <= bound_i}` (any measurable signal with values in it), the deviation
//! `e(t) = x(t) - x_k` of the plant `xdot = f(x, u, w, eta)` under the held input
//! `u = kappa(x_k)` (nominal parameters in `kappa`), for `t` in `[0, T]`. It solves
//! `edot = f(x_k + e, u, w(t), eta)`, `e(0) = 0`, and is enclosed directly (not as the
//! difference of two enclosures of `x`), which keeps it tight for short holds: its width is of
//! the order of `T` times the width of `X`, not of the width of `X` itself.
//!
//! # Method
//!
//! The input is enclosed once, `U = kappa(X)`, so that every `(x_k, u)` pair lies in
//! `X x U`. Time is cut into steps `[t_a, t_b]`; at the start of a step the state lies in
//! `S = X + E_a` (`E_a` enclosing `e(t_a)`, `E_0 = {0}`).
//!
//! 1. **A-priori enclosure** (Picard–Lindelöf; Moore 1966, Lohner 1987): a box `B` with
//!    `[0, h] F(S + B, U, W, P) ⊆ B`, found by inflating and iterating. The Picard operator
//!    then maps functions with values in `B` to functions with values in `B`, so the
//!    solution's increment `x(t_a + s) - x(t_a)` lies in `B` for `s` in `[0, h]` — for every
//!    measurable `w` with values in `W`, since the integral of such a function lies in `s W'`
//!    for the convex box `W'` of its values.
//! 2. **First-order tightening**: the increment then lies in `[0, s] F(S + B, U, W, P)` (the
//!    same operator applied once more); at the step's end, in `h F(S + B, ...)`.
//! 3. **Taylor tightening** of order `p >= 2` (Moore 1966, Section 11; the Taylor-coefficient
//!    step of Nedialkov, Jackson & Corliss 1999): the increment is
//!    `sum_{j=1}^{p-1} x_j(S) s^j + x_p(S + B) s^p`, where `x_j(S)` are the Taylor coefficients
//!    of the solution through the box `S` (by automatic differentiation of the compiled field,
//!    [`selftrig_expr::OdeTaylor`]) and `x_p(S + B)` encloses the Lagrange remainder, the
//!    solution staying in `S + B` on the step. Evaluated at `s` in `[0, h]` (the range) and at
//!    `s = h` (the end), and intersected with the first-order enclosures (both are valid).
//!    The coefficients assume a disturbance and parameters constant in time, so this step is
//!    used only when the disturbance box is `{0}` and no parameter is `time_varying`; otherwise
//!    the enclosure is of first order (valid for every measurable signal in the boxes).
//!
//! Steps are halved when the a-priori iteration fails (the step is too long for the Picard
//! operator to contract), down to [`MIN_STEP_FRACTION`] of `T`.
//!
//! Every operation is outward rounded, so every enclosure contains the true set. References:
//! R. E. Moore, *Interval Analysis* (1966); R. J. Lohner, "Enclosing the solutions of ordinary
//! initial and boundary value problems" (1987); N. S. Nedialkov, K. R. Jackson, G. F. Corliss,
//! "Validated solutions of initial value problems for ordinary differential equations" (1999);
//! M. Berz, K. Makino, "Verified integration of ODEs and flows using differential algebraic
//! methods on high-order Taylor models" (1998).

use std::cell::RefCell;

use selftrig_expr::{Interval, OdeTaylor};

use super::field::Field;

/// The shortest step, as a fraction of the hold, before an enclosure is given up.
pub const MIN_STEP_FRACTION: f64 = 1.0 / 1024.0;

/// Iterations of the a-priori inflation before a step is halved.
const APRIORI_ITERATIONS: usize = 12;

/// The data of one enclosure problem: the boxes of `x_k`, `u`, `w`, parameters.
pub(crate) struct Hold<'a> {
    pub(crate) field: &'a Field,
    pub(crate) x: Vec<Interval>,
    pub(crate) u: Vec<Interval>,
    pub(crate) w: &'a [Interval],
    pub(crate) p: &'a [Interval],
    /// The Taylor workspace and order (step 3), when it applies.
    taylor: Option<(RefCell<OdeTaylor>, usize)>,
    /// Why the last enclosure failed, when the plant is not defined on its boxes.
    undefined: RefCell<Option<String>>,
}

/// Why a step failed.
enum Failed {
    /// The a-priori box was not found, or the field is undefined on it but not at the start:
    /// a shorter step may do.
    Retry(Option<String>),
    /// The field is not defined at the step's start: no step can be enclosed.
    Undefined(String),
}

/// One step of an enclosure.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// Start time.
    pub t0: f64,
    /// End time.
    pub t1: f64,
    /// Encloses `e(t)` for every `t` in `[t0, t1]`.
    pub range: Vec<Interval>,
    /// Encloses `e(t1)`.
    pub end: Vec<Interval>,
}

impl<'a> Hold<'a> {
    /// The hold of `x_k` in `x`, with `u = kappa(x)`.
    /// Taylor tightening of `order` (1: none).
    pub(crate) fn new(field: &'a Field, x: Vec<Interval>, w: &'a [Interval], p: &'a [Interval], order: usize) -> Self {
        let u = field.control(&x);
        Self::with_input(field, x, u, w, p, order)
    }

    /// The hold of `x_k` in `x` under an input with values in the box `u`.
    pub(crate) fn with_input(field: &'a Field, x: Vec<Interval>, u: Vec<Interval>, w: &'a [Interval], p: &'a [Interval], order: usize) -> Self {
        let still = w.iter().all(|v| v.lo == 0.0 && v.hi == 0.0) && !field.time_varying;
        let consts = u.len() + w.len() + p.len();
        let taylor = (order >= 2 && still)
            .then(|| OdeTaylor::new(&field.f, field.n, consts).ok())
            .flatten()
            .map(|t| (RefCell::new(t), order.min(selftrig_expr::MAX_ORDER)));
        Hold { field, x, u, w, p, taylor, undefined: RefCell::new(None) }
    }

    /// Why the last call of [`steps_from`](Self::steps_from) gave `None`, when the field is
    /// not defined on the boxes it met (the domain of a function left, a pole reached).
    pub(crate) fn undefined(&self) -> Option<String> {
        self.undefined.borrow().clone()
    }

    /// Steps enclosing `e` on `[0, t_end]`, each of at most `max_step`, while `accept` takes
    /// them (the first step it refuses is returned last, so that the caller sees where it
    /// stopped). `None` when a step cannot be enclosed.
    pub(crate) fn steps(&self, t_end: f64, max_step: f64, accept: impl FnMut(&Step) -> bool) -> Option<Vec<Step>> {
        self.steps_from(vec![Interval::point(0.0); self.x.len()], 0.0, t_end, max_step, accept)
    }

    /// As [`steps`](Self::steps), from `e(t0)` in the box `e0` to `t_end` (the second phase
    /// of a hold whose input changes at `t0`).
    pub(crate) fn steps_from(&self, e0: Vec<Interval>, t0: f64, t_end: f64, max_step: f64, mut accept: impl FnMut(&Step) -> bool) -> Option<Vec<Step>> {
        let min_step = t_end * MIN_STEP_FRACTION;
        let mut e = e0;
        let mut t = t0;
        let mut h = max_step.min(t_end - t0);
        let mut out = Vec::new();
        self.undefined.replace(None);
        while t < t_end {
            h = h.min(t_end - t);
            let step = match self.step(&e, t, h) {
                Ok(step) => step,
                Err(Failed::Undefined(why)) => {
                    self.undefined.replace(Some(why));
                    return None;
                }
                Err(Failed::Retry(why)) => {
                    if h <= min_step {
                        self.undefined.replace(why);
                        return None;
                    }
                    h *= 0.5;
                    continue;
                }
            };
            let go_on = accept(&step);
            e.clone_from(&step.end);
            t = step.t1;
            out.push(step);
            if !go_on {
                break;
            }
            h = max_step;
        }
        Some(out)
    }

    /// One step of length `h` from `t0`, with `e(t0)` in `e0`.
    /// The field is checked to be defined on the a-priori box (interval evaluation clips a
    /// function to its domain, so an enclosure there would be of a plant that does not exist).
    fn step(&self, e0: &[Interval], t0: f64, h: f64) -> Result<Step, Failed> {
        let s: Vec<Interval> = self.x.iter().zip(e0).map(|(x, e)| *x + *e).collect();
        if let Some(why) = self.field.undefined(&self.field.args(&s, &self.u, self.w, self.p)) {
            return Err(Failed::Undefined(why));
        }
        let b = self.apriori(&s, h).ok_or(Failed::Retry(None))?;
        let sb: Vec<Interval> = s.iter().zip(&b).map(|(s, b)| *s + *b).collect();
        let args = self.field.args(&sb, &self.u, self.w, self.p);
        if let Some(why) = self.field.undefined(&args) {
            return Err(Failed::Retry(Some(why)));
        }
        let fb = self.field.eval(&args);
        let span = Interval::new(0.0, h);
        let mut range: Vec<Interval> = fb.iter().map(|f| span * *f).collect();
        let mut end: Vec<Interval> = fb.iter().map(|f| Interval::point(h) * *f).collect();
        if let Some((tay, order)) = &self.taylor {
            let (r, e) = self.taylor_increment(&mut tay.borrow_mut(), *order, &s, &sb, h).ok_or(Failed::Retry(None))?;
            range = range.iter().zip(&r).map(|(a, b)| a.intersect(*b)).collect();
            end = end.iter().zip(&e).map(|(a, b)| a.intersect(*b)).collect();
        }
        if range.iter().chain(&end).any(|v| v.is_empty()) {
            return Err(Failed::Retry(None));
        }
        let range = e0.iter().zip(&range).map(|(e, r)| *e + *r).collect();
        let end = e0.iter().zip(&end).map(|(e, r)| *e + *r).collect();
        Ok(Step { t0, t1: t0 + h, range, end })
    }

    /// The increment of step 3 over `[0, h]` and at `h`: coefficients `1..p-1` on the state
    /// box `s`, the remainder's on the a-priori box `sb`.
    fn taylor_increment(&self, tay: &mut OdeTaylor, order: usize, s: &[Interval], sb: &[Interval], h: f64) -> Option<(Vec<Interval>, Vec<Interval>)> {
        let mut consts = self.u.clone();
        consts.extend_from_slice(self.w);
        consts.extend_from_slice(self.p);
        let n = s.len();
        tay.compute(s, &consts, order - 1).ok()?;
        let coef: Vec<Vec<Interval>> = (1..order).map(|j| tay.coefficient(j).to_vec()).collect();
        tay.compute(sb, &consts, order).ok()?;
        let rem = tay.coefficient(order).to_vec();
        let (span, at) = (Interval::new(0.0, h), Interval::point(h));
        let sum = |t: Interval| -> Vec<Interval> {
            (0..n)
                .map(|i| {
                    let mut v = rem[i] * t.powi(order as i32);
                    for (j, c) in coef.iter().enumerate() {
                        v = v + c[i] * t.powi(j as i32 + 1);
                    }
                    v
                })
                .collect()
        };
        Some((sum(span), sum(at)))
    }

    /// A box `B` with `[0, h] F(s + B) ⊆ B` (step 1 of the method), or `None`.
    fn apriori(&self, s: &[Interval], h: f64) -> Option<Vec<Interval>> {
        let span = Interval::new(0.0, h);
        let picard = |b: &[Interval]| -> Vec<Interval> {
            let sb: Vec<Interval> = s.iter().zip(b).map(|(s, b)| *s + *b).collect();
            let f = self.field.eval(&self.field.args(&sb, &self.u, self.w, self.p));
            f.into_iter().map(|v| span * v).collect()
        };
        fixed_box(s.len(), picard)
    }
}

/// A box `B` with `picard(B) ⊆ B`, found from `picard({0})` by epsilon-inflation and
/// iteration (Lohner), or `None` after [`APRIORI_ITERATIONS`] or when a bound is not finite.
/// For the Picard operator of an ODE such a `B` encloses the solution.
pub(crate) fn fixed_box(n: usize, picard: impl Fn(&[Interval]) -> Vec<Interval>) -> Option<Vec<Interval>> {
    inflate_until_inside(n, APRIORI_ITERATIONS, |b| {
        let image = picard(b);
        Some((image.clone(), image))
    })
    .map(|(trial, _)| trial)
}

/// The image under an operator of the first remainder `I` that `excess` maps inside itself:
/// `excess(I)` gives the image and the box its excess over the polynomial part lies in.
/// Found as [`fixed_box`] finds its box, in at most `iterations`; `None` when there is none.
pub(crate) fn fixed_remainder<T>(n: usize, iterations: usize, excess: impl Fn(&[Interval]) -> Option<(T, Vec<Interval>)>) -> Option<T> {
    inflate_until_inside(n, iterations, excess).map(|(_, image)| image)
}

/// The inflation and iteration of [`fixed_box`] and [`fixed_remainder`]: the first trial box
/// that `excess` maps inside itself, with its image.
fn inflate_until_inside<T>(n: usize, iterations: usize, excess: impl Fn(&[Interval]) -> Option<(T, Vec<Interval>)>) -> Option<(Vec<Interval>, T)> {
    let mut b = excess(&vec![Interval::point(0.0); n])?.1;
    for _ in 0..iterations {
        if b.iter().any(|v| v.is_empty() || !v.lo.is_finite() || !v.hi.is_finite()) {
            return None;
        }
        let trial: Vec<Interval> = b.iter().map(|v| inflate(*v)).collect();
        let (image, next) = excess(&trial)?;
        if next.iter().zip(&trial).all(|(n, t)| t.encloses(*n)) {
            return Some((trial, image));
        }
        b = trial.iter().zip(&next).map(|(t, n)| t.hull(*n)).collect();
    }
    None
}

/// `v` widened by 10% of its width (and a little more), the epsilon-inflation of Lohner.
fn inflate(v: Interval) -> Interval {
    let r = 0.1 * v.width() + 1e-300 + 1e-15 * v.mag();
    Interval::new(v.lo - r, v.hi + r)
}

/// Steps enclosing the deviation `e(t) = x(t) - x_k` on `[0, t_end]` (each at most
/// `max_step` long) for every `x_k` in the box `x`, plant parameter in `p` and disturbance
/// signal with values in `w`, with Taylor tightening of `order` (1: none; see the [module
/// documentation](self)); `None` when a step
/// cannot be enclosed.
pub fn deviation(model: &crate::model::Model, x: &[Interval], p: &[Interval], w: &[Interval], t_end: f64, max_step: f64, order: usize) -> Option<Vec<Step>> {
    let field = Field::new(model);
    Hold::new(&field, x.to_vec(), w, p, order).steps(t_end, max_step, |_| true)
}
