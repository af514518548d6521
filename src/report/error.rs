//! Errors of writing and reading the report's files: one line naming the file (or table), the
//! column and what was expected.

use std::path::{Path, PathBuf};

use polars::prelude::PolarsError;

use crate::schema::ScoreVersion;
use crate::score::ScoreError;

/// Why a report output could not be written or an input read.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error(transparent)]
    Score(#[from] ScoreError),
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
    #[error("scores table: version `{found}` does not match the {weights} weights the leaderboard is rendered with")]
    LeaderboardVersion { found: String, weights: ScoreVersion },
    #[error("runs table: robot `{robot}`, criterion `{criterion}`, parameter `{parameter}`: column `value` is {value}; expected a finite number")]
    NonFiniteValue { robot: String, criterion: String, parameter: String, value: f64 },
    #[error("{path}: could not open the baseline")]
    OpenBaseline { path: String, source: std::io::Error },
    /// A baseline file's problem (line and column in `problem`).
    #[error("{path}: {problem}")]
    Baseline { path: String, problem: String },
    #[error("tolerance is {0}; expected a finite number ≥ 0")]
    Tolerance(f64),
    #[error("{path}: unknown comparison format; expected a .csv or .parquet extension")]
    ComparisonFormat { path: String },
    #[error("{path}: unknown trace format; expected a .csv or .parquet extension")]
    TraceFormat { path: String },
    /// A trace CSV's problem (the message names the file and row).
    #[error("{0}")]
    TraceRead(String),
    #[error("{path}: {problem}")]
    SeedSpread { path: String, problem: String },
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
