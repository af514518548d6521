//! One 10-s, 500 Hz RK4 simulation on a leaderboard model (b = cf = 0), with the zero controller
//! and with a linear state feedback. Target: ≤ 1 ms per simulation (≤ 0.2 µs per step).

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::RowVector4;

use dpbench::control::{Controller, ControllerSpec, ZeroSpec};
use dpbench::model::{ModelParams, Robot};
use dpbench::sim::{simulate, SimConfig, System};
use dpbench::{State, Torque};

struct Linear(RowVector4<f64>);
impl Controller for Linear {
    fn control(&mut self, _: f64, x: &State) -> Torque {
        let e = x - State::new(std::f64::consts::PI, 0.0, 0.0, 0.0);
        Torque::new(0.0, -(self.0 * e)[0])
    }
}

fn bench(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/models/design_C.0_model_3.0_leaderboard.toml");
    let system = System::for_robot(ModelParams::load(std::path::Path::new(path)).unwrap(), Robot::Acrobot);
    let cfg = SimConfig::leaderboard();
    c.bench_function("sim_10s_rk4_zero_controller", |b| {
        b.iter(|| simulate(&system, &cfg, ZeroSpec.build(0).as_mut(), 0, &mut ()))
    });
    // the acrobot's v1 LQR gain, balancing from goal + (0.05, −0.05, 0, 0)
    let near_top =
        SimConfig { x0: State::new(std::f64::consts::PI + 0.05, -0.05, 0.0, 0.0), ..SimConfig::leaderboard() };
    c.bench_function("sim_10s_rk4_linear_feedback", |b| {
        let k = RowVector4::new(-292.5566, -127.8298, -60.18928, -28.97736);
        b.iter(|| simulate(&system, &near_top, &mut Linear(k), 0, &mut ()))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
