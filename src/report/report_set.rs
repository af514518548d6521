//! All report outputs of a scenario at once: the robustness bar charts, the criterion plots, the
//! nominal time series (when traces are given) and `leaderboard.md`, each written atomically into
//! one directory; with the site files too ([`write_report_with_site`]). (The Parquet tables are
//! written by their own writers.)

use std::path::{Path, PathBuf};

use polars::prelude::DataFrame;

use super::{
    write_criterion_plots, write_leaderboard_md, write_robustness_bar_charts, write_timeseries_plots, ControllerInfos,
    ReportError,
};
use crate::score::Weights;

/// Write the leaderboard and the SVG plots of `scores`, `runs` and (optionally) the nominal
/// `traces` into `dir`; returns the paths written, leaderboard first.
pub fn write_report(
    dir: &Path,
    scores: &DataFrame,
    runs: &DataFrame,
    traces: Option<&DataFrame>,
    weights: &Weights,
    infos: &ControllerInfos,
) -> Result<Vec<PathBuf>, ReportError> {
    let mut written = write_robustness_bar_charts(dir, scores)?;
    written.extend(write_criterion_plots(dir, runs)?);
    // a sweep without nominal runs (`--only criterion=…`) writes an empty traces table
    if let Some(traces) = traces.filter(|t| t.height() > 0) {
        written.extend(write_timeseries_plots(dir, runs, traces, weights)?);
    }
    // last, so it links the figures (and any time series already in `dir`)
    written.insert(0, write_leaderboard_md(dir, scores, runs, weights, infos)?);
    Ok(written)
}

/// [`write_report`], then the site files of the report (`index.html`, controller pages, downloads,
/// `leaderboard_<robot>.csv`, `report.toml`: [`super::site::write_report_site`]).
pub fn write_report_with_site(
    dir: &Path,
    scores: &DataFrame,
    runs: &DataFrame,
    traces: Option<&DataFrame>,
    weights: &Weights,
    infos: &ControllerInfos,
    meta: &super::site::ReportMeta,
) -> Result<Vec<PathBuf>, ReportError> {
    let mut written = write_report(dir, scores, runs, traces, weights, infos)?;
    for p in super::site::write_report_site(dir, scores, runs, traces, weights, infos, meta)? {
        if !written.contains(&p) {
            written.push(p);
        }
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::score::score_runs;
    use crate::score::testing::{run, runs};

    #[test]
    fn writes_leaderboard_bar_chart_and_criterion_plots() {
        let mut rows = vec![run("lqr", "nominal", "nominal", 0, 0, true)];
        for i in 0..3 {
            rows.push(run("lqr", "delay", "delay", i, 0, i < 2));
        }
        let runs = runs(rows);
        let scores = score_runs(&runs, &Weights::v1()).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let written = write_report(dir.path(), &scores, &runs, None, &Weights::v1(), &ControllerInfos::new()).unwrap();
        let names: Vec<String> = written.iter().map(|p| p.file_name().unwrap().to_string_lossy().into()).collect();
        assert_eq!(names, ["leaderboard.md", "robustness_acrobot.svg", "criterion_acrobot_delay.svg"]);
        assert!(written.iter().all(|p| p.starts_with(dir.path()) && p.exists()));
        let md = std::fs::read_to_string(&written[0]).unwrap();
        assert!(md.contains("![Acrobot robustness](robustness_acrobot.svg)"));
    }
}
