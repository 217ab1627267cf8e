//! Benchmarks, in hold intervals simulated per second on one core:
//!
//! - the rigid body under the robust sampler with the Table 2 settings (`rigid-body-disturbed`),
//!   and beside it the loop a Rust user would write by hand with the `ode_solvers` crate's
//!   Dopri5 (one solver per hold, the rigid body hard-coded, no event search, no deviation),
//!   so that the ratio of the two is measured in one run;
//! - the event-triggered runs of Table 1 (`rigid-body`, strategy `event-triggered`, all 25
//!   initial conditions);
//! - the robust sampler of Table 1 over the built-in `rigid-body-network` (delays up to
//!   0.2 ms, 10% losses, at most 2 in a row) beside the same run without the network;
//! - the sampler formula itself.
//!
//! Run with `cargo bench -p selftrig`; criterion prints `thrpt` in hold intervals per second.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use ode_solvers::{OutputType, Vector4};
use selftrig::examples::example;
use selftrig::scenario::{from_str, Problem, StrategyKind};
use selftrig::sim::{Monitor, Quiet};
use selftrig::strategy::{SelfTrigger, Strategy};
use selftrig_sampler::Universal;
use std::hint::black_box;
use std::time::Duration;

fn problem(name: &str) -> Problem {
    from_str(example(name).expect("built-in"), name).expect("valid")
}

fn rigid_body_table2(c: &mut Criterion) {
    let p = problem("rigid-body-disturbed");
    let robust = p.strategies.iter().find(|s| s.kind == StrategyKind::Robust).expect("a robust strategy");
    let sim = p.simulator();
    let x0 = p.initial_conditions[0].clone();
    assert!(matches!(robust.strategy, Strategy::SelfTriggered(SelfTrigger::Universal(_))));
    let once = sim.run(&robust.strategy, &x0, &mut Quiet);
    assert!(once.status.is_ok());
    let x0_hand = [x0[0], x0[1], x0[2]];
    let (holds, cost) = hand_written::run(x0_hand);
    assert_eq!(holds, once.updates, "the hand-written loop samples at the same instants");
    assert!(((cost - once.cost) / once.cost).abs() < 1e-6, "costs differ: hand-written {cost}, selftrig {}", once.cost);
    let mut g = c.benchmark_group("rigid-body-table2");
    g.sample_size(10).measurement_time(Duration::from_secs(8));
    g.throughput(Throughput::Elements(once.updates));
    g.bench_function("robust sampler, 15 s, rtol 1e-10 (elements = hold intervals)", |b| {
        b.iter(|| black_box(sim.run(&robust.strategy, black_box(&x0), &mut Quiet)))
    });
    g.bench_function("hand-written ode_solvers::Dopri5 loop, same sampler (elements = hold intervals)", |b| {
        b.iter(|| black_box(hand_written::run(black_box(x0_hand))))
    });
    g.finish();
}

fn rigid_body_table1_events(c: &mut Criterion) {
    let p = problem("rigid-body");
    let event = p.strategies.iter().find(|s| s.name == "event-triggered").expect("an event strategy");
    assert!(matches!(event.strategy, Strategy::Event(_)));
    let sim = p.simulator();
    let run_all = || p.initial_conditions.iter().map(|x0| sim.run(&event.strategy, x0, &mut Quiet).updates).sum::<u64>();
    let updates = run_all();
    let mut g = c.benchmark_group("rigid-body-table1");
    g.sample_size(10).measurement_time(Duration::from_secs(8));
    g.throughput(Throughput::Elements(updates));
    g.bench_function("event-triggered, 25 initial conditions, 15 s (elements = hold intervals)", |b| b.iter(|| black_box(run_all())));
    g.finish();
}

fn rigid_body_network(c: &mut Criterion) {
    let p = problem("rigid-body-network");
    let robust = p.strategies.iter().find(|s| s.kind == StrategyKind::Robust).expect("a robust strategy");
    let net = p.network.as_ref().expect("a [network]");
    let sim = p.simulator();
    let x0 = p.initial_conditions[0].clone();
    let run = |network| sim.run_on_network(&robust.strategy, &x0, &mut Quiet, &Monitor::default(), network);
    let over = run(Some((net, 0)));
    assert!(over.status.is_ok() && over.packets_lost > 0);
    let mut g = c.benchmark_group("rigid-body-network");
    g.sample_size(10).measurement_time(Duration::from_secs(8));
    g.throughput(Throughput::Elements(over.updates));
    g.bench_function("robust sampler over the network, 15 s (elements = hold intervals)", |b| b.iter(|| black_box(run(Some((net, 0))))));
    g.throughput(Throughput::Elements(run(None).updates));
    g.bench_function("the same run without the network (elements = hold intervals)", |b| b.iter(|| black_box(run(None))));
    g.finish();
}

