//! One SAC update (actor + twin critics + targets, batch 256) and its building block, one
//! forward + backward + Adam step of a critic-sized MLP, for the network sizes in question.
//! Updates per second = 1 / (time of `sac_update`).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use dpbench::rl::adam::Adam;
use dpbench::rl::mlp::{Mlp, MlpCache};
use dpbench::rl::replay::{Batch, ReplayBuffer};
use dpbench::rl::sac::{Sac, SacConfig, ACT_DIM, OBS_DIM};

fn config(h: usize) -> SacConfig {
    SacConfig {
        hidden: vec![h, h],
        lr_actor: 3e-3,
        lr_critic: 3e-3,
        lr_alpha: 3e-3,
        gamma: 0.99,
        tau: 0.005,
        batch_size: 256,
        target_entropy: -1.0,
        init_log_alpha: 0.0,
    }
}

fn bench(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut buffer = ReplayBuffer::new(10_000, OBS_DIM, ACT_DIM);
    for _ in 0..10_000 {
        let o: [f32; 4] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
        let n: [f32; 4] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
        buffer.push(&o, &[rng.random_range(-1.0..1.0)], rng.random_range(-10.0..10.0), &n, false);
    }
    let mut group = c.benchmark_group("sac_update_batch256");
    for h in [64usize, 128, 256] {
        let mut sac = Sac::new(config(h), &mut rng);
        let mut batch = Batch::new(256, OBS_DIM, ACT_DIM);
        group.bench_with_input(BenchmarkId::from_parameter(format!("{h}x{h}")), &h, |b, _| {
            b.iter(|| {
                buffer.sample(&mut rng, &mut batch);
                sac.update(&batch, &mut rng)
            })
        });
    }
    group.finish();

    // The comparison point: fwd + bwd + Adam of a 6→h→h→1 network on a batch of 256.
    let mut group = c.benchmark_group("mlp_fwd_bwd_adam_6_h_h_1_batch256");
    for h in [64usize, 256] {
        let mut net = Mlp::new(&[6, h, h, 1], &mut rng);
        let mut cache = MlpCache::new(&net, 256);
        let mut adam = Adam::new(net.params.len(), 1e-3);
        let x: Vec<f32> = (0..256 * 6).map(|_| rng.random_range(-1.0..1.0)).collect();
        let d: Vec<f32> = (0..256).map(|_| rng.random_range(-1.0..1.0)).collect();
        let mut grad = vec![0.0; net.params.len()];
        group.bench_with_input(BenchmarkId::from_parameter(format!("{h}x{h}")), &h, |b, _| {
            b.iter(|| {
                net.forward(&x, 256, &mut cache);
                grad.fill(0.0);
                net.backward(&mut cache, &d, Some(&mut grad), None);
                adam.step(&mut net.params, &grad);
            })
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
