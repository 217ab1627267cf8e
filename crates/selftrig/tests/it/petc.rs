//! Periodic event-triggered control (`kind = "petc"`) and the quadratic event rule
//! (`rule = "quadratic"`), against independent computations:
//!
//! - a linear loop `x' = A x + B u`, `u = K x_k`, whose PETC updates (times and sampled
//!   states) are computed exactly with the discrete-time map of the augmented system
//!   `[x; x_k]' = [A BK; 0 0] [x; x_k]` over one period, `E = exp(M h)` by a
//!   scaling-and-squaring Taylor series written here;
//! - `kind = "event"` with a quadratic rule against the exact first crossing of the relative
//!   rule it is equivalent to (bisection on the same matrix exponential);
//! - every bad input of the new keys, with its full message (file:line:column and key).

use crate::support;
use selftrig::scenario::{Problem, StrategyKind};
use selftrig::sim::SampleRecorder;
use support::{problem, refused_in};

// ---------------------------------------------------------------- the linear loop

/// The plant `x1' = x2`, `x2' = -a x1 + 3 x2 + u` with `a = 2` in the plant (actual) and
/// `a = 1.5` for the controller (nominal), `u = K x_k = -(1 + a) x1 - 4 x2` with the nominal
/// `a`: so `A = [[0, 1], [-2, 3]]`, `B = [0; 1]`, `K = [-2.5, -4]`, `A + BK` stable
/// (eigenvalues of `[[0, 1], [-4.5, -1]]`).
const A: [[f64; 2]; 2] = [[0.0, 1.0], [-2.0, 3.0]];
const K: [f64; 2] = [-2.5, -4.0];
const HORIZON: f64 = 6.0;
const X0: [[f64; 2]; 2] = [[1.0, 0.0], [0.3, -0.5]];

/// The scenario of the linear loop with the strategy tables `strategies`.
fn linear(strategies: &str) -> String {
    format!(
        "name = \"linear\"\n[model]\nstates = [\"x1\", \"x2\"]\ninputs = [\"u\"]\ndynamics = [\"x2\", \"-a*x1 + 3*x2 + u\"]\n\
         [model.parameters.a]\nnominal = 1.5\nactual = 2.0\n\
         [controller]\nlaw = [\"-(1 + a)*x1 - 4*x2\"]\n\
         [simulation]\nhorizon = {HORIZON:?}\nrtol = 1e-13\natol = 1e-15\n\
         [initial_conditions]\npoints = [[1.0, 0.0], [0.3, -0.5]]\n{strategies}"
    )
}

type Mat = Vec<Vec<f64>>;

fn mat_mul(a: &Mat, b: &Mat) -> Mat {
    let n = a.len();
    (0..n).map(|i| (0..n).map(|j| (0..n).map(|k| a[i][k] * b[k][j]).sum()).collect()).collect()
}

fn mat_vec(a: &Mat, v: &[f64]) -> Vec<f64> {
    a.iter().map(|r| r.iter().zip(v).map(|(x, y)| x * y).sum()).collect()
}

/// `exp(M t)` by scaling and squaring: `exp(M t) = exp(M t / 2^s)^(2^s)` with `s` such that
/// `|M t / 2^s|_inf <= 1/4`, and `exp` of the scaled matrix by its Taylor series to 30 terms
/// (the remainder below `(1/4)^31 / 31!`, far under rounding).
fn expm(m: &Mat, t: f64) -> Mat {
    let n = m.len();
    let norm = m.iter().map(|r| r.iter().map(|v| v.abs()).sum::<f64>()).fold(0.0, f64::max) * t.abs();
    let s = if norm > 0.25 { (norm / 0.25).log2().ceil() as i32 } else { 0 };
    let scale = t / 2f64.powi(s);
    let x: Mat = m.iter().map(|r| r.iter().map(|v| v * scale).collect()).collect();
    let eye: Mat = (0..n).map(|i| (0..n).map(|j| f64::from(u8::from(i == j))).collect()).collect();
    let (mut sum, mut term) = (eye.clone(), eye);
    for k in 1..=30 {
        term = mat_mul(&term, &x).into_iter().map(|r| r.into_iter().map(|v| v / k as f64).collect()).collect();
        for (sr, tr) in sum.iter_mut().zip(&term) {
            for (a, b) in sr.iter_mut().zip(tr) {
                *a += b;
            }
        }
    }
    for _ in 0..s {
        sum = mat_mul(&sum, &sum);
    }
    sum
}

