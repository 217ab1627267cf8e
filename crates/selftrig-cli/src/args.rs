//! The command line, as clap definitions.

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// Robust self-triggered sampling of uncertain nonlinear control systems.
#[derive(Debug, Parser)]
#[command(name = "selftrig", version, about, long_about = None)]
pub struct Cli {
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// Output format of `run`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// An aligned comparison table.
    Table,
    /// One JSON document.
    Json,
}

/// Output format of `traffic`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TrafficFormat {
    /// The report as text.
    Text,
    /// One JSON document.
    Json,
    /// A Graphviz digraph of the regions and transitions.
    Dot,
    /// UPPAAL's XML: one timed automaton, a clock guard per edge.
    Uppaal,
}

/// The abstraction of `traffic`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TrafficKind {
    /// Regions of x_k by their inter-sample times (a petc strategy on a linear loop).
    Petc,
    /// Cells of |x_k| <= R with certified timing and validated transitions (an event or
    /// petc strategy with a lebesgue or relative rule, on any plant).
    Timing,
}

/// `--format`: a table (or report) on stdout, or one JSON document.
#[derive(Debug, Clone, Copy, Args)]
pub struct FormatArg {
    /// Output format on stdout.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
}

/// `--threads` and `--quiet`: the workers of a batch and its progress bar.
#[derive(Debug, Clone, Copy, Args)]
pub struct Workers {
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..))]
    pub threads: Option<u16>,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

impl Workers {
    /// The thread count the library takes.
    pub fn threads(&self) -> Option<usize> {
        self.threads.map(usize::from)
    }
}

/// `--seed`: the seed of a command's sampled estimates or searches.
#[derive(Debug, Clone, Copy, Args)]
pub struct SeedArg {
    /// Seed of the sampled estimates and searches.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// `--delay D` and `--losses M`: the network a command designs, tunes or proves for, in the
/// same shape everywhere (default: the scenario's `[network]`, else none).
#[derive(Debug, Clone, Copy, Args)]
pub struct NetworkArgs {
    /// Transmission delays up to D [s] (default: the scenario's [network] delay bound, else 0).
    #[arg(long, value_name = "D", allow_negative_numbers = true)]
    pub delay: Option<f64>,
    /// At most M consecutive lost packets (default: the scenario's [network] max_consecutive,
    /// else 0).
    #[arg(long, value_name = "M")]
    pub losses: Option<u32>,
}

impl NetworkArgs {
    /// Whether either was given.
    pub fn given(&self) -> bool {
        self.delay.is_some() || self.losses.is_some()
    }
}

/// The region of `certify` and `certify --timing`: the ball `--radius R`, or the box
/// `--lower`, `--upper` (one value per state, in the scenario's state order).
#[derive(Debug, Clone, Args)]
pub struct RegionArgs {
    /// Radius R of the region |x_k| <= R (the ball).
    #[arg(long, value_name = "R", required_unless_present = "lower", conflicts_with_all = ["lower", "upper"])]
    pub radius: Option<f64>,
    /// Instead of the ball, the box lower <= x_k <= upper: its lower corner, one value per
    /// state in the scenario's order (with --upper).
    #[arg(long, value_name = "L1,L2,..", value_delimiter = ',', allow_hyphen_values = true, requires = "upper")]
    pub lower: Option<Vec<f64>>,
    /// The box's upper corner, one value per state (with --lower).
    #[arg(long, value_name = "U1,U2,..", value_delimiter = ',', allow_hyphen_values = true, requires = "lower")]
    pub upper: Option<Vec<f64>>,
}

impl RegionArgs {
    /// The region asked for (clap has checked that it is a ball or a box).
    pub fn region(&self) -> Result<selftrig::certify::StateRegion, selftrig::certify::RegionError> {
        selftrig::certify::StateRegion::from_options(self.radius, self.lower.clone(), self.upper.clone())
    }
}

/// The options of `run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The scenario file (TOML).
    pub scenario: PathBuf,
    #[command(flatten)]
    pub output: FormatArg,
    /// Also write summary.csv, runs.csv, results.json and runs.jsonl (the runs as they end) into
    /// this directory (created and checked before the runs; every file but runs.jsonl is
    /// written at the end, all or nothing).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// With --out: replace the results of an earlier run in DIR (only the files `run` writes:
    /// summary.csv, runs.csv, results.json, runs.jsonl, trajectory-*.csv, grid-*.csv, figure-*.svg and
    /// figure-*.png); without it they are an error.
    #[arg(long, requires = "out")]
    pub force: bool,
    /// With --out, also write one CSV of sampling instants and sampled states per run
    /// (streamed to disk run by run).
    #[arg(long, requires = "out")]
    pub trajectories: bool,
    /// With --trajectories, also write one CSV per run of t, the states and the inputs on
    /// the grid t = 0, DT, 2 DT, ... up to the horizon, from the integrator's dense output.
    #[arg(long, value_name = "DT", requires = "trajectories")]
    pub dt: Option<f64>,
    /// With --out, also draw figures (SVG and PNG): for each of the first --figure-runs
    /// initial conditions, the state response of every strategy and the inter-sampling
    /// times; and a summary of every strategy's cost and mean interval.
    #[arg(long, requires = "out")]
    pub figures: bool,
    /// With --figures, how many initial conditions get figures.
    #[arg(long, value_name = "N", default_value_t = 3, requires = "figures", value_parser = figure_runs())]
    pub figure_runs: u32,
    #[command(flatten)]
    pub workers: Workers,
    /// Exit with status 1 when any run did not end `ok` (after printing and writing the
    /// results).
    #[arg(long)]
    pub strict: bool,
    /// With --out, run only the I-th of N slices of the batch (1 <= I <= N, counted from 1 as
    /// Slurm's SLURM_ARRAY_TASK_ID with --array=1-N), balanced by expected work; DIR then
    /// receives only runs.jsonl. Put the shards together with `selftrig merge`.
    #[arg(long, value_name = "I/N", requires = "out")]
    pub shard: Option<selftrig::batch::Shard>,
    /// With --out, go on from the runs already in DIR/runs.jsonl (of the same scenario,
    /// program version and shard), running only the others; start afresh when DIR has none.
    /// The final files are the same as those of an uninterrupted run.
    #[arg(long, requires = "out")]
    pub resume: bool,
}

