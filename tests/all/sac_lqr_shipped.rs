//! The policies dpbench trained itself (`controllers/<robot>/sac_lqr/`): SAC+LQR with them swings
//! the robot up in the nominal v1 simulation (RK4, 500 Hz, 10 s, from hanging down) — the v1
//! success test holds and the final state is still in the v1 goal box — and their provenance
//! records a training of at most 60 CPU-minutes (both stages of a warm start together).

use crate::common;

use common::{models, root};
use dpbench::control::{load_controller, DesignContext};
use dpbench::model::Robot;
use dpbench::sim::success::{in_goal, swingup_time, SuccessTest};
use dpbench::sim::{simulate, SimConfig, System, Trace};

fn check(robot: Robot, model: &str) {
    let root = root();
    let params = models::load(model);
    let ctx = DesignContext::new(params, robot);
    let loaded = load_controller(&root.join(format!("controllers/{robot}/sac_lqr.toml")), &ctx).unwrap();
    let system = System::for_robot(params, robot);
    let cfg = SimConfig::leaderboard();
    let mut trace = Trace::with_capacity(5001, false);
    let out = simulate(&system, &cfg, loaded.spec.build(0).as_mut(), 0, &mut trace);
    assert!(out.divergence.is_none());
    let v1 = SuccessTest::v1();
    let n = trace.steps();
    let t_up = swingup_time(&trace.t[..n], &trace.x[..n], params.l1, params.l2, cfg.t_final);
    eprintln!("{robot}: swing-up time {t_up:.3} s, final state {:?}", trace.x.last().unwrap().as_slice());
    assert!(v1.evaluate(&trace), "{robot}: the v1 success test fails");
    assert!(in_goal(trace.x.last().unwrap(), &v1.goal, &v1.eps), "{robot}: not in the v1 goal box at the end");
    assert!(t_up < 10.0, "{robot}: no final uninterrupted up stretch");

    let provenance = |dir: &str| -> Option<toml::Table> {
        let text = std::fs::read_to_string(root.join(format!("controllers/{robot}/{dir}/provenance.toml"))).ok()?;
        Some(text.parse().unwrap())
    };
    let prov = provenance("sac_lqr").unwrap();
    // the budget is CPU time of one thread (user time); policies trained before it was recorded give wall
    // time; a warm start's budget includes the stage it started from
    let cpu = |p: &toml::Table| p.get("cpu_time_s").unwrap_or(&p["wall_time_s"]).as_float().unwrap();
    let stage1 = prov.get("init_policy").map(|_| provenance("sac_lqr/stage1").expect("stage 1's provenance"));
    let spent = cpu(&prov) + stage1.as_ref().map_or(0.0, cpu);
    assert!(spent <= 3600.0, "{robot}: trained for {spent} s, more than the 60-minute budget");
    assert_eq!(prov["robot"].as_str(), Some(robot.name()));
}

#[test]
fn shipped_pendubot_policy_swings_up_under_sac_lqr() {
    check(Robot::Pendubot, models::PENDUBOT_V1);
}

#[test]
fn shipped_acrobot_policy_swings_up_under_sac_lqr() {
    check(Robot::Acrobot, models::ACROBOT_V1);
}