/// The augmented matrix `M = [A BK; 0 0]` of `[x; x_k]` (`B = [0; 1]`).
fn augmented() -> Mat {
    vec![vec![A[0][0], A[0][1], 0.0, 0.0], vec![A[1][0], A[1][1], K[0], K[1]], vec![0.0; 4], vec![0.0; 4]]
}

/// An event rule as the exact computation evaluates it: `g(x, x_k)`, firing at a check when
/// `g > 0`.
type Rule = dyn Fn(&[f64], &[f64]) -> f64;

/// `|x_k - x|^2 - c^2 |x|^2`.
fn relative(c: f64) -> impl Fn(&[f64], &[f64]) -> f64 {
    move |x, xk| {
        let e2: f64 = x.iter().zip(xk).map(|(a, b)| (a - b) * (a - b)).sum();
        e2 - c * c * x.iter().map(|v| v * v).sum::<f64>()
    }
}

/// The PETC updates `(t_k, x_k)` from `x0`, `t_k = 0` included, computed with the exact map
/// `E = exp(M h)` of one period: from `[x_k; x_k]` at `t_k`, `[x; x_k]` at `t_k + i h` is
/// `E^i [x_k; x_k]`; the update is at the first `i >= 1` with `g > 0` or at `i = kbar`; a
/// check at or after the horizon is not made. Also the smallest `|g|` at a check, relative to
/// `|x|^2`, so that a test can see no decision was borderline.
fn exact_petc(x0: &[f64], h: f64, kbar: u64, g: &Rule) -> (Vec<(f64, Vec<f64>)>, f64) {
    let e = expm(&augmented(), h);
    let mut out = vec![(0.0, x0.to_vec())];
    let mut margin = f64::INFINITY;
    let (mut t, mut xk) = (0.0_f64, x0.to_vec());
    'run: loop {
        let mut z: Vec<f64> = xk.iter().chain(&xk).copied().collect();
        for i in 1..=kbar {
            z = mat_vec(&e, &z);
            let t_check = t + i as f64 * h;
            if t_check >= HORIZON {
                break 'run;
            }
            let value = g(&z[..2], &xk);
            margin = margin.min(value.abs() / z[..2].iter().map(|v| v * v).sum::<f64>());
            if value > 0.0 || i == kbar {
                t = t_check;
                xk = z[..2].to_vec();
                out.push((t, xk.clone()));
                continue 'run;
            }
        }
        unreachable!("the heartbeat ends every interval");
    }
    (out, margin)
}

/// The samples of strategy `index` of `p` from `x0`, and the run's status word.
fn simulate(p: &Problem, index: usize, x0: &[f64]) -> (Vec<(f64, Vec<f64>)>, &'static str) {
    let mut rec = SampleRecorder::default();
    let r = p.simulator().run(&p.strategies[index].strategy, x0, &mut rec);
    (rec.samples, r.status.word())
}

/// Relative tolerance of a sampled state against the exact map: the integrator runs with
/// `rtol = 1e-13`, `atol = 1e-15` over 6 s; 1e-9 leaves a wide margin for its global error.
const STATE_TOL: f64 = 1e-9;

/// The simulated samples equal the exact ones: the same number of updates, times to 1e-12
/// (each `t_k + i h` is computed the same way by both), states to [`STATE_TOL`] of `|x_k|`
/// (plus 1e-12 absolute, as the loop decays).
fn assert_same(sim: &[(f64, Vec<f64>)], exact: &[(f64, Vec<f64>)], what: &str) {
    assert_eq!(sim.len(), exact.len(), "{what}: {} updates simulated, {} exact\n{sim:?}\n{exact:?}", sim.len(), exact.len());
    for (k, ((ts, xs), (te, xe))) in sim.iter().zip(exact).enumerate() {
        assert!((ts - te).abs() <= 1e-12, "{what}: update {k} at {ts} s, exact {te} s");
        let err = xs.iter().zip(xe).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
        let size = xe.iter().map(|v| v * v).sum::<f64>().sqrt();
        assert!(err <= STATE_TOL * size + 1e-12, "{what}: x_{k} = {xs:?}, exact {xe:?} (error {err:e})");
    }
}

