//! `runs.parquet`, `traces.parquet`, `timings.parquet` (docs/formats.md): their frames, and
//! Parquet writing (atomic) and reading. Takes plain names, not the scenario.

use std::path::Path;

use polars::prelude::*;

use super::{trace_dataframe, write_atomic_with};
use crate::score::RunRow;

/// Wall times per run (`wall_times_s[i]` belongs to `rows[i]`).
pub fn timings_dataframe(rows: &[RunRow], wall_times_s: &[f64]) -> PolarsResult<DataFrame> {
    let n = rows.len();
    DataFrame::new(
        n,
        vec![
            Column::new("robot".into(), rows.iter().map(|r| r.robot.as_str()).collect::<Vec<_>>()),
            Column::new("controller".into(), rows.iter().map(|r| r.controller.as_str()).collect::<Vec<_>>()),
            Column::new("criterion".into(), rows.iter().map(|r| r.criterion.as_str()).collect::<Vec<_>>()),
            Column::new("parameter".into(), rows.iter().map(|r| r.parameter.as_str()).collect::<Vec<_>>()),
            Column::new("value_index".into(), rows.iter().map(|r| r.value_index).collect::<Vec<_>>()),
            Column::new("repetition".into(), rows.iter().map(|r| r.repetition).collect::<Vec<_>>()),
            Column::new("wall_time_s".into(), wall_times_s.to_vec()),
        ],
    )
}

/// The nominal traces, stacked, with `robot` and `controller` columns first; each trace comes
/// with its robot's and controller's names.
pub fn traces_dataframe(traces: &[(&str, &str, &crate::sim::Trace)]) -> PolarsResult<DataFrame> {
    let mut frames = Vec::new();
    for (robot, controller, trace) in traces {
        let df = trace_dataframe(trace)?;
        let n = df.height();
        let mut cols = vec![
            Column::new("robot".into(), vec![*robot; n]),
            Column::new("controller".into(), vec![controller.to_string(); n]),
        ];
        cols.extend(df.columns().iter().cloned());
        frames.push(DataFrame::new(n, cols)?);
    }
    let mut iter = frames.into_iter();
    let Some(mut all) = iter.next() else {
        return DataFrame::new(0, vec![]);
    };
    for f in iter {
        all.vstack_mut(&f)?;
    }
    Ok(all)
}

/// Write a frame as Parquet, atomically.
pub fn write_parquet(df: &mut DataFrame, path: &Path) -> anyhow::Result<()> {
    write_atomic_with(path, |f| {
        ParquetWriter::new(f).finish(df)?;
        Ok(())
    })?;
    Ok(())
}

/// Read a Parquet file.
pub fn read_parquet(path: &Path) -> anyhow::Result<DataFrame> {
    use anyhow::Context;
    let file = std::fs::File::open(path).with_context(|| format!("{}: cannot open", path.display()))?;
    ParquetReader::new(file)
        .finish()
        .map_err(|e| anyhow::anyhow!("{}: not a readable Parquet file: {e}", path.display()))
}
