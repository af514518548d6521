//! Writing a trace (one run's time series) as CSV or Parquet with the columns
//! [`TRACE_COLUMNS`], plus [`TRACE_RESET`] for runs with resets (`docs/formats.md`).

use std::io::Write;
use std::path::Path;

use polars::prelude::*;

use super::{write_atomic_with, write_parquet, ReportError};
use crate::schema::{TRACE_COLUMNS, TRACE_COLUMN_COUNT, TRACE_RESET};
use crate::sim::Trace;

/// The column names of a trace: [`TRACE_COLUMNS`], then [`TRACE_RESET`] for a run with resets
/// (also one that failed before recording a row, so every trace of a scenario has the same columns).
fn names(trace: &Trace) -> Vec<&'static str> {
    let mut names = TRACE_COLUMNS.to_vec();
    if trace.with_resets {
        names.push(TRACE_RESET);
    }
    names
}

/// The columns of a trace as vectors, in [`names`] order (final row padded with NaN; the reset
/// flags as 0/1).
fn columns(trace: &Trace) -> Vec<Vec<f64>> {
    let n = trace.t.len();
    let mut cols: Vec<Vec<f64>> = (0..TRACE_COLUMN_COUNT).map(|_| Vec::with_capacity(n)).collect();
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
    if trace.with_resets {
        cols.push((0..n).map(|row| trace.reset.get(row).map_or(f64::NAN, |r| if *r { 1.0 } else { 0.0 })).collect());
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

/// Write a trace as CSV with the header [`TRACE_COLUMNS`] (and [`TRACE_RESET`] for a run with
/// resets; values round-trip exactly).
pub fn write_trace_csv(trace: &Trace, path: &Path) -> Result<(), ReportError> {
    let cols = columns(trace);
    let written = write_atomic_with(path, |f| {
        let mut w = std::io::BufWriter::new(f);
        writeln!(w, "{}", names(trace).join(","))?;
        for row in 0..trace.t.len() {
            let line: Vec<String> = cols.iter().map(|c| fmt(c[row])).collect();
            writeln!(w, "{}", line.join(","))?;
        }
        w.flush()?;
        Ok(())
    });
    written.map_err(|e| ReportError::Write(e.into()))
}

/// A trace as a polars data frame with the columns [`TRACE_COLUMNS`] (and [`TRACE_RESET`] for a
/// run with resets; all `f64`).
pub fn trace_dataframe(trace: &Trace) -> PolarsResult<DataFrame> {
    let cols = columns(trace);
    DataFrame::new(
        trace.t.len(),
        names(trace).iter().zip(cols).map(|(name, c)| Column::new((*name).into(), c)).collect(),
    )
}

/// Write a trace as CSV or Parquet, chosen by the extension of `path`.
pub fn write_trace(trace: &Trace, path: &Path) -> Result<(), ReportError> {
    match path.extension().and_then(|e| e.to_str()) {
        Some("parquet") => write_parquet(&mut trace_dataframe(trace)?, path),
        Some("csv") => write_trace_csv(trace, path),
        _ => Err(ReportError::TraceFormat { path: path.display().to_string() }),
    }
}