/// Every update is a whole number `i` of periods after the one before, `1 <= i <= kbar`, to
/// 1e-12 s.
fn assert_on_grid(samples: &[(f64, Vec<f64>)], h: f64, kbar: u64, what: &str) {
    for w in samples.windows(2) {
        let gap = w[1].0 - w[0].0;
        let i = (gap / h).round();
        assert!((gap - i * h).abs() <= 1e-12, "{what}: {gap} s between updates is not a multiple of {h}");
        assert!(i >= 1.0 && i <= kbar as f64, "{what}: {i} periods between updates (heartbeat {kbar})");
    }
}

/// `Q` over `z = [x; x_k]` as TOML, from its rows.
fn toml_matrix(q: &[[f64; 4]; 4]) -> String {
    let rows: Vec<String> = q.iter().map(|r| format!("[{}]", r.iter().map(|v| format!("{v:?}")).collect::<Vec<_>>().join(", "))).collect();
    format!("[{}]", rows.join(", "))
}

/// The `Q` of the relative rule `|x_k - x|^2 - c^2 |x|^2 = z' Q z`, `z = [x; x_k]`:
/// `[[(1 - c^2) I, -I], [-I, I]]`; `skew` moves the off-diagonal blocks to `[[.., -2I], [0, ..]]`
/// (not symmetric, the same form).
fn relative_q(c: f64, skew: bool) -> [[f64; 4]; 4] {
    let d = 1.0 - c * c;
    let (up, low) = if skew { (-2.0, 0.0) } else { (-1.0, -1.0) };
    [[d, 0.0, up, 0.0], [0.0, d, 0.0, up], [low, 0.0, 1.0, 0.0], [0.0, low, 0.0, 1.0]]
}

const C: f64 = 0.3;
const H: f64 = 0.05;
const KBAR: u64 = 20;

fn petc_table(name: &str, rule: &str) -> String {
    format!("[[strategy]]\nname = \"{name}\"\nkind = \"petc\"\nperiod = {H:?}\nheartbeat = {KBAR}\n{rule}\n")
}

#[test]
fn petc_updates_are_those_of_the_exact_discrete_map() {
    let text = linear(
        &[
            petc_table("relative", &format!("rule = \"relative\"\nc = {C:?}")),
            petc_table("quadratic", &format!("rule = \"quadratic\"\nQ = {}", toml_matrix(&relative_q(C, false)))),
            petc_table("skew", &format!("rule = \"quadratic\"\nQ = {}", toml_matrix(&relative_q(C, true)))),
        ]
        .concat(),
    );
    let p = problem(&text);
    assert!(p.strategies.iter().all(|s| s.kind == StrategyKind::Petc));
    for x0 in X0 {
        let (exact, margin) = exact_petc(&x0, H, KBAR, &relative(C));
        // No check is within rounding of the rule's threshold: the decisions are sharp.
        assert!(margin > 1e-6, "a borderline check: relative margin {margin:e}");
        // The rule fires before the heartbeat and the loop is not periodic: a real test.
        let gaps: Vec<f64> = exact.windows(2).map(|w| ((w[1].0 - w[0].0) / H).round()).collect();
        assert!(gaps.iter().any(|&i| i > 1.0 && i < KBAR as f64) && gaps.windows(2).any(|w| w[0] != w[1]), "{gaps:?}");
        assert!(exact.len() > 10, "{} updates", exact.len());
        for (index, name) in ["relative", "quadratic", "skew"].iter().enumerate() {
            let (samples, status) = simulate(&p, index, &x0);
            assert_eq!(status, "ok");
            let what = format!("{name} from {x0:?}");
            assert_on_grid(&samples, H, KBAR, &what);
            assert_same(&samples, &exact, &what);
        }
    }
}

