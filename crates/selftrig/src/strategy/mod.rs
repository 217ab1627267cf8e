//! Sampling strategies, as data. The simulator owns the integration loop; a strategy only says
//! when the next sample is due (self-triggered and periodic) or which event function to watch
//! (event-triggered).

pub mod isochronous;
pub mod region;

use selftrig_expr::{Interval, Program};
use selftrig_sampler::{functional_interval, Homogeneous, IssGronwall, Lebesgue, SamplerError, Universal};

/// A sampler that cannot give an interval for a sample (for example a `nu_i(r)` that is not
/// positive).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("at r = |x_k| = {r}: {source}")]
pub struct IntervalError {
    /// `r = |x_k|` of the sample.
    pub r: f64,
    /// The sampler's reason.
    pub source: SamplerError,
}

/// When the control input is recomputed.
#[derive(Debug, Clone)]
pub enum Strategy {
    /// The ideal loop `u = kappa(x(t))`: no sampling.
    Continuous,
    /// A fixed period.
    Periodic {
        /// Period \[s\].
        period: f64,
    },
    /// Event-triggered: the plant is watched and a sample is taken when the rule fires.
    Event(EventRule),
    /// Self-triggered: at `t_k` the next interval is computed from `x_k`.
    SelfTriggered(SelfTrigger),
    /// Self-triggered implementation of an event rule by nominal-model prediction (in the
    /// manner of Anta & Tabuada 2012): at `t_k` the *nominal* model (nominal parameters, zero
    /// disturbance, `u_k` held) is integrated from `x_k`, and `h_k` is the first time the rule
    /// fires along that prediction, capped by `max_interval`. Exact when the model is.
    ModelPrediction {
        /// The event rule predicted.
        rule: EventRule,
        /// Cap on `h_k` \[s\].
        max_interval: f64,
    },
    /// Periodic event-triggered control (PETC, Heemels, Donkers & Teel 2013): the rule is
    /// checked only at `t_k + i h`, `i = 1, 2, ...`; the next sample is at the first check
    /// where it fires (`g > 0`), and at the latest at `t_k + heartbeat h`.
    Petc {
        /// The checking period `h` \[s\].
        period: f64,
        /// `kbar >= 1`: an update at `t_k + kbar h` whatever the rule says.
        heartbeat: u64,
        /// The rule checked.
        rule: EventRule,
    },
    /// Girard's dynamic event triggering (A. Girard, "Dynamic triggering mechanisms for
    /// event-triggered control", IEEE TAC 60(7), 2015): an internal variable `eta` with
    /// `eta' = -lambda eta + g(x, x_k)`, integrated with the plant and never reset, and an
    /// update at the first `t > t_k` with `eta(t) + theta g(x(t), x_k) <= 0`.
    Dynamic(DynamicRule),
}

/// The data of a `dynamic` strategy ([`Strategy::Dynamic`]). `g` is the static margin: the
/// static rule of which this is the dynamic version updates when `g` falls to zero (Girard's
/// `sigma alpha(|x|) - gamma(|e|)`); it is the limit `theta -> infinity` of this rule.
#[derive(Debug, Clone)]
pub struct DynamicRule {
    /// `g` over `[states | states_k | parameters]` (nominal values), as a custom `gamma`.
    pub g: Program,
    /// Its source.
    pub source: String,
    /// The decay rate `lambda > 0` of `eta` (Girard's `beta(eta) = lambda eta`).
    pub lambda: f64,
    /// The weight `theta > 0` (finite) of `g` in the trigger `eta + theta g <= 0`.
    pub theta: f64,
    /// `eta(0) >= 0`.
    pub eta0: f64,
}

