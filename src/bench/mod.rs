//! The benchmark: scenario schema (with v3's `[resets]`), criteria → runs expansion, the parallel
//! runner.

mod batch;
mod criterion;
mod grid;
mod plan;
mod resets;
mod runner;
mod scenario;
pub use crate::model::variation;

pub use criterion::{Criterion, CriterionKind, NoiseMode, PulseSettings};
pub use grid::{linspace, Grid};
pub use plan::{expand, filter, run_seed, Only, RunSpec};
pub use resets::ScenarioResets;
pub use runner::{run_one, run_plan, SweepResult};
pub use scenario::{RobotEntry, Scenario, ScenarioError};
