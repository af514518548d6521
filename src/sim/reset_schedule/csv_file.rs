//! Reading and writing a reset schedule as a CSV file with the columns `t,q1,q2` (one row per reset:
//! start time and target positions), with typed errors naming file, row and column.

use std::fmt::Write as _;
use std::path::Path;

use thiserror::Error;

use super::{Reset, ResetSchedule};

/// The columns a reset schedule file must have (others are ignored).
pub const RESET_COLUMNS: [&str; 3] = ["t", "q1", "q2"];

/// Why a reset schedule CSV cannot be used. Every message starts with the file; rows are counted
/// like the file's lines, the header being row 1.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ResetCsvError {
    /// The file or its header cannot be read (the message names the file).
    #[error("{0}")]
    Open(String),
    /// The header lacks one of the columns `t`, `q1`, `q2`.
    #[error("{file}: no `{column}` column (expected the header `t,q1,q2`)")]
    MissingColumn {
        /// The file, as given.
        file: String,
        /// The missing column.
        column: &'static str,
    },
    /// A malformed record (e.g. a different number of fields than the header).
    #[error("{file}: row {row}: {message}")]
    Record {
        /// The file, as given.
        file: String,
        /// The row, counted like the file's lines (the header is row 1).
        row: usize,
        /// The CSV reader's description of the problem.
        message: String,
    },
    /// A `t`, `q1` or `q2` cell is not a finite number.
    #[error("{file}: row {row}, column `{column}`: expected a finite number, found `{found}`")]
    NotFinite {
        /// The file, as given.
        file: String,
        /// The row, counted like the file's lines (the header is row 1).
        row: usize,
        /// The cell's column.
        column: &'static str,
        /// The cell's text.
        found: String,
    },
    /// A start time is below 0.
    #[error("{file}: row {row}: start time {t} is negative")]
    NegativeTime {
        /// The file, as given.
        file: String,
        /// The row, counted like the file's lines (the header is row 1).
        row: usize,
        /// The start time (s).
        t: f64,
    },
    /// A start time is not strictly greater than the previous row's.
    #[error("{file}: row {row}: start time {t} does not increase (previous {prev}); rows must be sorted by time")]
    Unsorted {
        /// The file, as given.
        file: String,
        /// The row, counted like the file's lines (the header is row 1).
        row: usize,
        /// The start time (s).
        t: f64,
        /// The previous row's start time (s).
        prev: f64,
    },
    /// The file has a header but no data rows.
    #[error("{file}: no resets (expected one row `t,q1,q2` per reset after the header)")]
    Empty {
        /// The file, as given.
        file: String,
    },
}

impl ResetSchedule {
    /// Read a schedule from a CSV file with the columns `t,q1,q2` (in any order; other columns are
    /// ignored): one row per reset, start times finite, ≥ 0 and strictly increasing, targets finite.
    /// The target velocities are zero.
    pub fn from_csv(path: &Path) -> Result<Self, ResetCsvError> {
        let file = path.display().to_string();
        let (mut reader, header) = crate::csv_input::open_csv(path).map_err(|e| ResetCsvError::Open(e.to_string()))?;
        let mut cols = [0usize; 3];
        for (slot, column) in cols.iter_mut().zip(RESET_COLUMNS) {
            *slot = header
                .iter()
                .position(|h| h == column)
                .ok_or_else(|| ResetCsvError::MissingColumn { file: file.clone(), column })?;
        }
        let mut resets: Vec<Reset> = Vec::new();
        for (i, record) in reader.records().enumerate() {
            let row = i + 2;
            let record =
                record.map_err(|e| ResetCsvError::Record { file: file.clone(), row, message: e.to_string() })?;
            let mut v = [0.0; 3];
            for ((value, &c), column) in v.iter_mut().zip(&cols).zip(RESET_COLUMNS) {
                let s = record.get(c).unwrap_or("");
                *value = match s.parse::<f64>() {
                    Ok(x) if x.is_finite() => x,
                    _ => return Err(ResetCsvError::NotFinite { file: file.clone(), row, column, found: s.to_owned() }),
                };
            }
            let [t, q1, q2] = v;
            if t < 0.0 {
                return Err(ResetCsvError::NegativeTime { file: file.clone(), row, t });
            }
            if let Some(prev) = resets.last() {
                if t <= prev.t_start {
                    return Err(ResetCsvError::Unsorted { file: file.clone(), row, t, prev: prev.t_start });
                }
            }
            resets.push(Reset { t_start: t, target: [q1, q2] });
        }
        if resets.is_empty() {
            return Err(ResetCsvError::Empty { file });
        }
        Ok(ResetSchedule { resets })
    }

    /// The schedule as CSV text (`t,q1,q2` and one row per reset, shortest round-trip decimals), which
    /// [`ResetSchedule::from_csv`] reads back to the same bits.
    pub fn to_csv(&self) -> String {
        let mut out = String::from("t,q1,q2\n");
        for r in &self.resets {
            // Writing to a String cannot fail.
            let _ = writeln!(out, "{:?},{:?},{:?}", r.t_start, r.target[0], r.target[1]);
        }
        out
    }
}
