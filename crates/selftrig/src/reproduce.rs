//! The paper's Section 6 rebuilt from nothing: the rigid body with `eta` nominal 1, actual 8,
//! range `[1, 8.2]`, 25 initial conditions on the unit sphere, `T = 15` s, unit weights;
//! Table 1 (`w = 0`) and Table 2 (`w = 0.6` on `x2dot` for `t` in `[7.4, 8.92)`), and the
//! data of Figures 1–6.
//!
//! The comparison samplers' constants are computed by written rules, not fitted to the
//! paper's numbers (see [`Baselines`]).

use std::sync::Arc;

use crate::batch::{run_all, BatchError, BatchOptions, Progress, StrategyRuns};
use crate::certify::timing::{timing, TimingOptions};
use crate::certify::Claim;
use crate::design::{cause, homogeneity_alpha, iss_constants, overshoot, range_corners, tau_star, Cause, IssConstants, Overshoot, TauStar, TauStarError};
use crate::examples::example;
use crate::report::summarize;
use crate::scenario::{from_str, NamedStrategy, Problem, ScenarioError, StrategyConstants, StrategyKind};
use crate::sim::{Simulator, TrajectoryRecorder};
use crate::strategy::region::{RegionTable, RegionTrigger};
use crate::strategy::{EventRule, SelfTrigger, Strategy};

/// The relative threshold of the paper's event rule, `0.79 sigma` with `sigma = 0.1`.
pub const C_EVENT: f64 = 0.079;
/// The design region of the paper: the ball of radius 5.
pub const DESIGN_RADIUS: f64 = 5.0;
/// The paper's robust sampler for Table 1: `(0.15 delta, L, 10, 1e-6)`, `delta = 2.8`.
pub const NU_TABLE1: [f64; 4] = [0.15 * 2.8, 61.1945, 10.0, 1e-6];
/// The paper's robust sampler for Table 2: `(0.05 delta, L, 3.3, 7.86)`.
pub const NU_TABLE2: [f64; 4] = [0.05 * 2.8, 61.1945, 3.3, 7.86];
/// Order `p` of the isochronous bound (3: within a few percent of the exact nominal event
/// time on average for the rigid body, at a few microseconds per interval).
pub const ISO_ORDER: usize = 3;
/// Index of the initial condition shown in the figures.
pub const FIGURE_RUN: usize = 0;
/// `delta` of the paper's robustness claim `L |x_k - x| <= delta` (Table 1).
pub const DELTA: f64 = 2.8;
/// The name of Table 1's extra column: the `region-table` sampler of `certify --timing`.
pub const CERTIFIED: &str = "certified table";
/// The file of its table, beside `table1.toml`.
pub const CERTIFIED_FILE: &str = "table1-timing.json";
/// Bisections of each orthant for the certified table (2,728 boxes on the region of radius
/// about 1.45).
pub const CERTIFIED_DEPTH: u32 = 9;

/// The paper's values: `(column, J_avg, Avg. time \[ms\])` for Tables 1 and 2.
pub const PAPER_TABLE1: [(&str, f64, Option<f64>); 6] = [
    ("continuous", 3.3921, None),
    ("event-triggered", 3.6959, Some(155.7)),
    ("AT2012 nominal prediction", 4.3298, Some(182.5)),
    ("AT2010 homogeneous", 3.4107, Some(2.500)),
    ("TJ2013 ISS-Gronwall", 3.400, Some(0.7803)),
    ("proposed (robust)", 3.4101, Some(10.8)),
];
/// See [`PAPER_TABLE1`].
pub const PAPER_TABLE2: [(&str, f64, Option<f64>); 6] = [
    ("continuous", 3.9212, None),
    ("event-triggered", 4.2582, Some(77.1)),
    ("AT2012 nominal prediction", 5.4024, Some(93.4)),
    ("AT2010 homogeneous", 3.9523, Some(2.500)),
    ("TJ2013 ISS-Gronwall", 3.9411, Some(0.7803)),
    ("proposed (robust)", 3.9364, Some(0.2678)),
];

