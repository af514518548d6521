//! Per-step cost of the LQR and TVLQR control laws, and a whole 10-s TVLQR swing-up simulation
//! (500 Hz RK4, v1 models) with the shipped controller files.

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};

use dpbench::control::{load_controller, DesignContext};
use dpbench::model::{ModelParams, Robot};
use dpbench::sim::{simulate, SimConfig, System};
use dpbench::State;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn v1(robot: Robot) -> ModelParams {
    let name = match robot {
        Robot::Acrobot => "design_C.0_model_3.0_leaderboard.toml",
        Robot::Pendubot => "design_A.0_model_2.0_leaderboard.toml",
    };
    ModelParams::load(&root().join("scenarios/models").join(name)).unwrap()
}

fn bench(c: &mut Criterion) {
    for robot in Robot::ALL {
        let ctx = DesignContext::new(v1(robot), robot);
        let lqr = load_controller(&root().join(format!("controllers/{robot}/lqr.toml")), &ctx).unwrap();
        let mut inst = lqr.spec.build(0);
        let x = State::new(3.1, 0.05, 0.2, -0.1);
        c.bench_function(&format!("lqr_step_{robot}"), |b| b.iter(|| inst.control(black_box(1.0), black_box(&x))));

        let tvlqr = load_controller(&root().join(format!("controllers/{robot}/tvlqr.toml")), &ctx).unwrap();
        let mut inst = tvlqr.spec.build(0);
        let mut k = 0u32;
        c.bench_function(&format!("tvlqr_step_{robot}"), |b| {
            b.iter(|| {
                // sweep the trajectory so every fit piece is visited
                k = (k + 1) % 5000;
                inst.control(black_box(k as f64 * 0.002), black_box(&x))
            })
        });

        let system = System::for_robot(v1(robot), robot);
        let cfg = SimConfig::leaderboard();
        c.bench_function(&format!("sim_10s_tvlqr_swingup_{robot}"), |b| {
            b.iter(|| simulate(&system, &cfg, tvlqr.spec.build(0).as_mut(), 0, &mut ()))
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
