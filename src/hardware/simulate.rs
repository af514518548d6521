//! Simulation against reality (`docs/hardware.md`): a controller simulated on the stage's model
//! from each log's initial measured state for the log's duration, its metrics computed as a
//! simulated run's, and the simulated state and torque resampled at the log's time stamps for the
//! overlay plot and the trajectory gap.

use rayon::prelude::*;

use super::log::Log;
use crate::control::LoadedController;
use crate::model::{ModelParams, Robot};
use crate::schema::{HARDWARE_LINKS_M, HARDWARE_T_FINAL_S};
use crate::score::{Metrics, MetricsTracker};
use crate::sim::{simulate, step_count, SimConfig, System, Trace};
use crate::State;

/// The stage's model for simulation: design C.1 / model 1.0 as identified (friction, damping and
/// motor inertia included, `scenarios/models/design_C.1_model_1.0.toml`), with the 6 N·m limit of
/// the competitions' hardware controllers on the actuated joint. Both `tl1` and `tl2` are set to 6
/// so that the model serves either robot; the simulation ([`System::for_robot`]) uses only the
/// actuated joint's and clips the passive joint's torque to 0.
pub fn stage_model() -> ModelParams {
    let text = include_str!("../../scenarios/models/design_C.1_model_1.0.toml");
    let mut m = ModelParams::from_toml_str(text, "scenarios/models/design_C.1_model_1.0.toml")
        .expect("the shipped model file is valid");
    m.tl1 = 6.0;
    m.tl2 = 6.0;
    m
}

/// One log simulated.
#[derive(Debug, Clone)]
pub struct Simulated {
    /// The simulated run's metrics (a simulated run's rows: the trace without its final row).
    pub metrics: Metrics,
    /// Why the simulation stopped early, if it did.
    pub divergence: Option<String>,
    /// The simulated state at each log time stamp (linear interpolation; NaN after a divergence).
    pub x_at_log: Vec<State>,
    /// The simulated applied torque at each log time stamp (the step's torque, zero-order hold).
    pub u_at_log: Vec<crate::Torque>,
}

/// The value of a trace at `t`: the state interpolated linearly between the rows around it, the
/// torque of the step that contains it (NaN beyond the trace).
fn sample(trace: &Trace, t: f64) -> (State, crate::Torque) {
    let nan = (State::repeat(f64::NAN), crate::Torque::repeat(f64::NAN));
    let n = trace.t.len();
    if n < 2 || t.is_nan() || t < trace.t[0] || t > trace.t[n - 1] {
        return nan;
    }
    let k = trace.t.partition_point(|s| *s <= t).clamp(1, n - 1) - 1;
    let (t0, t1) = (trace.t[k], trace.t[k + 1]);
    let w = if t1 > t0 { (t - t0) / (t1 - t0) } else { 0.0 };
    let x = trace.x[k] + (trace.x[k + 1] - trace.x[k]) * w;
    let u = trace.u.get(k).or(trace.u.last()).copied().unwrap_or(nan.1);
    (x, u)
}

/// Simulate `controller` on `model` from the log's first measured state for its duration (RK4,
/// dt 0.002 s, no imperfection); `seed` seeds a stochastic controller.
pub fn simulate_log(
    controller: &LoadedController,
    model: ModelParams,
    robot: Robot,
    log: &Log,
    seed: u64,
) -> Simulated {
    let t0 = log.t[0];
    let cfg = SimConfig { t_final: log.duration(), x0: log.x[0], ..SimConfig::leaderboard() };
    let system = System::for_robot(model, robot);
    let steps = step_count(cfg.t0, cfg.t_final, cfg.dt);
    let [l1, l2] = HARDWARE_LINKS_M;
    let goal = State::new(std::f64::consts::PI, 0.0, 0.0, 0.0);
    let mut observers = (Trace::with_capacity(steps, false), MetricsTracker::new(l1, l2, HARDWARE_T_FINAL_S, goal));
    let mut instance = controller.spec.build(seed);
    let outcome = simulate(&system, &cfg, instance.as_mut(), seed, &mut observers);
    let (trace, metrics) = observers;
    let (x_at_log, u_at_log): (Vec<State>, Vec<crate::Torque>) = log.t.iter().map(|t| sample(&trace, t - t0)).unzip();
    Simulated { metrics: metrics.metrics(), divergence: outcome.divergence.map(|d| d.describe()), x_at_log, u_at_log }
}

/// Simulate every log of `logs` in parallel (`None` entries stay `None`).
pub fn simulate_logs(
    controller: &LoadedController,
    model: ModelParams,
    robot: Robot,
    logs: &[Option<&Log>],
    seed: u64,
) -> Vec<Option<Simulated>> {
    logs.par_iter().map(|l| l.map(|log| simulate_log(controller, model, robot, log, seed))).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sampling_interpolates_states_and_holds_torques() {
        let tr = Trace {
            t: vec![0.0, 1.0, 2.0],
            x: vec![State::zeros(), State::new(2.0, 0.0, 0.0, 0.0), State::new(4.0, 0.0, 0.0, 0.0)],
            u: vec![crate::Torque::new(1.0, 0.0), crate::Torque::new(3.0, 0.0)],
            ..Default::default()
        };
        assert_eq!(sample(&tr, 0.5).0[0], 1.0);
        assert_eq!(sample(&tr, 0.5).1[0], 1.0);
        assert_eq!(sample(&tr, 1.5).1[0], 3.0);
        assert_eq!(sample(&tr, 2.0).0[0], 4.0);
        assert!(sample(&tr, 2.5).0[0].is_nan());
    }

    #[test]
    fn the_stage_model_is_the_identified_one_with_6_nm() {
        let m = stage_model();
        assert_eq!((m.l1, m.l2, m.tl1, m.tl2), (0.2, 0.3, 6.0, 6.0));
        assert!(m.cf1 > 0.0 && m.b2 > 0.0, "friction as identified");
    }
}
