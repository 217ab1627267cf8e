//! What every command shares: reading a scenario (its warnings printed once, here) and the
//! progress bars on stderr.

use crate::error::CliError;
use crate::stdout::note;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use selftrig::scenario;
use std::io::IsTerminal;
use std::path::Path;
use std::time::Duration;

/// Loads a scenario and prints its warnings (every command that reads a scenario loads it here).
pub fn load(path: &Path) -> Result<scenario::Problem, CliError> {
    let p = scenario::load(path)?;
    print_warnings(&p);
    Ok(p)
}

/// The scenario's warnings on stderr, `warning: ...` each.
fn print_warnings(problem: &scenario::Problem) {
    for w in &problem.warnings {
        note(&format!("warning: {w}"));
    }
}

/// A progress bar on stderr of `len` steps drawn with `template`, redrawn on time (a steady
/// tick) as well as on progress; hidden when stderr is not a terminal or when asked to be
/// quiet.
pub fn bar(len: u64, quiet: bool, template: &str) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr_with_hz(10));
    pb.set_style(ProgressStyle::with_template(template).expect("valid template").progress_chars("=> "));
    pb.enable_steady_tick(Duration::from_millis(200));
    pb
}

/// A progress bar of `len` runs (`verify`, `reproduce`).
pub fn progress_bar(len: u64, quiet: bool) -> ProgressBar {
    bar(len, quiet, "{spinner} runs {pos}/{len} [{bar:30}] {elapsed_precise} (eta {eta})")
}
