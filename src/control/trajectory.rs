//! Trajectory files in the reference's CSV format (docs/controllers.md, "Trajectory files"):
//! header `time,pos1,pos2,vel1,vel2,tau1,tau2`, optionally followed by the iLQR gains
//! `K11,K12,K13,K14,K21,K22,K23,K24,k1,k2` (feedback `u = u_ref + k + K (x − x_ref)`). Columns are
//! found by name; the separator may be `,` or `, ` (the reference's C++ writer).

use std::io::Write;
use std::path::Path;

use nalgebra::Matrix2x4;

use crate::csv_input::CsvOpenError;
use crate::io::{write_atomic_with, AtomicWriteError};
use crate::{State, Torque};

/// A trajectory file that cannot be used; names the file (and the row and column).
#[derive(Debug, thiserror::Error)]
pub enum TrajectoryError {
    /// The file cannot be opened or its header row read.
    #[error(transparent)]
    Open(#[from] CsvOpenError),
    /// The header lacks one of the state and torque columns (names match exactly).
    #[error("{file}: no `{column}` column (expected {})", STATE_COLUMNS.join(","))]
    MissingColumn {
        /// The trajectory file, as given.
        file: String,
        /// The first required column not found.
        column: &'static str,
    },
    /// A record cannot be read (malformed CSV, wrong field count, not UTF-8).
    #[error("{file}: row {row}: {error}")]
    Record {
        /// The trajectory file, as given.
        file: String,
        /// The row number, counting the header as row 1.
        row: usize,
        /// The CSV reader's error.
        error: csv::Error,
    },
    /// A field of a used column is not a number, or is NaN or infinite.
    #[error("{file}: row {row}, column `{column}`: expected a finite number, found `{found}`")]
    NotFinite {
        /// The trajectory file, as given.
        file: String,
        /// The row number, counting the header as row 1.
        row: usize,
        /// The column's header name.
        column: String,
        /// The field's text.
        found: String,
    },
    /// A row's `time` is not strictly greater than the previous row's.
    #[error("{file}: row {row}: time {time} does not increase (previous {previous})")]
    TimeNotIncreasing {
        /// The trajectory file, as given.
        file: String,
        /// The row number, counting the header as row 1.
        row: usize,
        /// The row's time (s).
        time: f64,
        /// The previous row's time (s).
        previous: f64,
    },
    /// Fewer than 2 data rows.
    #[error("{file}: expected at least 2 rows, found {rows}")]
    TooShort {
        /// The trajectory file, as given.
        file: String,
        /// Number of data rows read.
        rows: usize,
    },
}

/// For readers that report a key's problem as text.
impl From<TrajectoryError> for String {
    fn from(e: TrajectoryError) -> String {
        e.to_string()
    }
}

/// A state and torque trajectory on a time grid. `u[i]` acts over `[t_i, t_{i+1}]`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trajectory {
    /// Sample times `t_i` (s), strictly increasing (column `time`).
    pub t: Vec<f64>,
    /// Reference states `[q1, q2, q̇1, q̇2]` (rad, rad/s) at `t_i` (columns `pos1 … vel2`).
    pub x: Vec<State>,
    /// Reference torques `[u1, u2]` (N·m) (columns `tau1`, `tau2`).
    pub u: Vec<Torque>,
    /// Feedback gains `K_i` (2×4), when the file has them.
    pub gains: Option<Vec<Matrix2x4<f64>>>,
    /// Feed-forward corrections `k_i`, when the file has them.
    pub feedforward: Option<Vec<Torque>>,
}

pub(super) const STATE_COLUMNS: [&str; 7] = ["time", "pos1", "pos2", "vel1", "vel2", "tau1", "tau2"];
pub(super) const GAIN_COLUMNS: [&str; 10] = ["K11", "K12", "K13", "K14", "K21", "K22", "K23", "K24", "k1", "k2"];

