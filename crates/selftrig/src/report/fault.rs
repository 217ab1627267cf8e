//! Test hooks for the fault-injection harness (`crates/selftrig-cli/tests/it/fault_injection.rs`),
//! read once from the environment of the process:
//!
//! - `SELFTRIG_FAULT_SLOW_MS=N`: each line of `runs.jsonl` is written in two halves with an
//!   `N` ms pause between them, so that a kill can land in the middle of a line;
//! - `SELFTRIG_FAULT_FAIL_AFTER=B`: once the process has written `B` bytes into `runs.jsonl`
//!   and the result files (also single files such as `certify --timing --out` and `traffic
//!   --out`), every further write there fails as on a full disk (`ENOSPC`).
//!
//! Without them (as for every user) [`write`] is `write_all`.

use std::io::Write;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;
use std::time::Duration;

/// The hooks in force.
#[derive(Debug, Clone, Copy, Default)]
struct Hooks {
    slow: Option<Duration>,
    fail_after: Option<u64>,
}

fn hooks() -> Hooks {
    static HOOKS: OnceLock<Hooks> = OnceLock::new();
    *HOOKS.get_or_init(|| {
        let num = |key: &str| std::env::var(key).ok().and_then(|v| v.trim().parse::<u64>().ok());
        Hooks { slow: num("SELFTRIG_FAULT_SLOW_MS").map(Duration::from_millis), fail_after: num("SELFTRIG_FAULT_FAIL_AFTER") }
    })
}

/// Bytes written so far through [`write`].
static WRITTEN: AtomicU64 = AtomicU64::new(0);

/// The error of a full disk.
fn disk_full() -> std::io::Error {
    std::io::Error::from_raw_os_error(28)
}

/// Writes `bytes` to `out` (all of them, or an error), through the hooks in force.
pub fn write(out: &mut impl Write, bytes: &[u8]) -> std::io::Result<()> {
    let h = hooks();
    if let Some(limit) = h.fail_after {
        let before = WRITTEN.fetch_add(bytes.len() as u64, Ordering::SeqCst);
        if before + bytes.len() as u64 > limit {
            let room = limit.saturating_sub(before) as usize;
            out.write_all(&bytes[..room.min(bytes.len())])?;
            return Err(disk_full());
        }
    }
    match h.slow {
        Some(pause) if bytes.len() > 1 => {
            let (a, b) = bytes.split_at(bytes.len() / 2);
            out.write_all(a)?;
            out.flush()?;
            std::thread::sleep(pause);
            out.write_all(b)
        }
        _ => out.write_all(bytes),
    }
}

/// Writes the file `path` with `bytes` through the hooks ([`write`]).
pub fn write_file(path: &std::path::Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut f = std::fs::File::create(path)?;
    write(&mut f, bytes)
}
