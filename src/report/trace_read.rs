//! Reading a trace CSV back (columns [`TRACE_COLUMNS`], and the optional [`TRACE_RESET`] of runs
//! with resets; `docs/formats.md`).

use std::path::Path;

use super::ReportError;
use crate::schema::{TRACE_COLUMNS, TRACE_COLUMN_COUNT, TRACE_RESET};
use crate::sim::Trace;
use crate::{State, Torque};

/// Read a trace CSV written by [`write_trace_csv`](super::write_trace_csv) (columns
/// [`TRACE_COLUMNS`], found by name, and [`TRACE_RESET`] if present; the last row holds only `t`
/// and the true state).
pub fn read_trace_csv(path: &Path) -> Result<Trace, ReportError> {
    read(path).map_err(ReportError::TraceRead)
}

fn read(path: &Path) -> Result<Trace, String> {
    let file = path.display();
    let (mut reader, header) = crate::csv_input::open_csv(path)?;
    let mut cols = [0usize; TRACE_COLUMN_COUNT];
    for (slot, name) in cols.iter_mut().zip(TRACE_COLUMNS) {
        *slot = header.iter().position(|h| h == name).ok_or_else(|| {
            format!("{file}: no `{name}` column (expected a dpbench trace: {})", TRACE_COLUMNS.join(","))
        })?;
    }
    let reset_col = header.iter().position(|h| h == TRACE_RESET);
    let mut trace = Trace { with_resets: reset_col.is_some(), ..Trace::default() };
    let mut ended = false;
    for (i, record) in reader.records().enumerate() {
        let row = i + 2;
        let record = record.map_err(|e| format!("{file}: row {row}: {e}"))?;
        if ended {
            return Err(format!("{file}: row {row}: rows after the final row (the one without torques)"));
        }
        let v: Vec<f64> = cols
            .iter()
            .map(|&c| {
                let s = record.get(c).unwrap_or("");
                s.parse::<f64>()
                    .map_err(|_| format!("{file}: row {row}, column `{}`: expected a number, found `{s}`", &header[c]))
            })
            .collect::<Result<_, _>>()?;
        if !v[0].is_finite() || v[5..9].iter().any(|x| !x.is_finite()) {
            return Err(format!("{file}: row {row}: time and true state must be finite"));
        }
        trace.t.push(v[0]);
        trace.x.push(State::new(v[5], v[6], v[7], v[8]));
        if v[11].is_nan() && v[12].is_nan() {
            ended = true;
        } else {
            trace.x_meas.push(State::new(v[1], v[2], v[3], v[4]));
            trace.u_cmd.push(Torque::new(v[9], v[10]));
            trace.u.push(Torque::new(v[11], v[12]));
            if let Some(c) = reset_col {
                let s = record.get(c).unwrap_or("").trim();
                trace.reset.push(match s {
                    "1" | "1.0" => true,
                    "0" | "0.0" => false,
                    _ => {
                        return Err(format!("{file}: row {row}, column `{TRACE_RESET}`: expected 0 or 1, found `{s}`"))
                    }
                });
            }
        }
    }
    if trace.t.len() < 2 {
        return Err(format!("{file}: expected at least 2 rows, found {}", trace.t.len()));
    }
    Ok(trace)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_a_written_trace() {
        let mut tr = Trace::default();
        for k in 0..3 {
            let x = State::new(k as f64, 0.5, -0.25, 1e-17);
            tr.t.push(k as f64 * 0.002);
            tr.x.push(x);
            tr.x_meas.push(x * 2.0);
            tr.u_cmd.push(Torque::new(0.1, 0.0));
            tr.u.push(Torque::new(0.1, -0.0));
        }
        tr.t.push(0.006);
        tr.x.push(State::new(3.0, 0.0, 0.0, 0.0));
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.csv");
        crate::report::write_trace_csv(&tr, &p).unwrap();
        assert_eq!(read_trace_csv(&p).unwrap(), tr);
        // with resets: the reset column after the others, NaN on the final row
        tr.reset = vec![false, true, true];
        tr.with_resets = true;
        crate::report::write_trace_csv(&tr, &p).unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(
            text.starts_with("t,q1_meas,q2_meas,dq1_meas,dq2_meas,q1,q2,dq1,dq2,u1_cmd,u2_cmd,u1,u2,reset\n"),
            "{text}"
        );
        assert!(text.trim_end().ends_with(",nan,nan,nan,nan,nan"), "{text}");
        assert_eq!(read_trace_csv(&p).unwrap(), tr);
        std::fs::write(&p, "t,q1\n0,0\n").unwrap();
        assert!(read_trace_csv(&p).unwrap_err().to_string().contains("no `q1_meas` column"));
    }
}
