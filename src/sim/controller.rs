//! The `Controller` interface the simulator drives: one instance per run, asked for a torque each step.
//!
//! It lives in `sim` (the lowest module that calls it) so that `control`, which implements it, depends on
//! `sim` and never the other way round.

use crate::{State, Torque};

/// A controller instance for one run.
pub trait Controller: Send {
    /// Torque `[u1, u2]` for the measured state at time `t` (s).
    fn control(&mut self, t: f64, x: &State) -> Torque;

    /// Why the controller could not give a torque, once it has returned a non-finite one because
    /// it failed (an external process that crashed, timed out or answered garbage); `None` when a
    /// non-finite torque is simply what the control law computed. The simulator asks only then.
    fn failure(&self) -> Option<String> {
        None
    }

    /// Told once, before the first `control` call after a reset of simulation v3 ended (the
    /// controller was not asked during the reset). Built-in controllers ignore it, as the reference's
    /// do; an external one passes it on to its process.
    fn after_reset(&mut self) {}
}
