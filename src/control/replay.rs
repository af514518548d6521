//! `type = "replay"`: recorded torques ([`TorqueTable`], read from a CSV) played back with a
//! zero-order hold.

use std::path::Path;

use super::{Controller, ControllerSpec};
use crate::csv_input::CsvOpenError;
use crate::{State, Torque};

/// A torque table that cannot be used; names the file (and the row and column).
#[derive(Debug, thiserror::Error)]
pub enum TorqueTableError {
    /// The file cannot be opened or its header row read.
    #[error(transparent)]
    Open(#[from] CsvOpenError),
    /// The header has neither a `t` nor a `time` column.
    #[error("{file}: no `t` or `time` column")]
    NoTime {
        /// The CSV file, as given.
        file: String,
    },
    /// The header has none of the torque column pairs.
    #[error("{file}: no torque columns (`u1_cmd,u2_cmd`, `u1,u2` or `tau1,tau2`)")]
    NoTorques {
        /// The CSV file, as given.
        file: String,
    },
    /// A record cannot be read (malformed CSV, wrong field count, not UTF-8).
    #[error("{file}: row {row}: {error}")]
    Record {
        /// The CSV file, as given.
        file: String,
        /// The row number, counting the header as row 1.
        row: usize,
        /// The CSV reader's error.
        error: csv::Error,
    },
    /// A time or torque field does not parse as a number (`nan` parses; an empty field does not).
    #[error("{file}: row {row}, column `{column}`: expected a number, found `{found}`")]
    NotANumber {
        /// The CSV file, as given.
        file: String,
        /// The row number, counting the header as row 1.
        row: usize,
        /// The column's header name.
        column: String,
        /// The field's text.
        found: String,
    },
    /// A row with torques has a NaN or infinite time.
    #[error("{file}: row {row}: time `{time}` is not finite")]
    TimeNotFinite {
        /// The CSV file, as given.
        file: String,
        /// The row number, counting the header as row 1.
        row: usize,
        /// The time read (s).
        time: f64,
    },
    /// A row's time is not strictly greater than the previous kept row's.
    #[error("{file}: row {row}: time {time} does not increase (previous {previous})")]
    TimeNotIncreasing {
        /// The CSV file, as given.
        file: String,
        /// The row number, counting the header as row 1.
        row: usize,
        /// The row's time (s).
        time: f64,
        /// The previous kept row's time (s).
        previous: f64,
    },
    /// Every row has a NaN torque, or there are no rows.
    #[error("{file}: no rows with torques")]
    Empty {
        /// The CSV file, as given.
        file: String,
    },
    /// The first torque comes after the run's start (by more than 1e-9 s): the table does not
    /// say what to apply before its first row.
    #[error("{file}: first torque at t = {first} s, after the run's start t = {t0} s")]
    LateStart {
        /// The CSV file, as given.
        file: String,
        /// Time of the first torque row (s).
        first: f64,
        /// The run's start time (s).
        t0: f64,
    },
}

/// Times within this tolerance (s) of a grid point count as having reached it, so accumulated
/// simulator time (which drifts a few ulps below `k·dt`) picks the intended row.
pub(super) const TIME_TOLERANCE: f64 = 1e-9;

/// Recorded torques on their own time grid, played with a zero-order hold.
#[derive(Debug, Clone, PartialEq)]
pub struct TorqueTable {
    /// Sample times (s), strictly increasing, not empty when loaded.
    pub t: Vec<f64>,
    /// Torques `[u1, u2]` (N·m), `u[i]` held from `t[i]` until `t[i + 1]`.
    pub u: Vec<Torque>,
}

impl TorqueTable {
    /// Read a CSV with one of three column sets, in order of precedence:
    /// dpbench traces (`t`, `u1_cmd`, `u2_cmd`), open-loop recordings (`t`, `u1`, `u2`) and the
    /// reference's trajectory files (`time`, `tau1`, `tau2`). Rows with a `nan` torque are
    /// skipped; times must increase strictly.
    pub fn load(path: &Path) -> Result<Self, TorqueTableError> {
        let file = path.display().to_string();
        let (mut reader, header) = crate::csv_input::open_csv(path)?;
        let col = |name: &str| header.iter().position(|h| h.trim() == name);
        let time = col("t").or_else(|| col("time")).ok_or_else(|| TorqueTableError::NoTime { file: file.clone() })?;
        let (c1, c2) = [("u1_cmd", "u2_cmd"), ("u1", "u2"), ("tau1", "tau2")]
            .iter()
            .find_map(|(a, b)| Some((col(a)?, col(b)?)))
            .ok_or_else(|| TorqueTableError::NoTorques { file: file.clone() })?;
        let mut table = TorqueTable { t: Vec::new(), u: Vec::new() };
        for (i, record) in reader.records().enumerate() {
            let row = i + 2;
            let record = record.map_err(|error| TorqueTableError::Record { file: file.clone(), row, error })?;
            let num = |c: usize| -> Result<f64, TorqueTableError> {
                let s = record.get(c).unwrap_or("").trim();
                s.parse::<f64>().map_err(|_| TorqueTableError::NotANumber {
                    file: file.clone(),
                    row,
                    column: header[c].to_string(),
                    found: s.to_string(),
                })
            };
            let (t, u1, u2) = (num(time)?, num(c1)?, num(c2)?);
            if u1.is_nan() || u2.is_nan() {
                continue;
            }
            if !t.is_finite() {
                return Err(TorqueTableError::TimeNotFinite { file, row, time: t });
            }
            if let Some(&prev) = table.t.last() {
                if t <= prev {
                    return Err(TorqueTableError::TimeNotIncreasing { file, row, time: t, previous: prev });
                }
            }
            table.t.push(t);
            table.u.push(Torque::new(u1, u2));
        }
        if table.t.is_empty() {
            return Err(TorqueTableError::Empty { file });
        }
        Ok(table)
    }

