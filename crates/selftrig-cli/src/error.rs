//! Every way a command can fail, and the one place that turns a failure into the message
//! after `error: ` and an exit code.
//!
//! Exit statuses: 0 success; 1 every failure here (bad input, an output that cannot be
//! written, `verify` with a check that did not hold, `run --strict` with a run not `ok`,
//! `lyapunov` without a certificate, shards that cannot be merged); 2 a usage error (clap:
//! unknown or missing arguments); 130 and 143, `run` stopped by SIGINT or SIGTERM.
//! A reader that closes the pipe early is not a failure ([`crate::stdout`]).

use selftrig::batch::{BatchError, StreamError};
use selftrig::certify::timing::TimingError;
use selftrig::certify::CertifyError;
use selftrig::design::global::GlobalError;
use selftrig::design::lipschitz::LipschitzError;
use selftrig::design::DesignError;
use selftrig::report::files::WriteError;
use selftrig::report::merge::MergeError;
use selftrig::report::read::ReadError;
use selftrig::reproduce::ReproduceError;
use selftrig::scenario::ScenarioError;
use selftrig::verify::VerifyError;
use selftrig_plot::figures::FigureError;
use std::path::PathBuf;

/// A failed command.
#[derive(Debug)]
pub enum CliError {
    /// Flags that do not go together (exit status 2, as clap's usage errors).
    Usage(String),
    /// A scenario file that cannot be read or is not valid.
    Scenario(ScenarioError),
    /// `design` or `tune` on the scenario `path`.
    Design {
        /// The scenario file.
        path: PathBuf,
        /// Why (boxed: design errors are large).
        source: Box<DesignError>,
    },
    /// `verify` could not run.
    Verify(VerifyError),
    /// `verify` ran and some check did not hold (its report is already printed).
    VerifyFailed,
    /// `certify` could not run.
    Certify(selftrig::certify::CertifyError),
    /// `certify --timing` was given what it cannot use.
    Timing(String),
    /// `certify --timing` makes no table of the scenario `path` (nothing is written).
    TimingTable {
        /// The scenario file.
        path: PathBuf,
        /// Why.
        source: TimingError,
    },
    /// The scenario's `[network]` has no bound a command needs (named in the message).
    Network(String),
    /// `certify` ran and some claim was not proved (its report is already printed).
    NotProved,
    /// `traffic` could not build a model of the scenario `path`.
    Traffic {
        /// The scenario file.
        path: PathBuf,
        /// Why.
        source: selftrig::traffic::TrafficError,
    },
    /// `codegen` writes nothing for the scenario `path`.
    Codegen {
        /// The scenario file.
        path: PathBuf,
        /// Why.
        source: selftrig::codegen::CodegenError,
    },
    /// `codegen --certificate FILE` could not be read.
    CertificateFile {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// `traffic --out FILE` could not be written.
    TrafficOut(String),
    /// `traffic` built a model with undecided regions or transitions (already written).
    Undecided(usize),
    /// `run` could not run.
    Batch(BatchError),
    /// `reproduce` could not run.
    Reproduce(ReproduceError),
    /// `example NAME` with an unknown name.
    NoExample {
        /// The name asked for.
        name: String,
    },
    /// A document could not be written as JSON.
    Json(serde_json::Error),
    /// Output files could not be written.
    Write(WriteError),
    /// The strategies of the scenario `path` cannot be given files of their own.
    FileNames {
        /// The scenario file.
        path: PathBuf,
        /// Why ([`WriteError::SameFileName`]).
        source: WriteError,
    },
    /// Standard output could not be written (other than a closed pipe).
    Stdout(std::io::Error),
    /// `run --strict`: some runs did not end `ok` (the results are printed and written).
    NotAllOk {
        /// Runs not `ok`.
        not_ok: usize,
        /// Runs in all.
        runs: usize,
        /// Runs per status word, in order of first appearance.
        by_status: Vec<(String, usize)>,
    },
    /// A figure could not be rasterised.
    Figure(FigureError),
    /// `plot DIR`: the directory's files could not be read.
    Read(ReadError),
    /// `lyapunov` failed.
    Lyapunov(Box<LyapunovError>),
    /// `merge` could not put the shards together.
    Merge(MergeError),
    /// `run` was stopped by a signal.
    Interrupted {
        /// `SIGINT` or `SIGTERM`.
        signal: &'static str,
        /// Its exit status (128 + its number).
        status: i32,
        /// The runs kept in `runs.jsonl`, of how many, and how to go on (none without --out).
        kept: Option<(usize, usize, String)>,
    },
    /// The signal handler could not be installed.
    Signals(std::io::Error),
}

/// Why `lyapunov` gave no certificate.
#[derive(Debug)]
pub enum LyapunovError {
    /// `--radius` is not positive and finite.
    Radius(f64),
    /// `--degree` is odd or below 2.
    Degree(u32),
    /// The model of `path` is not polynomial.
    NotPolynomial {
        /// The scenario file.
        path: PathBuf,
        /// Why.
        source: selftrig_sos::SosError,
    },
    /// The search failed.
    Search(selftrig_sos::SosError),
    /// The search ended without a certificate that passed its check.
    NotCertified {
        /// The certificate's status.
        status: &'static str,
    },
    /// The build has no SOS solver.
    NoSolver,
}

impl CliError {
    /// The message printed after `error: `.
    pub fn message(&self) -> String {
        match self {
            CliError::Scenario(e) => e.to_string(),
            CliError::Design { path, source } => design_message(path, source),
            CliError::Verify(e) => verify_message(e),
            CliError::VerifyFailed => "verification failed: some checks did not hold (see above)".to_string(),
            CliError::Certify(CertifyError::Delay(d)) => {
                format!("--delay must be a non-negative finite number of seconds, got {d}")
            }
            CliError::Certify(e @ CertifyError::RadiusRange { .. }) => radius_message(e),
            CliError::Certify(CertifyError::Region(e)) => region_message(e),
            CliError::Certify(e) => e.to_string(),
            CliError::TimingTable { path, source } => timing_message(path, source),
            CliError::Timing(m) | CliError::Network(m) | CliError::TrafficOut(m) | CliError::Usage(m) => m.clone(),
            CliError::NotProved => "not every claim was proved (see above)".to_string(),
            CliError::Traffic { path, source: selftrig::traffic::TrafficError::Depth(d) } => {
                format!("{}: --depth must be 1 to {}, got {d}", path.display(), selftrig::traffic::MAX_DEPTH)
            }
            CliError::Traffic { path, source } => format!("{}: {source}", path.display()),
            CliError::Codegen { path, source } => format!("{}: {source}", path.display()),
            CliError::CertificateFile { path, source } => format!("cannot read the certificate {}: {source}", path.display()),
            CliError::Undecided(n) => format!("{n} regions, cells or transitions are undecided (listed in the model)"),
            CliError::Batch(e) => e.to_string(),
            CliError::Reproduce(e) => e.to_string(),
            CliError::NoExample { name } => {
                let names: Vec<&str> = selftrig::examples::EXAMPLES.iter().map(|e| e.0).collect();
                format!("no built-in scenario `{name}`; there are: {}", names.join(", "))
            }
            CliError::Json(e) => format!("cannot write JSON: {e}"),
            CliError::Write(e @ WriteError::EarlierResults { files, .. }) if files.iter().any(|f| f == "runs.jsonl") => {
                format!("{e}: give --resume to go on from the runs in its runs.jsonl, --force to replace them (only the files `selftrig run` writes are removed), or another --out directory")
            }
            CliError::Write(e @ WriteError::EarlierResults { .. }) => {
                format!("{e}: give --force to replace them (only the files `selftrig run` writes are removed), or another --out directory")
            }
            CliError::Write(e) => e.to_string(),
            CliError::FileNames { path, source } => format!("{}: {source}", path.display()),
            CliError::Stdout(e) => format!("cannot write to standard output: {e}"),
            CliError::NotAllOk { not_ok, runs, by_status } => {
                let counts: Vec<String> = by_status.iter().map(|(w, n)| format!("{n} {w}")).collect();
                format!("--strict: {not_ok} of {runs} runs did not end ok ({})", counts.join(", "))
            }
            CliError::Figure(e) => e.to_string(),
            CliError::Read(e) => e.to_string(),
            CliError::Lyapunov(e) => lyapunov_message(e),
            CliError::Merge(e) => e.to_string(),
            CliError::Interrupted { signal, kept: None, .. } => {
                format!("interrupted by {signal}: no run was kept (with --out DIR, the finished runs are kept in DIR/runs.jsonl for --resume)")
            }
            CliError::Interrupted { signal, kept: Some((kept, of, resume)), .. } => {
                format!("interrupted by {signal}: {kept} of {of} runs kept in runs.jsonl; go on with `{resume}`")
            }
            CliError::Signals(e) => format!("cannot take SIGINT and SIGTERM: {e}"),
        }
    }