/// The language of `codegen`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LangArg {
    /// C99: DIR/PREFIX.h and DIR/PREFIX.c.
    C,
    /// A no_std Rust crate depending on libm only: DIR/Cargo.toml and DIR/lib.rs.
    Rust,
}

/// The precision of `codegen`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PrecisionArg {
    /// double / f64: the library's operations, in its order.
    Double,
    /// float / f32, with its error against double measured at random states.
    Single,
}

/// `--lang`, `--prefix`, `--precision`: the code `codegen` writes.
#[derive(Debug, Clone, Args)]
pub struct CodeTarget {
    /// The language.
    #[arg(long, value_enum)]
    pub lang: LangArg,
    /// The prefix of every C name (PREFIX_control, PREFIX_H, ...) and of the files; the
    /// crate's name in Rust.
    #[arg(long, default_value = "st")]
    pub prefix: String,
    /// The floating-point type of the code.
    #[arg(long, value_enum, default_value_t = PrecisionArg::Double)]
    pub precision: PrecisionArg,
}

/// The options of `codegen`.
#[derive(Debug, Args)]
pub struct CodegenArgs {
    /// The scenario file (TOML).
    pub scenario: PathBuf,
    /// The strategy whose sampler (or rule) is written.
    #[arg(long, value_name = "NAME")]
    pub strategy: String,
    #[command(flatten)]
    pub target: CodeTarget,
    /// A certificate (`selftrig certify --format json`) whose claim and region the files'
    /// header states (and whose region the single-precision error is measured on).
    #[arg(long, value_name = "FILE")]
    pub certificate: Option<PathBuf>,
    /// The directory of the files (created; files of the same names are replaced, all or
    /// nothing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Simulate every strategy of a scenario from every initial condition and compare them.
    Run(RunArgs),
    /// Draw the figures of `run --figures` from a directory written by
    /// `selftrig run FILE --out DIR --trajectories --dt DT`.
    Plot {
        /// The directory of the run.
        dir: PathBuf,
        /// Write the figures here instead of into DIR.
        #[arg(long, value_name = "OUT")]
        out: Option<PathBuf>,
        /// How many initial conditions get figures.
        #[arg(long, value_name = "N", default_value_t = 3, value_parser = figure_runs())]
        figure_runs: u32,
    },
    /// Put the shards of one batch (`run --shard I/N --out DIR` each) together: writes
    /// summary.csv, runs.csv and results.json into --out, the same bytes as one
    /// `run --out` of the whole batch, and prints its table (or JSON).
    Merge {
        /// The shards' directories (or their runs.jsonl files), in any order.
        #[arg(required = true, value_name = "SHARD")]
        shards: Vec<PathBuf>,
        /// The directory for the merged results.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        #[command(flatten)]
        output: FormatArg,
        /// Replace summary.csv, runs.csv and results.json already in DIR.
        #[arg(long)]
        force: bool,
    },
    /// Print a built-in scenario (list them when no name is given).
    Example {
        /// `rigid-body` (the paper's Table 1 setting) or `rigid-body-disturbed` (Table 2).
        name: Option<String>,
    },
    /// Rebuild the paper's Section 6: Tables 1 and 2 and Figures 1-6, from built-in scenarios.
    Reproduce {
        /// Directory for the tables, figures and scenarios used.
        #[arg(long, value_name = "DIR", default_value = "reproduce")]
        out: PathBuf,
        #[command(flatten)]
        workers: Workers,
    },
    /// Design constants over |x| <= R: L of Lemma 1 (lower estimate and rigorous upper bound),
    /// M1 and M2 (simulation estimates), tau_star, and the tuning rule of each robust strategy.
    Design {
        /// The scenario file (TOML).
        scenario: PathBuf,
        /// Radius R of the region |x| <= R.
        #[arg(long, required_unless_present = "global")]
        radius: Option<f64>,
        #[command(flatten)]
        output: FormatArg,
        #[command(flatten)]
        seed: SeedArg,
        /// A Lyapunov certificate (`selftrig lyapunov --format json`): its M1 is used, as a
        /// proven bound, in the tuning rule.
        #[arg(long, value_name = "FILE", conflicts_with = "global")]
        certificate: Option<PathBuf>,
        /// Theorem 3's Lhat(r) on a grid of radii instead (see the grid flags).
        #[command(flatten)]
        global: DesignGlobal,
        /// Report, for each robust strategy, the largest transmission delay d_max [s] its
        /// tuning tolerates on |x| <= R (the delay-aware rule); --delay D also checks the rule
        /// at D, --losses M allows M consecutive lost packets (both imply the report).
        #[arg(long = "d-max", conflicts_with = "global")]
        d_max: bool,
        #[command(flatten)]
        network: NetworkArgs,
    },
    /// Choose nu for the robust sampler: nu1 = L, nu3 from h_max, nu2 as small as the tuning
    /// rule allows; with --delay D or --losses M, for the delay-aware rule on |x| <= --radius.
    Tune {
        /// The scenario file (TOML).
        scenario: PathBuf,
        /// The threshold delta of the tuning rule.
        #[arg(long)]
        delta: f64,
        /// The longest interval h_max [s].
        #[arg(long = "h-max", value_name = "H")]
        h_max: f64,
        /// nu0 (default 0.15 delta, as in the paper).
        #[arg(long)]
        nu0: Option<f64>,
        /// L (default: the robust strategy's `L`, else computed over --radius).
        #[arg(long = "L", value_name = "L")]
        l: Option<f64>,
        /// M1 (default: the robust strategy's `M1`, else estimated over --radius).
        #[arg(long = "M1", value_name = "M1")]
        m1: Option<f64>,
        /// M2 (default: the robust strategy's `M2`, else estimated; 0 without disturbance).
        #[arg(long = "M2", value_name = "M2")]
        m2: Option<f64>,
        /// Region for constants that have to be computed.
        #[arg(long)]
        radius: Option<f64>,
        /// The robust strategy whose keys are read (default: the first one).
        #[arg(long)]
        strategy: Option<String>,
        /// A Lyapunov certificate (`selftrig lyapunov --format json`) whose M1 to use.
        #[arg(long, value_name = "FILE")]
        certificate: Option<PathBuf>,
        #[command(flatten)]
        network: NetworkArgs,
        #[command(flatten)]
        output: FormatArg,
        /// Theorem 3's functional nu(r) on a grid of radii instead.
        #[command(flatten)]
        global: TuneGlobal,
    },
    /// Check the robustness claims by simulation over the parameter range, at every instant.
    Verify {
        /// The scenario file (TOML).
        scenario: PathBuf,
        /// Seeded interior parameter points besides the corners of the range.
        #[arg(long, default_value_t = 8)]
        samples: usize,
        /// Seeded piecewise-constant parameter paths (for `time_varying` parameters).
        #[arg(long, default_value_t = 4)]
        paths: usize,
        #[command(flatten)]
        seed: SeedArg,
        #[command(flatten)]
        output: FormatArg,
        #[command(flatten)]
        workers: Workers,
    },
    /// Prove by validated integration that each sampler keeps its claim over every hold
    /// interval: for every x_k with |x_k| <= R (or in the box --lower, --upper), every parameter in its range and every
    /// disturbance in its bounds. With --delay D the holds last up to h(x_k) + D, the
    /// previous sample's input in force for the first D seconds; with --losses M up to
    /// h(x_k) + M h_sup + D, h_sup the longest hold over the region. Exit status 0 when every
    /// claim is proved.
    Certify {
        /// The scenario file (TOML).
        scenario: PathBuf,
        #[command(flatten)]
        region: RegionArgs,
        /// Only the strategy of this name.
        #[arg(long, value_name = "NAME")]
        strategy: Option<String>,
        /// Budget of boxes per strategy.
        #[arg(long, value_name = "N", default_value_t = 200_000)]
        max_boxes: usize,
        #[command(flatten)]
        seed: SeedArg,
        /// Order of the Taylor tightening of the enclosures (1: first order only).
        #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..=24))]
        order: u32,
        #[command(flatten)]
        output: FormatArg,
        #[command(flatten)]
        workers: Workers,
        /// Instead of proving claims, build a certified timing table of an event rule: for
        /// each box of the region, tau_lo (the rule fires before it for no x_k of the box, no
        /// parameter, no disturbance) and tau_hi (it has fired by then).
        #[arg(long)]
        timing: bool,
        /// The rule of --timing: `lebesgue:D` (|x_k - x| <= D) or `relative:C`
        /// (|x_k - x| <= C |x|); default: the claim of --strategy, or of the only strategy
        /// with one.
        #[arg(long, value_name = "RULE", requires = "timing")]
        rule: Option<String>,
        /// Bisections of each orthant of [-R, R]^n for --timing (2^n 2^D boxes), as
        /// `traffic --bisections`; of a box, of its pieces split at the origin; with --grid,
        /// the most bisections of a cell's pieces where nothing is proved [default: 9; with
        /// --grid 4].
        #[arg(long, alias = "depth", value_name = "D", requires = "timing")]
        bisections: Option<u32>,
        /// For --timing on a box: cut it into N1 x N2 x .. cells (one count per state), each
        /// certified whole; the table's boxes are the cells, in row-major order (the first
        /// state's index slowest).
        #[arg(long, value_name = "N1,N2,..", value_delimiter = ',', requires = "timing")]
        grid: Option<Vec<usize>>,
        /// The longest time --timing searches, in seconds.
        #[arg(long, value_name = "SECONDS", default_value_t = 1.0, requires = "timing")]
        cap: f64,
        /// Write the timing table (JSON) to this file.
        #[arg(long, value_name = "FILE", requires = "timing")]
        out: Option<PathBuf>,
        #[command(flatten)]
        network: NetworkArgs,
    },
    /// Search a Lyapunov function V(eta, x) by sum-of-squares (needs the `sos` feature):
    /// c1|x|^2 <= V <= c2|x|^2, Vdot <= -c3|x|^m, |dV/dx| <= c4|x| on |x| <= R for every
    /// parameter in its range; prints V, the constants, M1 = sqrt(c2/c1) and the checks.
    Lyapunov {
        /// The scenario file (TOML); the model must be polynomial.
        scenario: PathBuf,
        /// Radius R of the region |x| <= R.
        #[arg(long)]
        radius: f64,
        /// Degree of V in x (even; 2 or 4).
        #[arg(long, default_value_t = 4)]
        degree: u32,
        /// Output format.
        #[arg(long, value_enum, default_value_t = Format::Table)]
        format: Format,
    },
    /// Build the traffic model of a strategy: for a petc strategy on a linear loop, the
    /// regions of x_k by their next DEPTH inter-sample times (reachable with a simulated
    /// witness, unreachable with an S-procedure certificate, or undecided); for an event or
    /// petc rule on any plant (--kind timing), the cells of |x_k| <= R with certified timing
    /// and the cells the next sample can fall in. Also the transitions and the extreme cycle
    /// means of the inter-sample time. Exit status 0 when nothing is undecided.
    Traffic {
        /// The scenario file (TOML).
        scenario: PathBuf,
        /// The strategy (kind petc or event).
        #[arg(long, value_name = "NAME")]
        strategy: String,
        /// The abstraction (default: petc for a petc strategy, timing for an event one).
        #[arg(long, value_enum)]
        kind: Option<TrafficKind>,
        /// Length of the sequences of inter-sample times a region is named by (1 to 6; petc).
        #[arg(long, value_name = "L", default_value_t = 1)]
        depth: usize,
        /// Radius R of the region |x_k| <= R of the cells (timing).
        #[arg(long, value_name = "R")]
        radius: Option<f64>,
        /// Bisections of each orthant of [-R, R]^n (timing: 2^n 2^D cells before those
        /// outside the ball are dropped).
        #[arg(long, value_name = "D", default_value_t = 4)]
        bisections: u32,
        /// The longest time the timing of an event rule is searched for, in seconds.
        #[arg(long, value_name = "SECONDS", default_value_t = 1.0)]
        cap: f64,
        /// Output format.
        #[arg(long, value_enum, default_value_t = TrafficFormat::Text)]
        format: TrafficFormat,
        /// Write the output to this file instead of standard output.
        #[arg(long, value_name = "FILE")]
        out: Option<PathBuf>,
    },
    /// Write the controller and a strategy's sampler (or the rule a processor checks) as code
    /// for a microcontroller: C99 or a no_std Rust crate, computing the library's values.
    /// Refuses the kinds that need the model online (continuous, model-prediction,
    /// isochronous, iss-gronwall).
    Codegen(CodegenArgs),
    /// Validate a scenario file and say what it holds.
    Check {
        /// The scenario file (TOML).
        scenario: PathBuf,
    },
}

