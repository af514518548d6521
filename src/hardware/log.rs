//! One logged real-robot experiment (`experimentNN/trajectory.csv`, `docs/hardware.md`): the
//! columns scored — `time`, `pos_meas1/2`, `vel_meas1/2`, `tau_con1/2` — found by header name, the
//! others ignored. Every problem is one error naming the file and the line.

use std::path::Path;

use crate::{State, Torque};

/// The default bound on a log's size (1 GiB); `dpbench score-logs --max-log-mb` raises it.
pub const DEFAULT_MAX_LOG_BYTES: u64 = 1 << 30;

/// The required columns, in the order [`Log`] reads them.
pub const LOG_COLUMNS: [&str; 7] = ["time", "pos_meas1", "pos_meas2", "vel_meas1", "vel_meas2", "tau_con1", "tau_con2"];

/// A log as scored: time stamps, measured states, commanded torques, one entry per data row.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Log {
    /// `time` (s), strictly increasing, as logged (not shifted to start at 0).
    pub t: Vec<f64>,
    /// Measured state `[pos_meas1, pos_meas2, vel_meas1, vel_meas2]` (rad, rad/s).
    pub x: Vec<State>,
    /// Commanded torque `[tau_con1, tau_con2]` (N·m).
    pub u: Vec<Torque>,
}

/// Why a log cannot be scored; every message names the file (and the line, 1 = the header).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LogError {
    /// The file is missing, not a regular file, unreadable or not UTF-8.
    #[error("{file}: cannot read: {why}")]
    Read {
        /// The log file.
        file: String,
        /// Why it could not be read.
        why: String,
    },
    /// The file is larger than the bound, checked before reading it.
    #[error("{file}: {bytes} bytes, more than the bound of {limit} bytes (raise it with --max-log-mb)")]
    TooLarge {
        /// The log file.
        file: String,
        /// Its size (bytes).
        bytes: u64,
        /// The bound (bytes).
        limit: u64,
    },
    /// The file has no non-blank line.
    #[error("{file}: empty file (expected a header line and at least 2 data rows)")]
    Empty {
        /// The log file.
        file: String,
    },
    /// A column of [`LOG_COLUMNS`] is not in the header.
    #[error("{file}: line {line}: column `{column}` is missing (required: {required}; found: {found})")]
    MissingColumn {
        /// The log file.
        file: String,
        /// The header's line number (blank lines before it are skipped).
        line: usize,
        /// The first required column missing.
        column: String,
        /// Every required column, comma-separated.
        required: String,
        /// The header's columns, comma-separated.
        found: String,
    },
    /// A column of [`LOG_COLUMNS`] is named twice in the header.
    #[error("{file}: line {line}: column `{column}` appears twice")]
    DuplicateColumn {
        /// The log file.
        file: String,
        /// The header's line number (blank lines before it are skipped).
        line: usize,
        /// The column named twice.
        column: String,
    },
    /// A data row has another number of fields than the header.
    #[error("{file}: line {line}: {fields} fields, the header has {header}")]
    Ragged {
        /// The log file.
        file: String,
        /// The row's line number (1: the header).
        line: usize,
        /// Fields in the row.
        fields: usize,
        /// Fields in the header.
        header: usize,
    },
    /// A required column's cell does not parse as a number.
    #[error("{file}: line {line}: column `{column}`: `{text}` is not a number")]
    NotNumber {
        /// The log file.
        file: String,
        /// The row's line number (1: the header).
        line: usize,
        /// The column.
        column: String,
        /// The cell's text (its first 40 characters).
        text: String,
    },
    /// A required column's cell is NaN or infinite.
    #[error("{file}: line {line}: column `{column}`: {value} (expected a finite number)")]
    NotFinite {
        /// The log file.
        file: String,
        /// The row's line number (1: the header).
        line: usize,
        /// The column.
        column: String,
        /// The value read.
        value: f64,
    },
    /// A row's `time` is not greater than the previous row's.
    #[error("{file}: line {line}: time {t} s is not after the previous row's {previous} s ({kind} times)")]
    Time {
        /// The log file.
        file: String,
        /// The row's line number (1: the header).
        line: usize,
        /// The row's time (s).
        t: f64,
        /// The previous row's time (s).
        previous: f64,
        /// `duplicate` (equal times) or `non-monotone` (an earlier time).
        kind: &'static str,
    },
    /// Fewer than 2 data rows (a log needs a duration).
    #[error("{file}: {rows} data row(s) (expected at least 2)")]
    TooShort {
        /// The log file.
        file: String,
        /// Data rows found.
        rows: usize,
    },
}

