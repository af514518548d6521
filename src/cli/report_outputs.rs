//! The report of a scored run table, shared by `dpbench run` and `dpbench score`.

use std::path::Path;

use polars::prelude::DataFrame;

use dpbench::bench::Scenario;
use dpbench::report::{ControllerInfo, ControllerInfos};
use dpbench::score::Weights;

/// Username and description of every controller of a scenario.
pub fn controller_infos(s: &Scenario) -> ControllerInfos {
    s.robots
        .iter()
        .flat_map(|r| &r.controllers)
        .map(|c| (c.name.clone(), ControllerInfo { username: c.username.clone(), description: c.description.clone() }))
        .collect()
}

/// Write `leaderboard.md` and the SVG plots into `dir` (time series only when traces are given).
pub fn write_report(
    dir: &Path,
    scores: &DataFrame,
    runs: &DataFrame,
    traces: Option<&DataFrame>,
    weights: &Weights,
    infos: &ControllerInfos,
) -> anyhow::Result<()> {
    dpbench::report::write_report(dir, scores, runs, traces, weights, infos)?;
    Ok(())
}
