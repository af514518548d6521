//! Output files: atomic writing, trace files (CSV, Parquet).

mod atomic;
pub mod timeseries_plot;
mod trace_read;
mod trace_file;

pub use atomic::{write_atomic, write_atomic_with};
pub use timeseries_plot::{plot_timeseries, TimeseriesOptions};
pub use trace_read::read_trace_csv;
pub use trace_file::{trace_dataframe, write_trace, write_trace_csv, TRACE_COLUMNS};
