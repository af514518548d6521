//! Conformance with the reference's plant and simulator, on values computed by running the
//! reference (`tests/fixtures/plant/`, copied from the project's golden data; see its README).

use std::path::{Path, PathBuf};

use nalgebra::Matrix2;

mod common;

use dpbench::control::{Controller, ControllerSpec, ReplaySpec, TorqueTable};
use dpbench::model::{ModelParams, Plant, Robot};
use dpbench::sim::{simulate, Integrator, SimConfig, System, Trace};
use dpbench::{State, Torque};

struct Set {
    dir: &'static str,
    /// The robot whose reduced `B` the benchmark's plant uses; `None` for the raw sets (`B = I`).
    robot: Option<Robot>,
    /// Joint the `sin` controller drives.
    sin_joint: usize,
}

const SETS: [Set; 4] = [
    Set { dir: "pendubot_lb_designA0_model2.0", robot: Some(Robot::Pendubot), sin_joint: 0 },
    Set { dir: "acrobot_lb_designC0_model3.0", robot: Some(Robot::Acrobot), sin_joint: 1 },
    Set { dir: "raw_designA0_model2.0", robot: None, sin_joint: 0 },
    Set { dir: "raw_designC0_model3.0", robot: None, sin_joint: 1 },
];

fn fixture(set: &Set, file: &str) -> PathBuf {
    common::fixture("plant").join(set.dir).join(file)
}

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r.records().map(|rec| rec.unwrap().iter().map(|s| s.parse::<f64>().unwrap()).collect()).collect();
    (header, rows)
}

fn params(set: &Set) -> ModelParams {
    ModelParams::load(&fixture(set, "params.toml")).unwrap()
}

/// The benchmark's system: reduced `B` and the file's limits for the leaderboard sets, `B = I`
/// and limits [10, 10] for the raw sets.
fn system(set: &Set) -> System {
    let p = params(set);
    match set.robot {
        Some(robot) => System::for_robot(p, robot),
        None => System {
            plant: Plant::new(p, Matrix2::identity()),
            torque_limit: Torque::new(p.tl1, p.tl2),
            passive_joint: None,
        },
    }
}

/// `|a − b| ≤ 1e-12·max(|b|, 1)`: single evaluations differ from the reference only by summation
/// order and the 2×2 inverse (numpy's LU inverse), a few ulps.
fn assert_close(a: f64, b: f64, what: &str) {
    assert!((a - b).abs() <= 1e-12 * b.abs().max(1.0), "{what}: {a:e} vs golden {b:e} (diff {:e})", (a - b).abs());
}

#[test]
fn forward_dynamics_and_terms_match_every_golden_sample() {
    for set in &SETS {
        let p = params(set);
        let full = Plant::new(p, Matrix2::identity());
        let selected = system(set).plant;
        let (h, rows) = read_csv(&fixture(set, "dynamics_samples.csv"));
        assert_eq!(rows.len(), 50);
        let col = |name: &str| h.iter().position(|c| c == name).unwrap();
        for (i, r) in rows.iter().enumerate() {
            let x = State::new(r[0], r[1], r[2], r[3]);
            let u = Torque::new(r[4], r[5]);
            let what = |t: &str| format!("{} sample {i} {t}", set.dir);
            let m = full.mass_matrix(x[1]);
            assert_close(m[(0, 0)], r[col("M11")], &what("M11"));
            assert_close(m[(0, 1)], r[col("M12")], &what("M12"));
            assert_close(m[(1, 0)], r[col("M21")], &what("M21"));
            assert_close(m[(1, 1)], r[col("M22")], &what("M22"));
            let c = full.coriolis_times_qd(&x);
            assert_close(c[0], r[col("Cqd1")], &what("Cqd1"));
            assert_close(c[1], r[col("Cqd2")], &what("Cqd2"));
            let g = full.gravity(&x);
            assert_close(g[0], r[col("G1")], &what("G1"));
            assert_close(g[1], r[col("G2")], &what("G2"));
            let f = full.friction(&x);
            assert_close(f[0], r[col("F1")], &what("F1"));
            assert_close(f[1], r[col("F2")], &what("F2"));
            let a = full.forward_dynamics(&x, &u);
            assert_close(a[0], r[col("ddq1")], &what("ddq1"));
            assert_close(a[1], r[col("ddq2")], &what("ddq2"));
            let a = selected.forward_dynamics(&x, &u);
            assert_close(a[0], r[col("ddq1_sel")], &what("ddq1_sel"));
            assert_close(a[1], r[col("ddq2_sel")], &what("ddq2_sel"));
        }
    }
}

/// The golden `sin` controller: `1.5·sin(2π·1.0·t)` on one joint.
#[derive(Debug)]
struct SinSpec(usize);
struct Sin(usize);
impl Controller for Sin {
    fn control(&mut self, t: f64, _: &State) -> Torque {
        let mut u = Torque::zeros();
        u[self.0] = 1.5 * (2.0 * std::f64::consts::PI * 1.0 * t).sin();
        u
    }
}
impl ControllerSpec for SinSpec {
    fn build(&self, _: u64) -> Box<dyn Controller> {
        Box::new(Sin(self.0))
    }
}

fn run(set: &Set, spec: &dyn ControllerSpec, integrator: Integrator) -> Trace {
    let cfg = SimConfig { integrator, t_final: 3.0, x0: State::new(0.7, -0.4, 0.3, -0.2), ..SimConfig::leaderboard() };
    let mut trace = Trace::default();
    let outcome = simulate(&system(set), &cfg, spec.build(0).as_mut(), 0, &mut trace);
    assert!(outcome.divergence.is_none());
    trace
}

