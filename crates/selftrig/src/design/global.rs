//! Theorem 3's `Lhat(r)` (`selftrig design --global`) and a functional tuning of `nu(r)` that
//! meets the theorem's rule (15) on a whole grid of radii (`selftrig tune --global`).
//!
//! # `Lhat(r)`
//!
//! Theorem 3 ((15)-(16)) replaces `L` of Lemma 1 by `Lhat(r)`, the constant
//! `L = max_eta L_{f,u} L_{kappa,x}` of [`super::lipschitz`] over the ball that the state can
//! reach from `|x_k| <= r` within one interval. Within an interval the sampler keeps
//! `Lhat |x_k - x(t)| <= delta`, so `|x(t)| <= |x_k| + delta / Lhat`. On a grid
//! `0 = r_0 < r_1 < ... < r_n`, cell `i` is `(r_{i-1}, r_i]` (the first one `[0, r_1]`). For
//! `|x_k|` in cell `i`, the exact constant on the reachable ball is at least the exact constant
//! on `B_{r_{i-1}}` (balls nest), which is at least `Llow_{i-1}`, the lower estimate of
//! [`super::lipschitz::lipschitz`] on `B_{r_{i-1}}`: every value of that estimate is attained
//! at a point of `B_{r_{i-1}}` (with an input `kappa` takes there, a disturbance in its box and
//! parameters in their range), so it is a true lower bound of the exact constant, not merely an
//! estimate of it (up to the rounding of one floating-point evaluation). For the first cell,
//! `Llow_0` is the value at the origin ([`super::lipschitz::at_origin`]), which lies in every
//! ball. Hence every state the interval reaches lies in the ball of radius
//!
//! ```text
//! rho_i = r_i + delta / Llow_{i-1}
//! ```
//!
//! and `Lhat_i`, the rigorous upper bound of `L` over `B_{rho_i}` by the interval branch and
//! bound, bounds `Lhat(r)` for every `r` in the cell. `Lhat` is then the piecewise-constant
//! function `Lhat(r) = Lhat_i` on `(r_{i-1}, r_i]`. Beyond `r_n` nothing is claimed. When
//! `Llow_{i-1} = 0` (a controller with no linear part has `L = 0` at the origin) the reachable
//! ball of the cell is not bounded this way: [`GlobalError::ZeroLower`].
//!
//! # The tuning
//!
//! With `M1_i` the overshoot estimate over `B_{r_i}` ([`super::estimates`], simulated: an
//! estimate, as in `design`) and `gamma1(wbar) = M2 wbar`, rule (15) on cell `i` reads
//! `G(r) = (M1_i r + M2 wbar) Lhat_i [(1 + nu0/(nu2(r) + nu3))^(Lhat_i/nu1(r)) - 1] <= delta`.
//! The tuning takes `nu1(r) = Lhat(r)` (exponent 1), `nu0` constant, `nu2(r) = c_i r` on cell
//! `i` with `c_i = M1_i Lhat_i nu0 / delta` (times `1 + 1e-9`, a margin for rounding), and
//! `nu3 = max(M2 wbar Lhat_max nu0 / delta, nu0 / (e^(Lhat_1 h_max) - 1))`, so that
//! `h(0) <= h_max`. Then `G(r) = delta (M1_i r + M2 wbar) / ((1 + 1e-9) M1_i r + delta nu3 /
//! (Lhat_i nu0))`, at most `delta`; each cell's check is made in interval arithmetic at both
//! ends ([`cell_rule`]).
//!
//! # What it covers
//!
//! The bounds are taken over the box the plant runs in ([`super::covered_model`]: each
//! parameter's range widened to its `actual` and `[sweep]` values), and the estimates `M1_i`
//! also run seeded paths of `time_varying` parameters. Rule (15) is derived for the exact sample
//! applied at `t_k`: a `[network]` that delays, loses or quantizes packets is refused
//! ([`super::Unmodelled::GlobalNetwork`]).