/// The event rules. Each defines `g(x, x_k)`; the event fires at the first `t > t_k` with
/// `g >= 0` (it rises through zero).
#[derive(Debug, Clone)]
pub enum EventRule {
    /// Tabuada's relative rule: `g = |x_k - x|^2 - c^2 |x|^2`.
    Relative {
        /// The relative threshold `c` (the paper's rule is `c = 0.79 sigma`).
        c: f64,
    },
    /// Lebesgue (send-on-delta) sampling: `g = |x_k - x|^2 - delta^2`.
    Lebesgue {
        /// Threshold.
        delta: f64,
    },
    /// A user expression `gamma`, over `[states | states_k | parameters]` (nominal values).
    Custom {
        /// The compiled event function.
        gamma: Program,
        /// Its source.
        source: String,
    },
    /// A quadratic form over `z = [x; x_k]`: `g = z' Q z`.
    Quadratic(Quadratic),
}

/// The matrix `Q` (`2n x 2n`) of a quadratic rule `g = z' Q z`, `z = [x; x_k]` (`n` states),
/// as written (it need not be symmetric), with the symmetric part `S = (Q + Q')/2` scaled by
/// `1 / max |Q_ij|` that the simulator evaluates: `z' S z = z' Q z / max |Q_ij|`, the same sign
/// and zeros, without overflow for large entries.
#[derive(Debug, Clone, PartialEq)]
pub struct Quadratic {
    n: usize,
    /// `Q`, row-major.
    q: Vec<f64>,
    /// `S`, row-major.
    s: Vec<f64>,
}

/// Why a matrix is not the `Q` of a quadratic rule (indices 0-based).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum QuadraticError {
    /// Not `2n` rows.
    #[error("expected {want} rows (2n for z = [x; x_k], n = {n} states), got {got}")]
    Rows {
        /// `2n`.
        want: usize,
        /// `n`.
        n: usize,
        /// The rows given.
        got: usize,
    },
    /// A row not `2n` long.
    #[error("row {row} has {got} entries, expected {want} (2n for z = [x; x_k])")]
    Row {
        /// The row.
        row: usize,
        /// `2n`.
        want: usize,
        /// Its length.
        got: usize,
    },
    /// An entry that is not finite.
    #[error("Q[{row}][{col}] = {v} is not finite")]
    NotFinite {
        /// Its row.
        row: usize,
        /// Its column.
        col: usize,
        /// The entry.
        v: f64,
    },
}

impl QuadraticError {
    /// The row of the entry the error is about, and its column for an entry.
    pub fn location(&self) -> Option<(usize, Option<usize>)> {
        match self {
            QuadraticError::Rows { .. } => None,
            QuadraticError::Row { row, .. } => Some((*row, None)),
            QuadraticError::NotFinite { row, col, .. } => Some((*row, Some(*col))),
        }
    }
}

impl Quadratic {
    /// The rule of the rows `q` for `n` states: `2n` rows of `2n` finite numbers.
    pub fn new(n: usize, q: &[Vec<f64>]) -> Result<Self, QuadraticError> {
        let d = 2 * n;
        if q.len() != d {
            return Err(QuadraticError::Rows { want: d, n, got: q.len() });
        }
        for (row, r) in q.iter().enumerate() {
            if r.len() != d {
                return Err(QuadraticError::Row { row, want: d, got: r.len() });
            }
            if let Some((col, &v)) = r.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(QuadraticError::NotFinite { row, col, v });
            }
        }
        let q: Vec<f64> = q.concat();
        let m = q.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        let scale = if m > 0.0 { 1.0 / m } else { 1.0 };
        // S_ij = (Q_ij + Q_ji) / 2 / max |Q|, each term scaled first (no overflow).
        let s = (0..d * d).map(|k| 0.5 * (q[k] * scale) + 0.5 * (q[(k % d) * d + k / d] * scale)).collect();
        Ok(Quadratic { n, q, s })
    }

    /// The number of states `n`.
    pub fn states(&self) -> usize {
        self.n
    }

    /// The rows of `Q` as written.
    pub fn rows(&self) -> Vec<Vec<f64>> {
        self.q.chunks(2 * self.n).map(<[f64]>::to_vec).collect()
    }

    /// `S_ij` (`i`, `j` below `2n`): the scaled symmetric part.
    #[inline]
    pub fn scaled(&self, i: usize, j: usize) -> f64 {
        self.s[i * 2 * self.n + j]
    }

    /// `z' S z` at `z = [x; x_k]`: `z' Q z / max |Q_ij|`, with its sign.
    pub fn value(&self, x: &[f64], xk: &[f64]) -> f64 {
        let n = self.n;
        let z = |i: usize| if i < n { x[i] } else { xk[i - n] };
        let mut g = 0.0;
        for i in 0..2 * n {
            let row: f64 = (0..2 * n).map(|j| self.scaled(i, j) * z(j)).sum();
            g += z(i) * row;
        }
        g
    }
}

