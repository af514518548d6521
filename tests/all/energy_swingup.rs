//! The global baseline `energy_lqr`: v1 success from rest on both v1 leaderboard models, recovery
//! from fixed start configurations on the v3 model (design C.1 / model 1.1), strict loading; and
//! an ignored measurement (`cargo test --release --test all energy_swingup:: -- --ignored --nocapture`)
//! of recovery from random starts and of uptime under v3-style resets for the built-ins.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use nalgebra::Matrix2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use dpbench::control::{load_controller, Controller, DesignContext, LoadedController};
use dpbench::model::{end_effector_height, ModelParams, Plant, Robot};
use dpbench::sim::success::SuccessTest;
use dpbench::sim::{simulate, Integrator, Observer, SimConfig, System};
use dpbench::{State, Torque};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn model(name: &str) -> ModelParams {
    ModelParams::load(&root().join("scenarios/models").join(name)).unwrap()
}

fn v1_model(robot: Robot) -> ModelParams {
    model(match robot {
        Robot::Acrobot => "design_C.0_model_3.0_leaderboard.toml",
        Robot::Pendubot => "design_A.0_model_2.0_leaderboard.toml",
    })
}

fn v3_model() -> ModelParams {
    model("design_C.1_model_1.1_v3.toml")
}

fn energy_file(robot: Robot) -> PathBuf {
    match std::env::var("ENERGY_LQR_DIR") {
        Ok(dir) => Path::new(&dir).join(format!("{robot}.toml")),
        Err(_) => root().join(format!("controllers/{robot}/energy_lqr.toml")),
    }
}

fn load(file: &Path, params: ModelParams, robot: Robot) -> LoadedController {
    load_controller(file, &DesignContext::new(params, robot)).unwrap_or_else(|e| panic!("{e}"))
}

/// Records when the end effector last came up (height > 0.9 (l1 + l2)) and stayed up, and
/// whether the final state is near the top.
struct UpTracker {
    l1: f64,
    l2: f64,
    since: Option<f64>,
}

impl Observer for UpTracker {
    fn step(&mut self, t: f64, _: &State, x: &State, _: &Torque, _: &Torque) {
        let up = end_effector_height(self.l1, self.l2, x[0], x[1]) > 0.9 * (self.l1 + self.l2);
        match (up, self.since) {
            (true, None) => self.since = Some(t),
            (false, Some(_)) => self.since = None,
            _ => {}
        }
    }
    fn finish(&mut self, _: f64, _: &State) {}
}

/// From rest at `q0` (zero velocity) on `params`, `t_final` s: the time from which the end
/// effector stays up to the end, if the final state is also within the v1 box of the top.
fn time_up(c: &LoadedController, params: ModelParams, robot: Robot, q0: [f64; 2], t_final: f64) -> Option<f64> {
    let system = System::for_robot(params, robot);
    let cfg = SimConfig { x0: State::new(q0[0], q0[1], 0.0, 0.0), t_final, ..SimConfig::leaderboard() };
    let mut up = UpTracker { l1: params.l1, l2: params.l2, since: None };
    let out = simulate(&system, &cfg, c.spec.build(0).as_mut(), 0, &mut up);
    let near = dpbench::sim::success::in_goal(&out.x_end, &State::new(PI, 0.0, 0.0, 0.0), &[0.1, 0.1, 0.5, 0.5]);
    if out.divergence.is_none() && near {
        up.since
    } else {
        None
    }
}

#[test]
fn v1_success_from_rest_on_both_leaderboard_models() {
    for robot in Robot::ALL {
        let params = v1_model(robot);
        let c = load(&energy_file(robot), params, robot);
        let system = System::for_robot(params, robot);
        let mut tracker = SuccessTest::v1().tracker();
        let out = simulate(&system, &SimConfig::leaderboard(), c.spec.build(0).as_mut(), 0, &mut tracker);
        assert!(out.divergence.is_none(), "{robot}: {:?}", out.divergence);
        assert!(tracker.success(), "{robot}: v1 success test failed; final state {:?}", out.x_end);
        // and it holds the top to the end
        let t = time_up(&c, params, robot, [0.0, 0.0], 10.0);
        assert!(t.is_some_and(|t| t < 8.0), "{robot}: not held at the top ({t:?})");
    }
}

/// Start configurations (rest) spread over the torus, including the awkward ones: hanging,
/// folded, the passive link up, the whole pendulum just off the top.
const STARTS: [[f64; 2]; 12] = [
    [0.0, 0.0],
    [PI - 0.3, 0.2],
    [-PI + 0.05, 0.0],
    [0.0, PI - 0.01],
    [PI, PI],
    [1.0, -2.5],
    [-2.0, 1.5],
    [2.5, 2.5],
    [-0.5, -3.0],
    [std::f64::consts::FRAC_PI_2, 0.0],
    [-1.2, 0.7],
    [3.0, -1.0],
];

