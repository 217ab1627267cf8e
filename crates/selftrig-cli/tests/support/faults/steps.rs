//! Each operation carried out, and the invariants checked right after it: a command that
//! fails is a clean refusal (or the exit of the signal sent) and leaves the directory's
//! complete results as they were; one that succeeds leaves a complete journal and, for the
//! whole batch, the reference's bytes.

use super::context::{Ctx, FAIL_AFTER, SLOW};
use super::edits;
use super::invariants::{self as inv, Check};
use super::ops::{fault_kind, Mode, Op, Trigger};
use super::process::{self, Exit, Finished, Invocation, Running, Signal};
use super::report::{outcome, Step};
use super::snapshot::{self, Snapshot, JOURNAL, PENDING};
use std::time::{Duration, Instant};

/// Carries out `op` and checks it.
pub fn apply(ctx: &Ctx, op: &Op) -> Step {
    match *op {
        Op::Run { target, mode, threads } => plain_run(ctx, op, ctx.run(target, mode, threads), target),
        Op::Interrupt { target, mode, signal, twice, trigger, slow_ms } => interrupt(ctx, op, target, mode, (signal, twice), trigger, slow_ms),
        Op::Concurrent { target, slow_ms } => concurrent(ctx, op, target, slow_ms),
        Op::DiskFull { target, mode, fraction } => disk_full(ctx, op, target, mode, fraction),
        Op::Truncate { target, salt } => truncate(ctx, target, salt),
        Op::Merge { force, disk_full } => merge(ctx, force, disk_full),
    }
}

/// `kind`, marked `(unavailable)` when the hook it needs is absent.
fn kind(op: &Op, needs_hook: bool, hook: bool) -> String {
    let k = fault_kind(op);
    if needs_hook && !hook {
        format!("{k} (unavailable)")
    } else {
        k
    }
}

fn plain_run(ctx: &Ctx, op: &Op, inv: Invocation, target: usize) -> Step {
    let mut step = Step::new(inv.display(&ctx.root), fault_kind(op));
    let before = snapshot::take(&ctx.dir(target));
    let f = process::run(ctx.bin, &inv);
    after_run(ctx, target, &before, &f, None, &mut step);
    step
}

/// The checks after a run of `target` that ended as `f`, `sent` the signal sent to it.
pub fn after_run(ctx: &Ctx, target: usize, before: &Snapshot, f: &Finished, sent: Option<Signal>, step: &mut Step) {
    let after = snapshot::take(&ctx.dir(target));
    step.outcomes.push(outcome(f));
    let done = (target == 0).then_some(&ctx.reference);
    match f.exit {
        Exit::Code(0) => {
            step.check(inv::complete(&after));
            step.check(done.map_or(Ok(()), |r| inv::same_results(&after, r)));
            step.check(inv::no_new_staging(before, &after));
        }
        Exit::Code(1) => {
            step.check(inv::clear_message(f, &[]));
            step.check(inv::kept(before, &after, None));
            step.check(inv::sound(&after, true));
            step.check(inv::no_new_staging(before, &after));
        }
        Exit::Code(c @ (130 | 143)) if sent.is_some_and(|s| s.number() + 128 == c) => {
            step.check(inv::clear_message(f, &["interrupted by", "stopped at once"]));
            let committed = done.is_some_and(|r| r.results == after.results && before.results != after.results);
            step.check(inv::kept(before, &after, None).map_err(|e| {
                if committed {
                    format!("exit {c} yet the complete results were written (the signal landed in the commit): {e}")
                } else {
                    e
                }
            }));
            step.check(inv::sound_since(Some(before), &after, false));
            step.check(inv::no_new_staging(before, &after));
        }
        Exit::Signal(s) if sent.is_some_and(|x| x.number() == s) => {
            if after.torn && !before.torn {
                step.outcomes.push("left a torn last line".into());
            }
            step.check(inv::kept(before, &after, done));
            step.check(inv::sound(&after, true));
        }
        _ => step.violations.push(format!("unexpected end {:?} (signal sent: {:?}): {}", f.exit, sent.map(Signal::name), inv::said(f))),
    }
}

