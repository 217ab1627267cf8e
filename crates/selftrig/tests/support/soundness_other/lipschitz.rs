//! `design`'s rigorous `L` of Lemma 1 against sampled difference quotients. The module docs
//! of `selftrig::design::lipschitz` define what is bounded, in Euclidean norms:
//!
//! - `L_kx` bounds `|kappa(a) - kappa(b)| / |a - b|` for `a`, `b` in the ball (nominal
//!   parameters);
//! - `L_fu` bounds `|f(eta, x, u1, w) - f(eta, x, u2, w)| / |u1 - u2|` for `x` in the ball,
//!   `u1`, `u2` in `U` (the box hull of `kappa` over the ball; here the hull of `kappa` at
//!   sampled states, inside it), `|w_i| <= bound_i`, `eta` in its range;
//! - `L = L_fu L_kx` bounds the perturbation of the closed loop Lemma 1 uses,
//!   `|f(eta, x, kappa(a), w) - f(eta, x, kappa(b), w)| / |a - b|`.
//!
//! Each quotient is maximised by random pairs far apart and close together, zooms along
//! segments (the best neighbouring pair of a sampled segment halved seventeen times: it homes
//! in on kinks and jumps) and a local search. A quotient above the bound by more than `1e-9`
//! relative plus its rounding (`1e-12` of the values over the distance) is a violation; so is a
//! point of the region where the field or the law is not finite while `L` is.

use std::time::Instant;

use selftrig::design::lipschitz::LipschitzReport;
use selftrig::design::{covered_model, lipschitz_of};
use selftrig::scenario::Problem;

use super::plant::{self, num, Mix, Plant};
use super::probe::{control, dist, field, norm};
use super::report::{Engine, Tally, Violation};
use super::rng::Rng;

/// The relative slack of a bound.
pub const REL_TOL: f64 = 1e-9;

/// A quotient above its bound by more than this (relative), within its rounding allowance,
/// is noted as a near miss.
const NEAR: f64 = 1e-6;

const MIX: Mix = Mix {
    classes: [0.3, 0.35, 0.25, 0.05, 0.05],
    states: [0.35, 0.4, 0.25],
    params: [0.4, 0.4, 0.2],
    dists: [0.5, 0.35, 0.15],
    terms: [0.2, 0.45, 0.35],
    radius: [0.05, 3.0],
    time_varying: 0.0,
};

/// A generated case: the plant and its ball.
#[derive(Debug, Clone, PartialEq)]
pub struct LipschitzCase {
    pub plant: Plant,
}

impl LipschitzCase {
    pub fn problem(&self) -> Result<Problem, String> {
        self.plant.problem(1.0, &[], "")
    }
    pub fn toml(&self) -> String {
        self.plant.scenario(1.0, &[], "")
    }
    pub fn command(&self) -> String {
        format!("selftrig design case.toml --radius {}", num(self.plant.radius))
    }
}

pub fn generate(seed: u64) -> LipschitzCase {
    LipschitzCase { plant: plant::generate(&mut Rng::new(seed), &MIX) }
}

/// Which quotient.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind {
    Kx,
    Fu,
    L,
}

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Kind::Kx => "L_kx",
            Kind::Fu => "L_fu",
            Kind::L => "L",
        }
    }
}

/// What the pair's quotient does not move: the state (for `L_fu`, `L`), `w`, `eta`.
#[derive(Debug, Clone, PartialEq)]
pub struct Ctx {
    pub x: Vec<f64>,
    pub w: Vec<f64>,
    pub eta: Vec<f64>,
}

/// A pair and its quotient.
#[derive(Debug, Clone, PartialEq)]
pub struct Pair {
    pub kind: Kind,
    pub ctx: Ctx,
    pub a: Vec<f64>,
    pub b: Vec<f64>,
    pub q: f64,
    /// The quotient's rounding allowance.
    pub err: f64,
}

/// The region of the pair's points: the ball (dimension, radius), or the box of `U`.
#[derive(Debug, Clone)]
enum Space {
    Ball(usize, f64),
    Box(Vec<f64>, Vec<f64>),
}

impl Space {
    fn contains(&self, a: &[f64]) -> bool {
        match self {
            Space::Ball(_, r) => norm(a) <= *r,
            Space::Box(lo, hi) => a.iter().enumerate().all(|(i, v)| lo[i] <= *v && *v <= hi[i]),
        }
    }
    /// A point: a quarter on the sphere, the rest uniform; in the box, one coordinate in five
    /// at an end.
    fn sample(&self, r: &mut Rng) -> Vec<f64> {
        match self {
            Space::Ball(n, radius) if r.chance(0.25) => r.direction(*n).iter().map(|v| v * radius).collect(),
            Space::Ball(n, radius) => r.ball(*n, *radius),
            Space::Box(lo, hi) => lo.iter().zip(hi).map(|(a, b)| if r.chance(0.2) { *r.pick(&[*a, *b]) } else { r.range(*a, *b) }).collect(),
        }
    }
    /// The radius, or the box's diagonal.
    fn scale(&self) -> f64 {
        match self {
            Space::Ball(_, r) => *r,
            Space::Box(lo, hi) => lo.iter().zip(hi).map(|(a, b)| (b - a) * (b - a)).sum::<f64>().sqrt().max(1e-300),
        }
    }
}