/// Self-triggered samplers `h_k = h(x_k)`.
#[derive(Debug, Clone)]
pub enum SelfTrigger {
    /// Theorem 1: `(1/nu1) ln(1 + nu0/(nu2 |x_k| + nu3))` (eqn. `universal sts`).
    Universal(Universal),
    /// Theorems 2 and 3: `(1/nu1(r)) ln(1 + nu0(r)/(nu2(r) + nu3(r)))`, `r = |x_k|`
    /// (eqns. `sts nonlinear`, `sts global`); expressions over `[r | parameters]`.
    Functional {
        /// `nu0(r) .. nu3(r)`.
        nu: Box<[NuFn; 4]>,
        /// Their sources.
        source: [String; 4],
    },
    /// Proposition 1: `(1/L) ln(1 + delta/(M1 |x_k| + M2 wbar))` (eqn. `Lebesgue sts`).
    Lebesgue(Lebesgue),
    /// Anta & Tabuada 2010: `tau_star (1 + |x_k|^2)^(-alpha/2)`.
    Homogeneous(Homogeneous),
    /// Of the family of Tiberi & Johansson 2013 (a reconstruction):
    /// `(1/L) ln(1 + L c |x_k| / ((1 + c)(|f_n(x_k, kappa(x_k))| + W)))`.
    IssGronwall(IssGronwall),
    /// Anta & Tabuada 2012's isochronous lower bound of the nominal event time (as refined by
    /// Delimpaltadakis & Mazo): see [`crate::strategy::isochronous`].
    Isochronous(Box<crate::strategy::isochronous::Isochronous>),
    /// The certified `tau_lo` of the box of a table that holds `x_k`, else a fallback
    /// formula: see [`crate::strategy::region`]. Shared, as its table may be large.
    RegionTable(std::sync::Arc<crate::strategy::region::RegionTrigger>),
}

/// The most knots a [`NuTable`] may have.
pub const MAX_KNOTS: usize = 100_000;

/// One `nu_i(r)` of a functional sampler: an expression over `[r | parameters]`, or a table.
#[derive(Debug, Clone)]
pub enum NuFn {
    /// An expression.
    Expr(Program),
    /// A piecewise-linear table in `r`.
    Table(NuTable),
}

impl NuFn {
    /// The value at `z = [r | nominal parameters]`.
    pub fn eval(&self, z: &[f64]) -> f64 {
        match self {
            NuFn::Expr(p) => p.eval(z),
            NuFn::Table(t) => t.at(z[0]),
        }
    }

    /// An enclosure of the values over the box `z = [r | parameters]`.
    pub fn eval_interval(&self, z: &[Interval]) -> Interval {
        match self {
            NuFn::Expr(p) => p.eval_interval(z),
            NuFn::Table(t) => t.range(z[0].lo, z[0].hi),
        }
    }
}

/// A piecewise-linear function of `r` through the knots `(r[j], value[j])`, constant beyond
/// the first and the last knot. Knots are non-decreasing; a knot may appear twice in a row (a
/// jump: at the knot itself the function takes the first, left value; just after it, the
/// second), never three times. So a piecewise-constant function, `v_i` on `(r_{i-1}, r_i]`, is
/// written with doubled knots.
#[derive(Debug, Clone, PartialEq)]
pub struct NuTable {
    r: Vec<f64>,
    value: Vec<f64>,
}

