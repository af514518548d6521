//! The simulated system, the observer interface, run outcomes, and [`simulate`]: one run as a loop over
//! an [`Episode`].

use super::{Controller, Episode, SimConfig};
use crate::model::{ModelParams, Plant, Robot};
use crate::{State, Torque};

/// What the simulator does with torque a controller puts on the robot's passive joint outside resets
/// (`[simulation] passive_joint`, `docs/simulator.md`, "The passive joint").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PassiveJoint {
    /// The robot's own actuation: the passive joint's torque is clipped to 0 (`"clip"`).
    #[default]
    Clip,
    /// The ICRA 2025 simulation stage: both joints driven (`B = I`), each clipped to the model file's
    /// limit for that joint (`"reference-v3"`).
    ReferenceV3,
}

/// A `passive_joint` value other than `clip` or `reference-v3`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown passive-joint rule `{0}`: expected `clip` or `reference-v3`")]
pub struct UnknownPassiveJoint(pub String);

impl std::str::FromStr for PassiveJoint {
    type Err = UnknownPassiveJoint;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "clip" => Ok(PassiveJoint::Clip),
            "reference-v3" => Ok(PassiveJoint::ReferenceV3),
            other => Err(UnknownPassiveJoint(other.to_string())),
        }
    }
}

impl PassiveJoint {
    /// The name in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            PassiveJoint::Clip => "clip",
            PassiveJoint::ReferenceV3 => "reference-v3",
        }
    }
}

/// The simulated system: the plant, the torque limits the simulator clips to, and which joint is the
/// robot's passive one.
#[derive(Debug, Clone)]
pub struct System {
    /// The dynamics integrated each step, with the actuation matrix `B` of the rule (the robot's reduced
    /// `B`, or `I`).
    pub plant: Plant,
    /// Symmetric limits `|u_i| ≤ torque_limit_i`; the passive joint's is 0 under [`PassiveJoint::Clip`].
    pub torque_limit: Torque,
    /// Index of the robot's passive joint, whose commanded torque is summed into
    /// [`SimOutcome::passive_impulse_nms`]; `None` for a system with both joints actuated (no robot).
    pub passive_joint: Option<usize>,
}

impl System {
    /// The robustness benchmark's system: reduced `B` of the robot, the file's limit on the
    /// actuated joint and 0 on the passive one, whatever the file says.
    pub fn for_robot(params: ModelParams, robot: Robot) -> Self {
        Self::with_rule(params, robot, PassiveJoint::Clip)
    }

    /// The system under a passive-joint rule: [`System::for_robot`] for [`PassiveJoint::Clip`];
    /// `B = I` and the file's limits `tl1`, `tl2` on both joints for [`PassiveJoint::ReferenceV3`].
    pub fn with_rule(params: ModelParams, robot: Robot, rule: PassiveJoint) -> Self {
        let a = robot.actuated_joint();
        let passive_joint = Some(1 - a);
        match rule {
            PassiveJoint::Clip => {
                let mut torque_limit = Torque::zeros();
                torque_limit[a] = [params.tl1, params.tl2][a];
                System { plant: Plant::for_robot(params, robot), torque_limit, passive_joint }
            }
            PassiveJoint::ReferenceV3 => System {
                plant: Plant::new(params, nalgebra::Matrix2::identity()),
                torque_limit: Torque::new(params.tl1, params.tl2),
                passive_joint,
            },
        }
    }
}

/// Receives every recorded sample of a run. Row `k` is `(t_k, measured state given to the
/// controller, true state x_k, commanded torque, applied torque ν_k)`; `finish` gets the last
/// time and true state, which have no torque.
pub trait Observer {
    /// Row `k`, before the step is integrated: time `t_k` (s), the measurement the controller was given,
    /// the true state `x_k`, the commanded torque and the applied torque `ν_k` (N·m).
    fn step(&mut self, t: f64, x_meas: &State, x: &State, u_cmd: &Torque, u: &Torque);
    /// Once, when the run is finished ([`Episode::finish`], at `t_final` or early): the last time (s) and
    /// true state.
    fn finish(&mut self, t: f64, x: &State);
    /// In runs with resets only: called before each `step`, true when that row's torque came from the
    /// reset controller.
    fn reset_row(&mut self, _active: bool) {}
}

/// Observer that records nothing.
impl Observer for () {
    fn step(&mut self, _: f64, _: &State, _: &State, _: &Torque, _: &Torque) {}
    fn finish(&mut self, _: f64, _: &State) {}
}

/// Why a run stopped early.
#[derive(Debug, Clone, PartialEq)]
pub struct Divergence {
    /// Time (s) of the end: `t_k` of the step whose torque was non-finite, `t_{k+1}` after a step whose
    /// state is non-finite or blown up.
    pub t: f64,
    /// What happened: the non-finite torque (with the commanded one), "non-finite state", the blow-up, or
    /// the controller's own reason when it failed.
    pub reason: String,
    /// The controller failed (e.g. an external process died), rather than the simulation
    /// diverging.
    pub controller_failed: bool,
}

impl Divergence {
    /// `diverged at t = … s: …` or `controller failed at t = … s: …` (the `failure_reason` of
    /// `runs.parquet`).
    pub fn describe(&self) -> String {
        let what = if self.controller_failed { "controller failed" } else { "diverged" };
        format!("{what} at t = {:.4} s: {}", self.t, self.reason)
    }
}

/// Result of a simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct SimOutcome {
    /// Integration steps taken.
    pub steps: usize,
    /// Accumulated time (s) when the run ended.
    pub t_end: f64,
    /// True state at `t_end`.
    pub x_end: State,
    /// `Some` if the run ended early on a non-finite torque or state, or a blow-up.
    pub divergence: Option<Divergence>,
    /// `Σ |u_cmd,passive| · dt` over the applied steps outside resets (N·m·s): what the controller asked
    /// of the robot's passive joint, whether the rule clipped or applied it; 0 for a controller that
    /// leaves it alone.
    pub passive_impulse_nms: f64,
}

/// States beyond this magnitude (rad or rad/s) count as a blow-up and end the run.
pub(super) const BLOW_UP: f64 = 1e8;

/// One simulation in the reference's order of operations: per step, [`Episode::measure`], then the
/// reset controller's torque during a reset ([`Episode::reset_torque`]) or
/// `u_cmd = controller.control(t_k, x_meas)` (the controller owns its filter), then [`Episode::apply`]
/// (the steps are numbered in [`Episode`]'s documentation). Nothing is allocated per step.
pub fn simulate<O: Observer + ?Sized>(
    system: &System,
    cfg: &SimConfig,
    controller: &mut dyn Controller,
    noise_seed: u64,
    observer: &mut O,
) -> SimOutcome {
    let mut episode = Episode::new(system, cfg, noise_seed);
    while !episode.is_done() {
        let x_meas = episode.measure();
        let u_cmd = match episode.reset_torque(&x_meas) {
            Some(u) => u,
            None => {
                if episode.take_after_reset() {
                    controller.after_reset();
                }
                controller.control(episode.t(), &x_meas)
            }
        };
        episode.apply(u_cmd, observer, || controller.failure());
    }
    episode.finish(observer)
}
