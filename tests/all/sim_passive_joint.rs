//! The passive-joint rule (`docs/simulator.md`, "The passive joint"): under `clip` the passive joint's
//! torque is clipped to 0, under `reference-v3` both joints are driven within the model file's limits;
//! either way `passive_impulse_nms` sums what the controller asked of the passive joint outside resets.

use crate::common;

use dpbench::control::{load_controller, Controller, DesignContext};
use dpbench::model::{ModelParams, Robot};
use dpbench::sim::{
    simulate, Imperfections, PassiveJoint, Reset, ResetParams, ResetSchedule, Resets, SimConfig, System, Trace,
};
use dpbench::{State, Torque};

fn v3() -> ModelParams {
    common::models::load(common::models::V3)
}

/// A constant torque on both joints.
struct Constant(Torque);
impl Controller for Constant {
    fn control(&mut self, _: f64, _: &State) -> Torque {
        self.0
    }
}

/// 2 s from hanging down, with resets at the given times (targets [1, −1]) or none.
fn cfg(resets: &[f64]) -> SimConfig {
    let resets = (!resets.is_empty()).then(|| Resets {
        schedule: ResetSchedule::new(resets.iter().map(|&t_start| Reset { t_start, target: [1.0, -1.0] }).collect())
            .unwrap(),
        params: ResetParams::default(),
        gravity_model: v3(),
    });
    SimConfig {
        t_final: 2.0,
        imperfections: Imperfections { resets, ..Default::default() },
        ..SimConfig::leaderboard()
    }
}

fn run(robot: Robot, rule: PassiveJoint, c: &mut dyn Controller, cfg: &SimConfig) -> (f64, Trace) {
    let mut trace = Trace::default();
    let out = simulate(&System::with_rule(v3(), robot, rule), cfg, c, 1, &mut trace);
    assert_eq!(out.divergence, None);
    (out.passive_impulse_nms, trace)
}

#[test]
fn clip_zeroes_the_passive_torque_and_reference_v3_applies_it_within_the_file_limit() {
    let c = cfg(&[]);
    let dt = c.dt;
    for (robot, u, passive) in
        [(Robot::Acrobot, Torque::new(0.5, 0.0), 0), (Robot::Pendubot, Torque::new(0.0, -8.0), 1)]
    {
        let (clip_impulse, clip) = run(robot, PassiveJoint::Clip, &mut Constant(u), &c);
        let (v3_impulse, applied) = run(robot, PassiveJoint::ReferenceV3, &mut Constant(u), &c);
        assert_eq!(clip.steps(), 1000);
        // what was asked is the same under both rules: |u_passive| · dt per step (summed step by step)
        let asked = (0..1000).fold(0.0, |s: f64, _| s + u[passive].abs() * dt);
        assert_eq!(clip_impulse, asked, "{robot}");
        assert_eq!(v3_impulse, asked, "{robot}");
        // clip: nothing reaches the joint, the pendulum stays down; reference-v3: clipped to tl = 6 N·m
        assert!(clip.u.iter().all(|v| v[passive] == 0.0), "{robot}");
        assert!(clip.x.iter().all(|x| *x == State::zeros()), "{robot}");
        let limited = u[passive].clamp(-6.0, 6.0);
        assert!(applied.u.iter().all(|v| v[passive] == limited), "{robot}: {}", applied.u[0]);
        assert!(applied.x.last().unwrap()[passive].abs() > 0.1, "{robot}: the passive joint was driven");
    }
}

#[test]
fn a_controller_that_leaves_the_passive_joint_alone_runs_bit_for_bit_alike_under_both_rules() {
    let c = cfg(&[0.7]);
    for robot in [Robot::Acrobot, Robot::Pendubot] {
        let file = common::root().join(format!("controllers/{robot}/energy_lqr.toml"));
        let ctx = DesignContext::new(v3(), robot);
        let spec = load_controller(&file, &ctx).unwrap().spec;
        let (a_impulse, a) = run(robot, PassiveJoint::Clip, spec.build(3).as_mut(), &c);
        let (b_impulse, b) = run(robot, PassiveJoint::ReferenceV3, spec.build(3).as_mut(), &c);
        assert_eq!((a_impulse, b_impulse), (0.0, 0.0), "{robot}");
        assert_eq!(a.x, b.x, "{robot}");
        assert_eq!(a.u, b.u, "{robot}");
        assert!(a.u.iter().any(|u| u[1 - robot.actuated_joint()] == 0.0 && u[robot.actuated_joint()] != 0.0));
    }
}

#[test]
fn the_reset_controllers_torque_is_not_counted() {
    let c = cfg(&[0.5, 1.2]);
    let (impulse, trace) = run(Robot::Acrobot, PassiveJoint::Clip, &mut Constant(Torque::new(2.0, 0.0)), &c);
    let outside = trace.reset.iter().filter(|r| !**r).count();
    assert!((1000 - 202..=1000 - 200).contains(&outside), "two resets of 100 or 101 steps: {outside}");
    // the reset controller drives the passive joint, but only the wrapped controller's asks are summed
    assert!(trace.u.iter().zip(&trace.reset).any(|(u, r)| *r && u[0] != 0.0));
    let expected = (0..outside).fold(0.0, |s: f64, _| s + 2.0 * c.dt);
    assert_eq!(impulse, expected);
}
