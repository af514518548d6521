//! Settings of one simulation: integrator, step, horizon, start state and the imperfections.

use super::{Integrator, Perturbation, Resets};
use crate::State;

/// Which part of the measured state is delayed (`docs/simulator.md`, "One step", 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DelayMode {
    /// No delay, whatever the delay value.
    #[default]
    None,
    /// Positions and velocities come from the past state.
    Posvel,
    /// Only velocities come from the past state; positions are current.
    Vel,
}

/// A delay mode name other than `posvel`, `vel` or `none`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown delay mode `{0}`: expected `posvel`, `vel` or `none`")]
pub struct UnknownDelayMode(pub String);

impl std::str::FromStr for DelayMode {
    type Err = UnknownDelayMode;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "posvel" => Ok(DelayMode::Posvel),
            "vel" => Ok(DelayMode::Vel),
            "none" => Ok(DelayMode::None),
            other => Err(UnknownDelayMode(other.to_string())),
        }
    }
}

/// The imperfections of the robustness benchmark. The default is the ideal simulator.
#[derive(Debug, Clone, PartialEq)]
pub struct Imperfections {
    /// Standard deviation of Gaussian noise added to each measured state component.
    pub meas_noise_sigma: [f64; 4],
    /// Measurement delay (s); rounded down to whole steps, `trunc(delay/dt)`.
    pub delay_s: f64,
    /// Which components of the measurement are delayed; [`DelayMode::None`] disables the delay whatever `delay_s`.
    pub delay_mode: DelayMode,
    /// Standard deviation of Gaussian torque noise per joint (added before clipping).
    pub torque_noise_sigma: [f64; 2],
    /// Torque responsiveness `k` in `u = u_last + k·(u_cmd − u_last)`; 1 is ideal.
    pub response: f64,
    /// Additive torque pulses (after clipping).
    pub perturbation: Option<Perturbation>,
    /// Random resets (simulation v3): a schedule and the reset controller.
    pub resets: Option<Resets>,
}

impl Default for Imperfections {
    fn default() -> Self {
        Imperfections {
            meas_noise_sigma: [0.0; 4],
            delay_s: 0.0,
            delay_mode: DelayMode::None,
            torque_noise_sigma: [0.0; 2],
            response: 1.0,
            perturbation: None,
            resets: None,
        }
    }
}

/// Settings of one simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// Fixed-step scheme advancing the plant by `dt` per step, the applied torque held over the step.
    pub integrator: Integrator,
    /// Step (s).
    pub dt: f64,
    /// Start time (s); the loop runs while the accumulated time is below `t_final`.
    pub t0: f64,
    /// End time (s): no step starts once the time accumulated from `t0` has reached it (`sim::step_count`).
    pub t_final: f64,
    /// True start state `x_0 = [q1, q2, q̇1, q̇2]` (rad, rad/s); zeros is hanging down at rest.
    pub x0: State,
    /// Noise, delay, torque responsiveness, perturbations and resets of the run (default: none).
    pub imperfections: Imperfections,
}

impl SimConfig {
    /// The leaderboards' settings: RK4, dt 0.002 s, 10 s, from hanging down, no imperfection.
    pub fn leaderboard() -> Self {
        SimConfig {
            integrator: Integrator::Rk4,
            dt: 0.002,
            t0: 0.0,
            t_final: 10.0,
            x0: State::zeros(),
            imperfections: Imperfections::default(),
        }
    }

    /// Steps of the run from the closed form `ceil((t_final − t0)/dt)`, at least 0: an estimate
    /// ([`super::step_count`]'s loop may take one step more or less, and would itself take as long as
    /// the run) for limits and capacities.
    pub fn steps_estimate(&self) -> f64 {
        ((self.t_final - self.t0) / self.dt).ceil().max(0.0)
    }

    /// Delay in whole steps, `trunc(delay/dt)`, or 0 when the mode is `None`. A delay longer than the
    /// run is cut to the run's steps + 2 (more than the run can take): every measurement is then `x_0`,
    /// as it would be with the full delay, and the delay buffer stays the size of the run (fuzz
    /// `margins_scenario` seeds 100021, 100354: delays of 10¹² s and 10³⁰⁸ s).
    #[allow(clippy::neg_cmp_op_on_partial_ord, reason = "written so that NaN fails the test too")]
    pub fn delay_steps(&self) -> usize {
        let imp = &self.imperfections;
        if imp.delay_mode == DelayMode::None || !(imp.delay_s > 0.0) {
            0
        } else {
            let run = self.steps_estimate() + 2.0;
            (imp.delay_s / self.dt).trunc().min(run) as usize
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn estimates_steps_in_closed_form() {
        let sim = SimConfig::leaderboard();
        assert_eq!(sim.steps_estimate(), 5000.0);
        let long = SimConfig { t_final: 1e12, ..SimConfig::leaderboard() };
        assert_eq!(long.steps_estimate(), 5e14);
    }
}
