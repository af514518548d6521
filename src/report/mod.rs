//! Output files: atomic writing, trace files (CSV, Parquet).

mod atomic;
mod trace_file;

pub use atomic::{write_atomic, write_atomic_with};
pub use trace_file::{trace_dataframe, write_trace, write_trace_csv, TRACE_COLUMNS};
