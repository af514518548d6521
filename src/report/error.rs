//! Errors of writing and reading the report's files: one line naming the file (or table), the
//! column and what was expected.

use std::path::{Path, PathBuf};

use polars::prelude::PolarsError;

use crate::schema::ScoreVersion;
use crate::score::ScoreError;

/// Why a report output could not be written or an input read.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A run or scores table failed its checks, or could not be scored.
    #[error(transparent)]
    Score(#[from] ScoreError),
    /// The table library failed while building or querying a table.
    #[error(transparent)]
    Polars(#[from] PolarsError),
    /// A Parquet input could not be read (the error names the file).
    #[error(transparent)]
    ReadParquet(#[from] super::ParquetReadError),
    /// A file could not be written (the atomic writer's error, which names the file).
    #[error(transparent)]
    Write(Box<dyn std::error::Error + Send + Sync>),
    /// Drawing a plot failed.
    #[error("{0}")]
    Plot(String),
    /// The scores table's `version` differs from the version of the leaderboard's weights.
    #[error("scores table: version `{found}` does not match the {weights} weights the leaderboard is rendered with")]
    LeaderboardVersion {
        /// The scores table's version name.
        found: String,
        /// The version of the weights the leaderboard is rendered with.
        weights: ScoreVersion,
    },
    /// A run of a plotted criterion has a NaN or infinite `value` (its x coordinate).
    #[error("runs table: robot `{robot}`, criterion `{criterion}`, parameter `{parameter}`: column `value` is {value}; expected a finite number")]
    NonFiniteValue {
        /// Robot of the run.
        robot: String,
        /// Criterion key of the run.
        criterion: String,
        /// Parameter of the run (the criterion key outside `model`).
        parameter: String,
        /// The value found.
        value: f64,
    },
    /// A baseline file is not a regular file or could not be opened.
    #[error("{path}: could not open the baseline")]
    OpenBaseline {
        /// The baseline file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A baseline file's problem (line and column in `problem`).
    #[error("{path}: {problem}")]
    Baseline {
        /// The baseline file.
        path: String,
        /// What is wrong, with line and column.
        problem: String,
    },
    /// A baseline comparison's tolerance (absolute, in score units) is negative, NaN or infinite.
    #[error("tolerance is {0}; expected a finite number ≥ 0")]
    Tolerance(f64),
    /// A comparison output path whose extension is neither `.csv` nor `.parquet`.
    #[error("{path}: unknown comparison format; expected a .csv or .parquet extension")]
    ComparisonFormat {
        /// The output path.
        path: String,
    },
    /// A trace output path whose extension is neither `.csv` nor `.parquet`.
    #[error("{path}: unknown trace format; expected a .csv or .parquet extension")]
    TraceFormat {
        /// The output path.
        path: String,
    },
    /// A trace CSV's problem (the message names the file and row).
    #[error("{0}")]
    TraceRead(String),
    /// A report's `seed_spread.parquet` failed its checks.
    #[error("{path}: {problem}")]
    SeedSpread {
        /// The seed-spread file.
        path: String,
        /// What is wrong (the table check's message).
        problem: String,
    },
    /// Formatting text into a `String` failed (writing a rendered page or table).
    #[error(transparent)]
    Fmt(#[from] std::fmt::Error),
}

impl<E: std::error::Error + Send + Sync> From<plotters::drawing::DrawingAreaErrorKind<E>> for ReportError {
    fn from(e: plotters::drawing::DrawingAreaErrorKind<E>) -> Self {
        ReportError::Plot(e.to_string())
    }
}

/// Write `bytes` to `path` atomically.
pub(crate) fn write_file(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    super::write_atomic(path, bytes).map_err(|e| ReportError::Write(e.into()))
}

/// Write each plot of `plots` — its file name in `dir` and its SVG, `None` for a plot without data —
/// atomically, in order; returns the paths written. The first error stops the writing.
pub(crate) fn write_svgs(
    dir: &Path,
    plots: impl IntoIterator<Item = Result<(String, Option<String>), ReportError>>,
) -> Result<Vec<PathBuf>, ReportError> {
    let mut written = Vec::new();
    for plot in plots {
        if let (name, Some(svg)) = plot? {
            let path = dir.join(name);
            write_file(&path, svg.as_bytes())?;
            written.push(path);
        }
    }
    Ok(written)
}
