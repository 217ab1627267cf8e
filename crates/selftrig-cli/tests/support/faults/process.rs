//! Running `selftrig`: a command line with its test-hook environment, a running child that
//! can be signalled, and how it ended.

use std::ffi::OsString;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The longest a command may take before it counts as hung.
pub const HUNG: Duration = Duration::from_secs(60);

/// A signal the harness sends.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Signal {
    Int,
    Term,
    Kill,
}

impl Signal {
    pub fn name(self) -> &'static str {
        match self {
            Signal::Int => "SIGINT",
            Signal::Term => "SIGTERM",
            Signal::Kill => "SIGKILL",
        }
    }

    pub fn number(self) -> i32 {
        match self {
            Signal::Int => 2,
            Signal::Term => 15,
            Signal::Kill => 9,
        }
    }
}

/// A `selftrig` command line and the environment it runs with.
#[derive(Debug, Clone, Default)]
pub struct Invocation {
    pub args: Vec<OsString>,
    pub env: Vec<(&'static str, String)>,
}

impl Invocation {
    pub fn new<I: IntoIterator<Item = S>, S: Into<OsString>>(args: I) -> Invocation {
        Invocation { args: args.into_iter().map(Into::into).collect(), env: Vec::new() }
    }

    pub fn arg(mut self, a: impl Into<OsString>) -> Invocation {
        self.args.push(a.into());
        self
    }

    pub fn hook(mut self, key: &'static str, value: impl ToString) -> Invocation {
        self.env.push((key, value.to_string()));
        self
    }

    /// The command as a shell line, relative to `root` (for a reproducer).
    pub fn display(&self, root: &Path) -> String {
        let root = root.display().to_string();
        let env: String = self.env.iter().map(|(k, v)| format!("{k}={v} ")).collect();
        let args: Vec<String> = self.args.iter().map(|a| a.to_string_lossy().replace(&format!("{root}/"), "")).collect();
        format!("{env}selftrig {}", args.join(" "))
    }
}

/// How a command ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exit {
    Code(i32),
    Signal(i32),
    Hung,
}

/// A command that ended.
#[derive(Debug, Clone)]
pub struct Finished {
    pub exit: Exit,
    pub stderr: String,
    pub elapsed: Duration,
}

impl Finished {
    pub fn success(&self) -> bool {
        self.exit == Exit::Code(0)
    }
}

/// A running command.
pub struct Running {
    child: Child,
    start: Instant,
}

/// Starts `inv` with the binary `bin` (`--quiet` runs print little: the pipes never fill).
pub fn spawn(bin: &Path, inv: &Invocation) -> Running {
    let mut c = Command::new(bin);
    c.args(&inv.args).stdin(Stdio::null()).stdout(Stdio::null()).stderr(Stdio::piped());
    for (k, v) in &inv.env {
        c.env(k, v);
    }
    Running { child: c.spawn().unwrap_or_else(|e| panic!("{}: {e}", bin.display())), start: Instant::now() }
}

/// Runs `inv` to its end.
pub fn run(bin: &Path, inv: &Invocation) -> Finished {
    spawn(bin, inv).wait()
}

impl Running {
    /// Whether the command has ended.
    pub fn ended(&mut self) -> bool {
        self.child.try_wait().unwrap().is_some()
    }

    pub fn elapsed(&self) -> Duration {
        self.start.elapsed()
    }

    /// Sends `sig` (a no-op once the command has ended).
    pub fn signal(&mut self, sig: Signal) {
        if self.ended() {
            return;
        }
        if sig == Signal::Kill {
            let _ = self.child.kill();
        } else {
            let _ = Command::new("kill").arg(format!("-{}", &sig.name()[3..])).arg(self.child.id().to_string()).status();
        }
    }

    /// Waits for the end (killing the command after [`HUNG`]).
    pub fn wait(mut self) -> Finished {
        let mut hung = false;
        while !self.ended() {
            if self.start.elapsed() > HUNG {
                let _ = self.child.kill();
                hung = true;
                break;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        let out = self.child.wait_with_output().unwrap();
        let exit = match (hung, out.status.code(), out.status.signal()) {
            (true, _, _) => Exit::Hung,
            (_, Some(c), _) => Exit::Code(c),
            (_, None, Some(s)) => Exit::Signal(s),
            _ => Exit::Hung,
        };
        Finished { exit, stderr: String::from_utf8_lossy(&out.stderr).into_owned(), elapsed: self.start.elapsed() }
    }
}

/// The `selftrig` binary beside an example's executable (`target/PROFILE/examples/X` ->
/// `target/PROFILE/selftrig`).
pub fn binary_beside_examples() -> Option<PathBuf> {
    let exe = std::env::current_exe().ok()?;
    let b = exe.parent()?.parent()?.join("selftrig");
    b.is_file().then_some(b)
}