#[test]
fn recovers_from_fixed_starts_on_the_v3_model() {
    for robot in Robot::ALL {
        let c = load(&energy_file(robot), v3_model(), robot);
        let mut sum = 0.0;
        for q0 in STARTS {
            let t = time_up(&c, v3_model(), robot, q0, 10.0);
            println!("{robot} from {q0:?}: up and held from {t:?} s");
            assert!(t.is_some_and(|t| t < 8.0), "{robot} from {q0:?}: not up and held within 8 s ({t:?})");
            sum += t.unwrap_or(0.0);
        }
        let mean = sum / STARTS.len() as f64;
        assert!(mean < 3.5, "{robot}: mean time up {mean} s");
    }
}

fn load_err(text: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("e.toml");
    std::fs::write(&f, text).unwrap();
    let ctx = DesignContext::new(v3_model(), Robot::Acrobot);
    let e = load_controller(&f, &ctx).unwrap_err().to_string();
    assert!(e.starts_with(&f.display().to_string()), "{e}");
    e
}

#[test]
fn bad_energy_lqr_files_name_the_file_and_key() {
    let good = "type = \"energy_lqr\"\nkp = 50\nkd = 10\nke = 20\nv_max = 30\nkick = 20\nkick_energy = 0.02\nenter_level = 30\nexit_level = 300\n";
    let lqr = "[lqr]\nQ = [1, 1, 1, 1]\nR = 0.1\n";
    let ctx = DesignContext::new(v3_model(), Robot::Acrobot);
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("ok.toml");
    std::fs::write(&f, format!("{good}{lqr}")).unwrap();
    assert_eq!(load_controller(&f, &ctx).unwrap().kind, "energy_lqr");

    let e = load_err(&format!("{}{lqr}", good.replace("kp = 50\n", "")));
    assert!(e.contains("key `kp`: missing"), "{e}");
    let e = load_err(&format!("{}{lqr}", good.replace("kd = 10", "kd = -1")));
    assert!(e.contains("key `kd`: expected a finite number > 0, found -1"), "{e}");
    let e = load_err(&format!("{}{lqr}", good.replace("exit_level = 300", "exit_level = 3")));
    assert!(e.contains("key `exit_level`: expected a level >= enter_level (30), found 3"), "{e}");
    let e = load_err(&format!("{good}gain = 1\n{lqr}"));
    assert!(e.contains("key `gain`: unknown key"), "{e}");
    let e = load_err(good);
    assert!(e.contains("key `lqr`: missing"), "{e}");
    let e = load_err(&format!("{good}[lqr]\nR = 0.1\n"));
    assert!(e.contains("key `lqr.Q`: missing"), "{e}");
    let e = load_err(&format!("{good}{lqr}cost_to_go_cut = 5\n"));
    assert!(e.contains("key `lqr.cost_to_go_cut`: unknown key"), "{e}");
    let e = load_err(&format!("{good}{lqr}").replace("ke = 20", "ke = \"big\""));
    assert!(e.contains("key `ke`:"), "{e}");
}

// ---------------------------------------------------------------------------------------------
// Measurements (ignored): recovery from random rest configurations, and uptime under v3-style
// resets, emulated here (docs/controllers.md gives the numbers).

/// Random rest configurations, positions uniform in [−π, π).
fn random_starts(n: usize, seed: u64) -> Vec<[f64; 2]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n).map(|_| [rng.random_range(-PI..PI), rng.random_range(-PI..PI)]).collect()
}

