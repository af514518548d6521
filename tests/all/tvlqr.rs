//! TVLQR: the shipped controllers swing both robots up on the v1 and v2 models and stay up; the
//! shipped trajectories respect the torque limit and satisfy the dynamics; the reference's own
//! trajectories (in `../shared/reference-data`, skipped visibly when absent) give the reference's
//! gains and swing up too.

use std::f64::consts::PI;
use std::path::Path;

use crate::common;

use common::models::{v1 as v1_model, v2 as v2_model};
use common::reference::reference_file;
use common::{root, tempdir};
use dpbench::control::tvlqr::{riccati_gains, TvlqrWeights};
use dpbench::control::{load_controller, DesignContext, ErrorWrap, LqrSpec, LqrWeights, Trajectory};
use dpbench::model::{ModelParams, Plant, Robot};
use dpbench::sim::success::SuccessTest;
use dpbench::sim::{simulate, Integrator, SimConfig, System, Trace};
use dpbench::State;
use nalgebra::{Matrix2, Matrix4};

/// A leaderboard run (RK4, 2 ms, 10 s, from hanging down) of a controller file.
fn run(file: &Path, params: ModelParams, robot: Robot) -> Trace {
    let ctx = DesignContext::new(params, robot);
    let loaded = load_controller(file, &ctx).unwrap_or_else(|e| panic!("{e}"));
    let system = System::for_robot(params, robot);
    let mut trace = Trace::with_capacity(5000, false);
    let out = simulate(&system, &SimConfig::leaderboard(), loaded.spec.build(0).as_mut(), 0, &mut trace);
    assert!(out.divergence.is_none(), "{}: {:?}", file.display(), out.divergence);
    trace
}

/// Final state within ε = (0.1, 0.1, 0.5, 0.5) of the top after wrapping (issue item 9).
fn up_at_end(trace: &Trace) -> bool {
    let x = trace.x[trace.x.len() - 1];
    let e = ErrorWrap::Lqr.error(&x, &State::new(PI, 0.0, 0.0, 0.0));
    e[0].abs() < 0.1 && e[1].abs() < 0.1 && e[2].abs() < 0.5 && e[3].abs() < 0.5
}

#[test]
fn shipped_tvlqr_swings_up_on_v1_and_v2() {
    for robot in Robot::ALL {
        for (name, params) in [("tvlqr", v1_model(robot)), ("tvlqr_v2", v2_model())] {
            let trace = run(&root().join(format!("controllers/{robot}/{name}.toml")), params, robot);
            assert!(SuccessTest::v1().evaluate(&trace), "{robot} {name}: v1 success");
            assert!(SuccessTest::v2().evaluate(&trace), "{robot} {name}: v2 success");
            assert!(up_at_end(&trace), "{robot} {name}: up at the end, {:?}", trace.x.last());
            assert!(trace.u.iter().all(|u| u[1 - robot.actuated_joint()] == 0.0), "passive joint has no torque");
        }
    }
}

/// The shipped trajectories: within their 5 N·m limit, and their torques replayed open loop on
/// their own grid reproduce their states over the first second to 1e-9 (they are exact rollouts
/// of the simulator's step; the CSV round-trips every value exactly, so only the accumulated
/// simulator time could pick a different row, which the replay tolerance rules out).
#[test]
fn shipped_trajectories_respect_limits_and_dynamics() {
    for robot in Robot::ALL {
        for (name, params) in [("tvlqr", v1_model(robot)), ("tvlqr_v2", v2_model())] {
            let path = root().join(format!("controllers/{robot}/{name}/trajectory.csv"));
            let traj = Trajectory::load(&path).unwrap();
            assert!(traj.u.iter().all(|u| u.amax() <= 5.0), "{}", path.display());
            let goal_err = traj.x[traj.len() - 1] - State::new(PI, 0.0, 0.0, 0.0);
            assert!(goal_err.amax() < 1e-2, "{}: final state error {goal_err:?}", path.display());
            let dt = traj.t[1] - traj.t[0];
            let plant = Plant::for_robot(params, robot);
            let steps = (1.0 / dt).round() as usize;
            let mut x = traj.x[0];
            let mut worst: f64 = 0.0;
            for i in 0..steps {
                x = Integrator::Rk4.step(&plant, &x, &traj.u[i], dt);
                worst = worst.max((x - traj.x[i + 1]).amax());
            }
            assert!(worst < 1e-9, "{}: open-loop replay deviates by {worst:e}", path.display());
        }
    }
}

fn diag(v: [f64; 4]) -> Matrix4<f64> {
    Matrix4::from_diagonal(&State::from(v))
}

/// `printed` parsed, with half a unit of its last printed digit as the tolerance.
fn printed(s: &str) -> (f64, f64) {
    let decimals = s.split('.').nth(1).map_or(0, |d| d.len()) as i32;
    (s.parse().unwrap(), 0.5 * 10f64.powi(-decimals))
}

