//! Output files: trace files (CSV, Parquet), the leaderboard (a typed model and its renderers), SVG
//! plots, baselines, the comparison table of `dpbench compare`.

#![allow(
    clippy::result_large_err,
    reason = "errors name the table, column and types; they are built once per failed read, never on a hot path"
)]

mod bar_chart;
mod baseline;
mod comparison;
mod criterion_plot;
mod error;
mod labels;
pub mod leaderboard;
mod margins;
mod overlay_plot;
mod polyline;
mod report_set;
mod runs_table;
pub mod site;
mod svg;
mod svg_groups;
mod timeseries_outputs;
pub mod timeseries_plot;
mod trace_file;
mod trace_read;

/// Atomic writes live in [`crate::io`]; re-exported here for the report writers.
pub use crate::io::{write_atomic, write_atomic_with};
pub use bar_chart::{robustness_bar_chart_svg, write_robustness_bar_charts};
pub use baseline::{
    baseline_rows, compare_with_baseline, has_regression, read_baseline, render_differences, write_baseline,
    BaselineRow, Difference, Status, BASELINE_HEADER,
};
pub use comparison::{comparison_csv, comparison_dataframe, render_comparison, write_comparison, COMPARISON_COLUMNS};
pub use criterion_plot::{criterion_curves, criterion_plot_svg, write_criterion_plots, Curve};
pub use error::ReportError;
pub(crate) use error::{write_file, write_svgs};
pub use labels::robot_title;
pub use leaderboard::{
    leaderboard_markdown, leaderboard_markdown_linked, write_leaderboard_md, ControllerInfo, ControllerInfos, Figures,
    Leaderboard, Markdown, Renderer,
};
pub use margins::{margins_chart_svg, margins_dataframe, margins_markdown, write_margins_charts, MarginRow};
pub use overlay_plot::{plot_overlay, Overlay};
pub use report_set::{write_report, write_report_with_site};
pub use runs_table::{read_parquet, timings_dataframe, traces_dataframe, write_parquet, ParquetReadError};
pub use timeseries_outputs::{traces_from_dataframe, write_timeseries_plots};
pub use timeseries_plot::{plot_timeseries, TimeseriesOptions};
pub use trace_file::{trace_dataframe, write_trace, write_trace_csv};
pub use trace_read::read_trace_csv;
