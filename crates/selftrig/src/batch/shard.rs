//! Shards: the `I`-th of `N` deterministic slices of a batch's job list (`selftrig run
//! --shard I/N`), contiguous in job order and balanced by expected work.
//!
//! Runs of different strategies cost differently (an event-triggered run searches every
//! integrator step for its event; a periodic run with a short period samples often), so a
//! slice of equal counts would leave some shards with most of the work. The expected work of
//! a run of strategy `s` in case `c` of a `[sweep]` (a parameter value changes the work too)
//! is measured once, deterministically, by a pilot run from the first initial condition: its
//! right-hand-side evaluations plus its updates (counts, not times, so every machine that runs
//! the same program on the same scenario computes the same slices). With more than
//! [`MAX_PILOTS`] strategy-case pairs, one pilot per strategy in the first case stands for
//! all its cases. Job `j` then belongs to the shard in which the middle
//! of its work falls, on the line of the batch's cumulative work cut into `N` equal parts.

use crate::scenario::Problem;
use crate::sim::Quiet;
use std::ops::Range;

/// The `index`-th (1-based, as Slurm's `SLURM_ARRAY_TASK_ID` counts with `--array=1-N`) of
/// `count` shards.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Shard {
    /// Which shard, from 1 to `count`.
    pub index: usize,
    /// How many shards.
    pub count: usize,
}

/// The most shards a batch may be cut into.
pub const MAX_SHARDS: usize = 1_000_000;

/// Why a shard specification is not valid.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    /// Not of the form `I/N`.
    #[error("`{text}` is not a shard: write I/N, the I-th of N shards (1 <= I <= N), e.g. 2/8")]
    Syntax {
        /// What was given.
        text: String,
    },
    /// `I` outside `1..=N`, or `N` outside `1..=MAX_SHARDS`.
    #[error("shard {index}/{count}: I must be between 1 and N, and N between 1 and {max} (shards count from 1, as Slurm's array task ids from --array=1-N)", max = MAX_SHARDS)]
    OutOfRange {
        /// `I`.
        index: usize,
        /// `N`.
        count: usize,
    },
}

impl Shard {
    /// Shard `index` of `count`, checked.
    pub fn new(index: usize, count: usize) -> Result<Shard, ShardError> {
        if count == 0 || count > MAX_SHARDS || index == 0 || index > count {
            return Err(ShardError::OutOfRange { index, count });
        }
        Ok(Shard { index, count })
    }
}

