//! One planned run's parts, shared by the runner (a run alone) and lockstep batches: its simulator
//! settings and system, its observers and its row of `runs.parquet`.

use rand::SeedableRng;

use super::{variation, Criterion, RunSpec, Scenario};
use crate::schema::PassiveRule;
use crate::score::{realai_v3, MetricsTracker, RunRow, ScoreVersion, UptimeTracker};
use crate::sim::success::GoalTracker;
use crate::sim::{step_count, Observer, PassiveJoint, Perturbation, SimConfig, SimOutcome, System, Trace};
use crate::{seed, State, Torque};

/// The observers of one run: success test, metrics, uptime (runs with resets), and the trace if asked for.
pub(super) struct RunObserver {
    goal: GoalTracker,
    metrics: MetricsTracker,
    uptime: Option<UptimeTracker>,
    trace: Option<Trace>,
}

impl Observer for RunObserver {
    fn step(&mut self, t: f64, x_meas: &State, x: &State, u_cmd: &Torque, u: &Torque) {
        self.goal.step(t, x_meas, x, u_cmd, u);
        self.metrics.step(t, x_meas, x, u_cmd, u);
        self.uptime.step(t, x_meas, x, u_cmd, u);
        self.trace.step(t, x_meas, x, u_cmd, u);
    }

    fn finish(&mut self, t: f64, x: &State) {
        self.goal.finish(t, x);
        self.metrics.finish(t, x);
        self.uptime.finish(t, x);
        self.trace.finish(t, x);
    }

    fn reset_row(&mut self, active: bool) {
        self.goal.reset_row(active);
        self.metrics.reset_row(active);
        self.uptime.reset_row(active);
        self.trace.reset_row(active);
    }
}

/// A planned run's simulator settings and simulated system (the imperfection of its criterion applied).
pub(super) fn run_setup(s: &Scenario, spec: &RunSpec) -> (SimConfig, System) {
    let entry = &s.robots[spec.robot];
    let mut cfg = SimConfig { imperfections: Default::default(), ..s.sim.clone() };
    let mut params = entry.model;
    if let Some(ci) = spec.criterion_index {
        let criterion = &s.criteria[ci];
        cfg.imperfections = criterion.imperfections(spec.value, entry.robot.actuated_joint());
        match criterion {
            Criterion::Model { .. } => {
                params = variation::vary(&entry.model, &spec.parameter, spec.value)
                    .expect("parameter names are validated when the scenario is loaded");
            }
            Criterion::Perturbation { pulses, .. } => {
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed::stream(spec.seed, "perturbation"));
                cfg.imperfections.perturbation = Some(Perturbation::random_gauss(
                    &mut rng,
                    cfg.t_final,
                    cfg.dt,
                    pulses.per_joint,
                    pulses.min_t_dist,
                    pulses.sigma,
                    pulses.amplitude,
                ));
            }
            _ => {}
        }
    }
    // resets (every run of a scenario with [resets]): the reset controller compensates the nominal gravity
    cfg.imperfections.resets =
        s.resets.as_ref().map(|r| r.for_run(spec.seed, entry.model, entry.reset_source.as_ref()));
    (cfg, System::with_rule(params, entry.robot, s.passive_joint))
}

/// A run's observers, fresh.
pub(super) fn run_observer(
    s: &Scenario,
    _spec: &RunSpec,
    system: &System,
    cfg: &SimConfig,
    keep_trace: bool,
) -> RunObserver {
    let params = &system.plant.params;
    let goal = State::from(s.success.goal);
    let tracker = s.success.tracker();
    let metrics = MetricsTracker::new(params.l1, params.l2, cfg.t_final, goal);
    let steps = step_count(cfg.t0, cfg.t_final, cfg.dt);
    let with_resets = cfg.imperfections.resets.is_some();
    let trace = keep_trace.then(|| Trace::with_capacity(steps, with_resets));
    let uptime = with_resets.then(|| UptimeTracker::new(params.l1, params.l2, steps));
    RunObserver { goal: tracker, metrics, uptime, trace }
}

/// A finished run's row of `runs.parquet`, and its trace if one was kept.
pub(super) fn run_row(s: &Scenario, spec: &RunSpec, outcome: SimOutcome, obs: RunObserver) -> (RunRow, Option<Trace>) {
    let entry = &s.robots[spec.robot];
    let controller = &entry.controllers[spec.controller];
    let RunObserver { goal: tracker, metrics, uptime, trace } = obs;
    let passive_impulse_nms = outcome.passive_impulse_nms;
    let failure_reason = outcome.divergence.map(|d| d.describe());
    let uptime = uptime.map(|u| u.uptime());
    // v3: success = at least one counted swing-up; otherwise the scenario's test
    let passed = match (s.version, uptime) {
        (ScoreVersion::V3, Some(u)) => u.swingups >= 1,
        _ => tracker.success(),
    };
    let row = RunRow {
        scenario: s.name.clone(),
        version: s.version.name().to_string(),
        robot: entry.robot.name().to_string(),
        controller: controller.name.clone(),
        criterion: spec.criterion.key().to_string(),
        parameter: spec.parameter.to_string(),
        value: spec.value,
        value_index: spec.value_index as u32,
        repetition: spec.repetition as u32,
        seed: spec.seed,
        success: failure_reason.is_none() && passed,
        metrics: metrics.metrics(),
        failure_reason,
        realai_v3: uptime.map(|u| realai_v3(u.uptime_s)),
        uptime,
        passive_impulse_nms,
        passive_joint: passive_rule(s.passive_joint),
        hardware: None,
    };
    (row, trace)
}

/// The run table's name for the simulator's passive-joint rule.
fn passive_rule(rule: PassiveJoint) -> PassiveRule {
    match rule {
        PassiveJoint::Clip => PassiveRule::Clip,
        PassiveJoint::ReferenceV3 => PassiveRule::ReferenceV3,
    }
}
