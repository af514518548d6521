//! Output files: atomic writing, trace files (CSV, Parquet).

mod atomic;
mod runs_table;
mod trace_file;

pub use atomic::{write_atomic, write_atomic_with};
pub use trace_file::{trace_dataframe, write_trace, write_trace_csv, TRACE_COLUMNS};
pub use runs_table::{read_parquet, timings_dataframe, traces_dataframe, write_parquet};