    /// Check that the first torque is not after the run's start `t0`.
    pub fn check_start(&self, t0: f64, file: &str) -> Result<(), TorqueTableError> {
        if self.t[0] > t0 + TIME_TOLERANCE {
            return Err(TorqueTableError::LateStart { file: file.to_string(), first: self.t[0], t0 });
        }
        Ok(())
    }
}

/// `type = "replay"`: plays a [`TorqueTable`] with a zero-order hold; the last torque is held to
/// the end of the run.
#[derive(Debug, Clone)]
pub struct ReplaySpec {
    /// The table played, shared by all runs.
    pub table: std::sync::Arc<TorqueTable>,
}

struct Replay {
    table: std::sync::Arc<TorqueTable>,
    cursor: usize,
}

impl Controller for Replay {
    fn control(&mut self, t: f64, _: &State) -> Torque {
        let times = &self.table.t;
        if t + TIME_TOLERANCE < times[self.cursor] {
            // time went backwards (not in a normal run): restart the search
            self.cursor = 0;
        }
        while self.cursor + 1 < times.len() && times[self.cursor + 1] <= t + TIME_TOLERANCE {
            self.cursor += 1;
        }
        self.table.u[self.cursor]
    }
}

impl ControllerSpec for ReplaySpec {
    fn build(&self, _: u64) -> Box<dyn Controller> {
        Box::new(Replay { table: self.table.clone(), cursor: 0 })
    }

    fn draws_from_seed(&self) -> bool {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn table_from(text: &str) -> Result<TorqueTable, TorqueTableError> {
        let mut f = tempfile::NamedTempFile::new().unwrap();
        f.write_all(text.as_bytes()).unwrap();
        TorqueTable::load(f.path())
    }

    #[test]
    fn column_sets_and_precedence() {
        let t = table_from("t,u1,u2,u1_cmd,u2_cmd\n0,9,9,1,2\n0.5,9,9,3,4\n1,nan,nan,nan,nan\n").unwrap();
        assert_eq!(t.u, vec![Torque::new(1.0, 2.0), Torque::new(3.0, 4.0)]);
        let t = table_from("time,pos1,pos2,vel1,vel2,tau1,tau2\n0,0,0,0,0,0.5,0\n0.005,0,0,0,0,0.7,0\n").unwrap();
        assert_eq!(t.t, vec![0.0, 0.005]);
        let spec = ReplaySpec { table: std::sync::Arc::new(t) };
        let mut c = spec.build(0);
        assert_eq!(c.control(0.0, &State::zeros())[0], 0.5);
        assert_eq!(c.control(0.004999999999999, &State::zeros())[0], 0.7);
        assert_eq!(c.control(0.0049, &State::zeros())[0], 0.5, "an earlier time restarts the search");
        assert_eq!(c.control(5.0, &State::zeros())[0], 0.7, "last torque held");
    }

    #[test]
    fn bad_tables_are_errors() {
        assert!(table_from("t,u1,u2\n0,1,1\n0,1,1\n").unwrap_err().to_string().contains("does not increase"));
        assert!(table_from("t,x\n0,1\n").unwrap_err().to_string().contains("no torque columns"));
        assert!(table_from("t,u1,u2\n0,a,1\n").unwrap_err().to_string().contains("column `u1`"));
        let t = table_from("t,u1,u2\n0.1,1,1\n").unwrap();
        assert!(t.check_start(0.0, "f.csv").unwrap_err().to_string().contains("after the run's start"));
    }
}
