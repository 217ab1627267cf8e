//! Benchmarks: the rigid body under the robust sampler with the Table 2 settings (hold
//! intervals simulated per second, one core), and the sampler formula itself.
//!
//! Run with `cargo bench -p selftrig`; criterion prints `thrpt` in hold intervals per second.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use selftrig::examples::example;
use selftrig::scenario::from_str;
use selftrig::sim::Quiet;
use selftrig::strategy::{SelfTrigger, Strategy};
use selftrig_sampler::Universal;
use std::hint::black_box;
use std::time::Duration;

fn rigid_body_table2(c: &mut Criterion) {
    let p = from_str(example("rigid-body-disturbed").expect("built-in"), "rigid-body-disturbed").expect("valid");
    let robust = p.strategies.iter().find(|s| s.kind == selftrig::scenario::StrategyKind::Robust).expect("a robust strategy");
    let sim = p.simulator();
    let x0 = p.initial_conditions[0].clone();
    assert!(matches!(robust.strategy, Strategy::SelfTriggered(SelfTrigger::Universal(_))));
    let once = sim.run(&robust.strategy, &x0, &mut Quiet);
    assert!(once.status.is_ok());
    let mut g = c.benchmark_group("rigid-body-table2");
    g.sample_size(10).measurement_time(Duration::from_secs(8));
    g.throughput(Throughput::Elements(once.updates));
    g.bench_function("robust sampler, 15 s, rtol 1e-10 (elements = hold intervals)", |b| {
        b.iter(|| black_box(sim.run(&robust.strategy, black_box(&x0), &mut Quiet)))
    });
    g.finish();
}

fn sampler_formula(c: &mut Criterion) {
    let s = Universal::new([0.14, 61.1945, 3.3, 7.86]).expect("valid");
    let xs: Vec<f64> = (0..1024).map(|i| i as f64 * 1e-3).collect();
    let mut g = c.benchmark_group("sampler");
    g.throughput(Throughput::Elements(xs.len() as u64));
    g.bench_function("Universal::interval (elements = calls)", |b| {
        b.iter(|| xs.iter().map(|&r| s.interval(black_box(r))).sum::<f64>())
    });
    g.finish();
}

criterion_group!(benches, rigid_body_table2, sampler_formula);
criterion_main!(benches);
