//! One writer per output directory: an advisory lock on `DIR/.selftrig.lock`.
//!
//! `selftrig run --out DIR` (fresh, `--resume`, `--force`, shards) and `selftrig merge --out DIR`
//! hold an exclusive lock on the directory's lock file for as long as they write there;
//! `merge` holds a shared lock on each shard it reads. The lock is `flock(2)` (through
//! [`std::fs::File::try_lock`]): the kernel releases it when the process ends, however it
//! ends, so a run killed with SIGKILL never leaves a stale lock. A second writer is refused at
//! once, naming the holder's PID and host, which the holder writes into the file.
//!
//! A writer removes the lock file when it is done, still holding the lock; a process that
//! locked a file so removed (it opened it just before) sees that the path no longer names its
//! file and tries again, so two writers never hold locks on two different files. A reader's
//! shared lock leaves the file (another reader may hold it too). On NFS, Linux emulates `flock` with byte-range locks, which work
//! across clients with NFSv4, or NFSv3 with the lock daemon; a `nolock` mount makes locks
//! local to each client, and then two nodes can still write one directory.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

/// The name of the lock file in an output directory.
pub const FILE: &str = ".selftrig.lock";

/// Why a directory could not be locked.
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    /// Another process holds the lock.
    #[error("{} is being written by another selftrig ({holder}): wait for it to end, or stop it, before writing there", dir.display())]
    Busy {
        /// The directory.
        dir: PathBuf,
        /// Who holds it, as the holder wrote it (`PID N on host H`), or `holder unknown`.
        holder: String,
    },
    /// The lock file could not be created: the directory takes no files.
    #[error("cannot write in the directory {}: {source}", dir.display())]
    Create {
        /// The directory.
        dir: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The lock file could not be opened or locked.
    #[error("cannot lock {}: {source}", path.display())]
    Io {
        /// The lock file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

/// A held lock on a directory, released when dropped (or when the process ends).
#[derive(Debug)]
pub struct DirLock {
    file: File,
    /// The lock file, removed on drop (a writer's lock).
    remove: Option<PathBuf>,
}

impl Drop for DirLock {
    fn drop(&mut self) {
        if let Some(p) = &self.remove {
            // Removed while held: the next writer creates a new file (see the module docs).
            let _ = std::fs::remove_file(p);
        }
        let _ = self.file.unlock();
    }
}

/// Whether `path` still names the open file `f` (not removed or replaced since it was opened).
fn still_named(path: &Path, f: &File) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        match (std::fs::metadata(path), f.metadata()) {
            (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
            _ => false,
        }
    }
    #[cfg(not(unix))]
    {
        let _ = (path, f);
        true
    }
}

/// How many times a lock is tried again when its file was removed under it.
const RETRIES: usize = 100;

/// This process as the lock file names it: `PID N on host H`.
fn holder_text() -> String {
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .map(|h| h.trim().to_string())
        .filter(|h| !h.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "an unknown host".to_string());
    format!("PID {} on host {host}", std::process::id())
}

/// What the holder wrote into the lock file (its first line, at most 200 bytes).
fn read_holder(f: &mut File) -> String {
    let mut buf = Vec::new();
    let _ = f.take(200).read_to_end(&mut buf);
    let text = String::from_utf8_lossy(&buf);
    match text.lines().next().map(str::trim) {
        Some(l) if !l.is_empty() => l.to_string(),
        _ => "holder unknown".to_string(),
    }
}

impl DirLock {
    /// The exclusive lock of `dir` (which must exist), for a writer; its file records this
    /// process as the holder.
    pub fn exclusive(dir: &Path) -> Result<DirLock, LockError> {
        let path = dir.join(FILE);
        let io = |source| LockError::Io { path: path.clone(), source };
        for _ in 0..RETRIES {
            let create = |source| LockError::Create { dir: dir.to_path_buf(), source };
            let mut file = OpenOptions::new().read(true).write(true).create(true).truncate(false).open(&path).map_err(create)?;
            match file.try_lock() {
                Ok(()) => {}
                Err(TryLockError::WouldBlock) => return Err(LockError::Busy { dir: dir.to_path_buf(), holder: read_holder(&mut file) }),
                Err(TryLockError::Error(e)) => return Err(io(e)),
            }
            if !still_named(&path, &file) {
                continue;
            }
            file.set_len(0).and_then(|()| file.rewind()).and_then(|()| writeln!(file, "{}", holder_text())).map_err(io)?;
            return Ok(DirLock { file, remove: Some(path) });
        }
        Err(io(std::io::Error::other("its lock file kept being replaced")))
    }

    /// A shared lock of `dir`, for a reader: refused while a writer holds it. Without a lock
    /// file no writer is there, and nothing is locked (`None`): the reader creates no file in
    /// a directory it only reads.
    pub fn shared(dir: &Path) -> Result<Option<DirLock>, LockError> {
        let path = dir.join(FILE);
        for _ in 0..RETRIES {
            let mut file = match File::open(&path) {
                Ok(f) => f,
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
                Err(source) => return Err(LockError::Io { path, source }),
            };
            match file.try_lock_shared() {
                Ok(()) if still_named(&path, &file) => return Ok(Some(DirLock { file, remove: None })),
                Ok(()) => continue,
                Err(TryLockError::WouldBlock) => return Err(LockError::Busy { dir: dir.to_path_buf(), holder: read_holder(&mut file) }),
                Err(TryLockError::Error(source)) => return Err(LockError::Io { path, source }),
            }
        }
        Err(LockError::Io { path, source: std::io::Error::other("its lock file kept being replaced") })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A second exclusive lock, or a shared one, is refused while the first is held (flock
    /// locks belong to the open file, so this holds within one process too), and names the
    /// holder; dropped, the lock can be taken again. Shared locks go together.
    #[test]
    fn one_writer_or_many_readers() {
        let dir = std::env::temp_dir().join(format!("selftrig-lock-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let first = DirLock::exclusive(&dir).unwrap();
        let busy = DirLock::exclusive(&dir).unwrap_err().to_string();
        assert!(busy.contains("is being written by another selftrig") && busy.contains(&format!("PID {}", std::process::id())), "{busy}");
        assert!(matches!(DirLock::shared(&dir), Err(LockError::Busy { .. })));
        drop(first);
        assert!(DirLock::shared(&dir).unwrap().is_none(), "no lock file: no writer");
        std::fs::write(dir.join(FILE), "").unwrap();
        let a = DirLock::shared(&dir).unwrap();
        let b = DirLock::shared(&dir).unwrap();
        assert!(a.is_some() && b.is_some());
        assert!(matches!(DirLock::exclusive(&dir), Err(LockError::Busy { .. })));
        drop((a, b));
        let w = DirLock::exclusive(&dir).unwrap();
        assert!(dir.join(FILE).exists());
        drop(w);
        assert!(!dir.join(FILE).exists(), "a writer removes its lock file");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