/// The constants of the comparison samplers, with the rules that produced them.
#[derive(Debug, Clone)]
pub struct Baselines {
    /// Homogeneity degree of the closed loop (from the polynomial degrees).
    pub alpha: f64,
    /// `tau_star`: the largest value for which the homogeneous sampler never fires later than
    /// the nominal event rule, over states of the unit sphere of the homogenised space inside
    /// the design ball.
    pub tau_star: TauStar,
    /// Simulated overshoot of the continuous loop from the 25 initial conditions at the
    /// corners of the `eta` range: the operating region of the ISS-Gronwall constants is the
    /// ball of radius `M1 max |x0|`.
    pub overshoot: Overshoot,
    /// Radius of that operating region.
    pub region: f64,
    /// `L`, `W` of the ISS-Gronwall sampler, Table 1 (no disturbance).
    pub iss1: IssConstants,
    /// `L`, `W` of the ISS-Gronwall sampler, Table 2 (with the disturbance bound).
    pub iss2: IssConstants,
}

impl Baselines {
    /// The rules and values, as Markdown lines.
    pub fn describe(&self) -> String {
        format!(
            "- event rule: `|x_k - x| = c |x|`, `c = 0.79 sigma = {C_EVENT}` (`sigma = 0.1`), for the event-triggered loop and every self-triggered implementation of it\n\
             - isochronous (Anta & Tabuada 2012, as refined by Delimpaltadakis & Mazo): the same rule on the nominal model, order `p = {ISO_ORDER}`, coefficients found by a linear program (see the strategy description)\n\
             - homogeneous (Anta & Tabuada 2010): `alpha = {}` (the closed loop with held input has degree `alpha + 1 = {}` in the states); \
             `tau_star = {:.6} s`, the largest value for which `tau_star (1 + |x_k|^2)^(-alpha/2)` never exceeds the nominal event time, \
             over {} equally spaced states of the unit sphere of the homogenised space with `|x_k| <= {DESIGN_RADIUS}` (minimum at `x_k = {:?}`)\n\
             - ISS-Gronwall (a reconstruction of Tiberi & Johansson 2013): `c = {C_EVENT}`; over the operating region, the ball of radius \
             `M1 max |x0| = {:.4}` where `M1 = {:.4}` is the simulated overshoot `sup |x(t)|/|x0|` of the continuous loop ({} runs: the 25 initial conditions at the corners of the `eta` range), \
             `L` = the largest `|df_n/dx|` (input held, nominal `eta`) and `W` = the largest `|f(eta, x, u, w) - f_n(x, u)|` over the range of `eta` and the disturbance bound \
             (model error plus disturbance); sampled estimates over {} states: Table 1 `L = {:.4}`, `W = {:.4}`; Table 2 `L = {:.4}`, `W = {:.4}`\n\
             - proposed (robust): the paper's `nu`, Table 1 `{:?}`, Table 2 `{:?}`\n",
            self.alpha,
            self.alpha + 1.0,
            self.tau_star.value,
            self.tau_star.points,
            self.tau_star.at.iter().map(|v| (v * 1e4).round() / 1e4).collect::<Vec<_>>(),
            self.region,
            self.overshoot.m1,
            self.overshoot.runs,
            self.iss1.samples,
            self.iss1.l,
            self.iss1.w,
            self.iss2.l,
            self.iss2.w,
            NU_TABLE1,
            NU_TABLE2,
        )
    }
}

/// One column of a reproduced table.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// Strategy name.
    pub name: String,
    /// Its kind.
    pub kind: StrategyKind,
    /// Mean cost over the 25 runs.
    pub j_avg: f64,
    /// `J_avg / J_continuous`.
    pub j_ratio: f64,
    /// Mean interval \[s\] (`None` for continuous).
    pub mean_interval: Option<f64>,
    /// Smallest interval \[s\].
    pub min_interval: Option<f64>,
    /// Largest interval \[s\].
    pub max_interval: Option<f64>,
    /// Runs that ended `ok`, of 25.
    pub ok: usize,
    /// Runs.
    pub runs: usize,
    /// The paper's `J_avg` and `Avg. time \[ms\]`, when it has this column.
    pub paper: Option<(f64, Option<f64>)>,
}

