//! The batch's sink and progress reports, and the files `run --out` streams to disk against
//! the in-memory exporters.

use selftrig::batch::{run_all, run_with, BatchOptions, Job, Progress, RunSink, StreamError};
use selftrig::report::files::{slug, RunFiles, RunOutput};
use selftrig::report::{csv::grid_csv, runs_csv, samples_csv, summary_csv};
use selftrig::scenario::{from_str, Problem};
use selftrig::sim::{Quiet, RunResult};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// `x' = 3x + u`, `u = -4x`, 10 s from three initial conditions: continuous control is
/// stable; held for 2 s the state is multiplied by `4/3 - e^6/3 = -133` per period, so
/// periodic sampling diverges.
fn two_outcomes() -> Problem {
    let text = "name = \"two\"\n[model]\nstates = [\"x\"]\ninputs = [\"u\"]\ndynamics = [\"3*x + u\"]\n\
                [controller]\nlaw = [\"-4*x\"]\n[simulation]\nhorizon = 10.0\n\
                [initial_conditions]\nsphere = { radius = 1.0, count = 3 }\n\
                [[strategy]]\nname = \"continuous\"\nkind = \"continuous\"\n\
                [[strategy]]\nname = \"periodic\"\nkind = \"periodic\"\nperiod = 2.0\n";
    from_str(text, "two.toml").unwrap()
}

/// The reports of one job add up to the horizon, also for a run that stopped early; the last
/// one, and only it, says whether the run ended `ok`; long runs report while they run.
#[test]
fn progress_adds_up_to_the_horizon_of_every_run() {
    let p = two_outcomes();
    let reports = Mutex::new(Vec::new());
    let opts = BatchOptions { threads: Some(2), ..BatchOptions::default() };
    let results = run_all(&p, &opts, &|r: Progress| reports.lock().unwrap().push(r)).unwrap();
    let reports = reports.into_inner().unwrap();
    let runs: Vec<&RunResult> = results.iter().flat_map(|s| &s.runs).collect();
    assert!(runs[..3].iter().all(|r| r.status.is_ok()) && runs[3..].iter().all(|r| !r.status.is_ok()));
    for (job, r) in runs.iter().enumerate() {
        let mine: Vec<&Progress> = reports.iter().filter(|p| p.job == job).collect();
        let total: f64 = mine.iter().map(|p| p.simulated).sum();
        assert!((total - 10.0).abs() < 1e-9, "job {job}: {total} s reported");
        assert!(mine.iter().all(|p| p.simulated >= 0.0));
        assert_eq!(mine.last().unwrap().done, Some(r.status.is_ok()), "job {job}");
        assert_eq!(mine.iter().filter(|p| p.done.is_some()).count(), 1, "job {job}");
    }
    // Continuous control takes many steps over 10 s: reports every 10/32 s of it.
    assert!(reports.iter().filter(|p| p.job == 0 && p.done.is_none()).count() >= 16);
}

/// A sink that fails on job 2.
struct FailsOnTwo(AtomicUsize);
impl RunSink for FailsOnTwo {
    type Observer = Quiet;
    type Error = String;
    fn start(&self, job: Job) -> Result<Quiet, String> {
        self.0.fetch_add(1, Ordering::Relaxed);
        if job.index == 2 {
            return Err(format!("no room for job {}", job.index));
        }
        Ok(Quiet)
    }
    fn finish(&self, _: Job, _: Quiet, _: &RunResult) -> Result<(), String> {
        Ok(())
    }
}

/// The sink's error ends the batch: no run starts after it (one thread: in order).
#[test]
fn a_failing_sink_stops_the_batch() {
    let p = two_outcomes();
    let sink = FailsOnTwo(AtomicUsize::new(0));
    let opts = BatchOptions { threads: Some(1), ..BatchOptions::default() };
    match run_with(&p, &opts, &|_| {}, &sink) {
        Err(StreamError::Sink { job, source }) => {
            assert_eq!((job.index, job.strategy, job.run), (2, 0, 2));
            assert_eq!(source, "no room for job 2");
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(sink.0.load(Ordering::Relaxed), 3);
}

/// Every file streamed by [`RunOutput`] has the bytes of the in-memory exporters applied to
/// [`run_all`]'s records, and nothing else is left in the directory.
#[test]
fn streamed_files_equal_the_in_memory_exporters() {
    let text = selftrig::examples::example("rigid-body-disturbed").unwrap().replace("horizon = 15.0", "horizon = 9.0").replace("count = 25", "count = 3");
    let p = from_str(&text, "disturbed.toml").unwrap();
    let dt = 0.25;
    let opts = BatchOptions { threads: Some(2), record_samples: true, grid: Some(dt), cancel: None };
    let memory = run_all(&p, &opts, &|_| {}).unwrap();
    let dir = std::env::temp_dir().join(format!("selftrig-streaming-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = RunOutput::prepare(&dir, &p, RunFiles { trajectories: true, grid: Some(dt), ..RunFiles::default() }).unwrap().0;
    let streamed = run_with(&p, &opts, &|_| {}, &out).unwrap();
    out.finish(&streamed, &[]).unwrap();
    let read = |n: &str| std::fs::read_to_string(dir.join(n)).unwrap_or_else(|e| panic!("{n}: {e}"));
    assert_eq!(read("summary.csv"), summary_csv(&memory));
    assert_eq!(read("runs.csv"), runs_csv(&memory, &p.model.states));
    let doc = serde_json::to_string_pretty(&selftrig::report::json_document(&p.name, &memory)).unwrap() + "\n";
    assert_eq!(read("results.json"), doc);
    let journal = selftrig::report::records::read_file(&dir.join("runs.jsonl")).unwrap();
    assert_eq!(journal.runs.len(), p.jobs());
    let mut expected = ["runs.csv", "summary.csv", "results.json", "runs.jsonl"].map(String::from).to_vec();
    for s in &memory {
        for i in 0..s.runs.len() {
            let (traj, grid) = (format!("trajectory-{}-{i:03}.csv", slug(&s.name)), format!("grid-{}-{i:03}.csv", slug(&s.name)));
            assert!(!s.sampled || s.samples[i].len() > 2, "{traj}");
            assert_eq!(read(&traj), samples_csv(&s.samples[i], &p.model.states), "{traj}");
            assert_eq!(read(&grid), grid_csv(&s.grids[i], &p.model.states, &p.model.inputs), "{grid}");
            expected.extend([traj, grid]);
        }
    }
    let mut names: Vec<String> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    expected.sort();
    assert_eq!(names, expected);
    let _ = std::fs::remove_dir_all(&dir);
}
