//! Taylor-model enclosures of one hold interval: the deviation `e(t) = x(t) - x_k` as a
//! polynomial in where `x_k` lies in its box, in the parameters and in time, with an
//! interval remainder.
//!
//! # What is enclosed
//!
//! As in [`enclosure`](super::enclosure): for every `x_k` in a box `X`, parameter in `P` and
//! disturbance signal with values in `W`, the deviation under the held input
//! `u = kappa(x_k)` on `[0, T]`. The box is written `x_k = c + r s`, `s` in `[-1, 1]^n`;
//! constant parameters with a range are `p = p_c + p_r sigma`, `sigma` in `[-1, 1]`; a step
//! `[t_a, t_a + h]` is written `t = t_a + h tau`, `tau` in `[0, 1]`. These are the variables
//! of the models ([`selftrig_expr::TmSpace`]). The input is the model `kappa(c + r s)`, so
//! that the dependence of `u` on `x_k` is kept (the interval engine encloses `u` in a box
//! of its own). Disturbances, and parameters that may vary in time, enter as intervals (a
//! model with their box as its remainder): every evaluation encloses the field for every
//! value they take, so what follows holds for every measurable signal with values in the
//! boxes, without any regularity in time.
//!
//! # Method (Berz & Makino 1998; Makino & Berz 2003)
//!
//! On a step, with `e(t_a)` in the model `e_a`, the Picard operator is
//! `(P e)(tau) = e_a + h int_0^tau f(x_k + e, u, w, p) d tau'`.
//!
//! 1. **Polynomial.** `order + 1` iterations of `P` on the polynomial part (remainders
//!    dropped) give a polynomial `q`, the solution's Taylor polynomial up to the order.
//! 2. **Remainder.** A remainder `I` with `P(q + I) within q + I` (each component's
//!    `bound(P(q + I) - q)` inside `I`), found by inflating from `bound(P(q) - q)` and
//!    iterating. `P` then maps the set of functions `g` with `g - q` in `I` (convex, closed,
//!    bounded) into itself and is compact, so it has a fixed point there (Schauder), which
//!    is the solution (unique for a locally Lipschitz field: every function the models
//!    compose is smooth on the ranges met, or the step is refused). The solution also lies
//!    in `P(q + I)`, which is returned.
//! 3. **Next step.** `e(t_a + h)` is the model at `tau = 1`, a model in `s` and `sigma`:
//!    the dependence on `x_k` is carried from step to step (no wrapping into a box).
//!
//! A step whose remainder is not found is halved, down to [`MIN_TM_STEP_FRACTION`] of the
//! hold; a function
//! evaluated off its smooth domain (a kink, a pole, a domain edge on the models' ranges)
//! refuses the whole hold, and the caller uses the interval engine, which reports it.
//! Rounding: every model operation is outward rounded (see [`selftrig_expr::Tm`]).

use selftrig_expr::{Interval, Tm, TmSpace, MAX_TM_ORDER, MAX_TM_VARIABLES};

use super::claim::Claim;
use super::enclosure::fixed_remainder;
use super::field::{norm, Field};

/// The highest order the Taylor-model engine is run with (higher orders of `--order` are
/// capped: the holds are short, and the cost grows with the number of terms).
pub const MAX_HOLD_ORDER: u32 = 6;

/// The shortest step, as a fraction of the hold, before the models are given up (the
/// interval engine, cheaper per step, takes over below it).
const MIN_TM_STEP_FRACTION: f64 = 1.0 / 16.0;

/// The most steps of one hold (a hold that needs more is left to the interval engine).
const MAX_TM_STEPS: usize = 8;

/// Inflations of a step's remainder before the step is halved (a remainder the Picard
/// operator maps inside itself is found in one or two where there is one).
const REMAINDER_ITERATIONS: usize = 4;

/// One hold's models and what every step shares.
pub(crate) struct TmHold<'a> {
    field: &'a Field,
    pub(crate) space: TmSpace,
    /// `x_k = c + r s`.
    pub(crate) xk: Vec<Tm>,
    /// The inputs, disturbances and parameters, in the order of `f`'s arguments after `x`.
    rest: Vec<Tm>,
}

/// One step of a Taylor-model enclosure: `e(t_a + h tau)` for `tau` in `[0, 1]`.
pub(crate) struct TmStep {
    pub(crate) e: Vec<Tm>,
}