use super::{estimates, DesignError};
use crate::design::lipschitz::{self, LipschitzError, LipschitzSettings};
use crate::scenario::{Problem, StrategyKind};
use selftrig_expr::Interval;
use serde::Serialize;

/// The most radii a grid may have (each costs two branch and bounds and the runs of `M1`).
pub const MAX_RADII: usize = 64;

/// Settings of [`global_lipschitz`].
#[derive(Debug, Clone, PartialEq)]
pub struct GlobalSettings {
    /// The grid `r_1 < ... < r_n` (positive, finite, increasing, at most [`MAX_RADII`]).
    pub radii: Vec<f64>,
    /// `delta` of the sampler's claim `Lhat |x_k - x| <= delta`.
    pub delta: f64,
    /// Relative tolerance of each branch and bound.
    pub tol: f64,
    /// Budget of boxes of each branch and bound.
    pub max_boxes: usize,
    /// Seed of the samples.
    pub seed: u64,
}

/// The geometric grid `r_i = r_max q^(i - n)`, `i = 1..n`, `q = (r_max / r_min)^(1/(n-1))`
/// (`r_min` default `r_max / 2^(n-1)`); `[r_max]` for `n = 1`.
pub fn geometric_grid(r_max: f64, n: usize, r_min: Option<f64>) -> Vec<f64> {
    if n <= 1 {
        return vec![r_max];
    }
    let r_min = r_min.unwrap_or(r_max / 2f64.powi((n - 1).min(1000) as i32));
    let q = (r_max / r_min).powf(1.0 / (n - 1) as f64);
    let mut v: Vec<f64> = (1..=n).map(|i| r_max * q.powi(i as i32 - n as i32)).collect();
    v[n - 1] = r_max;
    v[0] = r_min;
    v
}

/// The grid of radii as asked for (the command line's `--radii`, or `--radius-max` with
/// `--grid` and `--radius-min`; Python's `Scenario.design_global`) and the budget of the branch
/// and bounds: what `design --global` and `tune --global` take.
#[derive(Debug, Clone, PartialEq)]
pub struct GridRequest {
    /// The radii `r_1 < ... < r_n` (instead of a geometric grid).
    pub radii: Option<Vec<f64>>,
    /// The largest radius of a geometric grid.
    pub radius_max: Option<f64>,
    /// The smallest radius of a geometric grid (default `radius_max / 2^(grid - 1)`).
    pub radius_min: Option<f64>,
    /// The number of radii of a geometric grid (1 to [`MAX_RADII`]).
    pub grid: usize,
    /// Budget of boxes of each branch and bound.
    pub max_boxes: usize,
    /// Relative tolerance of each branch and bound.
    pub tol: f64,
}

impl Default for GridRequest {
    fn default() -> Self {
        GridRequest { radii: None, radius_max: None, radius_min: None, grid: 8, max_boxes: 200_000, tol: 0.05 }
    }
}

impl GridRequest {
    /// The radii asked for: the list, else the geometric grid.
    pub fn radii(&self) -> Result<Vec<f64>, GlobalError> {
        let conflict = |what: &str| Err(GlobalError::GridRequest(what.to_string()));
        match (&self.radii, self.radius_max) {
            (Some(_), Some(_)) => conflict("give either the radii or radius_max (with grid and radius_min), not both"),
            (Some(_), None) if self.radius_min.is_some() => conflict("radius_min is the smallest radius of a geometric grid: it needs radius_max, not radii"),
            (Some(r), None) => Ok(r.clone()),
            (None, Some(_)) if self.grid == 0 || self.grid > MAX_RADII => conflict(&format!("grid must be 1 to {MAX_RADII} radii, got {}", self.grid)),
            (None, Some(r_max)) => Ok(geometric_grid(r_max, self.grid, self.radius_min)),
            (None, None) => Err(GlobalError::NoGrid),
        }
    }

