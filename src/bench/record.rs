use std::sync::Arc;

use super::CriterionKind;
use crate::model::Robot;
use crate::score::Metrics;

/// The result of one run: a row of `runs.parquet` (docs/formats.md).
#[derive(Debug, Clone, PartialEq)]
pub struct RunRecord {
    pub robot: Robot,
    pub controller: Arc<str>,
    pub criterion: CriterionKind,
    pub parameter: Arc<str>,
    pub value: f64,
    pub value_index: usize,
    pub repetition: usize,
    pub seed: u64,
    /// The scenario's success test (false for a diverged run).
    pub success: bool,
    pub metrics: Metrics,
    pub failure_reason: Option<String>,
    /// Wall time of the run (s); goes to `timings.parquet` only.
    pub wall_time_s: f64,
}
