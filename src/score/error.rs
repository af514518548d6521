//! Errors of scoring and of reading the run and scores tables: one line naming the table, the
//! column and what was expected.

use polars::prelude::{DataType, PolarsError};

use crate::schema::{CriterionKind, ScoreVersion};

/// Why a run or scores table could not be read or scored.
#[derive(Debug, thiserror::Error)]
pub enum ScoreError {
    #[error("{table}: column `{column}` is missing (expected {expected})")]
    MissingColumn { table: String, column: String, expected: DataType },
    #[error("{table}: column `{column}` has type {found}, expected {expected}")]
    ColumnType { table: String, column: String, found: DataType, expected: DataType },
    #[error("{table}: column `{column}` has {count} null value(s); expected none")]
    Nulls { table: String, column: String, count: usize },
    #[error("runs table: unknown criterion `{criterion}` in column `criterion`; expected {expected}")]
    /// `expected`: `` `nominal` or one of … ``.
    UnknownCriterion { criterion: String, expected: String },
    #[error("runs table: more than one `{nominal}` run for robot `{robot}`, controller `{controller}`", nominal = CriterionKind::Nominal.key())]
    DuplicateNominal { robot: String, controller: String },
    #[error("runs table: column `version` holds `{found}`, but the scores are computed with {weights} weights")]
    VersionMismatch { found: String, weights: ScoreVersion },
    #[error("scores table: column `{column}` holds several values ({values}); expected one")]
    SeveralValues { column: String, values: String },
    #[error("scores table: unknown score `{score}` in column `score`; expected one of {expected}")]
    UnknownScore { score: String, expected: String },
    #[error("scores table: score `{score}` of {robot} / {controller} is {value}; expected a finite number")]
    NonFiniteScore { score: String, robot: String, controller: String, value: f64 },
    #[error("scores table: score `{score}` of {robot} / {controller} appears twice")]
    DuplicateScore { score: String, robot: String, controller: String },
    #[error(transparent)]
    Polars(#[from] PolarsError),
}

/// Why robustness weights (a scenario's `[scores] weights`) were refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WeightError {
    #[error("unknown criterion `{key}`; expected one of {expected}")]
    UnknownCriterion { key: String, expected: String },
    #[error("weight of `{key}` is {weight}; expected a finite number ≥ 0")]
    BadWeight { key: String, weight: f64 },
    #[error("criterion `{key}` is given twice")]
    Twice { key: String },
}