impl Log {
    /// Read a log of at most `max_bytes` bytes.
    pub fn read(path: &Path, max_bytes: u64) -> Result<Log, LogError> {
        let file = path.display().to_string();
        let read_err = |why: String| LogError::Read { file: file.clone(), why };
        let bytes = crate::io::ensure_regular_file(path).map_err(|e| read_err(e.to_string()))?;
        if bytes > max_bytes {
            return Err(LogError::TooLarge { file: file.clone(), bytes, limit: max_bytes });
        }
        let data = crate::io::read_input(path).map_err(|e| read_err(e.to_string()))?;
        Self::parse(&data, &file)
    }

    /// Parse a log's bytes; `file` names it in errors.
    pub fn parse(data: &[u8], file: &str) -> Result<Log, LogError> {
        let file = || file.to_string();
        let text =
            std::str::from_utf8(data).map_err(|e| LogError::Read { file: file(), why: format!("not UTF-8: {e}") })?;
        let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
        let Some((header_index, header)) = lines.next() else { return Err(LogError::Empty { file: file() }) };
        let header_line = header_index + 1;
        let names: Vec<&str> = header.split(',').map(str::trim).collect();
        let mut at = [0usize; 7];
        for (k, want) in LOG_COLUMNS.iter().enumerate() {
            let mut found = names.iter().enumerate().filter(|(_, n)| *n == want).map(|(i, _)| i);
            at[k] = found.next().ok_or_else(|| LogError::MissingColumn {
                file: file(),
                line: header_line,
                column: want.to_string(),
                required: LOG_COLUMNS.join(", "),
                found: names.join(", "),
            })?;
            if found.next().is_some() {
                return Err(LogError::DuplicateColumn { file: file(), line: header_line, column: want.to_string() });
            }
        }
        let mut log = Log::default();
        let mut v = [0.0f64; 7];
        for (index, line) in lines {
            let line_no = index + 1;
            let mut fields = 0;
            for (i, cell) in line.split(',').enumerate() {
                fields = i + 1;
                if let Some(k) = at.iter().position(|a| *a == i) {
                    let cell = cell.trim();
                    let value: f64 = cell.parse().map_err(|_| LogError::NotNumber {
                        file: file(),
                        line: line_no,
                        column: LOG_COLUMNS[k].to_string(),
                        text: cell.chars().take(40).collect(),
                    })?;
                    if !value.is_finite() {
                        return Err(LogError::NotFinite {
                            file: file(),
                            line: line_no,
                            column: LOG_COLUMNS[k].to_string(),
                            value,
                        });
                    }
                    v[k] = value;
                }
            }
            if fields != names.len() {
                return Err(LogError::Ragged { file: file(), line: line_no, fields, header: names.len() });
            }
            if let Some(&previous) = log.t.last() {
                if v[0] <= previous {
                    let kind = if v[0] == previous { "duplicate" } else { "non-monotone" };
                    return Err(LogError::Time { file: file(), line: line_no, t: v[0], previous, kind });
                }
            }
            log.t.push(v[0]);
            log.x.push(State::new(v[1], v[2], v[3], v[4]));
            log.u.push(Torque::new(v[5], v[6]));
        }
        if log.t.len() < 2 {
            return Err(LogError::TooShort { file: file(), rows: log.t.len() });
        }
        Ok(log)
    }