#[test]
fn the_heartbeat_forces_an_update_when_the_rule_never_fires() {
    // A Lebesgue threshold the (stable) loop never reaches, and Q = -I (z'Qz = -|z|^2 < 0):
    // neither rule fires, every update is the heartbeat's, kbar = 3 periods of 0.1 s apart.
    let kbar = 3;
    let minus_eye = "[[-1.0, 0.0, 0.0, 0.0], [0.0, -1.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [0.0, 0.0, 0.0, -1.0]]";
    let table = |name: &str, rule: &str| format!("[[strategy]]\nname = \"{name}\"\nkind = \"petc\"\nperiod = 0.1\nheartbeat = {kbar}\n{rule}\n");
    let text =
        linear(&[table("lebesgue", "rule = \"lebesgue\"\ndelta = 10.0"), table("quadratic", &format!("rule = \"quadratic\"\nQ = {minus_eye}"))].concat());
    let p = problem(&text);
    for x0 in X0 {
        // The exact run of the Lebesgue rule |x_k - x|^2 - 100 > 0: it never fires, so every
        // gap is the heartbeat's (and Q = -I gives the same run).
        let lebesgue = |x: &[f64], xk: &[f64]| x.iter().zip(xk).map(|(a, b)| (a - b) * (a - b)).sum::<f64>() - 100.0;
        let (exact, _) = exact_petc(&x0, 0.1, kbar, &lebesgue);
        assert_eq!(exact, exact_petc(&x0, 0.1, kbar, &|_, _| -1.0).0);
        assert!(exact.len() >= 19, "{exact:?}");
        for index in 0..2 {
            let (samples, status) = simulate(&p, index, &x0);
            assert_eq!(status, "ok");
            assert_same(&samples, &exact, &format!("strategy {index} from {x0:?}"));
            for (k, (t, _)) in samples.iter().enumerate() {
                assert!((t - k as f64 * 0.3).abs() < 1e-12, "update {k} at {t}");
            }
        }
    }
}

#[test]
fn a_heartbeat_of_one_is_periodic_sampling_bit_for_bit_with_disturbances_and_a_network() {
    // Three states, a parameter, a disturbance profile and a lossy, delayed, quantized
    // network: PETC with kbar = 1 takes every check as an update, which is periodic sampling.
    let text = "name = \"three\"\n[model]\nstates = [\"x\", \"y\", \"z\"]\ninputs = [\"u\", \"v\"]\ndisturbances = [\"w\"]\n\
        dynamics = [\"y + w\", \"-b*x + u\", \"x*y - z + v\"]\n[model.parameters.b]\nnominal = 1.0\nactual = 1.3\n\
        [controller]\nlaw = [\"-x - 2*y\", \"-x*y\"]\n[disturbances.w]\nbound = 0.1\nprofile = [{ from = 0.3, to = 0.9, value = 0.1 }]\n\
        [simulation]\nhorizon = 3.0\n[initial_conditions]\npoints = [[1.0, -0.5, 0.2]]\n\
        [network]\ndelay = { min = 0.0, max = 0.004 }\ndropout = { p = 0.3, max_consecutive = 2 }\nquantization = { step = 0.001 }\nseed = 5\n\
        [[strategy]]\nname = \"periodic\"\nkind = \"periodic\"\nperiod = 0.02\n\
        [[strategy]]\nname = \"petc\"\nkind = \"petc\"\nperiod = 0.02\nheartbeat = 1\nrule = \"custom\"\ngamma = \"-1\"\n";
    let p = problem(text);
    let net = p.network.as_ref().expect("a network");
    let run = |i: usize| {
        let mut rec = SampleRecorder::default();
        let r = p.simulator().run_on_network(&p.strategies[i].strategy, &p.initial_conditions[0], &mut rec, &Default::default(), Some((net, 0)));
        (rec.samples, r)
    };
    let (periodic, rp) = run(0);
    let (petc, rq) = run(1);
    assert!(rp.status.is_ok() && rp.packets_lost > 0 && rp.updates > 100, "{rp:?}");
    assert_eq!(periodic, petc);
    assert_eq!((rp.cost, rp.final_state.clone(), rp.packets_lost, rp.max_deviation), (rq.cost, rq.final_state.clone(), rq.packets_lost, rq.max_deviation));
}

// ---------------------------------------------------------------- event + quadratic