/// Why a [`NuTable`] is not valid (indices 0-based).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NuTableError {
    /// No knot.
    #[error("a table needs at least one knot")]
    Empty,
    /// More than [`MAX_KNOTS`] knots.
    #[error("a table has at most {MAX_KNOTS} knots, got {0}")]
    TooMany(usize),
    /// `r` and `value` differ in length.
    #[error("`r` has {r} entries but `value` has {value}: they must have equal lengths")]
    Lengths {
        /// Entries of `r`.
        r: usize,
        /// Entries of `value`.
        value: usize,
    },
    /// An entry is not finite.
    #[error("{which}[{index}] = {v} is not finite")]
    NotFinite {
        /// `r` or `value`.
        which: &'static str,
        /// Its index.
        index: usize,
        /// The entry.
        v: f64,
    },
    /// A knot is below the one before it.
    #[error("r[{index}] = {v} is below r[{}]: the knots must not decrease", .index - 1)]
    Decreasing {
        /// Its index.
        index: usize,
        /// The knot.
        v: f64,
    },
    /// A knot appears three times in a row.
    #[error("r[{index}] = {v} is the third equal knot in a row: a knot may be doubled (a jump), not more")]
    Tripled {
        /// Its index.
        index: usize,
        /// The knot.
        v: f64,
    },
}

impl NuTable {
    /// A table checked as the type says.
    pub fn new(r: Vec<f64>, value: Vec<f64>) -> Result<Self, NuTableError> {
        if r.len() != value.len() {
            return Err(NuTableError::Lengths { r: r.len(), value: value.len() });
        }
        if r.is_empty() {
            return Err(NuTableError::Empty);
        }
        if r.len() > MAX_KNOTS {
            return Err(NuTableError::TooMany(r.len()));
        }
        for (which, v) in [("r", &r), ("value", &value)] {
            if let Some((index, &v)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                return Err(NuTableError::NotFinite { which, index, v });
            }
        }
        for j in 1..r.len() {
            if r[j] < r[j - 1] {
                return Err(NuTableError::Decreasing { index: j, v: r[j] });
            }
            if j >= 2 && r[j] == r[j - 2] {
                return Err(NuTableError::Tripled { index: j, v: r[j] });
            }
        }
        Ok(NuTable { r, value })
    }

    /// The knots and values.
    pub fn knots(&self) -> (&[f64], &[f64]) {
        (&self.r, &self.value)
    }

    /// The value at `r`.
    pub fn at(&self, r: f64) -> f64 {
        let (k, v) = (&self.r, &self.value);
        // The first knot at or after r: at a doubled knot, the first (left) one.
        let j = k.partition_point(|&x| x < r);
        if j == 0 {
            v[0]
        } else if j == k.len() {
            v[k.len() - 1]
        } else if k[j] == r {
            v[j]
        } else {
            // k[j - 1] < r < k[j].
            v[j - 1] + (v[j] - v[j - 1]) * ((r - k[j - 1]) / (k[j] - k[j - 1]))
        }
    }

    /// An enclosure of the values over `[lo, hi]`: the hull of the values at both ends and at
    /// every knot inside (a linear piece takes its extremes at its ends), widened by the
    /// rounding of the interpolation (a few units in the last place of the largest value).
    pub fn range(&self, lo: f64, hi: f64) -> Interval {
        if lo.is_nan() || hi.is_nan() || lo > hi {
            return Interval::new(f64::NEG_INFINITY, f64::INFINITY);
        }
        let (a, b) = (self.at(lo), self.at(hi));
        let (mut min, mut max) = (a.min(b), a.max(b));
        let first = self.r.partition_point(|&x| x < lo);
        for j in first..self.r.len() {
            if self.r[j] > hi {
                break;
            }
            min = min.min(self.value[j]);
            max = max.max(self.value[j]);
        }
        let pad = 8.0 * f64::EPSILON * min.abs().max(max.abs()) + f64::MIN_POSITIVE;
        Interval::new(min - pad, max + pad)
    }