    /// The process exit code: 1 for every failure, a failed verification and `--strict`
    /// included (2: a usage error, clap's or [`CliError::Usage`]).
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Interrupted { status, .. } => *status,
            CliError::Usage(_) => 2,
            _ => 1,
        }
    }

    /// An error of preparing `run --out` for the scenario `path`.
    pub fn output(path: &std::path::Path, e: WriteError) -> CliError {
        match e {
            WriteError::SameFileName { .. } => CliError::FileNames { path: path.to_path_buf(), source: e },
            other => CliError::Write(other),
        }
    }
}

/// Design errors in the command line's words (flags instead of parameter names).
fn design_message(path: &std::path::Path, e: &DesignError) -> String {
    match e {
        DesignError::Delta { delta } => format!("--delta must be a positive finite number, got {delta}"),
        DesignError::HMax { h_max } => format!("--h-max must be a positive finite number of seconds, got {h_max}"),
        DesignError::HMaxBelowFloor { h_max, floor } => {
            format!("--h-max {h_max:?} s is below the zeno_floor of {} ({floor:?} s): every run would end `zeno`", path.display())
        }
        DesignError::Given { name, value, need } => format!("--{name} must be {need}, got {value}"),
        DesignError::NoRobustStrategy { name } => format!("no robust strategy named `{name}` in {}", path.display()),
        DesignError::ConstantNeeded { name } => {
            format!("{name} is neither given (--{name}) nor in the robust strategy: give --radius to compute it")
        }
        DesignError::UnboundedLosses => format!(
            "{}: `network.dropout`: the losses are random without `max_consecutive`, so no number of losses in a row bounds them: give `network.dropout.max_consecutive` in the file, or --losses M to design for at most M",
            path.display()
        ),
        DesignError::NetworkRadius { .. } => format!("{}: {e}: give --radius", path.display()),
        DesignError::Unmodelled(_) => format!("{}: {e}", path.display()),
        DesignError::Global(g) if matches!(**g, GlobalError::Design(DesignError::Unmodelled(_))) => format!("{}: {e}", path.display()),
        DesignError::Delay { delay } => format!("--delay must be a non-negative finite number of seconds, got {delay}"),
        DesignError::Losses { losses, limit } => format!("--losses {losses} is more than the limit of {limit}"),
        DesignError::DelayRadius => {
            "--delay and --losses need --radius: the delay-aware rule holds on |x| <= R only (it fails as r -> inf for every delay > 0)".to_string()
        }
        DesignError::UnstableLoop { name, .. } => {
            format!("{e}; not tuning on it: give --{name} (a value you can justify) or a smaller --radius")
        }
        DesignError::Lipschitz { source: LipschitzError::Undefined { .. }, .. } => format!(
            "{}: {e}; L is bounded only where the model is defined: give a --radius whose ball (with the inputs the law gives on it) lies in every function's domain",
            path.display()
        ),
        DesignError::Lipschitz { source: LipschitzError::Discontinuous { .. }, .. } => format!(
            "{}: {e}; Lemma 1's L needs the dynamics Lipschitz in the states and inputs and the control law Lipschitz in the states on the ball",
            path.display()
        ),
        DesignError::Lipschitz { .. } => format!("{}: {e}", path.display()),
        other => other.to_string(),
    }
}

