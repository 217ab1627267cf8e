//! Every way a command can fail, and the one place that turns a failure into the message
//! after `error: ` and an exit code.

use selftrig::batch::BatchError;
use selftrig::design::DesignError;
use selftrig::report::files::WriteError;
use selftrig::reproduce::ReproduceError;
use selftrig::scenario::ScenarioError;
use selftrig::verify::VerifyError;
use selftrig_plot::figures::FigureError;
use std::path::PathBuf;

/// A failed command.
#[derive(Debug)]
pub enum CliError {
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
    /// A figure could not be rasterised.
    Figure(FigureError),
    /// `lyapunov` failed.
    Lyapunov(Box<LyapunovError>),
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
    #[cfg_attr(not(feature = "sos"), allow(dead_code))]
    Search(selftrig_sos::SosError),
    /// The search ended without a certificate that passed its check.
    #[cfg_attr(not(feature = "sos"), allow(dead_code))]
    NotCertified {
        /// The certificate's status.
        status: &'static str,
    },
    /// The build has no SOS solver.
    #[cfg_attr(feature = "sos", allow(dead_code))]
    NoSolver,
}

impl CliError {
    /// The message printed after `error: `.
    pub fn message(&self) -> String {
        match self {
            CliError::Scenario(e) => e.to_string(),
            CliError::Design { path, source } => design_message(path, source),
            CliError::Verify(e) => e.to_string(),
            CliError::VerifyFailed => "verification failed: some checks did not hold (see above)".to_string(),
            CliError::Batch(e) => e.to_string(),
            CliError::Reproduce(e) => e.to_string(),
            CliError::NoExample { name } => {
                let names: Vec<&str> = selftrig::examples::EXAMPLES.iter().map(|e| e.0).collect();
                format!("no built-in scenario `{name}`; there are: {}", names.join(", "))
            }
            CliError::Json(e) => format!("cannot write JSON: {e}"),
            CliError::Write(e) => e.to_string(),
            CliError::Figure(e) => e.to_string(),
            CliError::Lyapunov(e) => lyapunov_message(e),
        }
    }

    /// The process exit code (every failure, a failed verification included, exits 1).
    pub fn exit_code(&self) -> i32 {
        1
    }
}

/// Design errors in the command line's words (flags instead of parameter names).
fn design_message(path: &std::path::Path, e: &DesignError) -> String {
    match e {
        DesignError::Delta { delta } => format!("--delta must be a positive finite number, got {delta}"),
        DesignError::HMax { h_max } => format!("--h-max must be a positive finite number of seconds, got {h_max}"),
        DesignError::NoRobustStrategy { name } => format!("no robust strategy named `{name}` in {}", path.display()),
        DesignError::ConstantNeeded { name } => {
            format!("{name} is neither given (--{name}) nor in the robust strategy: give --radius to compute it")
        }
        DesignError::UnstableLoop { name, .. } => {
            format!("{e}; not tuning on it: give --{name} (a value you can justify) or a smaller --radius")
        }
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

impl From<serde_json::Error> for CliError {
    fn from(e: serde_json::Error) -> Self {
        CliError::Json(e)
    }
}

impl From<LyapunovError> for CliError {
    fn from(e: LyapunovError) -> Self {
        CliError::Lyapunov(Box::new(e))
    }
}
