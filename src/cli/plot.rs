//! `dpbench plot`: draw a trace's time series (positions, velocities, torques) as SVG.

use std::path::PathBuf;
use std::process::ExitCode;

use dpbench::model::ModelParams;
use dpbench::report::{plot_timeseries, read_trace_csv, TimeseriesOptions};
use dpbench::sim::success::{in_goal, swingup_success, swingup_time, EPS_V1, GOAL};
use dpbench::{State, Torque};

#[derive(clap::Args, Debug)]
pub(super) struct Args {
    /// Trace CSV written by `dpbench simulate`.
    trace: PathBuf,
    /// Output SVG.
    #[arg(long)]
    out: PathBuf,
    /// Model of the run: marks the leaderboard's height-based swing-up time. Without it the line
    /// marks the time from which the run stays in the v1 goal box.
    #[arg(long)]
    model: Option<PathBuf>,
    /// Draw ±this torque limit (N·m) in the torque panel.
    #[arg(long)]
    torque_limit: Option<f64>,
    /// Plot title (default: the trace's file name).
    #[arg(long)]
    title: Option<String>,
}

/// First time from which every later recorded state is in the v1 goal box.
fn stays_in_goal_from(t: &[f64], x: &[State]) -> Option<f64> {
    let goal = State::from(GOAL);
    let mut since = None;
    for (ti, xi) in t.iter().zip(x) {
        if in_goal(xi, &goal, &EPS_V1) {
            since.get_or_insert(*ti);
        } else {
            since = None;
        }
    }
    since
}

pub(super) fn run(a: Args) -> anyhow::Result<ExitCode> {
    let trace = read_trace_csv(&a.trace).map_err(anyhow::Error::msg)?;
    let n = trace.steps();
    let swingup = match &a.model {
        Some(m) => {
            let p = ModelParams::load(m)?;
            let t_final = trace.t[trace.t.len() - 1];
            let ts = swingup_time(&trace.t[..n], &trace.x[..n], p.l1, p.l2, t_final);
            swingup_success(&trace.t[..n], ts).then(|| (ts, format!("swing-up (height) {ts:.3} s")))
        }
        None => stays_in_goal_from(&trace.t, &trace.x).map(|ts| (ts, format!("in the v1 goal box from {ts:.3} s"))),
    };
    if let Some(tl) = a.torque_limit {
        anyhow::ensure!(tl.is_finite() && tl > 0.0, "--torque-limit: expected a number > 0");
    }
    let title =
        a.title.unwrap_or_else(|| a.trace.file_name().map(|f| f.to_string_lossy().to_string()).unwrap_or_default());
    let opts = TimeseriesOptions {
        title,
        swingup,
        torque_limit: a.torque_limit.map(|l| Torque::new(l, l)),
        ..TimeseriesOptions::default()
    };
    super::stale::clear_files(&[&a.out]);
    plot_timeseries(&trace, &opts, &a.out)?;
    println!("plot: {}", a.out.display());
    Ok(ExitCode::SUCCESS)
}