/// The exact event times of the relative rule under continuous checking (`kind = "event"`):
/// from `x_k` at `t_k`, `x(t_k + s) = [I 0] exp(M s) [x_k; x_k]`; the first `s > 0` with
/// `g >= 0`, found by a scan of step 1e-3 and bisection to 1e-15 s.
fn exact_events(x0: &[f64], c: f64, count: usize) -> Vec<(f64, Vec<f64>)> {
    let m = augmented();
    let g = relative(c);
    let at = |xk: &[f64], s: f64| -> Vec<f64> {
        let z: Vec<f64> = xk.iter().chain(xk).copied().collect();
        mat_vec(&expm(&m, s), &z)[..2].to_vec()
    };
    let mut out = vec![(0.0, x0.to_vec())];
    while out.len() <= count {
        let (t, xk) = out.last().cloned().unwrap();
        let (mut lo, mut s) = (0.0, 1e-3);
        while g(&at(&xk, s), &xk) < 0.0 {
            lo = s;
            s += 1e-3;
            assert!(s < 10.0, "no event");
        }
        let mut hi = s;
        while hi - lo > 1e-15 {
            let mid = 0.5 * (lo + hi);
            if g(&at(&xk, mid), &xk) < 0.0 {
                lo = mid
            } else {
                hi = mid
            }
        }
        out.push((t + hi, at(&xk, hi)));
    }
    out
}

#[test]
fn an_event_quadratic_rule_fires_when_its_relative_rule_does() {
    let table = |name: &str, rule: String| format!("[[strategy]]\nname = \"{name}\"\nkind = \"event\"\n{rule}\n");
    let text = linear(
        &[
            table("relative", format!("rule = \"relative\"\nc = {C:?}")),
            table("quadratic", format!("rule = \"quadratic\"\nQ = {}", toml_matrix(&relative_q(C, false)))),
            table("skew", format!("rule = \"quadratic\"\nQ = {}", toml_matrix(&relative_q(C, true)))),
        ]
        .concat(),
    );
    let p = problem(&text);
    // Event times: the search of each rule locates its crossing to about 1e-14 of a step;
    // the two forms of g differ by rounding, and the integrator's error moves the crossing:
    // 1e-9 s between the rules, 1e-8 s against the exact times (over the first 8 events).
    for x0 in X0 {
        let (relative, _) = simulate(&p, 0, &x0);
        let exact = exact_events(&x0, C, 8);
        for (k, ((ts, xs), (te, xe))) in relative.iter().zip(&exact).enumerate() {
            assert!((ts - te).abs() < 1e-8, "relative event {k} at {ts}, exact {te}");
            let err = xs.iter().zip(xe).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(err < 1e-8, "relative x_{k} = {xs:?}, exact {xe:?}");
        }
        for index in [1, 2] {
            let (quadratic, status) = simulate(&p, index, &x0);
            assert_eq!(status, "ok");
            assert_eq!(quadratic.len(), relative.len(), "strategy {index} from {x0:?}");
            for (k, ((tq, xq), (tr, xr))) in quadratic.iter().zip(&relative).enumerate() {
                assert!((tq - tr).abs() < 1e-9, "strategy {index}: event {k} at {tq}, relative at {tr}");
                let err = xq.iter().zip(xr).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
                assert!(err < 1e-9, "strategy {index}: x_{k} = {xq:?}, relative {xr:?}");
            }
        }
    }
}

#[test]
fn a_quadratic_rule_that_holds_at_the_sample_ends_the_event_run_zeno() {
    // z'Qz = |x|^2 + |x_k|^2 = 2 > 0 at t_k from x0 = (1, 0): the event rule cannot start (as gamma >= 0).
    let eye = "[[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]";
    let p = problem(&linear(&format!("[[strategy]]\nkind = \"event\"\nrule = \"quadratic\"\nQ = {eye}\n")));
    let mut rec = SampleRecorder::default();
    let r = p.simulator().run(&p.strategies[0].strategy, &X0[0], &mut rec);
    match r.status {
        selftrig::sim::Status::Zeno { t, reason } => {
            assert_eq!(t, 0.0);
            assert_eq!(reason, "z'Qz = 2 >= 0 at the sample instant (z = [x_k; x_k], Q scaled by 1/max |Q_ij|)");
        }
        other => panic!("{other:?}"),
    }
    // Under PETC the same Q fires at the first check: an update every period.
    let p = problem(&linear(&format!("[[strategy]]\nkind = \"petc\"\nperiod = 0.5\nheartbeat = 3\nrule = \"quadratic\"\nQ = {eye}\n")));
    let (samples, status) = simulate(&p, 0, &X0[0]);
    assert_eq!(status, "ok");
    let times: Vec<f64> = samples.iter().map(|s| s.0).collect();
    assert_eq!(times, (0..12).map(|k| k as f64 * 0.5).collect::<Vec<_>>());
}