impl<'a> TmHold<'a> {
    /// The hold of the box `x` of `x_k` (parameters `p`, disturbances `w`), with models of
    /// `order`; `None` when the models cannot be set up (too many variables, the controller
    /// not smooth on the box).
    pub(crate) fn new(field: &'a Field, x: &[Interval], w: &[Interval], p: &[Interval], order: usize) -> Option<Self> {
        let n = x.len();
        let varying: Vec<usize> = if field.time_varying { Vec::new() } else { (0..p.len()).filter(|&j| p[j].width() > 0.0).collect() };
        let vars = n + varying.len() + 1;
        if vars > MAX_TM_VARIABLES {
            return None;
        }
        let order = (order as u32).clamp(1, MAX_HOLD_ORDER.min(MAX_TM_ORDER));
        let space = TmSpace::new(vars, order, Some(vars - 1))?;
        let xk: Vec<Tm> = x.iter().enumerate().map(|(i, v)| centred(&space, i, *v)).collect();
        let mut kz = xk.clone();
        kz.extend(field.nominal.iter().map(|v| space.constant(*v)));
        let mut rest = Vec::new();
        for k in &field.kappa {
            rest.push(k.eval_tm(&space, &kz)?);
        }
        rest.extend(w.iter().map(|v| space.interval(*v)));
        for (j, v) in p.iter().enumerate() {
            rest.push(match varying.iter().position(|&k| k == j) {
                Some(slot) => centred(&space, n + slot, *v),
                None if field.time_varying => space.interval(*v),
                None => space.constant(*v),
            });
        }
        Some(TmHold { field, space, xk, rest })
    }

    /// Steps enclosing `e` on `[0, t_end]`, each at most `max_step` long (after a step is
    /// halved, the next as long as it), while `accept` takes them (the first refused is
    /// the last returned); `None` when a step cannot be enclosed, or after [`MAX_TM_STEPS`].
    pub(crate) fn steps(&self, t_end: f64, max_step: f64, mut accept: impl FnMut(&TmStep) -> bool) -> Option<Vec<TmStep>> {
        let min_step = t_end * MIN_TM_STEP_FRACTION;
        let mut e: Vec<Tm> = vec![self.space.constant(Interval::point(0.0)); self.xk.len()];
        let (mut t, mut h) = (0.0, max_step.min(t_end));
        // Once a step is halved, the rest are as long (a longer one would fail again).
        let mut halved = false;
        let mut out = Vec::new();
        while t < t_end {
            if out.len() == MAX_TM_STEPS {
                return None;
            }
            h = h.min(t_end - t);
            let Some(step) = self.step(&e, h) else {
                if h <= min_step {
                    return None;
                }
                h *= 0.5;
                halved = true;
                continue;
            };
            let go_on = accept(&step);
            e = step.e.iter().map(|m| self.space.at_time_end(m)).collect::<Option<_>>()?;
            t += h;
            out.push(step);
            if !go_on {
                break;
            }
            if !halved {
                h = max_step;
            }
        }
        Some(out)
    }

    /// The Picard operator on the models `e` over a step of length `h` from `e0`.
    fn picard(&self, e0: &[Tm], e: &[Tm], h: Interval) -> Option<Vec<Tm>> {
        let sp = &self.space;
        let mut z: Vec<Tm> = self.xk.iter().zip(e).map(|(x, e)| sp.add(x, e)).collect();
        z.extend(self.rest.iter().cloned());
        self.field
            .f
            .iter()
            .zip(e0)
            .map(|(f, e0)| {
                let rate = f.eval_tm(sp, &z)?;
                Some(sp.add(e0, &sp.scale(&sp.integrate_time(&rate)?, h)))
            })
            .collect()
    }

    /// One step of length `h` from `e0` (steps 1 and 2 of the method).
    fn step(&self, e0: &[Tm], h: f64) -> Option<TmStep> {
        let sp = &self.space;
        let hi = Interval::point(h);
        let mut q: Vec<Tm> = e0.iter().map(Tm::polynomial).collect();
        for _ in 0..=sp.order() {
            q = self.picard(e0, &q, hi)?.iter().map(Tm::polynomial).collect();
        }
        let excess = |rem: &[Interval]| -> Option<(Vec<Tm>, Vec<Interval>)> {
            let trial: Vec<Tm> = q.iter().zip(rem).map(|(q, r)| q.with_remainder(*r)).collect();
            let image = self.picard(e0, &trial, hi)?;
            let gap = image.iter().zip(&q).map(|(a, b)| sp.bound(&sp.sub(a, b))).collect();
            Some((image, gap))
        };
        let e = fixed_remainder(q.len(), REMAINDER_ITERATIONS, excess)?;
        Some(TmStep { e })
    }
}

/// `c + r v_i` covering the interval `v` (`c` its midpoint, `r` rounded up).
fn centred(space: &TmSpace, i: usize, v: Interval) -> Tm {
    let c = v.mid();
    let r = (Interval::point(v.hi) - Interval::point(c)).hi.max((Interval::point(c) - Interval::point(v.lo)).hi);
    space.affine(i, c, r)
}