    /// The settings of [`global_lipschitz`]: these radii, `delta` as given or else the robust
    /// strategy's (the one named `strategy`, else the first that has `delta`).
    pub fn settings(&self, p: &Problem, delta: Option<f64>, strategy: Option<&str>, seed: u64) -> Result<GlobalSettings, GlobalError> {
        let radii = self.radii()?;
        let named = |name: &str| strategy.is_none_or(|n| n == name);
        let mut robust = p.strategies.iter().filter(|s| s.kind == StrategyKind::Robust && named(&s.name));
        let delta = delta.or_else(|| robust.find_map(|s| s.constants.delta)).ok_or(GlobalError::NoDelta)?;
        Ok(GlobalSettings { radii, delta, tol: self.tol, max_boxes: self.max_boxes, seed })
    }
}

/// `selftrig design --global`: `Lhat(r)` on the grid asked for, with `delta` as given or else
/// the first robust strategy's.
pub fn design_global(p: &Problem, grid: &GridRequest, delta: Option<f64>, seed: u64) -> Result<GlobalLipschitz, GlobalError> {
    global_lipschitz(p, &grid.settings(p, delta, None, seed)?)
}

/// Why [`global_lipschitz`] or [`tune_global`] could not run.
#[derive(Debug, Clone, thiserror::Error)]
pub enum GlobalError {
    /// The grid is empty, too long, or not positive, finite and increasing.
    #[error("the radii must be 1 to {max} positive finite increasing numbers, got {radii:?}")]
    Grid {
        /// The radii given.
        radii: Vec<f64>,
        /// [`MAX_RADII`].
        max: usize,
    },
    /// The grid asked for is contradictory or too long.
    #[error("{0}")]
    GridRequest(String),
    /// No grid given (the command line's `--radii` or `--radius-max`).
    #[error("--global needs a grid of radii: --radii R1,R2,.. or --radius-max R (with --grid N)")]
    NoGrid,
    /// No `delta` given, and no robust strategy has one.
    #[error("--global needs --delta: no robust strategy of the file gives `delta`")]
    NoDelta,
    /// `delta` is not positive and finite.
    #[error("delta must be a positive finite number, got {0}")]
    Delta(f64),
    /// The lower estimate that bounds the reachable ball of a cell is zero.
    #[error("cell {cell} (|x_k| <= {r}): the lower estimate of L on the inner ball is {lower}, so the ball reachable within one interval is not bounded; start the grid further out")]
    ZeroLower {
        /// 1-based index of the cell.
        cell: usize,
        /// Its outer radius.
        r: f64,
        /// The lower estimate.
        lower: f64,
    },
    /// A branch and bound failed on a radius (`key`: the scenario key of the expression the
    /// error names, when it names one).
    #[error("{}radius {r} (ball searched |x| <= {rho}): {source}", super::features::key_prefix(key))]
    Radius {
        /// The radius of the grid.
        r: f64,
        /// The ball searched: `r`, or the ball reachable from it.
        rho: f64,
        /// The expression's key.
        key: Option<String>,
        /// Why.
        source: LipschitzError,
    },
    /// The constant at the origin could not be evaluated (`key` as for [`Self::Radius`]).
    #[error("{}L at the origin: {source}", super::features::key_prefix(key))]
    Origin {
        /// The expression's key.
        key: Option<String>,
        /// Why.
        source: LipschitzError,
    },
    /// A design constant (`M1`, `M2`, `h_max`, `nu0`) of the tuning is not usable.
    #[error(transparent)]
    Design(#[from] DesignError),
    /// A cell's rule check failed (it should not with the tuning's choice: a bug or overflow).
    #[error("cell {cell} ({lo} < r <= {hi}): the rule (15) is {value} > delta = {delta}")]
    Rule {
        /// 1-based cell.
        cell: usize,
        /// Inner radius.
        lo: f64,
        /// Outer radius.
        hi: f64,
        /// Rigorous upper bound of the rule's left-hand side at the worse end.
        value: f64,
        /// `delta`.
        delta: f64,
    },
}

/// One cell `(r_{i-1}, r_i]` of the grid.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Cell {
    /// Outer radius `r_i`.
    pub r: f64,
    /// Radius of the reachable ball `rho_i = r_i + delta / Llow_{i-1}`.
    pub rho: f64,
    /// `Llow_{i-1}` (the origin's value for the first cell).
    pub l_inner: f64,
    /// The sampled lower estimate of `L` over `B_{r_i}`.
    pub l_sampled: f64,
    /// The sampled lower estimate of `L` over `B_{rho_i}`.
    pub l_lower: f64,
    /// `Lhat_i`: the rigorous upper bound of `L` over `B_{rho_i}`.
    pub l_upper: f64,
    /// Boxes of the branch and bounds over `B_{rho_i}`.
    pub boxes: usize,
    /// Whether that search reached its tolerance (else the budget ran out: still a bound).
    pub converged: bool,
}

