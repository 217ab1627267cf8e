//! The invariants, each a check that says what broke: a failed command is a clean refusal
//! (a message naming its cause) and leaves the directory's complete results as they were; a
//! successful one writes the reference's bytes; a journal is sound (each job once, no torn
//! line where none may be).

use super::process::{Exit, Finished};
use super::snapshot::{self, Snapshot, PENDING, RESULTS};

pub type Check = Result<(), String>;

/// What a command's stderr begins with, for a message.
pub fn said(f: &Finished) -> String {
    let s = f.stderr.trim();
    let s: String = s.chars().take(600).collect();
    if s.is_empty() {
        "(nothing on stderr)".into()
    } else {
        s
    }
}

/// A refusal: exit status 1 and a message on stderr that is an error, not a panic, and names
/// one of `causes` (any message when `causes` is empty).
pub fn refusal(f: &Finished, causes: &[&str]) -> Check {
    if f.exit != Exit::Code(1) {
        return Err(format!("expected a refusal (exit 1), got {:?}: {}", f.exit, said(f)));
    }
    clear_message(f, causes)
}

/// A message on stderr that names one of `causes`.
pub fn clear_message(f: &Finished, causes: &[&str]) -> Check {
    let err = &f.stderr;
    if err.trim().is_empty() || err.contains("panicked") {
        return Err(format!("{:?} without a clear message: {}", f.exit, said(f)));
    }
    if !causes.is_empty() && !causes.iter().any(|c| err.contains(c)) {
        return Err(format!("{:?}: the message names none of {causes:?}: {}", f.exit, said(f)));
    }
    Ok(())
}

/// A command that did not succeed left the result files as `before` (or, when `done` is
/// given, as a successful run leaves them: a kill after the results were in place), and the
/// complete lines of `runs.jsonl` before are still its first lines (or it is a complete
/// journal of the batch: the command got as far as its commit).
pub fn kept(before: &Snapshot, after: &Snapshot, done: Option<&Snapshot>) -> Check {
    let as_done = done.is_some_and(|d| d.results == after.results);
    if after.results != before.results && !as_done {
        let changed: Vec<&str> = RESULTS.iter().zip(before.results.iter().zip(&after.results)).filter(|(_, (a, b))| a != b).map(|(n, _)| *n).collect();
        return Err(format!("the result files changed: {}", describe_change(&changed, before, after)));
    }
    let committed = !after.torn && snapshot::journal(after).ok().flatten().is_some_and(|j| j.complete());
    if !after.lines.starts_with(&before.lines) && !committed {
        let n = before.lines.iter().zip(&after.lines).take_while(|(a, b)| a == b).count();
        return Err(format!(
            "runs.jsonl lost its complete lines: {} before, the first {n} of them kept ({} complete lines now)",
            before.lines.len(),
            after.lines.len()
        ));
    }
    Ok(())
}

fn describe_change(changed: &[&str], before: &Snapshot, after: &Snapshot) -> String {
    let state = |s: &Snapshot| {
        RESULTS.iter().zip(&s.results).map(|(n, r)| format!("{n}:{}", if r.is_some() { "present" } else { "absent" })).collect::<Vec<_>>().join(" ")
    };
    format!("{} (before: {}; after: {})", changed.join(", "), state(before), state(after))
}

/// A command that ended by itself left no staging directory of its own.
pub fn no_new_staging(before: &Snapshot, after: &Snapshot) -> Check {
    let new: Vec<&String> = after.staging.difference(&before.staging).collect();
    if new.is_empty() {
        Ok(())
    } else {
        Err(format!("left staging directories behind: {new:?}"))
    }
}

/// The journals (`runs.jsonl`, and the pending one) parse line by line, each job once; they
/// end in a torn line only when `torn_ok`.
pub fn sound(after: &Snapshot, torn_ok: bool) -> Check {
    sound_since(None, after, torn_ok)
}

/// As [`sound`], a torn line also allowed where `before` had one (the command did not tear
/// it: an edit from outside did, or an earlier kill).
pub fn sound_since(before: Option<&Snapshot>, after: &Snapshot, torn_ok: bool) -> Check {
    let was_torn = before.is_some_and(|b| b.torn);
    let pending_was_torn = before.and_then(|b| b.pending.as_ref()).is_some_and(|(_, t)| *t);
    if after.torn && !torn_ok && !was_torn {
        return Err("runs.jsonl ends in a torn line".into());
    }
    snapshot::journal(after)?;
    match &after.pending {
        Some((_, true)) if !torn_ok && !pending_was_torn => Err(format!("{PENDING} ends in a torn line")),
        Some((lines, _)) => snapshot::read_journal(PENDING, lines).map(|_| ()),
        None => Ok(()),
    }
}

/// A finished directory: a journal that holds every job of its range once, no torn line, no
/// pending journal left.
pub fn complete(after: &Snapshot) -> Check {
    sound(after, false)?;
    if after.pending.is_some() {
        return Err(format!("{PENDING} left behind after a success"));
    }
    match snapshot::journal(after)? {
        Some(j) if j.complete() => Ok(()),
        Some(j) => Err(format!("runs.jsonl holds {} of the {} jobs of its range after a success", j.jobs.len(), j.range.1 - j.range.0)),
        None => Err("no runs.jsonl header after a success".into()),
    }
}

/// The result files are the reference's, byte for byte.
pub fn same_results(after: &Snapshot, reference: &Snapshot) -> Check {
    let differ: Vec<&str> = RESULTS.iter().zip(after.results.iter().zip(&reference.results)).filter(|(_, (a, b))| a != b).map(|(n, _)| *n).collect();
    if differ.is_empty() {
        Ok(())
    } else {
        Err(format!("{} differ from the reference's", differ.join(", ")))
    }
}
