//! The SAC actor, the `sac` controller and SAC+LQR allocate nothing per call: the counting global
//! allocator of the test binary (`common::alloc_count`, per thread) sees zero allocations over many
//! calls after construction.

use crate::common;
use crate::common::alloc_count::allocations;

use common::models::{self, PENDUBOT_V1};
use common::sb3_files::{linear, values};
use dpbench::control::lqr::{LqrSpec, LqrWeights, UPRIGHT};
use dpbench::control::policy::{sb3_actor_from_bytes, ActionMode, History, SacPolicySpec, Scaling};
use dpbench::control::sac_lqr::{SacLqrSpec, REFERENCE_RHO_PENDUBOT};
use dpbench::control::Controller;
use dpbench::model::Robot;
use dpbench::State;

#[test]
fn no_allocation_per_call() {
    let mut t = linear("actor.latent_pi.0", 64, 4, &values(256, 1), &values(64, 2));
    t.extend(linear("actor.latent_pi.2", 48, 64, &values(64 * 48, 3), &values(48, 4)));
    t.extend(linear("actor.mu", 1, 48, &values(48, 5), &values(1, 6)));
    t.extend(linear("actor.log_std", 1, 48, &values(48, 7), &values(1, 8)));
    let actor = sb3_actor_from_bytes(&common::sb3_files::bytes(&t), "p.safetensors").unwrap();
    let params = models::load(PENDUBOT_V1);
    let policy = SacPolicySpec::new(actor, Robot::Pendubot, ActionMode::Sampled, Scaling::default()).unwrap();
    let w = LqrWeights::diagonal([1.92, 1.92, 0.3, 0.3], 0.82, 100.0, 0.0);
    let lqr = LqrSpec::design(&params, Robot::Pendubot, UPRIGHT, &w).unwrap();
    let spec = SacLqrSpec::new(policy.clone(), lqr, REFERENCE_RHO_PENDUBOT, "reference".into());
    // a policy with history (k = 2, 10 ms at 2 ms): its ring is allocated with the instance
    let mut h = linear("actor.latent_pi.0", 64, 14, &values(64 * 14, 9), &values(64, 10));
    h.extend(linear("actor.mu", 1, 64, &values(64, 11), &values(1, 12)));
    h.extend(linear("actor.log_std", 1, 64, &values(64, 13), &values(1, 14)));
    let actor = sb3_actor_from_bytes(&common::sb3_files::bytes(&h), "h.safetensors").unwrap();
    let history = History::new(2, 5, 0.002);
    let with_history =
        SacPolicySpec::with_history(actor, Robot::Pendubot, ActionMode::Sampled, Scaling::default(), history).unwrap();
    let mut hist = with_history.instance(3);
    let mut sac = policy.instance(1);
    let mut both = spec.instance(2);
    let states: Vec<State> =
        (0..200).map(|k| State::new(0.03 * k as f64, -0.02 * k as f64, 0.1 * (k % 7) as f64, -0.3)).collect();
    let before = allocations();
    let mut sum = 0.0;
    for (k, x) in states.iter().enumerate() {
        sum += sac.control(0.0, x)[0] + both.control(0.0, x)[0];
        // every call the next step, but a gap every 50 (the ring refilled)
        sum += hist.control(0.002 * (k + k / 50 * 10) as f64, x)[0];
        sum += both.control(0.0, &State::new(std::f64::consts::PI + 0.01, 0.0, 0.0, 0.0))[0];
    }
    let after = allocations();
    assert!(before > 0, "the counter sees the construction's allocations");
    assert!(sum.is_finite());
    assert!(both.switches() >= 2, "both children exercised");
    assert_eq!(after - before, 0, "allocations during 800 controller calls");
}