/// A reproduced table.
#[derive(Debug, Clone)]
pub struct Table {
    /// "Table 1 (w = 0)".
    pub title: String,
    /// Columns in the paper's order.
    pub columns: Vec<Column>,
    /// The scenario it was run from (TOML), for the record.
    pub scenario: String,
}

impl Table {
    fn from_runs(title: &str, scenario: String, results: &[StrategyRuns], paper: &[(&str, f64, Option<f64>)]) -> Table {
        let j_cont = results.iter().find(|r| r.kind == StrategyKind::Continuous).and_then(|r| summarize(r).cost_mean).unwrap_or(f64::NAN);
        let columns = results
            .iter()
            .map(|r| {
                let s = summarize(r);
                // The mean over the `ok` runs (NaN when none ended `ok`).
                let j_avg = s.cost_mean.unwrap_or(f64::NAN);
                Column {
                    name: s.name.clone(),
                    kind: r.kind,
                    j_avg,
                    j_ratio: j_avg / j_cont,
                    mean_interval: s.mean_interval,
                    min_interval: s.min_interval,
                    max_interval: s.max_interval,
                    ok: s.ok,
                    runs: s.runs,
                    paper: paper.iter().find(|p| p.0 == s.name).map(|p| (p.1, p.2)),
                }
            })
            .collect();
        Table { title: title.to_string(), columns, scenario }
    }

    /// A column by name.
    pub fn column(&self, name: &str) -> Option<&Column> {
        self.columns.iter().find(|c| c.name == name)
    }

    fn rows(&self) -> Vec<(String, Vec<String>)> {
        let ms = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{:.4}", x * 1e3));
        let paper_j = |c: &Column| c.paper.map_or("-".to_string(), |p| format!("{:.4}", p.0));
        let paper_t = |c: &Column| c.paper.and_then(|p| p.1).map_or("-".to_string(), |t| format!("{t}"));
        let paper_ratio = |c: &Column| {
            let cont = self.columns.iter().find(|k| k.kind == StrategyKind::Continuous).and_then(|k| k.paper);
            match (c.paper, cont) {
                (Some(p), Some(q)) => format!("{:.4}", p.0 / q.0),
                _ => "-".to_string(),
            }
        };
        let f = |g: &dyn Fn(&Column) -> String| self.columns.iter().map(g).collect::<Vec<_>>();
        vec![
            ("J_avg".into(), f(&|c| format!("{:.4}", c.j_avg))),
            ("J_avg (paper)".into(), f(&paper_j)),
            ("J_avg / J_continuous".into(), f(&|c| format!("{:.4}", c.j_ratio))),
            ("J_avg / J_continuous (paper)".into(), f(&paper_ratio)),
            ("Avg. time [ms]".into(), f(&|c| ms(c.mean_interval))),
            ("Avg. time [ms] (paper)".into(), f(&paper_t)),
            ("min interval [ms]".into(), f(&|c| ms(c.min_interval))),
            ("max interval [ms]".into(), f(&|c| ms(c.max_interval))),
            ("runs ok".into(), f(&|c| format!("{}/{}", c.ok, c.runs))),
        ]
    }

    /// Aligned text for the terminal.
    pub fn text(&self) -> String {
        let rows = self.rows();
        let head: Vec<String> = self.columns.iter().map(|c| c.name.clone()).collect();
        let w0 = rows.iter().map(|r| r.0.len()).max().unwrap_or(0);
        let widths: Vec<usize> = (0..head.len()).map(|i| rows.iter().map(|r| r.1[i].len()).chain([head[i].len()]).max().unwrap_or(0)).collect();
        let mut out = format!("{}\n{:w0$}", self.title, "");
        for (h, w) in head.iter().zip(&widths) {
            out += &format!("  {h:>w$}");
        }
        out.push('\n');
        for (label, cells) in rows {
            out += &format!("{label:w0$}");
            for (c, w) in cells.iter().zip(&widths) {
                out += &format!("  {c:>w$}");
            }
            out.push('\n');
        }
        out
    }

    /// Markdown (a pipe table, see [`crate::report::markdown::table`]).
    pub fn markdown(&self) -> String {
        let head: Vec<String> = self.columns.iter().map(|c| c.name.clone()).collect();
        crate::report::markdown::table(&self.title, &head, &self.rows())
    }

