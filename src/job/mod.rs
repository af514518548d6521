//! The main job, `dpbench run`, as a library function: a scenario's sweep (or one shard of it),
//! journaled and resumable, then its tables, scores and report — what the CLI and the Python
//! package's `dpbench.run` both call.

// A job's errors (polars' and the report's inside) are returned once per job, never in a loop: their
// size costs nothing measurable, and boxing each variant would only add noise.
#![allow(clippy::result_large_err)]

mod report_meta;
mod run;
mod tables;

pub use report_meta::{controller_infos, report_meta};
pub use run::{failure_summary, run_scenario, JobError, RunJob, RunOutcome, RunTables};
pub use tables::{output_dirs, sweep_tables, write_scores_and_report, write_tables, Tables, TablesError};