/// Every open-loop trajectory within 1e-9 absolute at every step, same number of rows: per-step
/// differences of a few ulps grow by at most ~1e3 over 3 s on these chaotic-free horizons, well
/// below 1e-9; a wrong term or step order would show at 1e-6 or worse within a few steps.
fn compare(set: &Set, name: &str, trace: &Trace) {
    let (_, rows) = read_csv(&fixture(set, name));
    assert_eq!(trace.x.len(), rows.len(), "{} {name}: row count", set.dir);
    assert_eq!(rows.len(), 1502);
    let mut worst = 0.0f64;
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(trace.t[k], r[0], "{} {name} row {k}: time", set.dir);
        for i in 0..4 {
            let d = (trace.x[k][i] - r[1 + i]).abs();
            worst = worst.max(d);
            assert!(d <= 1e-9, "{} {name} row {k} x{i}: {} vs {} (diff {d:e})", set.dir, trace.x[k][i], r[1 + i]);
        }
        if k + 1 < rows.len() {
            for j in 0..2 {
                assert!((trace.u[k][j] - r[5 + j]).abs() <= 1e-12, "{} {name} row {k} u{j}", set.dir);
            }
        }
    }
    eprintln!("{} {name}: max |Δx| = {worst:e}", set.dir);
}

#[test]
fn open_loop_trajectories_match_golden_rk4_and_euler() {
    for set in &SETS {
        for (integrator, tag) in [(Integrator::Rk4, "rk4"), (Integrator::Euler, "euler")] {
            let zero = dpbench::control::ZeroSpec;
            compare(set, &format!("sim_zero_{tag}.csv"), &run(set, &zero, integrator));
            compare(set, &format!("sim_sin_{tag}.csv"), &run(set, &SinSpec(set.sin_joint), integrator));
        }
    }
}

#[test]
fn replaying_golden_torques_reproduces_golden_states() {
    for set in &SETS {
        for tag in ["rk4", "euler"] {
            let name = format!("sim_sin_{tag}.csv");
            let table = TorqueTable::load(&fixture(set, &name)).unwrap();
            let replay = ReplaySpec { table: std::sync::Arc::new(table) };
            let integrator = if tag == "rk4" { Integrator::Rk4 } else { Integrator::Euler };
            compare(set, &name, &run(set, &replay, integrator));
        }
    }
}


/// The plant has the reference's bits wherever the golden machine's numpy and this one's agree. `C·q̇`
/// and `q̈2` are bit-identical on all 200 golden samples. `q̈1` is too, except where the golden values'
/// numpy (2.4.6 on a CPU whose OpenBLAS kernels fuse the multiply-subtract of the inverse's back
/// substitution) rounded once less than numpy does on an FMA CPU without them (2.3.5 and 2.4.6 alike,
/// `tests/fixtures/numpy_bits/`): on those samples the fused variant, computed here, gives the golden
/// bits. A wrong operation order anywhere else would fail on most samples.
#[test]
fn plant_terms_have_the_reference_bits() {
    let mut fused_only = 0;
    for set in &SETS {
        let full = Plant::new(params(set), Matrix2::identity());
        let selected = system(set).plant;
        let (h, rows) = read_csv(&fixture(set, "dynamics_samples.csv"));
        let col = |name: &str| h.iter().position(|c| c == name).unwrap();
        for (i, r) in rows.iter().enumerate() {
            let x = State::new(r[0], r[1], r[2], r[3]);
            let u = Torque::new(r[4], r[5]);
            let c = full.coriolis_times_qd(&x);
            for (plant, sel) in [(&full, ""), (&selected, "_sel")] {
                let a = plant.forward_dynamics(&x, &u);
                let what = |t: &str| format!("{} sample {i} {t}{sel}", set.dir);
                assert_eq!(a[1].to_bits(), r[col(&format!("ddq2{sel}"))].to_bits(), "{}", what("ddq2"));
                let golden = r[col(&format!("ddq1{sel}"))];
                if a[0].to_bits() != golden.to_bits() {
                    assert_eq!(fused_back_substitution_ddq1(plant, &x, &u).to_bits(), golden.to_bits(), "{}", what("ddq1"));
                    fused_only += 1;
                }
            }
            assert_eq!(c[0].to_bits(), r[col("Cqd1")].to_bits(), "{} sample {i} Cqd1", set.dir);
            assert_eq!(c[1].to_bits(), r[col("Cqd2")].to_bits(), "{} sample {i} Cqd2", set.dir);
        }
    }
    assert!(fused_only < 60, "{fused_only} of 400 q̈1 values need the fused variant");
}

/// `q̈1` with the inverse's first row from a fused back substitution: `fma(−b, x, 1)/a` instead of
/// `(1 − b·x)/a` (both by the reciprocal of `a`), the rest as `Plant::forward_dynamics` (no row swap:
/// `|M12| < M11` for every golden set).
fn fused_back_substitution_ddq1(plant: &Plant, x: &State, u: &Torque) -> f64 {
    let m = plant.mass_matrix(x[1]);
    let (a, b, d) = (m[(0, 0)], m[(0, 1)], m[(1, 1)]);
    assert!(b.abs() <= a.abs());
    let force = plant.gravity(x) + plant.b * u - plant.coriolis_times_qd(x) - plant.friction(x);
    let l = b * (1.0 / a);
    let (inv_a, inv_d) = (1.0 / a, 1.0 / (d - l * b));
    let (x1c0, x1c1) = (-l * inv_d, inv_d);
    let (i00, i01) = ((-b).mul_add(x1c0, 1.0) * inv_a, (-b).mul_add(x1c1, 0.0) * inv_a);
    i00.mul_add(force[0], i01 * force[1])
}