    /// CSV, one row per strategy (intervals in seconds), quoted by RFC 4180 ([`crate::report::csv::write_records`]).
    pub fn csv(&self) -> String {
        use crate::report::csv::{sci, sci_opt, write_records};
        let header = [
            "strategy",
            "kind",
            "J_avg",
            "J_ratio",
            "mean_interval_s",
            "min_interval_s",
            "max_interval_s",
            "runs_ok",
            "runs",
            "paper_J_avg",
            "paper_avg_time_ms",
        ];
        let rows = self.columns.iter().map(|c| {
            vec![
                c.name.clone(),
                c.kind.to_string(),
                sci(c.j_avg),
                sci(c.j_ratio),
                sci_opt(c.mean_interval),
                sci_opt(c.min_interval),
                sci_opt(c.max_interval),
                c.ok.to_string(),
                c.runs.to_string(),
                c.paper.map_or(String::new(), |p| format!("{}", p.0)),
                c.paper.and_then(|p| p.1).map_or(String::new(), |t| format!("{t}")),
            ]
        });
        write_records(std::iter::once(header.map(String::from).to_vec()).chain(rows))
    }
}

/// Trajectories of one strategy for one initial condition, for a figure.
#[derive(Debug, Clone)]
pub struct Trace {
    /// Strategy name.
    pub name: String,
    /// Samples and states.
    pub data: TrajectoryRecorder,
}

/// Everything `selftrig reproduce` writes.
#[derive(Debug, Clone)]
pub struct Reproduction {
    /// Constants of the comparison samplers and their rules.
    pub baselines: Baselines,
    /// Table 1 (`w = 0`).
    pub table1: Table,
    /// Table 2 (`w = 0.6`).
    pub table2: Table,
    /// Figures 1 and 2: continuous, event-triggered and nominal self-triggered control with
    /// `eta = 1` and with `eta = 8`.
    pub motivating: [Vec<Trace>; 2],
    /// Figures 3 and 4: every strategy, `w = 0`.
    pub traces_w0: Vec<Trace>,
    /// Figures 5 and 6: every strategy, `w = 0.6`.
    pub traces_w06: Vec<Trace>,
    /// The initial condition of the figures.
    pub figure_x0: Vec<f64>,
    /// Table 1's certified table and what it achieved.
    pub certified: Certified,
}

/// The `region-table` column of Table 1: a `certify --timing` table of the rule
/// `|x_k - x| <= delta / L` (Lebesgue, the claim of the proposed sampler) on the region the loop
/// visits from the unit sphere (radius [`Baselines::region`]), every `eta` in its range; outside
/// it, the proposed sampler's formula.
#[derive(Debug, Clone)]
pub struct Certified {
    /// The table.
    pub table: RegionTable,
    /// Radius of the region it covers.
    pub radius: f64,
    /// Updates of the proposed sampler over Table 1's runs divided by the table's.
    pub factor: f64,
    /// The largest `L |x_k - x| / delta` at any instant of the table's 25 runs (at most 1 keeps
    /// the claim).
    pub max_ratio: f64,
    /// Updates that fell back to the formula (no box held `x_k`).
    pub fallback_updates: u64,
}

impl Certified {
    /// One paragraph of Markdown.
    pub fn describe(&self) -> String {
        format!(
            "- certified table (region-table): `certify --timing` of the rule `{}` on the ball of radius {:.4} ({} boxes, every eta in [1, 8.2]), \
             the proposed sampler's formula outside it; over Table 1's runs: {:.2} times fewer updates than the proposed sampler, \
             largest L |x_k - x| / delta = {:.4} (the claim holds when <= 1), {} updates fell back\n",
            self.table.rule,
            self.radius,
            self.table.regions.len(),
            self.factor,
            self.max_ratio,
            self.fallback_updates
        )
    }
}

