//! One robustness criterion of the v1 benchmark: the 210 measurement-noise runs of the pendubot LQR
//! (21 σ × 10 repetitions), run through the real runner on all cores.

use criterion::{criterion_group, criterion_main, Criterion};

use dpbench::bench::{expand, filter, run_plan, Only, Scenario};

fn bench(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/stabilization.toml");
    let scenario = Scenario::load(std::path::Path::new(path)).unwrap();
    let only: Vec<Only> = ["robot=pendubot", "controller=lqr", "criterion=measurement_noise"]
        .iter()
        .map(|s| s.parse().unwrap())
        .collect();
    let plan = filter(expand(&scenario), &scenario, &only);
    assert_eq!(plan.len(), 210);
    let mut group = c.benchmark_group("sweep");
    group.sample_size(10);
    group.bench_function("pendubot_lqr_measurement_noise_210_runs", |b| {
        b.iter(|| run_plan(&scenario, &plan, 0).unwrap())
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
