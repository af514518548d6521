//! SAC actor inference: one call of a 4→256→256→1 actor (goal ≤ 10 µs), on dense random weights
//! (about half the ReLU units active, the worst realistic case) and, when `../shared` exists, on
//! the reference's pendubot policy (very sparse activations).

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};

use dpbench::control::policy::{load_sb3_actor, Dense, SacActor};

/// Deterministic values in [−0.5, 0.5)·scale.
fn values(n: usize, seed: u64, scale: f64) -> Vec<f64> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (((s >> 40) as f64 / (1u64 << 24) as f64) - 0.5) * scale
        })
        .collect()
}

fn random_actor() -> SacActor {
    let l0 = Dense::from_row_major(256, 4, &values(1024, 1, 1.0), &values(256, 2, 0.2)).unwrap();
    let l1 = Dense::from_row_major(256, 256, &values(65536, 3, 0.125), &values(256, 4, 0.2)).unwrap();
    let mu = Dense::from_row_major(1, 256, &values(256, 5, 0.125), &[0.0]).unwrap();
    let ls = Dense::from_row_major(1, 256, &values(256, 6, 0.125), &[0.0]).unwrap();
    SacActor::new(vec![l0, l1], mu, ls).unwrap()
}

fn bench(c: &mut Criterion) {
    let obs = [0.3, -0.8, 0.1, -0.05];
    let actor = random_actor();
    let mut ws = actor.workspace();
    c.bench_function("sac_actor_4_256_256_1_dense_random", |b| b.iter(|| actor.forward(black_box(&obs), &mut ws).mu[0]));
    let reference = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/reference-data/pendubot_design_A.0_model_2.0_sac_policy.safetensors");
    if reference.exists() {
        let actor = load_sb3_actor(&reference).unwrap();
        let mut ws = actor.workspace();
        c.bench_function("sac_actor_reference_pendubot", |b| b.iter(|| actor.forward(black_box(&obs), &mut ws).mu[0]));
    } else {
        eprintln!("SKIPPED sac_actor_reference_pendubot: {} not found", reference.display());
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
