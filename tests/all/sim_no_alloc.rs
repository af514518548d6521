//! The step loop allocates nothing per step under either passive-joint rule, with resets: the counting
//! global allocator of the test binary (`common::alloc_count`, per thread) sees as many allocations in a
//! 4-s run as in a 1-s run with the same resets (what `Episode::new` allocates once).

use crate::common;
use crate::common::alloc_count::allocations;

use dpbench::control::Controller;
use dpbench::model::Robot;
use dpbench::sim::{
    simulate, Imperfections, PassiveJoint, Reset, ResetParams, ResetSchedule, Resets, SimConfig, System,
};
use dpbench::{State, Torque};

/// Torques both joints (a feedback, so the state matters).
struct Both;
impl Controller for Both {
    fn control(&mut self, _: f64, x: &State) -> Torque {
        Torque::new(0.3 - 0.1 * x[2], -0.5 * x[1] - 0.1 * x[3])
    }
}

#[test]
fn no_allocation_per_step_under_either_rule() {
    let model = common::models::load(common::models::V3);
    let schedule = ResetSchedule::new(vec![
        Reset { t_start: 0.3, target: [1.0, -1.0] },
        Reset { t_start: 0.6, target: [-2.0, 0.5] },
    ])
    .unwrap();
    let resets = Resets { schedule, params: ResetParams::default(), gravity_model: model };
    for rule in [PassiveJoint::Clip, PassiveJoint::ReferenceV3] {
        let system = System::with_rule(model, Robot::Acrobot, rule);
        let count = |t_final: f64| {
            let imperfections = Imperfections { resets: Some(resets.clone()), ..Default::default() };
            let cfg = SimConfig { t_final, imperfections, ..SimConfig::leaderboard() };
            let before = allocations();
            let out = simulate(&system, &cfg, &mut Both, 1, &mut ());
            let n = allocations() - before;
            assert!(out.divergence.is_none() && out.passive_impulse_nms > 0.0, "{rule:?}: {out:?}");
            (n, out.steps)
        };
        let (short, short_steps) = count(1.0);
        let (long, long_steps) = count(4.0);
        assert_eq!((short_steps, long_steps), (500, 2001), "the accumulated-time step count");
        assert!(short > 0, "the counter sees Episode::new's allocations");
        assert_eq!(long, short, "{rule:?}: allocations grow with the step count");
    }
}
