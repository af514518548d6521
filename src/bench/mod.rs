//! The benchmark: scenario schema (with v3's `[resets]`), criteria → runs expansion, the parallel
//! runner, plan costs and limits, shards, plan fingerprints and resumable (journaled) sweeps, seed
//! spreads over several scenario seeds ([`seeds`]) and safety-margin searches ([`margins`]).

mod batch;
pub mod cost;
mod criterion;
pub mod fingerprint;
mod grid;
pub mod margins;
mod one_run;
mod plan;
pub mod record;
mod resets;
pub mod resume;
mod runner;
mod scenario;
pub mod seeds;
pub mod shard;
pub use crate::model::variation;

pub use criterion::{Criterion, CriterionKind, NoiseMode, PulseSettings};
pub use grid::{linspace, Grid};
pub use plan::{expand, filter, run_seed, Only, RunSpec};
pub use resets::ScenarioResets;
pub use runner::{run_one, run_plan, run_plan_until, run_plan_with, RunDone, SweepResult};
pub use scenario::{RobotEntry, Scenario, ScenarioError};