fn sampler_formula(c: &mut Criterion) {
    let s = Universal::new([0.14, 61.1945, 3.3, 7.86]).expect("valid");
    let xs: Vec<f64> = (0..1024).map(|i| i as f64 * 1e-3).collect();
    let mut g = c.benchmark_group("sampler");
    g.throughput(Throughput::Elements(xs.len() as u64));
    g.bench_function("Universal::interval (elements = calls)", |b| b.iter(|| xs.iter().map(|&r| s.interval(black_box(r))).sum::<f64>()));
    g.finish();
}

/// The loop a Rust user writes by hand for Table 2 with `ode_solvers`: the rigid body
/// hard-coded (`eta = 8`, the controller of `rigid-body-disturbed.toml`, the disturbance
/// `w = 0.6` on `x2dot` for `t` in `[7.4, 8.92)`), the cost as a fourth state, one solver
/// per hold (split at the disturbance's switches), `rtol = 1e-10`, `atol = 1e-12`, and the
/// robust sampler `t_{k+1} = t_k + (1/nu1) ln(1 + nu0/(nu2 |x_k| + nu3))`.
mod hand_written {
    use super::*;

    const NU: [f64; 4] = [0.14, 61.1945, 3.3, 7.86];
    const ETA: f64 = 8.0;
    const HORIZON: f64 = 15.0;
    const W_ON: (f64, f64, f64) = (7.4, 8.92, 0.6);

    /// The plant `[x | J]` with the input `u` held and the disturbance `w`.
    struct Held {
        u: [f64; 2],
        w: f64,
    }

    impl ode_solvers::System<f64, Vector4<f64>> for Held {
        fn system(&self, _t: f64, y: &Vector4<f64>, dy: &mut Vector4<f64>) {
            dy[0] = self.u[0];
            dy[1] = self.u[1] + self.w;
            dy[2] = ETA * y[0] * y[1];
            dy[3] = y[0] * y[0] + y[1] * y[1] + y[2] * y[2] + self.u[0] * self.u[0] + self.u[1] * self.u[1];
        }
    }

    fn control(x: &[f64; 3]) -> [f64; 2] {
        let [x1, x2, x3] = *x;
        [-x1 * x2 - 2.0 * x2 * x3 - x1 - x3, 2.0 * x1 * x2 * x3 + 3.0 * x3 * x3 - x2]
    }

    fn disturbance(t: f64) -> f64 {
        if W_ON.0 <= t && t < W_ON.1 {
            W_ON.2
        } else {
            0.0
        }
    }

    /// Holds and cost of the run from `x0`.
    pub fn run(x0: [f64; 3]) -> (u64, f64) {
        let mut y = Vector4::new(x0[0], x0[1], x0[2], 0.0);
        let (mut t, mut holds) = (0.0, 0);
        while t < HORIZON {
            let x = [y[0], y[1], y[2]];
            let r = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
            let h = (NU[0] / (NU[2] * r + NU[3])).ln_1p() / NU[1];
            let t_next = (t + h).min(HORIZON);
            let u = control(&x);
            holds += 1;
            // One solver per piece of the hold on which w is constant.
            let mut t0 = t;
            for cut in [W_ON.0, W_ON.1, t_next] {
                if cut <= t0 || cut > t_next {
                    continue;
                }
                let mut solver = ode_solvers::Dopri5::new(Held { u, w: disturbance(t0) }, t0, cut, cut - t0, y, 1e-10, 1e-12);
                solver.set_output(OutputType::Sparse);
                solver.integrate().expect("integrates");
                y = *solver.y_out().last().expect("a state");
                t0 = cut;
            }
            t = t_next;
        }
        (holds, y[3])
    }
}

criterion_group!(benches, rigid_body_table2, rigid_body_table1_events, rigid_body_network, sampler_formula);
criterion_main!(benches);