impl std::str::FromStr for Shard {
    type Err = ShardError;
    fn from_str(text: &str) -> Result<Shard, ShardError> {
        let syntax = || ShardError::Syntax { text: text.to_string() };
        let (i, n) = text.trim().split_once('/').ok_or_else(syntax)?;
        let num = |s: &str| s.trim().parse::<usize>().map_err(|_| syntax());
        Shard::new(num(i)?, num(n)?)
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// The warning of `selftrig run --shard I/N` for a batch of `jobs` jobs cut into more shards
/// than it has jobs (`None` otherwise): said once by each shard's run, whose slice is the
/// same as without it ([`shard_range`]; it may be empty, and an empty shard still merges),
/// since every shard, empty or not, still loads the scenario and runs the pilot runs of
/// [`group_work`].
pub fn more_shards_than_jobs(jobs: usize, shard: Shard) -> Option<String> {
    (shard.count > jobs).then(|| {
        let n = shard.count;
        let useful = jobs.max(1);
        format!(
            "--shard {shard}: {n} shards for a batch of {jobs} job{s}: at least {empty} of the shards are empty, and each still costs a start and the pilot runs; cut it into at most {useful} shards (--shard I/{useful})",
            s = if jobs == 1 { "" } else { "s" },
            empty = n - jobs,
        )
    })
}

/// The most pilot runs of [`group_work`]: one per strategy and case up to this many pairs.
pub const MAX_PILOTS: usize = 64;

/// The expected work of one run of each group (strategy `s`, case `c` at `s * cases + c`):
/// the right-hand-side evaluations plus the updates of a pilot run from the first initial
/// condition (at least 1); one pilot per strategy, in the first case, for all its cases when
/// there are more than [`MAX_PILOTS`] groups.
pub fn group_work(problem: &Problem) -> Vec<u64> {
    let cases = problem.cases();
    let groups = problem.strategies.len() * cases;
    let Some(x0) = problem.initial_conditions.first() else { return vec![1; groups] };
    let per_case = groups <= MAX_PILOTS;
    let pilot = |s: usize, c: usize| {
        let actual = problem.actual_of(c);
        let r = problem.simulator_with(&actual).run(&problem.strategies[s].strategy, x0, &mut Quiet);
        r.evaluations.saturating_add(r.updates).max(1)
    };
    let by_strategy: Vec<u64> = if per_case { Vec::new() } else { (0..problem.strategies.len()).map(|s| pilot(s, 0)).collect() };
    (0..groups).map(|g| if per_case { pilot(g / cases, g % cases) } else { by_strategy[g / cases] }).collect()
}

/// The jobs of `shard` ([`Job::index`] range) given the work of a run of each group
/// ([`group_work`]): contiguous, in job order, the shards of `1..=count` tiling the batch.
pub fn shard_range_with(problem: &Problem, work: &[u64], shard: Shard) -> Range<usize> {
    let jobs = problem.jobs();
    let per = problem.initial_conditions.len().max(1);
    let weight = |j: usize| u128::from(work[j / per]);
    let total: u128 = work.iter().map(|&w| u128::from(w) * per as u128).sum::<u128>().max(1);
    let n = shard.count as u128;
    // Job j with cumulative work c before it is in shard floor(n (c + w_j / 2) / total):
    // exact in integers (doubled), and non-decreasing in j, so each shard is one range.
    let shard_of = |c: u128, w: u128| (((2 * c + w) * n) / (2 * total)).min(n - 1) as usize;
    let (mut start, mut end, mut c) = (jobs, jobs, 0u128);
    for j in 0..jobs {
        let w = weight(j);
        let k = shard_of(c, w) + 1;
        if k == shard.index && start == jobs {
            start = j;
        }
        if k > shard.index {
            end = j;
            break;
        }
        c += w;
    }
    if start == jobs {
        // An empty shard (more shards than jobs, or a heavy job before it): placed where it
        // would begin, so that the shards still tile the batch in order.
        start = end;
    }
    start.min(end)..end
}

/// The jobs of `shard` of `problem`'s batch ([`shard_range_with`] of [`group_work`]).
pub fn shard_range(problem: &Problem, shard: Shard) -> Range<usize> {
    shard_range_with(problem, &group_work(problem), shard)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::batch::Job;

    fn problem(count: usize) -> Problem {
        let text = crate::examples::example("rigid-body")
            .expect("built-in example")
            .replace("count = 25", &format!("count = {count}"))
            .replace("horizon = 15.0", "horizon = 0.5");
        crate::scenario::from_str(&text, "rigid-body.toml").expect("valid")
    }

    #[test]
    fn parses_i_of_n() {
        assert_eq!("2/7".parse::<Shard>(), Ok(Shard { index: 2, count: 7 }));
        assert_eq!(" 1 / 1 ".parse::<Shard>(), Ok(Shard { index: 1, count: 1 }));
        for bad in ["0/3", "4/3", "1/0", "x/3", "3", "1/2/3", "-1/3"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
        assert_eq!(Shard { index: 3, count: 8 }.to_string(), "3/8");
    }

    /// Shards tile the batch in order for every N, also more shards than jobs, and balance
    /// the work: no shard holds more than a share plus one job's work.
    #[test]
    fn shards_tile_the_batch_and_balance_work() {
        let p = problem(5);
        // One case: a group per strategy.
        let work = vec![10, 1000, 1];
        let jobs = p.jobs();
        assert_eq!(jobs, 15);
        for n in [1, 2, 3, 4, 7, 15, 40] {
            let ranges: Vec<_> = (1..=n).map(|i| shard_range_with(&p, &work, Shard::new(i, n).unwrap())).collect();
            assert_eq!(ranges[0].start, 0, "n = {n}");
            assert_eq!(ranges[n - 1].end, jobs, "n = {n}");
            for w in ranges.windows(2) {
                assert_eq!(w[0].end, w[1].start, "n = {n}: {ranges:?}");
            }
            let total: u64 = (0..jobs).map(|j| work[Job::of(&p, j).strategy]).sum();
            for r in &ranges {
                let got: u64 = r.clone().map(|j| work[Job::of(&p, j).strategy]).sum();
                assert!(got as f64 <= total as f64 / n as f64 + 1000.0, "n = {n}: {r:?} holds {got} of {total}");
            }
        }
        // Two shards: the heavy strategy's five runs (5000 of 5055) are split between them,
        // not left to one shard with all the light runs in the other.
        let half = shard_range_with(&p, &work, Shard::new(1, 2).unwrap());
        assert!((5..10).contains(&half.end), "{half:?}");
    }

    /// More shards than jobs: a warning that names `N` and the job count, once per shard
    /// (whatever `I`), and none up to one shard per job.
    #[test]
    fn more_shards_than_jobs_is_warned_about() {
        let p = problem(5);
        assert_eq!(p.jobs(), 15);
        for n in [1, 7, 15] {
            assert_eq!(more_shards_than_jobs(p.jobs(), Shard::new(1, n).unwrap()), None, "n = {n}");
        }
        let w = more_shards_than_jobs(p.jobs(), Shard::new(3, 40).unwrap()).expect("a warning");
        assert_eq!(
            w,
            "--shard 3/40: 40 shards for a batch of 15 jobs: at least 25 of the shards are empty, and each still costs a start and the pilot runs; cut it into at most 15 shards (--shard I/15)"
        );
        assert!(more_shards_than_jobs(1, Shard::new(2, 2).unwrap()).is_some_and(|w| w.contains("a batch of 1 job:")));
        // The slices are those without the warning: at least 25 of the 40 are empty (more
        // here: a heavy job fills the share of several shards), all tile the batch.
        let ranges: Vec<_> = (1..=40).map(|i| shard_range_with(&p, &[10, 1000, 1], Shard::new(i, 40).unwrap())).collect();
        assert!(ranges.iter().filter(|r| r.is_empty()).count() >= 25, "{ranges:?}");
        assert_eq!(ranges.iter().map(|r| r.len()).sum::<usize>(), 15);
    }

    #[test]
    fn pilot_work_is_deterministic_and_positive() {
        let p = problem(2);
        let w = group_work(&p);
        assert_eq!(w.len(), 3);
        assert!(w.iter().all(|&x| x > 1), "{w:?}");
        assert_eq!(w, group_work(&p));
    }

    /// With a sweep, each case gets its own pilot: a parameter value that makes runs longer
    /// weighs more. Beyond MAX_PILOTS groups, a strategy's cases share its first case's.
    #[test]
    fn sweep_cases_get_their_own_pilots() {
        let text = |values: &str| {
            format!(
                "[model]\nstates = [\"x\"]\ninputs = [\"u\"]\ndynamics = [\"-a*x + u\"]\n[model.parameters.a]\nnominal = 1.0\nrange = [0.1, 100.0]\n\
                 [controller]\nlaw = [\"0\"]\n[simulation]\nhorizon = 1.0\n[initial_conditions]\npoints = [[1.0]]\n[sweep]\na = {values}\n\
                 [[strategy]]\nkind = \"continuous\"\n"
            )
        };
        let p = crate::scenario::from_str(&text("[0.1, 100.0]"), "stiff.toml").expect("valid");
        let w = group_work(&p);
        // The stiff case (a = 100) takes many more integrator steps than the slow one.
        assert!(w[1] > 3 * w[0], "{w:?}");
        let many = (0..=MAX_PILOTS).map(|i| format!("{}", 0.1 + i as f64)).collect::<Vec<_>>().join(", ");
        let p = crate::scenario::from_str(&text(&format!("[{many}]")), "many.toml").expect("valid");
        let w = group_work(&p);
        assert_eq!(w.len(), MAX_PILOTS + 1);
        assert!(w.iter().all(|&x| x == w[0]), "{w:?}");
    }
}