/// One 60-s v3-style run (docs/simulator.md): 15 resets at `linspace(3.75, 56.25, 15) + U(−1, 1)`
/// to rest targets uniform in [−π, π), each driving both joints for 0.2 s with the PID (kp 10,
/// ki 0.1, kd 1 at dt 0.001, history never cleared) plus gravity compensation, clipped to ±6;
/// otherwise the controller's torque, the passive joint's clipped to 0. Returns the uptime (s).
fn v3_uptime(ctrl: &mut dyn Controller, params: ModelParams, robot: Robot, rng: &mut ChaCha8Rng) -> f64 {
    let targets: Vec<[f64; 2]> = (0..15).map(|_| [rng.random_range(-PI..PI), rng.random_range(-PI..PI)]).collect();
    let times: Vec<f64> =
        (0..15).map(|i| 3.75 + i as f64 * (52.5 / 14.0) + 2.0 * (rng.random::<f64>() - 0.5)).collect();
    let plant = Plant::new(params, Matrix2::identity());
    let limit = System::for_robot(params, robot).torque_limit;
    let dt = 0.002;
    let (mut t, mut x) = (0.0f64, State::zeros());
    let (mut in_reset, mut timer, mut last_t, mut counter) = (false, 0.0, 0.0, 0usize);
    let mut goal = [0.0; 2];
    let (mut e_sum, mut e_prev, mut n_err) = ([0.0f64; 2], [0.0f64; 2], 0usize);
    let (mut uptime, mut t_prev) = (0.0, 0.0);
    for _ in 0..30000 {
        if !in_reset && counter < 15 && t >= times[counter] {
            in_reset = true;
            goal = targets[counter];
            timer = 0.0;
            counter += 1;
        }
        if in_reset && timer > 0.2 {
            in_reset = false;
        }
        let u = if in_reset {
            let g = plant.gravity(&x);
            let mut u = Torque::zeros();
            for i in 0..2 {
                let e = goal[i] - x[i];
                e_sum[i] += e;
                let d = if n_err >= 2 { (e - e_prev[i]) / 0.001 } else { 0.0 };
                e_prev[i] = e;
                let pid = (10.0 * e + 0.1 * e_sum[i] * 0.001 + 1.0 * d).clamp(-6.0, 6.0);
                u[i] = (pid - g[i]).clamp(-6.0, 6.0);
            }
            n_err += 1;
            timer += t - last_t;
            u
        } else {
            let u = ctrl.control(t, &x);
            Torque::new(u[0].clamp(-limit[0], limit[0]), u[1].clamp(-limit[1], limit[1]))
        };
        last_t = t;
        if end_effector_height(params.l1, params.l2, x[0], x[1]) > 0.9 * (params.l1 + params.l2) {
            uptime += t - t_prev;
        }
        t_prev = t;
        x = Integrator::Rk4.step(&plant, &x, &u, dt);
        t += dt;
        if !x.iter().all(|v| v.is_finite()) {
            break;
        }
    }
    uptime
}

#[test]
#[ignore]
fn measure_recovery_and_v3_uptime() {
    let n: usize = std::env::var("N_STARTS").ok().and_then(|s| s.parse().ok()).unwrap_or(200);
    let runs: usize = std::env::var("N_RUNS").ok().and_then(|s| s.parse().ok()).unwrap_or(20);
    let seed: u64 = std::env::var("SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(0);
    let params = v3_model();
    for robot in Robot::ALL {
        let c = load(&energy_file(robot), params, robot);
        let starts = random_starts(n, 12 + seed);
        let times: Vec<Option<f64>> = starts.iter().map(|q0| time_up(&c, params, robot, *q0, 10.0)).collect();
        let ok: Vec<f64> = times.iter().filter_map(|t| *t).collect();
        let within = |s: f64| ok.iter().filter(|t| **t <= s).count() as f64 / n as f64;
        let mean = ok.iter().sum::<f64>() / ok.len().max(1) as f64;
        let mut sorted = ok.clone();
        sorted.sort_by(f64::total_cmp);
        let p90 = sorted.get(sorted.len() * 9 / 10).copied().unwrap_or(f64::NAN);
        println!(
            "{robot}: {n} rest starts: up and held by 10 s {:.3}, within 3 s {:.3}, within 5 s {:.3}; \
             time up mean {mean:.3} s, median {:.3} s, p90 {p90:.3} s, max {:.3} s",
            ok.len() as f64 / n as f64,
            within(3.0),
            within(5.0),
            sorted.get(sorted.len() / 2).copied().unwrap_or(f64::NAN),
            sorted.last().copied().unwrap_or(f64::NAN),
        );
        for (i, (q0, t)) in starts.iter().zip(&times).enumerate() {
            if t.is_none() && i < 400 {
                println!("  failed from {q0:?}");
            }
        }
        let mut files = vec![("energy_lqr", energy_file(robot))];
        if std::env::var("ALL").is_ok() {
            files.push(("lqr", root().join(format!("controllers/{robot}/lqr.toml"))));
            files.push(("tvlqr_v2", root().join(format!("controllers/{robot}/tvlqr_v2.toml"))));
            files.push(("zero", root().join("controllers/common/zero.toml")));
        }
        for (name, file) in files {
            let c = load(&file, params, robot);
            let mut rng = ChaCha8Rng::seed_from_u64(2025 + seed);
            let ups: Vec<f64> =
                (0..runs).map(|_| v3_uptime(c.spec.build(0).as_mut(), params, robot, &mut rng)).collect();
            let mean = ups.iter().sum::<f64>() / runs as f64;
            let min = ups.iter().copied().fold(f64::INFINITY, f64::min);
            let max = ups.iter().copied().fold(0.0, f64::max);
            println!(
                "{robot} {name}: v3-style uptime over {runs} schedules: mean {mean:.2} s, min {min:.2}, max {max:.2}"
            );
        }
    }
}
