//! `timeseries_<robot>_<controller>.svg` for every nominal run (v3: the first reset schedule's run,
//! its resets shaded; a hardware stage: each controller's best experiment's log), from
//! `traces.parquet` and the run table (for the swing-up time), so `dpbench score` can redraw them
//! without simulating.

use std::path::{Path, PathBuf};

use polars::prelude::*;

use super::leaderboard::timeseries_file;
use super::{plot_timeseries, ReportError, TimeseriesOptions};
use crate::schema::{run, PerformanceMetric, TRACE_COLUMNS, TRACE_RESET};
use crate::score::{board_runs, Weights};

type Result<T> = std::result::Result<T, ReportError>;
use crate::sim::Trace;
use crate::{State, Torque};

/// Split a stacked `traces.parquet` frame into `(robot, controller, trace)` in row order.
pub fn traces_from_dataframe(df: &DataFrame) -> Result<Vec<(String, String, Trace)>> {
    let robots = df.column(run::ROBOT)?.str()?.clone();
    let controllers = df.column(run::CONTROLLER)?.str()?.clone();
    let cols: Vec<Float64Chunked> =
        TRACE_COLUMNS.iter().map(|c| Ok(df.column(c)?.f64()?.clone())).collect::<Result<_>>()?;
    // runs with resets only: their reset flags
    let reset = match df.column(TRACE_RESET) {
        Ok(c) => Some(c.f64()?.clone()),
        Err(_) => None,
    };
    let v = |c: usize, i: usize| cols[c].get(i).unwrap_or(f64::NAN);
    let mut out: Vec<(String, String, Trace)> = Vec::new();
    for i in 0..df.height() {
        let (robot, controller) = (robots.get(i).unwrap_or(""), controllers.get(i).unwrap_or(""));
        if out.last().is_none_or(|(r, c, _)| r != robot || c != controller) {
            let trace = Trace { with_resets: reset.is_some(), ..Trace::default() };
            out.push((robot.to_string(), controller.to_string(), trace));
        }
        let trace = &mut out.last_mut().expect("pushed above").2;
        trace.t.push(v(0, i));
        trace.x.push(State::new(v(5, i), v(6, i), v(7, i), v(8, i)));
        // the final row of each trace has NaN measurement and torques
        if !v(11, i).is_nan() || !v(12, i).is_nan() {
            trace.x_meas.push(State::new(v(1, i), v(2, i), v(3, i), v(4, i)));
            trace.u_cmd.push(Torque::new(v(9, i), v(10, i)));
            trace.u.push(Torque::new(v(11, i), v(12, i)));
            if let Some(r) = &reset {
                trace.reset.push(r.get(i).is_some_and(|f| f == 1.0));
            }
        }
    }
    Ok(out)
}

/// Write one time-series SVG per trace of at least two rows into `dir`, marking the swing-up time of the
/// run the board shows ([`board_runs`]: the nominal run, or on a hardware stage the best experiment,
/// whose log the trace is) when it swung up. Returns the paths.
pub fn write_timeseries_plots(
    dir: &Path,
    runs: &DataFrame,
    traces: &DataFrame,
    weights: &Weights,
) -> Result<Vec<PathBuf>> {
    let shown = board_runs(runs, weights)?;
    let mut written = Vec::new();
    for (robot, controller, trace) in traces_from_dataframe(traces)? {
        let row = shown.iter().find(|n| n.robot == robot && n.controller == controller);
        let swingup = row
            .filter(|n| n.performance.swingup_success)
            .map(|n| (n.performance.get(PerformanceMetric::SwingupTime), "swing-up".to_string()));
        let run = match row.and_then(|n| n.experiment.as_deref()) {
            Some(e) => format!("best experiment ({e}, as logged)"),
            None if trace.with_resets => "reset schedule 0".to_string(),
            None => "nominal run".to_string(),
        };
        let opts =
            TimeseriesOptions { title: format!("{robot} — {controller}, {run}"), swingup, ..Default::default() };
        let path = dir.join(timeseries_file(&robot, &controller));
        if trace.t.len() < 2 {
            // a run that failed on its first step (a submission's bad first reply) has nothing to
            // draw: no figure, and none left from an earlier run (the pages link what exists)
            let _ = std::fs::remove_file(&path);
            continue;
        }
        plot_timeseries(&trace, &opts, &path)?;
        written.push(path);
    }
    Ok(written)
}
