use std::io::Write;
use std::path::Path;

use polars::prelude::*;

use super::write_atomic_with;
use crate::sim::Trace;

/// Columns of a trace file. The last row holds `t` and the true state; its other columns are NaN.
pub const TRACE_COLUMNS: [&str; 13] =
    ["t", "q1_meas", "q2_meas", "dq1_meas", "dq2_meas", "q1", "q2", "dq1", "dq2", "u1_cmd", "u2_cmd", "u1", "u2"];

/// The 13 columns of a trace as vectors (final row padded with NaN).
fn columns(trace: &Trace) -> Vec<Vec<f64>> {
    let n = trace.t.len();
    let mut cols: Vec<Vec<f64>> = (0..13).map(|_| Vec::with_capacity(n)).collect();
    for row in 0..n {
        cols[0].push(trace.t[row]);
        let meas = trace.x_meas.get(row);
        for i in 0..4 {
            cols[1 + i].push(meas.map_or(f64::NAN, |m| m[i]));
            cols[5 + i].push(trace.x[row][i]);
        }
        for i in 0..2 {
            cols[9 + i].push(trace.u_cmd.get(row).map_or(f64::NAN, |u| u[i]));
            cols[11 + i].push(trace.u.get(row).map_or(f64::NAN, |u| u[i]));
        }
    }
    cols
}

/// Shortest round-trip decimal of `v`, `nan` for NaN.
fn fmt(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else {
        format!("{v:?}")
    }
}

/// Write a trace as CSV with the header [`TRACE_COLUMNS`] (values round-trip exactly).
pub fn write_trace_csv(trace: &Trace, path: &Path) -> anyhow::Result<()> {
    let cols = columns(trace);
    Ok(write_atomic_with(path, |f| {
        let mut w = std::io::BufWriter::new(f);
        writeln!(w, "{}", TRACE_COLUMNS.join(","))?;
        for row in 0..trace.t.len() {
            let line: Vec<String> = cols.iter().map(|c| fmt(c[row])).collect();
            writeln!(w, "{}", line.join(","))?;
        }
        w.flush()?;
        Ok(())
    })?)
}

/// A trace as a polars data frame with the columns [`TRACE_COLUMNS`] (all `f64`).
pub fn trace_dataframe(trace: &Trace) -> PolarsResult<DataFrame> {
    let cols = columns(trace);
    DataFrame::new(
        trace.t.len(),
        TRACE_COLUMNS.iter().zip(cols).map(|(name, c)| Column::new((*name).into(), c)).collect(),
    )
}

/// Write a trace as CSV or Parquet, chosen by the extension of `path`.
pub fn write_trace(trace: &Trace, path: &Path) -> anyhow::Result<()> {
    match path.extension().and_then(|e| e.to_str()) {
        Some("parquet") => {
            let mut df = trace_dataframe(trace)?;
            Ok(write_atomic_with(path, |f| {
                ParquetWriter::new(f).finish(&mut df)?;
                Ok(())
            })?)
        }
        Some("csv") => write_trace_csv(trace, path),
        _ => anyhow::bail!("{}: unknown trace format; expected a .csv or .parquet extension", path.display()),
    }
}
