//! Scores: performance metrics of a run, RealAI scores, robustness scores, combined score, v3 uptime
//! (`docs/scores.md`), bootstrap intervals, and the scores table computed from the run table. Keys, labels and weights
//! come from [`crate::schema`].

pub mod bootstrap;
mod error;
mod metrics;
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
pub use error::{ScoreError, WeightError};
pub use metrics::{Metrics, MetricsTracker};
pub use realai::{realai_v3, Performance, RealAiWeights};
pub use robustness::{combined_score, criterion_robustness, overall_robustness, CRITERIA, NOMINAL};
pub use run_row::{runs_dataframe, RunRow};
pub use runs_table::{check_runs, nominal_runs, NominalRun};
pub use score_table::{score_runs, ScoreTable};
pub use seed_spread::{seed_spread, seeds_dataframe, SeedSpread, Spread, SPREAD_COLUMNS};
pub use uptime::{Uptime, UptimeTracker, SWINGUP_DEADTIME_S, UP_HEIGHT};
pub use weights::Weights;