/// A radius whose boxes cannot be enclosed, naming `--radius`.
fn radius_message(e: &CertifyError) -> String {
    match e {
        CertifyError::RadiusRange { radius, states, quantity, value, advice } => format!(
            "--radius {radius:?}: with {states} states {quantity} is {value:e}, not a finite positive normal number, so the boxes \
             of |x_k| <= R cannot be enclosed: give a {advice} --radius"
        ),
        other => other.to_string(),
    }
}

/// A box region or a grid refused, naming the options (`--lower`, `--upper`, `--grid`).
fn region_message(e: &selftrig::certify::RegionError) -> String {
    let m = e.to_string().replace("(lower and upper)", "(--lower and --upper)");
    let flags = [
        ("radius, lower and upper:", "--radius, --lower and --upper:"),
        ("lower and upper:", "--lower and --upper:"),
        ("lower:", "--lower:"),
        ("upper:", "--upper:"),
        ("grid:", "--grid:"),
    ];
    match flags.iter().find_map(|(word, flag)| m.strip_prefix(word).map(|rest| format!("{flag}{rest}"))) {
        Some(f) => f.replacen("; upper is missing", "; --upper is missing", 1).replacen("; lower is missing", "; --lower is missing", 1),
        None => m,
    }
}

/// Why `certify --timing` made no table of the scenario `path`, in the command line's words.
fn timing_message(path: &std::path::Path, e: &TimingError) -> String {
    use selftrig::certify::timing::MAX_TIMING_BOXES;
    let file = path.display();
    match e {
        TimingError::Region(CertifyError::Region(e)) => region_message(e),
        TimingError::Region(e) => radius_message(e),
        TimingError::Claim(m) | TimingError::Threads(m) => m.clone(),
        TimingError::Cap { cap } => format!("--cap must be a positive finite number of seconds, got {cap:?}"),
        TimingError::CapBelowFloor { cap, floor } => format!(
            "--cap {cap:?} s is below the zeno_floor of {file} ({floor:?} s): every tau_lo would be below it and stop a run `zeno`: \
             give a larger --cap"
        ),
        TimingError::Depth { depth, states, exponent } => {
            format!("--bisections {depth} gives 2^{exponent} boxes for {states} states, more than the limit of {MAX_TIMING_BOXES}: give fewer --bisections")
        }
        TimingError::CellDepth { depth, cells } => format!(
            "--bisections {depth} may split each of the {cells} cells of --grid into 2^{depth} boxes, more than the limit of \
             {MAX_TIMING_BOXES} in all: give fewer --bisections or a coarser --grid"
        ),
        TimingError::Network => format!(
            "{file}: certify --timing tabulates the plant without a network, and the scenario has a [network] section (its delays, \
             losses and quantizer change when the rule fires): remove [network] from a copy of the file to tabulate the plant \
             alone, or run certify without --timing to prove the claims over the network"
        ),
        TimingError::NothingProved { boxes, floor } => format!(
            "no table: none of the {boxes} boxes has a certified tau_lo of at least {floor:?} s (the zeno_floor of {file}); \
             more --bisections (smaller boxes) or a smaller --radius gives tighter enclosures"
        ),
        other => format!("{file}: {other}"),
    }
}

