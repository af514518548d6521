//! A sweep's tables (runs, traces, timings), written as Parquet, and its scores and report.

use std::path::{Path, PathBuf};

use polars::prelude::{DataFrame, PolarsError};

use crate::bench::{Scenario, SweepResult};
use crate::report::{timings_dataframe, traces_dataframe, write_parquet, ReportError};
use crate::score::{runs_dataframe, score_runs, ScoreError};

/// Why a sweep's tables, scores or report could not be made or written.
#[derive(Debug, thiserror::Error)]
pub enum TablesError {
    /// Building a table's data frame failed.
    #[error(transparent)]
    Polars(#[from] PolarsError),
    /// A Parquet file or the report could not be written.
    #[error(transparent)]
    Report(#[from] ReportError),
    /// The runs could not be scored.
    #[error(transparent)]
    Score(#[from] ScoreError),
}

/// Output folders: `results/<scenario>/` and `report/<scenario>/`, or both `out`.
pub fn output_dirs(name: &str, out: &Option<PathBuf>) -> (PathBuf, PathBuf) {
    match out {
        Some(dir) => (dir.clone(), dir.clone()),
        None => (PathBuf::from("results").join(name), PathBuf::from("report").join(name)),
    }
}

/// The run tables of a sweep: runs, traces and timings.
pub struct Tables {
    /// One row per run (`runs.parquet`, `docs/formats.md`).
    pub runs: DataFrame,
    /// The kept traces (nominal runs; v3: the first reset schedule's) stacked, row by row, with their
    /// robot and controller (`traces.parquet`).
    pub traces: DataFrame,
    /// Per run its robot, controller, criterion, parameter, value index, repetition and wall time (s)
    /// (`timings.parquet`).
    pub timings: DataFrame,
}

/// The tables of `sweep`, a sweep of `scenario`.
pub fn sweep_tables(scenario: &Scenario, sweep: &SweepResult) -> Result<Tables, TablesError> {
    let runs = runs_dataframe(&sweep.rows)?;
    let named: Vec<_> = sweep
        .traces
        .iter()
        .map(|(ri, ci, trace)| {
            let entry = &scenario.robots[*ri];
            (entry.robot.name(), entry.controllers[*ci].name.as_str(), trace)
        })
        .collect();
    let traces = traces_dataframe(&named)?;
    let timings = timings_dataframe(&sweep.rows, &sweep.wall_times_s)?;
    Ok(Tables { runs, traces, timings })
}

/// Write `runs.parquet`, `traces.parquet` and `timings.parquet` into `results` (each atomically).
pub fn write_tables(t: &mut Tables, results: &Path) -> Result<(), TablesError> {
    write_parquet(&mut t.runs, &results.join("runs.parquet"))?;
    write_parquet(&mut t.traces, &results.join("traces.parquet"))?;
    write_parquet(&mut t.timings, &results.join("timings.parquet"))?;
    Ok(())
}

/// Score the runs, write `scores.parquet` into `results` and the report into `report`; returns the
/// scores.
pub fn write_scores_and_report(
    scenario: &Scenario,
    t: &Tables,
    results: &Path,
    report: &Path,
) -> Result<DataFrame, TablesError> {
    let mut scores = score_runs(&t.runs, &scenario.weights)?;
    write_parquet(&mut scores, &results.join("scores.parquet"))?;
    crate::report::write_report_with_site(
        report,
        &scores,
        &t.runs,
        Some(&t.traces),
        &scenario.weights,
        &super::controller_infos(scenario),
        &super::report_meta(Some(scenario)),
    )?;
    Ok(scores)
}
