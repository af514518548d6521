//! The schema layer (a leaf: it imports nothing from the crate): every criterion key, score key
//! and performance metric with its label, unit, decimals, pooling rule and per-version weights,
//! and the column lists of `runs.parquet`, `scores.parquet` and the trace files
//! (`docs/formats.md`). Data only; bench, score and report read it. Adding a criterion, a metric,
//! a column or a score version is one entry here plus what is genuinely new.

mod columns;
mod criteria;
mod direction;
mod hardware;
mod metrics;
mod passive_rule;
mod scores;
mod versions;

pub use columns::{
    run, score, spread, ColumnDef, ColumnType, KEY_COLUMNS, RUN_COLUMNS, SCORE_COLUMNS, TRACE_COLUMNS,
    TRACE_COLUMN_COUNT, TRACE_RESET,
};
pub use criteria::{CriterionDef, CriterionKind, Pooling};
pub use direction::Direction;
pub use hardware::{HardwareStage, UnknownStage, HARDWARE_LINKS_M, HARDWARE_T_FINAL_S};
pub use metrics::{MetricDef, PerformanceMetric};
pub use passive_rule::{PassiveRule, UnknownPassiveRule};
pub use scores::{
    ScoreDef, COMBINED, CRITERION_SCORE, EXPERIMENTS, REALAI, REALAI_AVERAGE, REALAI_BEST, ROBUSTNESS, SCORE_KEYS,
    SWINGUPS, SWINGUP_SUCCESSES, UPTIME_S,
};
pub use versions::{ScoreVersion, UnknownVersion, UptimeWeight, VersionDef};

/// `a, b or c` (the items joined for an "expected …" message).
pub fn one_of(items: &[&str]) -> String {
    match items {
        [] => String::new(),
        [one] => one.to_string(),
        [init @ .., last] => format!("{} or {last}", init.join(", ")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_read_naturally() {
        assert_eq!(one_of(&["a"]), "a");
        assert_eq!(one_of(&["a", "b", "c"]), "a, b or c");
    }
}
