//! The recorded time series of one run (an observer).

use super::Observer;
use crate::{State, Torque};

/// The recorded time series of one run. `t` and `x` have one entry more than the other columns:
/// the final time and true state, which have no measurement and no torque.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    /// Times `t_0 … t_N` (s), accumulated step by step.
    pub t: Vec<f64>,
    /// Per step, the measurement the controller was given (with the run's delay and noise).
    pub x_meas: Vec<State>,
    /// True states `x_0 … x_N` (rad, rad/s).
    pub x: Vec<State>,
    /// Per step, the commanded torque `[u1, u2]` (N·m), as the controller (or the reset controller) gave it.
    pub u_cmd: Vec<Torque>,
    /// Per step, the applied torque `ν_k` (N·m): after responsiveness, noise, clipping and perturbation.
    pub u: Vec<Torque>,
    /// Runs with resets only (else empty): per row with a torque, whether the reset controller gave it.
    pub reset: Vec<bool>,
    /// Whether the run had resets, so its table has a `reset` column even when no row was recorded
    /// (a run that failed before its first step).
    pub with_resets: bool,
}

impl Trace {
    /// An empty trace with room for `steps` steps, so recording does not allocate, of a run with
    /// resets or without.
    pub fn with_capacity(steps: usize, with_resets: bool) -> Self {
        Trace {
            t: Vec::with_capacity(steps + 1),
            x_meas: Vec::with_capacity(steps),
            x: Vec::with_capacity(steps + 1),
            u_cmd: Vec::with_capacity(steps),
            u: Vec::with_capacity(steps),
            reset: Vec::with_capacity(if with_resets { steps } else { 0 }),
            with_resets,
        }
    }

    /// Number of steps (rows with a torque).
    pub fn steps(&self) -> usize {
        self.u.len()
    }
}

impl Observer for Trace {
    fn step(&mut self, t: f64, x_meas: &State, x: &State, u_cmd: &Torque, u: &Torque) {
        self.t.push(t);
        self.x_meas.push(*x_meas);
        self.x.push(*x);
        self.u_cmd.push(*u_cmd);
        self.u.push(*u);
    }

    fn finish(&mut self, t: f64, x: &State) {
        self.t.push(t);
        self.x.push(*x);
    }

    fn reset_row(&mut self, active: bool) {
        self.reset.push(active);
    }
}
