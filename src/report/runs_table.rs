//! `runs.parquet`, `traces.parquet`, `timings.parquet` (docs/formats.md): their frames, and
//! Parquet writing (atomic) and reading. Takes plain names, not the scenario.

use std::path::{Path, PathBuf};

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
pub fn write_parquet(df: &mut DataFrame, path: &Path) -> Result<(), super::ReportError> {
    write_atomic_with(path, |f| {
        ParquetWriter::new(f).finish(df)?;
        Ok(())
    })
    .map_err(|e| super::ReportError::Write(e.into()))
}

/// Why a Parquet file could not be read; the message names the file.
#[derive(Debug, thiserror::Error)]
pub enum ParquetReadError {
    /// Not a regular file, or it could not be opened.
    #[error("{}: cannot open", path.display())]
    Open {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The decoder refused the file.
    #[error("{}: not a readable Parquet file: {error}", path.display())]
    Decode {
        /// The file.
        path: PathBuf,
        /// The decoder's error.
        error: PolarsError,
    },
    /// The decoder panicked on corrupt data (`why`: its message).
    #[error("{}: not a readable Parquet file (corrupt data: {why})", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// The decoder's panic message.
        why: String,
    },
}

/// Read a Parquet file. A corrupt file is an error naming it, also where the Parquet decoder
/// panics on it (Polars 0.55 asserts on some corrupt pages instead of returning an error).
pub fn read_parquet(path: &Path) -> Result<DataFrame, ParquetReadError> {
    let open = |source| ParquetReadError::Open { path: path.to_path_buf(), source };
    crate::io::ensure_regular_file(path).map_err(open)?;
    let file = std::fs::File::open(path).map_err(open)?;
    match quiet_catch_unwind(|| ParquetReader::new(file).finish()) {
        Ok(Ok(df)) => Ok(df),
        Ok(Err(error)) => Err(ParquetReadError::Decode { path: path.to_path_buf(), error }),
        Err(why) => Err(ParquetReadError::Corrupt { path: path.to_path_buf(), why }),
    }
}

/// Run `f`, turning a panic into `Err(its message)` without printing it: the panic hook is
/// silenced while `f` runs (one reader at a time; a panic elsewhere meanwhile goes unprinted).
fn quiet_catch_unwind<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _guard = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    std::panic::set_hook(hook);
    result.map_err(|p| {
        p.downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| p.downcast_ref::<String>().cloned())
            .unwrap_or_default()
    })
}
