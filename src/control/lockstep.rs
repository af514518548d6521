//! Lockstep batches: a controller that serves many runs at once, asked once per control step for all
//! the runs that need a torque then (protocol-2 external controllers, `docs/controller-protocol.md`).

use crate::{State, Torque};

/// One run asking for a torque in a lockstep step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ask {
    /// The run's index in the batch (its position in [`Lockstep::start`]'s `runs`).
    pub run: usize,
    /// The measured state.
    pub x: State,
    /// This is the run's first step after a reset of simulation v3 ended.
    pub after_reset: bool,
}

/// A controller that can serve runs in lockstep (returned by `ControllerSpec::lockstep`).
pub trait Lockstep: Send + Sync {
    /// The most runs in one batch.
    fn batch(&self) -> usize;

    /// Begin a batch of runs, each given as (controller seed, start state).
    fn start(&self, runs: &[(u64, State)]) -> Box<dyn LockstepBatch>;
}

/// One batch in progress.
pub trait LockstepBatch {
    /// The torques for the runs in `asked` at time `t` (s), written to `out` (cleared first), one per
    /// entry of `asked` in its order: the torque, or why the run fails.
    fn control(&mut self, t: f64, asked: &[Ask], out: &mut Vec<Result<Torque, String>>);
}