/// A certified upper bound of the claim's ratio over the hold `[0, t]` of every `x_k` in the
/// box `b` (and, when `ball` is `Some(R)`, with `|x_k| <= R`), by Taylor models, and the
/// state along which the bound of the first step over 1 varies most (where to split);
/// `None` when the models do not apply (see the [module documentation](self)).
pub(crate) fn hold_ratio(
    field: &Field,
    claim: Claim,
    b: &[Interval],
    t: f64,
    wp: (&[Interval], &[Interval]),
    order: usize,
    ball: Option<f64>,
) -> Option<(f64, Option<usize>)> {
    let hold = TmHold::new(field, b, wp.0, wp.1, order)?;
    let ball = ball.filter(|r| norm(b).hi > *r);
    let mut worst: f64 = 0.0;
    let mut axis = None;
    hold.steps(t, t, |step| {
        let (r, weights) = hold.step_ratio(claim, step, ball);
        worst = worst.max(r);
        if r > 1.0 || r.is_nan() {
            axis = weights.iter().take(b.len()).enumerate().max_by(|x, y| x.1.total_cmp(y.1)).map(|(i, _)| i);
            worst = if r.is_nan() { f64::INFINITY } else { worst };
        }
        worst <= 1.0
    })?;
    Some((worst, axis))
}

/// The multipliers `lambda` tried on the ball's constraint (see [`TmHold::step_ratio`]):
/// `k / 16` for `k = 0..=16` (a bound below 1 needs `lambda < 1`).
const BALL_MULTIPLIERS: [f64; 17] = {
    let mut m = [0.0; 17];
    let mut k = 0;
    while k < 17 {
        m[k] = k as f64 / 16.0;
        k += 1;
    }
    m
};

impl TmHold<'_> {
    /// An upper bound of the ratio over one step, and the weights of the states in the
    /// bound. For a deviation claim `|e| <= limit`: the ratio squared is `g = |e|^2 /
    /// limit^2`; on the ball `|x_k| <= R`, `g <= g - lambda (|x_k|^2 / R^2 - 1)` for every
    /// `lambda >= 0`, so the smallest bound over a few `lambda` bounds `g` on the part of
    /// the box inside the ball (a Lagrangian relaxation of the constraint). For a relative
    /// claim: `|e|^2` bounded above and `|x_k + e|^2` below.
    fn step_ratio(&self, claim: Claim, step: &TmStep, ball: Option<f64>) -> (f64, Vec<f64>) {
        // Squares without truncation: their high terms are bounded with the others.
        let sp = &self.space.with_order(2 * self.space.order());
        let squares = |v: &mut dyn Iterator<Item = Tm>| v.fold(sp.constant(Interval::point(0.0)), |acc, m| sp.add(&acc, &sp.mul(&m, &m)));
        let dev = squares(&mut step.e.iter().cloned());
        match claim {
            Claim::Deviation { limit } => {
                let g = sp.scale(&dev, Interval::point(1.0) / Interval::point(limit).sqr());
                let constraint = ball.map(|r| {
                    let x2 = squares(&mut self.xk.iter().cloned());
                    sp.add_constant(&sp.scale(&x2, Interval::point(1.0) / Interval::point(r).sqr()), Interval::point(-1.0))
                });
                let relaxed = |lambda: f64| match &constraint {
                    Some(c) if lambda > 0.0 => sp.sub(&g, &sp.scale(c, Interval::point(lambda))),
                    _ => g.clone(),
                };
                let multipliers = if constraint.is_some() { &BALL_MULTIPLIERS[..] } else { &BALL_MULTIPLIERS[..1] };
                let (best, model) = multipliers
                    .iter()
                    .map(|&l| {
                        let m = relaxed(l);
                        (sp.bound(&m).hi, m)
                    })
                    .min_by(|a, b| a.0.total_cmp(&b.0))
                    .expect("one multiplier at least");
                (root(best), sp.weights(&model))
            }
            Claim::Relative { c } => {
                let at = squares(&mut self.xk.iter().zip(&step.e).map(|(x, e)| sp.add(x, e)));
                let (num, den) = (sp.bound(&dev).hi, sp.bound(&at).lo);
                if den <= 0.0 {
                    return (f64::INFINITY, sp.weights(&at));
                }
                let r = (Interval::point(num.max(0.0)) / Interval::point(den)).sqrt() / Interval::point(c);
                (r.hi, sp.weights(&dev))
            }
        }
    }
}

/// `sqrt(max(g, 0))`, rounded up.
fn root(g: f64) -> f64 {
    if g.is_nan() {
        return f64::NAN;
    }
    Interval::point(g.max(0.0)).sqrt().hi
}