/// Verification errors in the command line's words (flags for the options).
fn verify_message(e: &VerifyError) -> String {
    match e {
        VerifyError::Samples { samples, limit } => format!("--samples {samples} is more than the limit of {limit}"),
        VerifyError::Paths { paths, limit } => format!("--paths {paths} is more than the limit of {limit}"),
        other => other.to_string(),
    }
}

fn lyapunov_message(e: &LyapunovError) -> String {
    match e {
        LyapunovError::Radius(r) => format!("--radius must be a positive finite number, got {r}"),
        LyapunovError::Degree(d) => format!("--degree must be even and at least 2, got {d}"),
        LyapunovError::NotPolynomial { path, source } => format!("{}: {source}", path.display()),
        LyapunovError::Search(e) => format!("no certificate found: {e}"),
        LyapunovError::NotCertified { status } => {
            format!("no certificate: the solution is `{status}` and is not passed off as one (see above)")
        }
        LyapunovError::NoSolver => "this build has no SOS solver: install with `cargo install --path crates/selftrig-cli --features sos` \
             (needs Debian's libopenblas-dev)"
            .to_string(),
    }
}

impl From<ScenarioError> for CliError {
    fn from(e: ScenarioError) -> Self {
        CliError::Scenario(e)
    }
}

impl From<VerifyError> for CliError {
    fn from(e: VerifyError) -> Self {
        CliError::Verify(e)
    }
}