/// The sampling domain of a plant: the ball, the box `U`, the disturbance bounds and the
/// parameter ranges.
struct Domain<'a> {
    p: &'a Problem,
    radius: f64,
    u: Space,
    bounds: Vec<f64>,
    ranges: Vec<[f64; 2]>,
}

impl Domain<'_> {
    fn ball(&self) -> Space {
        Space::Ball(self.p.model.states.len(), self.radius)
    }
    /// A state, a disturbance (half at a bound) and parameters (half at an end).
    fn ctx(&self, r: &mut Rng) -> Ctx {
        let x = self.ball().sample(r);
        let w = self.bounds.iter().map(|b| if r.chance(0.5) { b * r.sign() } else { r.range(-b, *b) }).collect();
        let eta = self.ranges.iter().map(|g| if r.chance(0.5) { g[r.int(2)] } else { r.range(g[0], g[1]) }).collect();
        Ctx { x, w, eta }
    }
    fn space(&self, kind: Kind) -> Space {
        match kind {
            Kind::Fu => self.u.clone(),
            _ => self.ball(),
        }
    }
    /// The function whose quotient is taken, at `a`.
    fn g(&self, kind: Kind, c: &Ctx, a: &[f64]) -> Vec<f64> {
        match kind {
            Kind::Kx => control(self.p, a),
            Kind::Fu => field(self.p, &c.x, a, &c.w, &c.eta),
            Kind::L => field(self.p, &c.x, &control(self.p, a), &c.w, &c.eta),
        }
    }
    /// The quotient of a pair; `Err` with the point where a value is not finite.
    fn pair(&self, kind: Kind, c: &Ctx, a: &[f64], b: &[f64]) -> Result<Pair, Vec<f64>> {
        let (ga, gb) = (self.g(kind, c, a), self.g(kind, c, b));
        for (g, at) in [(&ga, a), (&gb, b)] {
            if !g.iter().all(|v| v.is_finite()) {
                return Err(at.to_vec());
            }
        }
        let d = dist(a, b);
        let q = dist(&ga, &gb) / d;
        let err = 1e-12 * (norm(&ga) + norm(&gb)) / d;
        Ok(Pair { kind, ctx: c.clone(), a: a.to_vec(), b: b.to_vec(), q, err })
    }
}

/// How hard each quotient is searched.
#[derive(Debug, Clone, Copy)]
pub struct Budget {
    /// Random pairs (half far apart, half close together).
    pub pairs: usize,
    /// Segments zoomed.
    pub segments: usize,
    /// Local search steps from each of the best pairs.
    pub climb: usize,
}

/// Checks `case`; with `focus`, that pair is evaluated too; the searches end early at `stop`.
pub fn check(case: &LipschitzCase, budget: &Budget, seed: u64, focus: Option<&Pair>, stop: Instant) -> Tally {
    let mut t = Tally { cases: 1, ..Tally::default() };
    let Ok(p) = case.problem() else {
        t.refuse("the scenario is refused");
        return t;
    };
    let rep = match lipschitz_of(&p, case.plant.radius) {
        Ok(r) => r,
        Err(e) => {
            t.refuse(&refusal(&e));
            return t;
        }
    };
    t.results = 1;
    let mut r = Rng::new(seed);
    let Some(dom) = domain(&p, case.plant.radius, &mut r) else {
        t.refuse("kappa not finite at a sampled state (after L was given)");
        return t;
    };
    for kind in [Kind::Kx, Kind::Fu, Kind::L] {
        t.claims += 1;
        let (best, undefined, evaluations) = search(&dom, kind, budget, &mut r, focus.filter(|f| f.kind == kind), stop);
        t.checks += evaluations;
        t.tightness.extend(best.as_ref().map(|b| b.q / bound_of(&rep, kind)));
        if let Some(b) = best.as_ref().filter(|b| b.q > bound_of(&rep, kind) * (1.0 + NEAR)) {
            t.notes.push(format!(
                "{} = {:e}: a quotient {:.3e} above it, within its rounding allowance {:.1e}: {}",
                kind.name(),
                bound_of(&rep, kind),
                b.q / bound_of(&rep, kind) - 1.0,
                b.err / b.q,
                witness(b, case.plant.radius)
            ));
        }
        if let Some(v) = judge(case, &rep, kind, best.as_ref(), undefined) {
            t.findings.push(super::finding(v, 0, &case.command(), &case.toml()));
        }
    }
    t
}