impl Reproduction {
    /// `(file name, contents)` of the text files of `selftrig reproduce`: both tables as
    /// Markdown and CSV, the two scenarios that were run, and the comparison samplers'
    /// constants (`baselines.md`). The figures come from `selftrig_plot::figures`.
    pub fn files(&self) -> Vec<(String, Vec<u8>)> {
        let t = |name: &str, text: String| (name.to_string(), text.into_bytes());
        vec![
            t("table1.md", self.table1.markdown()),
            t("table2.md", self.table2.markdown()),
            t("table1.csv", self.table1.csv()),
            t("table2.csv", self.table2.csv()),
            t("table1.toml", self.table1.scenario.clone()),
            t("table2.toml", self.table2.scenario.clone()),
            t("baselines.md", format!("# Constants of the comparison samplers\n\n{}{}", self.baselines.describe(), self.certified.describe())),
            t(CERTIFIED_FILE, serde_json::to_string_pretty(&self.certified.table).unwrap_or_default() + "\n"),
        ]
    }
}

fn base_scenario(name: &str) -> String {
    let text = example(name).expect("built-in scenario");
    let cut = text.find("[[strategy]]").expect("strategies in the built-in scenario");
    text[..cut].to_string()
}

fn strategies(b: &Baselines, iss: &IssConstants, nu: [f64; 4]) -> String {
    format!(
        r#"[[strategy]]
name = "continuous"
kind = "continuous"

[[strategy]]
name = "event-triggered"
kind = "event"
rule = "relative"
c = {c}

[[strategy]]
name = "AT2012 nominal prediction"
kind = "model-prediction"
rule = "relative"
c = {c}

[[strategy]]
name = "AT2012 isochronous"
kind = "isochronous"
rule = "relative"
c = {c}
p = {iso_p}

[[strategy]]
name = "AT2010 homogeneous"
kind = "homogeneous"
tau_star = {tau:?}
alpha = {alpha:?}

[[strategy]]
name = "TJ2013 ISS-Gronwall"
kind = "iss-gronwall"
L = {l:?}
c = {c}
W = {w:?}

[[strategy]]
name = "proposed (robust)"
kind = "robust"
nu = {nu:?}
"#,
        c = C_EVENT,
        iso_p = ISO_ORDER,
        tau = b.tau_star.value,
        alpha = b.alpha,
        l = iss.l,
        w = iss.w,
    )
}