// ---------------------------------------------------------------- errors

/// `strategy` (the body of one `[[strategy]]` table after a valid first one) is refused with
/// exactly `FILE:line:col: `key`: message`. The position is given by `needle`, looked for in
/// the second table: `"period = |0.0"` points at the `0.0` after `period = `, `"|"` at the
/// table's `[[strategy]]` header (an error of a missing key).
fn refused(strategy: &str, needle: &str, key: &str, message: &str) {
    refused_in(&linear(&format!("[[strategy]]\nname = \"ok\"\nkind = \"periodic\"\nperiod = 0.1\n[[strategy]]\n{strategy}\n")), needle, key, message);
}

const GOOD_Q: &str = "[[0.91, 0.0, -1.0, 0.0], [0.0, 0.91, 0.0, -1.0], [-1.0, 0.0, 1.0, 0.0], [0.0, -1.0, 0.0, 1.0]]";

#[test]
fn bad_q_is_refused_at_its_row_or_entry() {
    let petc = |q: &str| format!("kind = \"petc\"\nperiod = 0.1\nheartbeat = 5\nrule = \"quadratic\"\nQ = {q}");
    let event = |q: &str| format!("kind = \"event\"\nrule = \"quadratic\"\nQ = {q}");
    for table in [petc as fn(&str) -> String, event] {
        // Three rows for n = 2 states.
        refused(
            &table("[[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]]"),
            "Q = |[[1.0",
            "strategy[1].Q",
            "expected 4 rows (2n for z = [x; x_k], n = 2 states), got 3",
        );
        // Row 2 of three entries.
        refused(
            &table("[[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 1.0]]"),
            "|[0.0, 0.0, 1.0]",
            "strategy[1].Q[2]",
            "row 2 has 3 entries, expected 4 (2n for z = [x; x_k])",
        );
        // Entries that are not finite: at the entry itself.
        refused(
            &table("[[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, inf, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]"),
            "|inf",
            "strategy[1].Q[1][2]",
            "Q[1][2] = inf is not finite",
        );
        refused(
            &table("[[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, nan]]"),
            "|nan",
            "strategy[1].Q[3][3]",
            "Q[3][3] = NaN is not finite",
        );
        refused(
            &table("[[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [-inf, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]"),
            "|-inf",
            "strategy[1].Q[2][0]",
            "Q[2][0] = -inf is not finite",
        );
        // Q missing.
        let missing = table("").replace("\nQ = ", "");
        refused(&missing, "|", "strategy[1].Q", &format!("kind `{}` needs the key `Q`", if missing.contains("petc") { "petc" } else { "event" }));
    }
}

#[test]
fn bad_petc_keys_are_refused_naming_the_key() {
    let rule = "rule = \"relative\"\nc = 0.3";
    for (period, shown) in [("0.0", "0"), ("-0.1", "-0.1"), ("inf", "inf"), ("nan", "NaN")] {
        refused(
            &format!("kind = \"petc\"\nperiod = {period}\nheartbeat = 5\n{rule}"),
            &format!("period = |{period}"),
            "strategy[1].period",
            &format!("must be a positive finite number, got {shown}"),
        );
    }
    for hb in ["0", "-3"] {
        refused(
            &format!("kind = \"petc\"\nperiod = 0.1\nheartbeat = {hb}\n{rule}"),
            &format!("heartbeat = |{hb}"),
            "strategy[1].heartbeat",
            &format!("must be an integer of at least 1 (the checks after which an update is forced), got {hb}"),
        );
    }
    // Not an integer: the TOML layer's type error, at the value, naming the key.
    let text = format!("kind = \"petc\"\nperiod = 0.1\nheartbeat = 2.5\n{rule}");
    refused(&text, "heartbeat = |2.5", "strategy[1].heartbeat", "invalid type: floating point `2.5`, expected i64");
    refused(
        &format!("kind = \"petc\"\nperiod = 0.1\nheartbeat = \"5\"\n{rule}"),
        "heartbeat = |\"5\"",
        "strategy[1].heartbeat",
        "invalid type: string \"5\", expected i64",
    );
    // Missing keys: at the table.
    for (key, body) in
        [("period", format!("heartbeat = 5\n{rule}")), ("heartbeat", format!("period = 0.1\n{rule}")), ("rule", "period = 0.1\nheartbeat = 5".into())]
    {
        refused(&format!("kind = \"petc\"\n{body}"), "|", &format!("strategy[1].{key}"), &format!("kind `petc` needs the key `{key}`"));
    }
    refused("kind = \"petc\"\nperiod = 0.1\nheartbeat = 5\nrule = \"relative\"", "|", "strategy[1].c", "kind `petc` needs the key `c`");
}

