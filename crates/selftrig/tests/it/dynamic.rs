//! Girard's dynamic event triggering (`kind = "dynamic"`), against independent computations:
//!
//! - a linear loop `x' = A x + B K x_k` whose augmented state `(x, eta)`, `eta' = -lambda eta +
//!   g(x, x_k)`, is integrated here by a fixed-step classical Runge-Kutta method (step 1e-4 s)
//!   with each update located by bisection on one RK4 step from the grid point before it:
//!   update times to 1e-6 s, sampled states and `eta` to 1e-6 (relative);
//! - `theta` very large against the static custom rule of the same `g` (`gamma = -(g)`);
//! - Girard's comparison: from the same `x_k`, the dynamic rule's interval is no shorter than
//!   the static rule's (as `eta >= 0`), on every interval of a run;
//! - the final `eta` in `runs.csv`, the JSON document and `runs.jsonl`, and `eta` at every
//!   sample in the trajectory files;
//! - a quantizing network: the trigger compares with the quantized sample, as an `event` rule;
//! - every bad input of the new keys, with its full message (file:line:column and key).

use crate::support;
use selftrig::batch::{group, run_all, run_jobs, BatchOptions};
use selftrig::report::files::{RunFiles, RunOutput};
use selftrig::scenario::{Problem, StrategyKind};
use selftrig::sim::{Observer, SampleRecorder, Status};
use support::{problem, refused_in, FILE};

// ---------------------------------------------------------------- the linear loop

/// The plant `x1' = x2`, `x2' = -a x1 + 3 x2 + u`, `a = 2` in the plant and `a = 1.5` for the
/// controller, `u = K x_k = -(1 + a) x1 - 4 x2` with the nominal `a` (as in `tests/it/petc.rs`):
/// `A = [[0, 1], [-2, 3]]`, `K = [-2.5, -4]`, `A + BK` stable.
const A: [[f64; 2]; 2] = [[0.0, 1.0], [-2.0, 3.0]];
const K: [f64; 2] = [-2.5, -4.0];
const HORIZON: f64 = 6.0;
const X0: [[f64; 2]; 2] = [[1.0, 0.0], [0.3, -0.5]];
/// Girard's static margin `sigma |x|^2 - |x_k - x|^2` (the relative rule `c = 0.3`).
const SIGMA: f64 = 0.09;
const G: &str = "0.09*(x1^2 + x2^2) - ((x1_k - x1)^2 + (x2_k - x2)^2)";

fn linear_with(strategies: &str, extra: &str) -> String {
    format!(
        "name = \"linear\"\n[model]\nstates = [\"x1\", \"x2\"]\ninputs = [\"u\"]\ndynamics = [\"x2\", \"-a*x1 + 3*x2 + u\"]\n\
         [model.parameters.a]\nnominal = 1.5\nactual = 2.0\n\
         [controller]\nlaw = [\"-(1 + a)*x1 - 4*x2\"]\n\
         [simulation]\nhorizon = {HORIZON:?}\nrtol = 1e-12\natol = 1e-14\n\
         [initial_conditions]\npoints = [[1.0, 0.0], [0.3, -0.5]]\n{extra}{strategies}"
    )
}

fn linear(strategies: &str) -> String {
    linear_with(strategies, "")
}

/// A `dynamic` strategy table.
fn dynamic_table(name: &str, lambda: f64, theta: f64, eta0: f64) -> String {
    format!("[[strategy]]\nname = \"{name}\"\nkind = \"dynamic\"\ng = \"{G}\"\nlambda = {lambda:?}\ntheta = {theta:?}\neta0 = {eta0:?}\n")
}

/// `g(x, x_k) = sigma |x|^2 - |x_k - x|^2`.
fn g(x: &[f64], xk: &[f64]) -> f64 {
    let e2: f64 = x.iter().zip(xk).map(|(a, b)| (a - b) * (a - b)).sum();
    SIGMA * x.iter().map(|v| v * v).sum::<f64>() - e2
}

/// A loop the reference integrates: `x' = A x + B K x_k` (`B = [0, 1]'`), the margin `g`, the
/// horizon.
struct Plant {
    a: [[f64; 2]; 2],
    k: [f64; 2],
    g: fn(&[f64], &[f64]) -> f64,
    horizon: f64,
}

