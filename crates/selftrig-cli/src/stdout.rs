//! Standard output of every command. A reader that closes the pipe early (`selftrig run ... |
//! head -1`) ends the output quietly, and the command keeps its own exit status; any other
//! failure to write (a full disk) is an error with a message, not a panic.

use crate::error::CliError;
use std::io::{ErrorKind, Write};
use std::sync::atomic::{AtomicBool, Ordering};

/// Set once the reader has closed the pipe: nothing more is written.
static CLOSED: AtomicBool = AtomicBool::new(false);

/// Writes `text` to stdout and flushes it.
pub fn print(text: &str) -> Result<(), CliError> {
    if CLOSED.load(Ordering::Relaxed) {
        return Ok(());
    }
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == ErrorKind::BrokenPipe => {
            CLOSED.store(true, Ordering::Relaxed);
            Ok(())
        }
        Err(e) => Err(CliError::Stdout(e)),
    }
}

/// [`print`] of `text` and a line feed.
pub fn println(text: &str) -> Result<(), CliError> {
    print(&format!("{text}\n"))
}

/// A line on stderr (a failure to write it is ignored: there is nowhere left to say it).
pub fn note(text: &str) {
    let _ = writeln!(std::io::stderr(), "{text}");
}
