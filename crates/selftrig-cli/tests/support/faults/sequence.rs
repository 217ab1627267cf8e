//! One sequence: a scenario, its reference (one uninterrupted run; for shards also each
//! shard and their merge, which must be the same bytes), the planned faults, at most one
//! edit, then a clean `--resume` of every directory (and `merge`) whose end is checked
//! against the reference, or against the refusal the edit calls for.

use super::context::{Ctx, Hooks};
use super::edits;
use super::invariants::{self as inv, Check};
use super::ops::{self, edit_kind, Edit, Mode};
use super::process::{self, Invocation};
use super::report::{outcome, SequenceReport, Step};
use super::rng::Rng;
use super::scenario::{self, Scenario, FILE, TABLE};
use super::snapshot::{self, Snapshot, JOURNAL};
use super::steps::{after_merge, rel, shards_untouched};
use std::path::Path;
use std::time::Instant;

/// What an edit leaves the end of the sequence to show.
#[derive(Debug, Clone, Copy)]
enum Taint {
    None,
    /// Line `line` of the journal `file` of `target` was edited.
    Record {
        target: usize,
        file: &'static str,
        line: usize,
    },
    Scenario,
    Table,
}

/// Runs the sequence of `seed` in `root` (made afresh).
pub fn run(bin: &Path, hooks: Hooks, root: &Path, seed: u64) -> SequenceReport {
    let _ = std::fs::remove_dir_all(root);
    std::fs::create_dir_all(root).unwrap();
    let mut rng = Rng::new(seed);
    let scenario = scenario::generate(&mut rng);
    let plan = ops::plan(&mut rng, &scenario);
    scenario.write(root);
    let mut report = SequenceReport { seed, scenario: scenario.clone(), steps: Vec::new() };
    let Some(mut ctx) = reference(bin, hooks, root, scenario, &mut report.steps) else { return report };
    for op in &plan.ops {
        report.steps.push(super::steps::apply(&ctx, op));
    }
    let taint = plan.edit.map_or(Taint::None, |e| edit(&mut ctx, e, &mut report.steps));
    finish(&ctx, taint, &mut report.steps);
    report
}

fn run_inv(file: &Path, out: &Path, shard: Option<String>) -> Invocation {
    let inv = Invocation::new(["run".as_ref(), file.as_os_str(), "--out".as_ref(), out.as_os_str(), "--quiet".as_ref(), "--threads".as_ref(), "2".as_ref()]);
    match shard {
        Some(s) => inv.arg("--shard").arg(s),
        None => inv,
    }
}

/// The uninterrupted run of `file` into `out`: its directory, how long it took, or what failed.
fn uninterrupted(bin: &Path, file: &Path, out: &Path) -> Result<(Snapshot, std::time::Duration), String> {
    let start = Instant::now();
    let f = process::run(bin, &run_inv(file, out, None));
    let snap = snapshot::take(out);
    if !f.success() || !snap.has_results() {
        return Err(format!("the uninterrupted run failed: {}", inv::said(&f)));
    }
    Ok((snap, start.elapsed()))
}

/// The reference: the uninterrupted run and, for shards, its shards merged, which must be
/// the same bytes. `None` (with the violation recorded) when that fails.
fn reference<'a>(bin: &'a Path, hooks: Hooks, root: &Path, scenario: Scenario, steps: &mut Vec<Step>) -> Option<Ctx<'a>> {
    let out = root.join("reference");
    let mut step = Step::new(format!("selftrig run {FILE} --out reference"), "reference");
    let (reference, ref_time) = match uninterrupted(bin, &root.join(FILE), &out) {
        Ok(r) => r,
        Err(e) => {
            step.violations.push(e);
            steps.push(step);
            return None;
        }
    };
    step.outcomes.push("success".into());
    step.what += &format!(" (took {} ms)", ref_time.as_millis());
    steps.push(step);
    let ref_bytes = reference.results.iter().flatten().map(Vec::len).sum::<usize>() + reference.lines.iter().map(Vec::len).sum::<usize>();
    let ctx = Ctx { bin, hooks, root: root.to_path_buf(), scenario, reference, edited: None, ref_time, ref_bytes: ref_bytes as u64 };
    if ctx.scenario.shards > 1 {
        let step = sharded_reference(&ctx);
        let failed = !step.violations.is_empty();
        steps.push(step);
        if failed {
            return None;
        }
    }
    Some(ctx)
}