/// The loop of these tests.
const LOOP: Plant = Plant { a: A, k: K, g, horizon: HORIZON };

/// The trigger the reference integrates: `lambda`, and `theta` (`None`: the static rule,
/// an update when `g` falls to 0), on `plant`.
#[derive(Clone, Copy)]
struct Trigger {
    lambda: f64,
    theta: Option<f64>,
    plant: &'static Plant,
}

impl Trigger {
    /// The trigger of [`LOOP`].
    fn new(lambda: f64, theta: Option<f64>) -> Trigger {
        Trigger { lambda, theta, plant: &LOOP }
    }

    /// The function whose fall to 0 or below is an update: `eta + theta g`, or `g`.
    fn value(&self, z: &[f64; 3], xk: &[f64; 2]) -> f64 {
        let gv = (self.plant.g)(&z[..2], xk);
        match self.theta {
            Some(theta) => z[2] + theta * gv,
            None => gv,
        }
    }
}

/// `(x, eta)' ` of the loop with the sample `xk`.
fn field(z: &[f64; 3], xk: &[f64; 2], tr: Trigger) -> [f64; 3] {
    let (a, k) = (&tr.plant.a, &tr.plant.k);
    let u = k[0] * xk[0] + k[1] * xk[1];
    [a[0][0] * z[0] + a[0][1] * z[1], a[1][0] * z[0] + a[1][1] * z[1] + u, -tr.lambda * z[2] + (tr.plant.g)(&z[..2], xk)]
}

