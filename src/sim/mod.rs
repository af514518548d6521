//! The simulator: integrators, the step loop in the reference's order, imperfections, trace
//! recording and success tests (spec `plant-and-simulator.md` §3–4, `benchmark-and-scores.md` §2, §4.2).

mod config;
mod integrator;
mod observers;
mod perturbation;
mod reset_schedule;
mod simulator;
pub mod success;
mod trace;

pub use config::{DelayMode, Imperfections, SimConfig};
pub use integrator::{step_count, Integrator};
pub use perturbation::{Perturbation, Pulse};
pub use reset_schedule::{
    DrawParams, Reset, ResetCsvError, ResetSchedule, ResetScheduleError, ResetSource, ResetSourceError, RESET_COLUMNS,
};
pub use simulator::{simulate, Divergence, Observer, SimOutcome, System};
pub use trace::Trace;