    /// The log's duration: its last time stamp minus its first (s).
    pub fn duration(&self) -> f64 {
        self.t.last().copied().unwrap_or(0.0) - self.t.first().copied().unwrap_or(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "time,pos_meas1,pos_meas2,vel_meas1,vel_meas2,pos_des1,tau_con1,tau_con2";

    fn parse(body: &str) -> Result<Log, String> {
        Log::parse(format!("{HEADER}\n{body}").as_bytes(), "x.csv").map_err(|e| e.to_string())
    }

    #[test]
    fn columns_are_found_by_name_and_others_ignored() {
        let log = parse("0,1,2,3,4,99,5,6\n0.03,1.5,2,3,4,nan,5,-6\n").unwrap();
        assert_eq!(log.t, [0.0, 0.03]);
        assert_eq!(log.x[1], State::new(1.5, 2.0, 3.0, 4.0));
        assert_eq!(log.u[1], Torque::new(5.0, -6.0));
        assert_eq!(log.duration(), 0.03);
    }

    #[test]
    fn every_bad_log_is_one_line_naming_file_and_line() {
        let cases = [
            ("0,1,2,3,4,0,5,6\n0.1,1,x,3,4,0,5,6\n", "x.csv: line 3: column `pos_meas2`: `x` is not a number"),
            (
                "0,1,2,3,4,0,5,6\n0.1,1,2,nan,4,0,5,6\n",
                "x.csv: line 3: column `vel_meas1`: NaN (expected a finite number)",
            ),
            (
                "0,1,2,3,4,0,5,6\n0,1,2,3,4,0,5,6\n",
                "x.csv: line 3: time 0 s is not after the previous row's 0 s (duplicate times)",
            ),
            (
                "0.2,1,2,3,4,0,5,6\n0.1,1,2,3,4,0,5,6\n",
                "x.csv: line 3: time 0.1 s is not after the previous row's 0.2 s (non-monotone times)",
            ),
            ("0,1,2,3,4,0,5\n", "x.csv: line 2: 7 fields, the header has 8"),
            ("0,1,2,3,4,0,5,6\n", "x.csv: 1 data row(s) (expected at least 2)"),
        ];
        for (body, want) in cases {
            assert_eq!(parse(body).unwrap_err(), want);
        }
        let e = Log::parse(b"time,pos_meas1\n0,1\n", "y.csv").unwrap_err().to_string();
        assert!(e.starts_with("y.csv: line 1: column `pos_meas2` is missing (required: time, "), "{e}");
        assert_eq!(
            Log::parse(b"", "z.csv").unwrap_err().to_string(),
            "z.csv: empty file (expected a header line and at least 2 data rows)"
        );
        assert!(Log::parse(b"time,time\n", "d.csv").unwrap_err().to_string().contains("`time` appears twice"));
        // blank lines before the header are skipped; header errors give its real line
        let e = Log::parse(b"\n  \ntime,pos_meas1\n0,1\n", "b.csv").unwrap_err().to_string();
        assert!(e.starts_with("b.csv: line 3: column `pos_meas2` is missing"), "{e}");
        let e = Log::parse(b"\n\ntime,time\n", "b.csv").unwrap_err().to_string();
        assert_eq!(e, "b.csv: line 3: column `time` appears twice");
        let log = format!("\n{HEADER}\n0,1,2,3,4,0,5,6\n0.1,1,x,3,4,0,5,6\n");
        let e = Log::parse(log.as_bytes(), "b.csv").unwrap_err().to_string();
        assert_eq!(e, "b.csv: line 4: column `pos_meas2`: `x` is not a number", "data rows count the blank lines too");
    }

    #[test]
    fn a_log_over_the_bound_is_refused_before_reading() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("trajectory.csv");
        std::fs::write(&p, format!("{HEADER}\n0,1,2,3,4,0,5,6\n0.1,1,2,3,4,0,5,6\n")).unwrap();
        assert!(Log::read(&p, DEFAULT_MAX_LOG_BYTES).is_ok());
        let e = Log::read(&p, 10).unwrap_err().to_string();
        assert!(e.contains("trajectory.csv: ") && e.contains("more than the bound of 10 bytes"), "{e}");
    }
}