/// The result of [`global_lipschitz`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GlobalLipschitz {
    /// `delta`.
    pub delta: f64,
    /// `L` at the origin (a lower estimate valid for every ball).
    pub l_origin: f64,
    /// The cells, in increasing radius.
    pub cells: Vec<Cell>,
}

impl GlobalLipschitz {
    /// `Lhat(r)`: the bound of the cell holding `r`, `None` beyond the last radius.
    pub fn lhat(&self, r: f64) -> Option<f64> {
        self.cells.iter().find(|c| r <= c.r).map(|c| c.l_upper)
    }
}

fn check_grid(radii: &[f64]) -> Result<(), GlobalError> {
    let ok = !radii.is_empty() && radii.len() <= MAX_RADII && radii.iter().all(|r| r.is_finite() && *r > 0.0) && radii.windows(2).all(|w| w[0] < w[1]);
    if ok {
        Ok(())
    } else {
        Err(GlobalError::Grid { radii: radii.to_vec(), max: MAX_RADII })
    }
}

/// `Lhat(r)` on the grid of `s`: see the [module documentation](self).
pub fn global_lipschitz(problem: &Problem, s: &GlobalSettings) -> Result<GlobalLipschitz, GlobalError> {
    check_grid(&s.radii)?;
    if !(s.delta.is_finite() && s.delta > 0.0) {
        return Err(GlobalError::Delta(s.delta));
    }
    super::network::check_global(problem)?;
    let covered = super::covered_model(problem);
    let model = &covered;
    let bounds = lipschitz::disturbance_bounds(&problem.disturbances);
    let settings = |radius: f64| LipschitzSettings { radius, tol: s.tol, max_boxes: s.max_boxes, samples: 4_000, seed: s.seed };
    let key = |e: &LipschitzError| super::features::expression_key(model, e);
    let l_origin = lipschitz::at_origin(model).map_err(|source| GlobalError::Origin { key: key(&source), source })?;
    let mut inner = l_origin;
    let mut cells = Vec::with_capacity(s.radii.len());
    for (i, &r) in s.radii.iter().enumerate() {
        let fail = |rho: f64| move |source| GlobalError::Radius { r, rho, key: key(&source), source };
        // The cell's own ball first: a model its checks refuse is refused before its reach.
        let at_r = lipschitz::lipschitz(model, &bounds, &settings(r)).map_err(fail(r))?;
        if inner.is_nan() || inner <= 0.0 {
            return Err(GlobalError::ZeroLower { cell: i + 1, r, lower: inner });
        }
        // Rounded up: the reachable ball may only grow.
        let rho = (Interval::point(r) + Interval::point(s.delta) / Interval::point(inner)).hi;
        let at_rho = lipschitz::lipschitz(model, &bounds, &settings(rho)).map_err(fail(rho))?;
        cells.push(Cell {
            r,
            rho,
            l_inner: inner,
            l_sampled: at_r.l.lower,
            l_lower: at_rho.l.lower,
            l_upper: at_rho.l.upper,
            boxes: at_rho.l.boxes + at_rho.u_boxes,
            converged: at_rho.l.converged,
        });
        // The next cell's inner ball is B_{r_i}: its lower estimate (never below the origin's).
        inner = at_r.l.lower.max(l_origin);
    }
    Ok(GlobalLipschitz { delta: s.delta, l_origin, cells })
}