#[test]
fn keys_of_other_rules_and_kinds_are_refused() {
    let hb = "period = 0.1\nheartbeat = 5";
    refused(
        &format!("kind = \"petc\"\n{hb}\nrule = \"relative\"\nc = 0.3\nQ = {GOOD_Q}"),
        "Q = |[[",
        "strategy[1].Q",
        "the key `Q` does not apply to rule `relative`",
    );
    refused(
        &format!("kind = \"petc\"\n{hb}\nrule = \"quadratic\"\nQ = {GOOD_Q}\nc = 0.3"),
        "c = |0.3",
        "strategy[1].c",
        "the key `c` does not apply to rule `quadratic`",
    );
    refused(
        &format!("kind = \"petc\"\n{hb}\nrule = \"quadratik\""),
        "rule = |\"quadratik\"",
        "strategy[1].rule",
        "unknown rule `quadratik`; expected relative, lebesgue, custom or quadratic",
    );
    refused(
        "kind = \"event\"\nrule = \"relative\"\nc = 0.3\nheartbeat = 5",
        "heartbeat = |5",
        "strategy[1].heartbeat",
        "the key `heartbeat` does not apply to kind `event` (it takes: rule, c, delta, gamma, Q)",
    );
    refused(
        &format!("kind = \"periodic\"\nperiod = 0.1\nQ = {GOOD_Q}"),
        "Q = |[[",
        "strategy[1].Q",
        "the key `Q` does not apply to kind `periodic` (it takes: period)",
    );
    refused(
        "kind = \"model-prediction\"\nrule = \"quadratic\"",
        "rule = |\"quadratic\"",
        "strategy[1].rule",
        "rule `quadratic` applies only to kinds `event` and `petc`, not to kind `model-prediction`",
    );
    // Q must be rows of numbers.
    refused(
        &format!("kind = \"petc\"\n{hb}\nrule = \"quadratic\"\nQ = [1.0, 2.0]"),
        "Q = [|1.0, 2.0",
        "strategy[1].Q[0]",
        "invalid type: floating point `1.0`, expected a sequence",
    );
}

#[test]
fn proofs_refuse_petc_and_the_quadratic_rule_naming_them() {
    use selftrig::certify::{certify, CertifyOptions};
    let text = linear(
        &[
            petc_table("petc", "rule = \"lebesgue\"\ndelta = 0.1"),
            format!("[[strategy]]\nname = \"quad\"\nkind = \"event\"\nrule = \"quadratic\"\nQ = {GOOD_Q}\n"),
        ]
        .concat(),
    );
    let p = problem(&text);
    let o = CertifyOptions { max_boxes: 50, threads: Some(1), ..CertifyOptions::new(1.0) };
    let r = certify(&p, &o).unwrap();
    assert!(r.strategies.is_empty(), "nothing is proved");
    let reasons: Vec<(&str, &str)> = r.skipped.iter().map(|s| (s.name.as_str(), s.reason.as_str())).collect();
    assert_eq!(reasons.len(), 2);
    assert!(reasons[0].0 == "petc" && reasons[0].1.starts_with("kind `petc` is not certified"), "{reasons:?}");
    assert_eq!(reasons[1], ("quad", "quadratic rules (`rule = \"quadratic\"`) are not certified"));
    // verify claims nothing between checks, and says so.
    let v = selftrig::verify::verify(&p, &selftrig::verify::VerifyOptions { samples: 0, paths: 0, seed: 1, threads: Some(1) }, &|| {}).unwrap();
    assert!(v[0].note.as_deref().is_some_and(|n| n.contains("kind `petc`")), "{:?}", v[0].note);
    assert!(v[1].note.as_deref().is_some_and(|n| n.contains("quadratic")), "{:?}", v[1].note);
    assert!(v.iter().all(|s| s.ok()));
}
