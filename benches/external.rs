//! The cost of the external-controller protocol: a whole 10-s, 500 Hz simulation (5000 round
//! trips) of the acrobot balanced by the Python LQR example submission, against the built-in LQR:
//! on the bench's own thread (nothing pinned, as `dpbench simulate`), in a one-worker pool (worker
//! and process share a CPU, as in a sweep) and two at once in a two-worker pool (both cores busy).
//! Per-step overhead ≈ (external − built-in) / 5000.
//!
//! Protocol 2: a sweep of 256 runs of 10 s on one worker, in one lockstep batch, of a trivial batched
//! policy (`tests/fixtures/python/zero_batch.py`, zero torque; binary framing with numpy if installed, and
//! JSON framing) against the built-in zero controller: per-step overhead of a 256-run batch ≈
//! (external − built-in) / 5000. And the numpy SAC+LQR example (`examples/python_sac_lqr`, in one batch)
//! against the built-in `sac_lqr` on 64 runs.
//! Skipped with a message where `python3` is missing.

use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};

use dpbench::bench::{expand, filter, run_plan, Only, Scenario};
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

/// A scenario of 256 runs (nominal and 255 noisy repetitions) of 10 s for the pendubot, with the built-in
/// zero controller, the zero batch policy in binary and JSON framing, the built-in and the numpy SAC+LQR.
fn protocol2_scenario(dir: &Path) -> std::path::PathBuf {
    let python = root().join("python").display().to_string();
    let script = root().join("tests/fixtures/python/zero_batch.py").display().to_string();
    for (name, env) in [("zero_batch", ""), ("zero_batch_json", ", DPBENCH_CLIENT_FRAMING = \"json\"")] {
        let sub = dir.join(name);
        std::fs::create_dir_all(&sub).unwrap();
        std::fs::write(
            sub.join("controller.toml"),
            format!(
                "type = \"external\"\ncommand = \"python3\"\nargs = [{script:?}]\nenv = {{ PYTHONPATH = {python:?}{env} }}\nprotocol = 2\nbatch = 256\n"
            ),
        )
        .unwrap();
    }
    let file = dir.join("p2.toml");
    std::fs::write(
        &file,
        format!(
            "version = \"v1\"\nseed = 1\n[simulation]\nt_final = 10.0\n[criteria.measurement_noise]\nvalues = [0.01]\nrepetitions = 255\n\
             [[robots]]\nrobot = \"pendubot\"\nmodel = {:?}\ncontrollers = [{:?}, {:?}, {:?}, \"*/controller.toml\"]\n",
            root().join("scenarios/models/design_A.0_model_2.0_leaderboard.toml").display().to_string(),
            root().join("controllers/common/zero.toml").display().to_string(),
            root().join("controllers/pendubot/sac_lqr.toml").display().to_string(),
            root().join("examples/python_sac_lqr/controller.toml").display().to_string(),
        ),
    )
    .unwrap();
    file
}

fn bench_protocol2(c: &mut Criterion) {
    if find_on_path("python3").is_err() {
        eprintln!("SKIP: python3 is not on PATH; no protocol-2 benchmark");
        return;
    }
    let dir = std::env::temp_dir().join(format!("dpbench-bench-external-{}", std::process::id()));
    let scenario = Scenario::load_with_logs(&protocol2_scenario(&dir), Some(&dir.join("logs"))).unwrap();
    let mut g = c.benchmark_group("external_protocol2");
    g.sample_size(10);
    for (name, runs) in
        [("zero", 256), ("zero_batch", 256), ("zero_batch_json", 256), ("sac_lqr", 64), ("python_sac_lqr", 64)]
    {
        let only: Only = format!("controller={name}").parse().unwrap();
        let plan: Vec<_> = filter(expand(&scenario), &scenario, &[only]).into_iter().take(runs).collect();
        g.bench_function(format!("sweep_{runs}x10s_{name}"), |b| b.iter(|| run_plan(&scenario, &plan, 1).unwrap()));
    }
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, bench, bench_protocol2);
criterion_main!(benches);
