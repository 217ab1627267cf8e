//! `[network]`: the loop closed over a network with delays, losses and quantization.
//!
//! References are independent of the integrator: the rigid body under hold has a closed form
//! (with `u` constant, `x1`, `x2` are linear in time and `x3` a cubic, the cost a polynomial
//! integrated exactly), propagated here piece by piece between sampling instants and packet
//! arrivals. Tolerances, as the issue asks: costs 1e-8 relative, instants 1e-9 s.

#![allow(clippy::needless_range_loop)]

use crate::support;
use selftrig::batch::{run_all, BatchOptions};
use selftrig::scenario::Problem;
use selftrig::sim::network::{Quantizer, SamplerSite};
use selftrig::sim::{GridRecorder, Monitor, Observer, PacketEvent, RunResult, SampleRecorder, Status};
use support::rigid_body::Exact;
use support::{problem, refusal};

const ETA: f64 = 8.0;
const X0: [f64; 3] = [0.6, -0.5, 0.4];

fn control(x: &[f64; 3]) -> [f64; 2] {
    Exact::control(x)
}

/// The rigid body from `x` under `u` held for `d`: the new state and the cost (q = r = 1).
fn advance(x: [f64; 3], u: [f64; 2], d: f64) -> ([f64; 3], f64) {
    Exact { eta: ETA, w: None, q: 1.0, r: 1.0 }.advance(0.0, x, u, d)
}

/// The exact run under a constant delay `d`: samples at the instants `next(t_k, x_k, a_k)`
/// gives (the arrival `a_k = t_k + d` is where the sample's input is applied; before the
/// first arrival `u = 0`). Returns the sampling instants, the cost and the final state.
fn exact(horizon: f64, d: f64, next: impl Fn(f64, &[f64; 3]) -> f64) -> (Vec<f64>, f64, [f64; 3]) {
    let (mut t, mut x, mut u, mut cost) = (0.0, X0, [0.0, 0.0], 0.0);
    let mut pending: std::collections::VecDeque<(f64, [f64; 2])> = Default::default();
    let mut t_sample = 0.0;
    let mut times = Vec::new();
    loop {
        // Arrivals before samples at the same instant; samples take the state there.
        let arrival = pending.front().map_or(f64::INFINITY, |p| p.0);
        if arrival <= t_sample && arrival <= horizon {
            let (nx, c) = advance(x, u, arrival - t);
            (x, cost, t) = (nx, cost + c, arrival);
            u = pending.pop_front().unwrap().1;
            continue;
        }
        if t_sample >= horizon {
            let (nx, c) = advance(x, u, horizon - t);
            return (times, cost + c, nx);
        }
        let (nx, c) = advance(x, u, t_sample - t);
        (x, cost, t) = (nx, cost + c, t_sample);
        times.push(t);
        pending.push_back((t + d, control(&x)));
        if d == 0.0 {
            u = pending.pop_front().unwrap().1;
        }
        t_sample = next(t, &x);
    }
}

fn rigid_body(strategy: &str, network: &str, horizon: f64) -> Problem {
    problem(&format!(
        r#"
name = "net"
[model]
states = ["x1", "x2", "x3"]
inputs = ["u1", "u2"]
dynamics = ["u1", "u2", "eta*x1*x2"]
[model.parameters.eta]
nominal = 1.0
actual = 8.0
range = [1.0, 8.2]
[controller]
law = ["-x1*x2 - 2*x2*x3 - x1 - x3", "2*x1*x2*x3 + 3*x3^2 - x2"]
[simulation]
horizon = {horizon}
rtol = 1e-12
atol = 1e-14
[initial_conditions]
points = [[0.6, -0.5, 0.4]]
[[strategy]]
name = "s"
{strategy}
{network}
"#
    ))
}

/// Everything a run tells about its packets, and its samples.
#[derive(Default)]
struct Packets {
    samples: Vec<(f64, Vec<f64>)>,
    events: Vec<PacketEvent>,
}
impl Observer for Packets {
    fn on_sample(&mut self, t: f64, x: &[f64]) {
        self.samples.push((t, x.to_vec()));
    }
    fn on_packet(&mut self, e: &PacketEvent) {
        self.events.push(e.clone());
    }
}