/// Each shard of the scenario run afresh and merged: the whole run's bytes.
fn sharded_reference(ctx: &Ctx) -> Step {
    let n = ctx.scenario.shards;
    let dirs: Vec<_> = (1..=n).map(|i| ctx.root.join(format!("reference-shard-{i}"))).collect();
    let mut step = Step::new(format!("the {n} shards of {FILE} run and merged into reference-merged"), "reference (shards merged)");
    for (i, d) in dirs.iter().enumerate() {
        let f = process::run(ctx.bin, &run_inv(&ctx.file(), d, Some(format!("{}/{n}", i + 1))));
        if !f.success() {
            step.violations.push(format!("shard {}/{n} failed: {}", i + 1, inv::said(&f)));
            return step;
        }
    }
    let merged = ctx.root.join("reference-merged");
    let f = process::run(ctx.bin, &merge_inv(&dirs, &merged));
    step.outcomes.push(outcome(&f));
    if !f.success() {
        step.violations.push(format!("the shards of the reference do not merge: {}", inv::said(&f)));
    } else {
        step.check(inv::same_results(&snapshot::take(&merged), &ctx.reference).map_err(|e| format!("shards merged are not the whole run: {e}")));
    }
    step
}

fn merge_inv(dirs: &[std::path::PathBuf], out: &Path) -> Invocation {
    let mut inv = Invocation::new(["merge"]);
    for d in dirs {
        inv = inv.arg(d);
    }
    inv.arg("--out").arg(out)
}

/// Applies `e`, recording it as a step; the taint it leaves.
fn edit(ctx: &mut Ctx, e: Edit, steps: &mut Vec<Step>) -> Taint {
    let (taint, what) = match e {
        Edit::FlipBit { target, salt } | Edit::Digit { target, salt } => {
            let dir = ctx.dir(target);
            let done = if matches!(e, Edit::FlipBit { .. }) { edits::flip_bit(&dir, salt) } else { edits::edit_digit(&dir, salt) };
            match done {
                Some((file, line, what)) => (Taint::Record { target, file, line }, format!("{}: {what}", rel(ctx, &dir))),
                None => (Taint::None, format!("{}: no complete record line to edit", rel(ctx, &dir))),
            }
        }
        Edit::Scenario => (Taint::Scenario, edit_files(ctx, ctx.scenario.with_other_gain(), FILE, steps)),
        Edit::Table => match ctx.scenario.with_other_table() {
            Some(s) => (Taint::Table, edit_files(ctx, s, TABLE, steps)),
            None => (Taint::None, "no table to edit".into()),
        },
    };
    let mut step = Step::new(what, edit_kind(&e));
    step.outcomes.push(if matches!(taint, Taint::None) { "nothing edited" } else { "edited" }.into());
    steps.push(step);
    taint
}

/// Writes `edited` over the sequence's scenario (and table), after running it uninterrupted
/// elsewhere for the reference of the edited batch. Says which file changed.
fn edit_files(ctx: &mut Ctx, edited: Scenario, changed: &str, steps: &mut Vec<Step>) -> String {
    let dir = ctx.root.join("edited");
    std::fs::create_dir_all(&dir).unwrap();
    edited.write(&dir);
    match uninterrupted(ctx.bin, &dir.join(FILE), &dir.join("reference")) {
        Ok((snap, _)) => ctx.edited = Some(snap),
        Err(e) => {
            let mut step = Step::new("the edited scenario run uninterrupted into edited/reference".into(), "reference (edited)");
            step.violations.push(e);
            steps.push(step);
        }
    }
    edited.write(&ctx.root);
    format!("{changed} rewritten:\n{}", edited.describe())
}