    /// The table as written in a scenario file.
    pub fn source(&self) -> String {
        let list = |v: &[f64]| v.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(", ");
        format!("{{ r = [{}], value = [{}] }}", list(&self.r), list(&self.value))
    }
}

impl SelfTrigger {
    /// Whether [`SelfTrigger::interval`] needs `|f_n(x_k, kappa(x_k))|`.
    pub fn needs_nominal_field(&self) -> bool {
        matches!(self, SelfTrigger::IssGronwall(_))
    }

    /// The next interval for a sample `x_k`; `scratch` holds `[r | nominal parameters]` (its
    /// first entry is overwritten); `fn_norm` is `|f_n(x_k, kappa(x_k))|` when
    /// [`SelfTrigger::needs_nominal_field`], else unused. Errors are the sampler's own (for
    /// example a `nu_i(r)` that is not positive).
    pub fn interval(&self, xk: &[f64], scratch: &mut [f64], fn_norm: f64) -> Result<f64, IntervalError> {
        let r = xk.iter().map(|v| v * v).sum::<f64>().sqrt();
        match self {
            SelfTrigger::Universal(s) => Ok(s.interval(r)),
            SelfTrigger::Lebesgue(s) => Ok(s.interval(r)),
            SelfTrigger::Homogeneous(s) => Ok(s.interval(r)),
            SelfTrigger::IssGronwall(s) => Ok(s.interval(r, fn_norm)),
            SelfTrigger::Isochronous(s) => Ok(s.interval(xk)),
            SelfTrigger::RegionTable(s) => Ok(s.interval(xk, scratch).0),
            SelfTrigger::Functional { nu, .. } => {
                scratch[0] = r;
                let v = [nu[0].eval(scratch), nu[1].eval(scratch), nu[2].eval(scratch), nu[3].eval(scratch)];
                functional_interval(v).map_err(|source| IntervalError { r, source })
            }
        }
    }
}

impl EventRule {
    /// `g(x, x_k)` as a periodic check (PETC) evaluates it, and the code `selftrig codegen`
    /// writes: the scaled forms (for `c > 1` and `delta > 1` divided by `c^2`, `delta^2`, the
    /// same sign without overflow), sums of squares in state order; `custom` gives a custom
    /// rule's `gamma(x, x_k)`.
    pub fn check_value(&self, x: &[f64], xk: &[f64], custom: impl FnOnce() -> f64) -> f64 {
        let e2: f64 = xk.iter().zip(x).map(|(a, b)| (a - b) * (a - b)).sum();
        match self {
            // |x_k - x|^2 - c^2 |x|^2.
            EventRule::Relative { c } => {
                let x2: f64 = x.iter().map(|v| v * v).sum();
                if *c > 1.0 {
                    e2 * ((1.0 / c) * (1.0 / c)) - x2
                } else {
                    e2 - c * c * x2
                }
            }
            // |x_k - x|^2 - delta^2.
            EventRule::Lebesgue { delta } if *delta > 1.0 => e2 * ((1.0 / delta) * (1.0 / delta)) - 1.0,
            EventRule::Lebesgue { delta } => e2 - delta * delta,
            EventRule::Custom { .. } => custom(),
            // z' Q z / max |Q_ij|, z = [x; x_k].
            EventRule::Quadratic(q) => q.value(x, xk),
        }
    }

    /// [`EventRule::check_value`] with a custom rule's `gamma` evaluated at
    /// `[x | x_k | nominal]` (allocates; the simulator keeps its own buffer).
    pub fn value_at(&self, x: &[f64], xk: &[f64], nominal: &[f64]) -> f64 {
        self.check_value(x, xk, || match self {
            EventRule::Custom { gamma, .. } => gamma.eval(&[x, xk, nominal].concat()),
            _ => f64::NAN,
        })
    }

    /// A one-line description.
    pub fn describe(&self) -> String {
        match self {
            EventRule::Relative { c } => format!("|x_k - x| = {c} |x|"),
            EventRule::Lebesgue { delta } => format!("|x_k - x| = {delta}"),
            EventRule::Custom { source, .. } => format!("`{source}` rises through 0"),
            EventRule::Quadratic(q) => format!("z'Qz rises through 0, {}", q.describe()),
        }
    }