/// The most initial conditions `--figure-runs` may ask figures for (each is two SVG and two
/// PNG files of a few hundred kB, and a fraction of a second to render).
pub const MAX_FIGURE_RUNS: i64 = 100;

/// `--figure-runs`: 1 to [`MAX_FIGURE_RUNS`].
fn figure_runs() -> clap::builder::RangedI64ValueParser<u32> {
    clap::value_parser!(u32).range(1..=MAX_FIGURE_RUNS)
}

/// The grid of radii of `design --global` and `tune --global`.
#[derive(Debug, Clone, Args)]
pub struct GlobalGrid {
    /// The radii r_1 < ... < r_n, comma-separated.
    #[arg(long, value_delimiter = ',', value_name = "R,..", conflicts_with_all = ["radius_max", "grid", "radius_min"])]
    pub radii: Option<Vec<f64>>,
    /// The largest radius of a geometric grid.
    #[arg(long, value_name = "R")]
    pub radius_max: Option<f64>,
    /// The smallest radius of a geometric grid (default R / 2^(N-1)).
    #[arg(long, value_name = "R", requires = "radius_max")]
    pub radius_min: Option<f64>,
    /// Radii of a geometric grid.
    #[arg(long, value_name = "N", default_value_t = 8, value_parser = clap::value_parser!(u16).range(1..=64))]
    pub grid: u16,
    /// Budget of boxes of each branch and bound.
    #[arg(long, value_name = "N", default_value_t = 200_000)]
    pub max_boxes: usize,
    /// Relative tolerance of each branch and bound.
    #[arg(long, default_value_t = 0.05)]
    pub tol: f64,
}

/// `design --global`.
#[derive(Debug, Clone, Args)]
pub struct DesignGlobal {
    /// Lhat(r) of Theorem 3: a certified upper bound of L of Lemma 1 over the ball reachable
    /// within one interval, on a grid of radii (--radii, or --radius-max and --grid).
    #[arg(long)]
    pub global: bool,
    /// delta of the claim Lhat |x_k - x| <= delta (default: the first robust strategy's).
    #[arg(long, requires = "global")]
    pub delta: Option<f64>,
    /// The grid.
    #[command(flatten)]
    pub grid: GlobalGrid,
}

/// `tune --global`.
#[derive(Debug, Clone, Args)]
pub struct TuneGlobal {
    /// nu_i(r) of Theorem 3 meeting rule (15) on every cell of a grid of radii (--radii, or
    /// --radius-max and --grid), with Lhat(r) of `design --global`.
    #[arg(long, conflicts_with_all = ["l", "m1", "m2", "radius", "certificate"])]
    pub global: bool,
    /// The grid.
    #[command(flatten)]
    pub grid: GlobalGrid,
}