impl Trajectory {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Read a trajectory CSV. Errors name the file, the row and the column. Needs at least two
    /// rows with strictly increasing, finite times and finite values.
    pub fn load(path: &Path) -> Result<Self, TrajectoryError> {
        let file = path.display().to_string();
        let (mut reader, header) = crate::csv_input::open_csv(path)?;
        let col = |name: &str| header.iter().position(|h| h == name);
        let mut base = [0usize; 7];
        for (slot, name) in base.iter_mut().zip(STATE_COLUMNS) {
            *slot = col(name).ok_or_else(|| TrajectoryError::MissingColumn { file: file.clone(), column: name })?;
        }
        let gain_cols: Option<Vec<usize>> = GAIN_COLUMNS.iter().map(|n| col(n)).collect();
        let mut tr = Trajectory::default();
        let (mut gains, mut ff) = (Vec::new(), Vec::new());
        for (i, record) in reader.records().enumerate() {
            let row = i + 2;
            let record = record.map_err(|error| TrajectoryError::Record { file: file.clone(), row, error })?;
            let num = |c: usize| -> Result<f64, TrajectoryError> {
                let s = record.get(c).unwrap_or("");
                match s.parse::<f64>() {
                    Ok(v) if v.is_finite() => Ok(v),
                    _ => Err(TrajectoryError::NotFinite {
                        file: file.clone(),
                        row,
                        column: header[c].to_string(),
                        found: s.to_string(),
                    }),
                }
            };
            let v: Vec<f64> = base.iter().map(|&c| num(c)).collect::<Result<_, _>>()?;
            if let Some(&prev) = tr.t.last() {
                if v[0] <= prev {
                    return Err(TrajectoryError::TimeNotIncreasing { file, row, time: v[0], previous: prev });
                }
            }
            tr.t.push(v[0]);
            tr.x.push(State::new(v[1], v[2], v[3], v[4]));
            tr.u.push(Torque::new(v[5], v[6]));
            if let Some(gc) = &gain_cols {
                let g: Vec<f64> = gc.iter().map(|&c| num(c)).collect::<Result<_, _>>()?;
                gains.push(Matrix2x4::new(g[0], g[1], g[2], g[3], g[4], g[5], g[6], g[7]));
                ff.push(Torque::new(g[8], g[9]));
            }
        }
        if tr.t.len() < 2 {
            return Err(TrajectoryError::TooShort { file, rows: tr.t.len() });
        }
        if gain_cols.is_some() {
            tr.gains = Some(gains);
            tr.feedforward = Some(ff);
        }
        Ok(tr)
    }

    /// Write atomically with full precision (shortest round-trip decimals), comma-separated;
    /// gain columns only when the trajectory has gains.
    pub fn write(&self, path: &Path) -> Result<(), AtomicWriteError> {
        write_atomic_with(path, |f| {
            let mut w = std::io::BufWriter::new(f);
            let mut header: Vec<&str> = STATE_COLUMNS.to_vec();
            if self.gains.is_some() {
                header.extend(GAIN_COLUMNS);
            }
            writeln!(w, "{}", header.join(","))?;
            for i in 0..self.t.len() {
                let (x, u) = (&self.x[i], &self.u[i]);
                write!(w, "{:?},{:?},{:?},{:?},{:?},{:?},{:?}", self.t[i], x[0], x[1], x[2], x[3], u[0], u[1])?;
                if let (Some(g), Some(k)) = (&self.gains, &self.feedforward) {
                    let g = &g[i];
                    for r in 0..2 {
                        for c in 0..4 {
                            write!(w, ",{:?}", g[(r, c)])?;
                        }
                    }
                    write!(w, ",{:?},{:?}", k[i][0], k[i][1])?;
                }
                writeln!(w)?;
            }
            w.flush()?;
            Ok(())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_reference_formats_and_round_trips() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("a.csv");
        std::fs::write(
            &f,
            "time,pos1,pos2,vel1,vel2,tau1,tau2,K11,K12,K13,K14,K21,K22,K23,K24,k1,k2\n\
             0, 0, 0, 0, 0, -0.386416, 0, 0.175565, 0.0422805, -0.0112191, 0.00858755, 0, 0, 0, 0, -4.09183e-09, 0\n\
             0.001, -3.14378e-06, 7.52222e-06, -0.00628752, 0.0150443, -0.388226, 0, 0.176624, 0.043878, -0.0115554, 0.00851882, 0, 0, 0, 0, -4.06734e-09, 0\n",
        )
        .unwrap();
        let t = Trajectory::load(&f).unwrap();
        assert_eq!(t.len(), 2);
        assert_eq!(t.u[1][0], -0.388226);
        assert_eq!(t.gains.as_ref().unwrap()[0][(0, 1)], 0.0422805);
        let g = dir.path().join("b.csv");
        t.write(&g).unwrap();
        assert_eq!(Trajectory::load(&g).unwrap(), t);
        std::fs::write(&f, "time,pos1,pos2,vel1,vel2,tau1,tau2\n0,0,0,0,0,1,0\n0.005,0,0,0,0,nan,0\n").unwrap();
        assert!(Trajectory::load(&f)
            .unwrap_err()
            .to_string()
            .contains("row 3, column `tau1`: expected a finite number"));
        std::fs::write(&f, "time,pos1,pos2,vel1,vel2,tau1\n0,0,0,0,0,1\n").unwrap();
        assert!(Trajectory::load(&f).unwrap_err().to_string().contains("no `tau2` column"));
        std::fs::write(&f, "time,pos1,pos2,vel1,vel2,tau1,tau2\n0,0,0,0,0,1,0\n0,0,0,0,0,1,0\n").unwrap();
        assert!(Trajectory::load(&f).unwrap_err().to_string().contains("does not increase"));
    }
}