    /// The rule as a periodic check states it: when it fires at a check instant (`g > 0`).
    pub fn describe_check(&self) -> String {
        match self {
            EventRule::Relative { c } => format!("|x_k - x| > {c} |x|"),
            EventRule::Lebesgue { delta } => format!("|x_k - x| > {delta}"),
            EventRule::Custom { source, .. } => format!("`{source}` > 0"),
            EventRule::Quadratic(q) => format!("z'Qz > 0, {}", q.describe()),
        }
    }
}

impl Quadratic {
    /// `z = [x; x_k], Q = [[..], ..]` (a `Q` larger than 6 x 6 by its size only).
    pub fn describe(&self) -> String {
        let d = 2 * self.n;
        if d > 6 {
            return format!("z = [x; x_k], Q of {d}x{d}");
        }
        let rows: Vec<String> = self.rows().iter().map(|r| format!("{r:?}")).collect();
        format!("z = [x; x_k], Q = [{}]", rows.join(", "))
    }
}

impl Strategy {
    /// A one-line description with the strategy's constants.
    pub fn describe(&self) -> String {
        match self {
            Strategy::Continuous => "u = kappa(x(t))".to_string(),
            Strategy::Periodic { period } => format!("period {period} s"),
            Strategy::Event(rule) => format!("event when {}", rule.describe()),
            Strategy::Petc { period, heartbeat, rule } => format!(
                "periodic event-triggered, checked every {period} s: an update at the first check where {}, at the latest after {heartbeat} periods",
                rule.describe_check()
            ),
            Strategy::Dynamic(d) => format!(
                "dynamic event-triggered (Girard 2015): eta' = -{} eta + g, eta(0) = {}, an update when eta + {} g falls through 0, g = `{}`",
                d.lambda, d.eta0, d.theta, d.source
            ),
            Strategy::ModelPrediction { rule, max_interval } => format!(
                "nominal-model prediction of the event {}{}",
                rule.describe(),
                if max_interval.is_finite() { format!(", at most {max_interval} s") } else { String::new() }
            ),
            Strategy::SelfTriggered(SelfTrigger::Universal(u)) => {
                format!("Theorem 1, nu = {:?}, h_max = {:.4} ms", u.nu(), u.h_max() * 1e3)
            }
            Strategy::SelfTriggered(SelfTrigger::Functional { source, .. }) => {
                format!("Theorems 2-3, nu(r) = [{}]", source.join(", "))
            }
            Strategy::SelfTriggered(SelfTrigger::Lebesgue(l)) => {
                format!("Proposition 1, L = {}, M1 = {}, M2 = {}, delta = {}, wbar = {}", l.l(), l.m1(), l.m2(), l.delta(), l.wbar())
            }
            Strategy::SelfTriggered(SelfTrigger::Homogeneous(h)) => {
                format!("tau_star (1 + |x_k|^2)^(-alpha/2), tau_star = {} s, alpha = {}", h.tau_star(), h.alpha())
            }
            Strategy::SelfTriggered(SelfTrigger::Isochronous(s)) => {
                let (d, dc) = s.coefficients();
                format!("isochronous lower bound of the nominal event time, p = {}, alpha = {}, d = {d:?}, d_c = {dc:e}", s.order(), s.alpha())
            }
            Strategy::SelfTriggered(SelfTrigger::RegionTable(t)) => t.describe(),
            Strategy::SelfTriggered(SelfTrigger::IssGronwall(g)) => {
                let (l, c, w) = g.constants();
                format!("ISS-Gronwall (a reconstruction of Tiberi & Johansson 2013), L = {l}, c = {c}, W = {w}")
            }
        }
    }

    /// Whether intervals are meaningful (all but `continuous`).
    pub fn is_sampled(&self) -> bool {
        !matches!(self, Strategy::Continuous)
    }
}