/// Why the reproduction could not run.
#[derive(Debug, thiserror::Error)]
pub enum ReproduceError {
    /// A generated scenario is not valid (a bug of this module).
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The homogeneity degree of the built-in model could not be found.
    #[error("{0}")]
    Alpha(Cause),
    /// `tau_star` could not be computed.
    #[error(transparent)]
    TauStar(#[from] TauStarError),
    /// The runs could not start.
    #[error(transparent)]
    Batch(#[from] BatchError),
    /// The certified table's strategy could not be made (a bug of this module).
    #[error("the certified table: {0}")]
    Certified(String),
}

fn parse(text: &str, name: &str) -> Result<Problem, ReproduceError> {
    Ok(from_str(text, name)?)
}

fn traces(p: &Problem, names: &[&str], run: usize) -> Vec<Trace> {
    let sim = p.simulator();
    p.strategies
        .iter()
        .filter(|s| names.is_empty() || names.contains(&s.name.as_str()))
        .map(|s| {
            let mut data = TrajectoryRecorder::default();
            sim.run(&s.strategy, &p.initial_conditions[run], &mut data);
            Trace { name: s.name.clone(), data }
        })
        .collect()
}

/// Run both experiments. `progress(done, total)` is called as runs finish.
pub fn reproduce(threads: Option<usize>, progress: &(dyn Fn() + Sync)) -> Result<Reproduction, ReproduceError> {
    let base1 = base_scenario("rigid-body");
    let base2 = base_scenario("rigid-body-disturbed");
    // Design quantities from the Table 1 model (nominal eta, no disturbance).
    let design = parse(&format!("{base1}[[strategy]]\nkind = \"continuous\"\n"), "rigid-body")?;
    let dist2 = parse(&format!("{base2}[[strategy]]\nkind = \"continuous\"\n"), "rigid-body-disturbed")?;
    let alpha = homogeneity_alpha(&design.model).map_err(|e| ReproduceError::Alpha(cause(e)))?;
    let nominal = design.model.nominal();
    let sim = Simulator { system: &design.model, disturbances: &design.disturbances, actual: &nominal, nominal: &nominal, settings: &design.settings };
    let tau = tau_star(&sim, &EventRule::Relative { c: C_EVENT }, alpha, DESIGN_RADIUS, 4000, design.settings.horizon)?;
    let over = overshoot(&design.model, &design.settings, &design.initial_conditions, &range_corners(&design.model));
    let r0 = design.initial_conditions.iter().map(|x| x.iter().map(|v| v * v).sum::<f64>().sqrt()).fold(0.0, f64::max);
    let region = over.m1 * r0;
    let iss1 = iss_constants(&design.model, &design.disturbances, region, 20_000, 1);
    let iss2 = iss_constants(&dist2.model, &dist2.disturbances, region, 20_000, 1);
    let baselines = Baselines { alpha, tau_star: tau, overshoot: over, region, iss1, iss2 };

    let text1 = format!("{base1}{}", strategies(&baselines, &baselines.iss1, NU_TABLE1));
    let text2 = format!("{base2}{}", strategies(&baselines, &baselines.iss2, NU_TABLE2));
    let mut p1 = parse(&text1, "table1")?;
    let p2 = parse(&text2, "table2")?;
    let pool = crate::batch::thread_pool(threads)?;
    let (column, table) = pool.install(|| certified_column(&p1, baselines.region))?;
    p1.strategies.push(column);
    let opts = BatchOptions { threads, ..BatchOptions::default() };
    let runs_done = |p: Progress| {
        if p.done.is_some() {
            progress();
        }
    };
    let r1 = run_all(&p1, &opts, &runs_done)?;
    let r2 = run_all(&p2, &opts, &runs_done)?;
    let table1 = Table::from_runs("Table 1 (w = 0)", format!("{text1}{}", certified_block()), &r1, &PAPER_TABLE1);
    let certified = certified_outcome(&r1, table, baselines.region);
    let table2 = Table::from_runs("Table 2 (w = 0.6 on x2dot for t in [7.4, 8.92) s)", text2, &r2, &PAPER_TABLE2);

    // Figures 1 and 2: the motivating example, eta = 1 and eta = 8.
    let trio = ["continuous", "event-triggered", "AT2012 nominal prediction"];
    let exact_model = parse(&text1.replace("actual = 8.0", "actual = 1.0"), "table1-eta1")?;
    let motivating = [traces(&exact_model, &trio, FIGURE_RUN), traces(&p1, &trio, FIGURE_RUN)];
    Ok(Reproduction {
        baselines,
        table1,
        table2,
        motivating,
        traces_w0: traces(&p1, &[], FIGURE_RUN),
        traces_w06: traces(&p2, &[], FIGURE_RUN),
        figure_x0: p1.initial_conditions[FIGURE_RUN].clone(),
        certified,
    })
}

/// The fallback of the certified table: the proposed sampler of Table 1, `h(r)` of (9), as
/// expression text (`ln(1 + nu0/(nu2*r + nu3))/nu1`).
fn certified_fallback() -> String {
    use selftrig_sampler::Arith;
    selftrig_sampler::formula::universal(NU_TABLE1.map(Text::constant), Text::atom("r")).text
}

/// The column's strategy block in `table1.toml` (its table is [`CERTIFIED_FILE`] beside it).
fn certified_block() -> String {
    format!("\n[[strategy]]\nname = \"{CERTIFIED}\"\nkind = \"region-table\"\ntable = \"{CERTIFIED_FILE}\"\nfallback = \"{}\"\n", certified_fallback())
}

/// The certified table on the ball of radius `radius` and its strategy (as `table1.toml`'s
/// block reads it).
fn certified_column(p: &Problem, radius: f64) -> Result<(NamedStrategy, RegionTable), ReproduceError> {
    let claim = Claim::Deviation { limit: DELTA / NU_TABLE1[1] };
    let table = timing(p, claim, &TimingOptions { depth: CERTIFIED_DEPTH, ..TimingOptions::new(radius) });
    let mut vars = vec!["r".to_string()];
    vars.extend(p.model.parameters.iter().map(|q| q.name.clone()));
    let names: Vec<&str> = vars.iter().map(String::as_str).collect();
    let source = certified_fallback();
    let fallback = selftrig_expr::compile(&source, &names).map_err(|e| ReproduceError::Certified(e.to_string()))?;
    let trigger = RegionTrigger::new(table.clone(), p.model.states.len(), fallback, source, CERTIFIED_FILE.to_string())
        .map_err(|e| ReproduceError::Certified(e.to_string()))?;
    let column = NamedStrategy {
        name: CERTIFIED.to_string(),
        kind: StrategyKind::RegionTable,
        implements: trigger.claim().cloned(),
        strategy: Strategy::SelfTriggered(SelfTrigger::RegionTable(Arc::new(trigger))),
        constants: StrategyConstants::default(),
        ultimate_bound: None,
    };
    Ok((column, table))
}

/// What the certified table achieved over Table 1's runs.
fn certified_outcome(r1: &[StrategyRuns], table: RegionTable, radius: f64) -> Certified {
    let runs = |name: &str| r1.iter().find(|r| r.name == name).map_or(&[][..], |r| &r.runs[..]);
    let updates = |name: &str| runs(name).iter().map(|x| x.updates).sum::<u64>() as f64;
    let limit = DELTA / NU_TABLE1[1];
    Certified {
        table,
        radius,
        factor: updates("proposed (robust)") / updates(CERTIFIED),
        max_ratio: runs(CERTIFIED).iter().map(|x| x.max_deviation / limit).fold(0.0, f64::max),
        fallback_updates: runs(CERTIFIED).iter().map(|x| x.fallback_updates).sum(),
    }
}

/// Number of runs [`reproduce`] reports through its progress callback.
pub const RUNS: u64 = (8 + 7) * 25;

/// A formula as expression text (the scenario files' syntax), for
/// [`selftrig_sampler::formula`]: the text with its precedence, so that an operand is put in
/// parentheses only where the expression needs them.
#[derive(Debug, Clone)]
struct Text {
    text: String,
    /// 0: a sum, 1: a product or quotient, 2: a power, 3: an atom (a number, a name, a call).
    level: u8,
}

impl Text {
    fn atom(text: &str) -> Text {
        Text { text: text.into(), level: 3 }
    }

    /// The text, in parentheses when its level is below `level`.
    fn at(&self, level: u8) -> String {
        if self.level < level {
            format!("({})", self.text)
        } else {
            self.text.clone()
        }
    }

    /// `self op rhs` at `level`, left-associative: the right operand needs a higher level.
    fn binary(self, op: &str, rhs: Text, level: u8) -> Text {
        Text { text: format!("{}{op}{}", self.at(level), rhs.at(level + 1)), level }
    }
}

impl std::ops::Add for Text {
    type Output = Text;
    fn add(self, rhs: Text) -> Text {
        self.binary(" + ", rhs, 0)
    }
}

impl std::ops::Mul for Text {
    type Output = Text;
    fn mul(self, rhs: Text) -> Text {
        self.binary("*", rhs, 1)
    }
}

impl std::ops::Div for Text {
    type Output = Text;
    fn div(self, rhs: Text) -> Text {
        self.binary("/", rhs, 1)
    }
}

impl selftrig_sampler::Arith for Text {
    /// The shortest text that reads back as `x` (negative numbers in parentheses).
    fn constant(x: f64) -> Text {
        let text = format!("{x:?}");
        if x.is_sign_negative() {
            Text::atom(&format!("({text})"))
        } else {
            Text::atom(&text)
        }
    }

    fn ln_1p(self) -> Text {
        Text::atom(&format!("ln(1 + {})", self.text))
    }

    fn div_rate(self, rate: Text) -> Text {
        self / rate
    }

    fn sqr(self) -> Text {
        Text { text: format!("{}^2", self.at(3)), level: 2 }
    }

    fn powf(self, p: Text) -> Text {
        Text { text: format!("{}^{}", self.at(3), p.at(3)), level: 2 }
    }
}

#[cfg(test)]
mod tests {
    /// The fallback's text is the one written before the formula was shared.
    #[test]
    fn certified_fallback_reads_as_before() {
        let [nu0, nu1, nu2, nu3] = super::NU_TABLE1;
        assert_eq!(super::certified_fallback(), format!("ln(1 + {nu0:?}/({nu2:?}*r + {nu3:?}))/{nu1:?}"));
    }
}
