//! SAC actor inference: one call of a 4→256→256→1 actor (goal ≤ 10 µs), on dense random weights
//! (about half the ReLU units active, the worst realistic case) and, when `../shared` exists, on
//! the reference's pendubot policy (very sparse activations); and a 10-s, 500 Hz SAC+LQR
//! simulation — with the random actor (it never reaches the LQR: 5000 actor calls) and with the
//! reference's pendubot policy (swing-up in 0.65 s, then LQR).

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};

use dpbench::control::lqr::{LqrSpec, LqrWeights, UPRIGHT};
use dpbench::control::policy::{load_sb3_actor, ActionMode, Dense, SacActor, SacPolicySpec, Scaling};
use dpbench::control::sac_lqr::{SacLqrSpec, REFERENCE_RHO_PENDUBOT};
use dpbench::model::{ModelParams, Robot};
use dpbench::sim::{simulate, SimConfig, System};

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

/// The pendubot v1 SAC+LQR controller (spec §6.4) around `actor`.
fn sac_lqr(actor: SacActor, params: &ModelParams) -> SacLqrSpec {
    let policy = SacPolicySpec::new(actor, Robot::Pendubot, ActionMode::Deterministic, Scaling::default()).unwrap();
    let w = LqrWeights::diagonal([1.92, 1.92, 0.3, 0.3], 0.82, 100.0, 0.0);
    let lqr = LqrSpec::design(params, Robot::Pendubot, UPRIGHT, &w).unwrap();
    SacLqrSpec::new(policy, lqr, REFERENCE_RHO_PENDUBOT, "reference".into())
}

fn bench(c: &mut Criterion) {
    let obs = [0.3, -0.8, 0.1, -0.05];
    let actor = random_actor();
    let mut ws = actor.workspace();
    c.bench_function("sac_actor_4_256_256_1_dense_random", |b| {
        b.iter(|| actor.forward(black_box(&obs), &mut ws).mu[0])
    });
    let reference = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/reference-data/pendubot_design_A.0_model_2.0_sac_policy.safetensors");
    if reference.exists() {
        let actor = load_sb3_actor(&reference).unwrap();
        let mut ws = actor.workspace();
        c.bench_function("sac_actor_reference_pendubot", |b| b.iter(|| actor.forward(black_box(&obs), &mut ws).mu[0]));
    } else {
        eprintln!("SKIPPED sac_actor_reference_pendubot: {} not found", reference.display());
    }

    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/models/design_A.0_model_2.0_leaderboard.toml");
    let params = ModelParams::load(&model).unwrap();
    let system = System::for_robot(params, Robot::Pendubot);
    let cfg = SimConfig::leaderboard();
    let spec = sac_lqr(random_actor(), &params);
    c.bench_function("sim_10s_sac_lqr_random_actor_all_sac", |b| {
        b.iter(|| simulate(&system, &cfg, &mut spec.instance(0), 0, &mut ()))
    });
    if reference.exists() {
        let spec = sac_lqr(load_sb3_actor(&reference).unwrap(), &params);
        c.bench_function("sim_10s_sac_lqr_reference_pendubot", |b| {
            b.iter(|| simulate(&system, &cfg, &mut spec.instance(0), 0, &mut ()))
        });
    } else {
        eprintln!("SKIPPED sac_actor_reference_pendubot: {} not found", reference.display());
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