/// A request of [`tune_global`].
#[derive(Debug, Clone, PartialEq)]
pub struct GlobalTuneRequest {
    /// The grid, `delta` and the search settings.
    pub settings: GlobalSettings,
    /// `h(0)` at most this \[s\].
    pub h_max: f64,
    /// `nu0` (default `0.15 delta`).
    pub nu0: Option<f64>,
}

/// One cell of the tuning.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TunedCell {
    /// Inner radius `r_{i-1}`.
    pub r_lo: f64,
    /// Outer radius `r_i`.
    pub r_hi: f64,
    /// `Lhat_i` (= `nu1` on the cell).
    #[serde(rename = "Lhat")]
    pub lhat: f64,
    /// `M1_i` (estimate over `B_{r_i}`).
    #[serde(rename = "M1")]
    pub m1: f64,
    /// `nu2(r) = c_i r` on the cell.
    pub nu2_slope: f64,
    /// Rigorous upper bound of the rule's left-hand side at the two ends.
    pub rule: [f64; 2],
}

/// The result of [`tune_global`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GlobalTune {
    /// `Lhat` on the grid.
    pub lipschitz: GlobalLipschitz,
    /// `M2` used (0 without disturbance).
    #[serde(rename = "M2")]
    pub m2: f64,
    /// `wbar`.
    pub wbar: f64,
    /// `nu0`.
    pub nu0: f64,
    /// `nu3`.
    pub nu3: f64,
    /// The cells.
    pub cells: Vec<TunedCell>,
    /// The four `nu` entries as TOML (strings and tables).
    pub nu_toml: [String; 4],
}

/// Rule (15) on a cell, a rigorous upper bound at `r` (interval arithmetic):
/// `(M1 r + M2 wbar) Lhat [(1 + nu0/(c r + nu3))^(Lhat/nu1) - 1]` with `nu1 = Lhat`.
///
/// On a cell every quantity but `r` is constant and `nu1 = Lhat` makes the exponent 1, so the
/// expression is `Lhat nu0 (M1 r + M2 wbar) / (c r + nu3)`, a ratio of two affine functions of
/// `r` with a positive denominator: monotone in `r`, so its largest value on the cell is at
/// one of the two ends, where it is checked.
pub fn cell_rule(m1: f64, m2wbar: f64, lhat: f64, nu0: f64, c: f64, nu3: f64, r: f64) -> f64 {
    let p = Interval::point;
    let bracket = (p(1.0) + p(nu0) / (p(c) * p(r) + p(nu3))).pow(p(lhat) / p(lhat)) - p(1.0);
    ((p(m1) * p(r) + p(m2wbar)) * p(lhat) * bracket).hi
}

