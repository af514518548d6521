//! Errors of scoring and of reading the run and scores tables: one line naming the table, the
//! column and what was expected.

use polars::prelude::{DataType, PolarsError};

use crate::schema::{CriterionKind, ScoreVersion};

/// Why a run or scores table could not be read or scored.
#[derive(Debug, thiserror::Error)]
pub enum ScoreError {
    /// A required column of the table is absent.
    #[error("{table}: column `{column}` is missing (expected {expected})")]
    MissingColumn {
        /// Which table (`runs table`, `scores table`, `seeds table`, …).
        table: String,
        /// The missing column.
        column: String,
        /// Its type per `docs/formats.md`.
        expected: DataType,
    },
    /// A required column has another type than `docs/formats.md` gives.
    #[error("{table}: column `{column}` has type {found}, expected {expected}")]
    ColumnType {
        /// Which table (`runs table`, `scores table`, `seeds table`, …).
        table: String,
        /// The column.
        column: String,
        /// Its type in the file.
        found: DataType,
        /// Its type per `docs/formats.md`.
        expected: DataType,
    },
    /// A required column holds nulls.
    #[error("{table}: column `{column}` has {count} null value(s); expected none")]
    Nulls {
        /// Which table (`runs table`, `scores table`, `seeds table`, …).
        table: String,
        /// The column.
        column: String,
        /// How many of its values are null.
        count: usize,
    },
    #[error("runs table: unknown criterion `{criterion}` in column `criterion`; expected {expected}")]
    /// A `criterion` value that is no criterion key.
    /// `expected`: `` one of `nominal`, `model`, … `` (every key).
    UnknownCriterion {
        /// The value found.
        criterion: String,
        /// The accepted keys, as a phrase.
        expected: String,
    },
    /// More than one `nominal` run for one scenario, robot and controller.
    #[error("runs table: more than one `{nominal}` run for robot `{robot}`, controller `{controller}`", nominal = CriterionKind::Nominal.key())]
    DuplicateNominal {
        /// Robot of the runs.
        robot: String,
        /// Controller of the runs.
        controller: String,
    },
    /// A run's `version` differs from the version of the weights it is scored with.
    #[error("runs table: column `version` holds `{found}`, but the scores are computed with {weights} weights")]
    VersionMismatch {
        /// The `version` value found.
        found: String,
        /// The weights' version.
        weights: ScoreVersion,
    },
    /// A scores table holds more than one scenario or version.
    #[error("scores table: column `{column}` holds several values ({values}); expected one")]
    SeveralValues {
        /// `scenario` or `version`.
        column: String,
        /// The distinct values, comma-separated.
        values: String,
    },
    /// A `score` value that is not one of `SCORE_KEYS`.
    #[error("scores table: unknown score `{score}` in column `score`; expected one of {expected}")]
    UnknownScore {
        /// The value found.
        score: String,
        /// The known score keys, comma-separated.
        expected: String,
    },
    /// A score's `value` is NaN or infinite.
    #[error("scores table: score `{score}` of {robot} / {controller} is {value}; expected a finite number")]
    NonFiniteScore {
        /// Score key of the row.
        score: String,
        /// Robot of the row.
        robot: String,
        /// Controller of the row.
        controller: String,
        /// The value found.
        value: f64,
    },
    /// Two rows give the same score of the same robot and controller.
    #[error("scores table: score `{score}` of {robot} / {controller} appears twice")]
    DuplicateScore {
        /// Score key of the rows.
        score: String,
        /// Robot of the rows.
        robot: String,
        /// Controller of the rows.
        controller: String,
    },
    /// The table library failed (e.g. an optional column a computation needs is absent or of
    /// another type).
    #[error(transparent)]
    Polars(#[from] PolarsError),
}

/// Why robustness weights (a scenario's `[scores] weights`) were refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WeightError {
    /// A key that is no robustness criterion.
    #[error("unknown criterion `{key}`; expected one of {expected}")]
    UnknownCriterion {
        /// The key given.
        key: String,
        /// The robustness criterion keys, comma-separated.
        expected: String,
    },
    /// A weight that is negative, NaN or infinite.
    #[error("weight of `{key}` is {weight}; expected a finite number ≥ 0")]
    BadWeight {
        /// The criterion key.
        key: String,
        /// The weight given.
        weight: f64,
    },
    /// The same criterion appears twice.
    #[error("criterion `{key}` is given twice")]
    Twice {
        /// The criterion key.
        key: String,
    },
}