/// The reference's raw TVLQR gains (an independent computation with central-difference
/// Jacobians, printed to 3–4 significant digits): equal to half a unit of the last printed digit
/// plus 1e-5 relative (the difference between its finite-difference and our analytic Jacobians).
#[test]
fn reference_trajectories_give_the_reference_gains() {
    let q = diag([0.64, 0.56, 0.13, 0.037]);
    let r = Matrix2::identity() * 0.82;
    let close = |got: f64, want: &str| {
        let (w, tol) = printed(want);
        (got - w).abs() <= tol + 1e-5 * w.abs()
    };
    if let Some(p) = reference_file("pendubot_design_A.0_model_2.1_ilqr_1_trajectory.csv") {
        let params = v1_model(Robot::Pendubot);
        let lqr = LqrSpec::design(
            &params,
            Robot::Pendubot,
            State::new(PI, 0.0, 0.0, 0.0),
            &LqrWeights::diagonal([0.97, 0.93, 0.39, 0.26], 0.11, 1000.0, 0.0),
        )
        .unwrap();
        let traj = Trajectory::load(&p).unwrap();
        let k = riccati_gains(&Plant::for_robot(params, Robot::Pendubot), &traj, &TvlqrWeights { q, r, qf: lqr.s })
            .unwrap();
        for (i, want) in [
            (0, ["-0.6215", "-0.7411", "0.4891", "-0.1081"]),
            (2999, ["0.1705", "1.261", "0.6219", "0.06863"]),
            (5997, ["-0.00661", "-0.00638", "-0.00156", "-0.00093"]),
        ] {
            for j in 0..4 {
                assert!(close(k[i][(0, j)], want[j]), "pendubot K_{i}[{j}] = {} vs {}", k[i][(0, j)], want[j]);
                assert_eq!(k[i][(1, j)], 0.0);
            }
        }
        assert_eq!(k[5998], nalgebra::Matrix2x4::zeros());
    }
    if let Some(p) = reference_file("acrobot_design_C.0_model_3.1_ilqr_2_trajectory.csv") {
        let params = v1_model(Robot::Acrobot);
        let traj = Trajectory::load(&p).unwrap();
        let k = riccati_gains(&Plant::for_robot(params, Robot::Acrobot), &traj, &TvlqrWeights { q, r, qf: q * 100.0 })
            .unwrap();
        for (i, want) in [
            (0, ["-2.026", "-0.7062", "0.1408", "0.3556"]),
            (1000, ["-69.31", "-29.91", "-14.20", "-6.895"]),
            (1998, ["-0.4077", "0.6250", "-1.128", "0.6255"]),
        ] {
            for j in 0..4 {
                assert!(close(k[i][(1, j)], want[j]), "acrobot K_{i}[{j}] = {} vs {}", k[i][(1, j)], want[j]);
            }
        }
    }
}

/// The reference's leaderboard configurations (docs/controllers.md, `type = "tvlqr"`) on the reference's trajectories swing up.
#[test]
fn reference_trajectories_swing_up() {
    let dir = tempdir();
    let cases = [
        (
            Robot::Pendubot,
            "pendubot_design_A.0_model_2.1_ilqr_1_trajectory.csv",
            "Qf = \"lqr\"\n[lqr]\nQ = [0.97, 0.93, 0.39, 0.26]\nR = 0.11\ncost_to_go_cut = 1000.0\nfailure_value = 0.0\nswitch_box = [0.05, 0.05, 0.1, 0.1]\n",
        ),
        (Robot::Acrobot, "acrobot_design_C.0_model_3.1_ilqr_2_trajectory.csv", "Qf = [64.0, 56.0, 13.0, 3.7]\n"),
    ];
    for (robot, name, tail) in cases {
        let Some(p) = reference_file(name) else { continue };
        let file = dir.path().join(format!("{robot}.toml"));
        let text = format!(
            "type = \"tvlqr\"\ntrajectory = {:?}\nQ = [0.64, 0.56, 0.13, 0.037]\nR = 0.82\n{tail}",
            p.display().to_string()
        );
        std::fs::write(&file, text).unwrap();
        let trace = run(&file, v1_model(robot), robot);
        assert!(SuccessTest::v1().evaluate(&trace), "{robot}: v1 success on the reference trajectory");
        assert!(up_at_end(&trace), "{robot}: up at the end, {:?}", trace.x.last());
    }
}

#[test]
fn bad_tvlqr_files_name_the_key() {
    let dir = tempdir();
    let ctx = DesignContext::new(v1_model(Robot::Pendubot), Robot::Pendubot);
    let err = |text: &str| {
        let f = dir.path().join("c.toml");
        std::fs::write(&f, text).unwrap();
        load_controller(&f, &ctx).unwrap_err().to_string()
    };
    let e = err("type = \"tvlqr\"\ntrajectory = \"missing.csv\"\n");
    assert!(e.contains("key `trajectory`:") && e.contains("missing.csv"), "{e}");
    std::fs::write(dir.path().join("t.csv"), "time,pos1,pos2,vel1,vel2,tau1,tau2\n0,0,0,0,0,0,0\n0.1,0,0,0,0,0,0\n")
        .unwrap();
    let e = err("type = \"tvlqr\"\ntrajectory = \"t.csv\"\nQf = \"lqr\"\n");
    assert!(e.contains("key `Qf`: `lqr` needs an [lqr] stage"), "{e}");
    let e = err("type = \"tvlqr\"\ntrajectory = \"t.csv\"\n[lqr]\nQ = [1, 1, 1, 1]\nR = 1\n");
    assert!(e.contains("key `lqr.switch_box`: missing"), "{e}");
    let e = err("type = \"tvlqr\"\ntrajectory = \"t.csv\"\nnum_break = 0\n");
    assert!(e.contains("key `num_break`"), "{e}");
    assert!(err("type = \"tvlqr\"\ntrajectory = \"t.csv\"\nQ = [1, 1, 1, 1]\nQf = [1, 1, 1, 1]\ndt = 1\n")
        .contains("key `dt`: unknown key"));
}
