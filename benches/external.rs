//! The cost of the external-controller protocol: a whole 10-s, 500 Hz simulation (5000 round
//! trips) of the acrobot balanced by the Python LQR example submission, against the built-in LQR:
//! on the bench's own thread (nothing pinned, as `dpbench simulate`), in a one-worker pool (worker
//! and process share a CPU, as in a sweep) and two at once in a two-worker pool (both cores busy).
//! Per-step overhead ≈ (external − built-in) / 5000.
//! Skipped with a message where `python3` is missing.

use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};

use dpbench::control::external::find_on_path;
use dpbench::control::{load_controller, DesignContext, LoadedController};
use dpbench::model::{ModelParams, Robot};
use dpbench::sim::{simulate, SimConfig, System};
use dpbench::State;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn bench(c: &mut Criterion) {
    if find_on_path("python3").is_err() {
        eprintln!("SKIP: python3 is not on PATH; no external-controller benchmark");
        return;
    }
    let robot = Robot::Acrobot;
    let model = ModelParams::load(&root().join("scenarios/models/design_C.0_model_3.0_leaderboard.toml")).unwrap();
    // near the top, as in scenarios/stabilization.toml: the LQR balances for the whole run
    let cfg = SimConfig { x0: State::new(3.191592653589793, -0.05, 0.0, 0.0), ..SimConfig::leaderboard() };
    let ctx = DesignContext { model, robot, sim: cfg.clone(), log_dir: None };
    let load = |file: &str| load_controller(&root().join(file), &ctx).unwrap();
    let builtin = load("controllers/acrobot/lqr.toml");
    let python = load("examples/python_lqr/controller.toml");
    let system = System::for_robot(model, robot);
    let sim = |c: &LoadedController| {
        let out = simulate(&system, &cfg, c.spec.build(0).as_mut(), 0, &mut ());
        assert!(out.divergence.is_none(), "{:?}", out.divergence);
        out.steps
    };

    let mut g = c.benchmark_group("external");
    g.sample_size(10);
    g.bench_function("sim_10s_builtin_lqr", |b| b.iter(|| sim(&builtin)));
    g.bench_function("sim_10s_python_lqr_unpinned", |b| b.iter(|| sim(&python)));
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    g.bench_function("sim_10s_python_lqr_one_worker", |b| b.iter(|| one.install(|| sim(&python))));
    // two runs at once, one per core, each with its own pooled process
    let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    g.bench_function("sim_10s_python_lqr_two_parallel", |b| {
        b.iter(|| two.install(|| rayon::join(|| sim(&python), || sim(&python))))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