/// Functional `nu(r)` meeting rule (15) on every cell of the grid: see the
/// [module documentation](self).
pub fn tune_global(problem: &Problem, req: &GlobalTuneRequest) -> Result<GlobalTune, GlobalError> {
    let delta = req.settings.delta;
    if !(req.h_max.is_finite() && req.h_max > 0.0) {
        return Err(DesignError::HMax { h_max: req.h_max }.into());
    }
    let nu0 = req.nu0.unwrap_or(0.15 * delta);
    if !(nu0.is_finite() && nu0 > 0.0) {
        return Err(DesignError::Given { name: "nu0", value: nu0, need: "a positive finite number" }.into());
    }
    let lip = global_lipschitz(problem, &req.settings)?;
    let wbar = problem.disturbances.wbar();
    let mut m1s = Vec::with_capacity(lip.cells.len());
    let mut m2 = 0.0f64;
    for c in &lip.cells {
        let (o, g) = estimates(problem, c.r, req.settings.seed);
        let m1 = o.estimate().map_err(|instability| DesignError::UnstableLoop { name: super::ConstantName::M1, radius: c.r, instability })?;
        if let Some(g) = g {
            let v = g.estimate().map_err(|instability| DesignError::UnstableLoop { name: super::ConstantName::M2, radius: c.r, instability })?;
            m2 = m2.max(v);
        }
        m1s.push(m1);
    }
    let lmax = lip.cells.iter().map(|c| c.l_upper).fold(0.0, f64::max);
    let l1 = lip.cells[0].l_upper;
    let nu3 = (m2 * wbar * lmax * nu0 / delta).max(nu0 / (l1 * req.h_max).exp_m1());
    if !(nu3.is_finite() && nu3 > 0.0) {
        return Err(DesignError::Overflow { l: l1, m1: m1s[0], m2, h_max: req.h_max }.into());
    }
    let mut cells = Vec::with_capacity(lip.cells.len());
    let mut lo = 0.0;
    for (i, (c, &m1)) in lip.cells.iter().zip(&m1s).enumerate() {
        let slope = m1 * c.l_upper * nu0 / delta * (1.0 + 1e-9);
        let rule = [lo, c.r].map(|r| cell_rule(m1, m2 * wbar, c.l_upper, nu0, slope, nu3, r));
        let worst = rule[0].max(rule[1]);
        if worst.is_nan() || worst > delta {
            return Err(GlobalError::Rule { cell: i + 1, lo, hi: c.r, value: worst, delta });
        }
        cells.push(TunedCell { r_lo: lo, r_hi: c.r, lhat: c.l_upper, m1, nu2_slope: slope, rule });
        lo = c.r;
    }
    let nu_toml = nu_tables(&cells, nu0, nu3);
    Ok(GlobalTune { lipschitz: lip, m2, wbar, nu0, nu3, cells, nu_toml })
}

/// A list of numbers as TOML (shortest round-trip form).
fn toml_list(v: &[f64]) -> String {
    format!("[{}]", v.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(", "))
}

/// The four `nu` entries: `nu0`, `nu3` constant expressions; `nu1` the step `Lhat` and `nu2`
/// the cell-wise linear `c_i r`, both as tables with doubled knots at the inner radii (a jump,
/// the left value at the knot itself).
fn nu_tables(cells: &[TunedCell], nu0: f64, nu3: f64) -> [String; 4] {
    let (mut k1, mut v1, mut k2, mut v2) = (Vec::new(), Vec::new(), vec![0.0], vec![0.0]);
    for (i, c) in cells.iter().enumerate() {
        if i > 0 {
            k1.push(c.r_lo);
            v1.push(c.lhat);
        }
        k1.push(c.r_hi);
        v1.push(c.lhat);
        if i > 0 {
            k2.push(c.r_lo);
            v2.push(c.nu2_slope * c.r_lo);
        }
        k2.push(c.r_hi);
        v2.push(c.nu2_slope * c.r_hi);
    }
    [
        format!("\"{nu0:?}\""),
        format!("{{ r = {}, value = {} }}", toml_list(&k1), toml_list(&v1)),
        format!("{{ r = {}, value = {} }}", toml_list(&k2), toml_list(&v2)),
        format!("\"{nu3:?}\""),
    ]
}

/// `tune --global`: the grid of `grid`, `delta` (given, or the robust strategy `strategy`'s,
/// else the first's), Theorem 3's rule (15) tuned for `h_max` (and `nu0`).
pub fn tune_global_flow(
    problem: &Problem,
    grid: &GridRequest,
    delta: f64,
    h_max: f64,
    nu0: Option<f64>,
    strategy: Option<&str>,
) -> Result<GlobalTune, GlobalError> {
    let settings = grid.settings(problem, Some(delta), strategy, 1)?;
    tune_global(problem, &GlobalTuneRequest { settings, h_max, nu0 })
}