fn with_slow(ctx: &Ctx, inv: Invocation, slow_ms: u64) -> Invocation {
    if slow_ms > 0 && ctx.hooks.slow {
        inv.hook(SLOW, slow_ms)
    } else {
        inv
    }
}

fn interrupt(ctx: &Ctx, op: &Op, target: usize, mode: Mode, (signal, twice): (Signal, bool), trigger: Trigger, slow_ms: u64) -> Step {
    let inv = with_slow(ctx, ctx.run(target, mode, 2), slow_ms);
    let mut step = Step::new(String::new(), kind(op, slow_ms > 0, ctx.hooks.slow));
    let before = snapshot::take(&ctx.dir(target));
    let mut child = process::spawn(ctx.bin, &inv);
    let waited = wait_for(ctx, &mut child, target, mode, &before, trigger, slow_ms);
    child.signal(signal);
    if twice {
        std::thread::sleep(Duration::from_millis(20));
        child.signal(signal);
    }
    let f = child.wait();
    step.what = format!("{} ; {}{} after {waited}", inv.display(&ctx.root), signal.name(), if twice { " twice" } else { "" });
    after_run(ctx, target, &before, &f, Some(signal), &mut step);
    step
}

/// Waits for `trigger` (or the end of the command) and says what it waited for. A number
/// of lines counts in the journal being written (the pending one of `--force` when there is
/// one) from the lines kept for `--resume`, else from a journal begun afresh (one whose length
/// is no longer the old one's).
fn wait_for(ctx: &Ctx, child: &mut Running, target: usize, mode: Mode, before: &Snapshot, trigger: Trigger, slow_ms: u64) -> String {
    let start = Instant::now();
    let dir = ctx.dir(target);
    let len = |name: &str| std::fs::metadata(dir.join(name)).map_or(0, |m| m.len());
    let old_len = [len(JOURNAL), len(PENDING)];
    let expected = ctx.expected_time(slow_ms);
    let (lines_wanted, deadline) = match trigger {
        Trigger::Lines(k) if mode == Mode::Resume => (before.live_lines() + k, expected * 2),
        Trigger::Lines(k) => (1 + k, expected * 2),
        Trigger::Permille(p) => (usize::MAX, expected * p as u32 / 1000),
    };
    while !child.ended() && start.elapsed() < deadline {
        let name = snapshot::live(&dir);
        let bytes = std::fs::read(dir.join(name)).unwrap_or_default();
        let fresh = mode == Mode::Resume || bytes.len() as u64 != old_len[usize::from(name == PENDING)];
        if fresh && bytes.iter().filter(|&&c| c == b'\n').count() >= lines_wanted {
            break;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    let ms = start.elapsed().as_millis();
    match trigger {
        Trigger::Lines(k) => format!("{k} new lines ({ms} ms)"),
        Trigger::Permille(p) => format!("{p}/1000 of its expected time ({ms} ms)"),
    }
}

/// Two `--resume` of one directory at once: one is refused as the directory is being
/// written, or (when they did not overlap) both succeed; the journal holds each job once.
fn concurrent(ctx: &Ctx, op: &Op, target: usize, slow_ms: u64) -> Step {
    let inv = with_slow(ctx, ctx.run(target, Mode::Resume, 1), slow_ms);
    let mut step = Step::new(format!("twice at once: {}", inv.display(&ctx.root)), kind(op, slow_ms > 0, ctx.hooks.slow));
    let before = snapshot::take(&ctx.dir(target));
    let (a, b) = (process::spawn(ctx.bin, &inv), process::spawn(ctx.bin, &inv));
    let (fa, fb) = (a.wait(), b.wait());
    let after = snapshot::take(&ctx.dir(target));
    step.outcomes = vec![outcome(&fa), outcome(&fb)];
    match (fa.success(), fb.success()) {
        (true, true) => {
            step.outcomes.push("both writers accepted".into());
            step.check(inv::complete(&after).map_err(|e| format!("both writers accepted: {e}")));
            step.check(if target == 0 { inv::same_results(&after, &ctx.reference) } else { Ok(()) });
        }
        (true, false) | (false, true) => {
            let loser = if fa.success() { &fb } else { &fa };
            step.check(inv::refusal(loser, &["is being written by"]).map_err(|e| format!("the second writer: {e}")));
            step.check(inv::complete(&after));
        }
        (false, false) => {
            for f in [&fa, &fb] {
                step.check(inv::refusal(f, &[]));
            }
            step.check(inv::kept(&before, &after, None));
        }
    }
    step
}

fn disk_full(ctx: &Ctx, op: &Op, target: usize, mode: Mode, fraction: f64) -> Step {
    if !ctx.hooks.fail_after {
        return Step::new(
            format!("{} with a full disk (hook {FAIL_AFTER} absent: not run)", ctx.run(target, mode, 2).display(&ctx.root)),
            kind(op, true, false),
        );
    }
    let bytes = (fraction * ctx.ref_bytes as f64) as u64;
    let inv = ctx.run(target, mode, 2).hook(FAIL_AFTER, bytes);
    let mut step = Step::new(inv.display(&ctx.root), fault_kind(op));
    let before = snapshot::take(&ctx.dir(target));
    let f = process::run(ctx.bin, &inv);
    after_run(ctx, target, &before, &f, None, &mut step);
    step
}

fn truncate(ctx: &Ctx, target: usize, salt: u64) -> Step {
    let dir = ctx.dir(target);
    let what = edits::truncate_last(&dir, salt);
    let mut step = Step::new(format!("{}: {}", rel(ctx, &dir), what.as_deref().unwrap_or("no record line to cut")), "torn last line");
    step.outcomes.push(if what.is_some() { "cut" } else { "nothing to cut" }.into());
    step
}

/// The path of `p` relative to the sequence's directory.
pub fn rel(ctx: &Ctx, p: &std::path::Path) -> String {
    p.strip_prefix(&ctx.root).unwrap_or(p).display().to_string()
}

fn merge(ctx: &Ctx, force: bool, disk_full: Option<f64>) -> Step {
    let mut inv = ctx.merge(force);
    let mut fault = if disk_full.is_some() { "merge, disk full" } else { "merge" }.to_string();
    match disk_full {
        Some(x) if ctx.hooks.fail_after => inv = inv.hook(FAIL_AFTER, (x * ctx.ref_bytes as f64) as u64),
        Some(_) => fault += " (unavailable)",
        None => {}
    }
    let mut step = Step::new(inv.display(&ctx.root), fault);
    let shards: Vec<Snapshot> = ctx.targets().iter().map(|&t| snapshot::take(&ctx.dir(t))).collect();
    let before = snapshot::take(&ctx.merged());
    let f = process::run(ctx.bin, &inv);
    step.outcomes.push(outcome(&f));
    step.check(shards_untouched(ctx, &shards));
    step.check(after_merge(&before, &snapshot::take(&ctx.merged()), &f, Some(&ctx.reference), &[]));
    step
}

/// A merge read its shards and changed none of them.
pub fn shards_untouched(ctx: &Ctx, before: &[Snapshot]) -> Check {
    for (t, b) in ctx.targets().into_iter().zip(before) {
        if &snapshot::take(&ctx.dir(t)) != b {
            return Err(format!("merge changed {}", rel(ctx, &ctx.dir(t))));
        }
    }
    Ok(())
}

/// The checks after a merge: a success with the results of `reference` (a violation when
/// `None`: a refusal was due), or a refusal naming one of `causes` (any message when empty)
/// that left the merge directory as it was.
pub fn after_merge(before: &Snapshot, after: &Snapshot, f: &Finished, reference: Option<&Snapshot>, causes: &[&str]) -> Check {
    match f.exit {
        Exit::Code(0) => match reference {
            Some(r) => inv::same_results(after, r).map_err(|e| format!("merge succeeded: {e}")),
            None => Err(format!("merge succeeded where a refusal naming one of {causes:?} was expected")),
        },
        Exit::Code(1) => {
            inv::clear_message(f, causes)?;
            inv::kept(before, after, None)?;
            inv::no_new_staging(before, after)
        }
        _ => Err(format!("merge ended {:?}: {}", f.exit, inv::said(f))),
    }
}