impl From<BatchError> for CliError {
    fn from(e: BatchError) -> Self {
        CliError::Batch(e)
    }
}

impl From<StreamError<WriteError>> for CliError {
    fn from(e: StreamError<WriteError>) -> Self {
        match e {
            StreamError::Batch(b) => CliError::Batch(b),
            StreamError::Sink { source, .. } => CliError::Write(source),
        }
    }
}

impl From<ReproduceError> for CliError {
    fn from(e: ReproduceError) -> Self {
        CliError::Reproduce(e)
    }
}

impl From<WriteError> for CliError {
    fn from(e: WriteError) -> Self {
        CliError::Write(e)
    }
}

impl From<FigureError> for CliError {
    fn from(e: FigureError) -> Self {
        CliError::Figure(e)
    }
}

impl From<ReadError> for CliError {
    fn from(e: ReadError) -> Self {
        CliError::Read(e)
    }
}

impl From<serde_json::Error> for CliError {
    fn from(e: serde_json::Error) -> Self {
        CliError::Json(e)
    }
}

impl From<MergeError> for CliError {
    fn from(e: MergeError) -> Self {
        CliError::Merge(e)
    }
}

impl From<LyapunovError> for CliError {
    fn from(e: LyapunovError) -> Self {
        CliError::Lyapunov(Box::new(e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Flags are named as the user typed them (`--L`, `--M1`), not as parameters (`l`, `m1`).
    #[test]
    fn tune_errors_name_the_flags() {
        let p = std::path::Path::new("s.toml");
        let m = design_message(p, &DesignError::Given { name: "M1", value: -1.0, need: "a positive finite number" });
        assert_eq!(m, "--M1 must be a positive finite number, got -1");
        let m = design_message(p, &DesignError::HMaxBelowFloor { h_max: 1e-300, floor: 1e-12 });
        assert_eq!(m, "--h-max 1e-300 s is below the zeno_floor of s.toml (1e-12 s): every run would end `zeno`");
        let m = CliError::Verify(VerifyError::Samples { samples: 10_000_000, limit: 100_000 }).message();
        assert_eq!(m, "--samples 10000000 is more than the limit of 100000");
    }

    /// A model undefined or discontinuous on the ball: the file, the library's reason, and what
    /// L needs.
    #[test]
    fn lipschitz_refusals_say_what_l_needs() {
        use selftrig::expr::{compile, parse, Interval, Jumps};
        let p = std::path::Path::new("s.toml");
        let x = [Interval::new(-1.0, 0.0)];
        let undefined = compile("sqrt(x)", &["x"]).unwrap().undefined_on(&x).unwrap();
        let e = LipschitzError::Undefined { what: "f".into(), undefined: Box::new(undefined), at: "at x = -0.5".into() };
        let m = design_message(p, &DesignError::Lipschitz { key: None, source: e });
        assert!(m.starts_with("s.toml: f may be undefined on the region: sqrt of [-1, 0]") && m.contains("--radius"), "{m}");
        let jump = Jumps::new(&parse("sign(x)").unwrap(), &["x"]).unwrap().on(&x).unwrap();
        let e = LipschitzError::Discontinuous { what: "f".into(), jump: Box::new(jump), at: "on the box x in [-1, 0]".into() };
        let m = design_message(p, &DesignError::Lipschitz { key: None, source: e });
        assert!(m.starts_with("s.toml: f may be discontinuous on the region: sign(x) may jump") && m.contains("Lipschitz in the states"), "{m}");
    }
}