/// The name of the `[[strategy]]` block `tune --global` prints when none is given.
pub const TUNED_NAME: &str = "robust global (tuned)";

impl GlobalTune {
    /// The document of `tune --global --format json`: the tuning and its strategy block.
    pub fn document(&self, name: &str) -> serde_json::Value {
        serde_json::json!({ "tuning": self, "strategy_block": self.strategy_block(name) })
    }

    /// The text report of `tune --global`: the cells, the rule (15) at their ends, the block.
    pub fn text(&self, name: &str) -> String {
        let mut o = format!(
            "Theorem 3 tuning: nu1(r) = Lhat(r), nu0 = {:?}, nu2(r) = c_i r on each cell, nu3 = {:?}; M1 per cell and M2 = {} are simulation estimates, wbar = {}\n",
            self.nu0, self.nu3, self.m2, self.wbar
        );
        o += &format!("{:>12} {:>12} {:>12} {:>10} {:>12} {:>24}\n", "r from", "r to", "Lhat", "M1", "c_i", "rule (15) at ends");
        for c in &self.cells {
            o += &format!("{:>12.6} {:>12.6} {:>12.6} {:>10.4} {:>12.6} {:>11.6} {:>11.6}\n", c.r_lo, c.r_hi, c.lhat, c.m1, c.nu2_slope, c.rule[0], c.rule[1]);
        }
        let last = self.cells.last().map_or(0.0, |c| c.r_hi);
        o += &format!(
            "rule (15) <= delta = {} on every cell (checked in interval arithmetic at both ends; monotone on a cell); beyond |x_k| = {last}: no guarantee\n",
            self.lipschitz.delta
        );
        o + &format!("\n{}\n", self.strategy_block(name))
    }

    /// The `[[strategy]]` table of the tuned sampler (`delta` for the record; no `L` key: the
    /// claim `Lhat(|x_k|) |x_k - x| <= delta` depends on `r`).
    pub fn strategy_block(&self, name: &str) -> String {
        format!(
            "[[strategy]]\nname = \"{name}\"\nkind = \"robust\"\nnu = [\n  {},\n  {},\n  {},\n  {},\n]\ndelta = {:?}\n",
            self.nu_toml[0], self.nu_toml[1], self.nu_toml[2], self.nu_toml[3], self.lipschitz.delta
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn radii(radii: Option<Vec<f64>>, radius_max: Option<f64>, radius_min: Option<f64>, grid: usize) -> Result<Vec<f64>, GlobalError> {
        GridRequest { radii, radius_max, radius_min, grid, ..GridRequest::default() }.radii()
    }

    #[test]
    fn a_grid_request_gives_its_radii_or_says_what_is_wrong() {
        assert_eq!(radii(Some(vec![1.0, 3.0]), None, None, 8).unwrap(), [1.0, 3.0]);
        assert_eq!(radii(None, Some(4.0), None, 3).unwrap(), geometric_grid(4.0, 3, None));
        assert_eq!(radii(None, Some(4.0), Some(0.5), 2).unwrap(), [0.5, 4.0]);
        assert!(matches!(radii(None, None, None, 8), Err(GlobalError::NoGrid)));
        for (r, max, min, grid, what) in [
            (Some(vec![1.0]), Some(2.0), None, 8, "not both"),
            (Some(vec![1.0]), None, Some(0.5), 8, "needs radius_max"),
            (None, Some(2.0), None, 0, "grid must be 1 to 64 radii, got 0"),
            (None, Some(2.0), None, MAX_RADII + 1, "got 65"),
        ] {
            let e = radii(r, max, min, grid).unwrap_err().to_string();
            assert!(e.contains(what), "{e}");
        }
    }
}
