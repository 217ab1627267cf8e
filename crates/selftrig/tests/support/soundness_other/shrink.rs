//! Violations cut down to a minimal scenario: parameters and disturbances dropped (each
//! parameter replaced by an end of its range or its nominal value), terms dropped, and
//! coefficients rounded, one edit at a time, each kept when the check still finds a violation
//! of the same class (from the witness's state when it has one).

use std::collections::BTreeMap;
use std::time::Instant;

use super::plant::Plant;
use super::report::{Engine, Finding, Summary};
use super::{delay, lipschitz, timing, traffic, Config};

/// Shrinks the first `cfg.shrink_per_class` findings of each class, until `deadline`.
pub fn shrink_all(summary: &mut Summary, cfg: &Config, deadline: Instant) {
    for tally in summary.engines.values_mut() {
        let mut done: BTreeMap<String, usize> = BTreeMap::new();
        let mut cases: Vec<(u64, String)> = Vec::new();
        for f in tally.findings.iter_mut() {
            let key = (f.case_seed, f.violation.class.clone());
            let k = done.entry(f.violation.class.clone()).or_default();
            if *k >= cfg.shrink_per_class || cases.contains(&key) || Instant::now() >= deadline {
                continue;
            }
            cases.push(key);
            *k += 1;
            if let Some(s) = shrink(f, cfg, deadline) {
                *f = s;
            }
        }
    }
}

/// The finding's case shrunk, when an edit kept its violation.
pub fn shrink(f: &Finding, cfg: &Config, deadline: Instant) -> Option<Finding> {
    let seed = f.case_seed;
    let class = f.violation.class.clone();
    let point = f.violation.point.clone();
    let focus = (!point.is_empty()).then_some(point.as_slice());
    let same = move |t: super::Tally| t.findings.into_iter().find(|g| g.violation.class == class);
    let found = match f.violation.engine {
        Engine::Timing => {
            minimise(timing::generate(seed), |c| &c.plant, |c, p| c.plant = p, &|c| same(timing::check(c, &cfg.timing, seed, focus, deadline)), deadline)
        }
        Engine::Lipschitz => minimise(
            lipschitz::generate(seed),
            |c| &c.plant,
            |c, p| c.plant = p,
            &|c| same(lipschitz::check(c, &cfg.lipschitz, seed, None, deadline)),
            deadline,
        ),
        Engine::Delay => {
            minimise(delay::generate(seed), |c| &c.plant, |c, p| c.plant = p, &|c| same(delay::check(c, &cfg.delay, seed, focus, deadline)), deadline)
        }
        Engine::Traffic => {
            minimise(timing::generate(seed), |c| &c.plant, |c, p| c.plant = p, &|c| same(traffic::check(c, &cfg.traffic, seed, focus, deadline)), deadline)
        }
    };
    found.map(|g| Finding { case_seed: seed, shrunk: true, ..g })
}

/// The last case found failing after accepting every edit that keeps it failing (`None` when
/// no edit does).
fn minimise<C: Clone>(
    mut case: C,
    plant: fn(&C) -> &Plant,
    set: fn(&mut C, Plant),
    fails: &dyn Fn(&C) -> Option<Finding>,
    deadline: Instant,
) -> Option<Finding> {
    let mut last = None;
    'outer: loop {
        for edit in plant(&case).edits() {
            if Instant::now() >= deadline {
                break 'outer;
            }
            let mut cand = case.clone();
            set(&mut cand, edit);
            if let Some(f) = fails(&cand) {
                case = cand;
                last = Some(f);
                continue 'outer;
            }
        }
        break;
    }
    last
}