/// A refusal's class: the variant of the error.
fn refusal(e: &selftrig::design::DesignError) -> String {
    let text = e.to_string();
    let why = ["undefined", "discontinuous", "cannot be evaluated", "no inputs"].into_iter().find(|k| text.contains(k)).unwrap_or("other");
    format!("L refused: {why}")
}

/// The domain: `U` is the hull of `kappa` at 512 seeded states (`None` when one is not
/// finite: the refusal the engine should have made is reported by the `L_kx` search).
fn domain<'a>(p: &'a Problem, radius: f64, r: &mut Rng) -> Option<Domain<'a>> {
    let m = p.model.inputs.len();
    let (mut lo, mut hi) = (vec![f64::INFINITY; m], vec![f64::NEG_INFINITY; m]);
    let ball = Space::Ball(p.model.states.len(), radius);
    for _ in 0..512 {
        let u = control(p, &ball.sample(r));
        if !u.iter().all(|v| v.is_finite()) {
            return None;
        }
        for j in 0..m {
            lo[j] = lo[j].min(u[j]);
            hi[j] = hi[j].max(u[j]);
        }
    }
    let bounds = p.disturbances.channels.iter().map(|c| c.bound).collect();
    let ranges = covered_model(p).parameters.iter().map(|q| q.range).collect();
    Some(Domain { p, radius, u: Space::Box(lo, hi), bounds, ranges })
}

/// What [`search`] finds: the largest quotient, the first point where a value is not finite
/// (with its context), and the number of evaluations.
type Found = (Option<Pair>, Option<(Ctx, Vec<f64>)>, u64);

/// The largest quotient found, the first point where a value is not finite, and the number
/// of evaluations.
fn search(dom: &Domain<'_>, kind: Kind, b: &Budget, r: &mut Rng, focus: Option<&Pair>, stop: Instant) -> Found {
    let space = dom.space(kind);
    let mut s = Search { dom, kind, space: &space, top: Vec::new(), undefined: None, evaluations: 0 };
    if let Some(f) = focus {
        s.try_pair(&f.ctx, &f.a, &f.b);
    }
    for i in 0..b.pairs {
        if i % 256 == 0 && Instant::now() >= stop {
            break;
        }
        let c = dom.ctx(r);
        let a = space.sample(r);
        let other = if i % 2 == 0 { space.sample(r) } else { s.near(&a, r) };
        s.try_pair(&c, &a, &other);
    }
    for _ in 0..b.segments {
        if Instant::now() >= stop {
            break;
        }
        let c = dom.ctx(r);
        s.zoom(&c, &space.sample(r), &space.sample(r));
    }
    let starts = s.top.clone();
    for p in starts {
        s.climb(p, b.climb, r);
    }
    let best = s.top.first().cloned();
    (best, s.undefined, s.evaluations)
}

struct Search<'a> {
    dom: &'a Domain<'a>,
    kind: Kind,
    space: &'a Space,
    /// The best pairs, largest quotient first (at most 4).
    top: Vec<Pair>,
    undefined: Option<(Ctx, Vec<f64>)>,
    evaluations: u64,
}

