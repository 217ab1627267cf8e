//! SIGINT and SIGTERM during `run`: the first stops the batch from starting new runs (the
//! runs in flight finish and are kept in `runs.jsonl`); a second ends the process at once,
//! after the line being written to `runs.jsonl` is complete, removing the staging directory
//! of the other files and the directory's lock file (which no destructor removes on that way
//! out; the lock itself ends with the process).

use signal_hook::consts::{SIGINT, SIGTERM};
use signal_hook::iterator::Signals;
use std::fs::File;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};
use std::sync::{Arc, Mutex, OnceLock};

/// What the signal thread shares with the run.
#[derive(Debug, Clone)]
pub struct Interrupt {
    /// Set by the first signal: the batch's cancel flag.
    pub flag: Arc<AtomicBool>,
    /// The signal received (0 before any).
    signal: Arc<AtomicI32>,
    /// The lock of `runs.jsonl`'s lines, once it is open.
    journal: Arc<OnceLock<Arc<Mutex<File>>>>,
    /// The staging directory of the output, once it is made, and the output's lock file.
    staging: Arc<OnceLock<(PathBuf, PathBuf)>>,
    /// The output directory, before its staging directory is made.
    out: Arc<OnceLock<PathBuf>>,
}

impl Interrupt {
    /// Starts the thread that takes SIGINT and SIGTERM.
    pub fn install() -> std::io::Result<Interrupt> {
        let i = Interrupt { flag: Arc::default(), signal: Arc::default(), journal: Arc::default(), staging: Arc::default(), out: Arc::default() };
        let mut signals = Signals::new([SIGINT, SIGTERM])?;
        let shared = i.clone();
        std::thread::spawn(move || {
            for sig in signals.forever() {
                if shared.flag.swap(true, Ordering::SeqCst) {
                    // A second signal: end now, but not in the middle of a line or of a commit.
                    let _commits = selftrig::report::files::hold_commits();
                    let _held = shared.journal.get().map(|j| j.lock().unwrap_or_else(std::sync::PoisonError::into_inner));
                    match (shared.staging.get(), shared.out.get()) {
                        (Some((d, lock)), _) => {
                            let _ = std::fs::remove_dir_all(d);
                            let _ = std::fs::remove_file(lock);
                        }
                        (None, Some(out)) => remove_own_partials(out),
                        (None, None) => {}
                    }
                    crate::stdout::note("stopped at once (second signal)");
                    std::process::exit(128 + sig);
                }
                shared.signal.store(sig, Ordering::SeqCst);
                crate::stdout::note("stopping: no new run starts; the runs in flight finish (a second Ctrl-C stops at once)");
            }
        });
        Ok(i)
    }

    /// Before the output is prepared: a second signal removes what this process has begun
    /// to make in `dir` (its `.selftrig-partial-PID-*`).
    pub fn watch_dir(&self, dir: &std::path::Path) {
        let _ = self.out.set(dir.to_path_buf());
    }

    /// From now on, a second signal waits for `lock` (the journal's line lock) before exiting,
    /// and removes `staging` (the output's staging directory) and `lock_file` (the output's,
    /// held by this process).
    pub fn guard_journal(&self, lock: Arc<Mutex<File>>, staging: &std::path::Path, lock_file: &std::path::Path) {
        let _ = self.staging.set((staging.to_path_buf(), lock_file.to_path_buf()));
        let _ = self.journal.set(lock);
    }

    /// The signal received, if any: its name and the exit status it gives (128 + number).
    pub fn received(&self) -> Option<(&'static str, i32)> {
        match self.signal.load(Ordering::SeqCst) {
            0 => None,
            SIGINT => Some(("SIGINT", 128 + SIGINT)),
            s => Some(("SIGTERM", 128 + s)),
        }
    }
}

/// Removes this process's staging directory and half-made journal in `dir`.
fn remove_own_partials(dir: &std::path::Path) {
    let prefix = format!(".selftrig-partial-{}-", std::process::id());
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten().filter(|e| e.file_name().to_string_lossy().starts_with(&prefix)) {
        let _ = std::fs::remove_dir_all(e.path()).or_else(|_| std::fs::remove_file(e.path()));
    }
}