fn run_net<O: Observer>(p: &Problem, obs: &mut O, job: u64) -> RunResult {
    let net = p.network.as_ref().map(|n| (n, job));
    p.simulator().run_on_network(&p.strategies[0].strategy, &p.initial_conditions[0], obs, &Monitor::default(), net)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn check_against(res: &RunResult, samples: &[(f64, Vec<f64>)], exact: &(Vec<f64>, f64, [f64; 3])) {
    assert_eq!(res.status, Status::Ok);
    assert_eq!(samples.len(), exact.0.len(), "number of samples");
    for (s, t) in samples.iter().zip(&exact.0) {
        assert!((s.0 - t).abs() < 1e-9, "instant {} vs exact {t}", s.0);
    }
    assert!(rel(res.cost, exact.1) < 1e-8, "cost {} vs exact {}", res.cost, exact.1);
    for i in 0..3 {
        assert!((res.final_state[i] - exact.2[i]).abs() < 1e-8, "final state {i}: {} vs {}", res.final_state[i], exact.2[i]);
    }
}

#[test]
fn constant_delay_periodic_matches_the_closed_form() {
    // d below the period (one packet in flight) and above it (two in flight).
    let (period, horizon) = (0.037, 1.5);
    for d in [0.0, 0.01, 0.05] {
        let p = rigid_body(&format!("kind = \"periodic\"\nperiod = {period}"), &format!("[network]\ndelay = {d}"), horizon);
        let mut rec = SampleRecorder::default();
        let res = run_net(&p, &mut rec, 0);
        let ex = exact(horizon, d, |t, _| t + period);
        check_against(&res, &rec.samples, &ex);
        assert_eq!((res.packets_sent, res.packets_lost, res.packets_stale), (ex.0.len() as u64, 0, 0));
        assert_eq!(res.max_delay, d);
    }
}

#[test]
fn constant_delay_robust_matches_the_closed_form() {
    let nu: [f64; 4] = [0.42, 61.1945, 10.0, 1e-6];
    let (d, horizon) = (0.0003, 1.0);
    let p = rigid_body(&format!("kind = \"robust\"\nnu = {nu:?}"), &format!("[network]\ndelay = {d}"), horizon);
    let mut rec = SampleRecorder::default();
    let res = run_net(&p, &mut rec, 0);
    let ex = exact(horizon, d, |t, x| {
        let r = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
        t + (nu[0] / (nu[2] * r + nu[3])).ln_1p() / nu[1]
    });
    check_against(&res, &rec.samples, &ex);
    assert!(res.updates > 100, "{} updates", res.updates);
}

#[test]
fn zero_delay_without_losses_is_the_loop_without_network() {
    for strategy in
        ["kind = \"periodic\"\nperiod = 0.037", "kind = \"robust\"\nnu = [0.42, 61.1945, 10.0, 1e-6]", "kind = \"event\"\nrule = \"relative\"\nc = 0.079"]
    {
        let plain = rigid_body(strategy, "", 1.0);
        let net = rigid_body(strategy, "[network]\ndelay = 0.0", 1.0);
        let a = plain.simulator().run(&plain.strategies[0].strategy, &X0, &mut SampleRecorder::default());
        let b = run_net(&net, &mut SampleRecorder::default(), 0);
        assert_eq!((a.cost.to_bits(), a.updates), (b.cost.to_bits(), b.updates), "{strategy}");
        assert_eq!(a.max_deviation, b.max_deviation, "{strategy}");
        assert_eq!((b.packets_sent, b.packets_lost), (b.updates, 0));
    }
}

#[test]
fn the_controller_side_sampler_waits_for_the_request() {
    // Periodic h = 0.037 with d = 0.025: the request arrives at t_k + 2d = t_k + 0.05 > t_k + h,
    // so t_{k+1} = t_k + 0.05; with d = 0.01, t_k + 2d < t_k + h and the period governs.
    let horizon = 1.21;
    for (d, step) in [(0.025, 0.05), (0.01, 0.037)] {
        let net = format!("[network]\ndelay = {d}\nsampler = \"controller\"");
        let p = rigid_body("kind = \"periodic\"\nperiod = 0.037", &net, horizon);
        assert_eq!(p.network.as_ref().unwrap().sampler, SamplerSite::Controller);
        let mut rec = SampleRecorder::default();
        let res = run_net(&p, &mut rec, 0);
        let ex = exact(horizon, d, |t, _| t + step);
        check_against(&res, &rec.samples, &ex);
        for (k, (t, _)) in rec.samples.iter().enumerate() {
            assert!((t - k as f64 * step).abs() < 1e-9, "instant {k}: {t}");
        }
    }
}

#[test]
fn a_lost_request_makes_the_sensor_wait_for_the_timeout() {
    // Every other transmission lost (worst case m = 1): packet 0 is lost, so sample 1 comes
    // at the timeout; packet 1 arrives, its request (the second transmission of the
    // controller's stream, delivered after its first was... ) is checked by instants.
    let net = "[network]\ndelay = 0.01\ndropout = { max_consecutive = 1 }\nsampler = \"controller\"\ntimeout = 0.1";
    let p = rigid_body("kind = \"periodic\"\nperiod = 0.037", net, 0.5);
    let mut rec = Packets::default();
    let res = run_net(&p, &mut rec, 0);
    assert_eq!(res.status, Status::Ok);
    // Uplink losses alternate L D L D ... from packet 0; the downlink stream (a request per
    // delivered packet) alternates the same way from its first request: lost, delivered, ...
    // Packet 0 lost: t1 = 0.1. Packet 1 delivered at 0.11, its request lost: t2 = 0.2.
    // Packet 2 lost: t3 = 0.3. Packet 3 delivered at 0.31, request delivered at 0.32:
    // t4 = max(0.3 + 0.037, 0.32) = 0.337. Packet 4 lost: t5 = 0.437.
    let expected = [0.0, 0.1, 0.2, 0.3, 0.337, 0.437];
    let times: Vec<f64> = rec.samples.iter().map(|s| s.0).collect();
    assert_eq!(times.len(), expected.len(), "{times:?}");
    for (t, e) in times.iter().zip(expected) {
        assert!((t - e).abs() < 1e-9, "{times:?}");
    }
    assert_eq!((res.packets_sent, res.packets_lost), (6, 3));
}

#[test]
fn a_packet_overtaken_by_a_newer_one_is_stale() {
    // Periodic 0.1 s; the delay 0.25 - 2 t on [0, 0.125], 0 after: packet 0 (t = 0) arrives at
    // 0.25, packet 1 (t = 0.1) at 0.1 + 0.05 = 0.15: it overtakes packet 0, which arrives
    // stale at 0.25. Packets 2.. arrive when sent.
    let net = "[network]\ndelay = \"max(0, 0.25 - 2*t)\"\ninitial_input = [0.5, -0.25]";
    let p = rigid_body("kind = \"periodic\"\nperiod = 0.1", net, 0.45);
    assert!((p.network.as_ref().unwrap().delay_bound() - 0.25).abs() < 1e-12);
    let mut rec = Packets::default();
    let res = run_net(&p, &mut rec, 0);
    assert_eq!((res.packets_sent, res.packets_lost, res.packets_stale), (5, 0, 1));
    assert!((res.max_delay - 0.25).abs() < 1e-15);
    let applied: Vec<(u64, f64)> = rec
        .events
        .iter()
        .filter_map(|e| match e {
            PacketEvent::Applied { seq, t, .. } => Some((*seq, *t)),
            _ => None,
        })
        .collect();
    let stale: Vec<(u64, f64)> = rec
        .events
        .iter()
        .filter_map(|e| match e {
            PacketEvent::Stale { seq, t } => Some((*seq, *t)),
            _ => None,
        })
        .collect();
    let want = [(1, 0.15), (2, 0.2), (3, 0.3), (4, 0.4)];
    assert_eq!(applied.len(), want.len(), "{applied:?}");
    for ((s, t), (ws, wt)) in applied.iter().zip(want) {
        assert!(*s == ws && (t - wt).abs() < 1e-12, "{applied:?}");
    }
    assert!(stale.len() == 1 && stale[0].0 == 0 && (stale[0].1 - 0.25).abs() < 1e-12, "{stale:?}");
    // Against the closed form: u0 = initial_input until 0.15, then kappa(x(0.1)), ...
    let (mut x, mut cost) = (X0, 0.0);
    let mut seg = |from: f64, to: f64, u: [f64; 2], x: &mut [f64; 3]| {
        let (nx, c) = advance(*x, u, to - from);
        *x = nx;
        cost += c;
    };
    seg(0.0, 0.1, [0.5, -0.25], &mut x);
    let u1 = control(&x);
    seg(0.1, 0.15, [0.5, -0.25], &mut x);
    seg(0.15, 0.2, u1, &mut x);
    let mut t = 0.2;
    while t < 0.45 - 1e-12 {
        let to = (t + 0.1f64).min(0.45);
        seg(t, to, control(&x), &mut x);
        t = to;
    }
    assert!(rel(res.cost, cost) < 1e-8, "cost {} vs exact {cost}", res.cost);
}

/// A one-state plant `x' = u`, `u = -x`, sampled every `1e-5` s for 1 s: 10^5 packets a run.
fn many_packets(network: &str, runs: usize) -> Problem {
    let points: Vec<String> = (0..runs).map(|i| format!("[{}]", 1.0 + i as f64)).collect();
    problem(&format!(
        "name = \"loss\"\n[model]\nstates = [\"x\"]\ninputs = [\"u\"]\ndynamics = [\"u\"]\n[controller]\nlaw = [\"-x\"]\n\
         [simulation]\nhorizon = 1.0\n[initial_conditions]\npoints = [{}]\n[[strategy]]\nkind = \"periodic\"\nperiod = 1e-5\n{network}\n",
        points.join(", ")
    ))
}

/// The loss pattern of run `job`: one flag per packet, `true` when lost.
fn losses(p: &Problem, job: u64) -> (RunResult, Vec<bool>) {
    let mut rec = Packets::default();
    let r = run_net(p, &mut rec, job);
    let lost = rec
        .events
        .iter()
        .filter_map(|e| match e {
            PacketEvent::Sent { arrival, .. } => Some(arrival.is_none()),
            _ => None,
        })
        .collect();
    (r, lost)
}

fn longest_run(lost: &[bool]) -> usize {
    lost.split(|l| !l).map(<[bool]>::len).max().unwrap_or(0)
}

#[test]
fn dropout_statistics_caps_and_seeds() {
    // p = 0.2 over 10^5 packets: the rate within 1% of p relative (0.002 absolute; the
    // standard deviation of the rate is 0.0013).
    let p = many_packets("[network]\ndropout = { p = 0.2 }\nseed = 7", 1);
    let (r, lost) = losses(&p, 0);
    assert_eq!(r.status, Status::Ok);
    assert!(lost.len() >= 100_000, "{} packets", lost.len());
    let rate = lost.iter().filter(|l| **l).count() as f64 / lost.len() as f64;
    assert!((rate - 0.2).abs() <= 0.002, "loss rate {rate}");
    assert_eq!(r.packets_lost as usize, lost.iter().filter(|l| **l).count());
    assert!(longest_run(&lost) > 3, "uncapped: some runs of losses longer than 3");
    // With a cap: never more than 2 in a row, and the cap binds.
    let capped = many_packets("[network]\ndropout = { p = 0.2, max_consecutive = 2 }\nseed = 7", 1);
    let (_, lost_capped) = losses(&capped, 0);
    assert_eq!(longest_run(&lost_capped), 2);
    // Only the cap: the worst case, two lost then one delivered, from packet 0.
    let worst = many_packets("[network]\ndropout = { max_consecutive = 2 }", 1);
    let (_, pattern) = losses(&worst, 0);
    assert!(pattern.iter().enumerate().all(|(i, l)| *l == (i % 3 != 2)), "{:?}", &pattern[..9]);
}

#[test]
fn losses_are_the_same_on_any_thread_count_and_change_with_the_seed() {
    let batch = |seed: u64, threads: usize| {
        let p = many_packets(&format!("[network]\ndropout = {{ p = 0.2 }}\ndelay = {{ min = 0.0, max = 2e-5 }}\nseed = {seed}"), 4);
        let opts = BatchOptions { threads: Some(threads), ..BatchOptions::default() };
        let r = run_all(&p, &opts, &|_| {}).expect("runs");
        r[0].runs.iter().map(|r| (r.packets_lost, r.packets_stale, r.cost.to_bits(), r.max_delay.to_bits())).collect::<Vec<_>>()
    };
    let one = batch(3, 1);
    assert_eq!(one, batch(3, 2));
    // The runs of one batch differ from each other (seeded by job number) ...
    assert!(one.windows(2).all(|w| w[0].0 != w[1].0), "{one:?}");
    // ... and from those of another seed.
    let other = batch(4, 2);
    assert!(one.iter().zip(&other).all(|(a, b)| a.0 != b.0), "{one:?} {other:?}");
    // Delays up to twice the period overtake: stale packets occur.
    assert!(one.iter().all(|r| r.1 > 0), "{one:?}");
}

#[test]
fn the_controller_sees_the_quantized_sample() {
    for (quant, q) in [("{ step = 0.05 }", Quantizer::Uniform { step: 0.05 }), ("{ ratio = 0.8 }", Quantizer::Logarithmic { ratio: 0.8 })] {
        let p = rigid_body("kind = \"periodic\"\nperiod = 0.05", &format!("[network]\nquantization = {quant}"), 1.0);
        assert_eq!(p.network.as_ref().unwrap().quantizer, Some(q));
        let mut rec = Packets::default();
        let r = run_net(&p, &mut rec, 0);
        assert_eq!(r.status, Status::Ok);
        // The input each packet applies is kappa(q(x_k)) of the sample recorded (unquantized).
        let applied: Vec<&Vec<f64>> = rec
            .events
            .iter()
            .filter_map(|e| match e {
                PacketEvent::Applied { u, .. } => Some(u),
                _ => None,
            })
            .collect();
        assert_eq!(applied.len(), rec.samples.len());
        let mut differs = false;
        for (k, ((_, x), u)) in rec.samples.iter().zip(&applied).enumerate() {
            let xq = [q.apply(x[0]), q.apply(x[1]), q.apply(x[2])];
            let (want, raw) = (control(&xq), control(&[x[0], x[1], x[2]]));
            for j in 0..2 {
                assert!((u[j] - want[j]).abs() <= 1e-12 * want[j].abs().max(1.0), "{quant} k {k}: u {} vs kappa(q(x)) {}", u[j], want[j]);
                differs |= (u[j] - raw[j]).abs() > 1e-6;
            }
        }
        assert!(differs, "{quant}: the quantizer changed no input");
        // And the plant runs with it: the input on a grid in the middle of each interval.
        let mut grid = GridRecorder::new(0.025, 1.0, 3, 2);
        run_net(&p, &mut grid, 0);
        for k in 0..applied.len() {
            let u = &grid.grid.u[2 * (2 * k + 1)..2 * (2 * k + 2)];
            assert_eq!(u, &applied[k][..], "{quant}: input at {}", grid.grid.t[2 * k + 1]);
        }
        // The deviation is measured from the quantized sample: at least the quantization error.
        let e0: f64 = (0..3).map(|i| (q.apply(X0[i]) - X0[i]).powi(2)).sum::<f64>().sqrt();
        assert!(r.max_deviation >= e0 * (1.0 - 1e-12), "{} < {e0}", r.max_deviation);
    }
}

#[test]
fn the_logarithmic_quantizer_keeps_its_sector_bound() {
    // |q(v) - v| <= delta |v|, delta = (1 - rho)/(1 + rho), to 1e-12 relative (the rounding of
    // rho^i); levels are powers of rho; q is odd and q(0) = 0.
    let mut rng = selftrig::seeded::SplitMix64(5);
    for rho in [0.1, 0.5, 0.8, 0.99] {
        let q = Quantizer::Logarithmic { ratio: rho };
        let delta = q.sector().unwrap();
        assert_eq!(delta, (1.0 - rho) / (1.0 + rho));
        assert_eq!(q.apply(0.0), 0.0);
        let mut worst: f64 = 0.0;
        for _ in 0..20_000 {
            let v = (rng.uniform() * 40.0 - 20.0).exp() * if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
            let qv = q.apply(v);
            assert!((qv - v).abs() <= delta * v.abs() * (1.0 + 1e-12), "rho {rho}: q({v}) = {qv}");
            assert_eq!(q.apply(-v), -qv);
            let i = (qv.abs().ln() / rho.ln()).round();
            assert!(rel(qv.abs(), rho.powf(i)) < 1e-12, "level {qv} is not a power of {rho}");
            worst = worst.max((qv - v).abs() / v.abs());
        }
        assert!(worst > 0.9 * delta, "rho {rho}: the bound is approached ({worst} of {delta})");
    }
    let u = Quantizer::Uniform { step: 0.1 };
    assert!((u.apply(0.26) - 0.3).abs() < 1e-15 && (u.apply(-0.04) - 0.0).abs() < 1e-15);
}

#[test]
fn before_the_first_arrival_no_deviation_is_measured() {
    // The first packet (x_0 = X0) arrives at 0.2; the second, sent at 0.5, at 0.7, after the
    // horizon 0.6. Until 0.2 the plant runs under u = 0 and nothing is measured; after, the
    // deviation is |X0 - x(t)|, x under kappa(X0) from x(0.2). Its maximum over a grid of
    // 6000 points of [0.2, 0.6] against the run's (a maximum on the dense output): 1e-6
    // relative.
    let p = rigid_body("kind = \"periodic\"\nperiod = 0.5", "[network]\ndelay = 0.2", 0.6);
    let r = run_net(&p, &mut SampleRecorder::default(), 0);
    assert!(r.max_deviation_t >= 0.2, "measured at {}", r.max_deviation_t);
    assert_eq!((r.packets_sent, r.updates), (2, 2));
    let (x02, _) = advance(X0, [0.0, 0.0], 0.2);
    let dev = |t: f64| {
        let (xt, _) = advance(x02, control(&X0), t - 0.2);
        (0..3).map(|i| (xt[i] - X0[i]).powi(2)).sum::<f64>().sqrt()
    };
    let best = (0..=6000).map(|j| dev(0.2 + 0.4 * j as f64 / 6000.0)).fold(0.0, f64::max);
    assert!(rel(r.max_deviation, best) < 1e-6, "{} vs {best}", r.max_deviation);
}

#[test]
fn bounds_for_the_other_tools() {
    let p = rigid_body("kind = \"periodic\"\nperiod = 0.1", "[network]\ndelay = { min = 0.001, max = 0.004 }\ndropout = { p = 0.3 }", 1.0);
    let n = p.network.as_ref().unwrap();
    assert_eq!((n.delay_bound(), n.max_consecutive()), (0.004, None));
    let q = rigid_body("kind = \"periodic\"\nperiod = 0.1", "[network]\ndelay = \"0.001 + 0.002*sin(t)^2\"\ndropout = { p = 0.3, max_consecutive = 4 }", 1.0);
    let n = q.network.as_ref().unwrap();
    // The largest value is 0.001 + 0.002 sin(1)^2 at t = 1; the enclosure on 256 pieces is
    // above it and within 1e-5.
    let top = 0.001 + 0.002 * 1f64.sin().powi(2);
    assert!(n.delay_bound() >= top && n.delay_bound() < top + 1e-5, "{}", n.delay_bound());
    assert_eq!(n.max_consecutive(), Some(4));
    let r = run_net(&q, &mut SampleRecorder::default(), 0);
    assert!(r.max_delay <= n.delay_bound() && r.max_delay > 0.001);
    let none = rigid_body("kind = \"periodic\"\nperiod = 0.1", "[network]\ndelay = 0.002", 1.0);
    assert_eq!(none.network.as_ref().unwrap().max_consecutive(), Some(0));
}

#[test]
fn continuous_control_ignores_the_network() {
    let a = rigid_body("kind = \"continuous\"", "", 1.0);
    let b = rigid_body("kind = \"continuous\"", "[network]\ndelay = 0.1\ndropout = { p = 0.5 }", 1.0);
    let ra = a.simulator().run(&a.strategies[0].strategy, &X0, &mut SampleRecorder::default());
    let rb = run_net(&b, &mut SampleRecorder::default(), 0);
    assert_eq!((ra.cost.to_bits(), rb.packets_sent, rb.max_delay), (rb.cost.to_bits(), 0, 0.0));
}

/// `[network]` keys, each refused with its key and position.
#[test]
fn network_errors_name_the_key() {
    let cases: &[(&str, &str, &str)] = &[
        ("delay = -0.1", "network.delay", "non-negative"),
        ("delay = { min = 0.2, max = 0.1 }", "network.delay.max", "below `min`"),
        ("delay = { min = 0.1 }", "network.delay.max", "missing"),
        ("delay = { min = 0.1, max = 0.2, mean = 0.1 }", "network.delay.mean", "unknown key"),
        ("delay = { min = -1.0, max = 0.2 }", "network.delay.min", "non-negative"),
        ("delay = \"0.1 - t\"", "network.delay", "is negative at t = "),
        ("delay = \"1/(t - 0.5)\"", "network.delay", "not bounded"),
        ("delay = \"0.1 + y\"", "network.delay", "unknown variable"),
        ("dropout = { p = 1.0 }", "network.dropout.p", "[0, 1)"),
        ("dropout = { p = -0.1 }", "network.dropout.p", "[0, 1)"),
        ("dropout = { max_consecutive = -1 }", "network.dropout.max_consecutive", "integer"),
        ("dropout = {}", "network.dropout", "needs"),
        ("quantization = { step = 0.0 }", "network.quantization.step", "positive"),
        ("quantization = { ratio = 1.0 }", "network.quantization.ratio", "(0, 1)"),
        ("quantization = { step = 0.1, ratio = 0.5 }", "network.quantization.ratio", "not both"),
        ("quantization = {}", "network.quantization", "needs"),
        ("sampler = \"plant\"", "network.sampler", "unknown sampler"),
        ("timeout = 0.1", "network.timeout", "only"),
        ("sampler = \"controller\"\ndropout = { p = 0.1 }", "network.timeout", "needs a `timeout`"),
        ("sampler = \"controller\"\ntimeout = 0.0", "network.timeout", "positive"),
        ("initial_input = [1.0]", "network.initial_input", "expected 2 values"),
        ("seed = -3", "network.seed", "non-negative"),
        // Integers beyond the 64 bits the TOML layer reads: the key and the range.
        ("seed = 18446744073709551615", "network.seed", "integer 18446744073709551615 is out of range: at most 9223372036854775807"),
        ("seed = -99999999999999999999", "network.seed", "integer -99999999999999999999 is out of range: at least -9223372036854775808"),
        ("dropout = { max_consecutive = 99999999999999999999 }", "network.dropout.max_consecutive", "out of range"),
    ];
    for (body, key, words) in cases {
        let text = rigid_body_text(&format!("[network]\n{body}"));
        let e = refusal(&text);
        assert_eq!(e.key, *key, "{body}: {e}");
        assert!(e.message.contains(words), "{body}: {e}");
        assert!(e.position.is_some_and(|(l, _)| l >= 19), "{body}: position {:?}", e.position);
    }
    // An unknown key of [network] (the TOML layer names it, with its position).
    let e = refusal(&rigid_body_text("[network]\nlatency = 0.1"));
    assert!(e.message.contains("latency") && e.position.is_some(), "{e}");
    let e = refusal(&rigid_body_text("[network]\ndropout = { p = 0.1, burst = 2 }"));
    assert!(e.message.contains("burst") && e.position.is_some(), "{e}");
}

fn rigid_body_text(network: &str) -> String {
    format!(
        "name = \"net\"\n[model]\nstates = [\"x1\", \"x2\", \"x3\"]\ninputs = [\"u1\", \"u2\"]\ndynamics = [\"u1\", \"u2\", \"eta*x1*x2\"]\n\
         [model.parameters.eta]\nnominal = 1.0\nactual = 8.0\nrange = [1.0, 8.2]\n[controller]\n\
         law = [\"-x1*x2 - 2*x2*x3 - x1 - x3\", \"2*x1*x2*x3 + 3*x3^2 - x2\"]\n[simulation]\nhorizon = 1.0\n\
         [initial_conditions]\npoints = [[0.6, -0.5, 0.4]]\n[[strategy]]\nkind = \"periodic\"\nperiod = 0.1\n\n{network}\n"
    )
}

/// A delay profile is accepted when it is non-negative on `[0, T]`, also where it touches 0
/// (`sin(t)` at `t = 0`) or where the equal pieces are too coarse to prove it (halved then);
/// one negative somewhere is refused with a point where it is negative; one that interval
/// evaluation cannot decide says so. Numbers in the messages have 6 significant digits.
#[test]
fn delay_profiles_non_negative_on_the_horizon_are_accepted() {
    use selftrig::sim::network::Delay;
    let bound = |body: &str| {
        let p = problem(&rigid_body_text(&format!("[network]\n{body}")));
        match &p.network.as_ref().expect("a network").delay {
            Delay::Profile { bound, .. } => *bound,
            other => panic!("{body}: {other:?}"),
        }
    };
    // sin(t) >= 0 on [0, 1] (horizon 1): its bound is sin(1), up to rounding.
    let b = bound("delay = \"sin(t)\"");
    assert!(b >= 1f64.sin() && b <= 1f64.sin() + 1e-12, "{b}");
    let b = bound("delay = \"1e-3*tanh(t) + 1e-3*atan(t)\"");
    assert!(b >= 1e-3 * (1f64.tanh() + 1f64.atan()) && b <= 2e-3, "{b}");
    // (t - 1/2)^2 + 1e-4 written out: the 256 equal pieces do not prove it non-negative near
    // t = 1/2; halving them does.
    let b = bound("delay = \"t^2 - t + 0.2501\"");
    assert!((0.2501..0.2541).contains(&b), "{b}");
    let short = |e: &selftrig::scenario::ScenarioError| {
        let longest = e.message.split(|c: char| !(c.is_ascii_alphanumeric() || c == '.' || c == '-')).map(str::len).max().unwrap_or(0);
        assert!(longest <= 13 && e.message.len() < 250, "numbers of 6 significant digits: {e}");
    };
    // Negative on (0.1, 1]: a point where it is.
    let e = refusal(&rigid_body_text("[network]\ndelay = \"0.1 - t\""));
    let rest = e.message.strip_prefix("the delay profile is negative at t = ").unwrap_or_else(|| panic!("{e}"));
    let t: f64 = rest.split(' ').next().unwrap().parse().unwrap();
    assert!(t > 0.1 && t <= 1.0 && rest.contains("(d = -") && rest.ends_with("within [0, 1]"), "{e}");
    short(&e);
    // Negative only around t = 0.5, by 1e-6: found by halving.
    let e = refusal(&rigid_body_text("[network]\ndelay = \"t^2 - t + 0.249999\""));
    let rest = e.message.strip_prefix("the delay profile is negative at t = ").unwrap_or_else(|| panic!("{e}"));
    let t: f64 = rest.split(' ').next().unwrap().parse().unwrap();
    assert!((t - 0.5).abs() < 1e-3, "{e}");
    short(&e);
    // Non-negative (sin t >= t - t^3/6), but no interval enclosure near t = 0 shows it.
    let e = refusal(&rigid_body_text("[network]\ndelay = \"sin(t) - t + t^3/6\""));
    assert_eq!(e.key, "network.delay");
    assert!(
        e.message.starts_with(
            "the delay profile may be negative on [0, 1]: interval evaluation on 256 pieces of it, halved up to 30 times where needed, encloses it in [-"
        ),
        "{e}"
    );
    short(&e);
}

#[test]
fn a_scenario_without_network_runs_as_before_and_reports_no_packets() {
    let text = selftrig::examples::example("rigid-body").unwrap().replace("count = 25", "count = 3").replace("horizon = 15.0", "horizon = 1.0");
    let p = problem(&text);
    assert!(p.network.is_none());
    let r = run_all(&p, &BatchOptions { threads: Some(1), ..BatchOptions::default() }, &|_| {}).unwrap();
    for s in &r {
        assert!(!s.networked);
        for (i, run) in s.runs.iter().enumerate() {
            let direct =
                p.simulator().run(&p.strategies.iter().find(|x| x.name == s.name).unwrap().strategy, &p.initial_conditions[i], &mut SampleRecorder::default());
            assert_eq!((run.cost.to_bits(), run.updates, run.packets_sent, run.max_delay), (direct.cost.to_bits(), direct.updates, 0, 0.0));
        }
    }
    let json = serde_json::to_string(&selftrig::report::json_document(&p.name, &r)).unwrap();
    assert!(!json.contains("packets") && !json.contains("max_delay"), "{json}");
    let summaries: Vec<_> = r.iter().map(selftrig::report::summarize).collect();
    assert!(!selftrig::report::table(&p.name, &summaries).contains("lost"));
    assert!(!selftrig::report::summary_csv(&r).contains("packets"));
    // The example with a network reports them.
    let text = selftrig::examples::example("rigid-body-network").unwrap().replace("count = 25", "count = 2").replace("horizon = 15.0", "horizon = 1.0");
    let p = problem(&text);
    let r = run_all(&p, &BatchOptions { threads: Some(1), ..BatchOptions::default() }, &|_| {}).unwrap();
    let summaries: Vec<_> = r.iter().map(selftrig::report::summarize).collect();
    let table = selftrig::report::table(&p.name, &summaries);
    assert!(table.lines().nth(1).unwrap().ends_with("sent  lost  stale  max delay [ms]"), "{table}");
    let sent: u64 = r[2].runs.iter().map(|x| x.packets_sent).sum();
    assert_eq!(sent, r[2].runs.iter().map(|x| x.updates).sum::<u64>());
    let json = selftrig::report::json_document(&p.name, &r);
    assert_eq!(json["strategies"][2]["packets_sent"], sent);
    assert!(json["strategies"][0]["runs"][0]["packets_sent"] == 0 && json["strategies"][2]["max_delay"].as_f64().unwrap() <= 2e-4);
    let csv = selftrig::report::runs_csv(&r, &p.model.states);
    assert!(csv.lines().next().unwrap().ends_with(",packets_sent,packets_lost,packets_stale,max_delay"), "{csv}");
}

#[test]
fn the_sensor_side_interval_uses_the_input_of_the_sample_it_sent() {
    // iss-gronwall needs |f_n(x_k, kappa(x_k))|: under a delay the input applied at t_k is an
    // older one, but the sensor's interval is computed with kappa(x_k). Each interval
    // against the strategy's formula with that field (nominal eta = 1), to 1e-12 relative.
    let p = rigid_body("kind = \"iss-gronwall\"\nL = 4.0\nc = 0.1\nW = 1.0", "[network]\ndelay = 0.004", 0.5);
    let selftrig::strategy::Strategy::SelfTriggered(s) = &p.strategies[0].strategy else { panic!("self-triggered") };
    let mut rec = SampleRecorder::default();
    let r = run_net(&p, &mut rec, 0);
    assert_eq!(r.status, Status::Ok);
    assert!(rec.samples.len() > 5);
    for w in rec.samples.windows(2) {
        let x = &w[0].1;
        let u = control(&[x[0], x[1], x[2]]);
        let f = [u[0], u[1], x[0] * x[1]];
        let fn_norm = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
        let h = s.interval(x, &mut [0.0, 1.0], fn_norm).unwrap();
        assert!(rel(w[1].0 - w[0].0, h) < 1e-12, "interval {} vs {h}", w[1].0 - w[0].0);
    }
}

#[test]
fn event_rules_fire_against_the_sample_sent() {
    // A Lebesgue rule |x(t) - x_k| = delta under a delay longer than some intervals: every
    // event is at distance delta from the sample sent before it (not from the one applied),
    // to 1e-9; and the deviation, from the sample applied, exceeds delta.
    let p = rigid_body("kind = \"event\"\nrule = \"lebesgue\"\ndelta = 0.05", "[network]\ndelay = 0.03", 1.5);
    let mut rec = SampleRecorder::default();
    let r = run_net(&p, &mut rec, 0);
    assert_eq!(r.status, Status::Ok);
    assert!(rec.samples.len() > 5, "{} events", rec.samples.len());
    let short = rec.samples.windows(2).filter(|w| w[1].0 - w[0].0 < 0.03).count();
    assert!(short > 0, "no interval shorter than the delay");
    for w in rec.samples.windows(2) {
        let d = (0..3).map(|i| (w[1].1[i] - w[0].1[i]).powi(2)).sum::<f64>().sqrt();
        assert!((d - 0.05).abs() < 1e-9, "event at {} is {d} from the sample sent", w[1].0);
    }
    assert!(r.max_deviation > 0.05, "{}", r.max_deviation);
}

#[test]
fn a_uniform_step_finer_than_the_state_is_the_state_itself() {
    // step * round(x / step) overflows when x / step does (1e-310 is subnormal): such a step
    // is below the state's own resolution, and the state is its own level. Exactly
    // representable cases are kept exact (1e-12 relative elsewhere).
    let q = Quantizer::Uniform { step: 1e-310 };
    for v in [1.0, -3.5, 1e8] {
        assert_eq!(q.apply(v), v, "{v}");
    }
    // A value within reach of the (subnormal, inexact) step is rounded to a multiple of it.
    assert!((q.apply(2.0e-300) - 2.0e-300).abs() <= 1e-12 * 2.0e-300);
    let q = Quantizer::Uniform { step: 1e-300 };
    assert_eq!(q.apply(2e8), 2e8);
    let q = Quantizer::Uniform { step: 0.25 };
    assert_eq!(q.apply(1.3), 1.25);
    assert_eq!(q.apply(-0.9), -1.0);
}