impl Search<'_> {
    /// The pair's quotient (kept among the best); `None` outside the region or where a value
    /// is not finite (the first such point is kept).
    fn try_pair(&mut self, c: &Ctx, a: &[f64], b: &[f64]) -> Option<Pair> {
        if dist(a, b) <= 1e-8 * self.space.scale() || !self.space.contains(a) || !self.space.contains(b) {
            return None;
        }
        self.evaluations += 1;
        match self.dom.pair(self.kind, c, a, b) {
            Ok(p) => {
                self.keep(p.clone());
                Some(p)
            }
            Err(at) => {
                self.undefined.get_or_insert((c.clone(), at));
                None
            }
        }
    }
    fn keep(&mut self, p: Pair) {
        if self.top.len() < 4 || p.q > self.top[3].q {
            self.top.push(p);
            self.top.sort_by(|x, y| y.q.total_cmp(&x.q));
            self.top.truncate(4);
        }
    }
    /// A point at a random distance between 1e-6 and 1e-1 of the scale from `a`.
    fn near(&self, a: &[f64], r: &mut Rng) -> Vec<f64> {
        let h = self.space.scale() * 10f64.powf(r.range(-6.0, -1.0));
        let d = r.direction(a.len());
        a.iter().zip(&d).map(|(x, v)| x + h * v).collect()
    }
    /// The best neighbouring pair of 32 points on `[a, b]`, halved seventeen times (keeping
    /// the half with the larger quotient; the pair ends at about 1e-7 of the segment).
    fn zoom(&mut self, c: &Ctx, a: &[f64], b: &[f64]) {
        let at = |s: f64| -> Vec<f64> { a.iter().zip(b).map(|(x, y)| x + s * (y - x)).collect() };
        let mut best: Option<(f64, f64, f64)> = None;
        for k in 0..32 {
            let (s0, s1) = (k as f64 / 32.0, (k + 1) as f64 / 32.0);
            if let Some(q) = self.try_pair(c, &at(s0), &at(s1)).map(|p| p.q) {
                if best.is_none_or(|(_, _, bq)| q > bq) {
                    best = Some((s0, s1, q));
                }
            }
        }
        let Some((mut s0, mut s1, _)) = best else { return };
        for _ in 0..17 {
            let mid = 0.5 * (s0 + s1);
            let left = self.try_pair(c, &at(s0), &at(mid)).map_or(0.0, |p| p.q);
            let right = self.try_pair(c, &at(mid), &at(s1)).map_or(0.0, |p| p.q);
            if left >= right {
                s1 = mid;
            } else {
                s0 = mid;
            }
        }
    }
    /// A local search from `p`: random moves of both points and of the context, the step
    /// shrinking on failure.
    fn climb(&mut self, mut p: Pair, steps: usize, r: &mut Rng) {
        let mut h = 0.1 * self.space.scale();
        for _ in 0..steps {
            let mv = |v: &[f64], r: &mut Rng, h: f64| -> Vec<f64> { v.iter().map(|x| x + h * r.normal()).collect() };
            let (a, b) = (mv(&p.a, r, h), mv(&p.b, r, h));
            let c = Ctx { x: self.clamp_ball(mv(&p.ctx.x, r, h * 0.3)), ..p.ctx.clone() };
            match self.try_pair(&c, &a, &b) {
                Some(n) if n.q > p.q => p = n,
                _ => h *= 0.8,
            }
            if h < 1e-9 * self.space.scale() {
                h = 0.1 * self.space.scale();
            }
        }
    }
    fn clamp_ball(&self, x: Vec<f64>) -> Vec<f64> {
        let (n, radius) = (norm(&x), self.dom.radius);
        if n <= radius {
            x
        } else {
            x.iter().map(|v| v * radius / n).collect()
        }
    }
}

/// A violation of `kind`'s bound by the best pair, or a point where a value is not finite.
fn judge(case: &LipschitzCase, rep: &LipschitzReport, kind: Kind, best: Option<&Pair>, undefined: Option<(Ctx, Vec<f64>)>) -> Option<Violation> {
    let bound = bound_of(rep, kind);
    if let Some((c, at)) = undefined {
        return Some(Violation {
            engine: Engine::Lipschitz,
            class: format!("a finite {} where the field or the law is not finite", kind.name()),
            detail: format!("{} <= {bound:e} (L = {:e}), but a value is not finite at a point of the region", kind.name(), rep.l.upper),
            witness: format!("point {at:?}, x = {:?}, w = {:?}, eta = {:?} (ball radius {})", c.x, c.w, c.eta, num(case.plant.radius)),
            point: Vec::new(),
        });
    }
    let p = best?;
    (p.q > bound * (1.0 + REL_TOL) + p.err).then(|| Violation {
        engine: Engine::Lipschitz,
        class: format!("a sampled quotient above the rigorous {}", kind.name()),
        detail: format!(
            "{} <= {bound:e} (L = {:e} = L_fu {:e} x L_kx {:e}; lower estimates {:e}, {:e}), sampled quotient {:e} ({:.3e} above, rounding {:.1e})",
            kind.name(),
            rep.l.upper,
            rep.l_fu.upper,
            rep.l_kx.upper,
            rep.l_fu.lower,
            rep.l_kx.lower,
            p.q,
            p.q / bound - 1.0,
            p.err
        ),
        witness: witness(p, case.plant.radius),
        point: Vec::new(),
    })
}

/// The rigorous bound of `kind`'s quotient.
fn bound_of(rep: &LipschitzReport, kind: Kind) -> f64 {
    match kind {
        Kind::Kx => rep.l_kx.upper,
        Kind::Fu => rep.l_fu.upper,
        Kind::L => rep.l.upper,
    }
}

fn witness(p: &Pair, radius: f64) -> String {
    let v = |x: &[f64]| format!("[{}]", x.iter().map(|a| num(*a)).collect::<Vec<_>>().join(", "));
    let (a, b) = if p.kind == Kind::Fu { ("u1", "u2") } else { ("a", "b") };
    format!(
        "{a} = {}, {b} = {} (distance {:e}, ball radius {}); x = {}, w = {}, eta = {}",
        v(&p.a),
        v(&p.b),
        dist(&p.a, &p.b),
        num(radius),
        v(&p.ctx.x),
        v(&p.ctx.w),
        v(&p.ctx.eta)
    )
}