/// What the final `--resume` of a directory must do.
enum Expect<'a> {
    /// Succeed, with these results for the whole batch.
    Success(&'a Snapshot),
    /// Be refused naming one of these.
    Refusal(Vec<String>),
}

fn expectation<'a>(ctx: &'a Ctx, taint: Taint, target: usize, before: &Snapshot) -> Expect<'a> {
    let edited = ctx.edited.as_ref().unwrap_or(&ctx.reference);
    match taint {
        Taint::Record { target: t, file, line } if t == target => Expect::Refusal(vec![format!("{file}:{line}")]),
        Taint::Scenario if before.has_header() => Expect::Refusal(vec![FILE.into(), "runs.jsonl".into()]),
        Taint::Table if before.has_header() => Expect::Refusal(vec![TABLE.into()]),
        Taint::Scenario | Taint::Table => Expect::Success(edited),
        _ => Expect::Success(&ctx.reference),
    }
}

/// The final clean `--resume` of every directory, and the final merge of shards.
fn finish(ctx: &Ctx, taint: Taint, steps: &mut Vec<Step>) {
    for t in ctx.targets() {
        steps.push(final_resume(ctx, taint, t));
    }
    if ctx.scenario.shards > 1 {
        steps.push(final_merge(ctx, taint));
    }
}

fn final_resume(ctx: &Ctx, taint: Taint, target: usize) -> Step {
    let inv = ctx.run(target, Mode::Resume, 2);
    let mut step = Step::new(inv.display(&ctx.root), "final --resume");
    let before = snapshot::take(&ctx.dir(target));
    let f = process::run(ctx.bin, &inv);
    let after = snapshot::take(&ctx.dir(target));
    step.outcomes.push(outcome(&f));
    let check: Check = match expectation(ctx, taint, target, &before) {
        Expect::Success(_) if !f.success() => Err(format!("the final --resume failed: {}", inv::said(&f))),
        Expect::Success(r) => inv::complete(&after).and_then(|()| if target == 0 { inv::same_results(&after, r) } else { Ok(()) }),
        Expect::Refusal(causes) => {
            let causes: Vec<&str> = causes.iter().map(String::as_str).collect();
            inv::refusal(&f, &causes).and_then(|()| inv::kept(&before, &after, None))
        }
    };
    step.check(check);
    step
}

fn final_merge(ctx: &Ctx, taint: Taint) -> Step {
    let inv = ctx.merge(true);
    let mut step = Step::new(inv.display(&ctx.root), "final merge");
    let shards: Vec<Snapshot> = ctx.targets().iter().map(|&t| snapshot::take(&ctx.dir(t))).collect();
    let before = snapshot::take(&ctx.merged());
    let f = process::run(ctx.bin, &inv);
    let after = snapshot::take(&ctx.merged());
    step.outcomes.push(outcome(&f));
    step.check(shards_untouched(ctx, &shards));
    let check = match taint {
        Taint::None if !f.success() => Err(format!("the final merge failed: {}", inv::said(&f))),
        Taint::None => after_merge(&before, &after, &f, Some(&ctx.reference), &[]),
        Taint::Record { target, file, line } => {
            // A merge reads runs.jsonl: an edited pending journal is not its business.
            let complete = snapshot::journal(&shards[target - 1]).ok().flatten().is_some_and(|j| j.complete());
            let dir = rel(ctx, &ctx.dir(target));
            let cause = if complete && file == JOURNAL { format!("{dir}/{file}:{line}") } else { dir };
            after_merge(&before, &after, &f, (file != JOURNAL).then_some(&ctx.reference), &[&cause])
        }
        Taint::Scenario | Taint::Table => {
            let names: Vec<String> = ctx.targets().iter().map(|&t| rel(ctx, &ctx.dir(t))).chain([TABLE.to_string()]).collect();
            let names: Vec<&str> = names.iter().map(String::as_str).collect();
            let edited = ctx.edited.as_ref().filter(|e| after.results == e.results);
            after_merge(&before, &after, &f, Some(edited.unwrap_or(&ctx.reference)), &names)
        }
    };
    step.check(check);
    step
}
