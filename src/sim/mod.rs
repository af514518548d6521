//! The simulator: integrators, the step loop in the reference's order, imperfections, trace
//! recording and success tests (`docs/simulator.md`).

mod config;
mod controller;
mod episode;
mod integrator;
mod observers;
mod perturbation;
mod reset_schedule;
mod resets;
mod simulator;
pub mod success;
mod trace;

pub use config::{DelayMode, Imperfections, SimConfig, UnknownDelayMode};
pub use controller::Controller;
pub use episode::Episode;
pub use integrator::{step_count, Integrator, UnknownIntegrator};
pub use perturbation::{Perturbation, Pulse};
pub use reset_schedule::{
    DrawParams, Reset, ResetCsvError, ResetSchedule, ResetScheduleError, ResetSource, ResetSourceError, RESET_COLUMNS,
};
pub use resets::{numpy_sum, ResetParams, Resets};
pub use simulator::{simulate, Divergence, Observer, PassiveJoint, SimOutcome, System, UnknownPassiveJoint};
pub use trace::Trace;
