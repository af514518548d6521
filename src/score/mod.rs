//! Scores: performance metrics of a run, RealAI scores, robustness scores, combined score, v3 uptime
//! (`docs/scores.md`), bootstrap intervals, paired comparisons, and the scores table computed from the run table. Keys, labels and weights
//! come from [`crate::schema`].

#![allow(
    clippy::result_large_err,
    reason = "errors name the table, column and types; they are built once per failed read, never on a hot path"
)]

pub mod bootstrap;
mod compare;
mod error;
mod hardware;
mod intervals;
mod mcnemar;
mod metrics;
mod outcomes;
mod realai;
mod robustness;
mod run_row;
mod runs_table;
mod score_table;
mod seed_spread;
#[cfg(test)]
pub(crate) mod testing;
mod uptime;
mod weights;

pub use crate::schema::{PerformanceMetric, ScoreVersion};
pub use bootstrap::Bootstrap;
pub use compare::{compare, compare_on, CompareError, Comparison, CriterionComparison, OverallComparison};
pub use error::{ScoreError, WeightError};
pub use hardware::{board_runs, hardware_best_runs, hardware_controllers, HardwareController, HardwareExperiment};
pub use intervals::{controller_intervals, ControllerIntervals, Sampling};
pub use mcnemar::mcnemar_exact;
pub use metrics::{Metrics, MetricsTracker};
pub use outcomes::{Level, RunOutcome, RunOutcomes};
pub use realai::{realai_v3, Performance, RealAiWeights};
pub use robustness::{combined_score, criterion_robustness, overall_robustness, CRITERIA, NOMINAL};
pub use run_row::{runs_dataframe, HardwareRun, RunRow};
pub use runs_table::{check_runs, nominal_runs, NominalRun};
pub(crate) use runs_table::{rows_where, strings};
pub use score_table::{score_runs, ScoreTable};
pub use seed_spread::{seed_spread, seeds_dataframe, SeedSpread, Spread, SPREAD_COLUMNS};
pub use uptime::{Uptime, UptimeTracker, SWINGUP_DEADTIME_S, UP_HEIGHT};
pub use weights::Weights;