/// One classical RK4 step of size `h`.
fn rk4(z: &[f64; 3], xk: &[f64; 2], tr: Trigger, h: f64) -> [f64; 3] {
    let add = |a: &[f64; 3], k: &[f64; 3], s: f64| [a[0] + s * k[0], a[1] + s * k[1], a[2] + s * k[2]];
    let k1 = field(z, xk, tr);
    let k2 = field(&add(z, &k1, h / 2.0), xk, tr);
    let k3 = field(&add(z, &k2, h / 2.0), xk, tr);
    let k4 = field(&add(z, &k3, h), xk, tr);
    let mut out = *z;
    for i in 0..3 {
        out[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    out
}

/// RK4 step of the reference [s].
const DT: f64 = 1e-4;

/// The first update after `(t_k, x_k)` from `z` (`eta` in `z[2]`), before `t_end`: its time and
/// `(x, eta)` there; `None` when there is none, with `z` at `t_end`. The step is `DT`; an
/// update inside a step is found by bisection (70 halvings) on one RK4 step from its start.
fn next_update(t_k: f64, z: [f64; 3], xk: [f64; 2], tr: Trigger, t_end: f64) -> Result<(f64, [f64; 3]), [f64; 3]> {
    let (mut t, mut z) = (t_k, z);
    let mut i = 0u64;
    while t < t_end {
        i += 1;
        // The grid t_k + i DT (no accumulated sum), the last step cut at t_end.
        let t_next = (t_k + i as f64 * DT).min(t_end);
        let h = t_next - t;
        let z1 = rk4(&z, &xk, tr, h);
        if tr.value(&z1, &xk) <= 0.0 {
            let (mut lo, mut hi) = (0.0, h);
            for _ in 0..70 {
                let mid = 0.5 * (lo + hi);
                if tr.value(&rk4(&z, &xk, tr, mid), &xk) <= 0.0 {
                    hi = mid
                } else {
                    lo = mid
                }
            }
            return Ok((t + hi, rk4(&z, &xk, tr, hi)));
        }
        t = t_next;
        z = z1;
    }
    Err(z)
}

/// A run of the reference: every update `(t_k, x_k, eta(t_k))`, `t = 0` included, and the
/// final `(x, eta)`. `quantum`: the sample the controller and the trigger see is
/// `q(x(t_k))`, `q(v) = quantum round(v / quantum)` (the network's uniform quantizer).
fn reference(x0: [f64; 2], eta0: f64, tr: Trigger, quantum: Option<f64>) -> (Vec<(f64, [f64; 2], f64)>, [f64; 3]) {
    let q = |v: f64| quantum.map_or(v, |s| s * (v / s).round());
    let (mut t, mut z) = (0.0, [x0[0], x0[1], eta0]);
    let mut out = Vec::new();
    loop {
        let xk = [q(z[0]), q(z[1])];
        out.push((t, [z[0], z[1]], z[2]));
        assert!(tr.value(&z, &xk) > 0.0, "the reference cannot start at {t}");
        match next_update(t, z, xk, tr, tr.plant.horizon) {
            Ok((t1, z1)) => (t, z) = (t1, z1),
            Err(end) => return (out, end),
        }
    }
}

/// The samples of strategy `index` of `p` from `x0`, `eta` at each, and the run's result.
fn simulate(p: &Problem, index: usize, x0: &[f64]) -> (Vec<(f64, Vec<f64>, f64)>, selftrig::sim::RunResult) {
    let mut rec = EtaRecorder::default();
    let r = p.simulator().run(&p.strategies[index].strategy, x0, &mut rec);
    (rec.samples, r)
}

/// Records `(t_k, x_k, eta(t_k))`.
#[derive(Default)]
struct EtaRecorder {
    eta: Option<f64>,
    samples: Vec<(f64, Vec<f64>, f64)>,
}

impl Observer for EtaRecorder {
    fn on_eta(&mut self, _t: f64, eta: f64) {
        self.eta = Some(eta);
    }
    fn on_sample(&mut self, t: f64, x: &[f64]) {
        // NaN for a strategy of another kind (no on_eta).
        self.samples.push((t, x.to_vec(), self.eta.take().unwrap_or(f64::NAN)));
    }
}

/// Update times to 1e-6 s; sampled states and `eta` to 1e-6 of their size (plus 1e-9).
const T_TOL: f64 = 1e-6;
const X_TOL: f64 = 1e-6;

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= X_TOL * scale + 1e-9
}

fn assert_same(sim: &[(f64, Vec<f64>, f64)], exact: &[(f64, [f64; 2], f64)], what: &str) {
    assert_eq!(sim.len(), exact.len(), "{what}: {} updates simulated, {} in the reference", sim.len(), exact.len());
    for (k, ((ts, xs, es), (te, xe, ee))) in sim.iter().zip(exact).enumerate() {
        assert!((ts - te).abs() <= T_TOL, "{what}: update {k} at {ts} s, reference {te} s");
        let size = xe.iter().map(|v| v.abs()).fold(0.0, f64::max);
        assert!(xs.iter().zip(xe).all(|(a, b)| close(*a, *b, size)), "{what}: x_{k} = {xs:?}, reference {xe:?}");
        assert!(close(*es, *ee, ee.abs()), "{what}: eta(t_{k}) = {es}, reference {ee}");
    }
}

// ---------------------------------------------------------------- Girard's example

/// Girard's margin on Tabuada's loop (the built-in `girard`): `g = 0.1 x'Qx - 2 x'PBK e`,
/// `e = x_k - x`, `P = [[1, 1/4], [1/4, 1]]`, `Q = [[1/2, 1/4], [1/4, 3/2]]`, `B = [0, 1]'`,
/// `K = [1, -4]`.
fn girard_g(x: &[f64], xk: &[f64]) -> f64 {
    let (x1, x2, e1, e2) = (x[0], x[1], xk[0] - x[0], xk[1] - x[1]);
    0.1 * (0.5 * x1 * x1 + 0.5 * x1 * x2 + 1.5 * x2 * x2) - 2.0 * (0.25 * x1 + x2) * (e1 - 4.0 * e2)
}

const GIRARD: Plant = Plant { a: [[0.0, 1.0], [-2.0, 3.0]], k: [1.0, -4.0], g: girard_g, horizon: 10.0 };

/// The built-in `girard` from its 30 states on `|x| = 10`: the static rule's and the dynamic
/// rule's updates (times to 1e-6 s, states to 1e-6 of their size) are the reference's, and
/// the dynamic rule updates less often in every run. The update counts are the figures the
/// book quotes (docs/src/reference/scenario.md, `dynamic`).
#[test]
fn girards_example_static_and_dynamic_against_the_reference() {
    let p = problem(selftrig::examples::example("girard").unwrap());
    assert_eq!((p.initial_conditions.len(), p.strategies[0].name.as_str(), p.strategies[1].name.as_str()), (30, "static", "dynamic"));
    let mut counts = [0usize; 2];
    for x0 in &p.initial_conditions {
        assert!((x0[0].hypot(x0[1]) - 10.0).abs() < 1e-12, "{x0:?}");
        let mut per_run = [0usize; 2];
        for (index, theta) in [(0, None), (1, Some(1.0))] {
            let (exact, _) = reference([x0[0], x0[1]], 0.0, Trigger { lambda: 1.0, theta, plant: &GIRARD }, None);
            let (sim, r) = simulate(&p, index, x0);
            assert!(r.status.is_ok(), "{:?}", r.status);
            let what = format!("{} from {x0:?}", p.strategies[index].name);
            assert_eq!(sim.len(), exact.len(), "{what}: {} updates simulated, {} in the reference", sim.len(), exact.len());
            for (k, ((ts, xs, _), (te, xe, _))) in sim.iter().zip(&exact).enumerate() {
                let size = xe.iter().map(|v| v.abs()).fold(0.0, f64::max);
                assert!((ts - te).abs() <= T_TOL, "{what}: update {k} at {ts} s, reference {te} s");
                assert!(xs.iter().zip(xe).all(|(a, b)| close(*a, *b, size)), "{what}: x_{k} = {xs:?}, reference {xe:?}");
            }
            // `updates` as the run's report counts them: every sample, t = 0 included.
            per_run[index] = sim.len();
        }
        assert!(per_run[1] < per_run[0], "from {x0:?}: dynamic {} updates, static {}", per_run[1], per_run[0]);
        counts[0] += per_run[0];
        counts[1] += per_run[1];
    }
    // 56.07 and 18.67 updates a run on average (the book quotes them): the sums of the 30 runs.
    assert_eq!(counts, [1682, 560], "updates of the static and the dynamic rule over the 30 runs");
}

/// The settings of the tests: `(lambda, theta, eta0)`.
const CASES: [(f64, f64, f64); 3] = [(0.5, 1.0, 0.0), (2.0, 5.0, 0.0), (0.5, 1.0, 0.3)];

fn cases_text() -> String {
    CASES.iter().enumerate().map(|(i, (l, th, e))| dynamic_table(&format!("d{i}"), *l, *th, *e)).collect()
}

#[test]
fn updates_states_and_eta_are_those_of_an_independent_integration() {
    let p = problem(&linear(&cases_text()));
    assert!(p.strategies.iter().all(|s| s.kind == StrategyKind::Dynamic));
    for x0 in X0 {
        for (index, &(lambda, theta, eta0)) in CASES.iter().enumerate() {
            let (exact, end) = reference(x0, eta0, Trigger::new(lambda, Some(theta)), None);
            // Enough updates that the test means something, and eta not reset (it is not 0
            // at every update).
            assert!(exact.len() > 8, "{} updates", exact.len());
            assert!(exact.iter().skip(1).any(|u| u.2 > 1e-3), "{exact:?}");
            let (samples, r) = simulate(&p, index, &x0);
            let what = format!("case {index} from {x0:?}");
            assert!(r.status.is_ok(), "{what}: {:?}", r.status);
            assert_same(&samples, &exact, &what);
            let eta = r.eta.expect("a dynamic run has its eta");
            assert!(close(eta, end[2], end[2].abs()), "{what}: final eta {eta}, reference {}", end[2]);
            assert!(r.final_state.iter().zip(&end).all(|(a, b)| close(*a, *b, 1.0)), "{what}: {:?} vs {end:?}", r.final_state);
        }
    }
}

#[test]
fn a_very_large_theta_is_the_static_rule() {
    // theta = 1e9: eta / theta is below 1e-9, the update times those of the custom rule
    // gamma = -g (which fires when g falls to 0), to 1e-7 s; and those of the reference's
    // static rule.
    let text =
        linear(&format!("{}[[strategy]]\nname = \"static\"\nkind = \"event\"\nrule = \"custom\"\ngamma = \"-({G})\"\n", dynamic_table("large", 0.5, 1e9, 0.0)));
    let p = problem(&text);
    for x0 in X0 {
        let (dynamic, rd) = simulate(&p, 0, &x0);
        let (stat, rs) = simulate(&p, 1, &x0);
        assert!(rd.status.is_ok() && rs.status.is_ok());
        assert_eq!(dynamic.len(), stat.len(), "from {x0:?}");
        for (k, (d, s)) in dynamic.iter().zip(&stat).enumerate() {
            assert!((d.0 - s.0).abs() < 1e-7, "update {k}: {} (theta = 1e9) vs {} (static)", d.0, s.0);
        }
        let (exact, _) = reference(x0, 0.0, Trigger::new(0.5, None), None);
        let times: Vec<f64> = stat.iter().map(|s| s.0).collect();
        assert_eq!(times.len(), exact.len());
        assert!(times.iter().zip(&exact).all(|(a, b)| (a - b.0).abs() <= T_TOL), "{times:?}\n{exact:?}");
    }
}

#[test]
fn dynamic_intervals_are_no_shorter_than_the_static_ones_from_the_same_sample() {
    // Girard (2015): eta(t) >= 0 when eta0 >= 0, so eta + theta g <= 0 implies g <= 0: from
    // the same (t_k, x_k) the static rule has updated at or before. Checked on every
    // interval of the runs, the static interval from the reference.
    let p = problem(&linear(&cases_text()));
    for x0 in X0 {
        for (index, &(lambda, _, _)) in CASES.iter().enumerate() {
            let (samples, r) = simulate(&p, index, &x0);
            assert!(r.status.is_ok());
            let mut longer = 0;
            for w in samples.windows(2) {
                let (t_k, xk, eta) = (&w[0].0, [w[0].1[0], w[0].1[1]], w[0].2);
                assert!(eta >= -1e-12, "eta = {eta} < 0 at {t_k}");
                let stat = Trigger::new(lambda, None);
                let (t_static, _) = next_update(*t_k, [xk[0], xk[1], 0.0], xk, stat, HORIZON + 10.0).expect("a static update");
                let (h_dyn, h_static) = (w[1].0 - t_k, t_static - t_k);
                assert!(h_dyn >= h_static - T_TOL, "case {index} from {x0:?} at {t_k}: dynamic {h_dyn} < static {h_static}");
                longer += usize::from(h_dyn > h_static + 1e-3);
            }
            assert!(longer > 0, "case {index}: no interval is longer than the static one: the comparison is void");
            // Over the horizon, on this loop, fewer updates than the static rule from x0 too.
            let (stat, _) = reference(x0, 0.0, Trigger::new(lambda, None), None);
            assert!(samples.len() < stat.len(), "case {index}: {} dynamic updates, {} static", samples.len(), stat.len());
        }
    }
}

#[test]
fn a_trigger_that_fires_at_the_sample_ends_the_run_zeno() {
    let p = problem(&linear(&format!("[[strategy]]\nkind = \"dynamic\"\ng = \"-1\"\nlambda = 1.0\ntheta = 2.0\n{}", dynamic_table("girard", 1.0, 2.0, 0.0))));
    let (_, r) = simulate(&p, 0, &X0[0]);
    match r.status {
        Status::Zeno { t, reason } => {
            assert_eq!(t, 0.0);
            assert_eq!(reason, "eta + theta g = -2 <= 0 at the sample instant (eta = 0, g(x_k, x_k) = -1, theta = 2): the dynamic rule fires at once");
        }
        other => panic!("{other:?}"),
    }
    // At the origin g = 0 and eta0 = 0: eta + theta g = 0 fires at once.
    let (_, r) = simulate(&p, 1, &[0.0, 0.0]);
    assert!(matches!(&r.status, Status::Zeno { t, reason } if *t == 0.0 && reason.starts_with("eta + theta g = 0 <= 0")), "{:?}", r.status);
}

#[test]
fn on_a_quantizing_network_the_trigger_compares_with_the_sample_sent() {
    // No delay, no loss: the controller and the trigger see q(x(t_k)), q the uniform
    // quantizer of step 1e-3; the reference does the same.
    let (lambda, theta) = (0.5, 1.0);
    let net = "[network]\ndelay = 0.0\nquantization = { step = 0.001 }\n";
    let p = problem(&linear_with(&dynamic_table("d", lambda, theta, 0.0), net));
    let plain = problem(&linear(&dynamic_table("d", lambda, theta, 0.0)));
    let network = p.network.as_ref().unwrap();
    for x0 in X0 {
        let mut rec = EtaRecorder::default();
        let r = p.simulator().run_on_network(&p.strategies[0].strategy, &x0, &mut rec, &Default::default(), Some((network, 0)));
        assert!(r.status.is_ok(), "{:?}", r.status);
        let tr = Trigger::new(lambda, Some(theta));
        let (exact, end) = reference(x0, 0.0, tr, Some(0.001));
        // The observer sees the state measured (before quantization), as the reference's x.
        assert_same(&rec.samples, &exact, &format!("quantized from {x0:?}"));
        assert!(close(r.eta.unwrap(), end[2], end[2].abs()));
        // The quantizer moves the updates by more than the tolerance: the test has teeth.
        let (unquantized, _) = simulate(&plain, 0, &x0);
        let moved = unquantized.iter().zip(&exact).any(|(a, b)| (a.0 - b.0).abs() > 100.0 * T_TOL) || unquantized.len() != exact.len();
        assert!(moved, "the quantizer changed nothing");
    }
}

// ---------------------------------------------------------------- outputs

/// The fields of a CSV line (no quoting in these files).
fn fields(line: &str) -> Vec<&str> {
    line.split(',').collect()
}

#[test]
fn the_final_eta_is_in_runs_csv_the_json_and_the_journal_and_eta_in_the_trajectories() {
    let (lambda, theta, eta0) = (0.5, 1.0, 0.3);
    let text =
        linear(&format!("{}[[strategy]]\nname = \"event\"\nkind = \"event\"\nrule = \"relative\"\nc = 0.3\n", dynamic_table("girard", lambda, theta, eta0)));
    let p = problem(&text);
    let exact: Vec<_> = X0.iter().map(|x0| reference(*x0, eta0, Trigger::new(lambda, Some(theta)), None)).collect();
    let dir = std::env::temp_dir().join(format!("selftrig-dynamic-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let files = RunFiles { trajectories: true, grid: Some(0.5), ..RunFiles::default() };
    let (mut out, _) = RunOutput::prepare(&dir, &p, files).unwrap();
    let opts = BatchOptions { threads: Some(1), ..BatchOptions::default() };
    let new = run_jobs(&p, &out.to_do(), &opts, &|_| {}, &out).unwrap();
    let results = group(&p, out.all_runs(new).into_values().collect());
    out.finish(&results, &[]).unwrap();
    let read = |name: &str| std::fs::read_to_string(dir.join(name)).unwrap();

    // runs.csv: a column `eta`, the dynamic runs' final eta, empty for the event rule's.
    let runs = read("runs.csv");
    let lines: Vec<&str> = runs.lines().collect();
    let header = fields(lines[0]);
    let col = header.iter().position(|h| *h == "eta").expect("an eta column");
    assert_eq!(header[col - 1], "t_end", "{header:?}");
    for (i, (_, end)) in exact.iter().enumerate() {
        let row = fields(lines[1 + i]);
        assert_eq!(row[0], "girard");
        let eta: f64 = row[col].parse().unwrap();
        assert!(close(eta, end[2], end[2].abs()), "runs.csv: eta {eta}, reference {}", end[2]);
        assert_eq!(fields(lines[3 + i])[col], "", "the event rule's row has no eta");
    }

    // results.json: `eta` in the dynamic runs only.
    let doc: serde_json::Value = serde_json::from_str(&read("results.json")).unwrap();
    for (i, (_, end)) in exact.iter().enumerate() {
        let eta = doc["strategies"][0]["runs"][i]["eta"].as_f64().expect("eta in the JSON");
        assert!(close(eta, end[2], end[2].abs()), "results.json: eta {eta}, reference {}", end[2]);
        assert!(doc["strategies"][1]["runs"][i].get("eta").is_none());
    }

    // runs.jsonl: the journal keeps eta (a resumed or merged batch has it).
    let journal = read("runs.jsonl");
    assert_eq!(journal.lines().filter(|l| l.contains("\"eta\":")).count(), 2, "{journal}");

    // The trajectories: eta(t_k) at every sample, last column.
    for (i, (samples, _)) in exact.iter().enumerate() {
        let traj = read(&format!("trajectory-girard-{i:03}.csv"));
        let lines: Vec<&str> = traj.lines().collect();
        assert_eq!(lines[0], "t,x1,x2,eta");
        assert_eq!(lines.len() - 1, samples.len());
        for (line, (t, _, eta)) in lines[1..].iter().zip(samples) {
            let v: Vec<f64> = fields(line).iter().map(|f| f.parse().unwrap()).collect();
            assert!((v[0] - t).abs() <= T_TOL && close(v[3], *eta, eta.abs()), "{line} vs ({t}, {eta})");
        }
        assert_eq!(read(&format!("trajectory-event-{i:03}.csv")).lines().next(), Some("t,x1,x2"));
    }
    // `plot DIR` reads them back with the states only.
    let data = selftrig::report::read::read_run_dir(&dir, 2).unwrap();
    assert_eq!(data.states, ["x1", "x2"]);
    assert_eq!(data.traces[0][0].samples.len(), exact[0].0.len());
    assert!(data.traces[0][0].samples.iter().all(|(_, x)| x.len() == 2));
    std::fs::remove_dir_all(&dir).unwrap();

    // Without a dynamic strategy: no eta anywhere.
    let p = problem(&linear("[[strategy]]\nname = \"event\"\nkind = \"event\"\nrule = \"relative\"\nc = 0.3\n"));
    let r = run_all(&p, &opts, &|_| {}).unwrap();
    assert!(!selftrig::report::runs_csv(&r, &p.model.states).lines().next().unwrap().split(',').any(|h| h == "eta"));
    assert!(!serde_json::to_string(&selftrig::report::json_document(&p.name, &r)).unwrap().contains("\"eta\""));
    assert!(r[0].runs.iter().all(|run| run.eta.is_none()));
}

#[test]
fn check_describes_the_kind_and_the_proofs_pass_it_by() {
    use selftrig::certify::{certify, CertifyOptions};
    let p = problem(&linear(&dynamic_table("girard", 0.5, 1.0, 0.25)));
    let text = selftrig::report::describe(&p, std::path::Path::new(FILE));
    let line = format!(
        "    girard [dynamic]: dynamic event-triggered (Girard 2015): eta' = -0.5 eta + g, eta(0) = 0.25, an update when eta + 1 g falls through 0, g = `{G}`\n"
    );
    assert!(text.ends_with(&line), "{text}");
    let o = CertifyOptions { max_boxes: 50, threads: Some(1), ..CertifyOptions::new(1.0) };
    let r = certify(&p, &o).unwrap();
    assert!(r.strategies.is_empty());
    assert!(r.skipped[0].reason.starts_with("kind `dynamic` is not certified"), "{}", r.skipped[0].reason);
    let v = selftrig::verify::verify(&p, &selftrig::verify::VerifyOptions { samples: 0, paths: 0, seed: 1, threads: Some(1) }, &|| {}).unwrap();
    assert!(v[0].note.as_deref().is_some_and(|n| n.contains("kind `dynamic`")), "{:?}", v[0].note);
    assert!(v.iter().all(|s| s.ok()));
}

// ---------------------------------------------------------------- errors

fn refused(strategy: &str, needle: &str, key: &str, message: &str) {
    refused_in(&linear(&format!("[[strategy]]\nname = \"ok\"\nkind = \"periodic\"\nperiod = 0.1\n[[strategy]]\n{strategy}\n")), needle, key, message);
}

const GOOD_G: &str = "g = \"0.09*(x1^2 + x2^2) - (x1_k - x1)^2\"";

#[test]
fn bad_numbers_are_refused_naming_the_key() {
    let table = |lambda: &str, theta: &str, eta0: &str| format!("kind = \"dynamic\"\n{GOOD_G}\nlambda = {lambda}\ntheta = {theta}\neta0 = {eta0}");
    for (v, shown) in [("0.0", "0"), ("-1.0", "-1"), ("inf", "inf"), ("nan", "NaN")] {
        let positive = format!("must be a positive finite number, got {shown}");
        refused(&table(v, "1.0", "0.0"), &format!("lambda = |{v}"), "strategy[1].lambda", &positive);
        refused(&table("1.0", v, "0.0"), &format!("theta = |{v}"), "strategy[1].theta", &positive);
    }
    for (v, shown) in [("-0.5", "-0.5"), ("inf", "inf"), ("nan", "NaN")] {
        refused(&table("1.0", "1.0", v), &format!("eta0 = |{v}"), "strategy[1].eta0", &format!("must be a non-negative finite number, got {shown}"));
    }
    refused(&table("\"1\"", "1.0", "0.0"), "lambda = |\"1\"", "strategy[1].lambda", "invalid type: string \"1\", expected f64");
}

#[test]
fn missing_keys_and_keys_of_other_kinds_are_refused() {
    for (key, body) in
        [("g", "lambda = 1.0\ntheta = 1.0".to_string()), ("lambda", format!("{GOOD_G}\ntheta = 1.0")), ("theta", format!("{GOOD_G}\nlambda = 1.0"))]
    {
        refused(&format!("kind = \"dynamic\"\n{body}"), "|", &format!("strategy[1].{key}"), &format!("kind `dynamic` needs the key `{key}`"));
    }
    let ok = format!("kind = \"dynamic\"\n{GOOD_G}\nlambda = 1.0\ntheta = 1.0");
    refused(&format!("{ok}\nc = 0.3"), "c = |0.3", "strategy[1].c", "the key `c` does not apply to kind `dynamic` (it takes: g, lambda, theta, eta0)");
    refused(
        &format!("{ok}\nrule = \"relative\""),
        "rule = |\"relative\"",
        "strategy[1].rule",
        "the key `rule` does not apply to kind `dynamic` (it takes: g, lambda, theta, eta0)",
    );
    refused(
        "kind = \"event\"\nrule = \"relative\"\nc = 0.3\ntheta = 2.0",
        "theta = |2.0",
        "strategy[1].theta",
        "the key `theta` does not apply to kind `event` (it takes: rule, c, delta, gamma, Q)",
    );
    refused(
        "kind = \"petc\"\nperiod = 0.1\nheartbeat = 3\nrule = \"relative\"\nc = 0.3\neta0 = 0.0",
        "eta0 = |0.0",
        "strategy[1].eta0",
        "the key `eta0` does not apply to kind `petc` (it takes: period, heartbeat, rule, c, delta, gamma, Q)",
    );
    refused("kind = \"dynamc\"", "kind = |\"dynamc\"", "strategy[1].kind", "unknown kind `dynamc`; expected one of continuous, periodic, event, petc, dynamic, robust, lebesgue-stc, model-prediction, homogeneous, iss-gronwall, isochronous, region-table");
}

#[test]
fn a_bad_g_is_refused_at_its_position_naming_what_it_may_use() {
    let table = |g: &str| format!("kind = \"dynamic\"\ng = \"{g}\"\nlambda = 1.0\ntheta = 1.0");
    let may_use = "g may use: x1, x2, x1_k, x2_k, a";
    // An unknown name: at the name, inside the string.
    refused(
        &table("0.09*x1^2 - (y_k - x1)^2"),
        "(|y_k",
        "strategy[1].g",
        &format!("unknown variable `y_k` at column 14 in `0.09*x1^2 - (y_k - x1)^2`\n    0.09*x1^2 - (y_k - x1)^2\n                 ^\n    {may_use}"),
    );
    // Not an expression.
    refused(&table("x1 +* 2"), "x1 +|* 2", "strategy[1].g", "expected an operand, found `*` at column 5 in `x1 +* 2`\n    x1 +* 2\n        ^");
    refused(&table(""), "g = \"|\"", "strategy[1].g", "unexpected end of expression at column 1 in ``\n    \n    ^");
    // Not a string.
    refused("kind = \"dynamic\"\ng = 1.0\nlambda = 1.0\ntheta = 1.0", "g = |1.0", "strategy[1].g", "invalid type: floating point `1.0`, expected a string");
    // A parameter named like a state at the last sample is ambiguous in g.
    let text = linear(&format!("[[strategy]]\nname = \"ok\"\nkind = \"periodic\"\nperiod = 0.1\n[[strategy]]\n{}\n", table("x1 - x1_k")))
        .replace("[model.parameters.a]", "[model.parameters.x1_k]\nnominal = 0.0\n[model.parameters.a]");
    refused_in(
        &text,
        "g = |\"x1 - x1_k\"",
        "strategy[1].g",
        "a parameter is named `x1_k`, which in `g` means the state `x1` at the last sample: rename the parameter",
    );
}

#[test]
fn a_sample_recorder_sees_the_samples_of_a_dynamic_run() {
    // The plain recorder (no on_eta) is unaffected by the eta reports.
    let p = problem(&linear(&dynamic_table("d", 0.5, 1.0, 0.0)));
    let mut rec = SampleRecorder::default();
    let r = p.simulator().run(&p.strategies[0].strategy, &X0[0], &mut rec);
    assert_eq!(rec.samples.len() as u64, r.updates);
}
