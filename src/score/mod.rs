//! Scores: performance metrics of a run, RealAI scores, robustness scores, combined score
//! (`benchmark-and-scores.md` §3–4), and the scores table computed from the run table.

mod metrics;
mod realai;
mod robustness;
mod run_row;
mod runs_table;
mod score_table;
#[cfg(test)]
pub(crate) mod testing;
mod weights;

pub use metrics::{Metrics, MetricsTracker};
pub use realai::{Performance, PerformanceMetric, RealAiWeights, ScoreVersion};
pub use robustness::{combined_score, criterion_robustness, overall_robustness, CRITERIA, NOMINAL};
pub use run_row::{runs_dataframe, RunRow};
pub use runs_table::{check_runs, nominal_runs, require_columns, NominalRun, KEY_COLUMNS};
pub use score_table::{score_runs, ScoreTable, SCORE_COLUMNS, SCORE_KEYS};
pub use weights::Weights;
